"""Column/unit mapping files (TOML) telling a reader which column is which canonical channel, in which unit.

Format (every table optional except where a reader needs it; unknown keys are errors naming the key and file)::

    [source]                       # optional description and automatic selection by load_log
    description = "Volve 15/9-F-9 A, 30 s"
    match = ["F-9A_time_30s.csv"]  # file-name globs this mapping applies to when load_log gets no mapping
    format = "csv"                 # force the reader: "csv", "witsml" or "las" (default: by extension/content)

    [csv]                          # CSV only
    header = true                  # false for header-less files: refer to fields by 0-based index (column = 0)
    columns = ["TIME", "BLKPOS", "HKLD"]  # optional names of the fields (replace the header row when given)
    delimiter = ","
    skip_rows = 0                  # lines skipped before the header (or the data when header = false)
    comment = "#"                  # lines starting with this are ignored
    encoding = "utf-8"

    [time]                         # either an absolute timestamp column with a strptime format, or relative time
    column = "TIME"                # CSV column name (or 0-based index); LAS curve mnemonic
    format = "%Y-%m-%d %H:%M:%S"   # or "iso" (ISO 8601, "Z" accepted) or "epoch" (Unix seconds)
    unit = "s"                     # omit `format` for relative time in this unit (s, min, ms, h)

    [nulls]
    values = [-999.25, "NULL"]     # numbers (matched to 1e-9 relative) and texts (case-insensitive)

    [channels]                     # any of: hole_depth, bit_depth, block_position, hookload, wob, rpm, torque,
    hole_depth = { column = "DEPT", unit = "ft" }                 # rop, flow_in, spp, rig_state
    block_position = { column = "BLKPOS", unit = "ft", scale = 1.0 }
    hookload = { column = "HKLD", unit = "klbf" }
    # `column` is a CSV column name / 0-based index, or a WITSML/LAS mnemonic; `unit` is required for CSV and
    # optional for WITSML/LAS (the file's unit is used); `scale` multiplies the raw values before the unit
    # conversion (the only way a value is ever rescaled).

    [mnemonics]                    # WITSML/LAS only: candidate mnemonics per channel, first present wins
    hookload = ["HKLD", "HKLA"]

    [extra]                        # non-canonical channels kept in DrillingLog.extra, in SI base units
    flow_out_pct = { column = "FLOWOUT", unit = "%" }

    [rig_state]
    codes = "wits"                 # "wits" | "volve" | "rigstate" (already RigState values); required with codes
    file = "RigStates.txt"         # optional auxiliary file, one code per data row, path relative to the data
    column = 0                     # field of the auxiliary file (0-based) when it has several
    delimiter = ","

    [quality]
    gap_factor = 5.0               # gap = step longer than k × median step
    hold_min_samples = 10          # sample-and-hold run length
    hold_action = "report"         # or "nan": set the repeats to NaN
    hold_channels = ["hookload", "wob", "rpm", "torque", "rop", "flow_in", "spp"]
    non_monotonic = "sort"         # or "drop"
    unit_check = true
    ranges = { wob = [-5e4, 1e6] } # plausible SI interval per channel (values outside → NaN, counted)

Mappings ship in ``drill_env/io/mappings/`` (:func:`list_mappings`); :func:`load_mapping` accepts a path, a
shipped name (``"pdc_sample1"``) or an already-parsed dict.
"""

from __future__ import annotations

import codecs
import importlib.resources
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path, PurePath, PureWindowsPath
from typing import Any

from drill_env.io import units as _units
from drill_env.io.log import CANONICAL_CHANNELS, MappingError
from drill_env.io.quality import NullSpec, QualityOptions
from drill_env.io.rigcodes import RIG_CODE_TABLES

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

_TOP_KEYS = ("source", "csv", "time", "nulls", "channels", "mnemonics", "extra", "rig_state", "quality")
_SOURCE_KEYS = ("description", "match", "format", "attribution")
_CSV_KEYS = ("header", "columns", "delimiter", "skip_rows", "comment", "encoding")
_TIME_KEYS = ("column", "format", "unit")
_CHANNEL_KEYS = ("column", "unit", "scale")
_RIG_KEYS = ("codes", "file", "column", "delimiter")
_QUALITY_KEYS = (
    "gap_factor",
    "hold_min_samples",
    "hold_action",
    "hold_channels",
    "non_monotonic",
    "unit_check",
    "ranges",
)
FORMATS = ("csv", "witsml", "las")
#: Bounds on counts a mapping may ask for (an untrusted file must not make the reader loop for hours).
MAX_SKIP_ROWS = 1_000_000
MAX_COLUMNS = 100_000
MAX_NULLS = 1_000
MAX_MAPPING_BYTES = 1_000_000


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


@dataclass(frozen=True)
class TimeSpec:
    """The ``[time]`` table: ``format`` None means relative time in ``unit`` (None: the file's, else s)."""

    column: str | int | None = None
    format: str | None = None
    unit: str | None = None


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

    @property
    def directory(self) -> Path | None:
        """Folder of the mapping file, or None for a dict."""
        return None if self.path.startswith("<") else Path(self.path).parent


def _err(where: str, key: str, msg: str) -> MappingError:
    return MappingError(f"mapping {where}: [{key}] {msg}")


def _table(doc: Mapping[str, Any], key: str, where: str, allowed: tuple[str, ...] | None) -> dict[str, Any]:
    t = doc.get(key, {})
    if not isinstance(t, Mapping):
        raise _err(where, key, f"must be a table, got {type(t).__name__}")
    if allowed is not None:
        for k in t:
            if k not in allowed:
                raise _err(where, key, f"unknown key {k!r}; allowed keys: {', '.join(allowed)}")
    return dict(t)


def _str(v: Any, where: str, key: str) -> str:
    if not isinstance(v, str):
        raise _err(where, key, f"must be a string, got {v!r}")
    return v


def _channel_spec(name: str, v: Any, where: str, key: str, *, extra: bool) -> ChannelSpec:
    k = f"{key}.{name}"
    if isinstance(v, str | int) and not isinstance(v, bool):
        v = {"column": v}
    if not isinstance(v, Mapping):
        raise _err(where, k, f'must be a table like {{ column = "X", unit = "m" }}, got {v!r}')
    for kk in v:
        if kk not in _CHANNEL_KEYS:
            raise _err(where, k, f"unknown key {kk!r}; allowed keys: {', '.join(_CHANNEL_KEYS)}")
    if "column" not in v:
        raise _err(where, k, "needs `column`")
    col = v["column"]
    if isinstance(col, bool) or not isinstance(col, str | int) or (isinstance(col, int) and col < 0):
        raise _err(where, k, f"column must be a name or a 0-based index, got {col!r}")
    unit = v.get("unit")
    if unit is not None:
        unit = _str(unit, where, f"{k}.unit")
        try:
            if extra:
                _units.base_si_affine(unit)
            else:
                _units.channel_factor(name, unit)
        except ValueError as exc:
            raise _err(where, k, f"bad unit {unit!r}: {exc}") from None
    scale = v.get("scale", 1.0)
    if isinstance(scale, bool) or not isinstance(scale, int | float) or not (scale == scale) or scale == 0:
        raise _err(where, k, f"scale must be a non-zero finite number, got {scale!r}")
    if abs(float(scale)) == float("inf"):
        raise _err(where, k, f"scale must be finite, got {scale!r}")
    return ChannelSpec(column=col, unit=unit, scale=float(scale))


def parse_mapping(doc: Mapping[str, Any], where: str = "<dict>") -> LogMapping:
    """Validate a parsed mapping document into a :class:`LogMapping`.

    Raises:
        MappingError: naming the file and the offending key.
    """
    if not isinstance(doc, Mapping):
        raise MappingError(f"mapping {where}: must be a table, got {type(doc).__name__}")
    for k in doc:
        if k not in _TOP_KEYS:
            raise MappingError(
                f"mapping {where}: unknown top-level table [{k}]; allowed: {', '.join(_TOP_KEYS)}"
            )

    src = _table(doc, "source", where, _SOURCE_KEYS)
    match = src.get("match", ())
    if isinstance(match, str):
        match = (match,)
    if not isinstance(match, list | tuple) or not all(isinstance(m, str) for m in match):
        raise _err(where, "source", f"match must be a list of file-name globs, got {match!r}")
    fmt = src.get("format")
    if fmt is not None and fmt not in FORMATS:
        raise _err(where, "source", f"format must be one of {FORMATS}, got {fmt!r}")

    c = _table(doc, "csv", where, _CSV_KEYS)
    header = c.get("header", True)
    if not isinstance(header, bool):
        raise _err(where, "csv", f"header must be true or false, got {header!r}")
    columns = c.get("columns")
    if columns is not None:
        if (
            not isinstance(columns, list)
            or not all(isinstance(x, str) for x in columns)
            or not 0 < len(columns) <= MAX_COLUMNS
        ):
            raise _err(where, "csv", f"columns must be a non-empty list of names, got {columns!r}")
        if len(set(columns)) != len(columns):
            raise _err(where, "csv", "columns has duplicate names")
        columns = tuple(columns)
    delim = _str(c.get("delimiter", ","), where, "csv.delimiter")
    if len(delim) != 1:
        raise _err(where, "csv", f"delimiter must be one character, got {delim!r}")
    skip = c.get("skip_rows", 0)
    if isinstance(skip, bool) or not isinstance(skip, int) or not 0 <= skip <= MAX_SKIP_ROWS:
        raise _err(where, "csv", f"skip_rows must be an integer in [0, {MAX_SKIP_ROWS}], got {skip!r}")
    comment = c.get("comment")
    if comment is not None:
        comment = _str(comment, where, "csv.comment")
    encoding = _str(c.get("encoding", "utf-8-sig"), where, "csv.encoding")
    try:
        codecs.lookup(encoding)
    except LookupError:
        raise _err(
            where, "csv", f"encoding {encoding!r} is not a text encoding Python knows (e.g. utf-8, latin-1)"
        ) from None
    csv_spec = CsvSpec(header, columns, delim, skip, comment, encoding)

    time_spec = None
    if "time" in doc:
        t = _table(doc, "time", where, _TIME_KEYS)
        col = t.get("column")
        if col is not None and (
            isinstance(col, bool) or not isinstance(col, str | int) or (isinstance(col, int) and col < 0)
        ):
            raise _err(where, "time", f"column must be a name or a 0-based index (>= 0), got {col!r}")
        tf = t.get("format")
        if tf is not None:
            tf = _str(tf, where, "time.format")
        tu = t.get("unit")
        if tu is not None:
            tu = _str(tu, where, "time.unit")
            try:
                _units.conversion_factor(tu, "s")
            except ValueError as exc:
                raise _err(where, "time", f"bad unit {tu!r}: {exc}") from None
            if tf is not None and tf != "epoch":
                raise _err(
                    where, "time", "give either `format` (timestamps) or `unit` (relative time), not both"
                )
        time_spec = TimeSpec(col, tf, tu)

    nulls = None
    if "nulls" in doc:
        n = _table(doc, "nulls", where, ("values",))
        vals = n.get("values", [])
        if not isinstance(vals, list) or len(vals) > MAX_NULLS:
            raise _err(where, "nulls", f"values must be a list of at most {MAX_NULLS} markers, got {vals!r}")
        try:
            nulls = NullSpec.from_values(vals, f"mapping {where}: [nulls] values")
        except ValueError as exc:
            raise MappingError(str(exc)) from None

    ch = _table(doc, "channels", where, None)
    channels: dict[str, ChannelSpec] = {}
    for name, v in ch.items():
        if name not in CANONICAL_CHANNELS:
            raise _err(
                where, "channels", f"unknown channel {name!r}; allowed: {', '.join(CANONICAL_CHANNELS)}"
            )
        channels[name] = _channel_spec(name, v, where, "channels", extra=False)

    mn = _table(doc, "mnemonics", where, None)
    mnemonics: dict[str, tuple[str, ...]] = {}
    for name, v in mn.items():
        if name not in CANONICAL_CHANNELS:
            raise _err(
                where, "mnemonics", f"unknown channel {name!r}; allowed: {', '.join(CANONICAL_CHANNELS)}"
            )
        vv = (v,) if isinstance(v, str) else v
        if not isinstance(vv, list | tuple) or not vv or not all(isinstance(x, str) for x in vv):
            raise _err(where, f"mnemonics.{name}", f"must be a mnemonic or a list of them, got {v!r}")
        mnemonics[name] = tuple(vv)

    ex = _table(doc, "extra", where, None)
    extra: dict[str, ChannelSpec] = {}
    for name, v in ex.items():
        if name in CANONICAL_CHANNELS:
            raise _err(where, "extra", f"{name!r} is a canonical channel; put it in [channels]")
        extra[name] = _channel_spec(name, v, where, "extra", extra=True)

    r = _table(doc, "rig_state", where, _RIG_KEYS)
    codes = r.get("codes")
    if codes is not None and codes not in RIG_CODE_TABLES:
        raise _err(where, "rig_state", f"codes must be one of {RIG_CODE_TABLES}, got {codes!r}")
    rfile = r.get("file")
    if rfile is not None:
        rfile = _str(rfile, where, "rig_state.file")
        pr = PurePath(rfile)
        if pr.is_absolute() or PureWindowsPath(rfile).is_absolute() or ".." in pr.parts or not pr.parts:
            raise _err(
                where,
                "rig_state",
                f"file must be a relative path inside the mapping's folder (or, for a dict or shipped mapping, "
                f"the data file's folder), got {rfile!r}",
            )
        if "rig_state" in channels:
            raise _err(where, "rig_state", "give either [channels] rig_state or [rig_state] file, not both")
    if (rfile is not None or "rig_state" in channels) and codes is None:
        raise _err(
            where, "rig_state", f"codes is required with a rig-state column or file: one of {RIG_CODE_TABLES}"
        )
    rcol = r.get("column", 0)
    if isinstance(rcol, bool) or not isinstance(rcol, int) or not 0 <= rcol <= MAX_COLUMNS:
        raise _err(where, "rig_state", f"column must be a 0-based index, got {rcol!r}")
    rdel = r.get("delimiter")
    if rdel is not None:
        rdel = _str(rdel, where, "rig_state.delimiter")
    rig = RigStateSpec(codes, rfile, rcol, rdel)

    q = _table(doc, "quality", where, _QUALITY_KEYS)
    if "hold_channels" in q:
        hc = q["hold_channels"]
        if not isinstance(hc, list) or not all(isinstance(x, str) for x in hc):
            raise _err(where, "quality", f"hold_channels must be a list of channel names, got {hc!r}")
        q["hold_channels"] = tuple(hc)
    if "ranges" in q:
        rr = q["ranges"]
        if not isinstance(rr, Mapping):
            raise _err(where, "quality", f"ranges must be a table, got {rr!r}")
        for k, v in rr.items():
            ok = isinstance(v, list) and len(v) == 2
            ok = ok and all(isinstance(x, int | float) and not isinstance(x, bool) for x in v)
            if not ok:
                raise _err(where, "quality", f"ranges.{k} must be [low, high] (two numbers), got {v!r}")
        q["ranges"] = {k: tuple(float(x) for x in v) for k, v in rr.items()}
    try:
        quality = QualityOptions(**q)
    except (TypeError, ValueError) as exc:
        raise _err(where, "quality", str(exc)) from None

    return LogMapping(
        path=where,
        time=time_spec,
        nulls=nulls,
        channels=channels,
        mnemonics=mnemonics,
        extra=extra,
        csv=csv_spec,
        rig_state=rig,
        quality=quality,
        match=tuple(match),
        format=fmt,
        description=str(src.get("description", "")),
    )


def mappings_dir() -> Path:
    """Folder of the mappings shipped with the package."""
    return Path(str(importlib.resources.files("drill_env.io"))) / "mappings"


def list_mappings() -> list[str]:
    """Names of the shipped mappings (file stems), e.g. ``["pdc_sample1", ...]``."""
    return sorted(p.stem for p in mappings_dir().glob("*.toml"))


def read_toml(path: Path) -> dict[str, Any]:
    """Read a TOML file; a syntax error becomes a MappingError naming the file."""
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_MAPPING_BYTES + 1)
    except OSError as exc:
        raise MappingError(f"mapping {path}: cannot be read: {exc}") from None
    if len(data) > MAX_MAPPING_BYTES:
        raise MappingError(f"mapping {path}: larger than {MAX_MAPPING_BYTES} bytes; not a mapping file")
    try:
        text = data.decode("utf-8-sig")  # a UTF-8 byte-order mark (Windows editors) is not part of the TOML
    except UnicodeDecodeError as exc:
        raise MappingError(f"mapping {path}: not UTF-8 text: {exc}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise MappingError(f"mapping {path}: invalid TOML: {exc}") from None


def load_mapping(mapping: str | Path | Mapping[str, Any] | LogMapping) -> LogMapping:
    """A :class:`LogMapping` from a path, a shipped mapping name, a dict, or a LogMapping (returned as is).

    Raises:
        MappingError: file not found (and not a shipped name), invalid TOML, or invalid content.
    """
    if isinstance(mapping, LogMapping):
        return mapping
    if isinstance(mapping, Mapping):
        return parse_mapping(mapping, "<dict>")
    p = Path(mapping)
    if not p.is_file():
        shipped = mappings_dir() / (p.name if p.suffix == ".toml" else f"{p.name}.toml")
        if str(mapping) == p.name and shipped.is_file():
            p = shipped
        else:
            raise MappingError(
                f"mapping {mapping}: no such file, and not a shipped mapping ({list_mappings()})"
            )
    return parse_mapping(read_toml(p), str(p))


def merge_mnemonics(*tables: Mapping[str, tuple[str, ...]]) -> dict[str, tuple[str, ...]]:
    """Later tables replace the candidate list of a channel given by earlier ones."""
    out: dict[str, tuple[str, ...]] = {}
    for t in tables:
        out.update(t)
    return out
