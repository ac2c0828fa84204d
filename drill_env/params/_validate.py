"""Validation helpers shared by the frozen parameter dataclasses, the sensing specs and the observers.

Every check raises ``ValueError`` naming ``owner.name`` and the allowed range, so that an unphysical
configuration fails at construction, never later inside a compiled loop. The one implementation of these checks
in the package (:mod:`drill_env.estimation.observers.base` re-exports :func:`check_real` and :func:`check_int`).
"""

from __future__ import annotations

import math
import numbers
from typing import Any, cast


def _range_text(lo: float, hi: float, lo_open: bool, hi_open: bool, unit: str) -> str:
    """``[lo, hi)`` style interval text with the unit, for the messages."""
    left = "(" if lo_open else "["
    right = ")" if hi_open else "]"
    return f"{left}{lo:g}, {hi:g}{right}" + (f" {unit}" if unit else "")


def check_range(
    owner: str,
    name: str,
    value: float,
    lo: float = -math.inf,
    hi: float = math.inf,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    unit: str = "",
    strict: bool = False,
) -> float:
    """Raise ``ValueError`` unless ``value`` is finite and inside the stated interval; returns it as a float.

    ``value`` may be anything ``float()`` accepts (``strict``: only a real number, not a bool, string or
    array); ``+inf`` passes only when ``hi`` is ``inf`` and closed.

    Args:
        owner: class name, for the message.
        name: field name, for the message.
        value: value to check.
        lo, hi: interval bounds.
        lo_open, hi_open: exclude the bound itself.
        unit: unit shown in the message, e.g. ``"N/m"``.
        strict: reject values that are not real numbers even if ``float()`` would convert them.
    """
    rng = _range_text(lo, hi, lo_open, hi_open, unit)
    if strict and (isinstance(value, bool) or not isinstance(value, numbers.Real)):
        raise ValueError(f"{owner}.{name} must be a real number in {rng}, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{owner}.{name} must be a real number, got {value!r}") from None
    if not math.isfinite(v) and not (math.isinf(hi) and v == hi and not hi_open):
        raise ValueError(f"{owner}.{name} must be finite and in {rng}, got {value!r}")
    bad = (v < lo) or (v > hi) or (lo_open and v == lo) or (hi_open and v == hi)
    if bad:
        raise ValueError(f"{owner}.{name} must be in {rng}, got {value!r}")
    return v


def check_real(
    owner: str, name: str, value: object, lo: float = -math.inf, hi: float = math.inf, **kw: Any
) -> float:
    """:func:`check_range` with ``strict=True``, for a keyword argument that must be a real number (not a bool,
    string or array); ``kw``: ``lo_open``, ``hi_open``, ``unit``. Returns the value as a float."""
    return check_range(owner, name, cast(float, value), lo, hi, strict=True, **kw)


def check_int(owner: str, name: str, value: object, lo: int, hi: int | None = None) -> int:
    """``value`` as an int in [lo, hi] (no upper bound when ``hi`` is None), or ``ValueError`` naming
    ``owner.name`` and the range."""
    rng = f"[{lo}, {hi}]" if hi is not None else f">= {lo}"
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{owner}.{name} must be an integer {rng}, got {value!r}")
    v = int(value)
    if v < lo or (hi is not None and v > hi):
        raise ValueError(f"{owner}.{name} must be an integer {rng}, got {value!r}")
    return v


def positive(owner: str, name: str, value: float, unit: str = "") -> None:
    """``value > 0`` and finite."""
    check_range(owner, name, value, 0.0, math.inf, lo_open=True, hi_open=True, unit=unit)


def non_negative(owner: str, name: str, value: float, unit: str = "") -> None:
    """``value >= 0`` and finite."""
    check_range(owner, name, value, 0.0, math.inf, hi_open=True, unit=unit)
