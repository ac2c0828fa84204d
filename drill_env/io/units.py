"""Unit parsing and conversion to SI for drilling-log channels, through pint.

Unit strings are written in many ways in real files (``"kkgf"``, ``"kN.m"``, ``"ft-lbf"``, ``"c/s"``, ``"m/h"``,
``"1/min"``, ``"M3/S"``, ``"KLBF"``). :func:`parse_unit` first looks the string up in :data:`UNIT_ALIASES`
(exact, then case-folded), else normalises it (``.``/``-``/``·`` between names become ``*``, ``m3`` becomes
``m**3``) and checks it against an allow-list grammar (all in :mod:`drill_env.io.unitnames`), then hands it to
one module-level pint ``UnitRegistry`` built lazily on first use. Conversion factors
come from pint, never from hand-written constants.

Rotary speed needs care: pint treats the radian as dimensionless, so a bare frequency (``"1/min"``, ``"1/s"``,
``"Hz"``) would convert to rad/s without the factor 2π. For the ``rpm`` channel such a unit is read as
revolutions per unit time (``"1/min"`` is rpm), see :func:`conversion_factor`.

SI targets per canonical channel are in :data:`SI_UNITS`; the ``rpm`` channel is stored in rad/s (use
:func:`rad_per_s_to_rpm` to show it in rpm).
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

from drill_env.io.unitnames import TOKEN_ALIASES, UNIT_ALIASES, check_grammar, normalise

__all__ = [
    "SI_LABELS",
    "SI_UNITS",
    "TOKEN_ALIASES",
    "UNIT_ALIASES",
    "base_si",
    "base_si_affine",
    "channel_factor",
    "conversion_factor",
    "parse_unit",
    "rad_per_s_to_rpm",
    "rpm_to_rad_per_s",
    "si_label",
    "si_unit_for",
    "to_si",
    "unit_registry",
]

#: SI unit (pint expression) each canonical channel is stored in.
SI_UNITS: dict[str, str] = {
    "hole_depth": "m",
    "bit_depth": "m",
    "block_position": "m",
    "hookload": "N",
    "wob": "N",
    "rpm": "rad/s",
    "torque": "N*m",
    "rop": "m/s",
    "flow_in": "m**3/s",
    "spp": "Pa",
    "rig_state": "dimensionless",
    "hole_diameter": "m",
    "tvd": "m",
}

#: Human-readable label of each SI target (what ``DrillingLog.units`` holds).
SI_LABELS: dict[str, str] = {
    "m": "m",
    "N": "N",
    "rad/s": "rad/s",
    "N*m": "N·m",
    "m/s": "m/s",
    "m**3/s": "m³/s",
    "Pa": "Pa",
    "dimensionless": "1",
}

_ROTARY_CHANNELS = frozenset({"rpm"})


@functools.lru_cache(maxsize=1)
def unit_registry() -> Any:
    """The one pint ``UnitRegistry`` of this package (built on first call; pint imported lazily).

    Raises:
        ImportError: pint is missing, with the install hint.
    """
    try:
        import pint
    except ImportError as exc:  # pragma: no cover - exercised only without pint
        from drill_env.cliargs import missing_extra_message

        raise ModuleNotFoundError(f"drill_env.io {missing_extra_message('pint')}", name="pint") from exc
    return pint.UnitRegistry()


@functools.lru_cache(maxsize=512)
def _parse_cached(text: str) -> Any:
    ureg = unit_registry()
    if text in UNIT_ALIASES:
        expr = UNIT_ALIASES[text]
    elif text.strip().lower() in UNIT_ALIASES:
        expr = UNIT_ALIASES[text.strip().lower()]
    else:
        expr = normalise(text)
        check_grammar(expr, text)  # before pint: untrusted text must not be able to hang it
    if expr == "dimensionless":
        return ureg.Quantity(1.0, "")
    try:
        q = ureg.parse_expression(expr)
    except (
        Exception
    ) as exc:  # pint raises several error types (UndefinedUnitError, DefinitionSyntaxError, ...)
        if any(c.isalpha() for c in text) and text == text.upper() and text != text.lower():
            # all capitals (LAS, WITS: "GAL/MIN", "FT*LBF"): the case carries no meaning there, read it lower-case
            try:
                return _parse_cached(text.lower())
            except ValueError:
                pass
        raise ValueError(f"unknown unit {text!r} (tried pint expression {expr!r})") from exc
    if not hasattr(q, "units") or str(q.units) == "dimensionless":
        raise ValueError(f"unit {text!r} is a bare number, not a unit")
    try:
        return q * 1.0
    except Exception:  # an offset unit (degC, degF): no multiplication, see base_si_affine
        return ureg.Quantity(1.0, q.units)


def parse_unit(text: str) -> Any:
    """Parse a unit string as found in a file into a pint ``Quantity`` of magnitude 1 (or the alias factor).

    Args:
        text: unit string, e.g. ``"kkgf"``, ``"kN.m"``, ``"ft-lbf"``, ``"c/s"``, ``"m/h"``, ``"1/min"``.

    Returns:
        A pint ``Quantity`` equal to one of the unit (e.g. ``parse_unit("klbf")`` is 1000 lbf).

    Raises:
        ValueError: the string is not a unit pint knows, even after the alias table.
    """
    if not isinstance(text, str):
        raise ValueError(f"unit must be a string, got {text!r}")
    return _parse_cached(text)


def _has_angle(q: Any) -> bool:
    """True when the unit carries an angle (revolution, cycle, degree, radian) once reduced to base units."""
    return "radian" in str(q.to_base_units().units)


def conversion_factor(unit: str, target: str, *, rotary: bool = False) -> float:
    """Multiplicative factor taking values in ``unit`` to ``target`` (both unit strings).

    Args:
        unit: source unit as written in the file (alias table applies).
        target: target unit, any pint expression (e.g. ``"rad/s"``, ``"N*m"``).
        rotary: read a bare frequency (``1/min``, ``1/s``, ``Hz``) as revolutions per unit time, as the rotary
            speed channel must; without it pint would drop the 2π between revolutions and radians.

    Raises:
        ValueError: unknown unit, or the two are not of the same dimension.
    """
    q = parse_unit(unit)
    ureg = unit_registry()
    if rotary and not _has_angle(q) and q.dimensionality == ureg.Quantity(1.0, "1/s").dimensionality:
        q = q * ureg.Quantity(1.0, "revolution")
    tq = parse_unit(target)
    if q.dimensionality != tq.dimensionality:
        raise ValueError(
            f"unit {unit!r} has dimension {q.dimensionality} but {target!r} needs {tq.dimensionality}"
        )
    factor = float(q.to(tq.units).magnitude) / float(tq.magnitude)
    if not math.isfinite(factor) or factor == 0.0:
        raise ValueError(f"unit {unit!r} gives a degenerate factor {factor!r} to {target!r}")
    return factor


def si_unit_for(channel: str) -> str:
    """The pint expression of the SI unit a canonical channel is stored in (:data:`SI_UNITS`)."""
    try:
        return SI_UNITS[channel]
    except KeyError:
        raise ValueError(f"unknown channel {channel!r}; canonical channels are {sorted(SI_UNITS)}") from None


def si_label(channel: str) -> str:
    """Printable SI unit of a canonical channel (``"N·m"``, ``"m³/s"``, ``"1"`` for codes)."""
    return SI_LABELS[si_unit_for(channel)]


def channel_factor(channel: str, unit: str) -> float:
    """Factor taking a canonical channel from ``unit`` to its SI unit (rotary rule applied to ``rpm``).

    Raises:
        ValueError: unknown channel or unit, or a unit of the wrong dimension for the channel.
    """
    target = si_unit_for(channel)
    try:
        return conversion_factor(unit, target, rotary=channel in _ROTARY_CHANNELS)
    except ValueError as exc:
        raise ValueError(f"channel {channel!r}: {exc}") from None


def to_si(values: np.ndarray, unit: str, channel: str) -> tuple[np.ndarray, str]:
    """Convert an array of a canonical channel to SI; returns ``(values_si, si_label)``. NaN stays NaN."""
    f = channel_factor(channel, unit)
    return np.asarray(values, dtype=np.float64) * f, si_label(channel)


_EXTRA_TARGETS = {
    "m": "m",
    "N": "N",
    "N*m": "N·m",
    "Pa": "Pa",
    "m/s": "m/s",
    "m**3/s": "m³/s",
    "m**3": "m³",
    "kg/m**3": "kg/m³",
    "1/s": "1/s",
    "s": "s",
    "kg": "kg",
    "W": "W",
    "K": "K",
}


def base_si(unit: str) -> tuple[float, str]:
    """Factor and SI label for a non-canonical extra channel.

    The target is the first of m, N, N·m, Pa, m/s, m³/s, m³, kg/m³, rad/s, 1/s, s, kg, W, K with the same
    dimension, else pint's base units; angles go to rad and other dimensionless units to 1. Examples:
    ``"%"`` → ``(0.01, "1")``, ``"deg"`` → ``(π/180, "rad")``, ``"1/min"`` → ``(1/60, "1/s")``,
    ``"psi"`` → ``(6894.76, "Pa")``.
    """
    q = parse_unit(unit)
    ureg = unit_registry()
    if _is_offset(q):
        raise ValueError(f"unit {unit!r} has an offset (a temperature scale): use base_si_affine")
    if q.dimensionless:
        if _has_angle(q):
            return float(q.to("radian").magnitude), "rad"
        return float(q.to("").magnitude), "1"
    if _has_angle(q) and q.dimensionality == ureg.Quantity(1.0, "1/s").dimensionality:
        return float(q.to("rad/s").magnitude), "rad/s"
    for target, label in _EXTRA_TARGETS.items():
        if ureg.Quantity(1.0, target).dimensionality == q.dimensionality:
            return float(q.to(target).magnitude), label
    b = q.to_base_units()
    return float(b.magnitude), f"{b.units:~}".replace(" ", "")


def _is_offset(q: Any) -> bool:
    try:
        q * 1.0
    except Exception:
        return True
    return False


def base_si_affine(unit: str) -> tuple[float, float, str]:
    """``(factor, offset, label)`` with SI = raw · factor + offset, for extra channels.

    Like :func:`base_si` (offset 0) but also for temperature scales: ``"degC"`` → ``(1, 273.15, "K")``,
    ``"degF"`` → ``(5/9, 255.37…, "K")``.
    """
    q = parse_unit(unit)
    if not _is_offset(q):
        f, label = base_si(unit)
        return f, 0.0, label
    ureg = unit_registry()
    zero = float(ureg.Quantity(0.0, q.units).to("kelvin").magnitude)
    one = float(ureg.Quantity(1.0, q.units).to("kelvin").magnitude)
    return one - zero, zero, "K"


def rad_per_s_to_rpm(omega_rad_per_s: np.ndarray | float) -> np.ndarray | float:
    """Rotary speed from rad/s to revolutions per minute (factor from pint: 60/(2π))."""
    return np.asarray(omega_rad_per_s) * conversion_factor("rad/s", "revolution/minute")


def rpm_to_rad_per_s(rpm: np.ndarray | float) -> np.ndarray | float:
    """Rotary speed from revolutions per minute to rad/s (factor from pint: 2π/60)."""
    return np.asarray(rpm) * conversion_factor("rpm", "rad/s")
