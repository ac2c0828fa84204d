"""The common in-memory result of every reader: :class:`DrillingLog` (its :class:`QualityReport` is in
:mod:`drill_env.io.report`).

A log is a strictly increasing time axis (seconds from the first kept sample, plus the absolute start time when
the file has one) and a set of canonical channels in SI units (:data:`CANONICAL_CHANNELS`). Missing values are
NaN and every one of them is counted in the report, by reason: null marker, empty cell, text that is not a
number, non-finite literal, out of the plausible range, or removed as sample-and-hold. The counts of one channel
always add up to the number of kept samples (see :meth:`ChannelQuality.n_accounted`).
"""

from __future__ import annotations

import csv
import datetime as _dt
import os
import types
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drill_env.io.holesize import HoleSizes
from drill_env.io.report import ChannelQuality, Gap, QualityReport

__all__ = [
    "CANONICAL_CHANNELS",
    "ChannelQuality",
    "DrillingLog",
    "Gap",
    "LogFormatError",
    "MappingError",
    "QualityReport",
    "unit_suffix",
]

#: Canonical channel names, in display order.
CANONICAL_CHANNELS: tuple[str, ...] = (
    "hole_depth",
    "bit_depth",
    "block_position",
    "hookload",
    "wob",
    "rpm",
    "torque",
    "rop",
    "flow_in",
    "spp",
    "rig_state",
    "hole_diameter",
    "tvd",
)


class LogFormatError(ValueError):
    """A data file cannot be read: not well-formed, missing a required part, or inconsistent."""


class MappingError(ValueError):
    """A mapping (TOML or dict) is invalid: unknown key or channel, missing column, bad unit."""


_SUFFIX = {"1": "", "N·m": "N_m", "m³/s": "m3_per_s", "m³": "m3", "kg/m³": "kg_per_m3"}


def unit_suffix(label: str) -> str:
    """Column-name suffix of an SI unit label: ``"m"`` → ``"m"``, ``"N·m"`` → ``"N_m"``, ``"rad/s"`` →
    ``"rad_per_s"``, ``"m³/s"`` → ``"m3_per_s"``, ``"1"`` → ``""`` (codes and ratios carry no suffix)."""
    if label in _SUFFIX:
        return _SUFFIX[label]
    s = label.replace("·", "_").replace("*", "_").replace("³", "3").replace("²", "2").replace(" ", "")
    if s.startswith("1/"):
        return "per_" + s[2:].replace("/", "_per_")
    return s.replace("/", "_per_")


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=np.float64, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class DrillingLog:
    """A drilling log in SI on a strictly increasing time axis.

    Attributes:
        time_s: sample times relative to the first sample (``time_s[0] == 0``). # [s]
        channels: canonical channel name → values in SI (NaN where missing); arrays are read-only.
        units: channel name → SI unit label (``"m"``, ``"N"``, ``"N·m"``, ``"rad/s"``, ``"m/s"``, ``"m³/s"``,
            ``"Pa"``, ``"1"``). The ``rpm`` channel is a rotary speed in rad/s.
        quality: what was dropped or repaired.
        start_time: absolute time of the first sample (timezone-aware), ``None`` for relative-time files.
        source: the file read.
        rig_codes: code table used to decode ``rig_state`` (``"wits"``, ``"volve"``, ``"rigstate"``) or None.
        raw_rig_codes: the activity codes as read (float, NaN where missing), or None.
        extra: non-canonical channels the mapping asked for, in SI base units (``extra_units``).
        extra_units: unit label of each extra channel.
        index: ``"time"`` (a clock) or ``"depth"`` (a depth-indexed log such as USROP: one row per depth step, no
            clock; ``time_s`` is then the drilling time rebuilt from the log's own ROP, ∫ dMD / ROP, which is
            honest for a duration and a schedule but circular for anything that compares depth progress over time
            with the ROP, so such checks are skipped on it).
        hole_sizes: the bit diameters by depth the mapping's ``[well] bit_diameter_in`` gives, or None.
    """

    time_s: np.ndarray  # [s]
    channels: Mapping[str, np.ndarray]
    units: Mapping[str, str]
    quality: QualityReport
    start_time: _dt.datetime | None = None
    source: str = ""
    rig_codes: str | None = None
    raw_rig_codes: np.ndarray | None = None
    extra: Mapping[str, np.ndarray] = field(default_factory=dict)
    extra_units: Mapping[str, str] = field(default_factory=dict)
    index: str = "time"
    hole_sizes: HoleSizes | None = None

    def __post_init__(self) -> None:
        if self.index not in ("time", "depth"):
            raise ValueError(f"DrillingLog.index must be 'time' or 'depth', got {self.index!r}")
        t = _readonly(self.time_s)
        if t.ndim != 1:
            raise ValueError(f"DrillingLog.time_s must be 1-D, got shape {t.shape}")
        if t.size and (not np.all(np.isfinite(t)) or t[0] != 0.0 or np.any(np.diff(t) <= 0.0)):
            raise ValueError("DrillingLog.time_s must be finite, start at 0 and be strictly increasing")
        object.__setattr__(self, "time_s", t)
        chans: dict[str, np.ndarray] = {}
        for name, values in self.channels.items():
            if name not in CANONICAL_CHANNELS:
                raise ValueError(
                    f"DrillingLog.channels: unknown channel {name!r}, allowed {CANONICAL_CHANNELS}"
                )
            if name not in self.units:
                raise ValueError(f"DrillingLog.units has no unit for channel {name!r}")
            v = _readonly(values)
            if v.shape != t.shape:
                raise ValueError(f"DrillingLog.channels[{name!r}] has shape {v.shape}, time_s has {t.shape}")
            chans[name] = v
        extra: dict[str, np.ndarray] = {}
        for name, values in self.extra.items():
            v = _readonly(values)
            if v.shape != t.shape:
                raise ValueError(f"DrillingLog.extra[{name!r}] has shape {v.shape}, time_s has {t.shape}")
            if name not in self.extra_units:
                raise ValueError(f"DrillingLog.extra_units has no unit for {name!r}")
            extra[name] = v
        object.__setattr__(self, "channels", types.MappingProxyType(chans))
        object.__setattr__(self, "units", types.MappingProxyType({k: self.units[k] for k in chans}))
        object.__setattr__(self, "extra", types.MappingProxyType(extra))
        object.__setattr__(
            self, "extra_units", types.MappingProxyType({k: self.extra_units[k] for k in extra})
        )
        if self.raw_rig_codes is not None:
            r = _readonly(self.raw_rig_codes)
            if r.shape != t.shape:
                raise ValueError(f"DrillingLog.raw_rig_codes has shape {r.shape}, time_s has {t.shape}")
            object.__setattr__(self, "raw_rig_codes", r)
        if self.start_time is not None and self.start_time.tzinfo is None:
            raise ValueError("DrillingLog.start_time must be timezone-aware (use UTC when unknown)")

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.time_s.size)

    @property
    def duration_s(self) -> float:
        """Time from the first to the last sample. # [s]"""
        return float(self.time_s[-1]) if self.time_s.size else 0.0

    def __len__(self) -> int:
        return self.n_samples

    def __contains__(self, name: object) -> bool:
        return name in self.channels or name in self.extra

    def __getitem__(self, name: str) -> np.ndarray:
        if name in self.channels:
            return self.channels[name]
        if name in self.extra:
            return self.extra[name]
        raise KeyError(
            f"{name!r} not in this log; it has {sorted(self.channels)} and extra {sorted(self.extra)}"
        )

    def get(self, name: str) -> np.ndarray | None:
        """The channel, or None when the log does not have it."""
        return self.channels.get(name, self.extra.get(name))

    def absolute_time(self) -> np.ndarray:
        """Sample times as ``datetime64[ns]`` in UTC. Raises ValueError for relative-time logs."""
        if self.start_time is None:
            raise ValueError(f"{self.source or 'log'} has relative time only (start_time is None)")
        t0 = np.datetime64(self.start_time.astimezone(_dt.timezone.utc).replace(tzinfo=None), "ns")
        return t0 + np.round(self.time_s * 1e9).astype("timedelta64[ns]")

    def rpm_rev_per_min(self) -> np.ndarray:
        """The rotary speed channel in revolutions per minute (it is stored in rad/s)."""
        from drill_env.io.units import rad_per_s_to_rpm

        return np.asarray(rad_per_s_to_rpm(self["rpm"]))

    def column_name(self, name: str) -> str:
        """Name of a channel with its SI unit, as used in CSV output: ``hookload_N``, ``rpm_rad_per_s``,
        ``torque_N_m``, ``rop_m_per_s``; ``rig_state`` stays bare (a code)."""
        unit = self.units.get(name, self.extra_units.get(name))
        if unit is None:
            raise KeyError(f"{name!r} not in this log")
        suffix = unit_suffix(unit)
        return f"{name}_{suffix}" if suffix else name

    def to_columns(self, *, include_extra: bool = True) -> dict[str, np.ndarray]:
        """``time_s`` then every channel (SI, NaN where missing) keyed by :meth:`column_name`."""
        out: dict[str, np.ndarray] = {"time_s": self.time_s}
        names = list(self.channels) + (list(self.extra) if include_extra else [])
        out.update({self.column_name(n): self[n] for n in names})
        return out

    def write_csv(self, path: str | os.PathLike[str], *, include_extra: bool = True) -> Path:
        """Write :meth:`to_columns` as CSV (empty cells where NaN); returns the path."""
        cols = self.to_columns(include_extra=include_extra)
        p = Path(path)
        with open(p, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(list(cols))
            for row in zip(*cols.values()):
                w.writerow(["" if not np.isfinite(v) else repr(float(v)) for v in row])
        return p

    def slice(self, start: int, stop: int) -> DrillingLog:
        """Samples ``start:stop`` as a new log, time re-zeroed at ``start``; the report is kept as is."""
        n = self.n_samples
        if not (0 <= start < stop <= n):
            raise ValueError(f"DrillingLog.slice needs 0 <= start < stop <= {n}, got {start}, {stop}")
        t0 = float(self.time_s[start])
        st = None if self.start_time is None else self.start_time + _dt.timedelta(seconds=t0)
        return DrillingLog(
            time_s=self.time_s[start:stop] - t0,
            channels={k: v[start:stop] for k, v in self.channels.items()},
            units=dict(self.units),
            quality=self.quality,
            start_time=st,
            source=self.source,
            rig_codes=self.rig_codes,
            raw_rig_codes=None if self.raw_rig_codes is None else self.raw_rig_codes[start:stop],
            extra={k: v[start:stop] for k, v in self.extra.items()},
            extra_units=dict(self.extra_units),
            index=self.index,
            hole_sizes=self.hole_sizes,
        )

    def summary(self) -> str:
        """One line per channel with SI range, then the quality report."""
        head = (
            f"DrillingLog from {self.source or '?'}: {self.n_samples} samples over {self.duration_s:.1f} s"
            + (f", start {self.start_time.isoformat()}" if self.start_time else "")
        )
        lines = [head]
        for name, v in list(self.channels.items()) + list(self.extra.items()):
            unit = self.units.get(name, self.extra_units.get(name, ""))
            fin = v[np.isfinite(v)]
            rng = f"{fin.min():.4g} .. {fin.max():.4g}" if fin.size else "all NaN"
            lines.append(f"  {name:15s} [{unit}] {rng}  ({fin.size}/{v.size} valid)")
        return "\n".join(lines) + "\n" + self.quality.summary()
