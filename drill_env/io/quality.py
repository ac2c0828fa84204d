"""Cell parsing, time repair and data-quality checks shared by all readers; builds the :class:`DrillingLog`.

Order of operations (one pass per channel, on the rows kept by the time repair):

1. **Time**: rows with an empty or unparseable time are dropped; rows earlier than an earlier row are
   stable-sorted into place (``non_monotonic = "sort"``) or dropped (``"drop"``); rows repeating an earlier
   timestamp are dropped, the first is kept. Gaps longer than ``gap_factor`` × the median interval are listed.
2. **Cells**: empty cells, null markers (numeric, matched to 1e-9 relative, or text, case-insensitive), text
   that is not a number and literal NaN/inf become NaN, each counted separately.
3. **Units**: the mapping's ``scale`` is applied, then the pint conversion to SI (:mod:`drill_env.io.units`).
4. **Unit-mistake check**: the 95th percentile of the non-zero magnitudes is compared with a typical band per
   channel (:data:`TYPICAL_P95_SI`); a value outside is reported with the likely factor, never rescaled.
5. **Range check**: values outside :data:`DEFAULT_RANGES_SI` (overridable) become NaN, counted.
6. **Sample-and-hold**: runs of at least ``hold_min_samples`` identical consecutive non-zero values on the
   measured channels (:data:`HOLD_CHANNELS`) are counted; with ``hold_action = "nan"`` the repeats (all but
   the first of each run) become NaN. Depths and block position are excluded: they are legitimately constant
   for long stretches.
"""

from __future__ import annotations

import datetime as _dt
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from drill_env.io import units as _units
from drill_env.io.log import (
    CANONICAL_CHANNELS,
    ChannelQuality,
    DrillingLog,
    Gap,
    QualityReport,
)
from drill_env.io.rigcodes import RIG_CODE_TABLES, decode_rig_codes, valid_code_mask
from drill_env.units import M_PER_H

#: Plausible SI interval of each channel; values outside become NaN and are counted as out of range.
DEFAULT_RANGES_SI: dict[str, tuple[float, float]] = {
    "hole_depth": (0.0, 15000.0),  # [m]
    "bit_depth": (-50.0, 15000.0),  # [m] slightly negative with heave / datum offsets
    "block_position": (-20.0, 80.0),  # [m]
    "hookload": (-5.0e4, 1.0e7),  # [N] ~ 1000 t
    "wob": (-5.0e4, 1.0e6),  # [N] small negative values from tare drift are kept
    "rpm": (-0.5, 50.0),  # [rad/s] about -5 .. 477 rpm
    "torque": (-5.0e3, 1.5e5),  # [N·m]
    "rop": (0.0, 500.0 / M_PER_H),  # [m/s] 0 .. 500 m/h
    "flow_in": (-1.0e-3, 0.2),  # [m³/s] 0 .. 3170 gpm
    "spp": (-2.0e5, 1.0e8),  # [Pa] 0 .. 14500 psi
}

#: Typical band of the 95th percentile of |non-zero values| in SI; outside → suspected unit mistake.
TYPICAL_P95_SI: dict[str, tuple[float, float]] = {
    "hole_depth": (1.0, 2.0e4),
    "bit_depth": (1.0, 2.0e4),
    "block_position": (0.5, 80.0),
    "hookload": (1.0e4, 1.0e7),
    "wob": (2.0e3, 1.0e6),
    "rpm": (0.5, 60.0),
    "torque": (100.0, 2.0e5),
    "rop": (3.0e-5, 0.3),
    "flow_in": (1.0e-3, 0.3),
    "spp": (1.0e5, 1.5e8),
}

#: Channels checked for sample-and-hold runs by default.
HOLD_CHANNELS: tuple[str, ...] = ("hookload", "wob", "rpm", "torque", "rop", "flow_in", "spp")

_UNIT_CHECK_MIN_SAMPLES = 20

# reasons a cell is NaN, in the order they are decided
_VALID, _NULL, _EMPTY, _TEXT, _NONFINITE, _RANGE, _HOLD = range(7)


@dataclass(frozen=True)
class QualityOptions:
    """Options of the quality pass (the ``[quality]`` table of a mapping).

    Attributes:
        gap_factor: a time step longer than this × the median step is reported as a gap.
        hold_min_samples: minimum length of a run of identical values reported as sample-and-hold.
        hold_action: ``"report"`` (count only) or ``"nan"`` (also set the repeats to NaN).
        hold_channels: channels checked for sample-and-hold.
        non_monotonic: ``"sort"`` or ``"drop"`` rows that go back in time.
        ranges: per-channel SI interval overriding :data:`DEFAULT_RANGES_SI`.
        unit_check: run the unit-mistake check.
    """

    gap_factor: float = 5.0
    hold_min_samples: int = 10
    hold_action: str = "report"
    hold_channels: tuple[str, ...] = HOLD_CHANNELS
    non_monotonic: str = "sort"
    ranges: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    unit_check: bool = True

    def __post_init__(self) -> None:
        o = type(self).__name__
        if isinstance(self.gap_factor, bool) or not (
            isinstance(self.gap_factor, int | float)
            and self.gap_factor > 1.0
            and math.isfinite(self.gap_factor)
        ):
            raise ValueError(f"{o}.gap_factor must be a finite number > 1, got {self.gap_factor!r}")
        h = self.hold_min_samples
        if isinstance(h, bool) or not isinstance(h, int) or not 2 <= h <= 1_000_000:
            raise ValueError(f"{o}.hold_min_samples must be an integer in [2, 1000000], got {h!r}")
        if not isinstance(self.unit_check, bool):
            raise ValueError(f"{o}.unit_check must be true or false, got {self.unit_check!r}")
        if self.hold_action not in ("report", "nan"):
            raise ValueError(f"{o}.hold_action must be 'report' or 'nan', got {self.hold_action!r}")
        if self.non_monotonic not in ("sort", "drop"):
            raise ValueError(f"{o}.non_monotonic must be 'sort' or 'drop', got {self.non_monotonic!r}")
        if isinstance(self.hold_channels, str) or not isinstance(self.hold_channels, tuple | list):
            raise ValueError(f"{o}.hold_channels must be a list of channel names, got {self.hold_channels!r}")
        for c in self.hold_channels:
            if c not in CANONICAL_CHANNELS:
                raise ValueError(f"{o}.hold_channels: unknown channel {c!r}")
        for c, rng in self.ranges.items():
            if c not in DEFAULT_RANGES_SI:
                raise ValueError(f"{o}.ranges: unknown channel {c!r}, allowed {sorted(DEFAULT_RANGES_SI)}")
            if len(rng) != 2 or not float(rng[0]) < float(rng[1]):
                raise ValueError(f"{o}.ranges[{c!r}] must be [low, high] with low < high, got {rng!r}")

    def range_for(self, channel: str) -> tuple[float, float]:
        """SI interval used for ``channel``."""
        lo, hi = self.ranges.get(channel, DEFAULT_RANGES_SI.get(channel, (-math.inf, math.inf)))
        return float(lo), float(hi)


@dataclass(frozen=True)
class NullSpec:
    """Null markers: numbers (matched to 1e-9 relative) and texts (matched stripped, case-insensitive)."""

    numbers: tuple[float, ...] = (-999.25,)
    texts: tuple[str, ...] = ()

    @staticmethod
    def from_values(values: Sequence[Any], where: str = "nulls.values") -> NullSpec:
        """Split a TOML list of numbers and strings into a NullSpec."""
        nums: list[float] = []
        texts: list[str] = []
        for v in values:
            if isinstance(v, bool):
                raise ValueError(f"{where}: a null marker must be a number or a string, got {v!r}")
            if isinstance(v, int | float):
                nums.append(float(v))
            elif isinstance(v, str):
                try:
                    nums.append(float(v))
                except ValueError:
                    texts.append(v.strip().lower())
            else:
                raise ValueError(f"{where}: a null marker must be a number or a string, got {v!r}")
        return NullSpec(tuple(nums), tuple(texts))


@dataclass
class RawChannel:
    """One channel as read from a file, before cleaning.

    Attributes:
        channel: canonical channel name, or the extra channel's name when ``extra``.
        source: column / mnemonic in the file.
        unit: unit as written (file or mapping).
        cells: one entry per data row: strings (CSV, WITSML) or floats (LAS).
        scale: multiplier from the mapping, applied before unit conversion.
        extra: a non-canonical channel (converted to SI base units, no range or unit check).
        nulls: per-channel null markers overriding the file's (WITSML per-curve ``nullValue``).
    """

    channel: str
    source: str
    unit: str
    cells: Any
    scale: float = 1.0
    extra: bool = False
    nulls: NullSpec | None = None


def _to_float_array(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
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


def parse_cells(cells: Any, nulls: NullSpec) -> tuple[np.ndarray, np.ndarray]:
    """Turn raw cells into floats and a per-cell reason code (0 valid, 1 null, 2 empty, 3 text, 4 non-finite).

    Numeric input (e.g. from lasio) skips the text steps; a NaN there counts as non-finite.
    """
    arr = np.asarray(cells)
    reason = np.zeros(arr.shape, np.int8)
    if arr.dtype.kind in "fiub":
        v = arr.astype(np.float64)
    else:
        s = np.char.strip(arr.astype(str))
        empty = s == ""
        reason[empty] = _EMPTY
        if nulls.texts:
            tnull = ~empty & np.isin(np.char.lower(s), list(nulls.texts))
            reason[tnull] = _NULL
        todo = reason == _VALID
        v = np.full(arr.shape, np.nan)
        vals, bad = _to_float_array(s[todo])
        v[todo] = vals
        idx = np.flatnonzero(todo)
        reason[idx[bad]] = _TEXT
    for nv in nulls.numbers:
        hit = (reason == _VALID) & np.isclose(v, nv, rtol=0.0, atol=1e-9 * max(1.0, abs(nv)))
        reason[hit] = _NULL
    reason[(reason == _VALID) & ~np.isfinite(v)] = _NONFINITE
    v[reason != _VALID] = np.nan
    return v, reason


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
            v[ok], _ = _to_float_array(s[ok])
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


def find_holds(values: np.ndarray, min_samples: int) -> list[tuple[int, int]]:
    """Runs ``(start, stop)`` of at least ``min_samples`` identical consecutive finite non-zero values."""
    v = np.asarray(values, dtype=np.float64)
    if v.size < min_samples:
        return []
    with np.errstate(invalid="ignore"):
        same = (v[1:] == v[:-1]) & np.isfinite(v[1:]) & (v[1:] != 0.0)
    padded = np.concatenate([[False], same, [False]]).astype(np.int8)
    d = np.diff(padded)
    starts, stops = np.flatnonzero(d == 1), np.flatnonzero(d == -1)  # indices into `same`
    # a run of k True in `same` starting at j covers samples j .. j+k
    return [(int(a), int(b) + 1) for a, b in zip(starts, stops) if (b - a) + 1 >= min_samples]


def hole_depth_decreases(time_s: np.ndarray, hole_depth_m: np.ndarray, min_drop_m: float = 0.5) -> str:
    """A note when hole depth goes down by more than ``min_drop_m`` between valid samples (a sidetrack or a
    depth reset; hole depth should never decrease), else ``""``. The values are kept as they are."""
    ok = np.flatnonzero(np.isfinite(hole_depth_m))
    if ok.size < 2:
        return ""
    d = np.diff(hole_depth_m[ok])
    drops = np.flatnonzero(d < -min_drop_m)
    if drops.size == 0:
        return ""
    k = drops[np.argmin(d[drops])]
    return (
        f"hole_depth decreases {drops.size} times by more than {min_drop_m:g} m (largest {-d[k]:.1f} m at "
        f"t = {time_s[ok[k + 1]]:.0f} s): a sidetrack or a depth reset? Kept as read"
    )


def depth_units_mismatch(hole_depth_m: np.ndarray, bit_depth_m: np.ndarray) -> str:
    """A warning when hole and bit depth differ by about the ft/m factor (one is in the wrong unit), else ``""``.

    Compares the 95th percentiles: the bit reaches the bottom of the hole at some point of a drilling log, so the
    two agree within a few per cent unless one was read in the wrong unit.
    """
    h, b = hole_depth_m[np.isfinite(hole_depth_m)], bit_depth_m[np.isfinite(bit_depth_m)]
    if h.size < 10 or b.size < 10:
        return ""
    ph, pb = float(np.percentile(h, 95)), float(np.percentile(b, 95))
    if ph <= 0.0 or pb <= 0.0:
        return ""
    r = ph / pb
    ft = 1.0 / 0.3048
    for k, what in (
        (ft, "bit depth in ft read as m, or hole depth"),
        (1.0 / ft, "hole depth in ft read as m, or bit depth"),
    ):
        if abs(r / k - 1.0) < 0.05:
            return (
                f"hole depth and bit depth differ by a factor {r:.3f} (95th percentiles {ph:.1f} m and {pb:.1f} m): "
                f"{what} in m read as ft? Check the units in the mapping"
            )
    return ""


def _longest_nan_s(t: np.ndarray, v: np.ndarray) -> float:
    nan = ~np.isfinite(v)
    if not nan.any():
        return 0.0
    d = np.diff(np.concatenate([[0], nan.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    return float(np.max(t[stops - 1] - t[starts]))


def check_unit(channel: str, values_si: np.ndarray, source_unit: str) -> tuple[str, ...]:
    """Suspected unit mistake of a channel, as messages (empty when plausible or too few non-zero values)."""
    band = TYPICAL_P95_SI.get(channel)
    if band is None:
        return ()
    a = np.abs(values_si[np.isfinite(values_si)])
    a = a[a > 0]
    if a.size < _UNIT_CHECK_MIN_SAMPLES:
        return ()
    p95 = float(np.percentile(a, 95))
    lo, hi = band
    si = _units.si_label(channel)
    if lo <= p95 <= hi:
        return ()
    if p95 < lo:
        k = 10.0 ** math.ceil(math.log10(lo / p95))
        hint = f"values look about ×{k:g} too small"
    else:
        k = 10.0 ** math.ceil(math.log10(p95 / hi))
        hint = f"values look about ×{k:g} too large"
    return (
        f"95th percentile of |{channel}| is {p95:.4g} {si}, outside the typical {lo:g}..{hi:g} {si}; "
        f"the source unit {source_unit!r} may be wrong ({hint}). Not rescaled: set `scale` in the mapping "
        "if the unit is indeed wrong.",
    )


def _clean_channel(
    raw: RawChannel,
    rows: np.ndarray,
    t: np.ndarray,
    file_nulls: NullSpec,
    options: QualityOptions,
    rig_codes: str | None,
) -> tuple[np.ndarray, str, ChannelQuality, np.ndarray | None]:
    cells = np.asarray(raw.cells)
    v, reason = parse_cells(cells[rows], raw.nulls or file_nulls)
    warnings: tuple[str, ...] = ()
    raw_codes: np.ndarray | None = None
    rng = (-math.inf, math.inf)
    if raw.extra:
        f, off, label = _units.base_si_affine(raw.unit)
        v = v * raw.scale * f + off
    elif raw.channel == "rig_state":
        table = rig_codes or "rigstate"
        if table not in RIG_CODE_TABLES:
            raise ValueError(f"rig-state code table must be one of {RIG_CODE_TABLES}, got {table!r}")
        label = _units.si_label("rig_state")
        _units.channel_factor("rig_state", raw.unit)  # must be dimensionless
        v = v * raw.scale
        bad = (reason == _VALID) & ~valid_code_mask(v, table)
        reason[bad] = _RANGE
        v[bad] = np.nan
        raw_codes = v.copy()
        v = decode_rig_codes(v, table)
    else:
        v, label = _units.to_si(v * raw.scale, raw.unit, raw.channel)
        if options.unit_check:
            warnings = check_unit(raw.channel, v, raw.unit)
        rng = options.range_for(raw.channel)
        with np.errstate(invalid="ignore"):
            out = (reason == _VALID) & ((v < rng[0]) | (v > rng[1]))
        reason[out] = _RANGE
        v[out] = np.nan
    n_runs = n_held = n_removed = 0
    if not raw.extra and raw.channel in options.hold_channels:
        runs = find_holds(v, options.hold_min_samples)
        n_runs = len(runs)
        n_held = sum(b - a - 1 for a, b in runs)
        if options.hold_action == "nan" and runs:
            for a, b in runs:
                reason[a + 1 : b] = _HOLD
                v[a + 1 : b] = np.nan
            n_removed = n_held
    counts = np.bincount(reason, minlength=7)
    q = ChannelQuality(
        channel=raw.channel,
        source=raw.source,
        source_unit=raw.unit,
        si_unit=label,
        scale=float(raw.scale),
        n_total=int(v.size),
        n_valid=int(counts[_VALID]),
        n_null_marker=int(counts[_NULL]),
        n_empty=int(counts[_EMPTY]),
        n_unparseable=int(counts[_TEXT]),
        n_nonfinite=int(counts[_NONFINITE]),
        n_out_of_range=int(counts[_RANGE]),
        n_hold_runs=n_runs,
        n_hold_samples=n_held,
        n_hold_removed=n_removed,
        longest_missing_s=_longest_nan_s(t, v),
        valid_range=rng,
        unit_warnings=warnings,
    )
    return v, label, q, raw_codes


def assemble_log(
    *,
    source: str,
    time_cells: Any,
    time_format: str | None,
    time_unit: str | None,
    channels: Sequence[RawChannel],
    nulls: NullSpec,
    options: QualityOptions | None = None,
    rig_codes: str | None = None,
    notes: Sequence[str] = (),
    n_ragged_rows: int = 0,
    rejected: Mapping[str, str] | None = None,
) -> DrillingLog:
    """Run the quality pass on raw columns and build the :class:`DrillingLog` (see module docstring).

    Args:
        source: file name for messages and the report.
        time_cells: raw time cells, one per data row.
        time_format, time_unit: as in :func:`parse_time`.
        channels: raw channels, each with one cell per data row.
        nulls: the file's null markers.
        options: quality options.
        rig_codes: code table of the ``rig_state`` channel, if any.
        notes: reader notes added to the report.
        n_ragged_rows: CSV rows with a wrong number of fields.
        rejected: channels found but not used, with the reason (for the report).

    Raises:
        LogFormatError: no row with a valid time.
    """
    from drill_env.io.log import LogFormatError

    opts = options or QualityOptions()
    n_rows = len(time_cells)
    for raw in channels:
        if len(raw.cells) != n_rows:
            raise LogFormatError(
                f"{source}: channel {raw.channel!r} has {len(raw.cells)} rows, time has {n_rows}"
            )
    try:
        t_abs, absolute, tnotes = parse_time(time_cells, time_format, time_unit)
    except LogFormatError as exc:
        raise LogFormatError(f"{source}: {exc}") from None
    warnings: list[str] = []
    naive = any("had no time zone" in n for n in tnotes)
    dst = dst_warning(t_abs, int(naive))
    if dst:
        warnings.append(dst)
    rep = repair_time(t_abs, opts.non_monotonic)
    if rep.keep.size == 0:
        raise LogFormatError(
            f"{source}: no row has a valid time (format {time_format!r}, {n_rows} rows); check [time] in the mapping"
        )
    tk = t_abs[rep.keep]
    t0 = float(tk[0])
    time_s = tk - t0
    start = _dt.datetime.fromtimestamp(t0, tz=_dt.timezone.utc) if absolute else None
    med, gaps = find_gaps(time_s, opts.gap_factor)
    chans: dict[str, np.ndarray] = {}
    unit_labels: dict[str, str] = {}
    extra: dict[str, np.ndarray] = {}
    extra_units: dict[str, str] = {}
    cq: dict[str, ChannelQuality] = {}
    raw_codes: np.ndarray | None = None
    for raw in channels:
        v, label, q, rc = _clean_channel(raw, rep.keep, time_s, nulls, opts, rig_codes)
        cq[raw.channel] = q
        if raw.extra:
            extra[raw.channel], extra_units[raw.channel] = v, label
        else:
            chans[raw.channel], unit_labels[raw.channel] = v, label
        if rc is not None:
            raw_codes = rc
    order = {c: i for i, c in enumerate(CANONICAL_CHANNELS)}
    chans = dict(sorted(chans.items(), key=lambda kv: order[kv[0]]))
    if "hole_depth" in chans:
        dnote = hole_depth_decreases(time_s, chans["hole_depth"])
        if dnote:
            tnotes.append(dnote)
    if "hole_depth" in chans and "bit_depth" in chans:
        w = depth_units_mismatch(chans["hole_depth"], chans["bit_depth"])
        if w:
            warnings.append(w)
    n_lost = n_rows - int(rep.keep.size)
    if n_lost > 0.1 * n_rows:
        warnings.append(
            f"{n_lost} of {n_rows} rows dropped by the time repair (bad time {rep.n_bad_time}, out of order "
            f"{rep.n_out_of_order} [{opts.non_monotonic}], duplicate time {rep.n_duplicate_time})"
        )
    report = QualityReport(
        source=source,
        n_rows_read=n_rows,
        n_rows_kept=int(rep.keep.size),
        n_bad_time=rep.n_bad_time,
        n_out_of_order=rep.n_out_of_order,
        n_duplicate_time=rep.n_duplicate_time,
        n_ragged_rows=n_ragged_rows,
        non_monotonic=opts.non_monotonic,
        median_dt_s=med,
        gap_factor=float(opts.gap_factor),
        gaps=gaps,
        channels=cq,
        rejected=dict(rejected or {}),
        notes=tuple(notes) + tuple(tnotes),
        warnings=tuple(warnings),
    )
    return DrillingLog(
        time_s=time_s,
        channels=chans,
        units=unit_labels,
        quality=report,
        start_time=start,
        source=source,
        rig_codes=rig_codes if "rig_state" in chans else None,
        raw_rig_codes=raw_codes,
        extra=extra,
        extra_units=extra_units,
    )
