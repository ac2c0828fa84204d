"""Distributed axial–torsional drill string: N lumped elements, wellbore friction, hydraulics, bit–rock law at the bit.

Equations (docs/physics.md §D.1, Aarsnes & van de Wouw 2019; lumped-element form of Simulator4nDOF), for node i between
elements i − 1 (above) and i (below), with element tension T_e = k_a,e (u_{e+1} − u_e) + c_a,e (v_{e+1} − v_e) and
transmitted torque M_e = k_t,e (φ_e − φ_{e+1}) + c_t,e (ω_e − ω_{e+1}):

    m_i v̇_i = T_i − T_{i−1} + w_b ΔTVD share + hydraulic share (eq. 6) − c_m,i (v_i − V_top) + f_a,i   (axial)
    J_i ω̇_i = M_{i−1} − M_i − c_t,i (ω_i − Ω_top) + τ_f,i                                       (torsional)

with (f_a, τ_f) the combined Coulomb wellbore friction with stick of :mod:`.wellbore_friction` (normal force from
the current element tensions, or the quasi-static profile), and at the bit node N, instead of the element below,
the bit–rock interface law with its state-dependent delay: the **same** functions as the lumped model
(:func:`~drill_env.physics.bitrock.interface_law`, the rock-surface memory :func:`~.bitrock.surface_below` /
:func:`~.bitrock.write_surface`) and the same Karnopp stick logic (docs/physics.md §A.2, §A.9). Top boundary: node 0
moves with the block velocity V_top and the top-drive speed Ω_top. Hook load = T_0 + the top node's weight,
hydraulic and friction loads (+ block weight), surface torque = M_0 + its friction torque,
both from the strain at the top, i.e. after the waves have travelled (docs/physics.md §D.3). Elongation as integrated
strain u_N − u_0 (§D.3).

Time stepping: semi-implicit (symplectic) Euler, forces from the positions and velocities at the start of the
substep, velocities first, then positions, as the lumped model. It is stable for dt below
:func:`~drill_env.physics.distributed_check.max_stable_dt_s` ≈ min Δs/c for the fastest (axial) wave
(Courant–Friedrichs–Lewy; Gershgorin bound on the chain including the bit's cutting stiffness and damping).

Public names: :func:`substep_c` (one string, one substep, compiled), :func:`advance_string_c` (one string, n substeps,
compiled: what an env kernel calls), :func:`step_batch_distributed` (batch kernel, serial or parallel),
:data:`REC_FIELDS`, :class:`SubstepOut`.
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import Any, NamedTuple

import numba as nb
import numpy as np

from drill_env.physics.bitrock import interface_law, surface_below, write_surface
from drill_env.physics.distributed_params import NF_DYNAMIC
from drill_env.physics.distributed_state import DistGrid, DistributedState
from drill_env.physics.hydraulics import annular_flow_c, hydraulic_load_c
from drill_env.physics.wellbore_friction import (
    NodeInertia,
    NodeMotion,
    WallContact,
    contact_friction_c,
    normal_force_c,
)

REC_FIELDS = ("x", "v", "phi", "omega", "wob", "tob", "hookload", "surface_torque", "elongation", "u_top",
              "theta_top")  # fmt: skip


class SubstepOut(NamedTuple):
    """What one substep returns (besides the node arrays it advances in place)."""

    x: float  # [m] bit position u_N
    v: float  # [m/s] bit velocity
    phi: float  # [rad] bit angle
    omega: float  # [rad/s] bit angular velocity
    wob: float  # [N] weight on bit (downhole)
    tob: float  # [N·m] torque on bit
    hookload: float  # [N] at the top, from the top element's strain
    surface_torque: float  # [N·m] at the top drive
    elongation: float  # [m] u_N − u_0
    u_top: float  # [m]
    theta_top: float  # [rad]
    last_old: float  # [m] rock-surface memory: previous-pass value of the newest node
    phi_max: float  # [rad] rock-surface memory frontier


# rows of one string's work array (8, N + 1) of a kernel call: the node hydraulic loads for the pump rate, scratch
# of the substep (element tension, transmitted torque, half-element contact force; N used), and the per-node
# constants for the substep dt, hoisted out of the substeps (dt/m, dt/J, m/dt, J/(dt r))
WK: Any = namedtuple("WorkRows", "hl ten tor nrm dt_m dt_i m_dt j_dtr")(*range(8))


@nb.njit(cache=True)
def node_consts_c(g: DistGrid, i: int, dt: float, w: np.ndarray) -> None:
    """The per-node constants of string ``i`` for substep ``dt`` into the rows ``dt_m``, ``dt_i``, ``m_dt``,
    ``j_dtr`` of its work array ``w`` (nodes 0..w.shape[1] − 1)."""
    for k in range(w.shape[1]):
        w[WK.dt_m, k] = dt / g.m[i, k]
        w[WK.dt_i, k] = dt / g.j[i, k]
        w[WK.m_dt, k] = g.m[i, k] / dt
        w[WK.j_dtr, k] = g.j[i, k] / (dt * g.r[i, k])


@nb.njit(cache=True)
def node_hydraulic_loads_c(p, g: DistGrid, i: int, q: float, out: np.ndarray) -> None:
    """Node shares of the eq. 6 load (A_o p_q − π d_o τ_0) Δs of string ``i`` at pump rate ``q``, into ``out``."""
    out[:] = 0.0
    for k in range(p.n_hyd):
        gr, tau = annular_flow_c(q, g.h_dhole[i, k], g.h_do[i, k], p.rho_mud, p.rheo_model, p.pv, p.yp,
                                 p.flow_index, p.consistency)  # fmt: skip
        load = hydraulic_load_c(gr, tau, g.h_do[i, k]) * g.h_len[i, k]
        out[g.h_top[i, k]] += 0.5 * load
        out[g.h_bot[i, k]] += 0.5 * load


@nb.njit(cache=True, inline="always")
def _bit_contact(p, eps, d_n, f_drive, t_drive, now, dt_m, dt_i):
    """Bit node: the lumped model's Karnopp logic (lumped.substep) with the drive force/torque of the string, at the
    per-blade depth of cut ``d_n``, from the bit's :class:`~.wellbore_friction.NodeMotion` ``now``."""
    v, om = now.v, now.om
    wc, tc, wf, tf = interface_law(d_n, eps, p.bit)
    contact = d_n > 0.0
    if contact:
        om_free = om + dt_i * (t_drive - tc - tf)
        if om_free > 0.0:
            om_new = om_free
            tob = tc + tf
        else:
            om_new = 0.0
            tob = t_drive + om / dt_i
    else:
        om_new = om + dt_i * t_drive
        tob = 0.0
    if contact and om_new > 0.0:
        v_free = v + dt_m * (f_drive - wc - wf)
        if v_free >= 0.0:
            v_new = v_free
            wob = wc + wf
        else:
            v_nf = v + dt_m * (f_drive - wc)
            if v_nf <= 0.0:
                v_new = v_nf
                wob = wc
            else:
                v_new = 0.0
                wob = f_drive + v / dt_m
    elif contact:
        v_try = v + dt_m * f_drive
        if v_try > 0.0:
            v_new = 0.0
            wob = f_drive + v / dt_m
        else:
            v_new = v_try
            wob = 0.0
    else:
        v_new = v + dt_m * f_drive
        wob = 0.0
    return v_new, om_new, wob, tob


class StringNodes(NamedTuple):
    """One string's node rows (length ≥ N + 1: u, v, φ, ω) and its rock-surface memory ``surf``, advanced in place."""

    u: np.ndarray  # [m]
    v: np.ndarray  # [m/s]
    phi: np.ndarray  # [rad]
    om: np.ndarray  # [rad/s]
    surf: np.ndarray  # [m]


class SubstepIn(NamedTuple):
    """The inputs of one substep: ε, the top boundary (block velocity, top-drive speed), the memory frontier, the
    substep and the rock-surface memory's node spacing and its inverse."""

    eps: float  # [Pa]
    v_top: float  # [m/s]
    om_top: float  # [rad/s]
    last_old: float  # [m]
    phi_max: float  # [rad]
    dt: float  # [s]
    h: float  # [rad]
    inv_h: float  # [1/rad]


@nb.njit(cache=True, inline="always")
def _node_inertia(w, k):
    return NodeInertia(w[WK.dt_m, k], w[WK.dt_i, k], w[WK.m_dt, k], w[WK.j_dtr, k])


@nb.njit(cache=True, error_model="numpy")
def substep_c(p, g: DistGrid, i: int, u, v, phi, om, surf, w, x) -> SubstepOut:
    """Advance string ``i`` by one substep: its node rows ``u, v, phi, om`` (length N + 1) and memory ``surf`` in
    place (the arrays are passed one by one: unpacked from a tuple at each substep they would cost a reference
    count each).

    Args:
        p: the string's DIST_PARAM_DTYPE record. g: the batch's :class:`DistGrid`; i: the string's row.
        w: the string's work array (8, N + 1), rows :data:`WK` (:func:`work_c`); x: :class:`SubstepIn`.
    """
    v_top, om_top, dt = x.v_top, x.om_top, x.dt
    n = p.n_el
    v[0] = v_top
    om[0] = om_top
    dyn = p.normal_mode == NF_DYNAMIC
    for e in range(n):
        w[WK.ten, e] = g.ka[i, e] * (u[e + 1] - u[e]) + g.ca[i, e] * (v[e + 1] - v[e])
        w[WK.tor, e] = g.kt[i, e] * (phi[e] - phi[e + 1]) + g.ct[i, e] * (om[e] - om[e + 1])
        if dyn:
            w[WK.nrm, e] = (
                0.5 * g.ds[i, e] * normal_force_c(w[WK.ten, e], g.k_lat[i, e], g.k_hi[i, e], g.w_sin[i, e])
            )
        else:
            w[WK.nrm, e] = 0.0
    sr = p.static_ratio
    vs = p.v_stribeck
    # interior nodes
    for k in range(1, n):
        f = w[WK.ten, k] - w[WK.ten, k - 1] + g.grav[i, k] + w[WK.hl, k] - g.cam[i, k] * (v[k] - v_top)
        t = w[WK.tor, k - 1] - w[WK.tor, k] - g.ctm[i, k] * (om[k] - om_top)
        vt = v[k] + w[WK.dt_m, k] * f
        wt = om[k] + w[WK.dt_i, k] * t
        c = g.n_static[i, k] + w[WK.nrm, k - 1] + w[WK.nrm, k]
        if c > 0.0:
            vt, wt, _, _ = contact_friction_c(NodeMotion(v[k], om[k]), NodeMotion(vt, wt), g.mu[i, k] * c,
                                              WallContact(sr, vs, g.r[i, k]), _node_inertia(w, k))  # fmt: skip
        v[k] = vt
        om[k] = wt
    # bit node: wellbore friction of its share (operator split), then the bit–rock law with Karnopp stick
    f = -w[WK.ten, n - 1] + g.grav[i, n] + w[WK.hl, n] - g.cam[i, n] * (v[n] - v_top)
    t = w[WK.tor, n - 1] - g.ctm[i, n] * (om[n] - om_top)
    c = g.n_static[i, n] + w[WK.nrm, n - 1]
    if c > 0.0:
        trial = NodeMotion(v[n] + w[WK.dt_m, n] * f, om[n] + w[WK.dt_i, n] * t)
        _, _, fa, tq = contact_friction_c(NodeMotion(v[n], om[n]), trial, g.mu[i, n] * c,
                                          WallContact(sr, vs, g.r[i, n]), _node_inertia(w, n))  # fmt: skip
        f += fa
        t += tq
    x_old, ph_old = u[n], phi[n]
    d_n = x_old - surface_below(surf, x.last_old, ph_old, x.phi_max, x.inv_h)  # paper eq. 20 (rock memory)
    v_new, om_new, wob, tob = _bit_contact(
        p, x.eps, d_n, f, t, NodeMotion(v[n], om[n]), w[WK.dt_m, n], w[WK.dt_i, n]
    )
    v[n] = v_new
    om[n] = om_new
    for k in range(n + 1):
        u[k] += dt * v[k]
        phi[k] += dt * om[k]
    last_old, phi_max = write_surface(surf, x.last_old, x.phi_max, ph_old, x_old, phi[n], u[n], x.h, x.inv_h)
    hook, torque = _top_loads(p, g, i, u, v, phi, om, w[WK.hl, 0], v_top, om_top)
    return SubstepOut(u[n], v[n], phi[n], om[n], wob, tob, hook, torque, u[n] - u[0], u[0], phi[0], last_old,
                      phi_max)  # fmt: skip


@nb.njit(cache=True, inline="always")
def _top_loads(p, g, i, u, v, phi, om, hl0, v_top, om_top):
    """(hook load [N], surface torque [N·m]) at the end of a substep: the rig's view, the top element's strain plus
    the top node's own loads (docs/physics.md §D.3); ``hl0`` the top node's hydraulic load."""
    ten0 = g.ka[i, 0] * (u[1] - u[0]) + g.ca[i, 0] * (v[1] - v_top)
    tor0 = g.kt[i, 0] * (phi[0] - phi[1]) + g.ct[i, 0] * (om_top - om[1])
    c0 = g.n_static[i, 0]
    if p.normal_mode == NF_DYNAMIC:
        c0 += 0.5 * g.ds[i, 0] * normal_force_c(ten0, g.k_lat[i, 0], g.k_hi[i, 0], g.w_sin[i, 0])
    fa0 = 0.0
    tq0 = 0.0
    if c0 > 0.0:
        r0 = g.r[i, 0]
        sp = math.sqrt(v_top * v_top + r0 * r0 * om_top * om_top)
        if sp > 0.0:
            cap = g.mu[i, 0] * c0
            fa0 = -cap * v_top / sp
            tq0 = -cap * r0 * r0 * om_top / sp
    hook = (
        ten0 + g.grav[i, 0] + hl0 + fa0 + p.block_weight
    )  # the top node moves with the rig: no damping load
    torque = tor0 - tq0
    return hook, torque


@nb.njit(cache=True, inline="always")
def work_c(p, g: DistGrid, i: int, n_cells: int, q: float, dt: float):
    """(work array (8, N + 1), (h, 1/h)) of string ``i`` at pump rate ``q`` and substep ``dt`` for a memory of
    ``n_cells`` nodes: what :func:`substep_c` needs besides the state, built once per kernel call."""
    n = p.n_el
    w = np.empty((8, n + 1))
    node_hydraulic_loads_c(p, g, i, q, w[WK.hl])
    node_consts_c(g, i, dt, w)
    inv_h = p.bit.n_blades * n_cells / (2.0 * math.pi)
    return w, (1.0 / inv_h, inv_h)


class RunInputs(NamedTuple):
    """Constant inputs of :func:`advance_string_c`: ε [Pa], block velocity [m/s], top-drive speed [rad/s], pump rate
    [m³/s], substep [s], substeps, and every how many substeps to record (0: none)."""

    eps: float
    v_top: float
    om_top: float
    q: float
    dt: float
    n_steps: int
    record_every: int


@nb.njit(cache=True, inline="always")
def _record(rk, out):
    """One row of :data:`REC_FIELDS` from a :class:`SubstepOut`."""
    rk[0], rk[1], rk[2], rk[3], rk[4], rk[5] = out.x, out.v, out.phi, out.omega, out.wob, out.tob
    rk[6], rk[7], rk[8] = out.hookload, out.surface_torque, out.elongation
    rk[9], rk[10] = out.u_top, out.theta_top


@nb.njit(cache=True)
def advance_string_c(p, g: DistGrid, i: int, nodes, srec, x, rec) -> SubstepOut:
    """Advance string ``i`` by ``x.n_steps`` substeps with constant inputs: the call an env kernel makes per string.

    Args:
        p: DIST_PARAM_DTYPE record of the string; g: the batch :class:`DistGrid`; i: the string's row in it.
        nodes: the string's :class:`StringNodes`, advanced in place.
        srec: its DIST_STATE_DTYPE record (memory frontier in, last outputs out).
        x: :class:`RunInputs`; rec: every ``x.record_every``-th substep's outputs (K, 11).

    Returns:
        the last substep's :class:`SubstepOut`.
    """
    u, v, phi, om, surf = nodes  # once per call: arrays, passed on one by one
    n = p.n_el
    w, (h, inv_h) = work_c(p, g, i, surf.shape[0], x.q, x.dt)
    lo, pm = srec.last_old, srec.phi_max
    out = SubstepOut(u[n], v[n], phi[n], om[n], srec.wob, srec.tob, srec.hookload, srec.surface_torque,
                     srec.elongation, u[0], phi[0], lo, pm)  # fmt: skip
    n_rec = rec.shape[0]
    k = 0
    cnt = 0
    for _ in range(x.n_steps):
        out = substep_c(
            p, g, i, u, v, phi, om, surf, w, SubstepIn(x.eps, x.v_top, x.om_top, lo, pm, x.dt, h, inv_h)
        )
        lo, pm = out.last_old, out.phi_max
        if x.record_every > 0:
            cnt += 1
            if cnt == x.record_every:
                cnt = 0
                if k < n_rec:
                    _record(rec[k], out)
                    k += 1
    srec.last_old, srec.phi_max, srec.wob, srec.tob = lo, pm, out.wob, out.tob
    srec.hookload, srec.surface_torque, srec.elongation = out.hookload, out.surface_torque, out.elongation
    return out


def _make_run_batch(parallel: bool):
    @nb.njit(cache=True, parallel=parallel)
    def run_batch(params, g, state, inputs, x, rec):
        """Advance B strings (``state``: u, v, phi, omega, surf, rec of a DistributedState; ``inputs``: (B, 4) ε,
        V_top, Ω_top, q per string; ``x``: the shared :class:`RunInputs`), one thread per string when parallel
        (strings are independent; results equal the serial kernel's)."""
        if parallel:  # read here so that the variants' cache keys differ (numba keys a closure by its cells)
            pass
        du, dv, dphi, dom, dsurf, drec = state
        for i in nb.prange(du.shape[0]):
            xi = RunInputs(
                inputs[i, 0], inputs[i, 1], inputs[i, 2], inputs[i, 3], x.dt, x.n_steps, x.record_every
            )
            nodes = StringNodes(du[i], dv[i], dphi[i], dom[i], dsurf[i])
            advance_string_c(params[i], g, i, nodes, drec[i], xi, rec[i])

    return run_batch


RUN_BATCH = {par: _make_run_batch(par) for par in (False, True)}


def step_batch_distributed(
    state: DistributedState,
    params: np.ndarray,
    grid: DistGrid,
    *,
    rock_energy_pa: np.ndarray,
    top_speed_m_per_s: np.ndarray,
    rotary_speed_rad_per_s: np.ndarray,
    dt_s: float,
    n_steps: int,
    pump_rate_m3_per_s: np.ndarray | None = None,
    record_every: int = 0,
    parallel: bool = False,
    soa: bool | None = None,
) -> np.ndarray:
    """Advance ``state`` in place by ``n_steps`` substeps with constant inputs per string (the batch kernel).

    Args:
        state: :class:`~drill_env.physics.distributed_state.DistributedState`, modified in place.
        params, grid: from :func:`~drill_env.physics.distributed_state.stack_models`.
        rock_energy_pa: ε per string. # [Pa]
        top_speed_m_per_s: block velocity V_top per string. # [m/s]
        rotary_speed_rad_per_s: top-drive speed Ω_top per string. # [rad/s]
        dt_s: substep, inside :func:`~drill_env.physics.distributed_check.check_dt`'s range. # [s]
        n_steps: substeps.
        pump_rate_m3_per_s: pump rate per string (default 0). # [m³/s]
        record_every: record every k-th substep (0: none).
        parallel: one thread per string (numba ``prange``); same results as serial.
        soa: the batch laid out env-innermost (:mod:`~drill_env.physics.distributed_soa`, bit for bit the same
            results): None (default) where it applies and pays (B ≥ ``distributed_soa.MIN_BATCH``, no records,
            serial, one element count; smaller batches are faster on the scalar path,
            benchmarks/bench_distributed.py), False never, True wherever it applies.

    Returns:
        records (B, n_steps // record_every, 11) in the order of :data:`REC_FIELDS`.
    """
    b = state.n
    n_rec = n_steps // record_every if record_every > 0 else 0
    rec = np.empty((b, n_rec, len(REC_FIELDS)))
    q = (
        np.zeros(b)
        if pump_rate_m3_per_s is None
        else np.ascontiguousarray(pump_rate_m3_per_s, dtype=np.float64)
    )

    def arr(a: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(np.broadcast_to(a, (b,)), dtype=np.float64)

    inputs = np.stack(
        [arr(rock_energy_pa), arr(top_speed_m_per_s), arr(rotary_speed_rad_per_s), arr(q)], axis=1
    )
    st = (state.u, state.v, state.phi, state.omega, state.surf, state.rec)
    from drill_env.physics import distributed_soa as sa

    auto = soa is None and b >= sa.MIN_BATCH
    if (
        (auto or soa) and record_every == 0 and not parallel
    ):  # the batch laid out env-innermost (same results)
        flags = sa.soa_flags(params)
        if flags is not None:
            bw = sa.block_width(b)
            pp = params[sa.pad_index(b, bw)].reshape(-1, bw)
            sa.run_soa_c(pp, grid, sa.transpose_grid(grid, bw), st, inputs, float(dt_s), int(n_steps), flags)
            return rec
    x = RunInputs(0.0, 0.0, 0.0, 0.0, float(dt_s), int(n_steps), int(record_every))
    RUN_BATCH[bool(parallel)](params, grid, st, inputs, x, rec)
    return rec
