"""The steps of :func:`drill_env.replay.pipeline.replay_log`, each reading and returning a small record: rig state
(codes cross-checked against the rules), on-bottom segments and the measured depth, the observer's inputs
(eqs. 22, 35), the observer run chunk by chunk on a regular grid, and the notes a result must carry."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drill_env.io import DrillingLog, classify_by_rules, rig_state
from drill_env.io.fallbacks import complete_for_rules
from drill_env.io.measurements import depth_spikes, dynamic_elongation, measured_depth
from drill_env.io.rigstate import RigState, Segment, mask_segments
from drill_env.io.sanity import frozen_log, rig_codes_check, rop_progress_check, rpm_unit_hint
from drill_env.physics.depth import md_tilde
from drill_env.replay import observers as _obs
from drill_env.replay.options import MAX_DT_S, ReplayOptions
from drill_env.replay.segments import drop_frozen_bit

_MAX_SLOTS = 20_000_000


@dataclass
class GridStats:
    """Counts of the observer's regular grid over all chunks (``quality.json`` ``replay``)."""

    n_chunks: int = 0
    n_slots: int = 0
    n_empty_slots: int = 0
    n_collisions: int = 0
    n_y1_missing: int = 0  # MD samples missing inside the chunks
    n_y2_missing: int = 0  # ΔL_dyn missing where MD is not
    n_spikes: int = 0  # depth spikes left out of the observer's input


@dataclass(frozen=True)
class RigStates:
    """The rig state per sample and where it came from."""

    states: np.ndarray
    used_source: str  # "codes" or "rules"
    code_note: str  # the codes' cross-check finding ("" none)
    rlog: DrillingLog  # the log the rules read (completed by io.fallbacks; the log itself with codes)
    fallback_notes: list[str]


@dataclass(frozen=True)
class Track:
    """The on-bottom segments and the measured depth."""

    segments: list[Segment]
    gaps: np.ndarray  # sample index of each gap in time
    md_m: np.ndarray  # measured bit depth, NaN where not measured # [m]
    md_source: str
    md_absolute: bool
    md_notes: list[str]
    frozen: str  # frozen_log's finding ("" none)
    frozen_notes: list[str]  # segments dropped for a stuck bit-depth channel
    frozen_drop: bool  # the rules found "drilling" in a log that never changes: all segments dropped
    on_bottom: np.ndarray
    seg_id: np.ndarray  # segment of each sample, -1 off bottom


@dataclass(frozen=True)
class ObserverInputs:
    """y1 = MD̃ (eq. 35) and y2 = ΔL_dyn (eq. 22) per sample."""

    y1_m: np.ndarray  # [m]
    y2_m: np.ndarray  # [m]
    dyn_used: str  # the y2 source used ("nan": none)
    n_y2_filled: int  # y2 samples zero-filled


@dataclass(frozen=True)
class Estimate:
    """The observer's output per sample (NaN where it did not run) and its grid counts."""

    rop_m_per_s: np.ndarray  # [m/s]
    std_m_per_s: np.ndarray  # [m/s]
    dl_dyn_est_m: np.ndarray  # [m]
    y2_m: np.ndarray  # the y2 the observer was fed (0 off bottom with continuous gating) # [m]
    stats: GridStats = field(default_factory=GridStats)


def step_s(log: DrillingLog, out_dir: str | Path, opts: ReplayOptions) -> float:
    """The observer's step: ``opts.dt_s``, else the log's median sampling interval. # [s]

    Raises:
        ValueError: ``out_dir`` is a file, or the step is not positive or longer than :data:`MAX_DT_S`.
    """
    if log.n_samples < 2:
        raise ValueError(f"{log.source or 'log'}: replay needs at least 2 samples, got {log.n_samples}")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"replay: output folder {out} exists and is not a folder; give another --out")
    dt = float(opts.dt_s) if opts.dt_s is not None else float(log.quality.median_dt_s)
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"replay: sampling interval {dt!r} s is not a positive number")
    if dt > MAX_DT_S:
        raise ValueError(
            f"{log.source or 'log'}: sampled every {dt:g} s (median); the observers step at most every "
            f"{MAX_DT_S:g} s: pass dt_s={MAX_DT_S:g} (--dt {MAX_DT_S:g}), the filter then predicts through the "
            "slots without a sample"
        )
    return dt


def _off_bottom(log: DrillingLog) -> np.ndarray | None:
    """Hole depth − bit depth where the log has both, else None. # [m]"""
    hd, bd = log.get("hole_depth"), log.get("bit_depth")
    return hd - bd if hd is not None and bd is not None else None


def rig_states(log: DrillingLog, opts: ReplayOptions) -> RigStates:
    """Activity codes where the log has them (``rig_source="auto"``) or ``"codes"``, cross-checked against what the
    depths and hook load show (the rules where they disagree, with ``"auto"``); else the rules."""
    rules, src = opts.rules, opts.rig_source
    codes = log.get("rig_state")
    has_codes = codes is not None and bool(np.any(np.isfinite(codes)))
    used_source = "codes" if src == "codes" or (src == "auto" and has_codes) else "rules"
    code_note = ""
    states = np.zeros(0)
    if used_source == "codes":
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
    return RigStates(states, used_source, code_note, rlog, fallback_notes)


def track(log: DrillingLog, rs: RigStates, opts: ReplayOptions) -> Track:
    """The on-bottom segments (drilling runs between gaps, without a stuck bit depth) and the measured depth."""
    frozen = frozen_log(log)
    gaps = np.array([g.index for g in log.quality.gaps], dtype=np.int64)
    segments = mask_segments(
        log.time_s,
        rs.states == RigState.DRILLING,
        breaks=gaps,
        min_samples=opts.min_segment_samples,
        min_duration_s=opts.min_segment_s,
    )
    md, md_source, md_absolute, md_notes = measured_depth(log, rs.states, opts.rules)
    segments, frozen_notes = drop_frozen_bit(log, segments, md)
    frozen_drop = bool(frozen and segments)
    if frozen_drop:
        segments = []
    on_bottom = np.zeros(log.n_samples, bool)
    seg_id = np.full(log.n_samples, -1, dtype=np.int64)
    for k, s in enumerate(segments):
        on_bottom[s.start_index : s.stop_index] = True
        seg_id[s.start_index : s.stop_index] = k
    return Track(
        segments,
        gaps,
        md,
        md_source,
        md_absolute,
        md_notes,
        frozen,
        frozen_notes,
        frozen_drop,
        on_bottom,
        seg_id,
    )


def first_notes(log: DrillingLog, rs: RigStates, tr: Track) -> list[str]:
    """The findings of the reader that can make a result silently wrong first (the CLI also prints them on stderr),
    then the rig-state, depth and segment notes."""
    notes = [f"warning: {w}" for w in (*log.quality.warnings, *log.quality.unit_warnings)]
    if rs.code_note:
        notes.append(rs.code_note)
    _, rop_note = rop_progress_check(log.time_s, hole_depth_or_md(log, tr), log.get("rop"), tr.on_bottom)
    rpm_note = rpm_unit_hint(log["rpm"], tr.on_bottom) if log.get("rpm") is not None else ""
    notes += [f"warning: {w}" for w in (rop_note, rpm_note) if w]
    return notes + rs.fallback_notes + tr.md_notes + tr.frozen_notes


def hole_depth_or_md(log: DrillingLog, tr: Track) -> np.ndarray:
    """The log's hole depth, else the measured depth. # [m]"""
    hd_log = log.get("hole_depth")
    return hd_log if hd_log is not None else tr.md_m


def observer_inputs(
    log: DrillingLog, tr: Track, opts: ReplayOptions, ea_n: float, notes: list[str]
) -> ObserverInputs:
    """y2 = ΔL_dyn (eq. 22, from WOB or hook load) and y1 = MD̃ (eq. 35) from the measured depth."""
    md = tr.md_m
    y2, dyn_used, n_y2_filled = dynamic_elongation(
        log, md if tr.md_absolute else None, tr.segments, opts.dyn_elongation, opts.dyn_ref_window_s, ea_n
    )
    if dyn_used == "nan":
        notes.append("y2 (ΔL_dyn) missing: ROP and β_d are not separately observable, ROP is biased low")
    finite_md = np.flatnonzero(np.isfinite(md))
    md0 = float(md[finite_md[0]]) if finite_md.size else 0.0
    return ObserverInputs(md_tilde(md, md0, opts.dl_static_m), y2, dyn_used, n_y2_filled)


def _run_chunk(t: np.ndarray, ys: np.ndarray, meas: np.ndarray, dt_s: float, opts: ReplayOptions, st: GridStats,
               spec: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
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


def estimate(log: DrillingLog, tr: Track, inp: ObserverInputs, dt: float, opts: ReplayOptions,
             notes: list[str]) -> Estimate:  # fmt: skip
    """Run the observer over the on-bottom segments (``gating="segments"``: MD̃ re-zeroed at each start) or
    through the whole log between gaps (``"continuous"``: y2 = 0 off bottom); depth spikes left out."""
    n = log.n_samples
    rop, std, dl_dyn_est = (np.full(n, np.nan) for _ in range(3))
    meas = _obs.log_measurements(log, tr.md_m, inp.y2_m, dt)  # what an observer sees in self.measurement
    spec = _obs.log_spec(meas, dt)
    spikes = depth_spikes(tr.md_m, dt, opts.rules.trip_speed_m_per_s)
    st = GridStats()
    y2 = inp.y2_m
    if opts.gating == "segments":
        chunks = [(s.start_index, s.stop_index) for s in tr.segments]
    else:
        y2 = np.where(tr.on_bottom, y2, 0.0 if inp.dyn_used != "nan" else np.nan)
        chunks = [
            (c.start_index, c.stop_index) for c in mask_segments(log.time_s, np.ones(n, bool), breaks=tr.gaps)
        ]
    for a, b in chunks:
        ys = np.column_stack([inp.y1_m[a:b], y2[a:b]])
        sp = spikes[a:b]
        if sp.any():  # an in-range depth spike is not a measurement: the observer predicts through it
            ys[sp, 0] = np.nan
            st.n_spikes += int(sp.sum())
        ok1 = np.flatnonzero(np.isfinite(ys[:, 0]))
        st.n_y1_missing += int(b - a - ok1.size)
        st.n_y2_missing += int(np.sum(~np.isfinite(ys[:, 1]) & np.isfinite(ys[:, 0])))
        if ok1.size == 0:
            continue
        if opts.gating == "segments":
            ys[:, 0] -= ys[ok1[0], 0]  # MD̃ re-zeroed at the segment start (the restart of the observer)
        rop[a:b], std[a:b], dl_dyn_est[a:b] = _run_chunk(log.time_s[a:b], ys, meas[a:b], dt, opts, st, spec)
    if st.n_spikes:
        notes.append(
            f"{st.n_spikes} depth spikes (more than {1.0 + 2.0 * opts.rules.trip_speed_m_per_s * dt:.1f} m from the "
            "median of their neighbours) left out of the observer's input"
        )
    return Estimate(rop, std, dl_dyn_est, y2, st)
