"""The steps of :func:`drill_env.io.scenario_from_log.calibrate_formation` (the law, the steady samples, one pass per
depth and the hold-out: that module's docstring): the validated options, the log's channels on the model's bit, the
usable on-bottom samples, the specific energies and the two-fold cross-validation. Each step reads and returns a
small record; the notes a step adds go to the one list the calibration returns, in the order the steps run."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from drill_env.io.fallbacks import complete_for_rules
from drill_env.io.holesize import IN_M, HoleSizes, diameter_at, parse_hole_sizes
from drill_env.io.log import DrillingLog
from drill_env.io.rigrules import RigStateRules, _centred_rate, classify_by_rules
from drill_env.io.rigstate import RigState, rig_state
from drill_env.io.sanity import frozen_log, rig_codes_check, rop_progress_check, rpm_unit_hint
from drill_env.params._validate import check_range
from drill_env.params.lumped import BitParams
from drill_env.units import M_PER_H

HOLDOUTS = ("alternate", "depth_blocks")
PASSES = ("last", "first", "all")
TORQUE_CORRECTIONS = ("auto", "tare", "torque_drag", "none")

_O = "calibrate_formation"


@dataclass(frozen=True)
class CalibrationOptions:
    """The options of :func:`~drill_env.io.scenario_from_log.calibrate_formation` (ranges and meaning: its
    docstring), checked on construction in the order of its signature.

    ``log_bit_diameter_in`` is parsed last, into ``sizes`` (None: not given)."""

    bit: BitParams
    rules: RigStateRules
    layer_m: float = 1.0  # [m]
    holdout: str = "alternate"
    holdout_block_m: float = 1.0  # [m]
    settle_s: float = 90.0  # [s]
    steady_wob_tol: float = 0.10
    steady_rpm_tol: float = 0.05
    log_bit_diameter_in: Any = None  # [in]
    passes: str = "last"
    setback_m: float = 1.0  # [m]
    rig_source: str = "auto"
    torque_correction: str = "auto"
    survey: Any = None
    friction_factor: float = 0.25
    tare_window_s: float = 3600.0  # [s]
    sizes: HoleSizes | None = field(init=False, default=None)

    def __post_init__(self) -> None:
        check_range(_O, "layer_m", self.layer_m, 0.1, 100.0, unit="m")
        check_range(_O, "holdout_block_m", self.holdout_block_m, 0.1, 1000.0, unit="m")
        check_range(_O, "settle_s", self.settle_s, 0.0, 3600.0, unit="s")
        check_range(_O, "steady_wob_tol", self.steady_wob_tol, 0.0, 10.0)
        check_range(_O, "steady_rpm_tol", self.steady_rpm_tol, 0.0, 10.0)
        check_range(_O, "setback_m", self.setback_m, 0.1, 1000.0, unit="m")
        check_range(_O, "friction_factor", self.friction_factor, 0.0, 1.0)
        check_range(_O, "tare_window_s", self.tare_window_s, 60.0, 86400.0, unit="s")
        for name, allowed in (
            ("holdout", HOLDOUTS),
            ("passes", PASSES),
            ("torque_correction", TORQUE_CORRECTIONS),
        ):
            if getattr(self, name) not in allowed:
                raise ValueError(f"{_O}: {name} must be one of {allowed}, got {getattr(self, name)!r}")
        if self.torque_correction == "torque_drag" and self.survey is None:
            raise ValueError(f"{_O}: torque_correction='torque_drag' needs a survey (survey=FILE or 'log')")
        value = self.log_bit_diameter_in
        if value is not None and not isinstance(value, HoleSizes):
            value = parse_hole_sizes(value, f"{_O}: log_bit_diameter_in")
        object.__setattr__(self, "sizes", value)

    def hole_sizes(self, log: DrillingLog) -> HoleSizes | None:
        """The log's bit sizes: ``log_bit_diameter_in``, else the mapping's or the file's (``log.hole_sizes``)."""
        return log.hole_sizes if self.sizes is None else self.sizes


@dataclass(frozen=True)
class BitFriction:
    """The model's bit and its wear-flat friction (docs/physics.md §A.4; paper eq. 18)."""

    bit: BitParams
    wf_n: float  # W_f = σ a l # [N]
    tf_nm: float  # T_f = ½ μ γ a W_f # [N·m]

    @property
    def radius_m(self) -> float:
        return self.bit.radius_m


@dataclass(frozen=True)
class LogChannels:
    """The log's channels over all its samples as the calibration reads them (WOB on the model's bit)."""

    full: DrillingLog  # the log completed for the rig-state rules (io.fallbacks)
    states: np.ndarray  # rig state per sample
    drilling: np.ndarray  # states == DRILLING
    time_s: np.ndarray  # [s]
    depth_m: np.ndarray  # hole depth, else bit depth # [m]
    rop_m_per_s: np.ndarray  # the log's ROP, else depth progress # [m/s]
    wob_raw_n: np.ndarray  # on the log's bit # [N]
    wob_n: np.ndarray  # on the model's bit # [N]
    omega_rad_per_s: np.ndarray  # [rad/s]
    torque_nm: np.ndarray | None  # surface torque # [N·m]
    scale: np.ndarray  # a_model / a_log per sample (1: the log as is)
    diam_in: np.ndarray  # the log's bit per sample # [in]
    diam_src: str  # where the log's bit came from ("": nowhere)


@dataclass(frozen=True)
class Samples:
    """The usable on-bottom samples (one pass per depth), in time order: ``index`` into the log."""

    index: np.ndarray
    time_s: np.ndarray  # [s]
    depth_m: np.ndarray  # [m]
    wob_n: np.ndarray  # on the model's bit # [N]
    omega_rad_per_s: np.ndarray  # [rad/s]
    rop_m_per_s: np.ndarray  # [m/s]
    scale: np.ndarray  # a_model / a_log
    steady: np.ndarray
    n_setbacks: int
    n_redrilled: int


def one_pass_per_depth(depth_m: np.ndarray, setback_m: float, passes: str) -> np.ndarray:
    """Which samples (in time order) to keep so that each depth holds one pass (module docstring): a pass ends where
    the depth steps back by more than ``setback_m`` from one sample to the next, and covers the depths from its
    shallowest to its deepest sample; ``"last"`` drops a sample at a depth a later pass covers, ``"first"`` one at a
    depth an earlier pass covered."""
    keep = np.ones(depth_m.size, dtype=bool)
    if passes == "all" or depth_m.size < 2:
        return keep
    pass_id = np.r_[0, np.cumsum(np.diff(depth_m) < -setback_m)]
    n = int(pass_id[-1]) + 1
    lo = np.array([depth_m[pass_id == q].min() for q in range(n)])
    hi = np.array([depth_m[pass_id == q].max() for q in range(n)])
    for q in range(n):
        others = range(q + 1, n) if passes == "last" else range(q)
        m = pass_id == q
        for r in others:
            keep[m & (depth_m >= lo[r]) & (depth_m <= hi[r])] = False
    return keep


def _steady_mask(t: np.ndarray, ch: LogChannels, settle_s: float, wtol: float, rtol: float) -> np.ndarray:
    """On bottom for ≥ settle_s (a run of drilling samples without a gap over 3 sampling intervals) and WOB / RPM
    within the tolerances of both neighbours (log index); ``t`` is the log's clock, or its depth (depth-indexed)."""
    n = t.size
    drilling = ch.drilling
    dt = float(np.median(np.diff(t))) if n > 1 else 1.0
    brk = np.ones(n, dtype=bool)
    brk[1:] = ~drilling[:-1] | (np.diff(t) > 3.0 * dt)
    run_start = np.maximum.accumulate(np.where(brk, np.arange(n), 0))
    settled = drilling & (t - t[run_start] >= settle_s)

    def near(x: np.ndarray, tol: float) -> np.ndarray:
        prev = np.r_[np.nan, x[:-1]]
        nxt = np.r_[x[1:], np.nan]
        with np.errstate(invalid="ignore", divide="ignore"):
            return (np.abs(prev / x - 1.0) <= tol) & (np.abs(nxt / x - 1.0) <= tol)

    return settled & near(ch.wob_n, wtol) & near(ch.omega_rad_per_s, rtol)


def _rig_states(
    log: DrillingLog, full: DrillingLog, opts: CalibrationOptions, notes: list[str]
) -> np.ndarray:
    """The rig state per sample: all drilling on a depth-indexed log; the rules where the log has no codes or
    ``rig_source="rules"``; else the codes, cross-checked against the rules (the rules where they disagree and
    ``rig_source="auto"``)."""
    r, rig_source = opts.rules, opts.rig_source
    codes = log.get("rig_state")
    if log.index == "depth":
        notes.append(
            "depth-indexed log (no clock): every row is drilled depth, so rig states, the on-bottom settle time "
            f"({opts.settle_s:g} s) and ROP from depth progress are skipped; steadiness is judged against the "
            "neighbouring depth rows, ROP is the log's channel"
        )
        return np.full(log.n_samples, int(RigState.DRILLING), dtype=np.int8)
    if rig_source == "rules" or (rig_source == "auto" and (codes is None or not np.any(np.isfinite(codes)))):
        return classify_by_rules(full, r)
    states = rig_state(log, source=rig_source, rules=r)
    by_rules = classify_by_rules(full, r)
    hd_, bd_ = full.get("hole_depth"), full.get("bit_depth")
    off_m = hd_ - bd_ if hd_ is not None and bd_ is not None else None
    _, code_note = rig_codes_check(states, by_rules, off_m)
    if code_note and rig_source == "auto":
        notes.append(f"warning: {code_note}; the rules used instead (rig_source='codes' forces the codes)")
        return by_rules
    if code_note:
        notes.append(f"warning: {code_note} (rig_source='codes' given: kept)")
    return states


def _depth_and_rop(log: DrillingLog, full: DrillingLog, notes: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """The depth (hole depth, else bit depth) and the ROP (the log's channel, else hole-depth progress)."""
    src = log.source or "log"
    depth = full.get("hole_depth")
    if depth is None:
        depth = full.get("bit_depth")
    if depth is None:
        raise ValueError(
            f"{src}: a formation profile needs hole_depth, bit_depth or block_position with hook load"
        )
    depth = np.asarray(depth, dtype=np.float64)
    rop = log.get("rop")
    if rop is None or not np.any(np.isfinite(rop)):
        if log.index == "depth":
            raise ValueError(
                f"{src}: a depth-indexed log needs its rop channel (no clock for depth progress)"
            )
        rop = _centred_rate(log.time_s, depth, 120.0)
        notes.append("ROP from hole-depth progress over a centred 120 s window (the log has no ROP channel)")
    return depth, rop


def read_channels(
    log: DrillingLog, opts: CalibrationOptions, model_radius_m: float, notes: list[str]
) -> LogChannels:
    """The log's channels on the model's bit of radius ``model_radius_m`` (WOB × a_model/a_log).

    Raises:
        ValueError: WOB or RPM missing, a frozen log, no depth, no ROP on a depth-indexed log.
    """
    src = log.source or "log"
    full, fallback_notes = complete_for_rules(log, opts.rules)
    notes.extend(fallback_notes)
    missing = [c for c in ("wob", "rpm") if full.get(c) is None or not np.any(np.isfinite(full[c]))]
    if missing:
        from drill_env.io.measurements import _why_unusable

        why = "; ".join(_why_unusable(log, c) for c in missing)
        raise ValueError(
            f"{src}: a formation profile needs {missing}: {why} (WOB may be derived from hook load with hole and "
            "bit depth; and rop or a depth channel)"
        )
    states = _rig_states(log, full, opts, notes)
    frozen = frozen_log(log)
    if frozen:
        raise ValueError(f"{src}: {frozen}; no formation profile can be fitted")
    notes.extend(f"warning: {w}" for w in (*log.quality.warnings, *log.quality.unit_warnings))
    depth, rop = _depth_and_rop(log, full, notes)
    diam_in, diam_src = diameter_at(depth, opts.hole_sizes(log), log.get("hole_diameter"))
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(np.isfinite(diam_in), model_radius_m / (0.5 * diam_in * IN_M), np.nan)
    if not diam_src:
        scale = np.ones(log.n_samples)
    wob_raw = np.asarray(full["wob"], dtype=np.float64)
    return LogChannels(
        full=full,
        states=states,
        drilling=states == RigState.DRILLING,
        time_s=log.time_s,
        depth_m=depth,
        rop_m_per_s=rop,
        wob_raw_n=wob_raw,
        wob_n=wob_raw * scale,
        omega_rad_per_s=np.asarray(full["rpm"], dtype=np.float64),
        torque_nm=full.get("torque"),
        scale=scale,
        diam_in=diam_in,
        diam_src=diam_src,
    )


def _usable(ch: LogChannels, bf: BitFriction, opts: CalibrationOptions) -> np.ndarray:
    """Drilling samples with finite WOB, RPM, ROP and depth, ROP over 0.5 m/h, WOB over W_f and the bit rotating."""
    with np.errstate(invalid="ignore"):
        return (
            ch.drilling
            & np.isfinite(ch.wob_n)
            & np.isfinite(ch.omega_rad_per_s)
            & np.isfinite(ch.rop_m_per_s)
            & np.isfinite(ch.depth_m)
            & (ch.rop_m_per_s > 0.5 / M_PER_H)
            & (ch.wob_n > bf.wf_n)
            & (ch.omega_rad_per_s > opts.rules.rotation_threshold_rad_per_s)
        )


def _one_pass(
    depth_m: np.ndarray, i: np.ndarray, opts: CalibrationOptions, notes: list[str]
) -> tuple[np.ndarray, int, int]:
    """The usable samples ``i`` left after one pass per depth, the setbacks found and the samples left out."""
    if not i.size:
        return i, 0, 0
    d_ok = depth_m[i]
    back = np.flatnonzero(np.diff(d_ok) < -opts.setback_m)
    n_setbacks = int(back.size)
    keep = one_pass_per_depth(d_ok, opts.setback_m, opts.passes)
    n_redrilled = int(np.sum(~keep))
    if n_setbacks:
        j = int(back[0])
        what = (
            f"the {opts.passes} pass at each depth kept, {n_redrilled} on-bottom samples of the others left out"
            if opts.passes != "all"
            else "the passes mixed in the layers drilled twice (passes='all')"
        )
        notes.append(
            f"the depth steps back {n_setbacks} time(s) (first: {d_ok[j]:.1f} -> {d_ok[j + 1]:.1f} m, a plug-back "
            f"and sidetrack or a re-drill): {what}"
        )
    return i[keep], n_setbacks, n_redrilled


def _why_excluded(log: DrillingLog, ch: LogChannels, bf: BitFriction, r: RigStateRules) -> str:
    """Which condition removed the drilling samples, with the reader's reason for a channel missing there."""
    drilling, wob, omega, rop, wf = ch.drilling, ch.wob_n, ch.omega_rad_per_s, ch.rop_m_per_s, bf.wf_n
    n = int(drilling.sum())
    parts = [f"{n} drilling samples"]
    with np.errstate(invalid="ignore"):
        for name, bad, what in (
            ("wob", ~np.isfinite(wob), "no WOB"),
            ("wob", np.isfinite(wob) & (wob <= wf), f"WOB <= W_f = {wf:.0f} N"),
            ("rpm", ~np.isfinite(omega) | (omega <= r.rotation_threshold_rad_per_s), "not rotating"),
            ("rop", ~np.isfinite(rop) | (rop <= 0.5 / M_PER_H), "ROP missing or < 0.5 m/h"),
        ):
            k = int(np.sum(drilling & bad))
            if k:
                q = log.quality.channels.get(name)
                extra = ""
                if q is not None and what.startswith("no") and q.n_out_of_range:
                    extra = f" ({q.n_out_of_range} cells of {name} out of its plausible range {q.valid_range}: the unit?)"
                parts.append(f"{k} with {what}{extra}")
    return "; ".join(parts)


def _too_few(log: DrillingLog, ch: LogChannels, bf: BitFriction, opts: CalibrationOptions, n_usable: int,
             n_steady: int) -> ValueError:  # fmt: skip
    """The error for fewer than 10 usable or steady samples, naming the reason."""
    src = log.source or "log"
    wf = bf.wf_n
    wd = ch.wob_n[ch.drilling & np.isfinite(ch.wob_n)]
    if wd.size and not np.any(wd > wf):
        src_w = "derived from hook load" if log.get("wob") is None else "the log's"
        return ValueError(
            f"{src}: WOB ({src_w}, on the model's bit) never exceeds the bit's wear-flat friction W_f = "
            f"{wf / 1e3:.1f} kN on the {int(ch.drilling.sum())} drilling samples (median {np.median(wd) / 1e3:.2f} kN, "
            f"max {np.max(wd) / 1e3:.2f} kN): the model's bit would not cut; a light string or a WOB reference "
            "that is off (wob channel, hook-load tare, log_bit_diameter_in)"
        )
    return ValueError(
        f"{src}: {n_usable} usable on-bottom samples ({_why_excluded(log, ch, bf, opts.rules)}), "
        f"{n_steady} of them steady (on bottom >= {opts.settle_s:g} s, WOB and RPM within {opts.steady_wob_tol:g} / "
        f"{opts.steady_rpm_tol:g} of their neighbours); a formation profile needs at least 10 of each"
    )


def select_samples(log: DrillingLog, ch: LogChannels, bf: BitFriction, opts: CalibrationOptions,
                   notes: list[str]) -> Samples:  # fmt: skip
    """The usable on-bottom samples, one pass per depth, and which of them are steady (module docstring).

    Raises:
        ValueError: fewer than 10 usable or 10 steady samples, or no depth progress over them.
    """
    src = log.source or "log"
    ok = _usable(ch, bf, opts)
    if log.index == "depth":
        steady_log = _steady_mask(ch.depth_m, ch, 0.0, opts.steady_wob_tol, opts.steady_rpm_tol)
    else:
        steady_log = _steady_mask(ch.time_s, ch, opts.settle_s, opts.steady_wob_tol, opts.steady_rpm_tol)
    rpm_note = rpm_unit_hint(ch.omega_rad_per_s, ch.drilling)
    if rpm_note:
        notes.append(f"warning: {rpm_note}")
    if log.index != "depth":
        _, rop_note = rop_progress_check(ch.time_s, ch.depth_m, log.get("rop"), ch.drilling)
        if rop_note:
            notes.append(f"warning: {rop_note}")
    i, n_setbacks, n_redrilled = _one_pass(ch.depth_m, np.flatnonzero(ok), opts, notes)
    n_steady = int(np.sum(steady_log[i]))
    if i.size < 10 or n_steady < 10:
        raise _too_few(log, ch, bf, opts, int(i.size), n_steady)
    D = ch.depth_m[i]
    if float(D.max() - D.min()) < max(opts.layer_m, 0.5):
        raise ValueError(
            f"{src}: the usable on-bottom samples span {float(D.max() - D.min()):.2f} m of depth (layer_m "
            f"{opts.layer_m:g} m): no depth progress to build a formation profile on (a frozen depth channel?)"
        )
    if ch.diam_src:
        _bit_size_note(ch.diam_in[i], bf.radius_m, ch.diam_src, notes)
    return Samples(
        index=i,
        time_s=ch.time_s[i],
        depth_m=D,
        wob_n=ch.wob_n[i],
        omega_rad_per_s=ch.omega_rad_per_s[i],
        rop_m_per_s=ch.rop_m_per_s[i],
        scale=ch.scale[i],
        steady=steady_log[i],
        n_setbacks=n_setbacks,
        n_redrilled=n_redrilled,
    )


def _bit_size_note(diam_in: np.ndarray, a_model: float, diam_src: str, notes: list[str]) -> None:
    """Say how the log's bit sizes ``diam_in`` (at the usable samples) were mapped onto the model's bit."""
    sizes_seen = np.unique(np.round(diam_in, 3))
    per = "; ".join(
        f"{dia:g} in (x{a_model / (0.5 * dia * IN_M):.3f}) on {int(np.sum(np.round(diam_in, 3) == dia))} samples"
        for dia in sizes_seen
    )
    notes.append(
        f"the log's bit from {diam_src}: WOB mapped (and torque) onto the model's {2 * a_model / IN_M:.2f} in bit "
        f"per unit radius (WOB x a_model/a_log, torque x its square): {per}"
    )
