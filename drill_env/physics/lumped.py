"""Lumped axial–torsional drill string with bit–rock interaction and state-dependent delay (paper eqs. 14–21).

Spring-driven form (docs/physics.md §A.1, relative damping), top boundary moved by the rig:

    M Ẍ + C_a (Ẋ − V_top) + K_a (X − U_top) = W_s − W          (paper eq. 14)
    I Φ̈ + C_t (Φ̇ − Ω_top) + K_t (Φ − Θ_top) = −T              (paper eq. 15)

or the WOB-controlled RGD form M Ẍ = W_0 − W (``axial_mode="wob"``). Sign convention: X positive downward, Φ
positive in the drilling direction, W and T positive when they resist motion. The hook load of the lumped string is
K_a (X − U_top) + C_a (Ẋ − V_top), equal to W_s − W in steady state.

Integrator: semi-implicit (symplectic) Euler with a Moreau/Karnopp treatment of the set-valued contact laws
(docs/physics.md §A.2, §A.9): the bit sticks torsionally (Φ̇ = 0, and it is then held axially too) while the driving
torque cannot overcome T_c + T_f; the axial friction g_a ∈ [0, 1] takes the value that stops the bit when Ẋ would
cross zero; d_n ≤ 0 (bounce / off bottom) gives W = T = 0. The delay is the rock-surface memory of
:mod:`drill_env.physics.bitrock`.

Named parameters and state (:mod:`.lumped_state`): a kernel reads ``p.ka``, ``s.x``; the substep is a pure function
of a :class:`~.lumped_state.StringState` returning the next one. State of a batch of B strings is a
:class:`LumpedState`; :func:`step_batch` advances it in place by n substeps with a compiled kernel (numba,
``cache=True``), so one string is the batch of size one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numba as nb
import numpy as np

from drill_env.params import LumpedModel, paper_table2
from drill_env.physics.bitrock import interface_law, surface_below, write_surface
from drill_env.physics.lumped_state import (
    AXIAL_SPRING,
    N_CELLS_DEFAULT,
    PARAM_DTYPE,
    STATE_DTYPE,
    LumpedState,
    StringState,
    load_state,
    pack_params,
    set_steady_state,
    store_state,
)

__all__ = [
    "N_CELLS_DEFAULT",
    "PARAM_DTYPE",
    "REC_DTYPE",
    "SCHEDULE_DTYPE",
    "STATE_DTYPE",
    "LumpedResult",
    "LumpedState",
    "StringState",
    "check_dt",
    "max_stable_dt_s",
    "pack_params",
    "run_schedule",
    "set_steady_state",
    "simulate_lumped",
    "step_batch",
    "substep",
    "substep_consts",
]


def max_stable_dt_s(model: LumpedModel, rock_energy_pa: float, max_rotary_speed_rad_per_s: float) -> float:
    """Largest dt the explicit integrator can hold for this model (see :func:`check_dt`)."""
    s, b = model.string, model.bit
    k_w = b.n_blades * b.zeta * rock_energy_pa * b.radius_m  # axial cutting stiffness [N/m]
    w_ax = math.sqrt((s.axial_stiffness_n_per_m + k_w) / s.mass_kg)  # axial mode stiffened by cutting
    w_to = math.sqrt(s.torsional_stiffness_nm_per_rad / s.inertia_kg_m2)
    w_max = max(w_ax, w_to)
    dt_stab = 0.5 / w_max  # ω·dt ≤ 0.5 keeps the symplectic Euler scheme well inside its limit of 2
    dt_sector = 0.5 * b.sector_rad / max(max_rotary_speed_rad_per_s, 1e-9)  # rotate < half a sector per step
    return min(dt_stab, dt_sector)


def check_dt(
    dt_s: float, model: LumpedModel, rock_energy_pa: float, max_rotary_speed_rad_per_s: float
) -> None:
    """Raise ``ValueError`` if ``dt_s`` is outside (0, max_stable_dt_s]."""
    if not (math.isfinite(dt_s) and dt_s > 0.0):
        raise ValueError(f"dt_s must be a finite number > 0 s, got {dt_s!r}")
    dt_max = max_stable_dt_s(model, rock_energy_pa, max_rotary_speed_rad_per_s)
    if dt_s > dt_max:
        raise ValueError(
            f"dt_s = {dt_s:g} s is more than the integrator can hold for this model: allowed range (0, {dt_max:.4g}] s "
            f"(ε = {rock_energy_pa:g} Pa, rotary speed up to {max_rotary_speed_rad_per_s:g} rad/s)"
        )


class SubstepConsts(NamedTuple):
    """Per-string constants of :func:`substep`, computed once per kernel call (not per substep)."""

    dt_m: float  # [s/kg] dt / M
    dt_i: float  # [s/(kg·m²)] dt / I
    h: float  # [rad] node spacing of the rock-surface memory, 2π/(n n_cells)
    inv_h: float  # [1/rad]


@nb.njit(cache=True, inline="always")
def substep_consts(p, n_cells, dt):
    """:class:`SubstepConsts` of the parameter record ``p`` for a memory of ``n_cells`` nodes and substep ``dt``."""
    inv_h = p.bit.n_blades * n_cells / (2.0 * math.pi)
    return SubstepConsts(dt / p.m, dt / p.inertia, 1.0 / inv_h, inv_h)


@nb.njit(cache=True, inline="always")
def substep(p, c, eps, v_top, om_top, wob_applied, s, surf, dt):
    """One semi-implicit Euler substep of one string (paper eqs. 14–21): the next :class:`StringState`.

    Args:
        p: :data:`PARAM_DTYPE` record; c: :func:`substep_consts`; eps: ε [Pa]; v_top: block velocity [m/s];
        om_top: top-drive speed [rad/s]; wob_applied: W_0 of the WOB-controlled form [N]; s: the state;
        surf: the string's rock-surface memory (written in place); dt: substep [s].
    """
    x, v, phi, om = s.x, s.v, s.phi, s.omega
    # depth of cut per blade, d_n = X − S(Φ) (paper eq. 20, rock-surface memory)
    d_n = x - surface_below(surf, s.last_old, phi, s.phi_max, c.inv_h)
    wc, tc, wf, tf = interface_law(d_n, eps, p.bit)
    contact = d_n > 0.0
    # torsional balance (paper eq. 15) with Karnopp stick
    t_drive = p.kt * (s.theta_top - phi) + p.ct * (om_top - om)
    if contact:
        om_free = om + c.dt_i * (t_drive - tc - tf)
        if om_free > 0.0:
            om_new = om_free
            tob = tc + tf
        else:
            om_new = 0.0
            tob = t_drive + om / c.dt_i  # reaction torque that holds the bit (≤ T_c + T_f)
    else:
        om_new = om + c.dt_i * t_drive
        tob = 0.0
    # axial balance (paper eq. 14 or the RGD form)
    if p.axial_mode == AXIAL_SPRING:
        f_drive = p.ws - p.ka * (x - s.u_top) - p.ca * (v - v_top)
    else:
        f_drive = wob_applied
    if contact and om_new > 0.0:
        v_free = v + c.dt_m * (f_drive - wc - wf)
        if v_free >= 0.0:
            v_new = v_free
            wob = wc + wf
        else:
            v_nf = v + c.dt_m * (f_drive - wc)
            if v_nf <= 0.0:
                v_new = v_nf  # lifting off the wear flats: g_a = 0
                wob = wc
            else:
                v_new = 0.0  # g_a in (0, 1): friction holds the bit
                wob = f_drive + v / c.dt_m
    elif contact:
        v_try = v + c.dt_m * f_drive
        if v_try > 0.0:
            v_new = 0.0  # stuck: the rock holds the bit axially too
            wob = f_drive + v / c.dt_m
        else:
            v_new = v_try
            wob = 0.0
    else:
        v_new = v + c.dt_m * f_drive
        wob = 0.0
    x_new = x + dt * v_new
    phi_new = phi + dt * om_new
    last_old, phi_max = write_surface(surf, s.last_old, s.phi_max, phi, x, phi_new, x_new, c.h, c.inv_h)
    return StringState(
        x_new,
        v_new,
        phi_new,
        om_new,
        s.u_top + dt * v_top,
        s.theta_top + dt * om_top,
        last_old,
        phi_max,
        wob,
        tob,
    )


REC_FIELDS = ("x", "v", "phi", "omega", "wob", "tob", "u_top", "theta_top")
REC_DTYPE = np.dtype([(f, "f8") for f in REC_FIELDS], align=True)  # a recorded sample (units: LumpedState)
SCHEDULE_FIELDS = (*REC_FIELDS, "v_mean")
SCHEDULE_DTYPE = np.dtype(
    [(f, "f8") for f in SCHEDULE_FIELDS], align=True
)  # + interval-mean bit velocity [m/s]


@nb.njit(cache=True, inline="always")
def _record(r, s):
    r.x, r.v, r.phi, r.omega, r.wob, r.tob, r.u_top, r.theta_top = (
        s.x, s.v, s.phi, s.omega, s.wob, s.tob, s.u_top, s.theta_top
    )  # fmt: skip


@nb.njit(cache=True, error_model="numpy")
def _run_batch(params, inputs, states, surf, steps, rec):
    """Advance B independent strings by ``n_steps`` substeps with ``inputs`` (B, 4) = (ε [Pa], V_top [m/s], Ω_top
    [rad/s], W_0 [N]) per string and ``steps`` = (dt [s], n_steps, record_every); after every
    ``record_every``-th substep write a sample into ``rec`` (B, n_steps // record_every) of REC_DTYPE (0: none)."""
    dt, n_steps, record_every = steps
    n_rec = rec.shape[1]
    for i in range(states.shape[0]):
        p = params[i]
        srf = surf[i]
        c = substep_consts(p, srf.shape[0], dt)
        e, vt, ot, wa = inputs[i, 0], inputs[i, 1], inputs[i, 2], inputs[i, 3]
        s = load_state(states[i])
        done = 0
        if record_every > 0:
            for k in range(n_rec):
                for _ in range(record_every):
                    s = substep(p, c, e, vt, ot, wa, s, srf, dt)
                _record(rec[i, k], s)
            done = n_rec * record_every
        for _ in range(n_steps - done):
            s = substep(p, c, e, vt, ot, wa, s, srf, dt)
        store_state(states[i], s)


def _f64(a: np.ndarray | float) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


def step_batch(
    state: LumpedState,
    params: np.ndarray,
    *,
    rock_energy_pa: np.ndarray,
    top_speed_m_per_s: np.ndarray,
    rotary_speed_rad_per_s: np.ndarray,
    dt_s: float,
    n_steps: int,
    wob_applied_n: np.ndarray | None = None,
    record_every: int = 0,
) -> np.ndarray:
    """Advance ``state`` in place by ``n_steps`` substeps with constant top speeds and ε per string.

    Args:
        state: batch state, modified in place.
        params: :data:`PARAM_DTYPE` records, shape (B,) (e.g. ``np.repeat(pack_params(model)[None], B)``).
        rock_energy_pa: ε per string, shape (B,). # [Pa]
        top_speed_m_per_s: block velocity V_top per string. # [m/s]
        rotary_speed_rad_per_s: top-drive speed Ω_top per string. # [rad/s]
        dt_s: substep. # [s]
        n_steps: number of substeps.
        wob_applied_n: W_0 for strings in ``axial_mode="wob"``. # [N]
        record_every: record every k-th substep (0: none).

    Returns:
        samples of shape (B, n_steps // record_every) of :data:`REC_DTYPE` (``rec["wob"]`` …).
    """
    b = state.n
    params = np.asarray(params)
    if params.dtype != PARAM_DTYPE or params.shape != (b,):
        raise ValueError(
            f"params must be {b} PARAM_DTYPE records (pack_params), got {params.dtype} {params.shape}"
        )
    n_rec = n_steps // record_every if record_every > 0 else 0
    rec = np.empty((b, n_rec), REC_DTYPE)
    wa = np.zeros(b) if wob_applied_n is None else _f64(wob_applied_n)
    inputs = np.empty((b, 4))
    inputs[:, 0], inputs[:, 1], inputs[:, 2], inputs[:, 3] = (
        _f64(rock_energy_pa), _f64(top_speed_m_per_s), _f64(rotary_speed_rad_per_s), wa
    )  # fmt: skip
    _run_batch(params, inputs, state.rec, state.surf, (float(dt_s), int(n_steps), int(record_every)), rec)
    return rec


@dataclass(frozen=True)
class LumpedResult:
    """Time series of :func:`simulate_lumped`; all arrays have the same length (sample 0 is the initial state)."""

    t: np.ndarray  # [s]
    x: np.ndarray  # [m] bit position, downward
    v: np.ndarray  # [m/s]
    phi: np.ndarray  # [rad]
    omega: np.ndarray  # [rad/s]
    wob: np.ndarray  # [N]
    tob: np.ndarray  # [N·m]
    u_top: np.ndarray  # [m]
    theta_top: np.ndarray  # [rad]
    steady: dict[str, float]  # steady state of docs/physics.md §A.4 (i) for the imposed speeds
    params: LumpedModel

    @property
    def hookload_n(self) -> np.ndarray:
        """Lumped hook load K_a (X − U_top) + C_a (Ẋ − V_top). # [N]"""
        s = self.params.string
        v_top = np.gradient(self.u_top, self.t) if self.t.size > 1 else np.zeros_like(self.t)
        return s.axial_stiffness_n_per_m * (self.x - self.u_top) + s.axial_damping_n_s_per_m * (
            self.v - v_top
        )

    @property
    def stick_fraction(self) -> float:
        """Fraction of samples with the bit stuck (Φ̇ = 0)."""
        return float(np.mean(self.omega <= 0.0))


def _check_simulate(
    duration_s: float, top_speed: float, rotary_speed: float, rock_energy: float, kick: float
) -> None:
    for name, val, lo in (("duration_s", duration_s, 0.0), ("rotary_speed_rad_per_s", rotary_speed, 0.0),
                          ("rock_energy_pa", rock_energy, 0.0)):  # fmt: skip
        if not (math.isfinite(val) and val > lo):
            raise ValueError(f"{name} must be finite and > {lo:g}, got {val!r}")
    if not (math.isfinite(top_speed) and top_speed >= 0.0):
        raise ValueError(f"top_speed_m_per_s must be finite and >= 0 m/s, got {top_speed!r}")
    if not math.isfinite(kick) or abs(kick) > 1.0:
        raise ValueError(f"axial_kick_m must be finite and in [-1, 1] m, got {kick!r}")


def simulate_lumped(
    *,
    duration_s: float,
    dt_s: float,
    top_speed_m_per_s: float,
    rotary_speed_rad_per_s: float,
    rock_energy_pa: float,
    axial_kick_m: float = 0.0,
    params: LumpedModel | None = None,
    record_every: int = 1,
    n_cells: int = N_CELLS_DEFAULT,
) -> LumpedResult:
    """Simulate one string from the steady state for the imposed top speeds plus an axial kick.

    Args:
        duration_s: simulated time. # [s]
        dt_s: substep (must be inside the range :func:`check_dt` allows). # [s]
        top_speed_m_per_s: V0, block velocity (for ``axial_mode="wob"`` only the initial steady state uses it). # [m/s]
        rotary_speed_rad_per_s: Ω0, top-drive speed. # [rad/s]
        rock_energy_pa: ε, intrinsic specific energy (> 0). # [Pa]
        axial_kick_m: initial axial displacement added to the steady state. # [m]
        params: the model; ``None`` is the paper's Table 2 preset (:func:`~drill_env.params.paper_table2`).
        record_every: keep every k-th substep.
        n_cells: nodes of the rock-surface memory per blade sector.

    Returns:
        :class:`LumpedResult` with equal-length arrays ``t, x, v, phi, omega, wob, tob``.
    """
    model = paper_table2() if params is None else params
    if not isinstance(model, LumpedModel):
        raise ValueError(f"params must be a LumpedModel or None, got {type(model).__name__}")
    _check_simulate(duration_s, top_speed_m_per_s, rotary_speed_rad_per_s, rock_energy_pa, axial_kick_m)
    if not (isinstance(n_cells, int) and 8 <= n_cells <= 1 << 16):
        raise ValueError(f"n_cells must be an integer in [8, 65536], got {n_cells!r}")
    if not (isinstance(record_every, int) and record_every >= 1):
        raise ValueError(f"record_every must be an integer >= 1, got {record_every!r}")
    check_dt(dt_s, model, rock_energy_pa, 4.0 * rotary_speed_rad_per_s)
    n_steps = int(round(duration_s / dt_s))
    state = LumpedState.zeros(1, n_cells)
    row = pack_params(model)
    ss = set_steady_state(
        state, 0, row, top_speed_m_per_s=top_speed_m_per_s, rotary_speed_rad_per_s=rotary_speed_rad_per_s,
        rock_energy_pa=rock_energy_pa, axial_kick_m=axial_kick_m,
    )  # fmt: skip
    n_rec = n_steps // record_every
    rec = np.empty((1, n_rec + 1), REC_DTYPE)  # sample 0 is the initial state, then every k-th substep
    for f in REC_FIELDS:
        rec[0, 0][f] = state.rec[0][f]
    v_top = top_speed_m_per_s if model.axial_mode == "spring" else 0.0
    inputs = np.array([[float(rock_energy_pa), v_top, float(rotary_speed_rad_per_s), ss["wob_n"]]])
    _run_batch(
        row[None], inputs, state.rec, state.surf, (float(dt_s), int(n_steps), int(record_every)), rec[:, 1:]
    )
    r = rec[0]
    return LumpedResult(
        t=np.arange(n_rec + 1) * dt_s * record_every,
        x=r["x"],
        v=r["v"],
        phi=r["phi"],
        omega=r["omega"],
        wob=r["wob"],
        tob=r["tob"],
        u_top=r["u_top"],
        theta_top=r["theta_top"],
        steady=ss,
        params=model,
    )


@nb.njit(cache=True, error_model="numpy")
def _run_schedule(params, eps_seq, v_top_seq, om_top_seq, wob_seq, states, surf, dt, substeps, rec):
    """One string (``params[0]``, ``states[0]``, memory ``surf``) driven by piecewise-constant inputs, one value per interval of
    ``substeps`` substeps; ``rec`` (K,) of SCHEDULE_DTYPE gets the state and the interval-mean bit velocity at
    each interval end."""
    p = params[0]
    c = substep_consts(p, surf.shape[0], dt)
    s = load_state(states[0])
    for k in range(eps_seq.shape[0]):
        x_start = s.x
        e, vt, ot, wa = eps_seq[k], v_top_seq[k], om_top_seq[k], wob_seq[k]
        for _ in range(substeps):
            s = substep(p, c, e, vt, ot, wa, s, surf, dt)
        r = rec[k]
        _record(r, s)
        r.v_mean = (s.x - x_start) / (substeps * dt)
    store_state(states[0], s)


def run_schedule(
    state: LumpedState,
    i: int,
    params_row: np.ndarray,
    *,
    rock_energy_pa: np.ndarray,
    top_speed_m_per_s: np.ndarray,
    rotary_speed_rad_per_s: np.ndarray,
    dt_s: float,
    substeps: int,
    wob_applied_n: np.ndarray | None = None,
) -> np.ndarray:
    """Drive string ``i`` of ``state`` through K intervals of ``substeps`` substeps with per-interval inputs.

    ``params_row`` is a :data:`PARAM_DTYPE` record. Returns (K,) samples of :data:`SCHEDULE_DTYPE` (``rec["x"]``,
    …, ``rec["v_mean"]`` the interval-mean bit velocity).
    """
    eps = np.ascontiguousarray(rock_energy_pa, dtype=np.float64)
    k = eps.shape[0]
    vt = np.ascontiguousarray(np.broadcast_to(top_speed_m_per_s, (k,)), dtype=np.float64)
    ot = np.ascontiguousarray(np.broadcast_to(rotary_speed_rad_per_s, (k,)), dtype=np.float64)
    wa = (
        np.zeros(k)
        if wob_applied_n is None
        else np.ascontiguousarray(np.broadcast_to(wob_applied_n, (k,)), float)
    )
    rec = np.empty(k, SCHEDULE_DTYPE)
    _run_schedule(
        np.asarray(params_row).reshape(1), eps, vt, ot, wa, state.rec[i : i + 1], state.surf[i], float(dt_s), int(substeps), rec,
    )  # fmt: skip
    return rec
