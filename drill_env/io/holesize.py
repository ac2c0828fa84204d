"""Hole size by depth: the bit a log was drilled with, where it changed.

A well is drilled in sections, each with its own bit (Volve 15/9-F-9 A: 12¼ in from its sidetrack window to 883 m
MD, then 8½ in to TD). A calibration that maps the log's WOB and torque onto the model's bit needs the log's bit at
each sample. :func:`parse_hole_sizes` reads the forms a user gives it:

* a number, ``8.5`` or ``"8.5"``: one bit over the whole log; # [in]
* a list of sizes with the depth each starts at, ``"12.25,8.5@883"``: 12¼ in from the start, 8½ in from 883 m MD
  (the first size may carry no depth: it applies from the start; every later one needs ``@depth``, the depths
  increasing);
* a sequence of numbers and ``(diameter_in, from_m)`` pairs, the same thing in Python or TOML
  (``[12.25, [8.5, 883.0]]``).

A log can also carry the size as a channel (``hole_diameter``, e.g. USROP's ``Diameter mm``);
:func:`diameter_at` then takes it per sample.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["IN_M", "HoleSizes", "diameter_at", "parse_hole_sizes"]

IN_M = 0.0254  # [m] per inch
_DIAM_RANGE_IN = (2.0, 40.0)
_DEPTH_RANGE_M = (0.0, 20000.0)
_MAX_SECTIONS = 100


@dataclass(frozen=True)
class HoleSizes:
    """Bit diameters by measured depth.

    Attributes:
        sections: ``(from_m, diameter_in)`` in increasing depth; the first starts at ``-inf`` (the start of the log)
            unless given a depth, in which case samples above it take the first size too. # [m], [in]
    """

    sections: tuple[tuple[float, float], ...]

    def diameter_in_at(self, depth_m: Any) -> np.ndarray:
        """The bit diameter at each depth (the section whose start is the deepest one above it). # [in]"""
        d = np.asarray(depth_m, dtype=np.float64)
        starts = np.array([s[0] for s in self.sections])
        diam = np.array([s[1] for s in self.sections])
        k = np.searchsorted(starts, d, side="right") - 1
        out = diam[np.clip(k, 0, diam.size - 1)]
        return np.where(np.isfinite(d), out, diam[0] if diam.size == 1 else np.nan)

    def describe(self) -> str:
        """``12.25 in from the start, 8.5 in from 883 m``."""
        parts = []
        for i, (z, dia) in enumerate(self.sections):
            where = "from the start" if i == 0 and not math.isfinite(z) else f"from {z:g} m"
            parts.append(f"{dia:g} in {where}")
        return ", ".join(parts)

    def spec(self) -> str:
        """The compact form ``12.25,8.5@883`` (what :func:`parse_hole_sizes` reads back)."""
        return ",".join(f"{d:g}" if not math.isfinite(z) else f"{d:g}@{z:g}" for z, d in self.sections)


def _num(x: Any, what: str, where: str) -> float:
    if isinstance(x, bool):
        raise ValueError(f"{where}: {what} must be a number, got {x!r}")
    try:
        v = float(x)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{where}: {what} must be a number, got {x!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{where}: {what} must be finite, got {x!r}")
    return v


def parse_hole_sizes(spec: Any, where: str = "log_bit_diameter_in") -> HoleSizes:
    """Bit diameters by depth from a number, a ``"12.25,8.5@883"`` string or a sequence (module docstring).

    Raises:
        ValueError: naming ``where``, the bad part and the allowed range (diameters in [2, 40] in, depths in
            [0, 20000] m and increasing, at most 100 sections).
    """
    items: list[tuple[float, float]] = []  # (from_m, diameter_in)
    if isinstance(spec, str):
        text = spec.strip()
        if not text:
            raise ValueError(
                f'{where}: empty; give a diameter in inches (8.5) or sizes by depth ("12.25,8.5@883")'
            )
        parts = text.split(",")
        if len(parts) > _MAX_SECTIONS:
            raise ValueError(f"{where}: {len(parts)} sections; at most {_MAX_SECTIONS}")
        for p in parts:
            dtext, _, ztext = p.strip().partition("@")
            if len(dtext) > 40 or len(ztext) > 40:
                raise ValueError(f"{where}: {p.strip()[:40]!r}... is not a diameter[@depth]")
            z0 = _num(ztext, "a depth", where) if ztext.strip() else -math.inf
            items.append((z0, _num(dtext, "a diameter", where)))
    elif isinstance(spec, Sequence):
        if len(spec) > _MAX_SECTIONS:
            raise ValueError(f"{where}: {len(spec)} sections; at most {_MAX_SECTIONS}")
        for x in spec:
            if isinstance(x, Sequence) and not isinstance(x, str):
                if len(x) != 2:
                    raise ValueError(f"{where}: a section is [diameter_in, from_m], got {x!r}")
                items.append((_num(x[1], "a depth", where), _num(x[0], "a diameter", where)))
            else:
                items.append((-math.inf, _num(x, "a diameter", where)))
    else:
        items.append((-math.inf, _num(spec, "a diameter", where)))
    if not items:
        raise ValueError(f"{where}: no size given")
    lo, hi = _DIAM_RANGE_IN
    zlo, zhi = _DEPTH_RANGE_M
    for i, (z, d) in enumerate(items):
        if not lo <= d <= hi:
            raise ValueError(f"{where}: bit diameter {d:g} in outside [{lo:g}, {hi:g}] in (inches, not mm?)")
        if i > 0 and not math.isfinite(z):
            raise ValueError(f"{where}: every size after the first needs the depth it starts at (8.5@883)")
        if math.isfinite(z) and not zlo <= z <= zhi:
            raise ValueError(f"{where}: depth {z:g} m outside [{zlo:g}, {zhi:g}] m")
        if i > 0 and z <= items[i - 1][0]:
            raise ValueError(f"{where}: the depths must increase ({items[i - 1][0]:g} then {z:g} m)")
    return HoleSizes(tuple(items))


def diameter_at(
    depth_m: np.ndarray, sizes: HoleSizes | None, channel_m: np.ndarray | None
) -> tuple[np.ndarray, str]:
    """The log's bit diameter at each sample and where it came from: the sizes given, else the log's
    ``hole_diameter`` channel (NaN cells filled from the nearest valid sample above, else below). # [in]

    Returns ``(diameter_in, source)``; ``diameter_in`` is NaN everywhere when neither is given.
    """
    if sizes is not None:
        return sizes.diameter_in_at(depth_m), f"given: {sizes.describe()}"
    if channel_m is None or not np.any(np.isfinite(channel_m)):
        return np.full(np.shape(depth_m), np.nan), ""
    c = np.asarray(channel_m, dtype=np.float64) / IN_M
    ok = np.flatnonzero(np.isfinite(c))
    idx = np.maximum.accumulate(np.where(np.isfinite(c), np.arange(c.size), -1))
    filled = np.where(idx >= 0, c[np.maximum(idx, 0)], c[ok[0]])
    vals = np.unique(np.round(filled[np.isfinite(filled)], 3))
    shown = ", ".join(f"{v:g}" for v in vals[:6]) + (" ..." if vals.size > 6 else "")
    return filled, f"the log's hole_diameter channel ({shown} in)"
