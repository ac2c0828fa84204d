"""Reader for WITSML 1.4.1.1 ``log`` objects (time-indexed), parsed with a hardened XML parser.

Files come from elsewhere, so the XML is parsed with ``defusedxml`` (extra ``logs``): document type declarations,
entity declarations (entity-expansion "billion laughs") and external entities are refused. Without defusedxml a
file holding ``<!DOCTYPE`` or ``<!ENTITY`` is refused before :mod:`xml.etree.ElementTree` sees it.

The file is a ``<logs xmlns="http://www.witsml.org/schemas/1series" version="1.4.1.1">`` document holding one
or more ``<log>`` elements (a bare ``<log>`` root and a missing namespace are accepted too). Per log:

* ``<indexType>`` must be ``date time`` (ISO 8601 index) or ``elapsed time`` (numeric, unit of the index
  curve); depth-indexed logs are refused with a clear error.
* Columns follow ``<logData><mnemonicList>``; units come from ``<logCurveInfo><unit>`` of each mnemonic, else
  ``<unitList>``. Rows are the comma-separated ``<data>`` elements; empty fields are empty cells.
* The null marker is the log's ``<nullValue>`` (a curve's own ``<nullValue>`` wins for that curve), plus any
  ``[nulls] values`` of a mapping, plus the universal −999.25 (files that declare −9999 and write −999.25 exist).
* Mnemonics are mapped to canonical channels with the default table ``mappings/witsml_default.toml`` (e.g.
  ``HKLD`` → hookload, ``SURF_RPM`` in c/s → rpm in rad/s, ``BLOCKCOMP`` → block position,
  ``RigActivityCode`` → rig_state with the Volve code table), overridable by a mapping or ``mnemonics=``.
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from drill_env.io._common import merge_nulls, note_unmapped, resolve_mnemonics
from drill_env.io.log import DrillingLog, LogFormatError
from drill_env.io.mapping import LogMapping, load_mapping
from drill_env.io.quality import NullSpec, RawChannel, assemble_log

WITSML_1_SERIES_NS = "http://www.witsml.org/schemas/1series"


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _child(el: ET.Element, name: str) -> ET.Element | None:
    for c in el:
        if _local(c.tag) == name:
            return c
    return None


def _children(el: ET.Element, name: str) -> list[ET.Element]:
    return [c for c in el if _local(c.tag) == name]


def _text(el: ET.Element, name: str) -> str | None:
    c = _child(el, name)
    return None if c is None or c.text is None else c.text.strip()


def _null_spec(text: str | None, where: str) -> NullSpec | None:
    if text is None or text == "":
        return None
    try:
        return NullSpec((float(text),), ())
    except ValueError:
        return NullSpec((), (text.strip().lower(),))


def _parse_xml(p: Path, src: str) -> ET.Element:
    try:
        import defusedxml.ElementTree as safe_et
    except ImportError:  # pragma: no cover - defusedxml is in the `logs` extra
        safe_et = None
    try:
        if safe_et is not None:
            return safe_et.parse(p, forbid_dtd=True).getroot()
        data = p.read_bytes()
        if b"<!DOCTYPE" in data or b"<!ENTITY" in data:
            raise LogFormatError(
                f"{src}: XML with a DOCTYPE or ENTITY declaration refused (install defusedxml)"
            )
        return ET.fromstring(data)
    except ET.ParseError as exc:
        raise LogFormatError(f"{src}: not well-formed XML: {exc}") from None
    except LookupError as exc:  # <?xml ... encoding="unknown"?>
        raise LogFormatError(f"{src}: XML in an encoding Python does not know: {exc}") from None
    except RecursionError:
        raise LogFormatError(f"{src}: XML nested too deeply to be a WITSML log") from None
    except OSError as exc:
        raise LogFormatError(f"{src}: cannot be read: {exc}") from None
    except ValueError as exc:  # defusedxml: DTDForbidden, EntitiesForbidden, ExternalReferenceForbidden
        if isinstance(exc, LogFormatError):
            raise
        raise LogFormatError(
            f"{src}: XML refused by the hardened parser ({type(exc).__name__}: {exc}); a WITSML log needs no "
            "DOCTYPE or entity declarations"
        ) from None


def load_witsml(
    path: str | Path,
    mapping: str | Path | Mapping[str, Any] | LogMapping | None = None,
    *,
    mnemonics: Mapping[str, str | Sequence[str]] | None = None,
    log_index: int = 0,
) -> DrillingLog:
    """Read one time-indexed ``log`` of a WITSML 1.4.1.1 file into a :class:`DrillingLog`.

    Args:
        path: the XML file.
        mapping: optional mapping (path, shipped name, dict) with ``[channels]``/``[mnemonics]``/``[extra]``/
            ``[nulls]``/``[quality]``/``[rig_state] codes``.
        mnemonics: per-call override, channel → mnemonic (or candidate list).
        log_index: which ``<log>`` of a ``<logs>`` document.

    Raises:
        LogFormatError: not well-formed XML, not a WITSML log, depth-indexed, no data, inconsistent lists.
        MappingError: a mnemonic named by the mapping or override is not in the file.
    """
    p = Path(path)
    src = str(p)
    m = load_mapping(mapping) if mapping is not None else None
    root = _parse_xml(p, src)
    notes: list[str] = []
    log = _pick_log(root, log_index, src, notes)
    index_type = (_text(log, "indexType") or "").lower()
    if index_type not in ("date time", "elapsed time"):
        raise LogFormatError(
            f"{src}: indexType {index_type or 'missing'!r}; only time-indexed logs ('date time', "
            "'elapsed time') are supported"
        )
    file_null = _null_spec(_text(log, "nullValue"), src)
    curve_info: dict[str, tuple[str | None, NullSpec | None]] = {}
    for ci in _children(log, "logCurveInfo"):
        mn = _text(ci, "mnemonic")
        if mn:
            curve_info[mn] = (_text(ci, "unit"), _null_spec(_text(ci, "nullValue"), src))
    tab = _log_data(log, src)
    units_by_name = {}
    for i, n in enumerate(tab.names):
        info_unit = curve_info.get(n, (None, None))[0]
        units_by_name[n] = info_unit if info_unit is not None else tab.units[i]
    available = {n: units_by_name[n] for n in tab.names if n != tab.index_curve}
    rejected: dict[str, str] = {}
    resolved, codes = resolve_mnemonics(available, m, mnemonics, file=src, notes=notes, rejected=rejected)
    raw = [
        RawChannel(
            channel=r.channel,
            source=r.mnemonic,
            unit=r.unit,
            cells=tab.cols[tab.names.index(r.mnemonic)],
            scale=r.scale,
            extra=r.extra,
            nulls=merge_nulls(curve_info.get(r.mnemonic, (None, None))[1] or file_null, m),
        )
        for r in resolved
    ]
    note_unmapped("mnemonics", tab.names, {r.mnemonic for r in resolved} | {tab.index_curve}, notes)
    tfmt, tunit = _time_format(index_type, units_by_name.get(tab.index_curve), tab.index_curve, notes)
    out = assemble_log(
        source=src,
        time_cells=tab.cols[tab.names.index(tab.index_curve)],
        time_format=tfmt,
        time_unit=tunit,
        channels=raw,
        nulls=merge_nulls(file_null, m),
        options=m.quality if m else None,
        rig_codes=codes,
        notes=notes,
        rejected=rejected,
        n_ragged_rows=tab.n_ragged,
    )
    if tab.dup_warnings:
        q = dataclasses.replace(out.quality, warnings=(*out.quality.warnings, *tab.dup_warnings))
        out = dataclasses.replace(out, quality=q)
    return out


def _pick_log(root: ET.Element, log_index: int, src: str, notes: list[str]) -> ET.Element:
    """The ``<log>`` number ``log_index`` of a WITSML 1.x ``<logs>`` root (or the root itself, a bare ``<log>``).

    Raises:
        LogFormatError: WITSML 2.x, another root, no ``<log>``, ``log_index`` out of range.
    """
    ns = root.tag[1:].split("}")[0] if root.tag.startswith("{") else ""
    schema = root.get("schemaVersion", "") or root.get("version", "")
    if "witsmlv2" in ns.lower() or "energyml" in ns.lower() or schema.startswith("2"):
        raise LogFormatError(
            f"{src}: WITSML 2.x ({'namespace ' + repr(ns) if ns else 'schemaVersion ' + repr(schema)}, root "
            f"<{_local(root.tag)}>) is not supported: this reader reads WITSML 1.4.1.1 <logs>/<log> (export the log "
            "as WITSML 1.4.1.1, LAS 2.0 or CSV)"
        )
    if ns and ns != WITSML_1_SERIES_NS:
        notes.append(f"XML namespace {ns!r} is not the WITSML 1.x namespace; read anyway")
    if _local(root.tag) == "logs":
        logs = _children(root, "log")
        version = root.get("version", "")
        if version and not version.startswith("1.4"):
            notes.append(f"WITSML version {version!r}; this reader targets 1.4.1.1")
    elif _local(root.tag) == "log":
        logs = [root]
    else:
        raise LogFormatError(f"{src}: root element <{_local(root.tag)}> is not a WITSML <logs> or <log>")
    if not logs:
        raise LogFormatError(f"{src}: no <log> element")
    if not 0 <= log_index < len(logs):
        raise LogFormatError(f"{src}: log_index {log_index} out of range, the file has {len(logs)} logs")
    return logs[log_index]


@dataclass(frozen=True)
class _LogData:
    """The ``<logData>`` of a log: mnemonics, their ``<unitList>`` units and the columns of text cells."""

    names: list[str]
    units: list[str]
    index_curve: str
    cols: list[tuple[str, ...]]
    n_ragged: int  # rows with a wrong number of fields (padded or cut)
    dup_warnings: list[str]


def _log_data(log: ET.Element, src: str) -> _LogData:
    """Read ``<logData>``: ``<mnemonicList>``, ``<unitList>`` and the ``<data>`` rows, checked for consistency."""
    index_curve = _text(log, "indexCurve")
    ld = _child(log, "logData")
    if ld is None:
        raise LogFormatError(f"{src}: <log> has no <logData>")
    mlist = _text(ld, "mnemonicList")
    if not mlist:
        raise LogFormatError(f"{src}: <logData> has no <mnemonicList> (WITSML 1.4.1.1 requires it)")
    names = [s.strip() for s in mlist.split(",")]
    dup_warnings = []
    for n in dict.fromkeys(names):
        at = [i for i, x in enumerate(names) if x == n]
        if len(at) > 1:
            dup_warnings.append(
                f"mnemonic {n!r} appears {len(at)} times in mnemonicList (fields {at}): the first is used; rename the "
                "others or map the channel you mean explicitly"
            )
    ulist_text = _text(ld, "unitList")
    ulist = [s.strip() for s in ulist_text.split(",")] if ulist_text is not None else [""] * len(names)
    if len(ulist) != len(names):
        raise LogFormatError(f"{src}: unitList has {len(ulist)} entries, mnemonicList {len(names)}")
    if index_curve is None:
        index_curve = names[0]
    if index_curve not in names:
        raise LogFormatError(f"{src}: index curve {index_curve!r} not in mnemonicList")
    data_rows = [(d.text or "") for d in _children(ld, "data")]
    if not data_rows:
        raise LogFormatError(f"{src}: <logData> has no <data> rows")
    width = len(names)
    ragged = 0
    rows: list[list[str]] = []
    for line in data_rows:
        f = line.split(",")
        if len(f) != width:
            ragged += 1
            f = (f + [""] * width)[:width]
        rows.append(f)
    return _LogData(names, ulist, index_curve, list(zip(*rows)), ragged, dup_warnings)


def _time_format(
    index_type: str, unit: str | None, index_curve: str, notes: list[str]
) -> tuple[str | None, str | None]:
    """``(time_format, time_unit)`` of the index: ISO timestamps, or elapsed time in its unit (seconds if none)."""
    if index_type == "date time":
        return "iso", None
    tunit = unit or "s"
    if tunit.strip().lower() in ("", "unitless", "none", "euc"):
        notes.append(f"elapsed-time index {index_curve!r} has no unit; seconds assumed")
        tunit = "s"
    return None, tunit
