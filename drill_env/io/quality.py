"""The quality pass shared by all readers: cell parsing, units, range and hold checks; builds the :class:`DrillingLog`.

The time axis is parsed and repaired by :mod:`drill_env.io.timeaxis`, the per-channel checks (holds, unit
mistakes, depth consistency) live in :mod:`drill_env.io.checks`.

Order of operations (one pass per channel, on the rows kept by the time repair):

1. **Time**: rows with an empty or unparseable time are dropped; rows earlier than an earlier row are
   stable-sorted into place (``non_monotonic = "sort"``) or dropped (``"drop"``); rows repeating an earlier
   timestamp are dropped, the first is kept. Gaps longer than ``gap_factor`` × the median interval are listed.
2. **Cells**: empty cells, null markers (numeric, matched to 1e-9 relative, or text, case-insensitive), text
   that is not a number and literal NaN/inf become NaN, each counted separately.
3. **Units**: the mapping's ``scale`` is applied, then the pint conversion to SI (:mod:`drill_env.io.units`).
4. **Unit-mistake check**: the 95th percentile of the non-zero magnitudes is compared with a typical band per
   channel (:data:`drill_env.io.checks.TYPICAL_P95_SI`); a value outside is reported with the likely factor, never rescaled.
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
from drill_env.io.checks import (
    check_unit,
    depth_units_mismatch,
    find_holds,
    hole_depth_decreases,
    longest_nan_s,
)
from drill_env.io.log import (
    CANONICAL_CHANNELS,
    ChannelQuality,
    DrillingLog,
    QualityReport,
)
from drill_env.io.report import Gap
from drill_env.io.rigcodes import RIG_CODE_TABLES, decode_rig_codes, valid_code_mask
from drill_env.io.timeaxis import (
    TimeRepair,
    dst_warning,
    find_gaps,
    parse_time,
    repair_time,
    to_float_array,
)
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
    "hole_diameter": (0.05, 1.5),  # [m] 2 .. 59 in
    "tvd": (-100.0, 15000.0),  # [m]
}

#: Channels checked for sample-and-hold runs by default.
HOLD_CHANNELS: tuple[str, ...] = ("hookload", "wob", "rpm", "torque", "rop", "flow_in", "spp")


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
        parsed: ``(values, reason)`` of :func:`parse_cells` already computed by a streaming reader (the cells
            are then not kept; ``cells`` holds the values).
    """

    channel: str
    source: str
    unit: str
    cells: Any
    scale: float = 1.0
    extra: bool = False
    nulls: NullSpec | None = None
    parsed: tuple[np.ndarray, np.ndarray] | None = None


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
        vals, bad = to_float_array(s[todo])
        v[todo] = vals
        idx = np.flatnonzero(todo)
        reason[idx[bad]] = _TEXT
    for nv in nulls.numbers:
        hit = (reason == _VALID) & np.isclose(v, nv, rtol=0.0, atol=1e-9 * max(1.0, abs(nv)))
        reason[hit] = _NULL
    reason[(reason == _VALID) & ~np.isfinite(v)] = _NONFINITE
    v[reason != _VALID] = np.nan
    return v, reason


def _clean_channel(
    raw: RawChannel,
    rows: np.ndarray,
    t: np.ndarray,
    file_nulls: NullSpec,
    options: QualityOptions,
    rig_codes: str | None,
) -> tuple[np.ndarray, str, ChannelQuality, np.ndarray | None]:
    if raw.parsed is not None:
        v, reason = raw.parsed[0][rows], raw.parsed[1][rows]  # fancy indexing: copies
    else:
        v, reason = parse_cells(np.asarray(raw.cells)[rows], raw.nulls or file_nulls)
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
        longest_missing_s=longest_nan_s(t, v),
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
    ax = _time_axis(source, time_cells, time_format, time_unit, opts)
    cl = _clean_channels(channels, ax, nulls, opts, rig_codes)
    chans = cl.channels
    _cross_checks(ax, chans, n_rows, opts)
    rep = ax.repair
    report = QualityReport(
        source=source,
        n_rows_read=n_rows,
        n_rows_kept=int(rep.keep.size),
        n_bad_time=rep.n_bad_time,
        n_out_of_order=rep.n_out_of_order,
        n_duplicate_time=rep.n_duplicate_time,
        n_ragged_rows=n_ragged_rows,
        non_monotonic=opts.non_monotonic,
        median_dt_s=ax.median_dt_s,
        gap_factor=float(opts.gap_factor),
        gaps=ax.gaps,
        channels=cl.quality,
        rejected=dict(rejected or {}),
        notes=tuple(notes) + tuple(ax.notes),
        warnings=tuple(ax.warnings),
    )
    return DrillingLog(
        time_s=ax.time_s,
        channels=chans,
        units=cl.units,
        quality=report,
        start_time=ax.start_time,
        source=source,
        rig_codes=rig_codes if "rig_state" in chans else None,
        raw_rig_codes=cl.raw_codes,
        extra=cl.extra,
        extra_units=cl.extra_units,
    )


@dataclass
class _TimeAxis:
    """The repaired time axis of a log: relative seconds of the kept rows, gaps, and what the repair found."""

    time_s: np.ndarray  # [s] from the first kept row
    start_time: _dt.datetime | None  # UTC of the first kept row (None: relative time)
    repair: TimeRepair  # the rows kept and the counts of the repair
    median_dt_s: float  # [s]
    gaps: tuple[Gap, ...]
    notes: list[str]  # the time parser's notes (and later the depth check's)
    warnings: list[str]


def _time_axis(source: str, time_cells: Any, time_format: str | None, time_unit: str | None,
               opts: QualityOptions) -> _TimeAxis:  # fmt: skip
    """Parse the time cells, warn of a DST fall-back, repair the order (``opts.non_monotonic``), find the gaps.

    Raises:
        LogFormatError: unparseable time, or no row with a valid time.
    """
    from drill_env.io.log import LogFormatError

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
            f"{source}: no row has a valid time (format {time_format!r}, {len(time_cells)} rows); check [time] in "
            "the mapping"
        )
    tk = t_abs[rep.keep]
    t0 = float(tk[0])
    time_s = tk - t0
    start = _dt.datetime.fromtimestamp(t0, tz=_dt.timezone.utc) if absolute else None
    med, gaps = find_gaps(time_s, opts.gap_factor)
    return _TimeAxis(time_s, start, rep, med, gaps, list(tnotes), warnings)


def _cross_checks(ax: _TimeAxis, chans: Mapping[str, np.ndarray], n_rows: int, opts: QualityOptions) -> None:
    """Add to ``ax``'s notes and warnings: a hole depth that goes back, hole and bit depth in different units, many
    rows dropped by the time repair."""
    if "hole_depth" in chans:
        dnote = hole_depth_decreases(ax.time_s, chans["hole_depth"])
        if dnote:
            ax.notes.append(dnote)
    if "hole_depth" in chans and "bit_depth" in chans:
        w = depth_units_mismatch(chans["hole_depth"], chans["bit_depth"])
        if w:
            ax.warnings.append(w)
    rep = ax.repair
    n_lost = n_rows - int(rep.keep.size)
    if n_lost > 0.1 * n_rows:
        ax.warnings.append(
            f"{n_lost} of {n_rows} rows dropped by the time repair (bad time {rep.n_bad_time}, out of order "
            f"{rep.n_out_of_order} [{opts.non_monotonic}], duplicate time {rep.n_duplicate_time})"
        )


@dataclass
class _Cleaned:
    """The cleaned channels of a log by kind, with their quality records."""

    channels: dict[str, np.ndarray] = field(default_factory=dict)  # canonical, in CANONICAL_CHANNELS order
    units: dict[str, str] = field(default_factory=dict)
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    extra_units: dict[str, str] = field(default_factory=dict)
    quality: dict[str, ChannelQuality] = field(default_factory=dict)
    raw_codes: np.ndarray | None = None  # the rig-state codes as read


def _clean_channels(channels: Sequence[RawChannel], ax: _TimeAxis, nulls: NullSpec, opts: QualityOptions,
                    rig_codes: str | None) -> _Cleaned:  # fmt: skip
    """Each raw channel cleaned on the kept rows (:func:`_clean_channel`)."""
    out = _Cleaned()
    for raw in channels:
        v, label, q, rc = _clean_channel(raw, ax.repair.keep, ax.time_s, nulls, opts, rig_codes)
        out.quality[raw.channel] = q
        if raw.extra:
            out.extra[raw.channel], out.extra_units[raw.channel] = v, label
        else:
            out.channels[raw.channel], out.units[raw.channel] = v, label
        if rc is not None:
            out.raw_codes = rc
    order = {c: i for i, c in enumerate(CANONICAL_CHANNELS)}
    out.channels = dict(sorted(out.channels.items(), key=lambda kv: order[kv[0]]))
    return out
