"""One entry point, :func:`load_log`, dispatching on the mapping's ``[source] format``, the extension or content."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from drill_env.io.csv_reader import load_csv
from drill_env.io.inputs import readable_input
from drill_env.io.las import load_las
from drill_env.io.log import DrillingLog, LogFormatError
from drill_env.io.mapping import LogMapping, load_mapping
from drill_env.io.witsml import load_witsml

DATA_DIR_ENV = "DRILL_ENV_DATA"

_EXT = {".csv": "csv", ".txt": "csv", ".tsv": "csv", ".xml": "witsml", ".witsml": "witsml", ".las": "las"}


def sniff_format(path: str | Path) -> str:
    """``"csv"``, ``"witsml"`` or ``"las"`` from the extension, else from the first bytes of the file."""
    p = Path(path)
    ext = p.suffix.lower()
    if ext in _EXT:
        return _EXT[ext]
    try:
        with open(p, "rb") as fh:
            head = fh.read(2048).lstrip(b"\xef\xbb\xbf").lstrip()
    except OSError as exc:
        raise LogFormatError(f"{p}: cannot be read: {exc}") from None
    if head.startswith(b"<"):
        return "witsml"
    if head[:2].upper() == b"~V":
        return "las"
    return "csv"


def load_log(
    path: str | Path, mapping: str | Path | Mapping[str, Any] | LogMapping | None = None, **kwargs: Any
) -> DrillingLog:
    """Read a drilling log (CSV with a mapping, WITSML 1.4.1.1 log, LAS 2.0) into a :class:`DrillingLog`.

    Args:
        path: the data file.
        mapping: mapping path, shipped name (e.g. ``"pdc_sample1"``), dict or LogMapping. Optional for WITSML
            and LAS (default mnemonic table) and for CSV files a shipped mapping matches by name.
        **kwargs: passed to the reader (``mnemonics=``, ``log_index=`` for WITSML).

    Raises:
        LogFormatError, MappingError: see the readers.
    """
    m = load_mapping(mapping) if mapping is not None else None
    if m is None and Path(path).suffix.lower() in (".csv", ".txt", ".tsv"):
        from drill_env.io.csv_reader import find_shipped_mapping

        m = find_shipped_mapping(path)  # by the name given, also when the content comes through a pipe
    with readable_input(path) as real:  # bounded, never blocking: FIFOs and pipes are read once into a file
        ext = Path(path).suffix.lower()
        fmt = (m.format if m is not None else None) or _EXT.get(ext) or sniff_format(real)
        if fmt == "csv":
            log = load_csv(real, m, **kwargs)
        elif fmt == "witsml":
            log = load_witsml(real, m, **kwargs)
        else:
            log = load_las(real, m, **kwargs)
    if Path(real) != Path(path):
        log = _renamed(log, str(path), str(real))
    if m is not None and m.hole_sizes is not None:
        log = dataclasses.replace(log, hole_sizes=m.hole_sizes)
    return log


def _renamed(log: DrillingLog, source: str, tmp: str) -> DrillingLog:
    """The log read from a temporary copy, with the name it was given as its source (messages included)."""
    q = log.quality
    q2 = dataclasses.replace(
        q,
        source=source,
        notes=tuple(n.replace(tmp, source) for n in q.notes),
        warnings=tuple(w.replace(tmp, source) for w in q.warnings),
    )
    return dataclasses.replace(log, source=source, quality=q2)


def shared_data_dir() -> Path | None:
    """Folder of the shared real logs: ``$DRILL_ENV_DATA``, else ``../shared/data`` beside the repository root.

    Returns None when neither exists (tests skip then).
    """
    env = os.environ.get(DATA_DIR_ENV)
    if env:
        p = Path(env).expanduser()
        return p if p.is_dir() else None
    p = Path(__file__).resolve().parents[2].parent / "shared" / "data"
    return p if p.is_dir() else None
