"""What an observer is bound to and what it sees: :class:`SensorSpec` and the measurement record of one sample.

Every observer is bound before its first sample (:meth:`Observer.bind(spec)
<drill_env.estimation.observers.base.Observer.bind>`) to the sensing it will see: the sample period ``dt_s``,
the measurement fields its source fills (``channels``) and the configuration values an observer may need (bit
radius, the string's axial and torsional compliance). The env (single and vector), the replay of real logs and
the benchmarks build the spec from their source and bind every observer they run.

During ``update(y, ok)`` an observer's ``self.measurement`` holds the current sample as named fields, one record
of :data:`MEASUREMENT_DTYPE` (``self.measurement["wob_kn"]``), NaN where the source lacks a channel or lost the
reading. The fields are declared once, in :data:`MEASUREMENT_TABLE`: the derived quantities (:data:`DERIVED_TABLE`:
time, period, measured depth, ΔL_dyn of eq. 22, the rig's WOB corrected and naive, pump rate) followed by the
reading of every sensed channel of :data:`drill_env.sensing.channels.CHANNEL_TABLE` under its ``reading`` name
and unit (hook load, surface torque, top-drive RPM, block position, the downhole sub's WOB, TOB and bit speed).
Driller's units throughout (kN, kN·m, rpm), SI for time, depth and flow. numpy only; no gymnasium.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from drill_env.params._validate import check_range
from drill_env.sensing.channels import DOWNHOLE_TABLE, SURFACE_TABLE
from drill_env.tables import Field, index, names, record_dtype

__all__ = [
    "DERIVED_TABLE",
    "DOWNHOLE_FIELDS",
    "MEAS",
    "MEASUREMENT_DTYPE",
    "MEASUREMENT_FIELDS",
    "MEASUREMENT_TABLE",
    "SURFACE_FIELDS",
    "SensorSpec",
    "empty_measurements",
    "no_measurement",
]

_SRC = "the source (env: drill_env.envs.estimator; replay: its mapping; benchmarks: their sensors)"
_NAN = "NaN where the source lacks it or the reading is lost"
DERIVED_TABLE: tuple[Field, ...] = (
    Field("t_s", "s", "time of the sample (env: since reset; replay: the log's time; benchmarks: the run's)", _SRC),
    Field("dt_s", "s", "the sample period (the spec's dt_s)", _SRC),
    Field("md_m", "m", "measured depth: tally + block travel (heave compensated; benchmarks: relative)", _SRC, _NAN),
    Field("dl_dyn_m", "m", "dynamic elongation ΔL_dyn from the hook load (eq. 22): the observer's y2", _SRC, _NAN),
    Field(
        "wob_kn", "kN", "the rig's corrected WOB (env: W_s − hook load on the lumped string, the paper's correction "
        "on the distributed one; a log: its WOB channel)", _SRC, _NAN,
    ),
    Field("wob_naive_kn", "kN", "surface WOB of the weight indicator: tared minus sensed hook load", _SRC, _NAN),
    Field("pump_m3_per_s", "m³/s", "mud pump rate (env: the scenario's while drilling, 0 otherwise)", _SRC, _NAN),
)  # fmt: skip


def _reading(f: Any) -> Field:
    return Field(f.reading, f.reading_unit, f"reading of {f.name}: {f.meaning}", _SRC, _NAN)


MEASUREMENT_TABLE: tuple[Field, ...] = DERIVED_TABLE + tuple(
    _reading(f) for f in SURFACE_TABLE + DOWNHOLE_TABLE
)
MEASUREMENT_FIELDS: tuple[str, ...] = names(MEASUREMENT_TABLE)
SURFACE_FIELDS: tuple[str, ...] = tuple(f.reading for f in SURFACE_TABLE)
DOWNHOLE_FIELDS: tuple[str, ...] = tuple(f.reading for f in DOWNHOLE_TABLE)
MEASUREMENT_DTYPE = record_dtype(MEASUREMENT_TABLE)
MEAS = index(MEASUREMENT_TABLE, "MeasurementFields")


def empty_measurements(shape: int | tuple[int, ...]) -> np.ndarray:
    """Measurement records of ``shape``, every field NaN."""
    out = np.empty(shape, MEASUREMENT_DTYPE)
    for name in MEASUREMENT_FIELDS:
        out[name] = np.nan
    return out


def no_measurement() -> np.void:
    """One measurement record with every field NaN (what an observer sees before a source sets one)."""
    return empty_measurements(1)[0]


def _positive_or_nan(owner: str, name: str, v: float) -> float:
    v = float(v)
    if not math.isnan(v):
        check_range(owner, name, v, 0.0, math.inf, lo_open=True, hi_open=True)
    return v


@dataclass(frozen=True)
class SensorSpec:
    """The sensing an observer is bound to (module docstring).

    Attributes:
        dt_s: sample period of the channels the observer reads (its ``step`` is called once per period). # [s]
        channels: the measurement fields (:data:`MEASUREMENT_FIELDS`) the source fills; the others are NaN.
        bit_radius_m: bit radius a (NaN: unknown). # [m]
        axial_compliance_m_per_n: the string's axial compliance Σ L/(EA) (1/K_a of the lumped string; NaN:
            unknown). # [m/N]
        torsional_compliance_rad_per_nm: the string's torsional compliance Σ L/(GJ) (1/K_t; NaN: unknown).
            # [rad/(N·m)]
        periods: sample period of the channels slower than ``dt_s`` (the downhole sub's frames), by field (a
            mapping, kept as a tuple of pairs). # [s]
        source: where the samples come from (``"env"``, ``"replay"``, ``"benchmark"``, …), for messages.
    """

    dt_s: float
    channels: tuple[str, ...] = MEASUREMENT_FIELDS
    bit_radius_m: float = math.nan
    axial_compliance_m_per_n: float = math.nan
    torsional_compliance_rad_per_nm: float = math.nan
    periods: Mapping[str, float] | tuple[tuple[str, float], ...] = ()
    source: str = ""

    def __post_init__(self) -> None:
        o = type(self).__name__
        check_range(o, "dt_s", self.dt_s, 0.0, 60.0, lo_open=True, unit="s")
        object.__setattr__(self, "dt_s", float(self.dt_s))
        chans = tuple(self.channels)
        bad = [c for c in chans if c not in MEASUREMENT_FIELDS]
        if bad:
            raise ValueError(f"{o}.channels must be measurement fields {MEASUREMENT_FIELDS}, got {bad}")
        object.__setattr__(self, "channels", chans)
        for name in ("bit_radius_m", "axial_compliance_m_per_n", "torsional_compliance_rad_per_nm"):
            object.__setattr__(self, name, _positive_or_nan(o, name, getattr(self, name)))
        periods = tuple((str(k), float(v)) for k, v in dict(self.periods).items())  # a tuple: picklable
        for k, v in periods:
            if k not in MEASUREMENT_FIELDS or not (v > 0 and math.isfinite(v)):
                raise ValueError(
                    f"{o}.periods must map measurement fields to periods > 0 s, got {k!r}: {v!r}"
                )
        object.__setattr__(self, "periods", periods)
        if not isinstance(self.source, str):
            raise ValueError(f"{o}.source must be a string, got {self.source!r}")

    def has(self, fields: Iterable[str]) -> bool:
        """Whether the source fills every one of ``fields``."""
        return all(f in self.channels for f in fields)

    def missing(self, fields: Iterable[str]) -> list[str]:
        """Those of ``fields`` the source does not fill."""
        return [f for f in fields if f not in self.channels]

    def period_of(self, name: str) -> float:
        """Sample period of field ``name`` (``dt_s`` unless it is in ``periods``). # [s]"""
        return float(dict(self.periods).get(name, self.dt_s))
