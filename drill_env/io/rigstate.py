"""Rig-state classification and on-bottom filtering of drilling logs.

Two sources of rig state:

* **Activity codes** in the file, decoded at read time into :class:`RigState` (the ``rig_state`` channel):

  - WITS activity codes (``codes = "wits"``): 0 undefined, 2 drilling, 3 connection, 4 reaming,
    7 circulating (condition mud), 8 trip in, 9 trip out; any other non-negative integer below 100 → OTHER.
  - Volve / Baker Hughes ``RigActivityCode`` (``codes = "volve"``): the last digit is the base state
    (0 no monitor, 1 drilling, 2 reaming, 3 off bottom, 4 in slips, 5 connection, 6 tripping in, 7 tripping
    out, 8 trip in slips, 9 shut in), +10 means circulating and +100 rotating (``112`` rotating, circulating,
    reaming). In-slips, connection and trip-in-slips become IN_SLIPS; off bottom becomes CIRCULATING when the
    +10 flag is set, else OTHER; no monitor becomes UNKNOWN (CIRCULATING with +10); shut in → OTHER.
  - ``codes = "rigstate"``: the column already holds :class:`RigState` values.

* **Rules** on depth, hook load, WOB and rotation when the log has no codes (:func:`classify_by_rules`,
  thresholds in :class:`RigStateRules`): in order of precedence

  1. DRILLING: not in slips (rule 2), bit within ``on_bottom_tol_m`` of hole depth and hole depth grown by at
     least ``min_depth_increase_m`` across the centred window ``[t − w/2, t + w/2]``, w = ``depth_window_s``
     (an offline rule: a look-back window alone would keep calling the bit "drilling" for w after it stops);
  2. IN_SLIPS: hook load below block weight + margin (block weight given, or estimated as the
     ``block_weight_percentile`` of the hook load);
  3. DRILLING: WOB above ``wob_threshold_n`` with rotation above ``rotation_threshold_rad_per_s``, with the bit
     within the on-bottom tolerance when both depths are known;
  3b. DRILLING, when the log has neither both depths nor WOB (e.g. the SPE sample): not in slips, pumping, and
     the bit (−block position) descending between ``min_rop_m_per_s`` and ``trip_speed_m_per_s``;
  4. off bottom and the bit moving faster than ``trip_speed_m_per_s`` (bit depth, else −block position while
     not in slips): REAMING if rotating, else TRIP_IN / TRIP_OUT by direction;
  5. off bottom, bit still, pumps on (flow or stand-pipe pressure above threshold): CIRCULATING;
  6. otherwise OTHER, or UNKNOWN where none of the inputs is finite.

:func:`on_bottom_mask` is True where the state is DRILLING (the bit on bottom making hole);
:func:`on_bottom_segments` returns its contiguous runs, split at time gaps of the log.
"""

from __future__ import annotations

import enum
import itertools
from dataclasses import dataclass

import numpy as np

from drill_env.io.log import DrillingLog
from drill_env.params._validate import check_range, non_negative, positive
from drill_env.units import M_PER_H

RIG_CODE_TABLES: tuple[str, ...] = ("wits", "volve", "rigstate")


class RigState(enum.IntEnum):
    """Rig activity classes (stored as floats in the ``rig_state`` channel, NaN where unknown in the file)."""

    UNKNOWN = 0
    DRILLING = 1  # on bottom, making hole
    REAMING = 2  # rotating while moving off bottom (reaming / back-reaming)
    IN_SLIPS = 3  # connection, string in slips
    TRIP_IN = 4
    TRIP_OUT = 5
    CIRCULATING = 6  # off bottom, still, pumps on
    OTHER = 7


_WITS_TABLE = {
    0: RigState.UNKNOWN,
    2: RigState.DRILLING,
    3: RigState.IN_SLIPS,
    4: RigState.REAMING,
    7: RigState.CIRCULATING,
    8: RigState.TRIP_IN,
    9: RigState.TRIP_OUT,
}

_VOLVE_BASE = {
    0: RigState.UNKNOWN,
    1: RigState.DRILLING,
    2: RigState.REAMING,
    3: RigState.OTHER,
    4: RigState.IN_SLIPS,
    5: RigState.IN_SLIPS,
    6: RigState.TRIP_IN,
    7: RigState.TRIP_OUT,
    8: RigState.IN_SLIPS,
    9: RigState.OTHER,
}


def valid_code_mask(codes: np.ndarray, table: str) -> np.ndarray:
    """True where a finite code is a valid entry of ``table`` (non-negative integer of the right form)."""
    c = np.asarray(codes, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(c) & (c >= 0) & (c == np.round(c))
    ci = np.where(ok, c, 0).astype(np.int64)
    if table == "wits":
        return ok & (ci < 100)
    if table == "volve":
        return ok & (ci < 200) & (((ci // 10) % 10) <= 1)
    if table == "rigstate":
        return ok & (ci <= max(RigState))
    raise ValueError(f"rig-state code table must be one of {RIG_CODE_TABLES}, got {table!r}")


def decode_wits_activity(codes: np.ndarray) -> np.ndarray:
    """WITS activity codes → :class:`RigState` as float (NaN where the code is missing or invalid)."""
    c = np.asarray(codes, dtype=np.float64)
    ok = valid_code_mask(c, "wits")
    out = np.full(c.shape, np.nan)
    ci = np.where(ok, c, 0).astype(np.int64)
    out[ok] = float(RigState.OTHER)
    for code, state in _WITS_TABLE.items():
        out[ok & (ci == code)] = float(state)
    return out


def decode_volve_activity(codes: np.ndarray) -> np.ndarray:
    """Volve ``RigActivityCode`` (base digit, +10 circulating, +100 rotating) → :class:`RigState` as float."""
    c = np.asarray(codes, dtype=np.float64)
    ok = valid_code_mask(c, "volve")
    ci = np.where(ok, c, 0).astype(np.int64)
    base, circ = ci % 10, ((ci // 10) % 10) == 1
    out = np.full(c.shape, np.nan)
    for b, state in _VOLVE_BASE.items():
        out[ok & (base == b)] = float(state)
    out[ok & circ & ((base == 0) | (base == 3))] = float(RigState.CIRCULATING)
    return out


def volve_flags(codes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split Volve codes into (base digit, circulating flag, rotating flag); base is -1 where invalid."""
    c = np.asarray(codes, dtype=np.float64)
    ok = valid_code_mask(c, "volve")
    ci = np.where(ok, c, 0).astype(np.int64)
    base = np.where(ok, ci % 10, -1)
    return base, ok & (((ci // 10) % 10) == 1), ok & ((ci // 100) == 1)


def decode_rig_codes(codes: np.ndarray, table: str) -> np.ndarray:
    """Decode activity codes with the named table (``"wits"``, ``"volve"`` or ``"rigstate"``)."""
    if table == "wits":
        return decode_wits_activity(codes)
    if table == "volve":
        return decode_volve_activity(codes)
    if table == "rigstate":
        c = np.asarray(codes, dtype=np.float64)
        return np.where(valid_code_mask(c, "rigstate"), c, np.nan)
    raise ValueError(f"rig-state code table must be one of {RIG_CODE_TABLES}, got {table!r}")


@dataclass(frozen=True)
class RigStateRules:
    """Thresholds of the rule-based classifier (used when the log has no activity codes).

    Attributes:
        on_bottom_tol_m: bit within this distance of hole depth counts as on bottom. # [m]
        depth_window_s: hole depth must grow across this centred window to count as drilling. # [s]
        min_depth_increase_m: growth of hole depth over the window that counts as making hole. # [m]
        wob_threshold_n: WOB above this (with rotation) counts as drilling. # [N]
        rotation_threshold_rad_per_s: rotary speed above this counts as rotating (0.5 rad/s ≈ 4.8 rpm). # [rad/s]
        block_weight_n: travelling-block weight; None → the ``block_weight_percentile`` of the hook load. # [N]
        block_weight_percentile: percentile of hook load taken as block weight when not given. # [%]
        slips_margin_n: hook load below block weight + this counts as in slips. # [N]
        trip_speed_m_per_s: bit speed above this counts as moving (tripping or reaming). # [m/s]
        min_rop_m_per_s: slowest descent counted as drilling by the rule without depths or WOB. # [m/s]
        velocity_window_s: window of the centred difference giving the bit speed. # [s]
        flow_threshold_m3_per_s: flow in above this counts as pumping. # [m³/s]
        max_fill_s: a missing depth sample takes the last value up to this age, so that one null marker does
            not split a drilling segment. # [s]
        spp_threshold_pa: stand-pipe pressure above this counts as pumping when flow is absent. # [Pa]
    """

    on_bottom_tol_m: float = 0.5  # [m]
    depth_window_s: float = 120.0  # [s]
    min_depth_increase_m: float = 0.02  # [m]
    wob_threshold_n: float = 1.0e4  # [N]
    rotation_threshold_rad_per_s: float = 0.5  # [rad/s]
    block_weight_n: float | None = None  # [N]
    block_weight_percentile: float = 5.0  # [%]
    slips_margin_n: float = 2.0e4  # [N]
    trip_speed_m_per_s: float = 0.05  # [m/s]
    min_rop_m_per_s: float = 1.0 / M_PER_H  # [m/s] 1 m/h
    velocity_window_s: float = 30.0  # [s]
    flow_threshold_m3_per_s: float = 2.0e-3  # [m³/s]
    spp_threshold_pa: float = 1.0e6  # [Pa]
    max_fill_s: float = 60.0  # [s]

    def __post_init__(self) -> None:
        o = type(self).__name__
        non_negative(o, "on_bottom_tol_m", self.on_bottom_tol_m, "m")
        positive(o, "depth_window_s", self.depth_window_s, "s")
        non_negative(o, "min_depth_increase_m", self.min_depth_increase_m, "m")
        non_negative(o, "wob_threshold_n", self.wob_threshold_n, "N")
        non_negative(o, "rotation_threshold_rad_per_s", self.rotation_threshold_rad_per_s, "rad/s")
        if self.block_weight_n is not None:
            positive(o, "block_weight_n", self.block_weight_n, "N")
        check_range(o, "block_weight_percentile", self.block_weight_percentile, 0.0, 100.0, unit="%")
        non_negative(o, "slips_margin_n", self.slips_margin_n, "N")
        positive(o, "trip_speed_m_per_s", self.trip_speed_m_per_s, "m/s")
        check_range(
            o, "min_rop_m_per_s", self.min_rop_m_per_s, 0.0, self.trip_speed_m_per_s, hi_open=True, unit="m/s"
        )
        positive(o, "velocity_window_s", self.velocity_window_s, "s")
        non_negative(o, "flow_threshold_m3_per_s", self.flow_threshold_m3_per_s, "m³/s")
        non_negative(o, "spp_threshold_pa", self.spp_threshold_pa, "Pa")
        non_negative(o, "max_fill_s", self.max_fill_s, "s")


def _nan_channel(log: DrillingLog, name: str) -> np.ndarray:
    v = log.channels.get(name)
    return np.full(log.n_samples, np.nan) if v is None else np.asarray(v, dtype=np.float64)


def _centred_rate(t: np.ndarray, x: np.ndarray, window_s: float) -> np.ndarray:
    """(x(t + w/2) − x(t − w/2)) / Δt using the samples nearest inside the window; NaN if Δt is 0."""
    j1 = np.searchsorted(t, t - 0.5 * window_s, side="left")
    j2 = np.searchsorted(t, t + 0.5 * window_s, side="right") - 1
    dt = t[j2] - t[j1]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(dt > 0, (x[j2] - x[j1]) / np.where(dt > 0, dt, 1.0), np.nan)


def _forward_fill(x: np.ndarray, t: np.ndarray | None = None, max_s: float = np.inf) -> np.ndarray:
    """Last finite value at each sample (NaN before the first), not older than ``max_s`` when ``t`` is given."""
    idx = np.where(np.isfinite(x), np.arange(x.size), 0)
    np.maximum.accumulate(idx, out=idx)
    out = x[idx]
    if x.size and not np.isfinite(x[0]):
        first = np.argmax(np.isfinite(x)) if np.any(np.isfinite(x)) else x.size
        out[:first] = np.nan
    if t is not None and np.isfinite(max_s):
        out[(t - t[idx]) > max_s] = np.nan
    return out


def estimate_block_weight_n(log: DrillingLog, percentile: float = 5.0) -> float:
    """Block weight estimated as a low percentile of the hook load (NaN when the log has no hook load). # [N]"""
    hk = _nan_channel(log, "hookload")
    fin = hk[np.isfinite(hk)]
    return float(np.percentile(fin, percentile)) if fin.size else float("nan")


def classify_by_rules(log: DrillingLog, rules: RigStateRules | None = None) -> np.ndarray:
    """Rig state from depth, hook load, WOB, rotation and pumping (see module docstring for the rules).

    Args:
        log: the log; any of hole_depth, bit_depth, block_position, hookload, wob, rpm, flow_in, spp is used
            when present.
        rules: thresholds.

    Returns:
        ``int8`` array of :class:`RigState` values, one per sample.
    """
    r = rules or RigStateRules()
    t = log.time_s
    n = log.n_samples
    hd, bd = _nan_channel(log, "hole_depth"), _nan_channel(log, "bit_depth")
    hk, wob = _nan_channel(log, "hookload"), _nan_channel(log, "wob")
    rot, blk = _nan_channel(log, "rpm"), _nan_channel(log, "block_position")
    flow, spp = _nan_channel(log, "flow_in"), _nan_channel(log, "spp")

    with np.errstate(invalid="ignore"):
        # a depth sample missing for a moment takes the last value (classification only, the log is untouched)
        hd = _forward_fill(hd, t, r.max_fill_s)
        bd = _forward_fill(bd, t, r.max_fill_s)
        geom_known = np.isfinite(hd) & np.isfinite(bd)
        on_bottom_geom = geom_known & (hd - bd <= r.on_bottom_tol_m)
        hd_ff = _forward_fill(hd)
        j0 = np.searchsorted(t, t - 0.5 * r.depth_window_s, side="left")
        j1 = np.searchsorted(t, t + 0.5 * r.depth_window_s, side="right") - 1
        making_hole = (hd_ff[j1] - hd_ff[j0]) >= max(r.min_depth_increase_m, 1e-9)
        bw = (
            r.block_weight_n
            if r.block_weight_n is not None
            else estimate_block_weight_n(log, r.block_weight_percentile)
        )
        in_slips = np.isfinite(hk) & (hk < bw + r.slips_margin_n) if np.isfinite(bw) else np.zeros(n, bool)
        rotating = rot > r.rotation_threshold_rad_per_s
        wob_drilling = (wob > r.wob_threshold_n) & rotating & (on_bottom_geom | ~geom_known)
        v_bit = _centred_rate(t, bd, r.velocity_window_s)
        v_blk = -_centred_rate(t, blk, r.velocity_window_s)
        v = np.where(np.isfinite(v_bit), v_bit, np.where(~in_slips, v_blk, np.nan))
        moving = np.abs(v) > r.trip_speed_m_per_s
        pumping = np.where(np.isfinite(flow), flow > r.flow_threshold_m3_per_s, spp > r.spp_threshold_pa)
        creep_drilling = (
            ~geom_known
            & ~np.isfinite(wob)
            & ~in_slips
            & pumping
            & (v > r.min_rop_m_per_s)
            & (v <= r.trip_speed_m_per_s)
        )

    state = np.full(n, int(RigState.OTHER), dtype=np.int8)
    # lowest precedence first, each later assignment overrides
    state[~on_bottom_geom & ~moving & pumping] = RigState.CIRCULATING
    state[~on_bottom_geom & moving & ~rotating & (v > 0)] = RigState.TRIP_IN
    state[~on_bottom_geom & moving & ~rotating & (v < 0)] = RigState.TRIP_OUT
    state[~on_bottom_geom & moving & rotating] = RigState.REAMING
    state[wob_drilling | creep_drilling] = RigState.DRILLING
    state[in_slips] = RigState.IN_SLIPS
    state[on_bottom_geom & making_hole & ~in_slips] = RigState.DRILLING
    inputs = np.vstack([hd, bd, hk, wob, rot, blk, flow, spp])
    state[~np.any(np.isfinite(inputs), axis=0)] = RigState.UNKNOWN
    return state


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
