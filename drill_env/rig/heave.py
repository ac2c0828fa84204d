"""Vessel heave on a floating rig, as the depth system sees it (the ``heave`` scenario).

The block-position sensor is fixed to the derrick, so it moves with the vessel: the block position it reports
carries the vessel heave h(t) = A sin(ω t + φ₀), while a heave compensator keeps the string (and the bit) still
— the bit does not see the heave. The rig removes the heave from its measured depth with the motion reference
unit's estimate ĥ(t) = (1 − r) A sin(ω t + φ₀ + δ), imperfect by the residual fraction r and the phase error δ;
the compensated depth (tracking, KF input) keeps h − ĥ. The raw, uncompensated depth is reported beside it in
``info["md_raw_m"]`` and ``info["rop_raw_m_per_h"]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb

from drill_env.params._validate import check_range


@dataclass(frozen=True)
class HeaveParams:
    """Heave of a floater and the rig's imperfect compensation (module docstring)."""

    amplitude_m: float = 1.5  # [m] A, half the peak-to-peak heave (3 m significant motion)
    period_s: float = 12.0  # [s] 2π/ω, a swell period of 10–15 s
    compensation_residual: float = 0.1  # [-] r, fraction of the heave the compensation leaves in the depth
    compensation_phase_error_rad: float = 0.1  # [rad] δ, lag of the MRU estimate

    def __post_init__(self) -> None:
        o = type(self).__name__
        check_range(o, "amplitude_m", self.amplitude_m, 0.0, 10.0, unit="m")
        check_range(o, "period_s", self.period_s, 2.0, 60.0, unit="s")
        check_range(o, "compensation_residual", self.compensation_residual, 0.0, 1.0)
        check_range(
            o,
            "compensation_phase_error_rad",
            self.compensation_phase_error_rad,
            -math.pi,
            math.pi,
            unit="rad",
        )

    @property
    def omega_rad_per_s(self) -> float:
        return 2.0 * math.pi / self.period_s


@nb.njit(cache=True, inline="always")
def vessel_heave_m(amplitude_m, omega, phase0, t_s):
    """h(t) = A sin(ω t + φ₀), positive downward like depth. # [m]"""
    return amplitude_m * math.sin(omega * t_s + phase0) if amplitude_m > 0.0 else 0.0


@nb.njit(cache=True, inline="always")
def heave_estimate_m(amplitude_m, omega, phase0, gain, phase_error, t_s):
    """The compensation's estimate ĥ(t) = (1 − r) A sin(ω t + φ₀ + δ); ``gain`` = 1 − r. # [m]"""
    return gain * amplitude_m * math.sin(omega * t_s + phase0 + phase_error) if amplitude_m > 0.0 else 0.0
