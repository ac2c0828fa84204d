"""Rig parameters: top-drive speed loop, autodriller, bit wear and the driller's limits (frozen, SI, validated)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from drill_env.params._validate import check_range, non_negative, positive
from drill_env.units import M_PER_H


@dataclass(frozen=True)
class TopDriveParams:
    """Top drive with a PI speed loop (stiff by default, so it behaves close to the paper's imposed Ω0).

    J_td Ω̇_top = T_motor − T_string,   T_motor = sat(K_p (Ω_set − Ω_top) + K_i ∫(Ω_set − Ω_top) dt),
    saturated at the motor torque limit and at its power limit P_max/|Ω_top|; anti-windup by conditional integration.
    """

    inertia_kg_m2: float = 2000.0  # [kg·m²] J_td, top drive + gearbox referred to the quill
    kp_nm_s_per_rad: float = 4.0e4  # [N·m·s/rad] K_p (bandwidth K_p/J_td = 20 rad/s)
    ki_nm_per_rad: float = 2.0e5  # [N·m/rad] K_i
    max_torque_nm: float = 45e3  # [N·m] motor torque limit (a 500-ton class top drive, continuous)
    max_power_w: float = 800e3  # [W] motor power limit (≈ 1100 hp)
    speed_rate_limit_rad_per_s2: float = 2.0  # [rad/s²] setpoint ramp of the drive

    def __post_init__(self) -> None:
        o = type(self).__name__
        positive(o, "inertia_kg_m2", self.inertia_kg_m2, "kg·m²")
        non_negative(o, "kp_nm_s_per_rad", self.kp_nm_s_per_rad, "N·m·s/rad")
        non_negative(o, "ki_nm_per_rad", self.ki_nm_per_rad, "N·m/rad")
        positive(o, "max_torque_nm", self.max_torque_nm, "N·m")
        positive(o, "max_power_w", self.max_power_w, "W")
        positive(o, "speed_rate_limit_rad_per_s2", self.speed_rate_limit_rad_per_s2, "rad/s²")


@dataclass(frozen=True)
class AutodrillerParams:
    """Autodriller holding the WOB setpoint by moving the block (drawworks assumed stiff).

    WOB_surface = HL_offbottom − HL_filtered (off-bottom reference minus on-bottom hook load); the block velocity is
    a PI on the WOB error, limited to [−max_pickup, ROP limit].
    """

    kp_m_per_s_per_n: float = 3.0e-7  # [(m/s)/N] proportional gain (≈ 5 s closed-loop time constant with K_a)
    ki_m_per_s2_per_n: float = 6.0e-8  # [(m/s²)/N] integral gain
    rop_limit_m_per_h: float = 250.0  # [m/h] maximum block feed rate
    max_pickup_m_per_s: float = 0.1  # [m/s] maximum upward block speed
    hookload_filter_s: float = 0.5  # [s] first-order filter on the hook load the autodriller reads

    def __post_init__(self) -> None:
        o = type(self).__name__
        positive(o, "kp_m_per_s_per_n", self.kp_m_per_s_per_n, "(m/s)/N")
        non_negative(o, "ki_m_per_s2_per_n", self.ki_m_per_s2_per_n, "(m/s²)/N")
        check_range(o, "rop_limit_m_per_h", self.rop_limit_m_per_h, 0.0, 2000.0, lo_open=True, unit="m/h")
        check_range(o, "max_pickup_m_per_s", self.max_pickup_m_per_s, 0.0, 2.0, lo_open=True, unit="m/s")
        check_range(o, "hookload_filter_s", self.hookload_filter_s, 0.0, 60.0, unit="s")


@dataclass(frozen=True)
class WearParams:
    """Bit wear: the wear-flat length l grows with the sliding work at the bit (Archard-type) and faster above a
    critical cutter speed (frictional heating degrades PDC cutters; thermal wear),

        dl/dt = k · W · a |Φ̇| · (1 + (a Ω̄ / v_c)²),

    with Ω̄ the bit speed averaged over the control period. W_f = σ a l and T_f grow with l, so ROP at a given WOB
    falls as the bit dulls, and the bit is pulled at ``max_wear_flat_m``. This is what makes very high RPM and WOB
    past the founder point cost footage over an episode.
    """

    wear_coeff_m_per_n_m: float = 6e-12  # [m/(N·m)] k: metres of flat per newton-metre of sliding work
    critical_speed_m_per_s: float = 1.0  # [m/s] v_c, cutter speed where thermal wear doubles the rate
    max_wear_flat_m: float = 8e-3  # [m] bit graded as worn out at this flat length

    def __post_init__(self) -> None:
        o = type(self).__name__
        check_range(o, "wear_coeff_m_per_n_m", self.wear_coeff_m_per_n_m, 0.0, 1e-6, unit="m/(N·m)")
        check_range(
            o, "critical_speed_m_per_s", self.critical_speed_m_per_s, 0.0, 100.0, lo_open=True, unit="m/s"
        )
        check_range(o, "max_wear_flat_m", self.max_wear_flat_m, 0.0, 0.1, lo_open=True, unit="m")


@dataclass(frozen=True)
class RigParams:
    """All rig-side parameters and the driller's setpoint ranges (a driller's numbers for an 8.5" PDC bit)."""

    top_drive: TopDriveParams = field(default_factory=TopDriveParams)
    autodriller: AutodrillerParams = field(default_factory=AutodrillerParams)
    wear: WearParams = field(default_factory=WearParams)
    wob_range_n: tuple[float, float] = (10e3, 150e3)  # [N] 2.2–34 klbf
    rpm_range: tuple[float, float] = (40.0, 200.0)  # [rpm]
    wob_rate_limit_n_per_s: float = 10e3  # [N/s] setpoint slew limit
    rpm_rate_limit_per_s: float = 10.0  # [rpm/s] setpoint slew limit
    torque_limit_nm: float = (
        18e3  # [N·m] the driller's surface torque limit (make-up torque of 5" NC50 ≈ 30 kN·m)
    )
    torque_trip_factor: float = (
        1.5  # [-] terminate when the control-period mean torque exceeds factor × limit
    )

    def __post_init__(self) -> None:
        o = type(self).__name__
        lo, hi = self.wob_range_n
        check_range(o, "wob_range_n[0]", lo, 0.0, 1e6, unit="N")
        check_range(o, "wob_range_n[1]", hi, lo, 1e6, lo_open=True, unit="N")
        lo, hi = self.rpm_range
        check_range(o, "rpm_range[0]", lo, 1.0, 400.0, unit="rpm")
        check_range(o, "rpm_range[1]", hi, lo, 400.0, lo_open=True, unit="rpm")
        positive(o, "wob_rate_limit_n_per_s", self.wob_rate_limit_n_per_s, "N/s")
        positive(o, "rpm_rate_limit_per_s", self.rpm_rate_limit_per_s, "rpm/s")
        positive(o, "torque_limit_nm", self.torque_limit_nm, "N·m")
        check_range(o, "torque_trip_factor", self.torque_trip_factor, 1.0, 10.0, lo_open=True)


RIG_DTYPE = np.dtype(
    [
        ("td_inertia", "f8"),  # [kg·m²] J_td
        ("td_kp", "f8"),  # [N·m·s/rad] speed-loop K_p
        ("td_ki", "f8"),  # [N·m/rad] speed-loop K_i
        ("td_max_torque", "f8"),  # [N·m] motor torque limit
        ("td_max_power", "f8"),  # [W] motor power limit
        ("ad_kp", "f8"),  # [(m/s)/N] autodriller K_p
        ("ad_ki", "f8"),  # [(m/s²)/N] autodriller K_i
        ("ad_max_feed", "f8"),  # [m/s] maximum block feed rate (the ROP limit)
        ("ad_max_pickup", "f8"),  # [m/s] maximum upward block speed
        ("ad_filter_s", "f8"),  # [s] hook-load filter time constant
    ],
    align=True,
)


def pack_rig(rig: RigParams) -> np.ndarray:
    """The :data:`RIG_DTYPE` record (0-d structured array) the compiled control loop reads."""
    td, ad = rig.top_drive, rig.autodriller
    r = np.zeros((), RIG_DTYPE)
    r["td_inertia"], r["td_kp"], r["td_ki"] = td.inertia_kg_m2, td.kp_nm_s_per_rad, td.ki_nm_per_rad
    r["td_max_torque"], r["td_max_power"] = td.max_torque_nm, td.max_power_w
    r["ad_kp"], r["ad_ki"] = ad.kp_m_per_s_per_n, ad.ki_m_per_s2_per_n
    r["ad_max_feed"] = ad.rop_limit_m_per_h / M_PER_H
    r["ad_max_pickup"], r["ad_filter_s"] = ad.max_pickup_m_per_s, ad.hookload_filter_s
    return r
