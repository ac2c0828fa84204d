"""Honest failure: why a replay found no on-bottom segment, or why its estimate is NaN everywhere.

A replay that finds nothing must say so (issue 13): :func:`explain_empty` names the channels the log lacks and the
rule that failed, the pipeline writes that text into ``summary.json`` ``notes`` and raises
:class:`EmptyReplayError` (the CLI prints it on stderr and exits with status 2) unless ``allow_empty``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from drill_env.io import DrillingLog, RigState, RigStateRules
from drill_env.io.fallbacks import usable
from drill_env.io.rigrules import depth_window_for, rule_masks
from drill_env.io.rigstate import Segment

__all__ = ["RULE_CHANNELS", "EmptyReplayError", "explain_empty", "missing_channels"]

#: Channels the on-bottom detection can use, in the order of the rules.
RULE_CHANNELS = (
    "rig_state", "hole_depth", "bit_depth", "block_position", "hookload", "wob", "rpm", "flow_in", "spp",
)  # fmt: skip


class EmptyReplayError(ValueError):
    """The replay found no on-bottom segment, or its ROP estimate is NaN on every sample.

    Attributes:
        summary: the ``summary.json`` content written before raising.
    """

    def __init__(self, message: str, summary: dict | None = None) -> None:
        super().__init__(message)
        self.summary = summary or {}


def missing_channels(log: DrillingLog) -> list[str]:
    """Channels of :data:`RULE_CHANNELS` the log lacks or has without a single finite value."""
    return [c for c in RULE_CHANNELS if not usable(log, c)]


def _count(mask: np.ndarray) -> int:
    return int(np.count_nonzero(mask))


def _codes_reason(log: DrillingLog, states: np.ndarray) -> str:
    u, c = np.unique(states, return_counts=True)
    seen = ", ".join(f"{RigState(int(k)).name} {int(n)}" for k, n in zip(u, c))
    return (
        f"rule failed: activity codes ({log.rig_codes or 'rigstate'} table) — no sample is DRILLING "
        f"(decoded states: {seen})"
    )


def _geometry_facts(rlog: DrillingLog, rules: RigStateRules) -> list[str]:
    out = []
    if usable(rlog, "hole_depth") and usable(rlog, "bit_depth"):
        with np.errstate(invalid="ignore"):
            gap = np.asarray(rlog["hole_depth"]) - np.asarray(rlog["bit_depth"])
        fin = gap[np.isfinite(gap)]
        if fin.size:
            out.append(
                f"the bit comes no closer than {float(np.min(np.abs(fin))):.2f} m to hole depth "
                f"(on-bottom tolerance {rules.on_bottom_tol_m:g} m)"
            )
        hd = np.asarray(rlog["hole_depth"])
        hf = hd[np.isfinite(hd)]
        out.append(f"hole depth grows by {float(hf.max() - hf[0]):.2f} m over the log")
    return out


def _rules_reason(rlog: DrillingLog, rules: RigStateRules) -> str:
    m = rule_masks(rlog, rules)
    n = rlog.n_samples
    parts = []
    if m["geom_known"].any():
        parts.append(
            f"rule 1 (bit within {rules.on_bottom_tol_m:g} m of hole depth {_count(m['on_bottom_geom'])}/{n}, "
            f"hole depth growing >= {rules.min_depth_increase_m:g} m per {depth_window_for(rlog, rules):g} s "
            f"{_count(m['making_hole'])}/{n}, both and out of slips "
            f"{_count(m['on_bottom_geom'] & m['making_hole'] & ~m['in_slips'])})"
        )
    else:
        parts.append("rule 1 (bit on bottom and hole growing) needs hole_depth and bit_depth")
    parts.append(f"in slips {_count(m['in_slips'])}/{n}")
    if usable(rlog, "wob"):
        parts.append(
            f"rule 3 (WOB > {rules.wob_threshold_n:g} N and rotating): {_count(m['wob_drilling'])} samples "
            f"(rotating {_count(m['rotating'])})"
        )
    else:
        parts.append("rule 3 (WOB and rotation) needs wob")
    parts.append(f"rule 3b (slow descent while pumping): {_count(m['creep_drilling'])} samples")
    return "rules failed: " + "; ".join(parts)


def explain_empty(
    log: DrillingLog,
    rlog: DrillingLog,
    states: np.ndarray,
    used_source: str,
    segments: Sequence[Segment],
    rop_on_bottom: np.ndarray,
    rules: RigStateRules,
    min_segment_samples: int,
    min_segment_s: float,
) -> str | None:
    """Why the replay is empty, or None when it is not.

    Args:
        log: the log as read; ``rlog`` the copy the rules ran on (with the derived channels).
        states: rig state per sample; ``used_source`` ``"codes"`` or ``"rules"``.
        segments: the on-bottom segments found; ``rop_on_bottom`` the estimate on their samples.
        rules, min_segment_samples, min_segment_s: the settings (for the message).
    """
    missing = missing_channels(log)
    miss = f"channels missing or without values: {', '.join(missing) if missing else 'none'}"
    name = log.source or "log"
    if not segments:
        n_drill = _count(states == RigState.DRILLING)
        if n_drill:
            why = (
                f"{n_drill} samples are DRILLING but no run has >= {min_segment_samples} samples and "
                f">= {min_segment_s:g} s (min_segment_samples, min_segment_s)"
            )
        elif used_source == "codes":
            why = _codes_reason(log, states)
        else:
            why = _rules_reason(rlog, rules)
        facts = _geometry_facts(rlog, rules)
        return f"{name}: no on-bottom segment found; {miss}; {why}" + (
            f"; {'; '.join(facts)}" if facts else ""
        )
    if not np.any(np.isfinite(rop_on_bottom)):
        return (
            f"{name}: the ROP estimate is NaN on all {rop_on_bottom.size} on-bottom samples of {len(segments)} "
            f"segments: the measured depth has no finite value there; {miss}"
        )
    return None
