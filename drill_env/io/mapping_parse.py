"""Validation of a parsed mapping document into a :class:`~drill_env.io.mapping_spec.LogMapping`.

Every key is checked for its type and range; an unknown key, a wrong type or an unbounded count is a
:class:`~drill_env.io.MappingError` naming the file and the key (format in :mod:`drill_env.io.mapping`).
"""

from __future__ import annotations

import codecs
from collections.abc import Mapping
from pathlib import PurePath, PureWindowsPath
from typing import TYPE_CHECKING, Any

from drill_env.io import units as _units
from drill_env.io.log import CANONICAL_CHANNELS, MappingError
from drill_env.io.mapping_spec import ChannelSpec, CsvSpec, DepthSpec, LogMapping, RigStateSpec, TimeSpec
from drill_env.io.quality import NullSpec, QualityOptions
from drill_env.io.rigcodes import RIG_CODE_TABLES

if TYPE_CHECKING:
    from drill_env.io.holesize import HoleSizes

__all__ = ["FORMATS", "MAX_COLUMNS", "MAX_MAPPING_BYTES", "MAX_NULLS", "MAX_SKIP_ROWS", "parse_mapping"]

_TOP_KEYS = (
    "source", "csv", "time", "depth", "nulls", "channels", "mnemonics", "extra", "rig_state", "quality", "well",
)  # fmt: skip
_WELL_KEYS = ("bit_diameter_in",)
_SOURCE_KEYS = ("description", "match", "format", "attribution")
_CSV_KEYS = ("header", "columns", "delimiter", "skip_rows", "comment", "encoding", "decimal")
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


def _is_column(col: Any) -> bool:
    """A column name or a 0-based index."""
    return not (isinstance(col, bool) or not isinstance(col, str | int) or (isinstance(col, int) and col < 0))


def _opt_str(t: Mapping[str, Any], key: str, where: str, table: str) -> str | None:
    """``t[key]`` if it is given: a string, else a MappingError naming ``[table.key]``."""
    v = t.get(key)
    return None if v is None else _str(v, where, f"{table}.{key}")


def _is_count(v: Any, hi: int) -> bool:
    """An integer (not a bool) in [0, hi]."""
    return isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= hi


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
    if not _is_column(col):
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
    try:
        finite = abs(float(scale)) != float("inf")
    except OverflowError:  # an integer beyond the float range
        finite = False
    if not finite or not 1e-12 <= abs(float(scale)) <= 1e12:
        shown = f"{scale!r}"[:40] + ("..." if len(f"{scale!r}") > 40 else "")
        raise _err(where, k, f"scale must be a finite number with 1e-12 <= |scale| <= 1e12, got {shown}")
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
    src, match, fmt = _source(doc, where)
    csv_spec = _csv(doc, where)
    time_spec = _time(doc, where)
    nulls = _nulls(doc, where)
    channels = _channels(doc, where)
    mnemonics = _mnemonics(doc, where)
    extra = _extra(doc, where)
    rig = _rig_state(doc, where, channels)
    quality = _quality(doc, where)
    depth_spec = _depth(doc, where, time_spec, channels)
    hole_sizes = _well(doc, where)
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
        match=match,
        format=fmt,
        description=str(src.get("description", "")),
        hole_sizes=hole_sizes,
        depth=depth_spec,
    )


def _source(doc: Mapping[str, Any], where: str) -> tuple[dict[str, Any], tuple[str, ...], str | None]:
    """``[source]``: the table, its ``match`` globs and its ``format``."""
    src = _table(doc, "source", where, _SOURCE_KEYS)
    match = src.get("match", ())
    if isinstance(match, str):
        match = (match,)
    if not isinstance(match, list | tuple) or not all(isinstance(m, str) for m in match):
        raise _err(where, "source", f"match must be a list of file-name globs, got {match!r}")
    fmt = src.get("format")
    if fmt is not None and fmt not in FORMATS:
        raise _err(where, "source", f"format must be one of {FORMATS}, got {fmt!r}")
    return src, tuple(match), fmt


def _csv(doc: Mapping[str, Any], where: str) -> CsvSpec:
    """``[csv]``: header, column names, delimiter, rows to skip, comment, encoding and decimal mark."""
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
    if not _is_count(skip, MAX_SKIP_ROWS):
        raise _err(where, "csv", f"skip_rows must be an integer in [0, {MAX_SKIP_ROWS}], got {skip!r}")
    comment = _opt_str(c, "comment", where, "csv")
    encoding = _str(c.get("encoding", "utf-8-sig"), where, "csv.encoding")
    try:
        codecs.lookup(encoding)
    except LookupError:
        raise _err(
            where, "csv", f"encoding {encoding!r} is not a text encoding Python knows (e.g. utf-8, latin-1)"
        ) from None
    decimal = _str(c.get("decimal", "."), where, "csv.decimal")
    if decimal not in (".", ","):
        raise _err(where, "csv", f'decimal must be "." or ",", got {decimal!r}')
    if decimal == delim:
        raise _err(where, "csv", f'decimal and delimiter are both {decimal!r}; use e.g. delimiter = ";"')
    return CsvSpec(header, columns, delim, skip, comment, encoding, decimal)


def _time(doc: Mapping[str, Any], where: str) -> TimeSpec | None:
    """``[time]``: the time column and its timestamp format or relative unit (None: no table)."""
    if "time" not in doc:
        return None
    t = _table(doc, "time", where, _TIME_KEYS)
    col = t.get("column")
    if col is not None and not _is_column(col):
        raise _err(where, "time", f"column must be a name or a 0-based index (>= 0), got {col!r}")
    tf = _opt_str(t, "format", where, "time")
    tu = _opt_str(t, "unit", where, "time")
    if tu is not None:
        try:
            _units.conversion_factor(tu, "s")
        except ValueError as exc:
            raise _err(where, "time", f"bad unit {tu!r}: {exc}") from None
        if tf is not None and tf != "epoch":
            raise _err(where, "time", "give either `format` (timestamps) or `unit` (relative time), not both")
    return TimeSpec(col, tf, tu)


def _nulls(doc: Mapping[str, Any], where: str) -> NullSpec | None:
    """``[nulls] values``: the null markers (None: no table)."""
    if "nulls" not in doc:
        return None
    n = _table(doc, "nulls", where, ("values",))
    vals = n.get("values", [])
    if not isinstance(vals, list) or len(vals) > MAX_NULLS:
        raise _err(where, "nulls", f"values must be a list of at most {MAX_NULLS} markers, got {vals!r}")
    try:
        return NullSpec.from_values(vals, f"mapping {where}: [nulls] values")
    except ValueError as exc:
        raise MappingError(str(exc)) from None


def _canonical(name: str, where: str, key: str) -> None:
    if name not in CANONICAL_CHANNELS:
        raise _err(where, key, f"unknown channel {name!r}; allowed: {', '.join(CANONICAL_CHANNELS)}")


def _channels(doc: Mapping[str, Any], where: str) -> dict[str, ChannelSpec]:
    """``[channels]``: canonical channel → column, unit and scale."""
    channels: dict[str, ChannelSpec] = {}
    for name, v in _table(doc, "channels", where, None).items():
        _canonical(name, where, "channels")
        channels[name] = _channel_spec(name, v, where, "channels", extra=False)
    return channels


def _mnemonics(doc: Mapping[str, Any], where: str) -> dict[str, tuple[str, ...]]:
    """``[mnemonics]``: canonical channel → the WITSML/LAS mnemonics that name it."""
    mnemonics: dict[str, tuple[str, ...]] = {}
    for name, v in _table(doc, "mnemonics", where, None).items():
        _canonical(name, where, "mnemonics")
        vv = (v,) if isinstance(v, str) else v
        if not isinstance(vv, list | tuple) or not vv or not all(isinstance(x, str) for x in vv):
            raise _err(where, f"mnemonics.{name}", f"must be a mnemonic or a list of them, got {v!r}")
        mnemonics[name] = tuple(vv)
    return mnemonics


def _extra(doc: Mapping[str, Any], where: str) -> dict[str, ChannelSpec]:
    """``[extra]``: channels kept beside the canonical ones (any SI-convertible unit)."""
    extra: dict[str, ChannelSpec] = {}
    for name, v in _table(doc, "extra", where, None).items():
        if name in CANONICAL_CHANNELS:
            raise _err(where, "extra", f"{name!r} is a canonical channel; put it in [channels]")
        extra[name] = _channel_spec(name, v, where, "extra", extra=True)
    return extra


def _rig_state(doc: Mapping[str, Any], where: str, channels: Mapping[str, ChannelSpec]) -> RigStateSpec:
    """``[rig_state]``: the code table and the codes' column or side file."""
    r = _table(doc, "rig_state", where, _RIG_KEYS)
    codes = r.get("codes")
    if codes is not None and codes not in RIG_CODE_TABLES:
        raise _err(where, "rig_state", f"codes must be one of {RIG_CODE_TABLES}, got {codes!r}")
    rfile = _opt_str(r, "file", where, "rig_state")
    if rfile is not None:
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
    if not _is_count(rcol, MAX_COLUMNS):
        raise _err(where, "rig_state", f"column must be a 0-based index, got {rcol!r}")
    rdel = _opt_str(r, "delimiter", where, "rig_state")
    return RigStateSpec(codes, rfile, rcol, rdel)


def _quality(doc: Mapping[str, Any], where: str) -> QualityOptions:
    """``[quality]``: the reader's quality options (hold channels and plausible ranges checked here)."""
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
        return QualityOptions(**q)
    except (TypeError, ValueError) as exc:
        raise _err(where, "quality", str(exc)) from None


def _depth(doc: Mapping[str, Any], where: str, time_spec: TimeSpec | None,
           channels: Mapping[str, ChannelSpec]) -> DepthSpec | None:  # fmt: skip
    """``[depth]``: the depth index of a depth-indexed log (None: no table)."""
    if "depth" not in doc:
        return None
    dt = _table(doc, "depth", where, ("column", "unit"))
    col = dt.get("column")
    if col is None or not _is_column(col):
        raise _err(where, "depth", f"column (a name or a 0-based index) is required, got {col!r}")
    du = _str(dt.get("unit", ""), where, "depth.unit")
    try:
        _units.channel_factor("hole_depth", du)
    except ValueError as exc:
        raise _err(where, "depth", f"unit is required and must be a length (m, ft): {exc}") from None
    if time_spec is not None:
        raise _err(where, "depth", "a log is indexed by [time] or by [depth], not both")
    if "hole_depth" in channels or "bit_depth" in channels:
        raise _err(
            where, "depth", "the [depth] index is the hole and bit depth; do not map them in [channels]"
        )
    return DepthSpec(col, du)


def _well(doc: Mapping[str, Any], where: str) -> HoleSizes | None:
    """``[well] bit_diameter_in``: the bit sizes by depth (None: not given)."""
    w = _table(doc, "well", where, _WELL_KEYS)
    if "bit_diameter_in" not in w:
        return None
    from drill_env.io.holesize import parse_hole_sizes

    try:
        return parse_hole_sizes(w["bit_diameter_in"], f"mapping {where}: [well] bit_diameter_in")
    except ValueError as exc:
        raise MappingError(str(exc)) from None
