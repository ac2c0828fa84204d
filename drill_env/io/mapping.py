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
    decimal = "."                  # "," for decimal commas (then delimiter = ";")

    [time]                         # either an absolute timestamp column with a strptime format, or relative time
    column = "TIME"                # CSV column name (or 0-based index); LAS curve mnemonic
    format = "%Y-%m-%d %H:%M:%S"   # or "iso" (ISO 8601, "Z" accepted) or "epoch" (Unix time, in `unit`)
    unit = "s"                     # omit `format` for relative time in this unit (s, min, ms, h); with
                                   # format = "epoch" the unit of the epoch numbers (default s, "ms" ...)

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
    file = "RigStates.txt"         # optional auxiliary file, one code per data row; relative to the mapping's
                                   # folder (a dict or shipped mapping: the data file's), never outside it
    column = 0                     # field of the auxiliary file (0-based) when it has several
    delimiter = ","

    [quality]
    gap_factor = 5.0               # gap = step longer than k × median step
    hold_min_samples = 10          # sample-and-hold run length
    hold_action = "report"         # or "nan": set the repeats to NaN
    hold_channels = ["hookload", "wob", "rpm", "torque", "rop", "flow_in", "spp"]
    non_monotonic = "sort"         # or "drop"
    unit_check = true              # true or false (a string such as "no" is an error)
    ranges = { wob = [-5e4, 1e6] } # plausible SI interval per channel (values outside → NaN, counted)

Counts are bounded (``skip_rows`` ≤ 1e6, at most 1e5 columns and 1000 null markers, files ≤ 1 MB) and a
UTF-8 byte-order mark is accepted. The dataclasses are in :mod:`drill_env.io.mapping_spec`, the validation in
:mod:`drill_env.io.mapping_parse`.

Mappings ship in ``drill_env/io/mappings/`` (:func:`list_mappings`); :func:`load_mapping` accepts a path, a
shipped name (``"pdc_sample1"``) or an already-parsed dict.
"""

from __future__ import annotations

import importlib.resources
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from drill_env.io.inputs import loads_toml, read_small_text
from drill_env.io.log import MappingError
from drill_env.io.mapping_parse import FORMATS, MAX_MAPPING_BYTES, parse_mapping
from drill_env.io.mapping_spec import ChannelSpec, CsvSpec, LogMapping, RigStateSpec, TimeSpec

__all__ = [
    "FORMATS",
    "ChannelSpec",
    "CsvSpec",
    "LogMapping",
    "RigStateSpec",
    "TimeSpec",
    "list_mappings",
    "load_mapping",
    "mappings_dir",
    "merge_mnemonics",
    "parse_mapping",
    "read_toml",
]


def mappings_dir() -> Path:
    """Folder of the mappings shipped with the package."""
    return Path(str(importlib.resources.files("drill_env.io"))) / "mappings"


def list_mappings() -> list[str]:
    """Names of the shipped mappings (file stems), e.g. ``["pdc_sample1", ...]``."""
    return sorted(p.stem for p in mappings_dir().glob("*.toml"))


def read_toml(path: Path) -> dict[str, Any]:
    """Read a TOML file; a syntax error becomes a MappingError naming the file."""
    text = read_small_text(path, MAX_MAPPING_BYTES, "mapping", MappingError)
    return loads_toml(text, f"mapping {path}", "mapping", MappingError)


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
