"""Reader for delimited text logs driven by a mapping (see :mod:`drill_env.io.mapping` for the TOML format).

The file is read with :mod:`csv` (quoting handled). A header-less file (``[csv] header = false``) has its fields
referred to by 0-based index (``column = 0``) or by the names in ``[csv] columns``. Blank lines are skipped; rows with too few fields are padded
with empty cells and rows with too many have the extra fields ignored, both counted as ragged rows. Every mapped
channel needs ``column`` and ``unit``. Rig-state codes come from a mapped column or from an auxiliary file
(``[rig_state] file``) with one code per data row, which must have exactly as many rows as the data.
"""

from __future__ import annotations

import csv
import fnmatch
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.io._common import find_column
from drill_env.io.log import DrillingLog, LogFormatError, MappingError
from drill_env.io.mapping import LogMapping, list_mappings, load_mapping, mappings_dir
from drill_env.io.quality import NullSpec, RawChannel, assemble_log


def find_shipped_mapping(path: str | Path) -> LogMapping | None:
    """The shipped mapping whose ``[source] match`` globs match the file name (None when none does).

    Only mappings naming a file explicitly count (``witsml_default``'s ``*.xml`` does not select a CSV mapping).
    """
    name = Path(path).name
    for stem in list_mappings():
        m = load_mapping(mappings_dir() / f"{stem}.toml")
        if m.format not in (None, "csv"):
            continue
        if any(fnmatch.fnmatch(name, g) for g in m.match if not g.startswith("*.")):
            return m
    return None


def _read_rows(path: Path, m: LogMapping) -> tuple[list[str], list[list[str]], int, int]:
    spec = m.csv
    try:
        fh = open(path, newline="", encoding=spec.encoding)
    except OSError as exc:
        raise LogFormatError(f"{path}: cannot be read: {exc}") from None
    with fh:
        for _ in range(spec.skip_rows):
            if not fh.readline():
                break
        reader = csv.reader(fh, delimiter=spec.delimiter)
        rows: list[list[str]] = []
        blank = 0
        try:
            for row in reader:
                if not row or all(not c.strip() for c in row):
                    blank += 1
                    continue
                if spec.comment and row[0].lstrip().startswith(spec.comment):
                    continue
                rows.append(row)
        except (csv.Error, UnicodeDecodeError) as exc:
            raise LogFormatError(f"{path}: not a readable delimited text file: {exc}") from None
    if spec.header:
        if not rows:
            raise LogFormatError(f"{path}: empty file (no header row)")
        header = [h.strip() for h in rows[0]]
        rows = rows[1:]
        if spec.columns is not None:
            header = list(spec.columns)
    elif spec.columns is not None:
        header = list(spec.columns)
    else:  # header-less without names: fields are referred to by 0-based index, named "0", "1", ...
        header = [str(j) for j in range(len(rows[0]))] if rows else []
    if not rows:
        raise LogFormatError(f"{path}: no data rows")
    width = len(header)
    ragged = 0
    for i, r in enumerate(rows):
        if len(r) != width:
            ragged += 1
            rows[i] = (r + [""] * width)[:width]
    return header, rows, ragged, blank


def _aux_path(data_path: Path, m: LogMapping) -> tuple[Path, str]:
    """The ``[rig_state] file``: relative to the mapping's folder (a user TOML), else to the data file's folder
    (a dict or a shipped mapping); a path that leaves its folder (``..``, a symlink out) is refused."""
    spec = m.rig_state
    assert spec.file is not None
    shipped = m.directory is not None and m.directory.resolve() == mappings_dir().resolve()
    bases = [] if m.directory is None or shipped else [(m.directory, "the mapping's folder")]
    bases.append((data_path.parent, "the data file's folder"))
    for base, what in bases:
        cand = (base / spec.file).resolve()
        if not cand.is_relative_to(base.resolve()):
            raise MappingError(
                f"mapping {m.path}: [rig_state] file {spec.file!r} resolves to {cand}, outside {what} {base}; refused"
            )
        if cand.is_file():
            return cand, what
    raise LogFormatError(
        f"mapping {m.path}: [rig_state] file {spec.file!r} not found in {' or '.join(str(b) for b, _ in bases)} "
        "(relative paths are resolved against the mapping's folder, or the data file's for a dict or shipped mapping)"
    )


def _read_aux_codes(data_path: Path, m: LogMapping, n_rows: int) -> tuple[np.ndarray, str]:
    spec = m.rig_state
    aux, what = _aux_path(data_path, m)
    try:
        lines = aux.read_text(encoding="utf-8-sig").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise LogFormatError(f"{aux}: cannot be read: {exc}") from None
    while lines and not lines[-1].strip():
        lines.pop()
    if len(lines) != n_rows:
        raise LogFormatError(
            f"{aux}: {len(lines)} rig-state rows but {data_path.name} has {n_rows} data rows; they must match"
        )
    if spec.delimiter is None and spec.column == 0:
        cells = [ln.strip() for ln in lines]
    else:
        d = spec.delimiter or ","
        cells = []
        for ln in lines:
            f = ln.split(d)
            cells.append(f[spec.column].strip() if spec.column < len(f) else "")
    return np.array(cells, dtype=object), f"{aux} (resolved against {what})"


def load_csv(
    path: str | Path, mapping: str | Path | Mapping[str, Any] | LogMapping | None = None
) -> DrillingLog:
    """Read a delimited log with a mapping into a :class:`DrillingLog`.

    Args:
        path: the data file.
        mapping: path, shipped name or dict; None → the shipped mapping whose ``[source] match`` fits the name.

    Raises:
        MappingError: no mapping, missing ``[time]``, a mapped column not in the file, a channel without unit.
        LogFormatError: unreadable file, no data, auxiliary rig-state file missing or of the wrong length.
    """
    p = Path(path)
    src = str(p)
    if mapping is None:
        m = find_shipped_mapping(p)
        if m is None:
            raise MappingError(
                f"{src}: CSV logs need a mapping (TOML path, dict, or a shipped name: {', '.join(list_mappings())})"
            )
    else:
        m = load_mapping(mapping)
    if m.time is None or m.time.column is None:
        raise MappingError(f"mapping {m.path}: [time] column is required for CSV files")
    header, rows, ragged, blank = _read_rows(p, m)
    where = f"mapping {m.path}"
    cols = list(zip(*rows))
    notes = [f"{blank} blank lines skipped"] if blank else []
    tcol = find_column(header, m.time.column, where=f"{where}: [time] in {src}")
    raw: list[RawChannel] = []
    used = {tcol}
    by_col: dict[int, list[str]] = {}
    for name, spec in list(m.channels.items()) + list(m.extra.items()):
        is_extra = name in m.extra
        key = f"[{'extra' if is_extra else 'channels'}.{name}]"
        unit = spec.unit if spec.unit is not None else ("" if name == "rig_state" else None)
        if unit is None:
            raise MappingError(f"{where}: {key} needs `unit` for CSV files")
        j = find_column(header, spec.column, where=f"{where}: {key} in {src}")
        used.add(j)
        by_col.setdefault(j, []).append(name)
        raw.append(RawChannel(name, header[j], unit, np.array(cols[j], dtype=object), spec.scale, is_extra))
    rig_codes = m.rig_state.codes
    if m.rig_state.file is not None:
        codes, aux = _read_aux_codes(p, m, len(rows))
        raw.append(RawChannel("rig_state", Path(aux.split(" (")[0]).name, "", codes))
        notes.append(f"rig-state codes from {aux}")
    for j, names in by_col.items():
        if len(names) > 1:
            notes.append(f"column {header[j]!r} is mapped to several channels: {', '.join(names)}")
    unmapped = [h for j, h in enumerate(header) if j not in used]
    if unmapped:
        notes.append(f"unmapped columns: {', '.join(unmapped)}")
    return assemble_log(
        source=src,
        time_cells=np.array(cols[tcol], dtype=object),
        time_format=m.time.format,
        time_unit=m.time.unit,
        channels=raw,
        nulls=m.nulls if m.nulls is not None else NullSpec(),
        options=m.quality,
        rig_codes=rig_codes if any(r.channel == "rig_state" for r in raw) else None,
        notes=notes,
        n_ragged_rows=ragged,
    )
