"""Helpers shared by the readers: mnemonic resolution against the default table, column lookup."""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from drill_env.io import units as _units
from drill_env.io.log import CANONICAL_CHANNELS, LogFormatError, MappingError
from drill_env.io.mapping import LogMapping, load_mapping, mappings_dir
from drill_env.io.quality import NullSpec

DEFAULT_MNEMONIC_MAPPING = "witsml_default"


@functools.lru_cache(maxsize=1)
def default_mnemonic_mapping() -> LogMapping:
    """The shipped ``witsml_default.toml`` (candidate mnemonics per channel, Volve rig codes)."""
    return load_mapping(mappings_dir() / f"{DEFAULT_MNEMONIC_MAPPING}.toml")


@dataclass(frozen=True)
class Resolved:
    """A canonical or extra channel resolved to a curve of the file."""

    channel: str
    mnemonic: str
    unit: str
    scale: float
    extra: bool


def merge_nulls(base: NullSpec | None, m: LogMapping | None) -> NullSpec:
    """The file's declared null marker ``base``, the mapping's ``[nulls]``, and the universal −999.25 (files that
    declare another marker and write −999.25 exist)."""
    out = base or NullSpec((), ())
    if m is not None and m.nulls is not None:
        out = NullSpec(out.numbers + m.nulls.numbers, out.texts + m.nulls.texts)
    default = NullSpec().numbers
    return NullSpec(out.numbers + tuple(x for x in default if x not in out.numbers), out.texts)


def note_unmapped(what: str, names: Sequence[str], used: set[str], notes: list[str]) -> None:
    """Note the file's curves (``what``: "mnemonics", "curves") that no channel uses."""
    unmapped = [n for n in names if n not in used]
    if unmapped:
        notes.append(f"unmapped {what}: {', '.join(unmapped)}")


def find_column(names: Sequence[str], wanted: str | int, *, where: str) -> int:
    """Index of ``wanted`` in ``names``: exact (after strip), else unique case-insensitive; ints are indices.

    Raises:
        MappingError: not found or ambiguous, naming ``where`` and listing the columns.
    """
    if isinstance(wanted, int):
        if wanted < 0:
            raise MappingError(f"{where}: column index must be >= 0 (0-based), got {wanted}")
        if wanted >= len(names):
            raise MappingError(
                f"{where}: column index {wanted} out of range, the file has {len(names)} columns"
            )
        return wanted
    stripped = [n.strip() for n in names]
    exact = [i for i, n in enumerate(stripped) if n == wanted.strip()]
    if len(exact) > 1:
        raise MappingError(
            f"{where}: column {wanted!r} appears {len(exact)} times in the header (fields {exact}); "
            "refer to the one you mean by its 0-based index or rename it in [csv] columns"
        )
    if exact:
        return exact[0]
    low = [n.lower() for n in stripped]
    hits = [i for i, n in enumerate(low) if n == wanted.strip().lower()]
    if len(hits) == 1:
        return hits[0]
    if len(hits) > 1:
        raise MappingError(f"{where}: column {wanted!r} matches several columns case-insensitively")
    shown = ", ".join(repr(n) for n in stripped[:40]) + (" ..." if len(stripped) > 40 else "")
    raise MappingError(f"{where}: column {wanted!r} not found; columns are {shown}")


def resolve_mnemonics(
    available: Mapping[str, str],
    mapping: LogMapping | None,
    override: Mapping[str, str | Sequence[str]] | None,
    *,
    file: str,
    notes: list[str],
    rejected: dict[str, str] | None = None,
) -> tuple[list[Resolved], str | None]:
    """Pick a file curve for each canonical channel (and the mapping's extras).

    Precedence: ``override`` (dict channel → mnemonic or list) > mapping ``[channels]`` > mapping
    ``[mnemonics]`` > the default table. A channel named explicitly (override or ``[channels]``) must exist in
    the file and have a convertible unit, else MappingError / LogFormatError; a default candidate that is missing
    is skipped and one with an unusable unit is skipped with a note.

    Args:
        available: mnemonic as in the file → its unit string.
        mapping: user mapping or None.
        override: per-call mnemonic override.
        file: data file, for messages.
        notes: list the report notes are appended to.
        rejected: dict receiving channel → reason for default candidates skipped for their unit.

    Returns:
        ``(resolved, rig_codes)``.
    """
    default = default_mnemonic_mapping()
    where = f"mapping {mapping.path}" if mapping is not None else "default mnemonic table"
    upper = {m.upper(): m for m in available}
    explicit = _explicit_channels(mapping, override, upper, file)
    candidates = dict(default.mnemonics)
    if mapping is not None:
        candidates.update(mapping.mnemonics)
    out: list[Resolved] = []
    for ch in CANONICAL_CHANNELS:
        if ch in explicit:
            out.append(_resolve_explicit(ch, explicit[ch], available, upper, where=where, file=file))
            continue
        hit = _resolve_default(ch, candidates.get(ch, ()), available, upper, notes, rejected)
        if hit is not None:
            out.append(hit)
    out.extend(_resolve_extras(mapping, available, upper, where=where, file=file))
    codes = None
    if any(r.channel == "rig_state" for r in out):
        codes = (
            mapping.rig_state.codes if mapping and mapping.rig_state.codes else None
        ) or default.rig_state.codes
    return out, codes


def _explicit_channels(
    mapping: LogMapping | None,
    override: Mapping[str, str | Sequence[str]] | None,
    upper: Mapping[str, str],
    file: str,
) -> dict[str, tuple[str, str | None, float]]:
    """Channel → (mnemonic, unit or None, scale) named by the mapping's ``[channels]`` and the override (wins)."""
    explicit: dict[str, tuple[str, str | None, float]] = {}
    for ch, spec in mapping.channels.items() if mapping else ():
        explicit[ch] = (str(spec.column), spec.unit, spec.scale)
    for ch, mn in (override or {}).items():
        if ch not in CANONICAL_CHANNELS:
            raise MappingError(
                f"mnemonic override: unknown channel {ch!r}; allowed: {', '.join(CANONICAL_CHANNELS)}"
            )
        if isinstance(mn, str):
            explicit[ch] = (mn, None, 1.0)
        else:
            hit = next((m for m in mn if m.upper() in upper), None)
            if hit is None:
                raise MappingError(f"mnemonic override for {ch!r}: none of {list(mn)} in {file}")
            explicit[ch] = (hit, None, 1.0)
    return explicit


def _resolve_explicit(ch: str, named: tuple[str, str | None, float], available: Mapping[str, str],
                      upper: Mapping[str, str], *, where: str, file: str) -> Resolved:  # fmt: skip
    """A channel named explicitly: it must be in the file, with a unit convertible to the channel's."""
    mn, unit, scale = named
    if mn.upper() not in upper:
        shown = ", ".join(sorted(available))
        raise MappingError(f"{where}: [channels.{ch}] mnemonic {mn!r} not in {file}; it has {shown}")
    real = upper[mn.upper()]
    u = unit if unit is not None else available[real]
    try:
        _units.channel_factor(ch, u)
    except ValueError as exc:
        raise LogFormatError(f"{file}: curve {real!r} for channel {ch!r}: {exc}") from None
    return Resolved(ch, real, u, scale, False)


def _resolve_default(ch: str, candidates: Sequence[str], available: Mapping[str, str], upper: Mapping[str, str],
                     notes: list[str], rejected: dict[str, str] | None) -> Resolved | None:  # fmt: skip
    """The first default candidate of ``ch`` in the file with a usable unit (the others noted), or None."""
    for mn in candidates:
        if mn.upper() not in upper:
            continue
        real = upper[mn.upper()]
        try:
            _units.channel_factor(ch, available[real])
        except ValueError as exc:
            notes.append(f"default mnemonic {real!r} skipped for {ch}: {exc}")
            if rejected is not None:
                rejected.setdefault(ch, f"curve {real!r} [{available[real]}]: {exc}")
            continue
        if rejected is not None:
            rejected.pop(ch, None)  # an earlier candidate was unusable but this one is fine
        return Resolved(ch, real, available[real], 1.0, False)
    return None


def _resolve_extras(mapping: LogMapping | None, available: Mapping[str, str], upper: Mapping[str, str], *,
                    where: str, file: str) -> list[Resolved]:  # fmt: skip
    """The mapping's ``[extra]`` channels: each must be in the file, with a unit convertible to SI."""
    out: list[Resolved] = []
    for name, spec in mapping.extra.items() if mapping else ():
        col = str(spec.column)
        if col.upper() not in upper:
            raise MappingError(f"{where}: [extra.{name}] mnemonic {col!r} not in {file}")
        real = upper[col.upper()]
        u = spec.unit if spec.unit is not None else available[real]
        try:
            _units.base_si_affine(u)
        except ValueError as exc:
            raise LogFormatError(f"{file}: curve {real!r} for extra channel {name!r}: {exc}") from None
        out.append(Resolved(name, real, u, spec.scale, True))
    return out
