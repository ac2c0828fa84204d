"""Reader for LAS 2.0 time logs through lasio (imported lazily: the ``logs`` extra).

The file is read with ``null_policy="none"`` so that the ``~Well NULL`` value (and a mapping's ``[nulls]``) is
found and counted here rather than silently replaced. The time curve is the mapping's ``[time] column``, else the
index curve when its unit is a time unit or its mnemonic is TIME/ETIM, else the first such curve; depth-indexed
files without a time curve are refused. Curves map to canonical channels with the default mnemonic table
(``mappings/witsml_default.toml``), overridable by a mapping or ``mnemonics=``; units come from the ~Curve
section unless the mapping gives one.
"""

from __future__ import annotations

import contextlib
import logging
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.io import units as _units
from drill_env.io._common import merge_nulls, note_unmapped, resolve_mnemonics
from drill_env.io.log import DrillingLog, LogFormatError, MappingError
from drill_env.io.mapping import LogMapping, load_mapping
from drill_env.io.quality import NullSpec, RawChannel, assemble_log

TIME_MNEMONICS: tuple[str, ...] = ("TIME", "ETIM", "ETIME", "ELAPSED_TIME", "TIM")


def _lasio() -> Any:
    try:
        import lasio
    except ImportError as exc:  # pragma: no cover - exercised only without lasio
        from drill_env.cliargs import missing_extra_message

        raise ModuleNotFoundError(
            f"reading LAS files {missing_extra_message('lasio')}", name="lasio"
        ) from exc
    return lasio


def _is_time_unit(unit: str) -> bool:
    try:
        _units.conversion_factor(unit, "s")
    except ValueError:
        return False
    return unit.strip() != ""


def _note_duplicates(
    names: Sequence[str], resolved: set[str], notes: list[str], rejected: dict[str, str]
) -> None:
    """lasio renames repeated mnemonics ``BDEP:1``, ``BDEP:2``: say so, and which channel it leaves unread."""
    groups: dict[str, list[str]] = {}
    for n in names:
        base, sep, k = n.rpartition(":")
        if sep and k.isdigit():
            groups.setdefault(base.upper(), []).append(n)
    if not groups:
        return
    from drill_env.io._common import default_mnemonic_mapping

    cands = default_mnemonic_mapping().mnemonics
    for base, dup in groups.items():
        msg = (
            f"curve {base!r} appears {len(dup)} times in the file ({', '.join(dup)}): name the one to use in the "
            "mapping's [channels]"
        )
        notes.append(msg)
        for ch, mns in cands.items():
            if ch not in resolved and base in (x.upper() for x in mns):
                rejected.setdefault(ch, msg)


def _declared_version(p: Path) -> str:
    """The ``VERS.`` value of the ``~V`` section (the first 64 KiB), ``""`` when not found."""
    try:
        with open(p, "rb") as fh:
            head = fh.read(65536).decode("latin-1")
    except OSError:
        return ""
    mt = re.search(r"^\s*VERS\s*\.\s*([0-9][0-9.]*)", head, re.M | re.I)
    return mt.group(1) if mt else ""


@contextlib.contextmanager
def _lasio_messages(out: list[str]) -> Iterator[None]:
    """Collect what lasio logs while reading (it would print "Only engine='normal' can read wrapped files" and the
    like on every read) into ``out``."""

    class _Keep(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            out.append(record.getMessage()[:300])

    lg = logging.getLogger("lasio")
    h = _Keep(level=logging.INFO)
    old_prop, old_level = lg.propagate, lg.level
    lg.addHandler(h)
    lg.propagate = False
    lg.setLevel(logging.INFO)
    try:
        yield
    finally:
        lg.removeHandler(h)
        lg.propagate, lg.level = old_prop, old_level


def load_las(
    path: str | Path,
    mapping: str | Path | Mapping[str, Any] | LogMapping | None = None,
    *,
    mnemonics: Mapping[str, str | Sequence[str]] | None = None,
) -> DrillingLog:
    """Read a LAS 2.0 file with lasio into a :class:`DrillingLog`.

    Args:
        path: the LAS file.
        mapping: optional mapping (``[time]``, ``[channels]``, ``[mnemonics]``, ``[extra]``, ``[nulls]``,
            ``[quality]``, ``[rig_state] codes``).
        mnemonics: per-call override, channel → mnemonic (or candidate list).

    Raises:
        ImportError: lasio missing (with the install hint).
        LogFormatError: lasio cannot read the file, no curves, or no time curve.
        MappingError: a mnemonic named by the mapping or override is not in the file.
    """
    lasio = _lasio()
    p = Path(path)
    src = str(p)
    m = load_mapping(mapping) if mapping is not None else None
    declared = _declared_version(p)
    if declared and not declared.startswith("2"):
        raise LogFormatError(
            f"{src}: LAS version {declared} is not supported: this reader reads LAS 2.0 (export the log as LAS 2.0 "
            "or CSV with a mapping)"
        )
    said: list[str] = []
    try:
        with _lasio_messages(
            said
        ):  # lasio logs to the root logger; its messages become notes, not stderr lines
            las = lasio.read(src, null_policy="none")
    except Exception as exc:  # lasio raises many types (LASHeaderError, ValueError, KeyError, ...)
        raise LogFormatError(f"{src}: lasio cannot read it as LAS: {type(exc).__name__}: {exc}") from None
    curves = list(las.curves)
    if not curves or len(curves[0].data) == 0:
        raise LogFormatError(f"{src}: LAS file has no curves or no data")
    notes: list[str] = [f"lasio: {t}" for t in dict.fromkeys(said)]
    version = str(getattr(las.version.get("VERS"), "value", "")) if "VERS" in las.version else ""
    if version and not version.startswith("2"):
        notes.append(f"LAS version {version!r}; this reader targets 2.0")
    names = [c.mnemonic for c in curves]
    units = {c.mnemonic: (c.unit or "") for c in curves}
    tc = _time_curve(names, units, m, src, notes)
    available = {n: units[n] for n in names if n != tc.name}
    rejected: dict[str, str] = {}
    resolved, codes = resolve_mnemonics(available, m, mnemonics, file=src, notes=notes, rejected=rejected)
    _note_duplicates(names, {r.channel for r in resolved}, notes, rejected)
    data = {c.mnemonic: c.data for c in curves}
    raw = [
        RawChannel(r.channel, r.mnemonic, r.unit, np.asarray(data[r.mnemonic]), r.scale, r.extra)
        for r in resolved
    ]
    note_unmapped("curves", names, {r.mnemonic for r in resolved} | {tc.name}, notes)
    return assemble_log(
        source=src,
        time_cells=np.asarray(data[tc.name]),
        time_format=tc.format,
        time_unit=tc.unit,
        channels=raw,
        nulls=merge_nulls(_well_null(las), m),
        options=m.quality if m else None,
        rig_codes=codes,
        notes=notes,
        rejected=rejected,
        n_ragged_rows=0,
    )


@dataclass(frozen=True)
class _TimeCurve:
    """The LAS curve that holds time, and how its cells are read (:func:`drill_env.io.timeaxis.parse_time`)."""

    name: str
    format: str | None
    unit: str | None


def _time_curve(names: list[str], units: dict[str, str], m: LogMapping | None, src: str,
                notes: list[str]) -> _TimeCurve:  # fmt: skip
    """The mapping's ``[time] column``, else the index curve when it is time, else a curve named like time.

    Raises:
        MappingError: the mapping's time curve is not in the file.
        LogFormatError: no time curve.
    """
    upper = {n.upper(): n for n in names}
    time_fmt: str | None = None
    time_unit: str | None = None
    if m is not None and m.time is not None and m.time.column is not None:
        col = m.time.column
        if isinstance(col, int):
            if col >= len(names):
                raise MappingError(f"mapping {m.path}: [time] column index {col} out of range in {src}")
            time_name = names[col]
        elif col.upper() in upper:
            time_name = upper[col.upper()]
        else:
            raise MappingError(f"mapping {m.path}: [time] curve {col!r} not in {src}; curves are {names}")
        time_fmt = m.time.format
        time_unit = m.time.unit
    else:
        first = names[0]
        found = first if _is_time_unit(units[first]) or first.upper() in TIME_MNEMONICS else None
        if found is None:
            found = next((upper[t] for t in TIME_MNEMONICS if t in upper), None)
        if found is None:
            raise LogFormatError(
                f"{src}: no time curve (index {first!r} [{units[first]}] is not time, and none of "
                f"{TIME_MNEMONICS}); a DrillingLog needs time, name it in a mapping's [time] column"
            )
        time_name = found
    if time_fmt is None and time_unit is None:
        tu = units[time_name]
        if _is_time_unit(tu):
            time_unit = tu
        else:
            time_unit = "s"
            notes.append(f"time curve {time_name!r} unit {tu!r} is not a time unit; seconds assumed")
    return _TimeCurve(time_name, time_fmt, time_unit)


def _well_null(las: Any) -> NullSpec | None:
    """The ``~Well NULL`` marker (None: none, or not a number)."""
    if "NULL" not in las.well:
        return None
    try:
        return NullSpec((float(las.well["NULL"].value),), ())
    except (TypeError, ValueError):
        return None
