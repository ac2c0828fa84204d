"""One sensor channel: :class:`ChannelSpec`, and the standard rig channels with their default numbers.

A channel turns the true value of one quantity at the base sensor rate into what the rig reports. The error
model of one *reading* (an update instant of the channel), in this order:

1. transport delay: the reading at base sample k uses the true value at k − delay (pre-history = the value
   given at reset);
2. bias + per-episode calibration offset (σ = ``bias_std``, drawn at reset) + random-walk drift
   (σ = ``drift_std_per_sqrt_s`` · √Δt between readings) + white Gaussian noise (σ = ``noise_std``);
3. quantisation to the nearest multiple of ``quantum``, then the physical clip to [``lower``, ``upper``]
   (outputs always respect the clip; they are multiples of the quantum when the bounds are, or are infinite);
4. events, decided by one uniform per reading: a burst gap may start (it then covers this and the following
   base samples, geometric length with mean ``burst_mean_s``); otherwise the reading is lost (``dropout_prob``),
   stale (``hold_prob``: it repeats the last reported value, the sample-and-hold artefact) or fresh.

A missing reading is NaN and does not change the "last reported value". A channel slower than the base rate
(``sample_period_s``) reads at base samples k with k mod period = 0 (k counted from reset); in between it reports
NaN (``between_updates="nan"``, the default, so that an estimator never takes a repeated value for a new
measurement) or repeats the last reported value (``"hold"``, what a rig display shows).

Default numbers (SI). "paper" = the paper's case studies (100 Hz, white noise only, R = diag(1e-4, 1e-3) of the
Kalman filter in §5.2 (case 2), i.e. σ = 1 cm on measured depth and √1e-3 = 3.16 cm on the dynamic elongation
of eq. 22); "rig" = realistic artefacts. DSATS = the SPE DSATS sample log in ``shared/data/pdc_sample1``
(1 Hz), statistics computed for this module while the rig state was "drilling" (code 2):

==========================  ===========================================================  =========================
channel                     paper                                                        rig (adds)
==========================  ===========================================================  =========================
block_position_m            σ 0.01 m (paper R₁₁ = 1e-4 m²)                               q 3.048 mm (DSATS 0.01 ft
                                                                                         resolution), drift 2e-4
                                                                                         m/√s, dropout 1e-3
hookload_n                  σ = √R₂₂·K_a = 0.0316 m · 7e5 N/m = 22.1 kN (eq. 22:         σ 2 kN (DSATS robust
                            ΔL_dyn = W̃/K_a, Table 2 K_a)                                 σ ≈ 1.4 kN at 1 Hz incl.
                                                                                         load changes), q 444.8 N
                                                                                         (0.1 klbf), drift 15
                                                                                         N/√s, bias_std 2 kN,
                                                                                         hold 0.03, dropout 1e-3
surface_torque_nm           σ 50 N·m (DSATS robust σ 30–60 N·m)                          q 1.356 N·m (1 ft·lbf),
                                                                                         drift 0.5 N·m/√s, hold
                                                                                         0.25 (DSATS: 31 %
                                                                                         repeats), dropout 1e-3
topdrive_speed_rad_per_s    σ 0.05 rad/s (≈ 0.5 rpm, DSATS), clip ≥ 0                    q 0.01047 rad/s (0.1
                                                                                         rpm), hold 0.2 (DSATS:
                                                                                         56 % repeats), dropout
                                                                                         1e-3
wob_dh_n                    σ 1 kN (paper ref. [9]: DWOB error ±1 kN in FE, ±5 kN in     bias_std 2.5 kN, q 250
                            the field), 1 Hz, delay 5 s (mud pulse), NaN between         N, dropout 0.02 per
                                                                                         reading
tob_dh_nm                   σ 50 N·m, 1 Hz, delay 5 s                                    q 20 N·m, dropout 0.02
bit_speed_dh_rad_per_s      σ 0.1 rad/s, 1 Hz, delay 5 s (no clip: the bit may turn      q 0.04 rad/s, dropout
                            backwards in stick-slip)                                     0.02
==========================  ===========================================================  =========================

Hook load is clipped at ≥ 0 and top-drive speed at ≥ 0 in both presets. The downhole quanta are those of a
10-bit telemetry word over 0–250 kN, 0–20 kN·m and 0–40 rad/s; the 5 s delay is pressure-pulse travel (≈ 2–3 s
over 3–4 km at 1200–1500 m/s) plus frame decoding. DSATS gaps were two all-channel outages (129 s and 1329 s in
50 000 s); they are modelled by the logger gap of :class:`~drill_env.sensing.config.SensorConfig`, not here.
Rates, quanta and σ other than the paper's R are engineering judgement from that log, not from the paper.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any

from drill_env.params._validate import check_range, non_negative
from drill_env.tables import Field, index, names
from drill_env.units import KN, KNM, RPM

BLOCK_POSITION = "block_position_m"
HOOKLOAD = "hookload_n"
SURFACE_TORQUE = "surface_torque_nm"
TOPDRIVE_SPEED = "topdrive_speed_rad_per_s"
WOB_DOWNHOLE = "wob_dh_n"
TOB_DOWNHOLE = "tob_dh_nm"
BIT_SPEED_DOWNHOLE = "bit_speed_dh_rad_per_s"

BIT_POSITION = "bit_position_m"

_SENSED = "rig loop: write_true (its reading: sense_sample)"
_NAN = "reading NaN when missing (dropout, gap, between readings); true value never"


#: one channel: a :class:`~drill_env.tables.Field` row with its ``reading`` columns filled (the name an observer
#: reads it under, :data:`drill_env.estimation.spec.MEASUREMENT_TABLE` is generated from these rows)
ChannelField = Field


def _sensed(
    name: str, unit: str, meaning: str, reading: str, reading_unit: str, scale: float = 1.0
) -> ChannelField:
    """A sensed channel's row: written by the rig loop, its reading NaN when missing."""
    return ChannelField(
        name, unit, meaning, _SENSED, _NAN, reading=reading, reading_unit=reading_unit, reading_scale=scale
    )


# The channels of the env's true-value rows (B, S, N_TRUE), declared once: the sensed ones in the sensors' order
# (surface, then the downhole sub), then the truth that is not sensed. Index constants: CH.<name>.
SURFACE_TABLE: tuple[ChannelField, ...] = (
    _sensed(BLOCK_POSITION, "m", "block position U_top, downward (moves with a floater's heave)", "block_position_m",
            "m"),
    _sensed(HOOKLOAD, "N", "hook load K_a (X − U_top) + C_a (Ẋ − V_top) (the string's top element)", "hookload_kn",
            "kN", 1.0 / KN),
    _sensed(SURFACE_TORQUE, "N·m", "torque the string applies at the top drive", "torque_knm", "kN·m", 1.0 / KNM),
    _sensed(TOPDRIVE_SPEED, "rad/s", "top-drive speed Ω_top", "rpm", "rpm", 1.0 / RPM),
)  # fmt: skip
DOWNHOLE_TABLE: tuple[ChannelField, ...] = (
    _sensed(WOB_DOWNHOLE, "N", "downhole sub: weight on bit W", "wob_dh_kn", "kN", 1.0 / KN),
    _sensed(TOB_DOWNHOLE, "N·m", "downhole sub: torque on bit T", "tob_dh_knm", "kN·m", 1.0 / KNM),
    _sensed(BIT_SPEED_DOWNHOLE, "rad/s", "downhole sub: bit speed Φ̇", "bit_rpm_dh", "rpm", 1.0 / RPM),
)  # fmt: skip
TRUTH_TABLE: tuple[ChannelField, ...] = (
    ChannelField(
        BIT_POSITION,
        "m",
        "bit position X (not sensed: the truth beside the readings)",
        "rig loop: write_true",
    ),
)
CHANNEL_TABLE: tuple[ChannelField, ...] = SURFACE_TABLE + DOWNHOLE_TABLE + TRUTH_TABLE
# column of each channel in the true rows and (the sensed ones) in the readings
CH = index(CHANNEL_TABLE, "Channels")
N_TRUE = len(CHANNEL_TABLE)

SURFACE_CHANNEL_NAMES = names(SURFACE_TABLE)
DOWNHOLE_CHANNEL_NAMES = names(DOWNHOLE_TABLE)

BETWEEN_UPDATES = ("nan", "hold")

PAPER_R_DIAG = (1e-4, 1e-3)  # [m², m²] the paper's measurement covariance R (MD̃, ΔL_dyn), §5.2
PAPER_AXIAL_STIFFNESS_N_PER_M = (
    7.0e5  # [N/m] K_a of Table 2 (= E A_s / L of 5" × 4.25" pipe, docs/physics.md §A.7)
)

FT_M = 0.3048  # [m] one foot
KLBF_N = 4448.2216152605  # [N] one kilo-pound-force
FT_LBF_NM = 1.3558179483314004  # [N·m] one foot-pound-force
RPM_RAD_PER_S = 2.0 * math.pi / 60.0  # [rad/s] one revolution per minute


@dataclass(frozen=True)
class ChannelSpec:
    """Error model of one sensor channel (see the module docstring for the order of the steps).

    All magnitudes are in the channel's SI unit (``unit``); probabilities are per reading unless stated.
    """

    name: str  # channel name, with its unit in it (``hookload_n``)
    unit: str  # SI unit string, e.g. "N"
    noise_std: float = 0.0  # [unit] σ of white Gaussian noise per reading
    bias: float = 0.0  # [unit] constant offset
    bias_std: float = 0.0  # [unit] σ of a per-episode calibration offset, drawn at reset
    drift_std_per_sqrt_s: float = 0.0  # [unit/√s] random-walk bias: increment σ = this · √Δt
    quantum: float = 0.0  # [unit] quantisation step; 0 = none
    dropout_prob: float = 0.0  # [-] probability that a reading is missing (i.i.d., outside gaps)
    burst_prob_per_s: float = 0.0  # [-] probability per second that a gap starts
    burst_mean_s: float = 0.0  # [s] mean gap length (geometric in base samples, at least one sample)
    hold_prob: float = 0.0  # [-] probability that a reading repeats the last reported value
    hysteresis: float = 0.0  # [unit] width of a backlash band (e.g. a deadline anchor's sheave friction): the
    # sensed element follows the true value only once it has moved by half the band in the new direction
    delay_s: float = 0.0  # [s] transport/telemetry delay, a whole number of base samples
    sample_period_s: float | None = None  # [s] reading period; None = every base sample
    between_updates: str = "nan"  # what a slow channel reports between readings: "nan" or "hold"
    lower: float = -math.inf  # [unit] physical clip, lower bound
    upper: float = math.inf  # [unit] physical clip, upper bound

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ValueError(f"ChannelSpec.name must be a non-empty identifier string, got {self.name!r}")
        if not isinstance(self.unit, str):
            raise ValueError(f"ChannelSpec.unit must be a string, got {self.unit!r}")
        o = f"ChannelSpec[{self.name}]"
        u = self.unit
        non_negative(o, "noise_std", self.noise_std, u)
        check_range(o, "bias", self.bias, unit=u)
        non_negative(o, "bias_std", self.bias_std, u)
        non_negative(o, "drift_std_per_sqrt_s", self.drift_std_per_sqrt_s, f"{u}/√s")
        non_negative(o, "quantum", self.quantum, u)
        check_range(o, "dropout_prob", self.dropout_prob, 0.0, 1.0)
        check_range(o, "hold_prob", self.hold_prob, 0.0, 1.0)
        non_negative(o, "hysteresis", self.hysteresis, u)
        if self.dropout_prob + self.hold_prob > 1.0:
            raise ValueError(
                f"{o}.dropout_prob + hold_prob must be in [0, 1] (exclusive outcomes of a reading), "
                f"got {self.dropout_prob} + {self.hold_prob}"
            )
        check_range(o, "burst_prob_per_s", self.burst_prob_per_s, 0.0, 1.0)
        non_negative(o, "burst_mean_s", self.burst_mean_s, "s")
        if self.burst_prob_per_s > 0.0 and self.burst_mean_s <= 0.0:
            raise ValueError(
                f"{o}.burst_mean_s must be in (0, inf) s when burst_prob_per_s > 0, got {self.burst_mean_s!r}"
            )
        non_negative(o, "delay_s", self.delay_s, "s")
        if self.sample_period_s is not None:
            check_range(
                o,
                "sample_period_s",
                self.sample_period_s,
                0.0,
                math.inf,
                lo_open=True,
                hi_open=True,
                unit="s",
            )
        if self.between_updates not in BETWEEN_UPDATES:
            raise ValueError(
                f"{o}.between_updates must be one of {BETWEEN_UPDATES}, got {self.between_updates!r}"
            )
        for bound in ("lower", "upper"):
            v = getattr(self, bound)
            if isinstance(v, bool) or not isinstance(v, numbers.Real) or math.isnan(v):
                raise ValueError(f"{o}.{bound} must be a real number or ±inf, got {v!r}")
            object.__setattr__(self, bound, float(v))
        if not self.lower < self.upper:
            raise ValueError(f"{o}.lower must be < upper, got lower={self.lower!r}, upper={self.upper!r}")

    @property
    def is_ideal(self) -> bool:
        """True when the channel reports the true value unchanged (no error term, delay or slow rate)."""
        return (
            self.noise_std == 0.0
            and self.bias == 0.0
            and self.bias_std == 0.0
            and self.drift_std_per_sqrt_s == 0.0
            and self.hysteresis == 0.0
            and self.quantum == 0.0
            and self.dropout_prob == 0.0
            and self.burst_prob_per_s == 0.0
            and self.hold_prob == 0.0
            and self.delay_s == 0.0
            and self.sample_period_s is None
            and math.isinf(self.lower)
            and math.isinf(self.upper)
        )


_UNITS = {r.name: r.unit for r in SURFACE_TABLE + DOWNHOLE_TABLE}


def channel_unit(name: str) -> str:
    """SI unit string of a standard channel."""
    try:
        return _UNITS[name]
    except KeyError:
        raise ValueError(f"channel name must be one of {tuple(_UNITS)}, got {name!r}") from None


def ideal_channels(names: tuple[str, ...]) -> tuple[ChannelSpec, ...]:
    """Error-free specs (measured == true exactly) for standard channel names."""
    return tuple(ChannelSpec(n, channel_unit(n)) for n in names)


def hookload_std_for_elongation(elongation_var_m2: float, axial_stiffness_n_per_m: float) -> float:
    """Hook-load σ [N] that gives a dynamic-elongation variance ``elongation_var_m2`` [m²].

    ΔL_dyn = W̃ L/(E A) = W̃ / K_a (paper eq. 22 for a uniform string), so σ_W = √R₂₂ · K_a.
    """
    non_negative("hookload_std_for_elongation", "elongation_var_m2", elongation_var_m2, "m²")
    check_range(
        "hookload_std_for_elongation",
        "axial_stiffness_n_per_m",
        axial_stiffness_n_per_m,
        0.0,
        math.inf,
        lo_open=True,
        hi_open=True,
        unit="N/m",
    )
    return math.sqrt(elongation_var_m2) * axial_stiffness_n_per_m


def paper_surface_channels(
    axial_stiffness_n_per_m: float = PAPER_AXIAL_STIFFNESS_N_PER_M,
) -> tuple[ChannelSpec, ...]:
    """Surface channels of the paper's case studies: white Gaussian noise only, matching its R (§5.2).

    Args:
        axial_stiffness_n_per_m: K_a used to turn R₂₂ [m²] into a hook-load σ (Table 2: 7e5 N/m).
    """
    sigma_md = math.sqrt(PAPER_R_DIAG[0])  # 0.01 m
    sigma_hl = hookload_std_for_elongation(PAPER_R_DIAG[1], axial_stiffness_n_per_m)
    return (
        ChannelSpec(BLOCK_POSITION, "m", noise_std=sigma_md),
        ChannelSpec(HOOKLOAD, "N", noise_std=sigma_hl, lower=0.0),
        ChannelSpec(SURFACE_TORQUE, "N·m", noise_std=50.0),
        ChannelSpec(TOPDRIVE_SPEED, "rad/s", noise_std=0.05, lower=0.0),
    )


def rig_surface_channels() -> tuple[ChannelSpec, ...]:
    """Surface channels with rig artefacts (quantisation, drift, calibration offset, hold, dropouts)."""
    return (
        ChannelSpec(
            BLOCK_POSITION,
            "m",
            noise_std=0.01,
            quantum=0.01 * FT_M,
            drift_std_per_sqrt_s=2e-4,
            dropout_prob=1e-3,
        ),
        ChannelSpec(
            HOOKLOAD,
            "N",
            noise_std=2000.0,
            quantum=0.1 * KLBF_N,
            drift_std_per_sqrt_s=15.0,
            bias_std=2000.0,
            hold_prob=0.03,
            dropout_prob=1e-3,
            lower=0.0,
        ),
        ChannelSpec(
            SURFACE_TORQUE,
            "N·m",
            noise_std=50.0,
            quantum=FT_LBF_NM,
            drift_std_per_sqrt_s=0.5,
            hold_prob=0.25,
            dropout_prob=1e-3,
        ),
        ChannelSpec(
            TOPDRIVE_SPEED,
            "rad/s",
            noise_std=0.05,
            quantum=0.1 * RPM_RAD_PER_S,
            hold_prob=0.2,
            dropout_prob=1e-3,
            lower=0.0,
        ),
    )


def paper_downhole_channels(sample_period_s: float = 1.0, delay_s: float = 5.0) -> tuple[ChannelSpec, ...]:
    """Downhole sub (WOB, TOB, bit speed) read at ``sample_period_s`` and delayed by ``delay_s``; white noise."""
    kw: dict[str, Any] = {"sample_period_s": sample_period_s, "delay_s": delay_s}
    return (
        ChannelSpec(WOB_DOWNHOLE, "N", noise_std=1000.0, **kw),
        ChannelSpec(TOB_DOWNHOLE, "N·m", noise_std=50.0, **kw),
        ChannelSpec(BIT_SPEED_DOWNHOLE, "rad/s", noise_std=0.1, **kw),
    )


def rig_downhole_channels(sample_period_s: float = 1.0, delay_s: float = 5.0) -> tuple[ChannelSpec, ...]:
    """Downhole sub over mud-pulse telemetry: as :func:`paper_downhole_channels` plus quanta, offset, frame loss."""
    kw: dict[str, Any] = {"sample_period_s": sample_period_s, "delay_s": delay_s, "dropout_prob": 0.02}
    return (
        ChannelSpec(WOB_DOWNHOLE, "N", noise_std=1000.0, bias_std=2500.0, quantum=250.0, **kw),
        ChannelSpec(TOB_DOWNHOLE, "N·m", noise_std=50.0, quantum=20.0, **kw),
        ChannelSpec(BIT_SPEED_DOWNHOLE, "rad/s", noise_std=0.1, quantum=0.04, **kw),
    )
