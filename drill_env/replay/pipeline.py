"""The replay pipeline: read → rig state and segments → measurements (eqs. 22, 35) → observer → outputs."""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.io import DrillingLog, load_log
from drill_env.io.measurements import pipe_ea_n
from drill_env.io.sanity import rop_progress_check
from drill_env.physics.depth import corrected_md
from drill_env.replay import observers as _obs
from drill_env.replay.diagnose import EmptyReplayError, explain_empty
from drill_env.replay.options import ReplayOptions, merge
from drill_env.replay.segments import SEGMENT_COLUMNS, agreement, segment_rows
from drill_env.replay.steps import (
    Estimate,
    ObserverInputs,
    RigStates,
    Track,
    estimate,
    first_notes,
    hole_depth_or_md,
    observer_inputs,
    rig_states,
    step_s,
    track,
)
from drill_env.replay.writers import write_columns, write_json, write_rows
from drill_env.units import M_PER_H

__all__ = ["ReplayResult", "replay", "replay_log"]


@dataclass(frozen=True)
class ReplayResult:
    """What :func:`replay` wrote and measured.

    Attributes:
        out_dir: output folder.
        files: name → path of the written files.
        summary: the content of ``summary.json``.
        segments: the rows of ``segments.csv`` as dicts.
        log: the log as read.
        columns: the columns of ``replay.csv`` as arrays (SI except the ``_m_per_h`` ones).
    """

    out_dir: Path
    files: Mapping[str, Path]
    summary: dict[str, Any]
    segments: tuple[Mapping[str, Any], ...]
    log: DrillingLog
    columns: Mapping[str, np.ndarray] = field(default_factory=dict)


def replay_log(
    log: DrillingLog,
    out_dir: str | Path,
    observer: str | None = None,
    *,
    options: ReplayOptions | None = None,
    **kwargs: Any,
) -> ReplayResult:
    """Replay an already-read :class:`DrillingLog` (see :mod:`drill_env.replay`).

    Args:
        log: the log.
        out_dir: output folder (created).
        observer: observer name (overrides ``options.observer``); None → ``options``' or ``"kf"``.
        options: the settings; or give them as keywords (the fields of :class:`ReplayOptions`).
        **kwargs: fields of :class:`ReplayOptions` when ``options`` is None.

    Raises:
        ValueError: an unknown or bad option, an observer that is not available, a log without depth.
    """
    t_start = time.perf_counter()
    opts = merge(options, observer, kwargs)
    dt = step_s(log, out_dir, opts)
    out = Path(out_dir)
    ea = float(opts.ea_n) if opts.ea_n is not None else pipe_ea_n()
    if log.index == "depth":  # no clock: the estimator is skipped, the log is written by depth (replay.depth)
        from drill_env.replay.depth import replay_depth_log

        return replay_depth_log(
            log, out, figure=opts.figure, rotation_threshold_rad_per_s=opts.rules.rotation_threshold_rad_per_s
        )
    out.mkdir(parents=True, exist_ok=True)
    _obs.check_observer(opts.observer, dt)  # fail early, before any work
    rs = rig_states(log, opts)
    tr = track(log, rs, opts)
    notes = first_notes(log, rs, tr)
    inp = observer_inputs(log, tr, opts, ea, notes)
    est = estimate(log, tr, inp, dt, opts, notes)
    cols = _columns(log, rs, tr, est, opts)
    rop_h = cols["rop_est_m_per_h"]
    empty = _empty_reason(log, rs, tr, rop_h, opts, notes)
    rows = segment_rows(log, tr.segments, tr.md_m, rop_h)
    agree = _agreement(log, tr, rows, opts, notes)
    files = {"replay_csv": out / "replay.csv", "segments_csv": out / "segments.csv"}
    write_columns(files["replay_csv"], cols)
    write_rows(files["segments_csv"], SEGMENT_COLUMNS, rows)
    run = _Run(log, opts, dt, ea, rs, tr, inp, est, notes, empty)
    files["quality_json"] = out / "quality.json"
    write_json(files["quality_json"], _quality(run))
    if opts.figure:
        from drill_env.render.replay import replay_figure

        files["figure_png"] = replay_figure(
            out / "replay.png", Path(log.source).name, cols, rows, depth_relative=not tr.md_absolute
        )
    summary = _summary(run, agree)
    summary["runtime_s"] = time.perf_counter() - t_start
    summary["files"] = {k: str(v) for k, v in files.items()}
    files["summary_json"] = out / "summary.json"
    write_json(files["summary_json"], summary)
    if empty is not None and not opts.allow_empty:
        raise EmptyReplayError(
            f"{empty} (outputs written to {out}; allow_empty=True / --allow-empty accepts an empty replay)",
            summary,
        )
    return ReplayResult(out, dict(files), summary, tuple(rows), log, cols)


@dataclass(frozen=True)
class _Run:
    """What one replay found, for its summary and quality report."""

    log: DrillingLog
    opts: ReplayOptions
    dt_s: float  # [s]
    ea_n: float  # [N]
    rs: RigStates
    tr: Track
    inp: ObserverInputs
    est: Estimate
    notes: list[str]
    empty: str | None  # why the replay is empty (None: it is not)


def _columns(
    log: DrillingLog, rs: RigStates, tr: Track, est: Estimate, opts: ReplayOptions
) -> dict[str, np.ndarray]:
    """The columns of ``replay.csv`` (SI except the ``_m_per_h`` ones)."""
    md = tr.md_m
    cols: dict[str, np.ndarray] = {
        "time_s": log.time_s,
        "on_bottom": tr.on_bottom.astype(np.int64),
        "segment": tr.seg_id,
        "rig_state": rs.states.astype(np.int64),
        "md_measured_m": md,
        # eqs. 23–24: MD = MD_measured + ΔL_static + ΔL_dyn (the observer's ΔL_dyn where it ran, else 0)
        "md_corrected_m": corrected_md(
            md, opts.dl_static_m, np.where(np.isfinite(est.dl_dyn_est_m), est.dl_dyn_est_m, 0.0)
        ),
        "dl_dyn_input_m": est.y2_m,
        "dl_dyn_est_m": est.dl_dyn_est_m,
        "rop_est_m_per_h": est.rop_m_per_s * M_PER_H,
        "rop_est_std_m_per_h": est.std_m_per_s * M_PER_H,
    }
    if log.get("hole_depth") is not None:
        cols["hole_depth_m"] = log["hole_depth"]
    if log.get("rop") is not None:
        cols["rop_log_m_per_h"] = log["rop"] * M_PER_H
    return cols


def _empty_reason(log: DrillingLog, rs: RigStates, tr: Track, rop_h: np.ndarray, opts: ReplayOptions,
                  notes: list[str]) -> str | None:  # fmt: skip
    """Why the replay found nothing (no on-bottom segment, a NaN estimate, a frozen log), noted; None: it did."""
    empty = explain_empty(
        log, rs.rlog, rs.states, rs.used_source, tr.segments, rop_h[tr.on_bottom], opts.rules,
        opts.min_segment_samples, opts.min_segment_s,
    )  # fmt: skip
    if tr.frozen_drop:
        empty = tr.frozen
    if empty is not None:
        if tr.frozen_notes:
            empty += "; " + "; ".join(tr.frozen_notes)
        notes.append(empty)
    return empty


def _agreement(log: DrillingLog, tr: Track, rows: list[dict[str, Any]], opts: ReplayOptions,
               notes: list[str]) -> dict[str, Any]:  # fmt: skip
    """The estimate-vs-depth-progress agreement over the segments of at least ``compare_min_s``, with its notes."""
    agree = agreement(rows, opts.compare_min_s)
    if agree.get("n_negative_progress_left_out"):
        notes.append(
            f"{agree['n_negative_progress_left_out']} segments whose hole depth goes back (negative progress) left "
            "out of the agreement"
        )
    if np.isfinite(agree.get("ratio_log_to_progress", np.nan)):
        _, w = rop_progress_check(log.time_s, hole_depth_or_md(log, tr), log.get("rop"), tr.on_bottom)
        if w and f"warning: {w}" not in notes:
            notes.append(f"warning: {w}")
    return agree


def _summary(run: _Run, agree: dict[str, Any]) -> dict[str, Any]:
    """The content of ``summary.json`` (without its run time and files)."""
    log, opts, tr = run.log, run.opts, run.tr
    n_ob = int(tr.on_bottom.sum())
    return {
        "source": log.source,
        "observer": opts.observer,
        "dt_s": run.dt_s,
        "gating": opts.gating,
        "rig_state_source": run.rs.used_source,
        "md_source": tr.md_source,
        "md_absolute": tr.md_absolute,
        "dyn_elongation": run.inp.dyn_used,
        "dyn_ref_window_s": opts.dyn_ref_window_s,
        "ea_n": run.ea_n,
        "dl_static_m": opts.dl_static_m,
        "scale_q_with_dt": opts.scale_q_with_dt,
        "n_samples": log.n_samples,
        "duration_s": log.duration_s,
        "n_on_bottom": n_ob,
        "on_bottom_fraction": n_ob / log.n_samples,
        "n_segments": len(tr.segments),
        "agreement": agree,
        "notes": run.notes,
        "status": "empty" if run.empty is not None else "ok",
        "estimate_off_bottom": (
            "NaN (empty cell) by design: the observer runs on the on-bottom segments only"
            if opts.gating == "segments"
            else "estimated: the observer runs through the whole log with y2 = 0 off bottom"
        ),
    }


def _quality(run: _Run) -> dict[str, Any]:
    """The content of ``quality.json``: the reader's report and the replay's grid counts."""
    st = run.est.stats
    quality = run.log.quality.to_dict()
    quality["replay"] = {
        "dt_s": run.dt_s,
        "n_chunks": st.n_chunks,
        "n_filter_steps": st.n_slots,
        "n_empty_slots": st.n_empty_slots,
        "n_slot_collisions": st.n_collisions,
        "n_md_missing_in_chunks": st.n_y1_missing,
        "n_dl_dyn_missing_with_md": st.n_y2_missing,
        "n_dl_dyn_zero_filled": run.inp.n_y2_filled,
        "n_depth_spikes_removed": st.n_spikes,
        "notes": run.notes,
    }
    return quality


def replay(
    log_path: str | Path,
    mapping_path: str | Path | Mapping[str, Any] | None = None,
    out_dir: str | Path = "replay_out",
    observer: str | None = None,
    *,
    options: ReplayOptions | None = None,
    **kwargs: Any,
) -> ReplayResult:
    """Read a log (CSV with a mapping, WITSML 1.4.1.1, LAS 2.0) and replay it through an ROP observer.

    Args:
        log_path: the data file.
        mapping_path: mapping TOML path, shipped name (``"pdc_sample1"``) or dict; optional for WITSML/LAS and
            for files a shipped mapping matches by name.
        out_dir: output folder (created).
        observer: ``"kf"`` (the paper's filter, default) or a name of ``drill_env.estimation.observers``.
        options: a :class:`ReplayOptions`; or give its fields as keywords (``rig_source``,
            ``dyn_elongation``, ``gating``, ``dt_s``, ``q``, ``r``, ``dl_static_m``, ``min_segment_s``,
            ``compare_min_s``, ``figure``, ...).

    Returns:
        :class:`ReplayResult` with the written files and the summary.
    """
    opts = merge(options, observer, kwargs)  # bad options fail before the file is read
    t0 = time.perf_counter()
    log = load_log(log_path, mapping_path)
    read_s = time.perf_counter() - t0
    res = replay_log(log, out_dir, options=opts)
    res.summary["read_s"] = read_s
    write_json(res.files["summary_json"], res.summary)
    return res
