"""The time axis of a log: parsing timestamps or relative time, repairing the order, finding gaps.

* :func:`parse_time`: relative numeric time in a unit, ISO 8601, Unix epoch in a unit, or a strptime format;
  absolute times outside 1900..2100 are bad time (dropped), epoch milliseconds given as seconds are refused
  with the hint; one malformed cell is one bad row.
* :func:`repair_time`: rows without time dropped, rows out of order sorted or dropped (the fewest rows), repeated
  timestamps dropped (the first kept).
* :func:`find_gaps`, :func:`dst_warning` (naive local timestamps across a daylight-saving fall-back).
"""

from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass
from typing import Any

import numpy as np

from drill_env.io import units as _units
from drill_env.io.log import Gap

__all__ = [
    "EPOCH_WINDOW_S",
    "TimeRepair",
    "dst_warning",
    "find_gaps",
    "parse_time",
    "repair_time",
    "to_float_array",
]


def to_float_array(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Parse stripped strings; returns (values, unparseable mask)."""
    try:
        return s.astype(np.float64), np.zeros(s.shape, bool)
    except ValueError:
        pass
    out = np.full(s.shape, np.nan)
    bad = np.zeros(s.shape, bool)
    for i, c in enumerate(s.tolist()):
        try:
            out[i] = float(c)
        except ValueError:
            bad[i] = True
    return out, bad


def _parse_iso(text: str) -> _dt.datetime:
    s = text.strip()
    if s.endswith(("Z", "z")):
        s = s[:-1] + "+00:00"
    return _dt.datetime.fromisoformat(s)


#: Plausible window of absolute times, Unix seconds (1900-01-01 .. 2100-01-01 UTC). # [s]
EPOCH_WINDOW_S = (-2208988800.0, 4102444800.0)


def _epoch_window(v: np.ndarray, notes: list[str], unit: str | None) -> np.ndarray:
    """Absolute times outside :data:`EPOCH_WINDOW_S` become NaN (bad time, with a note); times that are all
    outside but fit as milliseconds are refused with the hint."""
    lo, hi = EPOCH_WINDOW_S
    fin = np.isfinite(v)
    with np.errstate(invalid="ignore"):
        out = fin & ((v < lo) | (v > hi))
    if not out.any():
        return v
    from drill_env.io.log import LogFormatError

    if out.sum() > 0.5 * fin.sum():
        med = float(np.median(v[fin]))
        if med < lo:  # before 1900: not a unit mistake (dividing would only move it towards 1970)
            when = _dt.datetime(1970, 1, 1, tzinfo=_dt.timezone.utc) + _dt.timedelta(
                seconds=max(med, -6.2e10)
            )
            raise LogFormatError(
                f"absolute times before 1900 (median {when.date().isoformat()}): a spreadsheet's zero date "
                "(1899-12-30) with times of day but no date, or a wrong [time] format"
            )
        for name, k in (("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9)):
            if lo <= med * k <= hi:
                raise LogFormatError(
                    f"absolute times look like epoch {name}, not seconds (median {med:.6g}"
                    + (f" with [time] unit {unit!r}" if unit else "")
                    + f'): set [time] unit = "{name}" in the mapping'
                )
    v = np.where(out, np.nan, v)
    notes.append(f"{int(out.sum())} timestamps outside 1900..2100 treated as bad time (dropped)")
    return v


def parse_time(cells: Any, fmt: str | None, unit: str | None = "s") -> tuple[np.ndarray, bool, list[str]]:
    """Parse the time column.

    Args:
        cells: raw time cells (strings or numbers).
        fmt: ``None`` for relative numeric time in ``unit``; ``"iso"`` for ISO 8601 (``Z`` accepted);
            ``"epoch"`` for Unix time in ``unit`` (default seconds; ``"ms"`` for milliseconds); otherwise a
            ``datetime.strptime`` format.
        unit: unit of relative numeric time or of epoch time (``"s"``, ``"min"``, ``"ms"``, ...), through pint.

    Returns:
        ``(t, absolute, notes)``: seconds (Unix epoch if ``absolute``), NaN where unparseable or implausible
        (absolute times outside 1900..2100).
    """
    notes: list[str] = []
    arr = np.asarray(cells)
    if fmt is None or fmt == "epoch":
        if arr.dtype.kind in "fiub":
            v = arr.astype(np.float64)
        else:
            s = np.char.strip(arr.astype(str))
            v = np.full(arr.shape, np.nan)
            ok = s != ""
            v[ok], _ = to_float_array(s[ok])
        v[~np.isfinite(v)] = np.nan
        f = _units.conversion_factor(unit or "s", "s")
        if fmt == "epoch":
            return _epoch_window(v * f, notes, unit), True, notes
        return v * f, False, notes
    out = np.full(arr.shape, np.nan)
    naive = 0
    strs = arr.astype(str).tolist()
    for i, c in enumerate(strs):
        c = c.strip()
        if not c:
            continue
        try:
            d = _parse_iso(c) if fmt == "iso" else _dt.datetime.strptime(c, fmt)
            if d.tzinfo is None:
                naive += 1
                d = d.replace(tzinfo=_dt.timezone.utc)
            out[i] = d.timestamp()
        except (ValueError, OverflowError, OSError):  # one malformed cell is one bad row, not a bad file
            continue
    if naive:
        notes.append(f"{naive} timestamps had no time zone; UTC assumed")
    return _epoch_window(out, notes, None), True, notes


def dst_warning(t_abs: np.ndarray, n_naive: int) -> str:
    """A warning when naive timestamps go back by about one hour (a DST fall-back in local time), else ``""``."""
    if n_naive == 0:
        return ""
    fin = t_abs[np.isfinite(t_abs)]
    if fin.size < 3:
        return ""
    d = np.diff(fin)
    if np.sum(d < 0) > 3:  # rows out of order everywhere (shuffled): not a fall-back, the repair reports them
        return ""
    step = float(np.median(d[d > 0])) if np.any(d > 0) else 0.0
    # back to the start of the repeated hour: about 1 h minus one sampling step
    back = np.flatnonzero((d < 0.0) & (d >= -3900.0) & (d <= -3600.0 + 1.5 * step))
    if back.size == 0:
        return ""
    return (
        f"timestamps without a time zone go back by about 1 h ({back.size} times, first after row {int(back[0])}): "
        "a daylight-saving fall-back in local time? Sorting interleaves the repeated hour; give the UTC offset"
    )


@dataclass(frozen=True)
class TimeRepair:
    """Result of :func:`repair_time`: kept row indices (in output order) and the counts."""

    keep: np.ndarray
    n_bad_time: int
    n_out_of_order: int
    n_duplicate_time: int


def _longest_ordered(tv: np.ndarray) -> np.ndarray:
    """Boolean mask of a longest non-decreasing subsequence of ``tv`` (patience sorting, O(n log n))."""
    import bisect

    tails: list[float] = []
    tail_idx: list[int] = []
    prev = np.full(tv.size, -1, dtype=np.int64)
    for i, x in enumerate(tv.tolist()):
        k = bisect.bisect_right(tails, x)
        if k == len(tails):
            tails.append(x)
            tail_idx.append(i)
        else:
            tails[k] = x
            tail_idx[k] = i
        prev[i] = tail_idx[k - 1] if k > 0 else -1
    keep = np.zeros(tv.size, bool)
    j = tail_idx[-1] if tail_idx else -1
    while j >= 0:
        keep[j] = True
        j = int(prev[j])
    return keep


def repair_time(t: np.ndarray, non_monotonic: str = "sort") -> TimeRepair:
    """Drop rows without time, sort or drop rows out of order, drop repeated timestamps (keep first).

    ``"drop"`` removes the fewest rows that leave the rest in time order (a longest ordered subsequence), so one
    far-future timestamp costs one row, not every row after it.
    """
    t = np.asarray(t, dtype=np.float64)
    idx = np.flatnonzero(np.isfinite(t))
    n_bad = int(t.size - idx.size)
    tv = t[idx]
    n_ooo = 0
    if tv.size > 1:
        runmax = np.maximum.accumulate(tv)
        ooo = np.concatenate([[False], tv[1:] < runmax[:-1]])
        if ooo.any():
            if non_monotonic == "drop":
                # on the reversed, negated times: among the longest ordered subsets, the one keeping earlier rows
                keep = _longest_ordered(-tv[::-1])[::-1]
                n_ooo = int((~keep).sum())
                idx, tv = idx[keep], tv[keep]
            else:
                n_ooo = int(ooo.sum())
                order = np.argsort(tv, kind="stable")
                idx, tv = idx[order], tv[order]
    dup = np.concatenate([[False], tv[1:] == tv[:-1]]) if tv.size > 1 else np.zeros(tv.size, bool)
    return TimeRepair(idx[~dup], n_bad, n_ooo, int(dup.sum()))


def find_gaps(time_s: np.ndarray, gap_factor: float) -> tuple[float, tuple[Gap, ...]]:
    """Median step and the steps longer than ``gap_factor`` × median. # [s]"""
    t = np.asarray(time_s, dtype=np.float64)
    if t.size < 2:
        return float("nan"), ()
    d = np.diff(t)
    med = float(np.median(d))
    idx = np.flatnonzero(d > gap_factor * med)
    return med, tuple(Gap(int(i), float(t[i]), float(d[i])) for i in idx)
