"""The observation: layout (names, units, bounds) and the compiled row writer shared by step and reset.

Declared once in :data:`OBS_TABLE` (and :data:`OBS_TABLE_DOWNHOLE`): name, unit, meaning, the stage that writes
it, NaN policy and bounds. Rows 0–4 come from the source chosen by ``DrillingEnvConfig.observation`` (the
estimator, raw measurements or the truth; an estimator without a covariance has its standard-deviation rows 1
and 4 at :data:`NO_STD` = −1, "not reported", never 0), rows 5–11 are the rig's surface channels and the last setpoints, rows
12–14 the downhole sub when the sensors have one. Values are in driller's units, NaN/inf become 0 and every row is
clipped to its bounds. Compiled code writes rows by name (``OBS.rop_m_per_h``). A new row: a line in the table and
one in :func:`write_observation`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numba as nb
import numpy as np

from drill_env.tables import index
from drill_env.units import KN, KNM, M_PER_H, RPM

if TYPE_CHECKING:
    from drill_env.envs.config import DrillingEnvConfig

MODE_ESTIMATED, MODE_MEASURED, MODE_TRUE = 0, 1, 2
OBSERVATION_MODES = ("estimated", "measured", "true")  # index = MODE_*


class ObsField(NamedTuple):
    """One observation row: :class:`~drill_env.tables.Field`'s columns and the row's bounds."""

    name: str
    unit: str
    meaning: str
    stage: str
    nan: str
    low: float
    high: float
    dtype: str = "f8"


_SRC = "finish_step: the observation source (DrillingEnvConfig.observation)"
_RIG = "finish_step: the rig's view (step means of the sensed channels)"
_SET = "pre_step: the slew-limited setpoints"
_DH = "finish_step: step means of the telemetered readings (the last reading held between frames)"
_NAN = "NaN/inf → 0; clipped to [low, high]"
_NAN_STD = "−1 (NO_STD) when not reported; NaN/inf → 0; clipped to [low, high]"
NO_STD = -1.0  # the standard-deviation rows of an estimator without a covariance: "not reported", never 0
# rows 0–4 from the source chosen by DrillingEnvConfig.observation: the estimator, raw measurements or the truth
OBS_TABLE: tuple[ObsField, ...] = (
    ObsField(
        "rop_m_per_h",
        "m/h",
        "ROP (estimated / measured-depth difference / true)",
        _SRC,
        _NAN,
        -3600.0,
        3600.0,
    ),
    ObsField(
        "rop_std_m_per_h",
        "m/h",
        "the estimator's ROP standard deviation; −1 when it reports none (no covariance); 0 in modes measured and "
        "true",
        _SRC,
        _NAN_STD,
        -1.0,
        3600.0,
    ),
    ObsField("depth_drilled_m", "m", "depth drilled since reset", _SRC, _NAN, -1e4, 1e4),
    ObsField("dl_dyn_m", "m", "dynamic elongation ΔL_dyn (eq. 22)", _SRC, _NAN, -10.0, 10.0),
    ObsField(
        "dl_dyn_std_m",
        "m",
        "the estimator's ΔL_dyn standard deviation; −1 when it reports none; 0 in modes measured and true",
        _SRC,
        _NAN_STD,
        -1.0,
        10.0,
    ),
    ObsField(
        "wob_surface_kn",
        "kN",
        "surface WOB: tared minus sensed hook load (true WOB in mode true)",
        _RIG,
        _NAN,
        -1e3,
        1e3,
    ),
    ObsField("hookload_kn", "kN", "sensed hook load", _RIG, _NAN, 0.0, 1e4),
    ObsField("surface_torque_knm", "kN·m", "sensed surface torque", _RIG, _NAN, -200.0, 200.0),
    ObsField(
        "surface_torque_std_knm", "kN·m", "spread of the sensed torque over the step", _RIG, _NAN, 0.0, 200.0
    ),
    ObsField("topdrive_rpm", "rpm", "sensed top-drive speed", _RIG, _NAN, -1e3, 1e3),
    ObsField("wob_setpoint_kn", "kN", "WOB setpoint after the slew limit", _SET, _NAN, 0.0, 1e3),
    ObsField("rpm_setpoint", "rpm", "RPM setpoint after the slew limit", _SET, _NAN, 0.0, 1e3),
)
# appended when the sensors include the downhole sub (SensorConfig(include_downhole=True))
OBS_TABLE_DOWNHOLE: tuple[ObsField, ...] = (
    ObsField("wob_downhole_kn", "kN", "downhole sub: telemetered WOB", _DH, _NAN, -1e3, 1e3),
    ObsField("tob_downhole_knm", "kN·m", "downhole sub: telemetered TOB", _DH, _NAN, -200.0, 200.0),
    ObsField("bit_rpm_downhole", "rpm", "downhole sub: telemetered bit speed", _DH, _NAN, -1e3, 1e3),
)
OBS = index(OBS_TABLE + OBS_TABLE_DOWNHOLE, "ObsRows")  # row of each field
N_OBS_BASE = len(OBS_TABLE)
N_OBS_MAX = N_OBS_BASE + len(OBS_TABLE_DOWNHOLE)
# (name, unit, low, high): the layout's public form before issue 22
OBS_FIELDS: tuple[tuple[str, str, float, float], ...] = tuple(
    (f.name, f.unit, f.low, f.high) for f in OBS_TABLE
)
OBS_FIELDS_DOWNHOLE: tuple[tuple[str, str, float, float], ...] = tuple(
    (f.name, f.unit, f.low, f.high) for f in OBS_TABLE_DOWNHOLE
)


class ObsSource(NamedTuple):
    """Rows 0–4 of the observation in SI, from the source chosen by ``DrillingEnvConfig.observation``."""

    rop: float  # [m/s]
    rop_std: float  # [m/s]
    depth: float  # [m] depth drilled since reset
    dl_dyn: float  # [m]
    dl_dyn_std: float  # [m]


class SurfaceView(NamedTuple):
    """The rig's surface rows of the observation in SI (step means; torque spread over the step)."""

    wob: float  # [N]
    hookload: float  # [N]
    torque: float  # [N·m]
    torque_std: float  # [N·m]
    td_speed: float  # [rad/s]


def obs_fields(config: DrillingEnvConfig) -> tuple[tuple[str, str, float, float], ...]:
    """The observation layout of a config: OBS_FIELDS, plus OBS_FIELDS_DOWNHOLE with a downhole sub."""
    return OBS_FIELDS + (OBS_FIELDS_DOWNHOLE if config.sensors.include_downhole else ())


def obs_table(config: DrillingEnvConfig | None = None) -> tuple[ObsField, ...]:
    """The rows of a config's observation (all rows when ``config`` is None)."""
    if config is None or config.sensors.include_downhole:
        return OBS_TABLE + OBS_TABLE_DOWNHOLE
    return OBS_TABLE


def obs_bounds(config: DrillingEnvConfig) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) float32 bounds of a config's observation."""
    f = obs_table(config)
    return np.array([x.low for x in f], dtype=np.float32), np.array([x.high for x in f], dtype=np.float32)


def obs_index(config: DrillingEnvConfig | None = None) -> dict[str, int]:
    """Row of each observation field by name."""
    return {f.name: i for i, f in enumerate(obs_table(config))}


@nb.njit(cache=True, inline="always")
def _put(o, j, v, low, high):
    if not math.isfinite(v):
        v = 0.0
    o[j] = min(max(v, low[j]), high[j])


@nb.njit(cache=True, inline="always")
def _put_std(o, j, v, scale, low, high):
    """A standard-deviation row: :data:`NO_STD` for a negative value (the estimator reports none)."""
    if v < 0.0:
        o[j] = NO_STD
    else:
        _put(o, j, v * scale, low, high)


@nb.njit(cache=True, inline="always")
def write_observation(o, src, surf, setpoints, downhole, low, high):
    """Fill one observation row ``o`` in driller's units (:data:`OBS_TABLE`): NaN/inf become 0, every row is clipped
    to its bounds ``low``/``high``.

    Args:
        src: :class:`ObsSource` (SI). surf: :class:`SurfaceView` (SI).
        setpoints: (WOB [N], RPM [rpm]).
        downhole: (WOB [kN], TOB [kN·m], bit speed [rpm]) of the downhole sub; written only if ``o`` has rows
            for it.
    """
    _put(o, OBS.rop_m_per_h, src.rop * M_PER_H, low, high)
    _put_std(o, OBS.rop_std_m_per_h, src.rop_std, M_PER_H, low, high)
    _put(o, OBS.depth_drilled_m, src.depth, low, high)
    _put(o, OBS.dl_dyn_m, src.dl_dyn, low, high)
    _put_std(o, OBS.dl_dyn_std_m, src.dl_dyn_std, 1.0, low, high)
    _put(o, OBS.wob_surface_kn, surf.wob / KN, low, high)
    _put(o, OBS.hookload_kn, surf.hookload / KN, low, high)
    _put(o, OBS.surface_torque_knm, surf.torque / KNM, low, high)
    _put(o, OBS.surface_torque_std_knm, surf.torque_std / KNM, low, high)
    _put(o, OBS.topdrive_rpm, surf.td_speed / RPM, low, high)
    _put(o, OBS.wob_setpoint_kn, setpoints[0] / KN, low, high)
    _put(o, OBS.rpm_setpoint, setpoints[1], low, high)
    if o.shape[0] > N_OBS_BASE:
        _put(o, OBS.wob_downhole_kn, downhole[0], low, high)
        _put(o, OBS.tob_downhole_knm, downhole[1], low, high)
        _put(o, OBS.bit_rpm_downhole, downhole[2], low, high)
