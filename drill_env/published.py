"""Published numbers: measured by a script into JSON, rendered into the README and the docs, checked by tests.

Every table or figure of merit that the README or ``docs/`` shows is written by the command that measures it
(``--results docs/results/NAME.json`` on the command, or a benchmark script) with :func:`record`, which stores the
values, the command, the method (``deterministic``, ``cpu`` or ``wall`` time), the machine and the date. The
Markdown holds markers that :func:`render_text` fills from those files::

    <!-- results: case2 rmse -->          a table of docs/results/case2.json (its key "rmse")
    ...rendered rows...
    <!-- /results -->

    the KF's on-bottom RMSE is <!-- value: case2 kf_on_bottom_rmse_m_per_h -->16.5<!-- /value --> m/h

    <!-- generated: env_ids -->            a table computed from the code itself (registry, INFO_FIELDS, …)
    <!-- /generated -->

``python -m drill_env.published`` re-renders every Markdown file of the checkout (README.md, docs/**/*.md);
``--check`` only reports the files that are stale and exits 1. ``tests/test_published.py`` runs the check, so a
table that no longer matches its JSON fails the suite; tests of each result compare the deterministic values with
what the code computes now.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import re
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from drill_env.atomicio import write_json, write_text

SCHEMA = 1
METHODS = ("deterministic", "cpu", "wall", "mixed")
ROOT = Path(__file__).resolve().parents[1]  # the checkout (README.md, docs/) when run from one
RESULTS_DIR = ROOT / "docs" / "results"

_BLOCK = re.compile(r"<!-- (results|generated): ([^>]*?) -->\n(.*?)<!-- /\1 -->", re.S)
_VALUE = re.compile(r"<!-- value: ([^>]*?) -->(.*?)<!-- /value -->", re.S)


# ---------------------------------------------------------------------------------------------- writing
def machine_info() -> dict[str, Any]:
    """The machine a measurement ran on: CPU model, core count, OS, Python and the numeric libraries."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    info: dict[str, Any] = {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "system": f"{platform.system()} {platform.machine()}",
        "python": platform.python_version(),
    }
    for mod in ("numpy", "numba", "gymnasium"):
        m = sys.modules.get(mod)
        if m is not None:
            info[mod] = getattr(m, "__version__", "?")
    return info


def table(
    columns: Sequence[str], rows: Iterable[Sequence[Any]], formats: Sequence[str | None] | None = None
) -> dict[str, Any]:
    """A table for :func:`record`: column titles, rows of numbers or texts, an optional format per column
    (``".1f"``, ``",.0f"``, ``"+.1f"``, ``"sig3"``: three significant digits, fixed notation; None: numbers in
    ``g`` form). ``None`` cells render as "—"."""
    cols = [str(c) for c in columns]
    body = [list(r) for r in rows]
    for r in body:
        if len(r) != len(cols):
            raise ValueError(f"table row {r!r} has {len(r)} cells for {len(cols)} columns {cols}")
    fmts = list(formats) if formats is not None else [None] * len(cols)
    if len(fmts) != len(cols):
        raise ValueError(f"table formats {fmts!r} do not match the {len(cols)} columns")
    for f in fmts:
        if f is not None:
            _check_spec(f)
    return {"columns": cols, "rows": body, "formats": fmts}


def record(
    path: str | os.PathLike[str],
    *,
    name: str,
    command: str,
    method: str,
    values: Mapping[str, Any] | None = None,
    formats: Mapping[str, str] | None = None,
    tables: Mapping[str, Mapping[str, Any]] | None = None,
    notes: str = "",
    date: str | None = None,
) -> Path:
    """Write one result file (atomically). ``values``: scalar figures (numbers or texts) with optional
    ``formats``; ``tables``: :func:`table` records. ``method``: ``deterministic`` (same numbers on every machine),
    ``cpu`` / ``wall`` (timings: CPU or wall-clock time), ``mixed``."""
    if method not in METHODS:
        raise ValueError(f"record: method must be one of {METHODS}, got {method!r}")
    vals = dict(values or {})
    for k, fmt in (formats or {}).items():
        if k not in vals:
            raise ValueError(f"record: a format for {k!r}, which is not among the values")
        _check_spec(fmt)
    payload = {
        "schema": SCHEMA,
        "name": name,
        "command": command,
        "method": method,
        "date": date or _dt.date.today().isoformat(),
        "machine": machine_info(),
        "notes": notes,
        "values": vals,
        "formats": dict(formats or {}),
        "tables": {k: dict(v) for k, v in (tables or {}).items()},
    }
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    return write_json(p, _jsonable(payload))


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if hasattr(obj, "item") and callable(obj.item):  # numpy scalars
        return obj.item()
    return obj


def load(name: str, results_dir: str | os.PathLike[str] | None = None) -> dict[str, Any]:
    """The result file ``NAME.json`` of ``results_dir`` (default ``docs/results`` of the checkout)."""
    p = Path(results_dir or RESULTS_DIR) / f"{name}.json"
    try:
        with open(p, encoding="utf-8") as f:
            data = json.load(f)
    except FileNotFoundError:
        raise FileNotFoundError(
            f"no result file {p} (written by the script that measures {name!r})"
        ) from None
    if data.get("schema") != SCHEMA:
        raise ValueError(f"{p}: schema {data.get('schema')!r}, expected {SCHEMA}")
    return data


# ---------------------------------------------------------------------------------------------- rendering
def fmt_cell(value: Any, spec: str | None = None) -> str:
    """One cell: None → "—", texts as they are, numbers by ``spec`` (default ``g`` with 4 digits)."""
    if value is None:
        return "—"
    if isinstance(value, bool) or isinstance(value, str):
        return str(value)
    if isinstance(value, (int, float)):
        if spec == "sig3":
            v = _sig3(float(value))
        else:
            v = format(value, spec) if spec else format(value, ".4g")
        return v.replace("-", "−") if not v.startswith("0x") else v  # typographic minus, as the docs write it
    return str(value)


def _sig3(v: float) -> str:
    """Three significant digits in fixed notation (0.891, 1.30, 58.0, 856, 5,121); never scientific."""
    if v != v or v in (float("inf"), float("-inf")):
        return "—"
    a = abs(v)
    if a >= 100:
        return f"{v:,.0f}"
    if a >= 10:
        return f"{v:.1f}"
    if a >= 1:
        return f"{v:.2f}"
    return f"{v:.3f}"


def _check_spec(spec: str) -> None:
    if spec != "sig3":
        format(0.0, spec)  # a bad format spec fails when recording, not when rendering


def render_table(t: Mapping[str, Any]) -> str:
    cols, fmts = t["columns"], t.get("formats") or [None] * len(t["columns"])
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for row in t["rows"]:
        lines.append("| " + " | ".join(fmt_cell(v, f) for v, f in zip(row, fmts, strict=True)) + " |")
    return "\n".join(lines)


def provenance(data: Mapping[str, Any]) -> str:
    """The line under a rendered table: command, method, and for timings the machine and the date."""
    m = data["method"]
    where = ""
    if m in ("cpu", "wall", "mixed"):
        mach = data.get("machine", {})
        what = {"cpu": "CPU time", "wall": "wall-clock time", "mixed": "CPU and wall-clock time"}[m]
        where = (
            f" · {what} · {mach.get('cpu', '?')}, {mach.get('cores', '?')} cores · {data.get('date', '?')}"
        )
        if data.get("notes"):
            where += f" · {data['notes']}"
    return f"<sub>`{data['command']}`{where}</sub>"


def _value(data: Mapping[str, Any], key: str) -> str:
    if key not in data["values"]:
        raise KeyError(f"result {data['name']!r} has no value {key!r} (has {sorted(data['values'])})")
    return fmt_cell(data["values"][key], data.get("formats", {}).get(key))


GENERATORS: dict[str, Callable[[], str]] = {}


def generator(name: str) -> Callable[[Callable[[], str]], Callable[[], str]]:
    """Register a function that renders a ``<!-- generated: NAME -->`` block from the code itself."""

    def deco(fn: Callable[[], str]) -> Callable[[], str]:
        GENERATORS[name] = fn
        return fn

    return deco


def render_text(text: str, results_dir: str | os.PathLike[str] | None = None) -> str:
    """``text`` with every results, value and generated marker filled in."""
    cache: dict[str, dict[str, Any]] = {}

    def get(name: str) -> dict[str, Any]:
        if name not in cache:
            cache[name] = load(name, results_dir)
        return cache[name]

    def block(m: re.Match[str]) -> str:
        kind, arg = m.group(1), m.group(2).strip()
        if kind == "results":
            parts = arg.split()
            if len(parts) != 2:
                raise ValueError(f"results marker {arg!r}: expected '<!-- results: NAME TABLE -->'")
            data = get(parts[0])
            if parts[1] not in data["tables"]:
                raise KeyError(
                    f"result {parts[0]!r} has no table {parts[1]!r} (has {sorted(data['tables'])})"
                )
            body = render_table(data["tables"][parts[1]]) + "\n\n" + provenance(data)
        else:
            if arg not in GENERATORS:  # drill_env.docgen registers them (imported by this module's __main__)
                raise KeyError(
                    f"no generator {arg!r} (known: {sorted(GENERATORS)}; import drill_env.docgen to register "
                    "them, as python -m drill_env.published does)"
                )
            body = GENERATORS[arg]().rstrip("\n")
        return f"<!-- {kind}: {arg} -->\n{body}\n<!-- /{kind} -->"

    def value(m: re.Match[str]) -> str:
        parts = m.group(1).split()
        if len(parts) != 2:
            raise ValueError(f"value marker {m.group(1)!r}: expected '<!-- value: NAME KEY -->'")
        return f"<!-- value: {parts[0]} {parts[1]} -->{_value(get(parts[0]), parts[1])}<!-- /value -->"

    return _VALUE.sub(value, _BLOCK.sub(block, text))


def markdown_files(root: str | os.PathLike[str] | None = None) -> list[Path]:
    """README.md and every Markdown page under docs/ of the checkout."""
    r = Path(root or ROOT)
    files = [r / "README.md", *sorted((r / "docs").rglob("*.md"))]
    return [f for f in files if f.is_file()]


def render_files(
    files: Iterable[Path], results_dir: str | os.PathLike[str] | None = None, *, check: bool = False
) -> list[Path]:
    """Re-render ``files`` in place (or, with ``check``, only compare); returns the files that were stale."""
    stale = []
    for f in files:
        old = f.read_text(encoding="utf-8")
        new = render_text(old, results_dir)
        if new != old:
            stale.append(f)
            if not check:
                write_text(f, new)
    return stale


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m drill_env.published",
        description="Fill the results / value / generated markers of README.md and docs/ from docs/results/*.json.",
    )
    ap.add_argument(
        "files", nargs="*", type=Path, help="Markdown files (default: README.md and docs/**/*.md)"
    )
    ap.add_argument("--check", action="store_true", help="change nothing; list stale files and exit 1 if any")
    ap.add_argument(
        "--results-dir", type=Path, default=None, help="folder of the result files (docs/results)"
    )
    a = ap.parse_args(argv)
    files = a.files or markdown_files()
    try:
        stale = render_files(files, a.results_dir, check=a.check)
    except (FileNotFoundError, KeyError, ValueError) as exc:
        print(f"python -m drill_env.published: error: {exc}", file=sys.stderr)
        return 2
    for f in stale:
        print(f"{'stale' if a.check else 'rendered'}: {f}")
    return 1 if (a.check and stale) else 0


if __name__ == "__main__":  # run the imported module's main, where drill_env.docgen registers its generators
    import drill_env.docgen  # noqa: F401  (the generators of the docs' tables: the program, not the library)
    from drill_env.published import main as _main

    raise SystemExit(_main())
