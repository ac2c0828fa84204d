"""Writers of the replay outputs: CSV through the :mod:`csv` module (NaN is an empty cell), JSON."""

from __future__ import annotations

import csv
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["json_default", "strict", "write_columns", "write_json", "write_rows"]


def json_default(o: Any) -> Any:
    """NumPy scalars and paths for :func:`json.dumps`."""
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON-serialisable: {type(o).__name__}")


def _cells(v: np.ndarray) -> list[str]:
    """Text cells of a column: integers as they are, floats with 10 significant digits, NaN → empty."""
    if v.dtype.kind in "iub":
        return list(map(str, v.tolist()))
    fin = np.isfinite(v)
    out = list(map("%.10g".__mod__, np.where(fin, v, 0.0).tolist()))
    for i in np.flatnonzero(~fin).tolist():
        out[i] = ""
    return out


def _cell(v: Any) -> str:
    if isinstance(v, float):
        return "" if not np.isfinite(v) else f"{v:.10g}"
    return str(v)


#: Rows formatted per block (memory of the writer stays proportional to the block, not to the log).
BLOCK_ROWS = 65_536


def write_columns(path: Path, cols: Mapping[str, np.ndarray]) -> None:
    """Equal-length columns to CSV, one row per index; NaN is an empty cell. Written block by block."""
    arrays = [np.asarray(v) for v in cols.values()]
    n = arrays[0].shape[0] if arrays else 0
    with open(path, "w", encoding="utf-8", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(list(cols))
        for a in range(0, n, BLOCK_ROWS):
            w.writerows(zip(*(_cells(v[a : a + BLOCK_ROWS]) for v in arrays)))


def write_rows(path: Path, names: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> None:
    """Dict rows to CSV with the columns ``names``; NaN is an empty cell."""
    with open(path, "w", encoding="utf-8", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(list(names))
        w.writerows([_cell(r[n]) for n in names] for r in rows)


def strict(obj: Any) -> Any:
    """``obj`` with every NaN or infinite float (also NumPy scalars) replaced by None (JSON ``null``)."""
    if isinstance(obj, dict):
        return {k: strict(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [strict(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def write_json(path: Path, obj: Any) -> None:
    """``obj`` as indented strict JSON: NaN and ±inf become ``null`` (no ``NaN``/``Infinity`` literals)."""
    text = json.dumps(strict(obj), indent=2, default=json_default, allow_nan=False)
    path.write_text(text, encoding="utf-8")
