"""The compiled control-step loop around the **distributed** string (docs/physics.md §D): the rig of
:mod:`drill_env.rig.loop` (the same top drive, autodriller, hook-load filter, sensors and statistics) driving the
axial–torsional chain of :mod:`drill_env.physics.distributed` instead of the lumped segment.

Per substep (the lumped loop's order):

1. top drive (:func:`~drill_env.rig.loop.top_drive`, through the lumped loop's
   :func:`~drill_env.rig.loop.rig_substep`, with its statistics and feedback helpers) against the torque the
   string applies at the top, the top element's twist (docs/physics.md §D.3: what reaches the rig after the torsional
   wave has travelled);
2. autodriller (:func:`~drill_env.rig.loop.autodriller`) on the filtered hook load — the top element's strain
   plus the top node's loads, after the axial wave has travelled — against the weight indicator's zero
   ``hookload_ref_n`` (tared, or set by the WOB correction: :mod:`drill_env.envs.wob`);
3. one substep of :func:`~drill_env.physics.distributed.substep_c` with the block velocity and the top-drive speed
   as the top boundary, the pump rate's hydraulic loads (eq. 6), and the bit–rock law with its state-dependent
   delay (the lumped model's functions) at the bit.

The bit's wear-flat friction (W_f, T_f, body torque: set per step from the wear and the layer by
:func:`drill_env.envs.step.pre_step` into the lumped parameter record) is copied into the distributed record, so
both string models drill with the same bit. After the step the bit and top states are mirrored into the lumped
STATE_DTYPE record (x = u_N, v, Φ, Φ̇ of the bit, u_top = u_0, Θ_top = φ_0, memory frontier, W, T), which is what
the estimator, rewards and ``info`` read, and the true dynamic elongation (integrated strain minus its value at the
reference state, docs/physics.md §D.3) into ``dl_true``.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from drill_env.physics.distributed import node_consts_c, node_hydraulic_loads_c, substep_c
from drill_env.rig.loop import (
    N_TRUE,
    T_BIT_POS,
    T_BIT_SPEED,
    T_BLOCK,
    T_HOOKLOAD,
    T_TD_SPEED,
    T_TOB,
    T_TORQUE,
    T_WOB,
    add_heave,
    load_rig,
    rig_readings,
    rig_substep,
    store_rig,
    store_stats,
    sums_add,
    sums_start,
)
from drill_env.sensing._kernel import sense_sample

__all__ = ["N_TRUE", "control_step_distributed", "true_now_distributed"]


@nb.njit(cache=True, inline="always")
def _write_true(o, u, v, phi, om, n, wob, tob, hook, torque, om_top):
    o[T_BLOCK] = u[0]
    o[T_HOOKLOAD] = hook
    o[T_TORQUE] = torque
    o[T_TD_SPEED] = om_top
    o[T_WOB] = wob
    o[T_TOB] = tob
    o[T_BIT_SPEED] = om[n]
    o[T_BIT_POS] = u[n]


@nb.njit(cache=True)
def true_now_distributed(dparams, du, dv, dphi, dom, drec, rig_state, ids, out):
    """True channels of strings ``ids`` right now (after a reset), into ``out`` (len(ids), N_TRUE)."""
    for j in range(ids.shape[0]):
        i = ids[j]
        r = drec[i]
        n = dparams[i].n_el
        _write_true(out[j], du[i], dv[i], dphi[i], dom[i], n, r.wob, r.tob, r.hookload, r.surface_torque,
                    rig_state[i].om_top)  # fmt: skip


@nb.njit(cache=True)
def _advance(
    i, o, params, dparams, grid, du, dv, dphi, dom, dsurf, drec, rig, rig_state, states, eps, pump, true_out,
    stats, sensors, meas_out, time_s, heave_phase, elong_ref, dl_true,
):  # fmt: skip
    dt, substeps, n_samples = o.dt, o.substeps, o.n_samples
    fpar, ipar, z, u_, cz, cu, lmask, lg, kk, scale, d0, d1, offset, reg, gap, buf, play = sensors
    inv_n = 1.0 / (substeps * n_samples)
    p = params[i]
    dp = dparams[i]
    dp.wf, dp.tf, dp.body_torque_per_n = p.wf, p.tf, p.body_torque_per_n  # the same bit as the lumped model
    r = rig[i]
    g = rig_state[i]
    rec = drec[i]
    u, v, phi, om, surf = du[i], dv[i], dphi[i], dom[i], dsurf[i]
    n = dp.n_el
    ten = np.empty(n)
    tor = np.empty(n)
    nrm = np.empty(n)
    hl_nodes = np.empty(n + 1)
    node_hydraulic_loads_c(dp, grid, i, pump[i], hl_nodes)
    nc = node_consts_c(grid, i, n + 1, dt)
    inv_h = dp.n_blades * surf.shape[0] / (2.0 * math.pi)
    h = 1.0 / inv_h
    lo, pm = rec.last_old, rec.phi_max
    wob, tob, hook, torque = rec.wob, rec.tob, rec.hookload, rec.surface_torque
    om_top, td_int, v_top, ad_int, hl_f, om_cmd, hl_fb, om_fb = load_rig(g)
    e = eps[i]
    alpha = dt / r.ad_filter_s if r.ad_filter_s > dt else 1.0
    x_start = u[n]
    a = sums_start()
    for k in range(n_samples):
        for _ in range(substeps):
            # 1.–2. top drive and autodriller (rig_substep) on the torque and hook load at the top, after the
            # torsional and the axial wave have travelled
            t_string, hl = torque, hook
            om_cmd, om_top, td_int, sat, v_top, ad_int, hl_f, w_surf = rig_substep(
                o, r, g, om_cmd, om_top, td_int, v_top, ad_int, hl_f, t_string, hl, hl_fb, om_fb, alpha, dt
            )
            # 3. physics: the distributed string with the bit–rock law at the bit
            out = substep_c(dp, grid, i, u, v, phi, om, surf, hl_nodes, ten, tor, nrm, nc, lo, pm, e, v_top,
                            om_top, dt, h, inv_h)  # fmt: skip
            lo, pm = out.last_old, out.phi_max
            wob, tob, hook, torque = out.wob, out.tob, out.hookload, out.surface_torque
            a = sums_add(a, out.omega, wob, tob, t_string, hl, w_surf, v_top, sat, dp.radius, dt)
        _write_true(true_out[i, k], u, v, phi, om, n, wob, tob, hook, torque, om_top)
        add_heave(o, true_out[i, k], heave_phase[i], time_s[i] + (k + 1) * o.sample_dt)
        sense_sample(fpar, ipar, z, u_, cz, cu, lmask, lg, kk, scale, d0, d1, offset, reg, gap, buf, play, i, k,
                     true_out, meas_out)  # fmt: skip
        hl_fb, om_fb = rig_readings(meas_out[i, k], hl_fb, om_fb)
    rec.last_old, rec.phi_max, rec.wob, rec.tob = lo, pm, wob, tob
    rec.hookload, rec.surface_torque, rec.elongation = hook, torque, u[n] - u[0]
    s = states[i]  # the lumped mirror the estimator, rewards and info read
    s.x, s.v, s.phi, s.omega, s.u_top, s.theta_top = u[n], v[n], phi[n], om[n], u[0], phi[0]
    s.last_old, s.phi_max, s.wob, s.tob = lo, pm, wob, tob
    dl_true[i] = (u[n] - u[0]) - elong_ref[i]
    store_rig(g, om_top, td_int, v_top, ad_int, hl_f, om_cmd, hl_fb, om_fb)
    store_stats(stats[i], a, x_start, u[n], inv_n)


@nb.njit(cache=True)
def control_step_distributed(
    o, params, dparams, grid, du, dv, dphi, dom, dsurf, drec, rig, rig_state, states, eps, pump, true_out, stats,
    sensors, meas_out, time_s, heave_phase, elong_ref, dl_true,
):  # fmt: skip
    """Advance B distributed strings by one control period in place (module docstring).

    Args (beside :func:`drill_env.rig.loop.control_step`'s): dparams: DIST_PARAM_DTYPE records (B,); grid: the
    batch's :class:`~drill_env.physics.distributed_state.DistGrid`; du, dv, dphi, dom: node states (B, N + 1);
    dsurf: rock-surface memories; drec: DIST_STATE_DTYPE records; states: the lumped STATE_DTYPE mirror (written);
    pump: pump rate per string this step [m³/s]; elong_ref: integrated strain at the reference state [m];
    dl_true: the true dynamic elongation at the step end [m] (written).
    """
    for i in range(du.shape[0]):
        _advance(i, o, params, dparams, grid, du, dv, dphi, dom, dsurf, drec, rig, rig_state, states, eps, pump,
                 true_out, stats, sensors, meas_out, time_s, heave_phase, elong_ref, dl_true)  # fmt: skip


@nb.njit(cache=True, parallel=True)
def control_step_distributed_parallel(
    o, params, dparams, grid, du, dv, dphi, dom, dsurf, drec, rig, rig_state, states, eps, pump, true_out, stats,
    sensors, meas_out, time_s, heave_phase, elong_ref, dl_true,
):  # fmt: skip
    """:func:`control_step_distributed` with the strings over numba's threads (same results)."""
    for i in nb.prange(du.shape[0]):
        _advance(i, o, params, dparams, grid, du, dv, dphi, dom, dsurf, drec, rig, rig_state, states, eps, pump,
                 true_out, stats, sensors, meas_out, time_s, heave_phase, elong_ref, dl_true)  # fmt: skip
