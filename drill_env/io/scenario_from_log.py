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

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.io.bit_torque import load_survey, rotating_tare, string_torque_td, survey_from_tvd
from drill_env.io.fallbacks import complete_for_rules
from drill_env.io.holesize import IN_M, HoleSizes, diameter_at, parse_hole_sizes
from drill_env.io.log import DrillingLog
from drill_env.io.rigrules import RigStateRules, _centred_rate, classify_by_rules
from drill_env.io.rigstate import RigState, rig_state
from drill_env.io.sanity import frozen_log, rig_codes_check, rop_progress_check, rpm_unit_hint
from drill_env.params._validate import check_range, positive
from drill_env.params.lumped import BitParams
from drill_env.physics.bitrock import wear_flat_friction
from drill_env.physics.formation import EPS_MAX_PA, EPS_MIN_PA, Formation, Layer
from drill_env.scenario import register_loader
from drill_env.units import M_PER_H

__all__ = [
    "HOLDOUTS",
    "PASSES",
    "TORQUE_CORRECTIONS",
    "LogCalibration",
    "calibrate_formation",
    "scenario_from_log",
    "steady_rop",
]

HOLDOUTS = ("alternate", "depth_blocks")
PASSES = ("last", "first", "all")
TORQUE_CORRECTIONS = ("auto", "tare", "torque_drag", "none")


@dataclass(frozen=True)
class LogCalibration:
    """A formation profile from a log and how well the model's steady state reproduces the log with it.

    Attributes:
        formation: layers of ``layer_m`` from the first on-bottom depth (``depth0_m``), fitted on all steady samples.
        depth0_m: depth of the section start (the formation's 0 m). # [m]
        layer_m: layer thickness. # [m]
        time_s, depth_m, wob_n, rpm_rad_per_s, rop_m_per_s: the usable on-bottom samples (the log's own schedule;
            WOB mapped to the model's bit when ``wob_scale`` ≠ 1).
        steady: the samples in a steady state (module docstring).
        eps_wob_pa, eps_torque_pa, mse_teale_pa: per-sample ε_W, ε_T and Teale's MSE (NaN without torque). # [Pa]
        fold: the cross-validation fold of each sample (0 or 1).
        rop_heldout_m_per_s: the model's steady ROP at each sample's WOB and RPM with the profile fitted on the other
            fold (the held-out prediction). # [m/s]
        rop_model_m_per_s: the same with the scenario's profile (fitted on all steady samples; in-sample). # [m/s]
        within_10pct_test: share of steady samples whose held-out prediction is within 10 % of the log's ROP.
        within_10pct_test_all: the same over all usable on-bottom samples (transients included).
        within_10pct_fit: share of steady samples within 10 % with the scenario's profile (in-sample, not a test).
        holdout: ``"alternate"`` or ``"depth_blocks"`` (module docstring); holdout_block_m: block of the latter.
        wob_scale: median of a_model / a_log applied to the log's WOB (1: the log's WOB as is);
            ``wob_scale_per_sample`` and ``bit_diameter_in`` per sample (the log's bit by depth).
        n_above_range: steady samples whose ε_W exceeds the model's 400 MPa.
        passes: which pass of re-drilled depths was kept (module docstring); n_redrilled: on-bottom samples left
            out for it; n_setbacks: setbacks of the depth found.
        envelope: 5th–95th percentiles of WOB [N] and RPM [rad/s] on bottom (WOB on the model's bit).
        notes: what was assumed, derived or dropped.
        torque_surface_nm, torque_string_nm: the log's surface torque and the string's rotating torque taken out
            of it (NaN: none), on the log's bit; ``torque_correction`` says how (``"tare"``, ``"torque_drag"``,
            ``"tare+torque_drag"``, ``"none"``). # [N·m]
        n_torque_below_friction: steady samples whose bit torque is below the bit's friction torque at their WOB
            (2T/(aW) < μγ): WOB not on the bit, or torque not from it (a motor).
        depth_indexed: the log is depth-indexed (no clock; module docstring of :mod:`drill_env.io.log`).
    """

    formation: Formation
    depth0_m: float  # [m]
    layer_m: float  # [m]
    time_s: np.ndarray
    depth_m: np.ndarray
    wob_n: np.ndarray
    rpm_rad_per_s: np.ndarray
    rop_m_per_s: np.ndarray
    steady: np.ndarray
    eps_wob_pa: np.ndarray
    eps_torque_pa: np.ndarray
    mse_teale_pa: np.ndarray
    fold: np.ndarray
    rop_heldout_m_per_s: np.ndarray
    rop_model_m_per_s: np.ndarray
    within_10pct_test: float
    within_10pct_test_all: float
    within_10pct_fit: float
    holdout: str = "alternate"
    holdout_block_m: float = 1.0  # [m]
    wob_scale: float = 1.0
    n_above_range: int = 0
    passes: str = "last"
    n_redrilled: int = 0
    n_setbacks: int = 0
    envelope: dict[str, tuple[float, float]] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    wob_scale_per_sample: np.ndarray | None = None
    bit_diameter_in: np.ndarray | None = None
    torque_surface_nm: np.ndarray | None = None
    torque_string_nm: np.ndarray | None = None
    torque_correction: str = "none"
    depth_indexed: bool = False
    n_torque_below_friction: int = 0

    def corr_heldout(self) -> float:
        """Pearson correlation of the held-out model ROP and the log's ROP over the steady samples."""
        s = self.steady
        a, b = self.rop_heldout_m_per_s[s], self.rop_m_per_s[s]
        if a.size < 3 or np.std(a) == 0.0 or np.std(b) == 0.0:
            return float("nan")
        return float(np.corrcoef(a, b)[0, 1])

    def schedule(self) -> dict[str, np.ndarray]:
        """The log's WOB/RPM schedule and ROP per layer (medians of the steady samples; layers without one left out):
        ``depth_m`` (layer top below the section start), ``wob_n``, ``rpm``, ``rop_m_per_h``."""
        k = self._layer_index()
        rows = []
        for j in np.unique(k[self.steady]):
            m = self.steady & (k == j)
            rows.append(
                (
                    j * self.layer_m,
                    np.median(self.wob_n[m]),
                    np.median(self.rpm_rad_per_s[m]) * 60.0 / (2.0 * math.pi),
                    np.median(self.rop_m_per_s[m]) * M_PER_H,
                )
            )
        a = np.array(rows, dtype=np.float64).reshape(-1, 4)
        return {"depth_m": a[:, 0], "wob_n": a[:, 1], "rpm": a[:, 2], "rop_m_per_h": a[:, 3]}

    def _layer_index(self) -> np.ndarray:
        return ((self.depth_m - self.depth0_m) // self.layer_m).astype(np.int64)

    def _torque_removed(self) -> tuple[float | None, float | None]:
        """Median string torque taken out [kN·m] and its share of the median surface torque [%], steady samples."""
        if self.torque_string_nm is None or self.torque_surface_nm is None:
            return None, None
        m = self.steady & np.isfinite(self.torque_string_nm) & np.isfinite(self.torque_surface_nm)
        if not m.any():
            return None, None
        out = float(np.median(self.torque_string_nm[m]))
        return out / 1e3, 100.0 * out / max(float(np.median(self.torque_surface_nm[m])), 1e-9)

    def residual_structure(self, by: str, edges: Sequence[float]) -> list[dict[str, Any]]:
        """The held-out check per bin of ``by`` (``"depth_m"``, ``"rpm"`` in rev/min, ``"wob_kn"`` on the log's bit):
        steady samples, share within 10 %, median signed error of the held-out ROP [%], median ε_W [MPa], WOB on the
        log's bit [kN], RPM and the log's ROP [m/h]."""
        x_rpm = self.rpm_rad_per_s * 60.0 / (2.0 * math.pi)
        scale = self.wob_scale_per_sample if self.wob_scale_per_sample is not None else 1.0
        x_wob = self.wob_n / scale / 1e3
        x = {"depth_m": self.depth_m, "rpm": x_rpm, "wob_kn": x_wob}.get(by)
        if x is None:
            raise ValueError(f"residual_structure: by must be depth_m, rpm or wob_kn, got {by!r}")
        err = self.rop_heldout_m_per_s / self.rop_m_per_s - 1.0
        rows = []
        for lo, hi in itertools.pairwise(edges):
            m = self.steady & (x >= lo) & (x < hi)
            if not m.any():
                continue
            rows.append(
                {
                    "lo": float(lo),
                    "hi": float(hi),
                    "n_steady": int(m.sum()),
                    "within_10pct": float(np.mean(np.abs(err[m]) < 0.1)),
                    "median_error_pct": float(100.0 * np.median(err[m])),
                    "eps_median_mpa": float(np.median(self.eps_wob_pa[m]) / 1e6),
                    "n_above_eps_range": int(np.sum(self.eps_wob_pa[m] > EPS_MAX_PA)),
                    "wob_median_kn": float(np.median(x_wob[m])),
                    "rpm_median": float(np.median(x_rpm[m])),
                    "rop_median_m_per_h": float(np.median(self.rop_m_per_s[m]) * M_PER_H),
                }
            )
        return rows

    def summary(self) -> dict[str, Any]:
        """Plain numbers for a report."""
        s = self.steady
        return {
            "n_samples": int(s.size),
            "n_steady": int(s.sum()),
            "n_layers": len(self.formation.layers),
            "layer_m": self.layer_m,
            "depth0_m": self.depth0_m,
            "interval_m": float(self.depth_m.max() - self.depth0_m),
            "holdout": self.holdout,
            "holdout_block_m": self.holdout_block_m if self.holdout == "depth_blocks" else None,
            "wob_scale": self.wob_scale,
            "bit_diameter_in": sorted({round(float(x), 3) for x in self.bit_diameter_in[self.steady]})
            if self.bit_diameter_in is not None
            else [],
            "torque_correction": self.torque_correction,
            "torque_removed_median_knm": self._torque_removed()[0],
            "torque_removed_pct": self._torque_removed()[1],
            "eps_torque_median_mpa": float(np.nanmedian(self.eps_torque_pa[s]) / 1e6)
            if np.any(np.isfinite(self.eps_torque_pa[s]))
            else None,
            "depth_indexed": self.depth_indexed,
            "n_torque_below_friction": self.n_torque_below_friction,
            "eps_median_mpa": float(np.median(self.eps_wob_pa[s]) / 1e6),
            "n_above_eps_range": self.n_above_range,
            "passes": self.passes,
            "n_setbacks": self.n_setbacks,
            "n_redrilled_left_out": self.n_redrilled,
            "within_10pct_test": self.within_10pct_test,
            "within_10pct_test_all": self.within_10pct_test_all,
            "within_10pct_fit": self.within_10pct_fit,
            "corr_rop_test": self.corr_heldout(),
            "envelope": {k: list(v) for k, v in self.envelope.items()},
            "notes": list(self.notes),
        }


def steady_rop(wob_n: Any, omega_rad_per_s: Any, eps_pa: Any, bit: BitParams, wf_n: float) -> np.ndarray:
    """The model's steady ROP with W and Ω imposed (docs/physics.md §A.4 (ii)): V = (W − W_f) Ω / (2π ζ a ε); 0 where
    W ≤ W_f (the bit does not cut). # [m/s]"""
    w = np.asarray(wob_n, dtype=np.float64)
    v = (
        (w - wf_n)
        * np.asarray(omega_rad_per_s)
        / (2.0 * math.pi * bit.zeta * bit.radius_m * np.asarray(eps_pa))
    )
    return np.maximum(v, 0.0)


def _profile(k: np.ndarray, eps: np.ndarray, use: np.ndarray, n_layers: int) -> np.ndarray:
    """Median ε per layer over the samples ``use``; layers without one: linear interpolation over the layer index;
    clipped to the model's range."""
    med = np.full(n_layers, np.nan)
    ks, e = k[use], eps[use]
    order = np.argsort(ks, kind="stable")
    ks, e = ks[order], e[order]
    starts = np.flatnonzero(np.r_[True, ks[1:] != ks[:-1]])
    for a, b in zip(starts, np.r_[starts[1:], ks.size], strict=True):
        med[ks[a]] = np.median(e[a:b])
    have = np.flatnonzero(np.isfinite(med))
    prof = np.interp(np.arange(n_layers), have, med[have])
    return np.clip(prof, EPS_MIN_PA, EPS_MAX_PA)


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


def _steady_mask(
    t: np.ndarray,
    drilling: np.ndarray,
    wob: np.ndarray,
    omega: np.ndarray,
    settle_s: float,
    wtol: float,
    rtol: float,
) -> np.ndarray:
    """On bottom for ≥ settle_s (a run of drilling samples without a gap over 3 sampling intervals) and WOB / RPM
    within the tolerances of both neighbours (log index)."""
    n = t.size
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

    return settled & near(wob, wtol) & near(omega, rtol)


def _sizes_arg(value: Any) -> HoleSizes | None:
    if value is None or isinstance(value, HoleSizes):
        return value
    return parse_hole_sizes(value, "calibrate_formation: log_bit_diameter_in")


def _survey_arg(survey: Any, log: DrillingLog, notes: list[str]) -> Any:
    """A Trajectory from ``survey`` (a Trajectory, a survey CSV path, ``"log"``: the log's TVD channel), or None."""
    if survey is None:
        return None
    from drill_env.physics.trajectory import Trajectory

    if isinstance(survey, Trajectory):
        return survey
    if isinstance(survey, str) and survey == "log":
        tvd = log.get("tvd")
        md = log.get("hole_depth")
        if tvd is None or md is None or not np.any(np.isfinite(tvd)):
            raise ValueError(
                f"{log.source or 'log'}: survey='log' needs the log's tvd and hole_depth channels"
            )
        tr = survey_from_tvd(md, tvd)
        notes.append(
            f"survey from the log's TVD: {tr.md_m.size} stations, inclination up to "
            f"{float(np.max(tr.inclination_deg)):.1f} deg, azimuth unknown (held at 0: turns missed)"
        )
        return tr
    return load_survey(survey)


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
    o = "calibrate_formation"
    b = bit or BitParams()
    r = rules or RigStateRules()
    check_range(o, "layer_m", layer_m, 0.1, 100.0, unit="m")
    check_range(o, "holdout_block_m", holdout_block_m, 0.1, 1000.0, unit="m")
    check_range(o, "settle_s", settle_s, 0.0, 3600.0, unit="s")
    check_range(o, "steady_wob_tol", steady_wob_tol, 0.0, 10.0)
    check_range(o, "steady_rpm_tol", steady_rpm_tol, 0.0, 10.0)
    check_range(o, "setback_m", setback_m, 0.1, 1000.0, unit="m")
    check_range(o, "friction_factor", friction_factor, 0.0, 1.0)
    check_range(o, "tare_window_s", tare_window_s, 60.0, 86400.0, unit="s")
    if holdout not in HOLDOUTS:
        raise ValueError(f"{o}: holdout must be one of {HOLDOUTS}, got {holdout!r}")
    if passes not in PASSES:
        raise ValueError(f"{o}: passes must be one of {PASSES}, got {passes!r}")
    if torque_correction not in TORQUE_CORRECTIONS:
        raise ValueError(
            f"{o}: torque_correction must be one of {TORQUE_CORRECTIONS}, got {torque_correction!r}"
        )
    if torque_correction == "torque_drag" and survey is None:
        raise ValueError(f"{o}: torque_correction='torque_drag' needs a survey (survey=FILE or 'log')")
    sizes = _sizes_arg(log_bit_diameter_in)
    if sizes is None:
        sizes = log.hole_sizes
    a_model = b.radius_m
    src = log.source or "log"
    full, notes = complete_for_rules(log, r)
    missing = [c for c in ("wob", "rpm") if full.get(c) is None or not np.any(np.isfinite(full[c]))]
    if missing:
        from drill_env.io.measurements import _why_unusable

        why = "; ".join(_why_unusable(log, c) for c in missing)
        raise ValueError(
            f"{src}: a formation profile needs {missing}: {why} (WOB may be derived from hook load with hole and "
            "bit depth; and rop or a depth channel)"
        )
    depth_indexed = log.index == "depth"
    codes = log.get("rig_state")
    if depth_indexed:
        states = np.full(log.n_samples, int(RigState.DRILLING), dtype=np.int8)
        notes.append(
            "depth-indexed log (no clock): every row is drilled depth, so rig states, the on-bottom settle time "
            f"({settle_s:g} s) and ROP from depth progress are skipped; steadiness is judged against the "
            "neighbouring depth rows, ROP is the log's channel"
        )
    elif rig_source == "rules" or (
        rig_source == "auto" and (codes is None or not np.any(np.isfinite(codes)))
    ):
        states = classify_by_rules(full, r)
    else:
        states = rig_state(log, source=rig_source, rules=r)
        by_rules = classify_by_rules(full, r)
        hd_, bd_ = full.get("hole_depth"), full.get("bit_depth")
        off_m = hd_ - bd_ if hd_ is not None and bd_ is not None else None
        _, code_note = rig_codes_check(states, by_rules, off_m)
        if code_note and rig_source == "auto":
            states = by_rules
            notes.append(
                f"warning: {code_note}; the rules used instead (rig_source='codes' forces the codes)"
            )
        elif code_note:
            notes.append(f"warning: {code_note} (rig_source='codes' given: kept)")
    frozen = frozen_log(log)
    if frozen:
        raise ValueError(f"{src}: {frozen}; no formation profile can be fitted")
    notes.extend(f"warning: {w}" for w in (*log.quality.warnings, *log.quality.unit_warnings))
    t = log.time_s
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
        if depth_indexed:
            raise ValueError(
                f"{src}: a depth-indexed log needs its rop channel (no clock for depth progress)"
            )
        rop = _centred_rate(t, depth, 120.0)
        notes.append("ROP from hole-depth progress over a centred 120 s window (the log has no ROP channel)")
    diam_in, diam_src = diameter_at(depth, sizes, log.get("hole_diameter"))
    with np.errstate(invalid="ignore", divide="ignore"):
        scale_all = np.where(np.isfinite(diam_in), a_model / (0.5 * diam_in * IN_M), np.nan)
    if not diam_src:
        scale_all = np.ones(log.n_samples)
    wob_raw = np.asarray(full["wob"], dtype=np.float64)
    wob = wob_raw * scale_all
    omega, torque = np.asarray(full["rpm"], dtype=np.float64), full.get("torque")
    wf, tf, _ = wear_flat_friction(b.contact_strength_pa, a_model, b.wear_flat_m, b.friction_mu, b.gamma)
    drilling = states == RigState.DRILLING
    with np.errstate(invalid="ignore"):
        ok = (
            drilling
            & np.isfinite(wob)
            & np.isfinite(omega)
            & np.isfinite(rop)
            & np.isfinite(depth)
            & (rop > 0.5 / M_PER_H)
            & (wob > wf)
            & (omega > r.rotation_threshold_rad_per_s)
        )
    if depth_indexed:
        steady_log = _steady_mask(depth, drilling, wob, omega, 0.0, steady_wob_tol, steady_rpm_tol)
    else:
        steady_log = _steady_mask(t, drilling, wob, omega, settle_s, steady_wob_tol, steady_rpm_tol)
    rpm_note = rpm_unit_hint(omega, drilling)
    if rpm_note:
        notes.append(f"warning: {rpm_note}")
    if not depth_indexed:
        _, rop_note = rop_progress_check(t, depth, log.get("rop"), drilling)
        if rop_note:
            notes.append(f"warning: {rop_note}")
    i = np.flatnonzero(ok)
    n_setbacks, n_redrilled = 0, 0
    if i.size:
        d_ok = depth[i]
        back = np.flatnonzero(np.diff(d_ok) < -setback_m)
        n_setbacks = int(back.size)
        keep = one_pass_per_depth(d_ok, setback_m, passes)
        n_redrilled = int(np.sum(~keep))
        if n_setbacks:
            j = int(back[0])
            what = (
                f"the {passes} pass at each depth kept, {n_redrilled} on-bottom samples of the others left out"
                if passes != "all"
                else "the passes mixed in the layers drilled twice (passes='all')"
            )
            notes.append(
                f"the depth steps back {n_setbacks} time(s) (first: {d_ok[j]:.1f} -> {d_ok[j + 1]:.1f} m, a plug-back "
                f"and sidetrack or a re-drill): {what}"
            )
        i = i[keep]
    n_steady = int(np.sum(steady_log[i]))
    if i.size < 10 or n_steady < 10:
        wd = wob[drilling & np.isfinite(wob)]
        if wd.size and not np.any(wd > wf):
            src_w = "derived from hook load" if log.get("wob") is None else "the log's"
            raise ValueError(
                f"{src}: WOB ({src_w}, on the model's bit) never exceeds the bit's wear-flat friction W_f = "
                f"{wf / 1e3:.1f} kN on the {int(drilling.sum())} drilling samples (median {np.median(wd) / 1e3:.2f} kN, "
                f"max {np.max(wd) / 1e3:.2f} kN): the model's bit would not cut; a light string or a WOB reference "
                "that is off (wob channel, hook-load tare, log_bit_diameter_in)"
            )
        raise ValueError(
            f"{src}: {i.size} usable on-bottom samples ({_why_excluded(log, drilling, wob, omega, rop, wf, r)}), "
            f"{n_steady} of them steady (on bottom >= {settle_s:g} s, WOB and RPM within {steady_wob_tol:g} / "
            f"{steady_rpm_tol:g} of their neighbours); a formation profile needs at least 10 of each"
        )
    W, Om, V, D, T_s = wob[i], omega[i], rop[i], depth[i], t[i]
    if float(D.max() - D.min()) < max(layer_m, 0.5):
        raise ValueError(
            f"{src}: the usable on-bottom samples span {float(D.max() - D.min()):.2f} m of depth (layer_m "
            f"{layer_m:g} m): no depth progress to build a formation profile on (a frozen depth channel?)"
        )
    scale = scale_all[i]
    st = steady_log[i]
    if diam_src:
        sizes_seen = np.unique(np.round(diam_in[i], 3))
        per = "; ".join(
            f"{dia:g} in (x{a_model / (0.5 * dia * IN_M):.3f}) on {int(np.sum(np.round(diam_in[i], 3) == dia))} samples"
            for dia in sizes_seen
        )
        notes.append(
            f"the log's bit from {diam_src}: WOB mapped (and torque) onto the model's {2 * a_model / IN_M:.2f} in bit "
            f"per unit radius (WOB x a_model/a_log, torque x its square): {per}"
        )
    eps_w = (W - wf) * Om / (2.0 * math.pi * b.zeta * a_model * V)
    tq_surf = np.asarray(torque, dtype=np.float64)[i] if torque is not None else np.full(i.size, np.nan)
    tq_string, tq_how = _string_torque(
        log, full, t, drilling, omega, wob_raw, torque, i, tq_surf, wob_raw[i], D,
        torque_correction=torque_correction, survey=_survey_arg(survey, log, notes),
        friction_factor=friction_factor, window_s=tare_window_s, rules=r, notes=notes,
    )  # fmt: skip
    tq_bit = tq_surf - np.nan_to_num(tq_string)
    Tq = tq_bit * scale**2
    eps_t = (Tq - tf) * Om / (math.pi * a_model**2 * V)
    mse = W / (math.pi * a_model**2) + Om * Tq / (math.pi * a_model**2 * V)
    d0 = float(D.min())
    k = ((D - d0) // layer_m).astype(np.int64)
    n_layers = int(k.max()) + 1
    if holdout == "alternate":
        fold = np.zeros(i.size, dtype=np.int64)
        for j in np.unique(k[st]):
            m = np.flatnonzero(st & (k == j))  # time order
            fold[m] = np.arange(m.size) % 2
        fold[~st] = (np.arange(i.size)[~st]) % 2
    else:
        fold = (((D - d0) // holdout_block_m).astype(np.int64) % 2).astype(np.int64)
    v_held = np.full(i.size, np.nan)
    for f in (0, 1):
        train = st & (fold != f)
        if not train.any() or not np.any(fold == f):
            raise ValueError(f"{src}: the hold-out ({holdout}) leaves a fold without steady samples")
        prof_f = _profile(k, eps_w, train, n_layers)
        m = fold == f
        v_held[m] = steady_rop(W[m], Om[m], prof_f[k[m]], b, wf)
    prof = _profile(k, eps_w, st, n_layers)
    v_model = steady_rop(W, Om, prof[k], b, wf)
    above = int(np.sum(st & (eps_w > EPS_MAX_PA)))
    if above:
        notes.append(
            f"{above} of {n_steady} steady samples need eps > {EPS_MAX_PA / 1e6:g} MPa on the model's bit (the model "
            "drills them faster than the log whatever eps; a larger bit in the log: log_bit_diameter_in)"
        )
    with np.errstate(invalid="ignore", divide="ignore"):
        low_torque = st & np.isfinite(Tq) & (2.0 * Tq / (a_model * W) < b.friction_mu * b.gamma)
    n_low_torque = int(low_torque.sum())
    if n_low_torque:
        rel_lt = np.abs(v_held[low_torque] / V[low_torque] - 1.0) < 0.1
        notes.append(
            f"{n_low_torque} of {n_steady} steady samples carry less bit torque than the bit's friction alone would "
            f"at their WOB (2T/(aW) < mu*gamma = {b.friction_mu * b.gamma:g}): there the WOB is not all on the bit "
            f"(sliding, drag) or the torque not all from it (a downhole motor); {100 * np.mean(rel_lt):.1f} % of "
            "them within 10 % held out"
        )
    rel_held = np.abs(v_held / V - 1.0)
    rel_fit = np.abs(v_model / V - 1.0)
    layers = tuple(Layer(float(j * layer_m), float(e), b.friction_mu, f"log{j}") for j, e in enumerate(prof))
    env = {
        "wob_n": (float(np.percentile(W[st], 5)), float(np.percentile(W[st], 95))),
        "rpm_rad_per_s": (float(np.percentile(Om[st], 5)), float(np.percentile(Om[st], 95))),
    }
    return LogCalibration(
        formation=Formation(layers),
        depth0_m=d0,
        layer_m=float(layer_m),
        time_s=T_s,
        depth_m=D,
        wob_n=W,
        rpm_rad_per_s=Om,
        rop_m_per_s=V,
        steady=st,
        eps_wob_pa=eps_w,
        eps_torque_pa=eps_t,
        mse_teale_pa=mse,
        fold=fold,
        rop_heldout_m_per_s=v_held,
        rop_model_m_per_s=v_model,
        within_10pct_test=float(np.mean(rel_held[st] < 0.1)),
        within_10pct_test_all=float(np.mean(rel_held < 0.1)),
        within_10pct_fit=float(np.mean(rel_fit[st] < 0.1)),
        holdout=holdout,
        holdout_block_m=float(holdout_block_m),
        wob_scale=float(np.median(scale)),
        n_above_range=above,
        passes=passes,
        n_redrilled=n_redrilled,
        n_setbacks=n_setbacks,
        envelope=env,
        notes=tuple(notes),
        wob_scale_per_sample=scale,
        bit_diameter_in=diam_in[i] if diam_src else np.full(i.size, 2 * a_model / IN_M),
        torque_surface_nm=tq_surf,
        torque_string_nm=tq_string,
        torque_correction=tq_how,
        depth_indexed=depth_indexed,
        n_torque_below_friction=n_low_torque,
    )


def _why_excluded(
    log: DrillingLog, drilling: np.ndarray, wob: np.ndarray, omega: np.ndarray, rop: np.ndarray, wf: float,
    r: RigStateRules,
) -> str:  # fmt: skip
    """Which condition removed the drilling samples, with the reader's reason for a channel missing there."""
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


def _string_torque(
    log: DrillingLog,
    full: DrillingLog,
    t: np.ndarray,
    drilling: np.ndarray,
    omega: np.ndarray,
    wob_raw: np.ndarray,
    torque: np.ndarray | None,
    i: np.ndarray,
    tq_surf: np.ndarray,
    w_i: np.ndarray,
    depth_i: np.ndarray,
    *,
    torque_correction: str,
    survey: Any,
    friction_factor: float,
    window_s: float,
    rules: RigStateRules,
    notes: list[str],
) -> tuple[np.ndarray, str]:
    """The string's rotating torque at the usable samples ``i`` (NaN: none taken out) and what was used."""
    n = i.size
    if torque is None or not np.any(np.isfinite(tq_surf)):
        return np.full(n, np.nan), "none (no torque channel)"
    if torque_correction == "none":
        notes.append("torque: the surface torque taken as the bit's (torque_correction='none')")
        return np.full(n, np.nan), "none"
    tare = np.full(n, np.nan)
    n_off_bottom = 0
    if torque_correction in ("auto", "tare") and log.index == "time":
        tare, n_off_bottom = rotating_tare(
            t, drilling, omega, wob_raw, np.asarray(torque, dtype=np.float64), full.get("hole_depth"),
            full.get("bit_depth"), i, window_s=window_s, rotation_threshold_rad_per_s=rules.rotation_threshold_rad_per_s,
        )  # fmt: skip
    elif torque_correction == "tare":
        notes.append(
            "torque: no off-bottom rotating tare on a depth-indexed log (it holds drilled depth only)"
        )
    td_w = td_0 = None
    if survey is not None and torque_correction in ("auto", "torque_drag"):
        td_w, td_0 = string_torque_td(survey, depth_i, w_i, friction_factor=friction_factor)
    have_tare = np.isfinite(tare)
    out = np.full(n, np.nan)
    if td_w is not None and torque_correction == "torque_drag":
        out = td_w
        how = "torque_drag"
    elif td_w is not None:
        out = np.where(have_tare, tare + (td_w - td_0), td_w)
        how = "tare+torque_drag" if have_tare.any() else "torque_drag"
    else:
        out = tare
        how = "tare" if have_tare.any() else "none"
    fin = np.isfinite(out) & np.isfinite(tq_surf)
    if fin.any():
        pct = 100.0 * np.median(out[fin]) / max(float(np.median(tq_surf[fin])), 1e-9)
        parts = []
        if have_tare.any():
            parts.append(
                f"off-bottom rotating tare ({n_off_bottom} readings off bottom; same RPM within 10 %, within "
                f"{window_s:g} s) on {int(have_tare.sum())} "
                f"of {n} samples, median {np.median(tare[have_tare]) / 1e3:.2f} kN.m"
            )
        if td_w is not None:
            parts.append(
                f"torque & drag (friction factor {friction_factor:g}): string torque median "
                f"{np.median(td_w) / 1e3:.2f} kN.m at the samples' WOB, {np.median(td_w - td_0) / 1e3:+.2f} kN.m "
                "from the WOB"
            )
        notes.append(
            f"torque: bit torque = surface torque - string torque ({how}): "
            + "; ".join(parts)
            + f"; taken out: median {np.median(out[fin]) / 1e3:.2f} kN.m = {pct:.0f} % of the median surface torque"
            + (
                f"; {int(n - fin.sum())} samples without a tare keep their surface torque"
                if n > fin.sum()
                else ""
            )
        )
    else:
        notes.append(
            "torque: no off-bottom rotating reading at the samples' RPM and no survey; surface torque kept"
        )
    return out, how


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
