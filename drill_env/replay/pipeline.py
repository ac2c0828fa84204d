"""The replay pipeline: read → rig state and segments → measurements (eqs. 22, 35) → observer → outputs."""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.io import DrillingLog, classify_by_rules, load_log, rig_state
from drill_env.io.fallbacks import complete_for_rules
from drill_env.io.measurements import depth_spikes, dynamic_elongation, measured_depth, pipe_ea_n
from drill_env.io.rigstate import RigState, mask_segments
from drill_env.io.sanity import frozen_log, rig_codes_check, rop_progress_check, rpm_unit_hint
from drill_env.physics.depth import corrected_md, md_tilde
from drill_env.replay import observers as _obs
from drill_env.replay.diagnose import EmptyReplayError, explain_empty
from drill_env.replay.options import MAX_DT_S, ReplayOptions, merge
from drill_env.replay.segments import SEGMENT_COLUMNS, agreement, drop_frozen_bit, segment_rows
from drill_env.replay.writers import write_columns, write_json, write_rows
from drill_env.units import M_PER_H

__all__ = ["ReplayResult", "replay", "replay_log"]

_MAX_SLOTS = 20_000_000


@dataclass
class _GridStats:
    n_chunks: int = 0
    n_slots: int = 0
    n_empty_slots: int = 0
    n_collisions: int = 0
    n_y1_missing: int = 0
    n_y2_missing: int = 0


def _off_bottom(log: DrillingLog) -> np.ndarray | None:
    """Hole depth − bit depth where the log has both, else None. # [m]"""
    hd, bd = log.get("hole_depth"), log.get("bit_depth")
    return hd - bd if hd is not None and bd is not None else None


def _run_chunk(
    t: np.ndarray,
    ys: np.ndarray,
    dt_s: float,
    opts: ReplayOptions,
    st: _GridStats,
    meas: np.ndarray,
    spec: Any,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bin one chunk onto the regular grid of step ``dt_s``, run the observer (bound to ``spec``, fed the
    samples' measurement records ``meas``, NaN in empty slots), read it back per sample."""
    slot = np.rint((t - t[0]) / dt_s).astype(np.int64)
    n_slots = int(slot[-1]) + 1
    if n_slots > _MAX_SLOTS:
        raise ValueError(f"replay: a chunk of {t[-1] - t[0]:.0f} s at dt {dt_s:g} s needs {n_slots} steps")
    grid = np.full((n_slots, 2), np.nan)
    grid[slot] = ys  # later samples in one slot replace earlier ones ...
    fin = np.isfinite(ys[:, 0])
    grid[slot[fin]] = ys[fin]  # ... but a sample with a depth is never replaced by one without
    mgrid = _obs.empty_measurements(n_slots)
    mgrid[slot] = meas
    mgrid[slot[fin]] = meas[fin]
    st.n_chunks += 1
    st.n_slots += n_slots
    st.n_empty_slots += n_slots - np.unique(slot).size
    st.n_collisions += int(slot.size - np.unique(slot).size)
    if opts.observer == _obs.KF_ALIAS:
        rop, std, dl = _obs.run_kf(grid, dt_s, opts.q, opts.r, opts.scale_q_with_dt)
    else:
        rop, std, dl = _obs.run_registry(opts.observer, grid, dt_s, mgrid, spec)
    return rop[slot], std[slot], dl[slot]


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
    if log.n_samples < 2:
        raise ValueError(f"{log.source or 'log'}: replay needs at least 2 samples, got {log.n_samples}")
    rules = opts.rules
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"replay: output folder {out} exists and is not a folder; give another --out")
    ea = float(opts.ea_n) if opts.ea_n is not None else pipe_ea_n()
    dt = float(opts.dt_s) if opts.dt_s is not None else float(log.quality.median_dt_s)
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"replay: sampling interval {dt!r} s is not a positive number")
    if dt > MAX_DT_S:
        raise ValueError(
            f"{log.source or 'log'}: sampled every {dt:g} s (median); the observers step at most every "
            f"{MAX_DT_S:g} s: pass dt_s={MAX_DT_S:g} (--dt {MAX_DT_S:g}), the filter then predicts through the "
            "slots without a sample"
        )
    if log.index == "depth":  # no clock: the estimator is skipped, the log is written by depth (replay.depth)
        from drill_env.replay.depth import replay_depth_log

        return replay_depth_log(
            log, out, figure=opts.figure, rotation_threshold_rad_per_s=rules.rotation_threshold_rad_per_s
        )
    out.mkdir(parents=True, exist_ok=True)
    _obs.check_observer(opts.observer, dt)  # fail early, before any work

    codes = log.get("rig_state")
    has_codes = codes is not None and bool(np.any(np.isfinite(codes)))
    src = opts.rig_source
    used_source = "codes" if src == "codes" or (src == "auto" and has_codes) else "rules"
    code_note = ""
    if used_source == "codes":  # codes are cross-checked against what the depths and hook load show
        states = rig_state(log, source=src, rules=rules)
        clog, _ = complete_for_rules(log, rules)
        _, code_note = rig_codes_check(states, classify_by_rules(clog, rules), _off_bottom(clog))
        if code_note and src == "auto":
            used_source = "rules"
            code_note = f"warning: {code_note}; the rules used instead (--rig-state codes forces the codes)"
        elif code_note:
            code_note = f"warning: {code_note} (--rig-state codes given: kept)"
    if used_source == "rules":  # derive what the rules need from what the log has (io.fallbacks), say so
        rlog, fallback_notes = complete_for_rules(log, rules)
        states = classify_by_rules(rlog, rules)
    else:
        rlog, fallback_notes = log, []
    frozen = frozen_log(log)
    gaps = np.array([g.index for g in log.quality.gaps], dtype=np.int64)
    segments = mask_segments(
        log.time_s,
        states == RigState.DRILLING,
        breaks=gaps,
        min_samples=opts.min_segment_samples,
        min_duration_s=opts.min_segment_s,
    )
    md, md_source, md_absolute, md_notes = measured_depth(log, states, rules)
    segments, frozen_notes = drop_frozen_bit(log, segments, md)
    frozen_drop = bool(frozen and segments)  # the rules found "drilling" in a log that never changes
    if frozen_drop:
        segments = []
    on_bottom = np.zeros(log.n_samples, bool)
    seg_id = np.full(log.n_samples, -1, dtype=np.int64)
    for k, s in enumerate(segments):
        on_bottom[s.start_index : s.stop_index] = True
        seg_id[s.start_index : s.stop_index] = k

    # findings of the reader that can make a result silently wrong come first (also printed on stderr by the CLI)
    notes = [f"warning: {w}" for w in (*log.quality.warnings, *log.quality.unit_warnings)]
    if code_note:
        notes.append(code_note)
    hd_log = log.get("hole_depth")
    hd_or_md: np.ndarray = hd_log if hd_log is not None else md
    _, rop_note = rop_progress_check(log.time_s, hd_or_md, log.get("rop"), on_bottom)
    rpm_note = rpm_unit_hint(log["rpm"], on_bottom) if log.get("rpm") is not None else ""
    notes += [f"warning: {w}" for w in (rop_note, rpm_note) if w]
    notes += fallback_notes + md_notes + frozen_notes
    y2, dyn_used, n_y2_filled = dynamic_elongation(
        log, md if md_absolute else None, segments, opts.dyn_elongation, opts.dyn_ref_window_s, ea
    )
    if dyn_used == "nan":
        notes.append("y2 (ΔL_dyn) missing: ROP and β_d are not separately observable, ROP is biased low")
    finite_md = np.flatnonzero(np.isfinite(md))
    md0 = float(md[finite_md[0]]) if finite_md.size else 0.0
    y1 = md_tilde(md, md0, opts.dl_static_m)  # eq. 35

    spikes = depth_spikes(md, dt, rules.trip_speed_m_per_s)
    rop, std, dl_dyn_est = (np.full(log.n_samples, np.nan) for _ in range(3))
    meas = _obs.log_measurements(log, md, y2, dt)  # what an observer sees in self.measurement
    spec = _obs.log_spec(meas, dt)
    st = _GridStats()
    n_spikes = 0
    if opts.gating == "segments":
        chunks = [(s.start_index, s.stop_index) for s in segments]
    else:
        y2 = np.where(on_bottom, y2, 0.0 if dyn_used != "nan" else np.nan)
        chunks = [
            (c.start_index, c.stop_index)
            for c in mask_segments(log.time_s, np.ones(log.n_samples, bool), breaks=gaps)
        ]
    for a, b in chunks:
        ys = np.column_stack([y1[a:b], y2[a:b]])
        sp = spikes[a:b]
        if sp.any():  # an in-range depth spike is not a measurement: the observer predicts through it
            ys[sp, 0] = np.nan
            n_spikes += int(sp.sum())
        ok1 = np.flatnonzero(np.isfinite(ys[:, 0]))
        st.n_y1_missing += int(b - a - ok1.size)
        st.n_y2_missing += int(np.sum(~np.isfinite(ys[:, 1]) & np.isfinite(ys[:, 0])))
        if ok1.size == 0:
            continue
        if opts.gating == "segments":
            ys[:, 0] -= ys[ok1[0], 0]  # MD̃ re-zeroed at the segment start (the restart of the observer)
        rop[a:b], std[a:b], dl_dyn_est[a:b] = _run_chunk(log.time_s[a:b], ys, dt, opts, st, meas[a:b], spec)
    if n_spikes:
        notes.append(
            f"{n_spikes} depth spikes (more than {1.0 + 2.0 * rules.trip_speed_m_per_s * dt:.1f} m from the median "
            "of their neighbours) left out of the observer's input"
        )
    rop_h = rop * M_PER_H
    cols: dict[str, np.ndarray] = {
        "time_s": log.time_s,
        "on_bottom": on_bottom.astype(np.int64),
        "segment": seg_id,
        "rig_state": states.astype(np.int64),
        "md_measured_m": md,
        # eqs. 23–24: MD = MD_measured + ΔL_static + ΔL_dyn (the observer's ΔL_dyn where it ran, else 0)
        "md_corrected_m": corrected_md(
            md, opts.dl_static_m, np.where(np.isfinite(dl_dyn_est), dl_dyn_est, 0.0)
        ),
        "dl_dyn_input_m": y2,
        "dl_dyn_est_m": dl_dyn_est,
        "rop_est_m_per_h": rop_h,
        "rop_est_std_m_per_h": std * M_PER_H,
    }
    if log.get("hole_depth") is not None:
        cols["hole_depth_m"] = log["hole_depth"]
    if log.get("rop") is not None:
        cols["rop_log_m_per_h"] = log["rop"] * M_PER_H
    empty = explain_empty(
        log, rlog, states, used_source, segments, rop_h[on_bottom], rules,
        opts.min_segment_samples, opts.min_segment_s,
    )  # fmt: skip
    if frozen_drop:
        empty = frozen
    if empty is not None:
        if frozen_notes:
            empty += "; " + "; ".join(frozen_notes)
        notes.append(empty)
    rows = segment_rows(log, segments, md, rop_h)
    agree = agreement(rows, opts.compare_min_s)
    if agree.get("n_negative_progress_left_out"):
        notes.append(
            f"{agree['n_negative_progress_left_out']} segments whose hole depth goes back (negative progress) left "
            "out of the agreement"
        )
    if np.isfinite(agree.get("ratio_log_to_progress", np.nan)):
        _, w = rop_progress_check(log.time_s, hd_or_md, log.get("rop"), on_bottom)
        if w and f"warning: {w}" not in notes:
            notes.append(f"warning: {w}")
    files = {"replay_csv": out / "replay.csv", "segments_csv": out / "segments.csv"}
    write_columns(files["replay_csv"], cols)
    write_rows(files["segments_csv"], SEGMENT_COLUMNS, rows)

    n_ob = int(on_bottom.sum())
    summary: dict[str, Any] = {
        "source": log.source,
        "observer": opts.observer,
        "dt_s": dt,
        "gating": opts.gating,
        "rig_state_source": used_source,
        "md_source": md_source,
        "md_absolute": md_absolute,
        "dyn_elongation": dyn_used,
        "dyn_ref_window_s": opts.dyn_ref_window_s,
        "ea_n": ea,
        "dl_static_m": opts.dl_static_m,
        "scale_q_with_dt": opts.scale_q_with_dt,
        "n_samples": log.n_samples,
        "duration_s": log.duration_s,
        "n_on_bottom": n_ob,
        "on_bottom_fraction": n_ob / log.n_samples,
        "n_segments": len(segments),
        "agreement": agree,
        "notes": notes,
        "status": "empty" if empty is not None else "ok",
        "estimate_off_bottom": (
            "NaN (empty cell) by design: the observer runs on the on-bottom segments only"
            if opts.gating == "segments"
            else "estimated: the observer runs through the whole log with y2 = 0 off bottom"
        ),
    }
    quality = log.quality.to_dict()
    quality["replay"] = {
        "dt_s": dt,
        "n_chunks": st.n_chunks,
        "n_filter_steps": st.n_slots,
        "n_empty_slots": st.n_empty_slots,
        "n_slot_collisions": st.n_collisions,
        "n_md_missing_in_chunks": st.n_y1_missing,
        "n_dl_dyn_missing_with_md": st.n_y2_missing,
        "n_dl_dyn_zero_filled": n_y2_filled,
        "n_depth_spikes_removed": n_spikes,
        "notes": notes,
    }
    files["quality_json"] = out / "quality.json"
    write_json(files["quality_json"], quality)
    if opts.figure:
        from drill_env.render.replay import replay_figure

        files["figure_png"] = replay_figure(
            out / "replay.png", Path(log.source).name, cols, rows, depth_relative=not md_absolute
        )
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
