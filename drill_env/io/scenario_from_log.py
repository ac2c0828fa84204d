"""A formation profile ε(depth) and an operating envelope from a real log, for a scenario built from a real well.

**The law.** For each on-bottom sample with WOB W, rotary speed Ω and ROP V (the log's ROP channel, else its
hole-depth progress), the intrinsic specific energy that makes the model's steady drilling state with W and Ω
imposed (docs/physics.md §A.4 (ii); paper eqs. 18–19: W = ζ ε a d + σ a l, V = Ω d / 2π) produce V is, with the
wear-flat friction W_f = σ a l of the RGD law carrying part of the WOB,

    ε_W = (W − W_f) Ω / (2π ζ a V).

The torque gives a second estimate, Teale's rotary MSE with the friction torque T_f = ½ μ γ a W_f removed,
ε_T = (T − T_f) Ω / (π a² V); both are returned, ε_W defines the profile (it is what reproduces ROP from WOB and
RPM; surface torque also carries the string's friction). Teale's full MSE = W/(π a²) + Ω T/(π a² V) is returned for
reference. ``log_bit_diameter_in`` maps a log drilled with another bit onto the model's bit by WOB per unit bit
radius: W_c = ζ ε a d and W_f = σ a l are both ∝ a, so W·a_model/a_log gives the same ε, depth of cut and ROP.

**Steady samples.** The model's steady state is compared with the samples where the log is in a steady state:
on bottom for at least ``settle_s`` (the tag-bottom transient, and the averaging of the log's ROP channel), and WOB
and RPM within ``steady_wob_tol`` / ``steady_rpm_tol`` of both neighbouring samples. The profile is fitted on steady
samples only; the check is reported on steady samples (``within_10pct_test``) and on all on-bottom samples
(``within_10pct_test_all``).

**One hole, one pass per depth.** Where the log's depth steps back by more than ``setback_m`` between two usable
on-bottom samples (a plug-back and sidetrack, or an interval drilled again after a trip) the depths drilled again
hold two passes: another hole, or cement, maybe another bit, at other WOB and ROP. A formation profile is one hole's,
so ``passes="last"`` (default) keeps, at each depth, the samples of the last pass that drilled it (the hole that goes
on to TD), ``"first"`` those of the first, ``"all"`` mixes them; the samples left out are counted in the notes. (On
the Volve F-9 A log the hole depth steps back from 995.7 m to 967.4 m after 27 h and the 28 m are drilled again 70 h
later at a quarter of the WOB: mixing the passes put one layer median on two regimes.)

**The profile and the hold-out.** ε is the median ε_W of the fitting samples per depth layer of ``layer_m``
(layers without a fitting sample: linear interpolation between their neighbours), clipped to the model's range
[1, 400] MPa (samples that need more are counted: the model's bit at the log's WOB drills them faster than the log,
whatever ε). Per-sample ε_W would reproduce every sample exactly, by construction; the per-layer median does not,
and it is tested on samples it was not fitted to, by two-fold cross-validation (every sample is held out once, its
prediction comes from the profile fitted on the other fold):

* ``holdout="alternate"`` (default): within each layer the steady samples alternate between the folds in time
  order. This is the question a scenario answers: does one ε per layer, fitted on the log, give the log's ROP at
  the log's WOB and RPM on samples of that layer it has not seen?
* ``holdout="depth_blocks"``: the folds are interleaved depth blocks of ``holdout_block_m``; the held-out samples
  lie at depths no fitting sample came from (their ε is interpolated from the neighbouring blocks): the profile's
  skill at predicting the rock a block away. Stricter.

The scenario's formation (:func:`scenario_from_log`) is the profile fitted on all steady samples; its in-sample
figure (``within_10pct_fit``) is given for comparison and is not a test.

:func:`scenario_from_log` wraps the profile in a :class:`drill_env.envs.config.Scenario` (imported on use, so that
this module does not import the environment). The log's WOB/RPM schedule per layer (:meth:`LogCalibration.schedule`)
is what :mod:`drill_env.envs.log_schedule` replays through the env.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.io.calibration_fit import (
    CrossValidation,
    Energies,
    cross_validate,
    diagnostic_notes,
    energies,
    steady_rop,
)
from drill_env.io.calibration_result import LogCalibration
from drill_env.io.calibration_steps import (
    HOLDOUTS,
    PASSES,
    TORQUE_CORRECTIONS,
    BitFriction,
    CalibrationOptions,
    LogChannels,
    Samples,
    one_pass_per_depth,
    read_channels,
    select_samples,
)
from drill_env.io.calibration_torque import string_torque, survey_arg
from drill_env.io.holesize import IN_M, HoleSizes
from drill_env.io.log import DrillingLog
from drill_env.io.rigrules import RigStateRules
from drill_env.params._validate import positive
from drill_env.params.lumped import BitParams
from drill_env.physics.bitrock import wear_flat_friction
from drill_env.physics.formation import Formation, Layer
from drill_env.scenario import register_loader

__all__ = [
    "HOLDOUTS",
    "PASSES",
    "TORQUE_CORRECTIONS",
    "LogCalibration",
    "calibrate_formation",
    "one_pass_per_depth",
    "scenario_from_log",
    "steady_rop",
]


def calibrate_formation(
    log: DrillingLog,
    *,
    bit: BitParams | None = None,
    layer_m: float = 1.0,
    holdout: str = "alternate",
    holdout_block_m: float = 1.0,
    settle_s: float = 90.0,
    steady_wob_tol: float = 0.10,
    steady_rpm_tol: float = 0.05,
    log_bit_diameter_in: float | str | Sequence[Any] | HoleSizes | None = None,
    passes: str = "last",
    setback_m: float = 1.0,
    rig_source: str = "auto",
    rules: RigStateRules | None = None,
    torque_correction: str = "auto",
    survey: Any = None,
    friction_factor: float = 0.25,
    tare_window_s: float = 3600.0,
) -> LogCalibration:
    """ε(depth) from the log's on-bottom WOB, RPM and ROP, with its held-out check (module docstring).

    Args:
        log: the log (needs WOB, or hook load and depths to derive it; RPM; ROP or a depth channel).
        bit: the model's bit (ζ, a, σ, l, μ, γ); default :class:`BitParams` (Table 2, 8.5").
        layer_m: layer thickness of the profile, in [0.1, 100] m. # [m]
        holdout: ``"alternate"`` or ``"depth_blocks"``.
        holdout_block_m: depth block of ``holdout="depth_blocks"``, in [0.1, 1000] m. # [m]
        settle_s: time on bottom before a sample counts as steady, in [0, 3600] s (not used on a depth-indexed
            log: it has no clock, every row is drilled depth). # [s]
        steady_wob_tol, steady_rpm_tol: relative change to the neighbouring samples still steady, in [0, 10].
        log_bit_diameter_in: the log's bit: a diameter, or sizes by depth (``"12.25,8.5@883"``: 12¼ in from the
            start, 8½ in from 883 m; :mod:`drill_env.io.holesize`), each in [2, 40] in; WOB and torque are mapped
            onto the model's bit per unit bit radius (WOB ∝ a, torque ∝ a²). None: the mapping's ``[well]
            bit_diameter_in``, else the log's ``hole_diameter`` channel, else the log as is. # [in]
        passes: ``"last"``, ``"first"`` or ``"all"``: which pass of depths drilled twice to keep (module docstring).
        setback_m: a step back of the depth by more than this between two usable samples starts a new pass, in
            [0.1, 1000] m. # [m]
        rig_source, rules: on-bottom detection as in the replay.
        torque_correction: how the string's rotating torque is taken out of the surface torque
            (:mod:`drill_env.io.bit_torque`): ``"auto"`` (the off-bottom rotating tare where the log has one, plus
            torque & drag's WOB-dependent part when ``survey`` is given, or all of torque & drag where no tare),
            ``"tare"``, ``"torque_drag"`` (needs ``survey``) or ``"none"`` (surface torque as the bit's).
        survey: the well path for torque & drag: a Trajectory, a survey CSV (md, inc[, azi]) or ``"log"`` (the
            log's own ``tvd`` channel); None: no torque & drag.
        friction_factor: wellbore friction factor of torque & drag, in [0, 1].
        tare_window_s: off-bottom readings within this time of a sample count for its tare, in [60, 86400] s. # [s]

    Raises:
        ValueError: a bad option, a missing channel or too few usable on-bottom samples, naming the reason.
    """
    opts = CalibrationOptions(
        bit=bit or BitParams(),
        rules=rules or RigStateRules(),
        layer_m=layer_m,
        holdout=holdout,
        holdout_block_m=holdout_block_m,
        settle_s=settle_s,
        steady_wob_tol=steady_wob_tol,
        steady_rpm_tol=steady_rpm_tol,
        log_bit_diameter_in=log_bit_diameter_in,
        passes=passes,
        setback_m=setback_m,
        rig_source=rig_source,
        torque_correction=torque_correction,
        survey=survey,
        friction_factor=friction_factor,
        tare_window_s=tare_window_s,
    )
    return _calibrate(log, opts)


def _calibrate(log: DrillingLog, opts: CalibrationOptions) -> LogCalibration:
    """The steps of :func:`calibrate_formation` (:mod:`drill_env.io.calibration_steps`), in order."""
    b = opts.bit
    wf, tf, _ = wear_flat_friction(b.contact_strength_pa, b.radius_m, b.wear_flat_m, b.friction_mu, b.gamma)
    bf = BitFriction(b, wf, tf)
    notes: list[str] = []
    ch = read_channels(log, opts, b.radius_m, notes)
    s = select_samples(log, ch, bf, opts, notes)
    tq_surf, tq_string, tq_how = string_torque(log, ch, s, opts, survey_arg(opts.survey, log, notes), notes)
    e = energies(s, bf, tq_surf, tq_string, tq_how)
    cv = cross_validate(s, e.eps_wob_pa, bf, opts, log.source or "log")
    above, n_low_torque = diagnostic_notes(s, e, cv, bf, notes)
    return _result(log, opts, ch, s, e, cv, (above, n_low_torque), notes)


def _result(log: DrillingLog, opts: CalibrationOptions, ch: LogChannels, s: Samples, e: Energies,
            cv: CrossValidation, counts: tuple[int, int],
            notes: list[str]) -> LogCalibration:  # fmt: skip
    """The :class:`LogCalibration` of the steps' records."""
    st, V, a_model = s.steady, s.rop_m_per_s, opts.bit.radius_m
    rel_held = np.abs(cv.rop_heldout_m_per_s / V - 1.0)
    rel_fit = np.abs(cv.rop_model_m_per_s / V - 1.0)
    layers = tuple(
        Layer(float(j * opts.layer_m), float(eps), opts.bit.friction_mu, f"log{j}")
        for j, eps in enumerate(cv.profile_pa)
    )
    W, Om = s.wob_n, s.omega_rad_per_s
    env = {
        "wob_n": (float(np.percentile(W[st], 5)), float(np.percentile(W[st], 95))),
        "rpm_rad_per_s": (float(np.percentile(Om[st], 5)), float(np.percentile(Om[st], 95))),
    }
    return LogCalibration(
        formation=Formation(layers),
        depth0_m=cv.depth0_m,
        layer_m=float(opts.layer_m),
        time_s=s.time_s,
        depth_m=s.depth_m,
        wob_n=s.wob_n,
        rpm_rad_per_s=s.omega_rad_per_s,
        rop_m_per_s=V,
        steady=st,
        eps_wob_pa=e.eps_wob_pa,
        eps_torque_pa=e.eps_torque_pa,
        mse_teale_pa=e.mse_teale_pa,
        n_above_range=counts[0],
        fold=cv.fold,
        rop_heldout_m_per_s=cv.rop_heldout_m_per_s,
        within_10pct_test=float(np.mean(rel_held[st] < 0.1)),
        within_10pct_test_all=float(np.mean(rel_held < 0.1)),
        rop_model_m_per_s=cv.rop_model_m_per_s,
        within_10pct_fit=float(np.mean(rel_fit[st] < 0.1)),
        holdout=opts.holdout,
        holdout_block_m=float(opts.holdout_block_m),
        wob_scale=float(np.median(s.scale)),
        passes=opts.passes,
        n_redrilled=s.n_redrilled,
        n_setbacks=s.n_setbacks,
        envelope=env,
        notes=tuple(notes),
        wob_scale_per_sample=s.scale,
        bit_diameter_in=ch.diam_in[s.index] if ch.diam_src else np.full(s.index.size, 2 * a_model / IN_M),
        torque_surface_nm=e.torque_surface_nm,
        torque_string_nm=e.torque_string_nm,
        torque_correction=e.torque_correction,
        depth_indexed=log.index == "depth",
        n_torque_below_friction=counts[1],
    )


def scenario_from_log(
    log: DrillingLog | str | Path, mapping: Any = None, *, name: str | None = None, **kwargs: Any
) -> tuple[Any, LogCalibration]:
    """A :class:`drill_env.scenario.Scenario` with the log's formation profile, and the calibration.

    The scenario's ``duration_s`` is the time the log spent drilling the interval (its usable on-bottom samples
    times the median sampling interval; a depth-indexed log: its drilling time rebuilt from its ROP), within
    [60 s, 7 days].

    Args:
        log: a :class:`DrillingLog` or a data file (read with ``mapping``).
        mapping: the mapping when ``log`` is a path.
        name: scenario name (default ``"log:<file stem>"``).
        **kwargs: :func:`calibrate_formation` options.
    """
    from drill_env.io.loader import load_log
    from drill_env.scenario import Scenario

    lg = log if isinstance(log, DrillingLog) else load_log(log, mapping)
    cal = calibrate_formation(lg, **kwargs)
    stem = Path(lg.source).stem or "log"
    if lg.index == "depth":  # the drilling time rebuilt from the log's ROP (drill_env.io.depthindex)
        duration = float(np.clip(lg.duration_s, 60.0, 7 * 86400.0))
    else:
        dt = float(np.median(np.diff(lg.time_s))) if lg.n_samples > 1 else 1.0
        duration = float(np.clip(cal.steady.size * dt, 60.0, 7 * 86400.0))
    positive("scenario_from_log", "duration_s", duration, "s")
    return Scenario(name=name or f"log:{stem}", formation=cal.formation, duration_s=duration), cal


def _scenario_of_log(log: DrillingLog | str | Path, mapping: Any = None, **kwargs: Any) -> Any:
    return scenario_from_log(log, mapping, **kwargs)[0]


register_loader("log", _scenario_of_log)  # Scenario.from_log
