"""The distributed rig loop of :mod:`drill_env.rig.loop_distributed` over a batch laid out env-innermost.

The same control period as :func:`~drill_env.rig.loop_distributed.control_step_distributed` (its module docstring:
per substep the top drive and the autodriller of each rig, then one substep of its string, then the step's
statistics; per sensor sample the true channels, the sensors and the rig's readings), with the physics of a block
of envs done at once by :func:`~drill_env.physics.distributed_soa.substep_soa_c` on (N + 1, block) node rows. Each
env's own operations and their order are the scalar loop's, so the results are bit for bit the same
(tests/envs/test_deviated_soa.py); what changes is that one substep's element loops run over the envs of a block
inside, independent iterations over contiguous memory. Serial (one thread); the scalar loop serves the threaded
case and a batch of one.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from drill_env.physics.distributed_params import NF_DYNAMIC
from drill_env.physics.distributed_soa import (
    SoaIn,
    SoaNodes,
    SoaOut,
    from_soa_c,
    soa_block,
    soa_work_c,
    substep_soa_c,
    to_soa_c,
)
from drill_env.rig.loop import (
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

__all__ = ["control_step_distributed_soa"]


@nb.njit(cache=True)
def _setup(state, dist, nd, sp, x, out, bw):
    """The blocked state (node rows ``nd``, memories ``sp``), inputs ``x`` (ε, memory frontier, friction law) and
    last outputs ``out`` of every env, padded with env 0 (its results are discarded)."""
    b = state.shape[0]
    to_soa_c(dist.u, nd.u)
    to_soa_c(dist.v, nd.v)
    to_soa_c(dist.phi, nd.phi)
    to_soa_c(dist.om, nd.om)
    for bp in range(sp.shape[0] * bw):
        i = bp if bp < b else 0
        k, j = bp // bw, bp % bw
        sp[k, j] = dist.surf[i]
        r, es, dp = dist.rec[i], state[i], dist.params[i]
        x.eps[k, j], x.v_top[k, j], x.om_top[k, j] = es.eps_pa, es.rig_state.v_top, es.rig_state.om_top
        x.lo[k, j], x.pm[k, j], x.sr[k, j], x.vs[k, j] = r.last_old, r.phi_max, dp.static_ratio, dp.v_stribeck
        out.wob[k, j], out.tob[k, j], out.hook[k, j], out.torque[k, j] = (
            r.wob,
            r.tob,
            r.hookload,
            r.surface_torque,
        )


@nb.njit(cache=True, error_model="numpy")
def _rigs(o, state, i0, m, qs, xb, ob, tmp):
    """Top drive and autodriller of the ``m`` real envs of a block (first env ``i0``) for one substep: their new
    :class:`~drill_env.rig.loop.RigLocals` into ``qs``, the top boundary into ``xb``, and into ``tmp`` what the
    statistics need (string torque and hook load at the top before the substep, WOB_surface, saturated)."""
    dt = o.dt
    v_top, om_top, torque, hook = xb.v_top, xb.om_top, ob.torque, ob.hook  # bound once, outside the loop
    for j in range(m):
        es = state[i0 + j]
        r = es.rig
        alpha = dt / r.ad_filter_s if r.ad_filter_s > dt else 1.0
        t_string, hl = torque[j], hook[j]
        q, sat, w_surf = rig_substep(o, r, es.rig_state, qs[j], t_string, hl, alpha, dt)
        qs[j] = q
        v_top[j], om_top[j] = q.v_top, q.om_top
        tmp[0, j], tmp[1, j], tmp[2, j], tmp[3, j] = t_string, hl, w_surf, sat


@nb.njit(cache=True, error_model="numpy")
def _block_period(o, state, pp, blk, true_out, meas_out, sensors, i0, m):
    """One control period of block ``blk`` (:func:`~drill_env.physics.distributed_soa.soa_block`'s tuple) of the
    ``m`` real envs from ``i0``."""
    gb, nd, sb, wb, xb, ob = blk
    chp, chs, sen, draws, lmask, buf = sensors
    dt, n = o.dt, pp[0].n_el
    flags = (pp[0].normal_mode == NF_DYNAMIC, bool(np.any(xb.vs > 0.0)))
    x_start = nd.u[n, :m].copy()
    qs = [load_rig(state[i0 + j].rig_state) for j in range(m)]
    sums = [sums_start() for _ in range(m)]
    tmp = np.empty((4, m))
    om, wob, tob = nd.om, ob.wob, ob.tob  # bound once, outside the loops
    for k in range(o.n_samples):
        for _ in range(o.substeps):
            _rigs(o, state, i0, m, qs, xb, ob, tmp)
            substep_soa_c(pp, gb, nd, sb, wb, xb, ob, dt, flags)
            for j in range(m):
                q = qs[j]
                sx = Substep(
                    om[n, j], wob[j], tob[j], tmp[0, j], tmp[1, j], tmp[2, j], q.v_top, tmp[3, j] != 0.0
                )
                sums[j] = sums_add(sums[j], sx, pp[j].bit.radius, dt)
        for j in range(m):
            i, q = i0 + j, qs[j]
            write_true(true_out[i, k], nd.u[0, j], ob.hook[j], ob.torque[j], q.om_top, ob.wob[j], ob.tob[j],
                       nd.om[n, j], nd.u[n, j])  # fmt: skip
            add_heave(o, true_out[i, k], state[i].heave_phase, state[i].time_s + (k + 1) * o.sample_dt)
            sense_sample(chp, chs, sen, draws, lmask, buf, i, k, true_out, meas_out)
            qs[j] = rig_readings(meas_out[i, k], q)
    inv_n = 1.0 / (o.substeps * o.n_samples)
    for j in range(m):
        store_rig(state[i0 + j].rig_state, qs[j])
        store_stats(state[i0 + j].stats, sums[j], x_start[j], nd.u[n, j], inv_n)


@nb.njit(cache=True)
def _finish(state, dist, nd, sp, x, out, bw):
    """Write the blocked state back into the strings' arrays and records and the lumped mirror (the scalar loop's
    end of step)."""
    from_soa_c(nd.u, dist.u)
    from_soa_c(nd.v, dist.v)
    from_soa_c(nd.phi, dist.phi)
    from_soa_c(nd.om, dist.om)
    for i in range(state.shape[0]):
        k, j = i // bw, i % bw
        dist.surf[i] = sp[k, j]
        rec, es = dist.rec[i], state[i]
        n = dist.params[i].n_el
        u = dist.u[i]
        rec.last_old, rec.phi_max, rec.wob, rec.tob = x.lo[k, j], x.pm[k, j], out.wob[k, j], out.tob[k, j]
        rec.hookload, rec.surface_torque, rec.elongation = out.hook[k, j], out.torque[k, j], u[n] - u[0]
        s = es.string  # the lumped mirror the estimator, rewards and info read
        s.x, s.v, s.phi, s.omega = u[n], dist.v[i, n], dist.phi[i, n], dist.om[i, n]
        s.u_top, s.theta_top = u[0], dist.phi[i, 0]
        s.last_old, s.phi_max, s.wob, s.tob = rec.last_old, rec.phi_max, rec.wob, rec.tob
        es.dl_true_m = (u[n] - u[0]) - es.elong_ref_m


@nb.njit(cache=True)
def control_step_distributed_soa(o, state, dist, grid, gt, pp, true_out, meas_out, sensors):
    """Advance B distributed strings (one element count) by one control period in place, block by block of envs.

    Args: as :func:`~drill_env.rig.loop_distributed.control_step_distributed`, and ``gt``: the grid in blocks
    (:func:`~drill_env.physics.distributed_soa.transpose_grid`), ``pp``: the strings' parameter records in blocks
    (n_blocks, block), padded (:func:`~drill_env.physics.distributed_soa.pad_index`) — with the bit friction of
    this step (``pre_step``'s, copied by the caller).
    """
    o0 = o[0]
    b = state.shape[0]
    nblk, bw = pp.shape
    n = pp[0, 0].n_el
    pump = np.empty(b)
    for i in range(b):
        pump[i] = state[i].pump_m3_per_s
    w = np.empty((nblk, 8, n + 1, bw))
    h = np.empty((2, nblk * bw))
    soa_work_c(pp.ravel(), grid, pump, dist.surf.shape[1], o0.dt, w, h)
    shape = (nblk, n + 1, bw)
    nd = SoaNodes(np.empty(shape), np.empty(shape), np.empty(shape), np.empty(shape))
    sp = np.empty((nblk, bw, dist.surf.shape[1]))
    e = np.empty((9, nblk, bw))
    x = SoaIn(e[0], e[1], e[2], e[3], e[4], h[0].reshape(nblk, bw), h[1].reshape(nblk, bw), e[7], e[8])
    out = SoaOut(np.empty((nblk, bw)), np.empty((nblk, bw)), np.empty((nblk, bw)), np.empty((nblk, bw)))
    _setup(state, dist, nd, sp, x, out, bw)
    for k in range(nblk):
        i0 = k * bw
        blk = soa_block(gt, nd, sp, w, x, out, k)
        _block_period(o0, state, pp[k], blk, true_out, meas_out, sensors, i0, min(bw, b - i0))
    _finish(state, dist, nd, sp, x, out, bw)
