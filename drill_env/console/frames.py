"""The columns the console streams to the page, declared once: where each comes from in the env and in a log.

A row is one float per key of :data:`FRAME_KEYS`, NaN where a source does not have the value (the truth in a real
log, the log's own ROP in the simulator): the page draws a gap there. Frames go to the page in binary
(:func:`encode_frame`): a JSON header (the state, and per part its chart generation and row count) and the rows
as little-endian float64, so encoding costs a copy, not a number-to-text conversion per value. The first message
of a tab (``hello``) is JSON with ``null`` for NaN. The page's charts (``static/console.js``) name their series by
these keys.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

# (key, unit, meaning). Simulator: an ``info`` key of drill_env.envs.INFO_FIELDS or an observation row of
# drill_env.envs.OBS_FIELDS (SIM_FROM_OBS); real log: a replay.csv column or a log channel (replay source).
FRAME_FIELDS: tuple[tuple[str, str, str], ...] = (
    ("time_s", "s", "time since reset (simulator) or since the log's first sample"),
    ("wob_setpoint_kn", "kN", "WOB setpoint after the slew limit"),
    ("wob_surface_naive_kn", "kN", "surface WOB as a driller reads it (the log's WOB channel in a replay)"),
    ("wob_corrected_kn", "kN", "WOB from the paper's hook-load correction (eqs. 3–9)"),
    ("wob_true_kn", "kN", "true downhole WOB"),
    ("rpm_setpoint", "rpm", "RPM setpoint after the slew limit"),
    ("topdrive_rpm", "rpm", "sensed top-drive (surface) speed"),
    ("bit_speed_mean_rpm", "rpm", "true bit speed, mean over the step"),
    ("surface_torque_knm", "kN·m", "sensed surface torque"),
    ("surface_torque_true_knm", "kN·m", "true surface torque, mean over the step"),
    ("hookload_kn", "kN", "sensed hook load"),
    ("rop_true_m_per_h", "m/h", "true ROP"),
    ("rop_est_m_per_h", "m/h", "the observer's ROP"),
    ("rop_est_std_m_per_h", "m/h", "the observer's ROP standard deviation"),
    (
        "rop_measured_m_per_h",
        "m/h",
        "raw ROP: measured-depth difference over the step (the log's ROP channel)",
    ),
    ("md_measured_m", "m", "measured depth"),
    ("md_corrected_m", "m", "elongation-corrected depth (paper eq. 24)"),
    ("bit_depth_true_m", "m", "true bit depth (the log's hole depth in a replay)"),
    ("md_error_uncorrected_m", "m", "measured minus true depth"),
    ("md_error_corrected_m", "m", "corrected minus true depth"),
    ("stick_slip_index", "-", "(ω_max − ω_min)/(2 ω_mean) of the bit over the step"),
    ("rock_energy_mpa", "MPa", "intrinsic specific energy ε of the layer at the bit"),
    ("on_bottom", "-", "1 while drilling (simulator: phase 0; log: an on-bottom segment)"),
)
FRAME_KEYS: tuple[str, ...] = tuple(f[0] for f in FRAME_FIELDS)
SIM_FROM_OBS = ("topdrive_rpm", "surface_torque_knm", "hookload_kn")  # rows of the observation


def finite_or_none(v: Any) -> float | None:
    """A JSON-safe number: None for NaN / ±inf (the page draws a gap)."""
    f = float(v)
    return f if math.isfinite(f) else None


def sim_row(info: Mapping[str, Any], obs: np.ndarray, obs_rows: Mapping[str, int]) -> list[float]:
    """One simulator step as the values of :data:`FRAME_KEYS` (``obs_rows``: observation row per name)."""
    return [
        float(obs[obs_rows[k]])
        if k in obs_rows
        else float(info["phase"] == 0)
        if k == "on_bottom"
        else info[k]
        for k in FRAME_KEYS
    ]


def json_columns(rows: np.ndarray) -> dict[str, list[float | None]]:
    """Rows (n, len(FRAME_KEYS)) as JSON-safe columns (None for NaN / ±inf)."""
    return {k: [finite_or_none(v) for v in rows[:, j]] for j, k in enumerate(FRAME_KEYS)}


def encode_frame(header: Mapping[str, Any], parts: list[np.ndarray]) -> bytes:
    """A binary frame: uint32 LE header length, the JSON header padded with spaces to a multiple of 8 bytes
    (after the length), then each part's rows, row-major float64 LE (NaN for a missing value)."""
    import json

    head = json.dumps(header, separators=(",", ":"), allow_nan=False).encode()
    head += b" " * (-(4 + len(head)) % 8)
    body = b"".join(np.ascontiguousarray(p, dtype="<f8").tobytes() for p in parts)
    return len(head).to_bytes(4, "little") + head + body


def decode_frame(data: bytes) -> dict[str, Any]:
    """:func:`encode_frame` read back: the header with each part's ``rows`` (n, len(FRAME_KEYS)) and ``cols``."""
    import json

    n_head = int.from_bytes(data[:4], "little")
    header = json.loads(data[4 : 4 + n_head])
    values = np.frombuffer(data, dtype="<f8", offset=4 + n_head)
    k, at = len(FRAME_KEYS), 0
    for part in header["parts"]:
        rows = values[at : at + part["n"] * k].reshape(part["n"], k)
        part["rows"], part["cols"] = rows, json_columns(rows)
        at += part["n"] * k
    return header


def log_columns(columns: Mapping[str, np.ndarray], log: Any) -> dict[str, np.ndarray]:
    """A replayed log (:class:`drill_env.replay.ReplayResult` ``columns`` and ``log``) as frame columns.

    The log has no truth: ``bit_depth_true_m`` shows its hole depth where it has one, the WOB and speed
    setpoints and the true downhole values stay empty. Units: the log's SI channels converted to the frame's.
    """
    n = len(columns["time_s"])
    nan = np.full(n, np.nan)

    def channel(name: str, scale: float) -> np.ndarray:
        v = log.get(name)
        return nan if v is None else np.asarray(v, dtype=np.float64) * scale

    out = {k: nan for k in FRAME_KEYS}
    out["time_s"] = np.asarray(columns["time_s"], dtype=np.float64)
    for k in ("md_measured_m", "md_corrected_m", "rop_est_m_per_h", "rop_est_std_m_per_h"):
        out[k] = np.asarray(columns[k], dtype=np.float64)
    if "rop_log_m_per_h" in columns:
        out["rop_measured_m_per_h"] = np.asarray(columns["rop_log_m_per_h"], dtype=np.float64)
    if "hole_depth_m" in columns:
        out["bit_depth_true_m"] = np.asarray(columns["hole_depth_m"], dtype=np.float64)
    out["wob_surface_naive_kn"] = channel("wob", 1e-3)
    out["hookload_kn"] = channel("hookload", 1e-3)
    out["surface_torque_knm"] = channel("torque", 1e-3)
    out["topdrive_rpm"] = channel("rpm", 60.0 / (2.0 * math.pi))  # rad/s -> rpm
    out["on_bottom"] = np.asarray(columns["on_bottom"], dtype=np.float64)
    return out
