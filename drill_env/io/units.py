"""Unit parsing and conversion to SI for drilling-log channels, through pint.

Unit strings are written in many ways in real files (``"kkgf"``, ``"kN.m"``, ``"ft-lbf"``, ``"c/s"``, ``"m/h"``,
``"1/min"``, ``"M3/S"``, ``"KLBF"``). :func:`parse_unit` first looks the string up in :data:`UNIT_ALIASES`
(exact, then case-folded), then normalises it (``.``/``-``/``·`` between names become ``*``, ``m3`` becomes
``m**3``) and hands it to one module-level pint ``UnitRegistry`` built lazily on first use. Conversion factors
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
import re
from typing import Any

import numpy as np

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

#: Unit strings found in drilling files → pint expressions. Keys are matched exactly first, then case-folded
#: (so ``"KLBF"`` finds ``"klbf"``). In drilling files ``"MPA"`` means megapascal and ``"M"`` metre, which is
#: why the case-folded table exists at all (pint would read ``"M"`` as molar).
UNIT_ALIASES: dict[str, str] = {
    # dimensionless / codes
    "": "dimensionless",
    "-": "dimensionless",
    "1": "dimensionless",
    "unitless": "dimensionless",
    "none": "dimensionless",
    "code": "dimensionless",
    "euc": "dimensionless",
    "%": "percent",
    "pct": "percent",
    "percent": "percent",
    # length
    "m": "meter",
    "ft": "foot",
    "feet": "foot",
    "in": "inch",
    "f": "foot",  # LAS 2.0 writes feet as F (pint would read farad)
    "usft": "survey_foot",  # US survey foot (pint would read micro-survey-foot)
    "ftus": "survey_foot",
    # force
    "n": "newton",
    "kn": "kilonewton",
    "dan": "10 * newton",
    "kdan": "1e4 * newton",
    "lbf": "pound_force",
    "klbf": "1000 * pound_force",
    "kip": "1000 * pound_force",
    "kips": "1000 * pound_force",
    "klb": "1000 * pound_force",  # LAS hook load / WOB "KLB": kilo-pound force
    "klbs": "1000 * pound_force",
    "kgf": "kilogram_force",
    "kkgf": "1000 * kilogram_force",
    "tonf": "1000 * kilogram_force",
    # torque
    "n.m": "newton * meter",
    "n·m": "newton * meter",
    "nm": "newton * meter",
    "kn.m": "kilonewton * meter",
    "kn·m": "kilonewton * meter",
    "knm": "kilonewton * meter",
    "kn-m": "kilonewton * meter",
    "ft.lbf": "foot * pound_force",
    "ft-lbf": "foot * pound_force",
    "ft·lbf": "foot * pound_force",
    "ftlbf": "foot * pound_force",
    "lbf.ft": "foot * pound_force",
    "lbf-ft": "foot * pound_force",
    "kft.lbf": "1000 * foot * pound_force",
    "kft-lbf": "1000 * foot * pound_force",
    "kft·lbf": "1000 * foot * pound_force",
    "klbf.ft": "1000 * foot * pound_force",
    "klbf-ft": "1000 * foot * pound_force",
    "ft.lb": "foot * pound_force",  # LAS torque "FT.LB"
    "ft-lb": "foot * pound_force",
    "lb.ft": "foot * pound_force",
    "lb-ft": "foot * pound_force",
    "kft.lb": "1000 * foot * pound_force",
    "kft-lb": "1000 * foot * pound_force",
    # speed
    "m/h": "meter / hour",
    "m/hr": "meter / hour",
    "ft/h": "foot / hour",
    "ft/hr": "foot / hour",
    "m/min": "meter / minute",
    "ft/min": "foot / minute",
    "m/s": "meter / second",
    "ft/s": "foot / second",
    # rotary speed / frequency
    "rpm": "revolution / minute",
    "c/s": "revolution / second",
    "c/min": "revolution / minute",
    "rev/min": "revolution / minute",
    "rev/s": "revolution / second",
    "rps": "revolution / second",
    "1/min": "1 / minute",
    "1/s": "1 / second",
    "spm": "1 / minute",
    "hz": "hertz",
    "rad/s": "radian / second",
    # pressure
    "pa": "pascal",
    "kpa": "kilopascal",
    "mpa": "megapascal",
    "bar": "bar",
    "psi": "psi",
    "psig": "psi",
    "kpsi": "1000 * psi",
    # flow
    "m3/s": "meter ** 3 / second",
    "m3/min": "meter ** 3 / minute",
    "m3/h": "meter ** 3 / hour",
    "l/min": "liter / minute",
    "lpm": "liter / minute",
    "l/s": "liter / second",
    "gpm": "gallon / minute",
    "galus/min": "gallon / minute",
    "usgal/min": "gallon / minute",
    "usgpm": "gallon / minute",
    "bbl/min": "oil_barrel / minute",
    # angle
    "deg": "degree",
    "dega": "degree",
    "degree": "degree",
    "degrees": "degree",
    "rad": "radian",
    # time
    "s": "second",
    "sec": "second",
    "ms": "millisecond",
    "min": "minute",
    "h": "hour",
    "hr": "hour",
    "d": "day",
    "day": "day",
}

_ROTARY_CHANNELS = frozenset({"rpm"})

#: Unit names inside longer expressions that pint would misread (matched case-insensitively, whole names).
TOKEN_ALIASES: dict[str, str] = {
    "usft": "survey_foot",
    "ftus": "survey_foot",
    "usgal": "gallon",
    "galus": "gallon",
    "klb": "kip",
    "klbf": "kip",
}

#: Limits of the unit grammar (an untrusted file must not hand pint an expression that never returns).
MAX_UNIT_CHARS = 64
MAX_UNIT_TOKENS = 40
MAX_EXPONENT = 12
_TOKEN = re.compile(
    r"\s*(?:(?P<num>\d+(?:\.\d*)?(?:[eE][+-]?\d{1,2})?)|(?P<name>[A-Za-z_°µμΩ%][A-Za-z_0-9°µμΩ]*)"
    r"|(?P<pow>(?:\*\*|\^)\s*[+-]?)|(?P<op>[*/()]))"
)


def check_grammar(expr: str, text: str) -> None:
    """Accept only products and quotients of unit names and plain numbers, with small integer exponents.

    ``name (** | ^) [+-]int`` with |int| <= :data:`MAX_EXPONENT`, at most one exponent per factor (no towers such as
    ``ft**9**9**9`` or ``10^10^9``), numbers of at most 12 significant characters, parentheses nested 3 deep.

    Raises:
        ValueError: naming the unit string and what is not allowed.
    """
    bad = f"unit {text!r} is not a unit expression this reader accepts"
    if len(expr) > MAX_UNIT_CHARS:
        raise ValueError(f"{bad}: longer than {MAX_UNIT_CHARS} characters")
    pos, tokens, depth = 0, [], 0
    while pos < len(expr):
        m = _TOKEN.match(expr, pos)
        if m is None or m.end() == pos:
            if expr[pos:].strip() == "":
                break
            raise ValueError(f"{bad}: unexpected {expr[pos : pos + 8]!r}")
        pos = m.end()
        kind = m.lastgroup or ""
        tokens.append((kind, m.group(kind)))
        if len(tokens) > MAX_UNIT_TOKENS:
            raise ValueError(f"{bad}: more than {MAX_UNIT_TOKENS} tokens")
    for i, (kind, val) in enumerate(tokens):
        if kind == "op" and val == "(":
            depth += 1
            if depth > 3:
                raise ValueError(f"{bad}: parentheses nested deeper than 3")
        elif kind == "op" and val == ")":
            depth -= 1
        elif kind == "num" and len(val) > 12:
            raise ValueError(f"{bad}: number {val!r} too long")
        elif kind == "pow":
            nxt = tokens[i + 1] if i + 1 < len(tokens) else ("", "")
            if nxt[0] != "num" or not nxt[1].isdigit() or int(nxt[1]) > MAX_EXPONENT:
                raise ValueError(f"{bad}: an exponent must be an integer 0..{MAX_EXPONENT}")
            after = tokens[i + 2] if i + 2 < len(tokens) else ("", "")
            if after[0] == "pow":
                raise ValueError(f"{bad}: chained exponents (a tower such as x**a**b)")


@functools.lru_cache(maxsize=1)
def unit_registry() -> Any:
    """The one pint ``UnitRegistry`` of this package (built on first call; pint imported lazily).

    Raises:
        ImportError: pint is missing, with the install hint.
    """
    try:
        import pint
    except ImportError as exc:  # pragma: no cover - exercised only without pint
        raise ImportError(
            "drill_env.io needs pint for unit conversion: pip install drill_env[logs]  (or: pip install pint)"
        ) from exc
    return pint.UnitRegistry()


def _normalise(text: str) -> str:
    """Rewrite a unit string into pint syntax: ``kN.m`` → ``kN*m``, ``m3/s`` → ``m**3/s``, ``h`` → ``hour``."""
    s = text.strip().replace("·", "*").replace("²", "**2").replace("³", "**3")
    s = re.sub(r"(?<=[A-Za-z])[.\-](?=[A-Za-z])", "*", s)  # product written with '.' or '-'
    s = re.sub(r"(?<=[A-Za-z])(\d+)", r"**\1", s)  # m3 → m**3 (a digit right after a name is an exponent)
    s = re.sub(r"\b(h|hr|hrs)\b", "hour", s)  # pint reads a bare 'h' as Planck's constant in older versions
    return re.sub(r"[A-Za-z_]+", lambda m: TOKEN_ALIASES.get(m.group(0).lower(), m.group(0)), s)


@functools.lru_cache(maxsize=512)
def _parse_cached(text: str) -> Any:
    ureg = unit_registry()
    if text in UNIT_ALIASES:
        expr = UNIT_ALIASES[text]
    elif text.strip().lower() in UNIT_ALIASES:
        expr = UNIT_ALIASES[text.strip().lower()]
    else:
        expr = _normalise(text)
        check_grammar(expr, text)  # before pint: untrusted text must not be able to hang it
    if expr == "dimensionless":
        return ureg.Quantity(1.0, "")
    try:
        q = ureg.parse_expression(expr)
    except (
        Exception
    ) as exc:  # pint raises several error types (UndefinedUnitError, DefinitionSyntaxError, ...)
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
