"""Bit wear growth (the law of :class:`drill_env.rig.params.WearParams`), compiled for the env step.

    Δl = k · ∫ W a |Φ̇| dt · (1 + (a Ω̄ / v_c)²)

Archard-type growth of the wear-flat length l with the sliding work at the bit, faster above the critical cutter
speed v_c (thermal wear of PDC cutters); Ω̄ is the bit speed averaged over the control period. W_f = σ a l and T_f
follow from l through :func:`drill_env.physics.bitrock.wear_flat_friction`.
"""

from __future__ import annotations

import numba as nb


@nb.njit(cache=True, inline="always")
def wear_increment(
    sliding_work_nm: float,
    om_mean: float,
    radius_m: float,
    wear_coeff_m_per_n_m: float,
    critical_speed_m_per_s: float,
) -> float:
    """Growth of the wear-flat length over one control period. # [m]

    Args:
        sliding_work_nm: ∫ W a |Φ̇| dt over the period. # [N·m]
        om_mean: mean bit speed Ω̄ over the period. # [rad/s]
        radius_m: bit radius a. # [m]
        wear_coeff_m_per_n_m: k. # [m/(N·m)]
        critical_speed_m_per_s: v_c. # [m/s]
    """
    v_cut = radius_m * abs(om_mean) / critical_speed_m_per_s
    return wear_coeff_m_per_n_m * sliding_work_nm * (1.0 + v_cut * v_cut)
