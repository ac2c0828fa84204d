"""Rule-based rig-state classification from depth, hook load, WOB, rotation and pumping.

Used when the log has no activity codes. Rules in order of precedence (thresholds in :class:`RigStateRules`):

1. DRILLING: not in slips (rule 2), bit within ``on_bottom_tol_m`` of hole depth and hole depth grown by at
   least ``min_depth_increase_m`` across the centred window ``[t − w/2, t + w/2]``, w = ``depth_window_s``
   (at least 2.5 sampling intervals; an offline rule: a look-back window alone would keep calling the bit
   "drilling" for w after it stops);
2. IN_SLIPS: hook load below the slips threshold (:func:`slips_threshold`);
3. DRILLING: WOB above ``wob_threshold_n`` with rotation above ``rotation_threshold_rad_per_s``, with the bit
   within the on-bottom tolerance when both depths are known;
3b. DRILLING, when the log has neither both depths nor WOB (e.g. the SPE sample): not in slips, pumping, and
   the bit (−block position) descending between ``min_rop_m_per_s`` and ``trip_speed_m_per_s``;
4. off bottom and the bit moving faster than ``trip_speed_m_per_s`` (bit depth, else −block position while
   not in slips): REAMING if rotating, else TRIP_IN / TRIP_OUT by direction;
5. off bottom, bit still, pumps on (flow or stand-pipe pressure above threshold): CIRCULATING;
6. otherwise OTHER, or UNKNOWN where none of the inputs is finite.

:func:`rule_masks` returns every intermediate mask, so that a replay that finds no drilling can say which rule
failed and why (:mod:`drill_env.replay.diagnose`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drill_env.io.log import DrillingLog
from drill_env.io.rigcodes import RigState
from drill_env.params._validate import check_range, non_negative, positive
from drill_env.units import M_PER_H

__all__ = [
    "RigStateRules",
    "classify_by_rules",
    "depth_window_for",
    "estimate_block_weight_n",
    "rule_masks",
    "slips_threshold",
]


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


def slips_threshold(log: DrillingLog, rules: RigStateRules | None = None) -> tuple[float, str]:
    """Hook load below which the string counts as in slips, and how it was found. # [N]

    * ``block_weight_n`` given: block weight + ``slips_margin_n``.
    * Otherwise the block weight is the ``block_weight_percentile`` of the hook load and the margin is
      ``slips_margin_n``, but never more than half the way from that block weight to the median hook load:
      a light string (surface hole, a few hundred metres of pipe) hangs only a few tonnes above the block, and a
      fixed margin would put it "in slips" from the first sample to the last.

    Returns ``(nan, reason)`` when the log has no hook load.
    """
    r = rules or RigStateRules()
    hk = _nan_channel(log, "hookload")
    if not np.any(np.isfinite(hk)):
        return float("nan"), "no hook load"
    if r.block_weight_n is not None:
        return r.block_weight_n + r.slips_margin_n, f"block weight {r.block_weight_n:.0f} N given + margin"
    fin = hk[np.isfinite(hk)]
    bw = float(np.percentile(fin, r.block_weight_percentile))
    hang = float(np.median(fin))
    margin = r.slips_margin_n
    how = (
        f"block weight {bw:.0f} N ({r.block_weight_percentile:g}th percentile of hook load) + {margin:.0f} N"
    )
    if hang - bw < 2.0 * margin:
        margin = max(0.5 * (hang - bw), 0.0)
        how = (
            f"light string: median hook load {hang:.0f} N is only {hang - bw:.0f} N above the block weight "
            f"{bw:.0f} N, margin halved to {margin:.0f} N"
        )
    return bw + margin, how


def depth_window_for(log: DrillingLog, rules: RigStateRules) -> float:
    """The hole-growth window of rule 1: ``depth_window_s``, widened to 2.5 sampling intervals for slow logs
    (a window holding one sample never sees the hole grow). # [s]"""
    med = float(log.quality.median_dt_s)
    return max(rules.depth_window_s, 2.5 * med) if np.isfinite(med) else rules.depth_window_s


def rule_masks(log: DrillingLog, rules: RigStateRules | None = None) -> dict[str, np.ndarray]:
    """The intermediate boolean masks of :func:`classify_by_rules` (module docstring), one per sample.

    Keys: ``geom_known``, ``on_bottom_geom``, ``making_hole``, ``in_slips``, ``rotating``, ``wob_drilling``,
    ``moving``, ``pumping``, ``creep_drilling``, ``v`` (bit speed, m/s), ``any_input``.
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
        w = depth_window_for(log, r)
        j0 = np.searchsorted(t, t - 0.5 * w, side="left")
        j1 = np.searchsorted(t, t + 0.5 * w, side="right") - 1
        making_hole = (hd_ff[j1] - hd_ff[j0]) >= max(r.min_depth_increase_m, 1e-9)
        thr, _ = slips_threshold(log, r)
        in_slips = np.isfinite(hk) & (hk < thr) if np.isfinite(thr) else np.zeros(n, bool)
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
    inputs = np.vstack([hd, bd, hk, wob, rot, blk, flow, spp])
    return {
        "geom_known": geom_known,
        "on_bottom_geom": on_bottom_geom,
        "making_hole": making_hole,
        "in_slips": in_slips,
        "rotating": rotating,
        "wob_drilling": wob_drilling,
        "moving": moving,
        "pumping": pumping,
        "creep_drilling": creep_drilling,
        "v": v,
        "any_input": np.any(np.isfinite(inputs), axis=0),
    }


def classify_by_rules(log: DrillingLog, rules: RigStateRules | None = None) -> np.ndarray:
    """Rig state from depth, hook load, WOB, rotation and pumping (see module docstring for the rules).

    Args:
        log: the log; any of hole_depth, bit_depth, block_position, hookload, wob, rpm, flow_in, spp is used
            when present.
        rules: thresholds.

    Returns:
        ``int8`` array of :class:`RigState` values, one per sample.
    """
    m = rule_masks(log, rules)
    ob, moving, rotating, v = m["on_bottom_geom"], m["moving"], m["rotating"], m["v"]
    state = np.full(log.n_samples, int(RigState.OTHER), dtype=np.int8)
    with np.errstate(invalid="ignore"):
        # lowest precedence first, each later assignment overrides
        state[~ob & ~moving & m["pumping"]] = RigState.CIRCULATING
        state[~ob & moving & ~rotating & (v > 0)] = RigState.TRIP_IN
        state[~ob & moving & ~rotating & (v < 0)] = RigState.TRIP_OUT
        state[~ob & moving & rotating] = RigState.REAMING
        state[m["wob_drilling"] | m["creep_drilling"]] = RigState.DRILLING
        state[m["in_slips"]] = RigState.IN_SLIPS
        state[ob & m["making_hole"] & ~m["in_slips"]] = RigState.DRILLING
    state[~m["any_input"]] = RigState.UNKNOWN
    return state
