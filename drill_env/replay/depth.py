"""Replay of a depth-indexed log (:mod:`drill_env.io.depthindex`): what can be done without a clock.

A depth-indexed log holds one row per depth step of drilled hole. The ROP estimators cannot run on it: their input
is the measured depth against time, and the only time axis such a log has is rebuilt from its own ROP, so an
estimate would return the log's ROP by construction. The replay therefore skips the estimator and says so, and
writes what is honest: ``replay.csv`` by depth (``md_m``, ``drilling_time_s`` rebuilt from the ROP, ``on_bottom``
= rotating with WOB, the log's channels in SI), ``segments.csv`` with one row per run of drilled depth without a
gap (``start_md_m``, ``end_md_m``, ``drilled_m``, ``rop_log_mean_m_per_h`` depth-weighted, i.e. the metres over
the rebuilt hours, ``wob_median_kn``, ``rpm_median``), ``quality.json``, ``summary.json`` (``status`` "ok",
``estimator`` "skipped" with the reason) and ``replay.png`` (ROP, WOB and RPM against depth).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.io.log import DrillingLog
from drill_env.replay.writers import write_columns, write_json, write_rows
from drill_env.units import M_PER_H

__all__ = ["DEPTH_SEGMENT_COLUMNS", "SKIPPED", "replay_depth_log"]

SKIPPED = (
    "estimator skipped: a depth-indexed log has no clock; its time axis is rebuilt from its own ROP, so an ROP "
    "estimate from depth against that time would return the log's ROP by construction (no check); rig states, "
    "gaps in time and the observer benchmark are skipped for the same reason"
)
DEPTH_SEGMENT_COLUMNS = (
    "start_md_m", "end_md_m", "drilled_m", "n_samples", "drilling_time_s", "rop_log_mean_m_per_h",
    "wob_median_kn", "rpm_median",
)  # fmt: skip


def replay_depth_log(
    log: DrillingLog, out: Path, *, figure: bool, rotation_threshold_rad_per_s: float
) -> Any:
    """Write the depth replay of ``log`` into ``out`` (module docstring); returns a ReplayResult."""
    from drill_env.replay.pipeline import ReplayResult

    t0 = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    cols = _columns(log, rotation_threshold_rad_per_s)
    brk = np.zeros(log.n_samples, bool)
    for g in log.quality.gaps:
        brk[g.index + 1] = True
    rows = _segment_rows(log, brk)
    files = {"replay_csv": out / "replay.csv", "segments_csv": out / "segments.csv"}
    write_columns(files["replay_csv"], cols)
    write_rows(files["segments_csv"], DEPTH_SEGMENT_COLUMNS, rows)
    notes = [f"warning: {w}" for w in (*log.quality.warnings, *log.quality.unit_warnings)] + [SKIPPED]
    summary = _summary(log, cols, len(rows), notes)
    quality = log.quality.to_dict()
    quality["replay"] = {"index": "depth", "notes": notes}
    files["quality_json"] = out / "quality.json"
    write_json(files["quality_json"], quality)
    if figure:
        files["figure_png"] = _figure(out / "replay.png", Path(log.source).name, cols, log, brk)
    summary["runtime_s"] = time.perf_counter() - t0
    summary["files"] = {k: str(v) for k, v in files.items()}
    files["summary_json"] = out / "summary.json"
    write_json(files["summary_json"], summary)
    return ReplayResult(out, dict(files), summary, tuple(rows), log, cols)


def _columns(log: DrillingLog, rotation_threshold_rad_per_s: float) -> dict[str, np.ndarray]:
    """``replay.csv`` by depth: MD, the drilling time rebuilt from the ROP, on bottom (rotating with WOB), the log's
    ROP [m/h] and its other channels in SI."""
    rpm, wob, rop = log.get("rpm"), log.get("wob"), log.get("rop")
    with np.errstate(invalid="ignore"):
        rotating = (rpm > rotation_threshold_rad_per_s) if rpm is not None else np.ones(log.n_samples, bool)
        loaded = (wob > 0.0) if wob is not None else np.ones(log.n_samples, bool)
    cols: dict[str, np.ndarray] = {
        "md_m": np.asarray(log["hole_depth"]),
        "drilling_time_s": log.time_s,
        "on_bottom": (rotating & loaded).astype(np.int64),
        "rop_log_m_per_h": (rop if rop is not None else np.full(log.n_samples, np.nan)) * M_PER_H,
    }
    for name in ("wob", "rpm", "torque", "hookload", "spp", "flow_in", "hole_diameter", "tvd"):
        v = log.get(name)
        if v is not None:
            cols[log.column_name(name)] = v
    return cols


def _segment_rows(log: DrillingLog, brk: np.ndarray) -> list[dict[str, Any]]:
    """One row per run of drilled depth without a gap (``brk``: a gap before the sample), at least 2 samples."""
    md = np.asarray(log["hole_depth"])
    rpm, wob = log.get("rpm"), log.get("wob")
    seg_start = np.flatnonzero(np.r_[True, brk[1:]])
    seg_stop = np.r_[seg_start[1:], log.n_samples]
    rows = []
    for a, b in zip(seg_start.tolist(), seg_stop.tolist(), strict=True):
        if b - a < 2:
            continue
        drilled = float(md[b - 1] - md[a])
        dur = float(log.time_s[b - 1] - log.time_s[a])
        rows.append(
            {
                "start_md_m": float(md[a]),
                "end_md_m": float(md[b - 1]),
                "drilled_m": drilled,
                "n_samples": b - a,
                "drilling_time_s": dur,
                "rop_log_mean_m_per_h": drilled / dur * M_PER_H if dur > 0 else float("nan"),
                "wob_median_kn": float(np.nanmedian(wob[a:b]) / 1e3) if wob is not None else float("nan"),
                "rpm_median": float(np.nanmedian(rpm[a:b]) * 60 / (2 * np.pi))
                if rpm is not None
                else float("nan"),
            }
        )
    return rows


def _summary(
    log: DrillingLog, cols: dict[str, np.ndarray], n_segments: int, notes: list[str]
) -> dict[str, Any]:
    """``summary.json`` of a depth replay (without its run time and files)."""
    md = cols["md_m"]
    n_ob = int(cols["on_bottom"].sum())
    return {
        "source": log.source,
        "index": "depth",
        "observer": None,
        "estimator": "skipped",
        "dt_s": None,
        "md_from_m": float(md[0]),
        "md_to_m": float(md[-1]),
        "drilling_time_s": log.duration_s,
        "n_samples": log.n_samples,
        "duration_s": log.duration_s,
        "n_on_bottom": n_ob,
        "on_bottom_fraction": n_ob / log.n_samples,
        "n_segments": n_segments,
        "agreement": {},
        "notes": notes,
        "status": "ok",
    }


def _figure(path: Path, title: str, cols: dict[str, np.ndarray], log: DrillingLog, brk: np.ndarray) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    md = np.where(brk, np.nan, cols["md_m"])  # no line across a gap of the depth index
    panels = [("rop_log_m_per_h", "ROP [m/h]", 1.0)]
    if log.get("wob") is not None:
        panels.append((log.column_name("wob"), "WOB [kN]", 1e-3))
    if log.get("rpm") is not None:
        panels.append((log.column_name("rpm"), "RPM [rev/min]", 60 / (2 * np.pi)))
    fig, axes = plt.subplots(1, len(panels), figsize=(3.2 * len(panels), 6.5), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, (key, label, k) in zip(axes, panels, strict=True):
        ax.plot(cols[key] * k, md, lw=0.5, color="C0")
        ax.set_xlabel(label)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("measured depth [m]")
    axes[0].invert_yaxis()
    fig.suptitle(f"{title}: depth-indexed log (no clock, estimator skipped)", fontsize=10)
    fig.tight_layout()
    from drill_env.atomicio import atomic_open

    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, format="png", dpi=110)
    plt.close(fig)
    return path
