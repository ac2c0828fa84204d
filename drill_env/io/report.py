"""What a reader found and did: :class:`QualityReport` with one :class:`ChannelQuality` per channel and the
:class:`Gap` s of the time axis.

Every NaN of a channel is counted by reason (null marker, empty cell, text, non-finite literal, out of range,
removed as sample-and-hold), so the counts of one channel always add up to the kept samples
(:meth:`ChannelQuality.n_accounted`).
"""

from __future__ import annotations

import types
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["ChannelQuality", "Gap", "QualityReport"]


@dataclass(frozen=True)
class Gap:
    """A hole in the time axis longer than ``gap_factor`` × the median sampling interval.

    Attributes:
        index: index of the last sample before the gap (the next sample is ``index + 1``).
        start_s: time of that sample. # [s]
        duration_s: time to the next sample. # [s]
    """

    index: int
    start_s: float  # [s]
    duration_s: float  # [s]


@dataclass(frozen=True)
class ChannelQuality:
    """What was found and done on one channel. All counts are samples among the kept rows.

    Attributes:
        channel: canonical (or extra) channel name.
        source: column or mnemonic it was read from.
        source_unit: unit as written in the file or mapping.
        si_unit: unit the values are stored in.
        scale: multiplier the mapping asked for, applied before the unit conversion.
        n_total: kept samples.
        n_valid: finite values left in the channel.
        n_null_marker: cells equal to a null marker (e.g. -999.25) → NaN.
        n_empty: empty cells → NaN.
        n_unparseable: text that is not a number → NaN.
        n_nonfinite: literal NaN/inf in the file → NaN.
        n_out_of_range: values outside the plausible SI range ``valid_range`` (or invalid codes) → NaN.
        n_hold_runs: runs of identical consecutive non-zero values at least ``hold_min_samples`` long.
        n_hold_samples: samples in those runs after the first of each (the repeated ones).
        n_hold_removed: of those, how many were set to NaN (0 unless ``hold_action = "nan"``).
        longest_missing_s: longest stretch of consecutive NaN samples, first to last NaN time. # [s]
        valid_range: plausible SI interval used for the range check.
        unit_warnings: suspected unit mistakes (reported, never silently rescaled).
    """

    channel: str
    source: str
    source_unit: str
    si_unit: str
    scale: float
    n_total: int
    n_valid: int
    n_null_marker: int = 0
    n_empty: int = 0
    n_unparseable: int = 0
    n_nonfinite: int = 0
    n_out_of_range: int = 0
    n_hold_runs: int = 0
    n_hold_samples: int = 0
    n_hold_removed: int = 0
    longest_missing_s: float = 0.0  # [s]
    valid_range: tuple[float, float] = (-np.inf, np.inf)
    unit_warnings: tuple[str, ...] = ()

    @property
    def n_missing(self) -> int:
        """Samples that are NaN in the channel."""
        return self.n_total - self.n_valid

    @property
    def n_accounted(self) -> int:
        """Sum of valid and every NaN reason; equals ``n_total`` by construction."""
        return (
            self.n_valid
            + self.n_null_marker
            + self.n_empty
            + self.n_unparseable
            + self.n_nonfinite
            + self.n_out_of_range
            + self.n_hold_removed
        )

    @property
    def fraction_missing(self) -> float:
        """Share of kept samples that are NaN, in [0, 1]."""
        return self.n_missing / self.n_total if self.n_total else 0.0


@dataclass(frozen=True)
class QualityReport:
    """Row-level and per-channel account of what was dropped or repaired while reading a log.

    Attributes:
        source: file the log came from.
        n_rows_read: data rows in the file.
        n_rows_kept: rows in the log after the time repair.
        n_bad_time: rows dropped because their timestamp was empty or unparseable.
        n_out_of_order: rows whose time was earlier than an earlier row's (sorted or dropped, see
            ``non_monotonic``).
        n_duplicate_time: rows dropped because their timestamp repeated an earlier kept row (first kept).
        n_ragged_rows: CSV rows with too few (padded with empty cells) or too many fields (extra ignored).
        non_monotonic: ``"sort"`` (stable sort by time) or ``"drop"`` (rows going back in time removed).
        median_dt_s: median sampling interval of the kept rows. # [s]
        gap_factor: k, a gap is an interval longer than k × ``median_dt_s``.
        gaps: the gaps found.
        channels: per-channel report, keyed by channel name (canonical and extra).
        rejected: channel → reason, for curves found in the file but not used (e.g. a unit pint does not
            know or of the wrong dimension); such a channel is absent from the log, never guessed.
        notes: anything else worth knowing (assumed time zone, unmapped columns, ...).
        warnings: findings that may make results silently wrong (depth channels in different units, timestamps
            that look like a DST fall-back, many rows dropped, ...): a replay repeats them in ``summary.json``
            ``notes`` and on stderr.
    """

    source: str
    n_rows_read: int
    n_rows_kept: int
    n_bad_time: int = 0
    n_out_of_order: int = 0
    n_duplicate_time: int = 0
    n_ragged_rows: int = 0
    non_monotonic: str = "sort"
    median_dt_s: float = float("nan")  # [s]
    gap_factor: float = 5.0
    gaps: tuple[Gap, ...] = ()
    channels: Mapping[str, ChannelQuality] = field(default_factory=dict)
    rejected: Mapping[str, str] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "channels", types.MappingProxyType(dict(self.channels)))
        object.__setattr__(self, "rejected", types.MappingProxyType(dict(self.rejected)))

    @property
    def n_rows_dropped(self) -> int:
        """Rows read but not in the log."""
        return self.n_rows_read - self.n_rows_kept

    @property
    def unit_warnings(self) -> tuple[str, ...]:
        """All suspected unit mistakes, prefixed by channel."""
        return tuple(f"{c}: {w}" for c, q in self.channels.items() for w in q.unit_warnings)

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python form (JSON-serialisable) of the report."""
        return {
            "source": self.source,
            "n_rows_read": self.n_rows_read,
            "n_rows_kept": self.n_rows_kept,
            "n_bad_time": self.n_bad_time,
            "n_out_of_order": self.n_out_of_order,
            "n_duplicate_time": self.n_duplicate_time,
            "n_ragged_rows": self.n_ragged_rows,
            "non_monotonic": self.non_monotonic,
            "median_dt_s": self.median_dt_s,
            "gap_factor": self.gap_factor,
            "gaps": [{"index": g.index, "start_s": g.start_s, "duration_s": g.duration_s} for g in self.gaps],
            "channels": {
                name: {
                    "source": q.source,
                    "source_unit": q.source_unit,
                    "si_unit": q.si_unit,
                    "scale": q.scale,
                    "n_total": q.n_total,
                    "n_valid": q.n_valid,
                    "n_null_marker": q.n_null_marker,
                    "n_empty": q.n_empty,
                    "n_unparseable": q.n_unparseable,
                    "n_nonfinite": q.n_nonfinite,
                    "n_out_of_range": q.n_out_of_range,
                    "n_hold_runs": q.n_hold_runs,
                    "n_hold_samples": q.n_hold_samples,
                    "n_hold_removed": q.n_hold_removed,
                    "longest_missing_s": q.longest_missing_s,
                    "valid_range": list(q.valid_range),
                    "unit_warnings": list(q.unit_warnings),
                }
                for name, q in self.channels.items()
            },
            "rejected": dict(self.rejected),
            "notes": list(self.notes),
            "warnings": list(self.warnings),
        }

    def summary(self) -> str:
        """A short human-readable table of the report."""
        lines = [
            f"{self.source}: {self.n_rows_read} rows read, {self.n_rows_kept} kept "
            f"(bad time {self.n_bad_time}, out of order {self.n_out_of_order} [{self.non_monotonic}], "
            f"duplicate time {self.n_duplicate_time}, ragged {self.n_ragged_rows}); "
            f"median dt {self.median_dt_s:.3g} s, {len(self.gaps)} gaps > {self.gap_factor:g}× median",
            f"{'channel':15s} {'source':28s} {'unit':>8s} {'valid%':>7s} {'null':>6s} {'empty':>6s} "
            f"{'text':>5s} {'range':>6s} {'holds':>6s} {'held':>6s}",
        ]
        for name, q in self.channels.items():
            pct = 100.0 * q.n_valid / q.n_total if q.n_total else 0.0
            lines.append(
                f"{name:15s} {q.source[:28]:28s} {q.source_unit[:8]:>8s} {pct:7.1f} {q.n_null_marker:6d} "
                f"{q.n_empty:6d} {q.n_unparseable:5d} {q.n_out_of_range:6d} {q.n_hold_runs:6d} "
                f"{q.n_hold_samples:6d}"
            )
            lines.extend(f"    ! {w}" for w in q.unit_warnings)
        lines.extend(f"  rejected {c}: {why}" for c, why in self.rejected.items())
        lines.extend(f"  note: {n}" for n in self.notes)
        lines.extend(f"  WARNING: {w}" for w in self.warnings)
        return "\n".join(lines)
