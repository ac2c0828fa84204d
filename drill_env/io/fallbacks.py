"""Partial channel sets: derive what the rig-state rules need from what the log has, and say so.

Real rig exports rarely carry every channel. Before the rules of :mod:`drill_env.io.rigrules` run, the missing
inputs are derived in this order of preference (each one used is returned as a note for ``summary.json``):

1. rig-state codes, when the log has them (the rules are then not needed at all: nothing here runs);
2. hole depth vs bit depth, when the log has both;
3. **bit depth from block position** when bit depth is absent: −Δblock while out of the slips
   (:func:`drill_env.io.measurements.measured_depth`), relative to the first sample; needs hook load to tell
   the slips apart;
4. **hole depth as the running maximum of bit depth** when hole depth is absent: the bit is on bottom when it
   is within ``on_bottom_tol_m`` of the deepest point it has reached, and the hole grows when that maximum does;
5. **WOB from hook load** when WOB is absent: W = HL_ref − HL with HL_ref the last hook load seen off bottom
   (bit more than ``on_bottom_tol_m`` above hole depth) and out of the slips;
6. pumping from flow in, else from stand-pipe pressure.

Nothing in the log is changed: the derived channels live in a copy used for the classification only.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from drill_env.io.log import DrillingLog
from drill_env.io.rigrules import RigStateRules, _forward_fill, slips_threshold

__all__ = ["complete_for_rules", "usable"]


def usable(log: DrillingLog, name: str) -> bool:
    """The log has channel ``name`` with at least one finite value."""
    v = log.get(name)
    return v is not None and bool(np.any(np.isfinite(v)))


def _with(log: DrillingLog, name: str, values: np.ndarray, unit: str) -> DrillingLog:
    """``log`` with channel ``name`` set to ``values`` in ``unit`` (everything else, index and hole sizes included,
    as it is)."""
    return dataclasses.replace(log, channels={**log.channels, name: values}, units={**log.units, name: unit})


def _instead(log: DrillingLog, name: str) -> str:
    """Why the log's own channel is not used: absent, or present with no valid value (and the reader's reason)."""
    from drill_env.io.measurements import _why_unusable

    if log.get(name) is None:
        return f"the log has no {name}"
    return f"the log's {_why_unusable(log, name)}"


def complete_for_rules(log: DrillingLog, rules: RigStateRules | None = None) -> tuple[DrillingLog, list[str]]:
    """A copy of ``log`` with the rule inputs it lacks derived (module docstring) and one note per fallback, naming
    why the log's own channel was not used (absent, or every value null, unparseable or out of range)."""
    from drill_env.io.measurements import measured_depth  # measurements imports the rig-state rules

    r = rules or RigStateRules()
    notes: list[str] = []
    out = log
    if not usable(out, "bit_depth") and usable(out, "block_position") and usable(out, "hookload"):
        md, _, _, _ = measured_depth(out, np.zeros(out.n_samples, np.int8), r)
        thr, how = slips_threshold(out, r)
        out = _with(out, "bit_depth", md, "m")
        notes.append(
            "fallback: bit depth rebuilt from block position (−Δblock out of slips, hook load < "
            f"{thr:.0f} N: {how}), relative to the first sample, for the rig-state rules ({_instead(log, 'bit_depth')})"
        )
    if not usable(out, "hole_depth") and usable(out, "bit_depth"):
        bd = _forward_fill(np.asarray(out["bit_depth"], dtype=np.float64))
        hd = np.fmax.accumulate(np.where(np.isfinite(bd), bd, -np.inf))
        hd = np.where(np.isfinite(hd), hd, np.nan)
        out = _with(out, "hole_depth", hd, "m")
        notes.append(
            "fallback: hole depth derived as the running maximum of bit depth (on bottom within "
            f"{r.on_bottom_tol_m:g} m of it; {_instead(log, 'hole_depth')})"
        )
    if (
        not usable(out, "wob")
        and usable(out, "hookload")
        and usable(out, "hole_depth")
        and usable(out, "bit_depth")
    ):
        hk = np.asarray(out["hookload"], dtype=np.float64)
        hd = _forward_fill(np.asarray(out["hole_depth"], dtype=np.float64))
        bd = _forward_fill(np.asarray(out["bit_depth"], dtype=np.float64))
        thr, _ = slips_threshold(out, r)
        with np.errstate(invalid="ignore"):
            off = (hd - bd > r.on_bottom_tol_m) & np.isfinite(hk) & ~(hk < thr)
        ref = _forward_fill(np.where(off, hk, np.nan))
        if np.any(np.isfinite(ref)):
            out = _with(out, "wob", ref - hk, "N")
            notes.append(
                "fallback: WOB derived from hook load: the last off-bottom hook load (bit more than "
                f"{r.on_bottom_tol_m:g} m above hole depth, out of slips) minus hook load ({_instead(log, 'wob')})"
            )
    if not usable(out, "flow_in") and usable(out, "spp"):
        notes.append(f"fallback: pumping from stand-pipe pressure ({_instead(log, 'flow_in')})")
    return out, notes
