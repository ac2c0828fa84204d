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

from typing import NamedTuple

import numba as nb
import numpy as np

from drill_env.physics.distributed import SubstepIn, substep_c, work_c
from drill_env.rig.loop import (
    N_TRUE,
    Substep,
    add_heave,
    load_rig,
    rig_readings,
    rig_substep,
    store_rig,
    store_stats,
    sums_add,
    sums_start,
    write_true,
)
from drill_env.sensing._kernel import sense_sample

__all__ = ["N_TRUE", "DistArrays", "control_step_distributed", "true_now_distributed"]


class DistArrays(NamedTuple):
    """The distributed strings of a batch: their DIST_PARAM_DTYPE records, node states (B, N + 1), rock-surface
    memories and DIST_STATE_DTYPE records (their :class:`~drill_env.physics.distributed_state.DistGrid` goes beside:
    numba's threads take no tuple inside a tuple)."""

    params: np.ndarray
    u: np.ndarray
    v: np.ndarray
    phi: np.ndarray
    om: np.ndarray
    surf: np.ndarray
    rec: np.ndarray


@nb.njit(cache=True)
def true_now_distributed(dist, state, ids, out):
    """True channels of strings ``ids`` right now (after a reset), into ``out`` (len(ids), N_TRUE)."""
    for j in range(ids.shape[0]):
        i = ids[j]
        r = dist.rec[i]
        n = dist.params[i].n_el
        u, om = dist.u[i], dist.om[i]
        write_true(
            out[j], u[0], r.hookload, r.surface_torque, state[i].rig_state.om_top, r.wob, r.tob, om[n], u[n]
        )


@nb.njit(cache=True, error_model="numpy")
def _advance(i, o, state, dist, grid, true_out, meas_out, sensors):
    """Advance distributed string ``i`` by one control period in place (module docstring)."""
    chp, chs, sen, draws, lmask, buf = sensors
    dt, substeps, n_samples = o.dt, o.substeps, o.n_samples
    inv_n = 1.0 / (substeps * n_samples)
    es = state[i]
    p, r, g = es.params, es.rig, es.rig_state
    dp = dist.params[i]
    db, lb = dp.bit, p.bit  # the same bit as the lumped model (its friction refreshed by pre_step)
    db.wf, db.tf, db.body_torque_per_n = lb.wf, lb.tf, lb.body_torque_per_n
    rec = dist.rec[i]
    u, v, phi, om, surf = dist.u[i], dist.v[i], dist.phi[i], dist.om[i], dist.surf[i]
    n = dp.n_el
    w, (h, inv_h) = work_c(dp, grid, i, surf.shape[0], es.pump_m3_per_s, dt)
    lo, pm = rec.last_old, rec.phi_max
    wob, tob, hook, torque = rec.wob, rec.tob, rec.hookload, rec.surface_torque
    q = load_rig(g)
    e = es.eps_pa
    alpha = dt / r.ad_filter_s if r.ad_filter_s > dt else 1.0
    x_start = u[n]
    a = sums_start()
    for k in range(n_samples):
        for _ in range(substeps):
            # 1.–2. top drive and autodriller (rig_substep) on the torque and hook load at the top, after the
            # torsional and the axial wave have travelled
            t_string, hl = torque, hook
            q, sat, w_surf = rig_substep(o, r, g, q, t_string, hl, alpha, dt)
            # 3. physics: the distributed string with the bit–rock law at the bit
            x = SubstepIn(e, q.v_top, q.om_top, lo, pm, dt, h, inv_h)
            out = substep_c(dp, grid, i, u, v, phi, om, surf, w, x)
            lo, pm = out.last_old, out.phi_max
            wob, tob, hook, torque = out.wob, out.tob, out.hookload, out.surface_torque
            a = sums_add(
                a, Substep(out.omega, wob, tob, t_string, hl, w_surf, q.v_top, sat), dp.bit.radius, dt
            )
        write_true(true_out[i, k], u[0], hook, torque, q.om_top, wob, tob, om[n], u[n])
        add_heave(o, true_out[i, k], es.heave_phase, es.time_s + (k + 1) * o.sample_dt)
        sense_sample(chp, chs, sen, draws, lmask, buf, i, k, true_out, meas_out)
        q = rig_readings(meas_out[i, k], q)
    rec.last_old, rec.phi_max, rec.wob, rec.tob = lo, pm, wob, tob
    rec.hookload, rec.surface_torque, rec.elongation = hook, torque, u[n] - u[0]
    s = es.string  # the lumped mirror the estimator, rewards and info read
    s.x, s.v, s.phi, s.omega, s.u_top, s.theta_top = u[n], v[n], phi[n], om[n], u[0], phi[0]
    s.last_old, s.phi_max, s.wob, s.tob = lo, pm, wob, tob
    es.dl_true_m = (u[n] - u[0]) - es.elong_ref_m
    store_rig(g, q)
    store_stats(es.stats, a, x_start, u[n], inv_n)


def _make_control_step_distributed(parallel: bool):
    @nb.njit(cache=True, parallel=parallel, error_model="numpy")
    def control_step_distributed(o, state, dist, grid, true_out, meas_out, sensors):
        """Advance B distributed strings by one control period in place (module docstring), serially or over
        numba's threads (``parallel``: the same results, strings are independent).

        Args (beside :func:`drill_env.rig.loop.control_step`'s): dist: the strings' :class:`DistArrays`, grid:
        their :class:`~drill_env.physics.distributed_state.DistGrid`; the
        per-string records' ``string`` (the lumped STATE_DTYPE mirror) and ``dl_true_m`` are written, their
        ``pump_m3_per_s`` (this step's pump rate) and ``elong_ref_m`` (integrated strain at the reference state)
        read.
        """
        if parallel:  # read here so that the variants' cache keys differ (numba keys a closure by its cells)
            pass
        for i in nb.prange(state.shape[0]):
            _advance(i, o[0], state, dist, grid, true_out, meas_out, sensors)

    return control_step_distributed


CONTROL_STEPS_DISTRIBUTED = {par: _make_control_step_distributed(par) for par in (False, True)}
control_step_distributed = CONTROL_STEPS_DISTRIBUTED[False]
