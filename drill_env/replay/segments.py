"""Per-segment results of a replay (``segments.csv``) and the estimate-vs-depth-progress agreement."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from drill_env.io import DrillingLog
from drill_env.io.rigstate import Segment
from drill_env.units import M_PER_H

__all__ = ["MIN_PROGRESS_S", "SEGMENT_COLUMNS", "agreement", "drop_frozen_bit", "segment_rows"]

#: Segments shorter than this get no depth-progress ROP (a 5 s segment's depth change is the sensor's
#: resolution: rates of ±80 m/h out of 1 cm steps). # [s]
MIN_PROGRESS_S = 30.0

#: Columns of ``segments.csv``.
SEGMENT_COLUMNS = (
    "segment",
    "start_s",
    "end_s",
    "duration_s",
    "n_samples",
    "md_start_m",
    "md_end_m",
    "rop_est_mean_m_per_h",
    "rop_hole_depth_m_per_h",
    "progress_source",
    "rop_log_mean_m_per_h",
)


def _first(v: np.ndarray) -> float:
    ok = np.flatnonzero(np.isfinite(v))
    return float(v[ok[0]]) if ok.size else float("nan")


def _nanmean(v: np.ndarray) -> float:
    ok = np.isfinite(v)
    return float(np.mean(v[ok])) if ok.any() else float("nan")


def _progress(v: np.ndarray) -> float:
    ok = np.flatnonzero(np.isfinite(v))
    return float(v[ok[-1]] - v[ok[0]]) if ok.size >= 2 else float("nan")


def drop_frozen_bit(
    log: DrillingLog, segments: Sequence[Segment], md: np.ndarray
) -> tuple[list[Segment], list[str]]:
    """Segments without those where the hole grows (> 0.5 m) but the measured bit depth does not follow
    (< 10 % of it): a stuck bit-depth channel, on which the observer would read ROP 0. One note per drop."""
    hd = log.get("hole_depth")
    if hd is None:
        return list(segments), []
    keep, notes = [], []
    for s in segments:
        sl = slice(s.start_index, s.stop_index)
        hp, bp = _progress(hd[sl]), _progress(md[sl])
        if np.isfinite(hp) and hp > 0.5 and not (np.isfinite(bp) and abs(bp) >= 0.1 * hp):
            notes.append(
                f"segment at t = {s.start_s:.0f}..{s.end_s:.0f} s dropped: hole depth grows {hp:.2f} m but the "
                f"bit depth moves {bp:.2f} m (a frozen bit-depth channel?)"
            )
        else:
            keep.append(s)
    return keep, notes


def segment_rows(
    log: DrillingLog, segments: Sequence[Segment], md: np.ndarray, rop_est_h: np.ndarray
) -> list[dict[str, Any]]:
    """One dict per segment with the columns :data:`SEGMENT_COLUMNS`.

    The depth-progress ROP is hole-depth progress over the segment (first to last finite sample), else
    bit-depth progress (``progress_source`` says which).
    """
    hd, rop_log = log.get("hole_depth"), log.get("rop")
    rows = []
    for k, s in enumerate(segments):
        sl = slice(s.start_index, s.stop_index)
        t = log.time_s[sl]
        prog, src = float("nan"), ""
        for name, v in (("hole_depth", hd), ("bit_depth", md)):
            if (
                v is None or s.duration_s < MIN_PROGRESS_S
            ):  # a few samples: the depth's resolution, not a rate
                continue
            ok = np.flatnonzero(np.isfinite(v[sl]))
            if ok.size >= 2 and t[ok[-1]] > t[ok[0]]:
                prog = (v[sl][ok[-1]] - v[sl][ok[0]]) / (t[ok[-1]] - t[ok[0]]) * M_PER_H
                src = name
                break
        est = rop_est_h[sl]
        rl = rop_log[sl] * M_PER_H if rop_log is not None else np.full(t.size, np.nan)
        row = {
            "segment": k,
            "start_s": s.start_s,
            "end_s": s.end_s,
            "duration_s": s.duration_s,
            "n_samples": s.n_samples,
            "md_start_m": _first(md[sl]),
            "md_end_m": _first(md[sl][::-1]),
            "rop_est_mean_m_per_h": _nanmean(est),
            "rop_hole_depth_m_per_h": float(prog),
            "progress_source": src,
            "rop_log_mean_m_per_h": _nanmean(rl),
        }
        rows.append(row)
    return rows


def _ratio(a: float, b: float) -> float:
    """a / b, NaN when b is 0 (segments without depth progress: a frozen depth channel, a wrong unit)."""
    return a / b if b != 0.0 else float("nan")


def agreement(rows: Sequence[Mapping[str, Any]], min_duration_s: float = 0.0) -> dict[str, Any]:
    """Duration-weighted mean ROP of the estimate, the progress and the log over segments ≥ ``min_duration_s``.

    Segments whose depth goes back (progress below −0.5 m/h: a depth reset, a sidetrack) are left out and counted
    (``n_negative_progress_left_out``). Returns the three weighted means [m/h], the ratio estimate/progress (NaN when
    the segments show no depth progress at all), the median of the per-segment relative difference |est − progress|/progress over segments
    progressing faster than 0.5 m/h, and how many segments were compared.
    """
    sel = [
        r
        for r in rows
        if r["duration_s"] >= min_duration_s
        and np.isfinite(r["rop_est_mean_m_per_h"])
        and np.isfinite(r["rop_hole_depth_m_per_h"])
        and r["duration_s"] > 0
    ]
    back = [r for r in sel if r["rop_hole_depth_m_per_h"] < -0.5]  # the hole depth going back is not drilling
    sel = [r for r in sel if r["rop_hole_depth_m_per_h"] >= -0.5]
    out: dict[str, Any] = {"min_duration_s": min_duration_s, "n_segments": len(sel)}
    if back:
        out["n_negative_progress_left_out"] = len(back)
    if not sel:
        return out
    w = np.array([r["duration_s"] for r in sel])
    est = np.array([r["rop_est_mean_m_per_h"] for r in sel])
    prog = np.array([r["rop_hole_depth_m_per_h"] for r in sel])
    log = np.array([r["rop_log_mean_m_per_h"] for r in sel])
    out["duration_s"] = float(w.sum())
    out["rop_est_m_per_h"] = float(np.sum(w * est) / w.sum())
    out["rop_progress_m_per_h"] = float(np.sum(w * prog) / w.sum())
    out["ratio_est_to_progress"] = _ratio(out["rop_est_m_per_h"], out["rop_progress_m_per_h"])
    pos = prog > 0.5
    if pos.any():
        out["median_rel_diff"] = float(np.median(np.abs(est[pos] - prog[pos]) / prog[pos]))
    ok = np.isfinite(log)
    if ok.any():
        out["rop_log_m_per_h"] = float(np.sum(w[ok] * log[ok]) / w[ok].sum())
        out["ratio_log_to_progress"] = _ratio(
            out["rop_log_m_per_h"], float(np.sum(w[ok] * prog[ok]) / w[ok].sum())
        )
    return out
