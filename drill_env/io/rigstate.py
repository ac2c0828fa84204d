"""Rig state per sample and on-bottom segments of drilling logs.

Two sources of rig state:

* **Activity codes** in the file, decoded at read time into :class:`RigState` (the ``rig_state`` channel;
  tables in :mod:`drill_env.io.rigcodes`);
* **Rules** on depth, hook load, WOB, rotation and pumping when the log has no codes
  (:func:`~drill_env.io.rigrules.classify_by_rules`, thresholds in :class:`RigStateRules`).

:func:`on_bottom_mask` is True where the state is DRILLING (the bit on bottom making hole);
:func:`on_bottom_segments` returns its contiguous runs, split at time gaps of the log.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from drill_env.io.log import DrillingLog
from drill_env.io.rigcodes import (
    RIG_CODE_TABLES,
    RigState,
    decode_rig_codes,
    decode_volve_activity,
    decode_wits_activity,
    valid_code_mask,
    volve_flags,
)
from drill_env.io.rigrules import (
    RigStateRules,
    classify_by_rules,
    estimate_block_weight_n,
    rule_masks,
    slips_threshold,
)
from drill_env.params._validate import non_negative

__all__ = [
    "RIG_CODE_TABLES",
    "RigState",
    "RigStateRules",
    "Segment",
    "classify_by_rules",
    "decode_rig_codes",
    "decode_volve_activity",
    "decode_wits_activity",
    "estimate_block_weight_n",
    "mask_segments",
    "on_bottom_mask",
    "on_bottom_segments",
    "rig_state",
    "rule_masks",
    "slips_threshold",
    "valid_code_mask",
    "volve_flags",
]


def rig_state(log: DrillingLog, *, source: str = "auto", rules: RigStateRules | None = None) -> np.ndarray:
    """Rig state per sample as ``int8`` :class:`RigState` values.

    Args:
        log: the log.
        source: ``"codes"`` (the decoded ``rig_state`` channel; NaN → UNKNOWN), ``"rules"``
            (:func:`classify_by_rules`) or ``"auto"`` (codes when the log has any valid code, else rules).
        rules: thresholds for the rules.

    Raises:
        ValueError: unknown ``source``, or ``"codes"`` on a log without a ``rig_state`` channel.
    """
    if source not in ("auto", "codes", "rules"):
        raise ValueError(f"rig_state source must be 'auto', 'codes' or 'rules', got {source!r}")
    codes = log.channels.get("rig_state")
    has_codes = codes is not None and bool(np.any(np.isfinite(codes)))
    if source == "codes" and codes is None:
        raise ValueError(f"{log.source or 'log'} has no rig_state channel; use source='rules'")
    if source == "codes" or (source == "auto" and has_codes):
        assert codes is not None
        return np.where(np.isfinite(codes), codes, float(RigState.UNKNOWN)).astype(np.int8)
    return classify_by_rules(log, rules)


def on_bottom_mask(
    log: DrillingLog,
    *,
    source: str = "auto",
    rules: RigStateRules | None = None,
    include_reaming: bool = False,
) -> np.ndarray:
    """Boolean mask of samples with the bit on bottom drilling (RigState.DRILLING; optionally REAMING too)."""
    s = rig_state(log, source=source, rules=rules)
    m = s == RigState.DRILLING
    if include_reaming:
        m |= s == RigState.REAMING
    return m


@dataclass(frozen=True)
class Segment:
    """A contiguous run of samples ``start_index:stop_index`` (stop exclusive).

    Attributes:
        start_index: first sample.
        stop_index: one past the last sample.
        start_s: time of the first sample. # [s]
        end_s: time of the last sample. # [s]
    """

    start_index: int
    stop_index: int
    start_s: float  # [s]
    end_s: float  # [s]

    @property
    def n_samples(self) -> int:
        """Samples in the segment."""
        return self.stop_index - self.start_index

    @property
    def duration_s(self) -> float:
        """Time from first to last sample. # [s]"""
        return self.end_s - self.start_s


def mask_segments(
    time_s: np.ndarray,
    mask: np.ndarray,
    *,
    breaks: np.ndarray | None = None,
    min_samples: int = 1,
    min_duration_s: float = 0.0,
) -> list[Segment]:
    """Contiguous True runs of ``mask`` as :class:`Segment` s.

    Args:
        time_s: sample times. # [s]
        mask: boolean per sample.
        breaks: indices ``i`` after which a run must be split (e.g. the sample before a time gap).
        min_samples: drop runs with fewer samples.
        min_duration_s: drop runs shorter than this. # [s]
    """
    m = np.asarray(mask, dtype=bool)
    t = np.asarray(time_s, dtype=np.float64)
    if m.shape != t.shape:
        raise ValueError(f"mask has shape {m.shape}, time_s has {t.shape}")
    if min_samples < 1:
        raise ValueError(f"min_samples must be >= 1, got {min_samples}")
    non_negative("mask_segments", "min_duration_s", min_duration_s, "s")
    padded = np.concatenate([[False], m, [False]])
    d = np.diff(padded.astype(np.int8))
    starts, stops = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    cuts = np.unique(np.asarray(breaks, dtype=np.int64)) if breaks is not None else np.empty(0, np.int64)
    out: list[Segment] = []
    for a, b in zip(starts, stops):
        inner = cuts[(cuts >= a) & (cuts < b - 1)]
        edges = [a, *(inner + 1).tolist(), b]
        for s0, s1 in itertools.pairwise(edges):
            seg = Segment(int(s0), int(s1), float(t[s0]), float(t[s1 - 1]))
            if seg.n_samples >= min_samples and seg.duration_s >= min_duration_s:
                out.append(seg)
    return out


def on_bottom_segments(
    log: DrillingLog,
    *,
    source: str = "auto",
    rules: RigStateRules | None = None,
    include_reaming: bool = False,
    split_at_gaps: bool = True,
    min_samples: int = 2,
    min_duration_s: float = 0.0,
) -> list[Segment]:
    """Contiguous on-bottom (drilling) segments of a log, split at the time gaps of its quality report.

    Args:
        log: the log.
        source, rules, include_reaming: as in :func:`on_bottom_mask`.
        split_at_gaps: cut segments at ``log.quality.gaps``.
        min_samples: drop shorter segments.
        min_duration_s: drop segments shorter than this. # [s]
    """
    mask = on_bottom_mask(log, source=source, rules=rules, include_reaming=include_reaming)
    breaks = np.array([g.index for g in log.quality.gaps], dtype=np.int64) if split_at_gaps else None
    return mask_segments(
        log.time_s, mask, breaks=breaks, min_samples=min_samples, min_duration_s=min_duration_s
    )
