"""Stability bound, natural frequencies and energy of the distributed string (docs/physics.md §D.5, §D.6).

* :func:`max_stable_dt_s` / :func:`check_dt` — the explicit scheme's limit. Symplectic Euler on a mode of
  frequency ω with damping rate d (= 2ζω) is stable iff ω² dt² + 2 d dt ≤ 4; with Gershgorin bounds on the chain's
  ω² (node rows 2 (k_above + k_below) / m, plus the bit's cutting stiffness n ζ ε a) and on d this gives
  dt ≤ (√(d² + 4ω²) − d)/ω², which for an undamped uniform chain is exactly the Courant limit Δs/c. The bit also
  must not rotate more than half a blade sector per substep (as the lumped model).
* :func:`closed_form_frequencies` — piecewise-uniform rod fixed at the top, free bit or a tip mass, by the transfer
  matrix [[cos βl, sin βl/(kβ)], [−kβ sin βl, cos βl]] per section (k = E A or G J, β = ω/c).
* :func:`discrete_frequencies` — eigenfrequencies of the discretised chain (the same arrays the kernel uses).
* :func:`mechanical_energy` — kinetic + elastic + load potential of a string, for the conservation check.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from drill_env.params import DrillString
from drill_env.physics.distributed_params import DistributedModel
from drill_env.physics.distributed_state import DistributedState, node_hydraulic_loads

_F = NDArray[np.float64]
KINDS = ("axial", "torsional")


def _gershgorin(k: _F, m: _F, c_el: _F, c_node: _F, k_tip: float) -> tuple[float, float]:
    """(ω²_max, d_max) bounds of the chain: element stiffness/damping k, c_el (N), node mass m and damping c_node."""
    n = k.size
    ka = np.append(k, 0.0)  # element below each node 1..N (none under the bit)
    kb = k  # element above nodes 1..N
    rows = 2.0 * (kb + ka[1:]) / m[1:]
    rows[-1] += k_tip / m[-1]
    ca = np.append(c_el, 0.0)
    drow = (2.0 * (c_el + ca[1:]) + c_node[1:]) / m[1:]
    del n
    return float(np.max(rows)), float(np.max(drow))


def courant_dt_s(model: DistributedModel) -> float:
    """min over elements of Δs / c for the fastest (axial) wave. # [s]"""
    return float(np.min(model.element["ds"] / model.wave_speed_axial))


def max_stable_dt_s(
    model: DistributedModel, rock_energy_pa: float, max_rotary_speed_rad_per_s: float
) -> float:
    """Largest substep the explicit scheme holds for this model (module docstring). # [s]"""
    el, nd, b = model.element, model.node, model.bit
    k_w = b.n_blades * b.zeta * float(rock_energy_pa) * b.radius_m
    if math.isfinite(b.cutter_exposure_m):
        k_w += b.body_contact_stiffness_n_per_m
    out = math.inf
    for k, m, c_el, c_node, tip in ((el["ka"], nd["m"], el["ca"], nd["cam"], k_w),
                                    (el["kt"], nd["j"], el["ct"], nd["ctm"], 0.0)):  # fmt: skip
        w2, d = _gershgorin(k, m, c_el, c_node, tip)
        out = min(out, (math.sqrt(d * d + 4.0 * w2) - d) / w2)
    sector = 2.0 * math.pi / b.n_blades
    return min(out, 0.5 * sector / max(float(max_rotary_speed_rad_per_s), 1e-9))


def check_dt(
    dt_s: float, model: DistributedModel, rock_energy_pa: float, max_rotary_speed_rad_per_s: float
) -> None:
    """Raise ``ValueError`` naming ``dt_s`` (and ``n_elements``) unless 0 < dt_s ≤ :func:`max_stable_dt_s`."""
    if not (isinstance(dt_s, (int, float)) and math.isfinite(dt_s) and dt_s > 0.0):
        raise ValueError(f"dt_s must be a finite number > 0 s, got {dt_s!r}")
    dt_max = max_stable_dt_s(model, rock_energy_pa, max_rotary_speed_rad_per_s)
    if dt_s > dt_max:
        c = float(np.max(model.wave_speed_axial))
        n_max = int(model.length_m / (c * dt_s))
        raise ValueError(
            f"dt_s = {dt_s:g} s is outside the stable range (0, {dt_max:.4g}] s for n_elements = {model.n_elements} "
            f"(Courant limit dt < Δs/c = {courant_dt_s(model):.4g} s, c = {c:.0f} m/s; at this dt n_elements must "
            f"be <= about {n_max}, i.e. elements >= {c * dt_s:.3g} m)"
        )


def closed_form_frequencies(
    string: DrillString, kind: str = "axial", n_modes: int = 3, tip_mass: float = 0.0, f_max_hz: float = 20.0
) -> _F:
    """First ``n_modes`` natural frequencies [Hz] of the string as piecewise-uniform rods, top fixed, bit free
    (or carrying ``tip_mass``: a mass [kg] for axial, an inertia [kg·m²] for torsional)."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    secs = list(reversed(string.sections))  # top down
    if kind == "axial":
        kc = [(s.youngs_modulus_pa * s.steel_area_m2, math.sqrt(s.youngs_modulus_pa / s.density_kg_per_m3),
               s.length_m) for s in secs]  # fmt: skip
    else:
        kc = [(s.shear_modulus_pa * s.polar_moment_m4, math.sqrt(s.shear_modulus_pa / s.density_kg_per_m3),
               s.length_m) for s in secs]  # fmt: skip

    def residual(w: float) -> float:
        u, nf = 0.0, 1.0
        for k, c, ln in kc:
            b = w / c
            cb, sb = math.cos(b * ln), math.sin(b * ln)
            u, nf = cb * u + sb / (k * b) * nf, -k * b * sb * u + cb * nf
        return nf - tip_mass * w * w * u

    grid = np.linspace(1e-3, 2.0 * math.pi * f_max_hz, 20000)
    vals = np.array([residual(w) for w in grid])
    roots = []
    for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:], strict=True):
        if fa == 0.0 or fa * fb < 0.0:
            lo, hi, flo = a, b, fa
            for _ in range(80):
                mid = 0.5 * (lo + hi)
                fm = residual(mid)
                if flo * fm <= 0.0:
                    hi = mid
                else:
                    lo, flo = mid, fm
            roots.append(0.5 * (lo + hi) / (2.0 * math.pi))
            if len(roots) == n_modes:
                break
    return np.array(roots)


def discrete_frequencies(model: DistributedModel, kind: str = "axial", n_modes: int = 3) -> _F:
    """First ``n_modes`` eigenfrequencies [Hz] of the discretised chain (top fixed, bit free, no damping)."""
    from scipy.linalg import eigvalsh_tridiagonal

    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    k = model.element["ka" if kind == "axial" else "kt"]
    m = model.node["m" if kind == "axial" else "j"]
    n = k.size
    if n == 1:
        return np.array([math.sqrt(k[0] / m[1]) / (2.0 * math.pi)])
    diag = (k + np.append(k[1:], 0.0)) / m[1:]
    off = -k[1:] / np.sqrt(m[1:-1] * m[2:])
    top = min(n_modes, n) - 1
    w2 = eigvalsh_tridiagonal(diag, off, select="i", select_range=(0, top))
    return np.sqrt(np.maximum(w2, 0.0)) / (2.0 * math.pi)


def mechanical_energy(
    model: DistributedModel, state: DistributedState, i: int, pump_rate_m3_per_s: float = 0.0
) -> float:
    """Σ ½ m v² + ½ J ω² + Σ ½ k_a Δu² + ½ k_t Δφ² − Σ (weight + hydraulic load) u over the moving nodes. # [J]

    The top node is excluded (the rig moves it); the bit–rock law and friction are not potentials, so this is
    conserved only with them off (free bit, μ = 0) and no damping.
    """
    n = model.n_elements
    el, nd = model.element, model.node
    u, v = state.u[i, : n + 1], state.v[i, : n + 1]
    ph, om = state.phi[i, : n + 1], state.omega[i, : n + 1]
    load = nd["grav"] + node_hydraulic_loads(model, pump_rate_m3_per_s)
    kin = 0.5 * float(np.sum(nd["m"][1:] * v[1:] ** 2 + nd["j"][1:] * om[1:] ** 2))
    ela = 0.5 * float(np.sum(el["ka"] * np.diff(u) ** 2 + el["kt"] * np.diff(ph) ** 2))
    return kin + ela - float(np.sum(load[1:] * u[1:]))


def discrete_energy(
    model: DistributedModel, before: DistributedState, after: DistributedState, i: int
) -> float:
    """The scheme's exact invariant for a linear chain: ½ v_{n−½}ᵀ M v_{n+½} + V(x_n), from the states before and
    after one substep (symplectic Euler is leapfrog with velocities at half steps). # [J]"""
    n = model.n_elements
    nd = model.node
    kin_b = 0.5 * float(
        np.sum(nd["m"][1:] * before.v[i, 1 : n + 1] ** 2 + nd["j"][1:] * before.omega[i, 1 : n + 1] ** 2)
    )
    mixed = 0.5 * float(np.sum(nd["m"][1:] * before.v[i, 1 : n + 1] * after.v[i, 1 : n + 1]
                               + nd["j"][1:] * before.omega[i, 1 : n + 1] * after.omega[i, 1 : n + 1]))  # fmt: skip
    return mechanical_energy(model, before, i) - kin_b + mixed
