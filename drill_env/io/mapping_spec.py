"""The validated form of a mapping: :class:`LogMapping` and its tables (format in :mod:`drill_env.io.mapping`)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from drill_env.io.holesize import HoleSizes
from drill_env.io.quality import NullSpec, QualityOptions

__all__ = ["ChannelSpec", "CsvSpec", "DepthSpec", "LogMapping", "RigStateSpec", "TimeSpec"]


@dataclass(frozen=True)
class ChannelSpec:
    """Where one channel comes from.

    Attributes:
        column: CSV column name or 0-based index, or WITSML/LAS mnemonic.
        unit: unit of the raw values; None → the file's unit (WITSML/LAS only).
        scale: multiplier applied to the raw values before unit conversion.
    """

    column: str | int
    unit: str | None = None
    scale: float = 1.0


@dataclass(frozen=True)
class CsvSpec:
    """The ``[csv]`` table."""

    header: bool = True
    columns: tuple[str, ...] | None = None
    delimiter: str = ","
    skip_rows: int = 0
    comment: str | None = None
    encoding: str = "utf-8-sig"
    decimal: str = "."  # "," for files written with decimal commas (then the delimiter is not ",")


@dataclass(frozen=True)
class TimeSpec:
    """The ``[time]`` table: ``format`` None means relative time in ``unit`` (None: the file's, else s)."""

    column: str | int | None = None
    format: str | None = None
    unit: str | None = None


@dataclass(frozen=True)
class DepthSpec:
    """The ``[depth]`` table of a depth-indexed log (one row per depth step, no clock): the measured-depth column
    and its unit. It is the hole and the bit depth of every row (the bit on bottom, drilling)."""

    column: str | int
    unit: str


@dataclass(frozen=True)
class RigStateSpec:
    """The ``[rig_state]`` table."""

    codes: str | None = None
    file: str | None = None
    column: int = 0
    delimiter: str | None = None


@dataclass(frozen=True)
class LogMapping:
    """A validated mapping (see the module docstring for the TOML format).

    Attributes:
        path: file it was read from (``"<dict>"`` for a dict).
        time, nulls, channels, mnemonics, extra, csv, rig_state, quality: the tables.
        match: file-name globs from ``[source] match``.
        format: forced reader from ``[source] format``, or None.
        description: ``[source] description``.
        depth: the ``[depth]`` index of a depth-indexed log (instead of ``[time]``), or None.
        hole_sizes: ``[well] bit_diameter_in``: the bit diameters by depth (:mod:`drill_env.io.holesize`), or None.
    """

    path: str = "<dict>"
    time: TimeSpec | None = None
    nulls: NullSpec | None = None
    channels: Mapping[str, ChannelSpec] = field(default_factory=dict)
    mnemonics: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    extra: Mapping[str, ChannelSpec] = field(default_factory=dict)
    csv: CsvSpec = field(default_factory=CsvSpec)
    rig_state: RigStateSpec = field(default_factory=RigStateSpec)
    quality: QualityOptions = field(default_factory=QualityOptions)
    match: tuple[str, ...] = ()
    format: str | None = None
    description: str = ""
    hole_sizes: HoleSizes | None = None
    depth: DepthSpec | None = None

    @property
    def directory(self) -> Path | None:
        """Folder of the mapping file, or None for a dict."""
        return None if self.path.startswith("<") else Path(self.path).parent
