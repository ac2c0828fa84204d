"""The distributed string's substep for a batch laid out as structure of arrays, the env axis innermost.

The same equations, operations and order as :func:`drill_env.physics.distributed.substep_c` (docs/physics.md §D.1;
the module docstring of :mod:`drill_env.physics.distributed`), for B strings of the same element count at once:
the node arrays are (N + 1, B), the grid (E or E + 1, B) and the work rows (8, N + 1, B), so each loop over the
elements or the nodes has a loop over the envs inside it, over contiguous memory, whose iterations are
independent: the CPU overlaps the envs' square roots and divisions, and the compiler can vectorise the loop.
Per env the arithmetic is the scalar path's, operation for operation, so the results are bit for bit those of
:func:`~drill_env.physics.distributed.substep_c` (tests/physics/test_distributed_soa.py).

The bit node (the bit–rock law with its rock-surface memory, paper eq. 20) and the top loads stay per env.

Public names: :class:`SoaNodes`, :class:`SoaWork`, :class:`SoaIn`, :class:`SoaOut`, :func:`soa_work_c` (the work
rows of a kernel call), :func:`substep_soa_c` (one substep of B strings), :func:`to_soa_c` / :func:`from_soa_c`
(the (B, N + 1) state of :class:`~drill_env.physics.distributed_state.DistributedState` to (N + 1, B) and back),
:func:`transpose_grid` (a :class:`~drill_env.physics.distributed_state.DistGrid` with the env axis last).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from drill_env.physics.bitrock import surface_below, write_surface
from drill_env.physics.distributed import WK, _bit_contact, work_c
from drill_env.physics.distributed_params import NF_DYNAMIC
from drill_env.physics.distributed_state import DistGrid
from drill_env.physics.wellbore_friction import (
    NodeInertia,
    NodeMotion,
    WallContact,
    contact_friction_c,
    normal_force_c,
)


class SoaNodes(NamedTuple):
    """Node rows of B strings, (N + 1, B) each (node 0 the top, node N the bit), advanced in place."""

    u: np.ndarray  # [m]
    v: np.ndarray  # [m/s]
    phi: np.ndarray  # [rad]
    om: np.ndarray  # [rad/s]


class SoaIn(NamedTuple):
    """Per-string inputs of a substep, (B,) each: ε, block velocity, top-drive speed, the rock-surface memory's
    frontier (``lo``, ``pm``: updated in place by the substep) and node spacing ``h`` and its inverse."""

    eps: np.ndarray  # [Pa]
    v_top: np.ndarray  # [m/s]
    om_top: np.ndarray  # [rad/s]
    lo: np.ndarray  # [m] previous-pass value of the newest memory node
    pm: np.ndarray  # [rad] memory frontier
    h: np.ndarray  # [rad]
    inv_h: np.ndarray  # [1/rad]
    sr: np.ndarray  # [-] μ_s/μ along the string (its parameter record's)
    vs: np.ndarray  # [m/s] Stribeck velocity (its parameter record's)


class SoaOut(NamedTuple):
    """What a substep returns per string, (B,) each (the rest is in the node rows)."""

    wob: np.ndarray  # [N]
    tob: np.ndarray  # [N·m]
    hook: np.ndarray  # [N] at the top, from the top element's strain
    torque: np.ndarray  # [N·m] at the top drive


BLOCK = 64  # envs per block at most (measured: fewer per block cost more per env than the cache misses save)
# the smallest batch for which this layout is the default (benchmarks/bench_distributed.py, one core, drag-free and
# J-well alike: B = 2 is 3-4x slower than the scalar path, padded to a block of 8; B = 8 about equal; B = 16
# 1.2-1.7x faster; B = 64 2.5-3x)
MIN_BATCH = 16


def block_width(n: int) -> int:
    """Envs per block for a batch of ``n``: ``n`` rounded up to a multiple of 8 (one cache line), at most
    :data:`BLOCK`."""
    return min(BLOCK, -(-n // 8) * 8)


def pad_index(n: int, block: int) -> np.ndarray:
    """Source env of each of the ⌈n / block⌉ · block padded envs (the padding repeats env 0; its results are
    discarded)."""
    m = -(-n // block) * block
    return np.where(np.arange(m) < n, np.arange(m), 0)


def to_blocks(a: np.ndarray, block: int) -> np.ndarray:
    """(B, K) → (n_blocks, K, block), contiguous, padded (:func:`pad_index`)."""
    p = a[pad_index(a.shape[0], block)]
    return np.ascontiguousarray(p.reshape(-1, block, *a.shape[1:]).swapaxes(1, 2))


def transpose_grid(grid: DistGrid, block: int) -> DistGrid:
    """``grid`` in blocks of envs, the env axis last (n_blocks, E or E + 1, block); the hydraulic rows as they are
    (they are read per string, by :func:`soa_work_c`)."""
    hyd = {"h_len", "h_do", "h_dhole", "h_top", "h_bot"}
    return DistGrid(
        *(a if f in hyd else to_blocks(a, block) for f, a in zip(DistGrid._fields, grid, strict=True))
    )


@nb.njit(cache=True)
def soa_work_c(params, grid, pump, n_cells, dt, w, h):
    """Work rows ``w`` (n_blocks, 8, N + 1, block) and memory spacings ``h`` (2, B: h, 1/h) of B strings at pump
    rates ``pump`` (B,) and substep ``dt``: :func:`~drill_env.physics.distributed.work_c` per string, padded."""
    bw = w.shape[3]
    for bp in range(w.shape[0] * bw):
        b = bp if bp < grid.ka.shape[0] else 0  # the grid's rows: the batch unpadded
        wb, (hb, inv_hb) = work_c(params[b], grid, b, n_cells, pump[b], dt)
        for r in range(wb.shape[0]):
            for k in range(w.shape[2]):
                w[bp // bw, r, k, bp % bw] = wb[r, k]
        h[0, bp], h[1, bp] = hb, inv_hb


@nb.njit(cache=True)
def to_soa_c(src, dst):
    """(B, N_max + 1) → (n_blocks, N + 1, block), padded (:func:`pad_index`)."""
    bw = dst.shape[2]
    for bp in range(dst.shape[0] * bw):
        b = bp if bp < src.shape[0] else 0
        for k in range(dst.shape[1]):
            dst[bp // bw, k, bp % bw] = src[b, k]


@nb.njit(cache=True)
def from_soa_c(src, dst):
    """(n_blocks, N + 1, block) → (B, N_max + 1), the padding dropped."""
    bw = src.shape[2]
    for b in range(dst.shape[0]):
        for k in range(src.shape[1]):
            dst[b, k] = src[b // bw, k, b % bw]


@nb.njit(cache=True, inline="always")
def _element_loads(g, nd, w, n, dyn):
    """Element tension, transmitted torque and half-element contact force of every string (``substep_c``)."""
    u, v, phi, om = nd
    nb_ = u.shape[1]
    ten, tor, nrm = w[WK.ten], w[WK.tor], w[WK.nrm]
    ka, ca, kt, ct = g.ka, g.ca, g.kt, g.ct
    ds, k_lat, k_hi, w_sin = g.ds, g.k_lat, g.k_hi, g.w_sin
    for e in range(n):
        for b in range(nb_):
            ten[e, b] = ka[e, b] * (u[e + 1, b] - u[e, b]) + ca[e, b] * (v[e + 1, b] - v[e, b])
            tor[e, b] = kt[e, b] * (phi[e, b] - phi[e + 1, b]) + ct[e, b] * (om[e, b] - om[e + 1, b])
        if dyn:
            for b in range(nb_):
                nrm[e, b] = 0.5 * ds[e, b] * normal_force_c(ten[e, b], k_lat[e, b], k_hi[e, b], w_sin[e, b])
        else:
            for b in range(nb_):
                nrm[e, b] = 0.0


@nb.njit(cache=True, inline="always")
def _interior(g, nd, w, x, n, stribeck):
    """Every interior node of every string (``substep_c``'s interior loop, its wellbore friction included);
    ``stribeck`` False: v_S = 0 (a literal, so the exponential of the Stribeck decay is compiled out)."""
    v, om = nd.v, nd.om
    ten, tor, hl, nrm = w[WK.ten], w[WK.tor], w[WK.hl], w[WK.nrm]
    dt_m, dt_i, m_dt, j_dtr = w[WK.dt_m], w[WK.dt_i], w[WK.m_dt], w[WK.j_dtr]
    grav, cam, ctm, n_static, mu, r = g.grav, g.cam, g.ctm, g.n_static, g.mu, g.r
    v_tops, om_tops, sr, vs = x.v_top, x.om_top, x.sr, x.vs
    for k in range(1, n):
        for b in range(v.shape[1]):
            v_top, om_top = v_tops[b], om_tops[b]
            f = ten[k, b] - ten[k - 1, b] + grav[k, b] + hl[k, b] - cam[k, b] * (v[k, b] - v_top)
            t = tor[k - 1, b] - tor[k, b] - ctm[k, b] * (om[k, b] - om_top)
            vt = v[k, b] + dt_m[k, b] * f
            wt = om[k, b] + dt_i[k, b] * t
            c = n_static[k, b] + nrm[k - 1, b] + nrm[k, b]
            if c > 0.0:
                vsb = vs[b] if stribeck else 0.0
                vt, wt, _, _ = contact_friction_c(NodeMotion(v[k, b], om[k, b]), NodeMotion(vt, wt), mu[k, b] * c,
                                                  WallContact(sr[b], vsb, r[k, b]),
                                                  NodeInertia(dt_m[k, b], dt_i[k, b], m_dt[k, b], j_dtr[k, b]))  # fmt: skip
            v[k, b] = vt
            om[k, b] = wt


@nb.njit(cache=True, error_model="numpy")
def _bit_nodes(params, g, nd, surf, w, x, out, old, n):
    """The bit node of every string (``substep_c``): its wellbore friction, then the bit–rock law; (x_old, φ_old)
    into ``old``, WOB and TOB into ``out``. Every array is bound once, before the loop over the strings: the loop
    body touches only their elements. (With the arrays unpacked from their tuples inside the loop, each string's
    iteration made dozens of reference-count increments and decrements, and the bit nodes cost about as much as
    all the elements of the J-well's 134-element strings; benchmarks/bench_distributed.py.)"""
    u, v, phi, om = nd.u, nd.v, nd.phi, nd.om
    ten, tor, hl, nrm = w[WK.ten], w[WK.tor], w[WK.hl], w[WK.nrm]
    dt_m, dt_i, m_dt, j_dtr = w[WK.dt_m], w[WK.dt_i], w[WK.m_dt], w[WK.j_dtr]
    grav, cam, ctm, n_static, mu, r = g.grav, g.cam, g.ctm, g.n_static, g.mu, g.r
    v_tops, om_tops, eps, lo, pm, inv_h = x.v_top, x.om_top, x.eps, x.lo, x.pm, x.inv_h
    wob, tob = out.wob, out.tob
    for b in range(old.shape[1]):
        p = params[b]
        f = -ten[n - 1, b] + grav[n, b] + hl[n, b] - cam[n, b] * (v[n, b] - v_tops[b])
        t = tor[n - 1, b] - ctm[n, b] * (om[n, b] - om_tops[b])
        c = n_static[n, b] + nrm[n - 1, b]
        if c > 0.0:
            trial = NodeMotion(v[n, b] + dt_m[n, b] * f, om[n, b] + dt_i[n, b] * t)
            _, _, fa, tq = contact_friction_c(NodeMotion(v[n, b], om[n, b]), trial, mu[n, b] * c,
                                              WallContact(p.static_ratio, p.v_stribeck, r[n, b]),
                                              NodeInertia(dt_m[n, b], dt_i[n, b], m_dt[n, b], j_dtr[n, b]))  # fmt: skip
            f += fa
            t += tq
        x_old, ph_old = u[n, b], phi[n, b]
        d_n = x_old - surface_below(surf[b], lo[b], ph_old, pm[b], inv_h[b])  # paper eq. 20 (rock memory)
        v_new, om_new, wob[b], tob[b] = _bit_contact(
            p, eps[b], d_n, f, t, NodeMotion(v[n, b], om[n, b]), dt_m[n, b], dt_i[n, b]
        )
        v[n, b] = v_new
        om[n, b] = om_new
        old[0, b], old[1, b] = x_old, ph_old


@nb.njit(cache=True, error_model="numpy")
def _string_ends(params, g, nd, surf, x, out, old, hl, n):
    """After the nodes moved: each string's rock-surface memory carved by its bit (paper eq. 20, from the bit's
    (x_old, φ_old) in ``old``) and its top loads, ``distributed._top_loads`` (hook load and surface torque into
    ``out``); ``hl``: the hydraulic load row. Arrays bound before the loop, as in :func:`_bit_nodes`."""
    u, v, phi, om = nd.u, nd.v, nd.phi, nd.om
    ka, ca, kt, ct, n_static, r, mu, grav = g.ka, g.ca, g.kt, g.ct, g.n_static, g.r, g.mu, g.grav
    ds, k_lat, k_hi, w_sin = g.ds, g.k_lat, g.k_hi, g.w_sin
    v_tops, om_tops, lo, pm, h, inv_h = x.v_top, x.om_top, x.lo, x.pm, x.h, x.inv_h
    hook, torque = out.hook, out.torque
    for b in range(old.shape[1]):
        p = params[b]
        lo[b], pm[b] = write_surface(
            surf[b], lo[b], pm[b], old[1, b], old[0, b], phi[n, b], u[n, b], h[b], inv_h[b]
        )
        v_top, om_top = v_tops[b], om_tops[b]
        ten0 = ka[0, b] * (u[1, b] - u[0, b]) + ca[0, b] * (v[1, b] - v_top)
        tor0 = kt[0, b] * (phi[0, b] - phi[1, b]) + ct[0, b] * (om_top - om[1, b])
        c0 = n_static[0, b]
        if p.normal_mode == NF_DYNAMIC:
            c0 += 0.5 * ds[0, b] * normal_force_c(ten0, k_lat[0, b], k_hi[0, b], w_sin[0, b])
        fa0 = 0.0
        tq0 = 0.0
        if c0 > 0.0:
            r0 = r[0, b]
            sp = math.sqrt(v_top * v_top + r0 * r0 * om_top * om_top)
            if sp > 0.0:
                cap = mu[0, b] * c0
                fa0 = -cap * v_top / sp
                tq0 = -cap * r0 * r0 * om_top / sp
        hook[b] = ten0 + grav[0, b] + hl[0, b] + fa0 + p.block_weight
        torque[b] = tor0 - tq0


@nb.njit(cache=True, error_model="numpy")
def substep_soa_c(params, g, nd, surf, w, x, out, dt, flags):
    """Advance B strings of the same element count by one substep (module docstring).

    Args:
        params: (B,) DIST_PARAM_DTYPE records; g: :func:`transpose_grid` of their grid; nd: :class:`SoaNodes`;
        surf: rock-surface memories (B, n_cells); w: :func:`soa_work_c`'s rows; x: :class:`SoaIn` (its ``lo``,
        ``pm`` updated); out: :class:`SoaOut`, written; dt: substep [s]; flags: (dynamic normal force, any
        Stribeck velocity > 0), the same for all strings.
    """
    dyn, stribeck = flags
    u, v, phi, om = nd
    n = params[0].n_el
    nb_ = u.shape[1]
    v_top, om_top = x.v_top, x.om_top
    for b in range(nb_):
        v[0, b] = v_top[b]
        om[0, b] = om_top[b]
    _element_loads(g, nd, w, n, dyn)
    if stribeck:
        _interior(g, nd, w, x, n, True)
    else:
        _interior(g, nd, w, x, n, False)
    old = np.empty((2, nb_))
    _bit_nodes(params, g, nd, surf, w, x, out, old, n)
    for k in range(n + 1):
        for b in range(nb_):
            u[k, b] += dt * v[k, b]
            phi[k, b] += dt * om[k, b]
    _string_ends(params, g, nd, surf, x, out, old, w[WK.hl], n)


@nb.njit(cache=True, inline="always")
def soa_block(g, nd, surf, w, x, out, k):
    """Block ``k`` of the blocked arrays: its grid, C-contiguous (N + 1, block) node rows, memories, work rows,
    (block,) inputs and outputs (also the rig loop's, :mod:`drill_env.rig.loop_distributed_soa`)."""
    gb = DistGrid(g.ka[k], g.kt[k], g.ca[k], g.ct[k], g.ds[k], g.k_hi[k], g.k_lat[k], g.w_sin[k], g.m[k], g.j[k],
                  g.cam[k], g.ctm[k], g.grav[k], g.r[k], g.mu[k], g.n_static[k], g.h_len, g.h_do, g.h_dhole,
                  g.h_top, g.h_bot)  # fmt: skip
    ndb = SoaNodes(nd.u[k], nd.v[k], nd.phi[k], nd.om[k])
    xb = SoaIn(x.eps[k], x.v_top[k], x.om_top[k], x.lo[k], x.pm[k], x.h[k], x.inv_h[k], x.sr[k], x.vs[k])
    return gb, ndb, surf[k], w[k], xb, SoaOut(out.wob[k], out.tob[k], out.hook[k], out.torque[k])


@nb.njit(cache=True)
def run_soa_c(pp, grid, gt, state, inputs, dt, n_steps, flags):
    """:func:`~drill_env.physics.distributed.step_batch_distributed` without records on the SoA path: B strings of
    one element count by ``n_steps`` substeps with constant inputs, block by block of envs (they are independent);
    ``state``: (u, v, phi, omega, surf, rec) of a :class:`~drill_env.physics.distributed_state.DistributedState`,
    advanced in place; ``pp``: the (n_blocks, block) padded parameter records, ``gt``: :func:`transpose_grid`."""
    du, dv, dphi, dom, surf, rec = state
    b = du.shape[0]
    nblk, bw = pp.shape
    n = pp[0, 0].n_el
    w = np.empty((nblk, 8, n + 1, bw))
    h = np.empty((2, nblk * bw))
    soa_work_c(pp.ravel(), grid, inputs[:, 3].copy(), surf.shape[1], dt, w, h)
    nd = SoaNodes(np.empty((nblk, n + 1, bw)), np.empty((nblk, n + 1, bw)), np.empty((nblk, n + 1, bw)),
                  np.empty((nblk, n + 1, bw)))  # fmt: skip
    to_soa_c(du, nd.u)
    to_soa_c(dv, nd.v)
    to_soa_c(dphi, nd.phi)
    to_soa_c(dom, nd.om)
    sp = np.empty((nblk, bw, surf.shape[1]))
    e = np.empty((9, nblk, bw))
    x = SoaIn(e[0], e[1], e[2], e[3], e[4], e[5], e[6], e[7], e[8])
    out = SoaOut(np.empty((nblk, bw)), np.empty((nblk, bw)), np.empty((nblk, bw)), np.empty((nblk, bw)))
    for bp in range(nblk * bw):
        i = bp if bp < b else 0
        k, j = bp // bw, bp % bw
        sp[k, j] = surf[i]
        r = rec[i]
        x.eps[k, j], x.v_top[k, j], x.om_top[k, j] = inputs[i, 0], inputs[i, 1], inputs[i, 2]
        x.lo[k, j], x.pm[k, j], x.h[k, j], x.inv_h[k, j] = r.last_old, r.phi_max, h[0, bp], h[1, bp]
        x.sr[k, j], x.vs[k, j] = pp[k, j].static_ratio, pp[k, j].v_stribeck
        out.wob[k, j], out.tob[k, j], out.hook[k, j], out.torque[k, j] = (
            r.wob,
            r.tob,
            r.hookload,
            r.surface_torque,
        )
    for k in range(nblk):  # each block of envs runs all its substeps while its arrays are in cache
        gb, ndb, sb, wb, xb, ob = soa_block(gt, nd, sp, w, x, out, k)
        for _ in range(n_steps):
            substep_soa_c(pp[k], gb, ndb, sb, wb, xb, ob, dt, flags)
    from_soa_c(nd.u, du)
    from_soa_c(nd.v, dv)
    from_soa_c(nd.phi, dphi)
    from_soa_c(nd.om, dom)
    for i in range(b):
        k, j = i // bw, i % bw
        surf[i] = sp[k, j]
        r = rec[i]
        r.last_old, r.phi_max, r.wob, r.tob = x.lo[k, j], x.pm[k, j], out.wob[k, j], out.tob[k, j]
        r.hookload, r.surface_torque, r.elongation = out.hook[k, j], out.torque[k, j], du[i, n] - du[i, 0]


def soa_flags(params: np.ndarray) -> tuple[bool, bool] | None:
    """(dynamic normal force, Stribeck) of a batch for :func:`substep_soa_c`, or None when its strings differ in
    element count or normal-force mode (then the scalar path serves it)."""
    if params.size == 0 or np.any(params["n_el"] != params["n_el"][0]):
        return None
    modes = params["normal_mode"]
    if np.any(modes != modes[0]):
        return None
    return bool(modes[0] == NF_DYNAMIC), bool(np.any(params["v_stribeck"] > 0.0))
