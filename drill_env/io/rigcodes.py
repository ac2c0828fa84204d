"""Rig activity codes found in drilling files, decoded into :class:`RigState`.

* WITS activity codes (``codes = "wits"``): 0 undefined, 2 drilling, 3 connection, 4 reaming,
  7 circulating (condition mud), 8 trip in, 9 trip out; any other non-negative integer below 100 → OTHER.
* Volve / Baker Hughes ``RigActivityCode`` (``codes = "volve"``): the last digit is the base state
  (0 no monitor, 1 drilling, 2 reaming, 3 off bottom, 4 in slips, 5 connection, 6 tripping in, 7 tripping
  out, 8 trip in slips, 9 shut in), +10 means circulating and +100 rotating (``112`` rotating, circulating,
  reaming). In-slips, connection and trip-in-slips become IN_SLIPS; off bottom becomes CIRCULATING when the
  +10 flag is set, else OTHER; no monitor becomes UNKNOWN (CIRCULATING with +10); shut in → OTHER.
* ``codes = "rigstate"``: the column already holds :class:`RigState` values.
"""

from __future__ import annotations

import enum

import numpy as np

__all__ = [
    "RIG_CODE_TABLES",
    "RigState",
    "decode_rig_codes",
    "decode_volve_activity",
    "decode_wits_activity",
    "valid_code_mask",
    "volve_flags",
]

RIG_CODE_TABLES: tuple[str, ...] = ("wits", "volve", "rigstate")


class RigState(enum.IntEnum):
    """Rig activity classes (stored as floats in the ``rig_state`` channel, NaN where unknown in the file)."""

    UNKNOWN = 0
    DRILLING = 1  # on bottom, making hole
    REAMING = 2  # rotating while moving off bottom (reaming / back-reaming)
    IN_SLIPS = 3  # connection, string in slips
    TRIP_IN = 4
    TRIP_OUT = 5
    CIRCULATING = 6  # off bottom, still, pumps on
    OTHER = 7


_WITS_TABLE = {
    0: RigState.UNKNOWN,
    2: RigState.DRILLING,
    3: RigState.IN_SLIPS,
    4: RigState.REAMING,
    7: RigState.CIRCULATING,
    8: RigState.TRIP_IN,
    9: RigState.TRIP_OUT,
}

_VOLVE_BASE = {
    0: RigState.UNKNOWN,
    1: RigState.DRILLING,
    2: RigState.REAMING,
    3: RigState.OTHER,
    4: RigState.IN_SLIPS,
    5: RigState.IN_SLIPS,
    6: RigState.TRIP_IN,
    7: RigState.TRIP_OUT,
    8: RigState.IN_SLIPS,
    9: RigState.OTHER,
}


def valid_code_mask(codes: np.ndarray, table: str) -> np.ndarray:
    """True where a finite code is a valid entry of ``table`` (non-negative integer of the right form)."""
    c = np.asarray(codes, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(c) & (c >= 0) & (c < 1e6) & (c == np.round(c))  # < 1e6: no int64 overflow below
    ci = np.where(ok, c, 0).astype(np.int64)
    if table == "wits":
        return ok & (ci < 100)
    if table == "volve":
        return ok & (ci < 200) & (((ci // 10) % 10) <= 1)
    if table == "rigstate":
        return ok & (ci <= max(RigState))
    raise ValueError(f"rig-state code table must be one of {RIG_CODE_TABLES}, got {table!r}")


def decode_wits_activity(codes: np.ndarray) -> np.ndarray:
    """WITS activity codes → :class:`RigState` as float (NaN where the code is missing or invalid)."""
    c = np.asarray(codes, dtype=np.float64)
    ok = valid_code_mask(c, "wits")
    out = np.full(c.shape, np.nan)
    ci = np.where(ok, c, 0).astype(np.int64)
    out[ok] = float(RigState.OTHER)
    for code, state in _WITS_TABLE.items():
        out[ok & (ci == code)] = float(state)
    return out


def decode_volve_activity(codes: np.ndarray) -> np.ndarray:
    """Volve ``RigActivityCode`` (base digit, +10 circulating, +100 rotating) → :class:`RigState` as float."""
    c = np.asarray(codes, dtype=np.float64)
    ok = valid_code_mask(c, "volve")
    ci = np.where(ok, c, 0).astype(np.int64)
    base, circ = ci % 10, ((ci // 10) % 10) == 1
    out = np.full(c.shape, np.nan)
    for b, state in _VOLVE_BASE.items():
        out[ok & (base == b)] = float(state)
    out[ok & circ & ((base == 0) | (base == 3))] = float(RigState.CIRCULATING)
    return out


def volve_flags(codes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split Volve codes into (base digit, circulating flag, rotating flag); base is -1 where invalid."""
    c = np.asarray(codes, dtype=np.float64)
    ok = valid_code_mask(c, "volve")
    ci = np.where(ok, c, 0).astype(np.int64)
    base = np.where(ok, ci % 10, -1)
    return base, ok & (((ci // 10) % 10) == 1), ok & ((ci // 100) == 1)


def decode_rig_codes(codes: np.ndarray, table: str) -> np.ndarray:
    """Decode activity codes with the named table (``"wits"``, ``"volve"`` or ``"rigstate"``)."""
    if table == "wits":
        return decode_wits_activity(codes)
    if table == "volve":
        return decode_volve_activity(codes)
    if table == "rigstate":
        c = np.asarray(codes, dtype=np.float64)
        return np.where(valid_code_mask(c, "rigstate"), c, np.nan)
    raise ValueError(f"rig-state code table must be one of {RIG_CODE_TABLES}, got {table!r}")
