"""The observation: layout (names, units, bounds) and the compiled row writer shared by step and reset.

Rows 0–4 come from the source chosen by ``DrillingEnvConfig.observation`` (the estimator, raw measurements or the
truth), rows 5–11 are the rig's surface channels and the last setpoints, rows 12–14 the downhole sub when the
sensors have one. Values are in driller's units, NaN/inf become 0 and every row is clipped to its bounds.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numba as nb
import numpy as np

if TYPE_CHECKING:
    from drill_env.envs.config import DrillingEnvConfig

MODE_ESTIMATED, MODE_MEASURED, MODE_TRUE = 0, 1, 2
OBSERVATION_MODES = ("estimated", "measured", "true")  # index = MODE_*

# (name, unit, low, high)
OBS_FIELDS: tuple[tuple[str, str, float, float], ...] = (
    ("rop_m_per_h", "m/h", -3600.0, 3600.0),
    ("rop_std_m_per_h", "m/h", 0.0, 3600.0),
    ("depth_drilled_m", "m", -1e4, 1e4),
    ("dl_dyn_m", "m", -10.0, 10.0),
    ("dl_dyn_std_m", "m", 0.0, 10.0),
    ("wob_surface_kn", "kN", -1e3, 1e3),
    ("hookload_kn", "kN", 0.0, 1e4),
    ("surface_torque_knm", "kN·m", -200.0, 200.0),
    ("surface_torque_std_knm", "kN·m", 0.0, 200.0),
    ("topdrive_rpm", "rpm", -1e3, 1e3),
    ("wob_setpoint_kn", "kN", 0.0, 1e3),
    ("rpm_setpoint", "rpm", 0.0, 1e3),
)
# appended when the sensors include the downhole sub (SensorConfig(include_downhole=True)): step means of the
# telemetered readings (delayed, NaN-free: the last reading is held between telemetry frames)
OBS_FIELDS_DOWNHOLE: tuple[tuple[str, str, float, float], ...] = (
    ("wob_downhole_kn", "kN", -1e3, 1e3),
    ("tob_downhole_knm", "kN·m", -200.0, 200.0),
    ("bit_rpm_downhole", "rpm", -1e3, 1e3),
)
N_OBS_BASE = len(OBS_FIELDS)


def obs_fields(config: DrillingEnvConfig) -> tuple[tuple[str, str, float, float], ...]:
    """The observation layout of a config: OBS_FIELDS, plus OBS_FIELDS_DOWNHOLE with a downhole sub."""
    return OBS_FIELDS + (OBS_FIELDS_DOWNHOLE if config.sensors.include_downhole else ())


def obs_bounds(config: DrillingEnvConfig) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) float32 bounds of a config's observation."""
    f = obs_fields(config)
    return np.array([x[2] for x in f], dtype=np.float32), np.array([x[3] for x in f], dtype=np.float32)


def obs_index(config: DrillingEnvConfig | None = None) -> dict[str, int]:
    """Row of each observation field by name."""
    fields = OBS_FIELDS + OBS_FIELDS_DOWNHOLE if config is None else obs_fields(config)
    return {f[0]: i for i, f in enumerate(fields)}


@nb.njit(cache=True, inline="always")
def _put(o, j, v, low, high):
    if not math.isfinite(v):
        v = 0.0
    o[j] = min(max(v, low[j]), high[j])


@nb.njit(cache=True, inline="always")
def write_observation(o, est, surface, setpoints, downhole, low, high):
    """Fill one observation row ``o`` (driller's units; see OBS_FIELDS).

    Args:
        est: (ROP [m/h], its std [m/h], depth drilled [m], ΔL_dyn [m], its std [m]) of the chosen source.
        surface: (surface WOB [kN], hook load [kN], surface torque [kN·m], its std over the step [kN·m],
            top-drive speed [rpm]).
        setpoints: (WOB [kN], RPM [rpm]).
        downhole: (WOB [kN], TOB [kN·m], bit speed [rpm]) of the downhole sub; written only if ``o`` has rows
            for it.
        low, high: bounds per row.
    """
    for j in range(5):
        _put(o, j, est[j], low, high)
    for j in range(5):
        _put(o, 5 + j, surface[j], low, high)
    _put(o, 10, setpoints[0], low, high)
    _put(o, 11, setpoints[1], low, high)
    if o.shape[0] > 12:
        for j in range(3):
            _put(o, 12 + j, downhole[j], low, high)
