"""How unit strings found in drilling files are read before pint sees them.

* :data:`UNIT_ALIASES`: whole strings (exact, then case-folded) → pint expressions (``"KLBF"``, ``"F"`` for feet in
  LAS, ``"usft"`` for the US survey foot, ``"FT.LB"``, ...);
* :func:`normalise`: ``.``/``-``/``·`` between names become ``*``, ``m3`` becomes ``m**3``, a bare ``h`` is an hour,
  and names inside longer expressions are mapped with :data:`TOKEN_ALIASES`;
* :func:`check_grammar`: an allow-list grammar (products and quotients of names and plain numbers with small
  integer exponents), so that an untrusted file cannot hand pint an expression that never returns.
"""

from __future__ import annotations

import re

__all__ = [
    "MAX_EXPONENT",
    "MAX_UNIT_CHARS",
    "MAX_UNIT_TOKENS",
    "TOKEN_ALIASES",
    "UNIT_ALIASES",
    "check_grammar",
    "normalise",
]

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
    "gapi": "dimensionless",  # API gamma-ray units: a relative count scale, kept as the number
    "api": "dimensionless",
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
    shown = text if len(text) <= 40 else text[:37] + "..."
    bad = f"unit {shown!r} is not a unit expression this reader accepts"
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


def normalise(text: str) -> str:
    """Rewrite a unit string into pint syntax: ``kN.m`` → ``kN*m``, ``m3/s`` → ``m**3/s``, ``h`` → ``hour``."""
    s = text.strip().replace("·", "*").replace("²", "**2").replace("³", "**3")
    s = re.sub(r"(?<=[A-Za-z])[.\-](?=[A-Za-z])", "*", s)  # product written with '.' or '-'
    s = re.sub(r"(?<=[A-Za-z])(\d+)", r"**\1", s)  # m3 → m**3 (a digit right after a name is an exponent)
    s = re.sub(r"\b(h|hr|hrs)\b", "hour", s)  # pint reads a bare 'h' as Planck's constant in older versions
    return re.sub(r"[A-Za-z_]+", lambda m: TOKEN_ALIASES.get(m.group(0).lower(), m.group(0)), s)
