"""Dynamic elongation and the measured-depth correction (paper eqs. 22–24 and 34–35; docs/physics.md decisions).

Conventions (docs/physics.md): elongation is positive when the string is longer than its tally, so the bit is deeper
than the measured (tally + block) depth:

    true bit depth = MD_measured + ΔL_static + ΔL_dynamic                       (paper eqs. 23–24)
    MD̃ = MD_measured − MD_initial + ΔL_static = Δz_bit − ΔL_dynamic              (paper eq. 35, the KF's y1)

Dynamic elongation is the stretch caused by the *fluctuating* part of the bit force only (paper eq. 22 and the text
after it). More bit force means less tension and a shorter string, so

    ΔL_dynamic = −(W − W_ref) Σ L_i/(E A_i)

with W_ref the bit force already in ΔL_static. The paper prints eq. (22) as +∫W/(EA) ds; the sign here follows its
own eq. (24) and the physics. In the lumped model ΔL_dynamic is the spring-deflection fluctuation about its static
value, (X − U_top) − (W_s − W_ref)/K_a, which equals −(W − W_ref)/K_a quasi-statically.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from drill_env.params import DrillString

# The equations are compiled once (numba, ``cache=True``) and work on floats inside the compiled env step and on
# arrays from Python (replay, observer benchmark, reproduction): one implementation each.


def string_compliance_m_per_n(string: DrillString) -> float:
    """Axial compliance Σ L_i/(E A_s,i) of the whole string (steel area, docs/physics.md §B.3). # [m/N]"""
    return float(sum(s.length_m / (s.youngs_modulus_pa * s.steel_area_m2) for s in string.sections))


@nb.njit(cache=True, inline="always")
def measured_md(md_start_m, block_m, block_start_m):
    """Measured (tally) depth: the depth at the start plus block travel since then. # [m]"""
    return md_start_m + (block_m - block_start_m)


@nb.njit(cache=True, inline="always")
def md_tilde_c(md_measured_m, md_initial_m, dl_static_m):
    """Paper eq. (35) compiled: MD̃ = MD_measured − MD_initial + ΔL_static. # [m]"""
    return md_measured_m - md_initial_m + dl_static_m


@nb.njit(cache=True, inline="always")
def corrected_md_c(md_measured_m, dl_static_m, dl_dynamic_m):
    """Paper eqs. (23)–(24) compiled: MD = MD_measured + ΔL_static + ΔL_dynamic. # [m]"""
    return md_measured_m + dl_static_m + dl_dynamic_m


@nb.njit(cache=True, inline="always")
def dynamic_elongation_c(wob_n, wob_ref_n, compliance_m_per_n):
    """Paper eq. (22) compiled: ΔL_dyn = −(W − W_ref) · Σ L/(EA). # [m]"""
    return -(wob_n - wob_ref_n) * compliance_m_per_n


@nb.njit(cache=True, inline="always")
def dynamic_elongation_hookload_c(hookload_n, hookload_ref_n, wob_ref_n, compliance_m_per_n):
    """Paper eq. (22) on hook load: with surface WOB = HL_ref − HL, −(W − W_ref)·c = (HL − (HL_ref − W_ref))·c.

    ``hookload_ref_n`` is the off-bottom hook load the weight indicator is zeroed on. # [m]
    """
    return (hookload_n - (hookload_ref_n - wob_ref_n)) * compliance_m_per_n


@nb.njit(cache=True, inline="always")
def dynamic_elongation_lumped_c(x_m, u_top_m, submerged_weight_n, wob_ref_n, axial_stiffness_n_per_m):
    """Spring-deflection fluctuation of the lumped string about its static value, compiled. # [m]"""
    return (x_m - u_top_m) - (submerged_weight_n - wob_ref_n) / axial_stiffness_n_per_m


def _arr(v: np.ndarray | float) -> np.ndarray:
    return np.asarray(v, dtype=np.float64)


def dynamic_elongation_from_force(
    wob_n: np.ndarray | float, wob_ref_n: float, compliance_m_per_n: float
) -> np.ndarray:
    """Paper eq. (22) with the fluctuating force only: ΔL_dyn = −(W − W_ref) · Σ L/(EA). # [m]

    Args:
        wob_n: bit force (measured or true). # [N]
        wob_ref_n: the static bit force already accounted for in ΔL_static. # [N]
        compliance_m_per_n: Σ L_i/(E A_i), e.g. :func:`string_compliance_m_per_n` or 1/K_a. # [m/N]
    """
    if not compliance_m_per_n > 0.0:
        raise ValueError(f"compliance_m_per_n must be > 0 m/N, got {compliance_m_per_n!r}")
    return _arr(dynamic_elongation_c(_arr(wob_n), float(wob_ref_n), float(compliance_m_per_n)))


def dynamic_elongation_lumped(
    x_m: np.ndarray,
    u_top_m: np.ndarray,
    submerged_weight_n: float,
    wob_ref_n: float,
    axial_stiffness_n_per_m: float,
) -> np.ndarray:
    """Spring-deflection fluctuation of the lumped string about its static value (DESIGN.md). # [m]

    (X − U_top) − (W_s − W_ref)/K_a; equals −(W − W_ref)/K_a when the string is quasi-static.
    """
    return _arr(
        dynamic_elongation_lumped_c(
            _arr(x_m),
            _arr(u_top_m),
            float(submerged_weight_n),
            float(wob_ref_n),
            float(axial_stiffness_n_per_m),
        )
    )


def corrected_md(
    md_measured_m: np.ndarray | float, dl_static_m: np.ndarray | float, dl_dynamic_m: np.ndarray | float
) -> np.ndarray:
    """Paper eqs. (23)–(24): MD = MD_measured + ΔL_static + ΔL_dynamic. # [m]"""
    return _arr(corrected_md_c(_arr(md_measured_m), _arr(dl_static_m), _arr(dl_dynamic_m)))


def md_tilde(md_measured_m: np.ndarray | float, md_initial_m: float, dl_static_m: float) -> np.ndarray:
    """Paper eq. (35): MD̃ = MD_measured − MD_initial + ΔL_static (= Δz_bit − ΔL_dynamic), the KF's y1. # [m]"""
    return _arr(md_tilde_c(_arr(md_measured_m), float(md_initial_m), float(dl_static_m)))
