"""Reader for delimited text logs driven by a mapping (see :mod:`drill_env.io.mapping` for the TOML format).

The file is read with :mod:`csv` (quoting handled). A header-less file (``[csv] header = false``) has its fields
referred to by 0-based index (``column = 0``) or by the names in ``[csv] columns``. Blank lines are skipped; rows with too few fields are padded
with empty cells and rows with too many have the extra fields ignored, both counted as ragged rows. Every mapped
channel needs ``column`` and ``unit``. Rig-state codes come from a mapped column or from an auxiliary file
(``[rig_state] file``) with one code per data row, which must have exactly as many rows as the data.
"""

from __future__ import annotations

import csv
import dataclasses
import fnmatch
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.io._common import find_column
from drill_env.io.log import DrillingLog, LogFormatError, MappingError
from drill_env.io.mapping import LogMapping, list_mappings, load_mapping, mappings_dir
from drill_env.io.mapping_parse import MAX_COLUMNS
from drill_env.io.quality import NullSpec, RawChannel, assemble_log, parse_cells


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


#: Rows parsed per block by the streaming reader (memory grows with the kept columns, not with the file).
CHUNK_ROWS = 65_536


class _Columns:
    """The mapped columns of a delimited file, read block by block: time cells as text, channels parsed."""

    def __init__(self, need: list[int], tcol: int, width: int, nulls: NullSpec, decimal: str = ".") -> None:
        self.need, self.tcol, self.width, self.nulls, self.decimal = need, tcol, width, nulls, decimal
        self.time: list[str] = []
        self._parsed: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {j: [] for j in need}
        self.examples: dict[int, list[str]] = {}  # a few cells of each column that are not numbers
        self.n_rows = self.ragged = 0

    def add(self, block: list[list[str]]) -> None:
        if not block:
            return
        w = self.width
        if set(map(len, block)) != {w}:  # rows with too few fields are padded, extra fields ignored
            self.ragged += sum(1 for r in block if len(r) != w)
            block = [(r + [""] * w)[:w] if len(r) != w else r for r in block]
        fields = list(zip(*block))
        self.time.extend(fields[self.tcol])
        for j in self.need:
            cells = np.array(fields[j], dtype=str)
            if self.decimal != ".":  # decimal commas: "1000,5" is 1000.5
                cells = np.char.replace(cells, self.decimal, ".")
            v, reason = parse_cells(cells, self.nulls)
            self._parsed[j].append((v, reason))
            ex = self.examples.setdefault(j, [])
            if len(ex) < 3:
                ex.extend(str(c) for c in cells[reason == 3][: 3 - len(ex)])
        self.n_rows += len(block)

    def column(self, j: int) -> tuple[np.ndarray, np.ndarray]:
        parts = self._parsed[j]
        return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


def _bounded_lines(fh: Any, path: Path) -> Iterator[str]:
    """The file's lines, each at most :data:`~drill_env.io.inputs.MAX_LINE_CHARS` long (a header of millions of
    columns, or a file without line breaks, is refused instead of filling memory)."""
    from drill_env.io.inputs import MAX_LINE_CHARS

    k = 0
    while True:
        line = fh.readline(MAX_LINE_CHARS + 1)
        if not line:
            return
        k += 1
        if len(line) > MAX_LINE_CHARS:
            raise LogFormatError(
                f"{path}: line {k} is longer than {MAX_LINE_CHARS} characters (a header of millions of columns, or "
                "no line breaks): not a drilling log"
            )
        yield line


def _rows(reader: Any, spec: Any, blank: list[int]) -> Iterator[list[str]]:
    comment = spec.comment
    for row in reader:
        if not row or not "".join(row).strip():
            blank[0] += 1
            continue
        if comment and row[0].lstrip().startswith(comment):
            continue
        yield row


def _time_cells(cells: list[str], m: LogMapping) -> np.ndarray:
    t = np.array(cells, dtype=str)
    numeric = m.time is not None and m.time.format in (None, "epoch")
    return np.char.replace(t, m.csv.decimal, ".") if numeric and m.csv.decimal != "." else t


def _header(first: list[str] | None, path: Path, m: LogMapping) -> tuple[list[str], list[list[str]]]:
    """Column names and the data rows already consumed (the first row of a header-less file)."""
    spec = m.csv
    if spec.header:
        if first is None:
            raise LogFormatError(f"{path}: empty file (no header row)")
        header = [h.strip() for h in first]
        return (list(spec.columns) if spec.columns is not None else header), []
    if first is None:
        raise LogFormatError(f"{path}: no data rows")
    header = list(spec.columns) if spec.columns is not None else [str(j) for j in range(len(first))]
    return header, [first]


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


def _check_text_cells(
    p: Path, name: str, column: str, reason: np.ndarray, examples: list[str], spec: Any
) -> None:
    """A mapped column whose non-empty cells are mostly not numbers was read with the wrong format: refuse it,
    naming the fix (decimal commas, a delimiter), rather than keep the few cells that happen to parse."""
    filled = int(np.sum((reason != 1) & (reason != 2)))  # neither a null marker nor empty
    text = int(np.sum(reason == 3))
    if name == "rig_state" or filled < 10 or text <= 0.5 * filled:
        return
    shown = ", ".join(repr(e[:30]) for e in examples)
    hint = "check the column and the [csv] delimiter"
    if examples and all(re.fullmatch(r"\s*[-+]?\d+,\d+\s*", e) for e in examples) and spec.decimal == ".":
        hint = 'decimal commas: set [csv] decimal = "," (with a delimiter other than ",")'
    raise LogFormatError(
        f"{p}: column {column!r} ({name}): {text} of {filled} filled cells are not numbers (e.g. {shown}); {hint}"
    )


@dataclass(frozen=True)
class _Mapped:
    """A mapped channel of a delimited file: its column index, unit and scale."""

    name: str
    column: int
    unit: str
    scale: float
    extra: bool


@dataclass
class _Read:
    """What the streaming pass over a delimited file found."""

    header: list[str]
    index_column: int  # the [time] (or [depth]) column
    channels: list[_Mapped]
    cols: _Columns
    n_blank: int = 0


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
    m = _csv_mapping(p, mapping)
    nulls = m.nulls if m.nulls is not None else NullSpec()
    rd = _read(path, m, nulls)
    if rd.cols.n_rows == 0:
        raise LogFormatError(f"{p}: no data rows")
    notes = [f"{rd.n_blank} blank lines skipped"] if rd.n_blank else []
    raw = _raw_channels(p, m, rd, notes)
    rig_codes = m.rig_state.codes if any(r.channel == "rig_state" for r in raw) else None
    if m.depth is not None:
        return _depth_log(src, rd.cols, m, raw, nulls, notes, rig_codes)
    assert m.time is not None
    log = assemble_log(
        source=src,
        time_cells=_time_cells(rd.cols.time, m),
        time_format=m.time.format,
        time_unit=m.time.unit,
        channels=raw,
        nulls=nulls,
        options=m.quality,
        rig_codes=rig_codes,
        notes=notes,
        n_ragged_rows=rd.cols.ragged,
    )
    return dataclasses.replace(log, hole_sizes=m.hole_sizes) if m.hole_sizes is not None else log


def _csv_mapping(p: Path, mapping: str | Path | Mapping[str, Any] | LogMapping | None) -> LogMapping:
    """The mapping given, else the shipped one that matches the file name; it must name the index column."""
    if mapping is None:
        m = find_shipped_mapping(p)
        if m is None:
            raise MappingError(
                f"{p}: CSV logs need a mapping (TOML path, dict, or a shipped name: {', '.join(list_mappings())})"
            )
    else:
        m = load_mapping(mapping)
    if m.depth is None and (m.time is None or m.time.column is None):
        raise MappingError(
            f"mapping {m.path}: [time] column is required for CSV files ([depth] column for a depth-indexed log)"
        )
    return m


def _mapped_channels(header: list[str], m: LogMapping, where: str, src: str) -> list[_Mapped]:
    """The mapping's channels and extras, each found in the header (every one needs a unit)."""
    chans: list[_Mapped] = []
    for name, cs in list(m.channels.items()) + list(m.extra.items()):
        is_extra = name in m.extra
        key = f"[{'extra' if is_extra else 'channels'}.{name}]"
        unit = cs.unit if cs.unit is not None else ("" if name == "rig_state" else None)
        if unit is None:
            raise MappingError(f"{where}: {key} needs `unit` for CSV files")
        j = find_column(header, cs.column, where=f"{where}: {key} in {src}")
        chans.append(_Mapped(name, j, unit, cs.scale, is_extra))
    return chans


def _read(path: str | Path, m: LogMapping, nulls: NullSpec) -> _Read:
    """Stream the file block by block: the header, the index column and the mapped columns, parsed."""
    p = Path(path)
    spec, src, where = m.csv, str(p), f"mapping {m.path}"
    index_col: str | int = m.depth.column if m.depth is not None else m.time.column  # type: ignore[union-attr,assignment]
    try:
        fh = open(p, newline="", encoding=spec.encoding)
    except OSError as exc:
        raise LogFormatError(f"{p}: cannot be read: {exc}") from None
    blank = [0]
    with fh:
        try:
            for _ in range(spec.skip_rows):
                if not fh.readline():
                    break
            rows = _rows(csv.reader(_bounded_lines(fh, p), delimiter=spec.delimiter), spec, blank)
            header, block = _header(next(rows, None), p, m)
            if len(header) > MAX_COLUMNS:
                raise LogFormatError(
                    f"{p}: {len(header)} columns, more than {MAX_COLUMNS}: not a drilling log"
                )
            what = "depth" if m.depth is not None else "time"
            tcol = find_column(header, index_col, where=f"{where}: [{what}] in {src}")
            chans = _mapped_channels(header, m, where, src)
            cols = _Columns(sorted({c.column for c in chans}), tcol, len(header), nulls, spec.decimal)
            for row in rows:
                block.append(row)
                if len(block) == CHUNK_ROWS:
                    cols.add(block)
                    block = []
            cols.add(block)
        except (csv.Error, UnicodeError) as exc:
            raise LogFormatError(
                f"{path}: not a readable delimited text file (encoding {spec.encoding!r}): {exc}"
            ) from None
    return _Read(header, tcol, chans, cols, blank[0])


def _raw_channels(p: Path, m: LogMapping, rd: _Read, notes: list[str]) -> list[RawChannel]:
    """The raw channels of the mapped columns (and of the ``[rig_state] file``), their text cells checked; notes
    columns mapped twice and columns not mapped."""
    header, cols = rd.header, rd.cols
    raw: list[RawChannel] = []
    used = {rd.index_column}
    by_col: dict[int, list[str]] = {}
    for c in rd.channels:
        j = c.column
        used.add(j)
        by_col.setdefault(j, []).append(c.name)
        v, reason = cols.column(j)
        _check_text_cells(p, c.name, header[j], reason, cols.examples.get(j, []), m.csv)
        raw.append(RawChannel(c.name, header[j], c.unit, v, c.scale, c.extra, parsed=(v, reason)))
    if m.rig_state.file is not None:
        codes, aux = _read_aux_codes(p, m, cols.n_rows)
        raw.append(RawChannel("rig_state", Path(aux.split(" (")[0]).name, "", codes))
        notes.append(f"rig-state codes from {aux}")
    for j, names in by_col.items():
        if len(names) > 1:
            notes.append(f"column {header[j]!r} is mapped to several channels: {', '.join(names)}")
    unmapped = [h for j, h in enumerate(header) if j not in used]
    if unmapped:
        notes.append(f"unmapped columns: {', '.join(unmapped)}")
    return raw


def _depth_log(
    src: str, cols: _Columns, m: LogMapping, raw: list[RawChannel], nulls: NullSpec, notes: list[str],
    rig_codes: str | None,
) -> DrillingLog:  # fmt: skip
    """A depth-indexed log (:mod:`drill_env.io.depthindex`): the index column in the place of time."""
    from drill_env.io import units as _units
    from drill_env.io.depthindex import to_depth_indexed

    assert m.depth is not None
    cells = np.array(cols.time, dtype=str)
    if m.csv.decimal != ".":
        cells = np.char.replace(cells, m.csv.decimal, ".")
    v, _reason = parse_cells(cells, nulls)
    v = v * _units.channel_factor("hole_depth", m.depth.unit)
    if not np.any(np.isfinite(v)):
        raise LogFormatError(f"{src}: no row has a valid depth in the [depth] column {m.depth.column!r}")
    d0 = float(np.nanmin(v))
    log = assemble_log(
        source=src, time_cells=v - d0, time_format=None, time_unit="s", channels=raw, nulls=nulls,
        options=m.quality, rig_codes=rig_codes, notes=notes, n_ragged_rows=cols.ragged,
    )  # fmt: skip
    dl = to_depth_indexed(log, d0)
    return dataclasses.replace(dl, hole_sizes=m.hole_sizes) if m.hole_sizes is not None else dl
