"""Figure of a real-log replay (``replay.png``): depths, ROP on bottom, segment means against depth progress.

matplotlib is imported on the first call (through :mod:`drill_env.render.figures`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.units import S_PER_H

__all__ = ["replay_figure"]


def replay_figure(
    path: str | Path,
    title: str,
    cols: Mapping[str, np.ndarray],
    rows: Sequence[Mapping[str, Any]],
    *,
    depth_relative: bool = False,
) -> Path:
    """Draw the replay figure to ``path``.

    Args:
        path: PNG file.
        title: figure title (the log's file name).
        cols: the ``replay.csv`` columns (``time_s``, ``on_bottom``, ``md_measured_m``, ``rop_est_m_per_h``,
            optionally ``hole_depth_m`` and ``rop_log_m_per_h``).
        rows: the ``segments.csv`` rows.
        depth_relative: the log has no absolute depth (measured depth from block travel since the start).
    """
    from drill_env.render.figures import plt_close, plt_figure

    t = cols["time_s"] / S_PER_H
    ob = cols["on_bottom"].astype(bool)
    fig, ax = plt_figure(3, 1, figsize=(11, 9), constrained_layout=True)
    a0, a1, a2 = ax[0, 0], ax[1, 0], ax[2, 0]
    a0.plot(t, cols["md_measured_m"], lw=0.6, label="measured bit depth (md_measured_m)")
    if "hole_depth_m" in cols:
        a0.plot(t, cols["hole_depth_m"], lw=0.8, label="hole depth")
    a0.plot(t[ob], cols["md_measured_m"][ob], ".", ms=1.5, label="on bottom")
    a0.set_ylabel("depth relative to the start [m]" if depth_relative else "measured depth [m]")
    a0.set_xlabel("time [h]")
    a0.invert_yaxis()
    a0.legend(loc="best", fontsize=8)
    a0.set_title(title or "log")
    if "rop_log_m_per_h" in cols:
        a1.plot(t[ob], cols["rop_log_m_per_h"][ob], ".", ms=1.5, color="0.6", label="ROP in log")
    a1.plot(t[ob], cols["rop_est_m_per_h"][ob], ".", ms=1.5, label="ROP estimate (on bottom)")
    n_flat = 0
    for r in rows:
        if not np.isfinite(r["rop_hole_depth_m_per_h"]) or r["rop_hole_depth_m_per_h"] <= 0.0:
            n_flat += 1  # no depth progress: nothing to compare with (counted in the title)
            continue
        if np.isfinite(r["rop_hole_depth_m_per_h"]):
            a1.hlines(
                r["rop_hole_depth_m_per_h"], r["start_s"] / S_PER_H, r["end_s"] / S_PER_H, colors="k", lw=1.2
            )
    a1.plot([], [], "k-", label="segment depth progress")
    a1.set_ylabel("ROP [m/h]")
    if n_flat:
        a1.set_title(
            f"{n_flat} on-bottom segment(s) without depth progress not drawn as a progress line", fontsize=9
        )
    a1.set_xlabel("time [h]")
    fin = cols["rop_est_m_per_h"][ob]
    fin = fin[np.isfinite(fin)]
    if fin.size:
        a1.set_ylim(min(0.0, float(np.percentile(fin, 1))), 1.2 * float(np.percentile(fin, 99.5)) + 1.0)
    a1.legend(loc="best", fontsize=8)
    rows = [r for r in rows if np.isfinite(r["rop_hole_depth_m_per_h"]) and r["rop_hole_depth_m_per_h"] > 0.0]
    prog = np.array([r["rop_hole_depth_m_per_h"] for r in rows], dtype=float)
    est = np.array([r["rop_est_mean_m_per_h"] for r in rows], dtype=float)
    dur = np.array([r["duration_s"] for r in rows], dtype=float)
    if rows:
        a2.scatter(prog, est, s=4 + 40 * dur / max(dur.max(), 1.0), label="estimate (segment mean)")
        lg = np.array([r["rop_log_mean_m_per_h"] for r in rows], dtype=float)
        if np.isfinite(lg).any():
            a2.scatter(prog, lg, s=6, marker="x", color="0.5", label="log ROP (segment mean)")
        ok = np.isfinite(prog)
        hi = float(np.nanmax(np.abs(prog[ok]))) if ok.any() else 1.0
        a2.plot([0, hi], [0, hi], "k--", lw=0.8, label="1:1")
        a2.legend(loc="best", fontsize=8)
    a2.set_xlabel("segment depth-progress ROP [m/h] (segments with progress; marker area ∝ duration)")
    a2.set_ylabel("segment mean ROP [m/h]")
    p = Path(path)
    from drill_env.atomicio import savefig

    savefig(fig, p, dpi=110)
    plt_close(fig)
    return p
