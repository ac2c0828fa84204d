"""A formation profile ε(depth) and an operating envelope from a real log, for a scenario built from a real well.

For each on-bottom sample with WOB W, rotary speed Ω and ROP V (the log's ROP channel, else its hole-depth
progress), the intrinsic specific energy that makes the model's steady drilling state (PHYSICS.md §A.4, paper
eqs. 17–19) at (W, Ω) produce V is, with n blades of inclination ζ on a bit of radius a and the wear-flat friction
W_f = σ a l of the RGD law carrying part of the WOB,

    W = n ζ ε a d_n + W_f,   d_n = 2π V / (n Ω)   ⇒   ε_W = (W − W_f) Ω / (2π ζ a V).

The torque gives a second estimate, Teale's rotary MSE with the friction torque T_f = ½ μ γ a W_f removed,
ε_T = (T − T_f) Ω / (π a² V); both are returned, ε_W defines the profile (it is what reproduces ROP from WOB and
RPM). Teale's full MSE = W/(π a²) + Ω T/(π a² V) is returned for reference.

The profile is the median ε_W per depth layer (``layer_m``) of the **fitting** samples; the samples are split in
time blocks of ``holdout_block_s`` (even blocks fit, odd blocks test), so the check "steady-state model ROP within
10 % of the log's ROP" is made on samples the profile was not fitted to. Per-sample ε_W reproduces the fitting
samples exactly by construction; the per-layer median does not, and the held-out fraction is the honest number.
ε is clipped to the model's range [1, 400] MPa (counted in the notes).

:func:`scenario_from_log` wraps the profile in a :class:`drill_env.envs.config.Scenario` (imported on use, so
that this module does not import the environment).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.io.fallbacks import complete_for_rules
from drill_env.io.log import DrillingLog
from drill_env.io.rigrules import RigStateRules, classify_by_rules
from drill_env.io.rigstate import RigState, rig_state
from drill_env.params._validate import positive
from drill_env.params.lumped import BitParams
from drill_env.physics.formation import EPS_MAX_PA, EPS_MIN_PA, Formation, Layer
from drill_env.units import M_PER_H

__all__ = ["LogCalibration", "calibrate_formation", "scenario_from_log"]


@dataclass(frozen=True)
class LogCalibration:
    """A formation profile from a log and how well the model's steady state reproduces the log with it.

    Attributes:
        formation: layers of ``layer_m`` from the first on-bottom depth (``depth0_m``), ε = median ε_W.
        depth0_m: depth of the section start (the formation's 0 m). # [m]
        depth_m, wob_n, rpm_rad_per_s, rop_m_per_s: the usable on-bottom samples (the log's own schedule).
        eps_wob_pa, eps_torque_pa, mse_teale_pa: per-sample ε_W, ε_T and Teale's MSE (NaN without torque).
        fit: True for the samples the profile was fitted to, False for the held-out ones.
        rop_model_m_per_s: the model's steady-state ROP at each sample's WOB and RPM with the layer's ε.
        within_10pct_test, within_10pct_fit: share of held-out / fitting samples with model ROP within 10 %.
        envelope: 5th–95th percentiles of WOB [N] and RPM [rad/s] on bottom.
        notes: what was assumed or dropped.
    """

    formation: Formation
    depth0_m: float  # [m]
    depth_m: np.ndarray
    wob_n: np.ndarray
    rpm_rad_per_s: np.ndarray
    rop_m_per_s: np.ndarray
    eps_wob_pa: np.ndarray
    eps_torque_pa: np.ndarray
    mse_teale_pa: np.ndarray
    fit: np.ndarray
    rop_model_m_per_s: np.ndarray
    within_10pct_test: float
    within_10pct_fit: float
    envelope: dict[str, tuple[float, float]] = field(default_factory=dict)
    notes: tuple[str, ...] = ()

    def summary(self) -> dict[str, Any]:
        """Plain numbers for a report."""
        corr = np.corrcoef(self.rop_model_m_per_s[~self.fit], self.rop_m_per_s[~self.fit])[0, 1]
        return {
            "n_samples": int(self.fit.size),
            "n_fit": int(self.fit.sum()),
            "n_layers": len(self.formation.layers),
            "depth0_m": self.depth0_m,
            "eps_median_mpa": float(np.median(self.eps_wob_pa) / 1e6),
            "within_10pct_test": self.within_10pct_test,
            "within_10pct_fit": self.within_10pct_fit,
            "corr_rop_test": float(corr),
            "envelope": {k: list(v) for k, v in self.envelope.items()},
            "notes": list(self.notes),
        }


def _steady_rop(wob: np.ndarray, omega: np.ndarray, eps: np.ndarray, bit: BitParams, wf: float) -> np.ndarray:
    """V = (W − W_f) Ω / (2π ζ a ε): the model's steady-state ROP (module docstring). # [m/s]"""
    return (wob - wf) * omega / (2.0 * math.pi * bit.zeta * bit.radius_m * eps)


def calibrate_formation(
    log: DrillingLog,
    *,
    bit: BitParams | None = None,
    layer_m: float = 2.0,
    holdout_block_s: float = 300.0,
    rig_source: str = "auto",
    rules: RigStateRules | None = None,
) -> LogCalibration:
    """ε(depth) from the log's on-bottom WOB, RPM and ROP (module docstring).

    Args:
        log: the log (needs wob, rpm and rop or hole depth).
        bit: the model's bit (ζ, a, σ, l, μ, γ); default :class:`BitParams` (Table 2, 8.5").
        layer_m: layer thickness of the profile. # [m]
        holdout_block_s: time blocks alternating between fitting and held-out samples. # [s]
        rig_source, rules: on-bottom detection as in the replay.

    Raises:
        ValueError: a channel is missing or no on-bottom sample is usable, naming the reason.
    """
    b = bit or BitParams()
    r = rules or RigStateRules()
    positive("calibrate_formation", "layer_m", layer_m, "m")
    positive("calibrate_formation", "holdout_block_s", holdout_block_s, "s")
    missing = [c for c in ("wob", "rpm") if log.get(c) is None]
    if missing:
        raise ValueError(
            f"{log.source or 'log'}: a formation profile needs {missing} (and rop or hole_depth)"
        )
    notes: list[str] = []
    codes = log.get("rig_state")
    if rig_source == "rules" or (rig_source == "auto" and (codes is None or not np.any(np.isfinite(codes)))):
        rlog, fb = complete_for_rules(log, r)
        states, notes = classify_by_rules(rlog, r), notes + fb
    else:
        states = rig_state(log, source=rig_source, rules=r)
    t = log.time_s
    depth = log.get("hole_depth")
    if depth is None:
        depth = log.get("bit_depth")
    if depth is None:
        raise ValueError(f"{log.source or 'log'}: a formation profile needs hole_depth or bit_depth")
    rop = log.get("rop")
    if rop is None:
        from drill_env.io.rigrules import _centred_rate

        rop = _centred_rate(t, np.asarray(depth, dtype=np.float64), 120.0)
        notes.append("ROP from hole-depth progress over 120 s (the log has no ROP channel)")
    wob, omega, torque = log["wob"], log["rpm"], log.get("torque")
    wf, tf, _ = _friction(b)
    with np.errstate(invalid="ignore"):
        ok = (
            (states == RigState.DRILLING)
            & np.isfinite(wob)
            & np.isfinite(omega)
            & np.isfinite(rop)
            & np.isfinite(depth)
            & (rop > 0.5 / M_PER_H)
            & (wob > wf)
            & (omega > r.rotation_threshold_rad_per_s)
        )
    i = np.flatnonzero(ok)
    if i.size < 10:
        raise ValueError(
            f"{log.source or 'log'}: {i.size} usable on-bottom samples (drilling, WOB > W_f = {wf:.0f} N, rotating, "
            "ROP > 0.5 m/h); a formation profile needs at least 10"
        )
    W, Om, V, D = wob[i], omega[i], rop[i], depth[i]
    a = b.radius_m
    eps_w = (W - wf) * Om / (2.0 * math.pi * b.zeta * a * V)
    T = torque[i] if torque is not None else np.full(i.size, np.nan)
    eps_t = (T - tf) * Om / (math.pi * a * a * V)
    mse = W / (math.pi * a * a) + Om * T / (math.pi * a * a * V)
    fit = ((t[i] // holdout_block_s).astype(np.int64) % 2) == 0
    if not fit.any() or fit.all():
        raise ValueError(
            f"{log.source or 'log'}: hold-out blocks of {holdout_block_s:g} s leave one side empty"
        )
    d0 = float(D.min())
    k = ((D - d0) // layer_m).astype(np.int64)
    n_layers = int(k.max()) + 1
    med = np.full(n_layers, np.nan)
    for j in np.unique(k[fit]):
        med[j] = np.median(eps_w[fit & (k == j)])
    have = np.flatnonzero(np.isfinite(med))
    prof = np.interp(np.arange(n_layers), have, med[have])  # layers without fitting samples: interpolated
    clipped = int(np.sum((prof < EPS_MIN_PA) | (prof > EPS_MAX_PA)))
    if clipped:
        notes.append(f"{clipped} of {n_layers} layers clipped to the model's ε range [1, 400] MPa")
    prof = np.clip(prof, EPS_MIN_PA, EPS_MAX_PA)
    v_model = _steady_rop(W, Om, prof[k], b, wf)
    rel = np.abs(v_model / V - 1.0)
    layers = tuple(Layer(float(j * layer_m), float(e), b.friction_mu, f"log{j}") for j, e in enumerate(prof))
    env = {
        "wob_n": (float(np.percentile(W, 5)), float(np.percentile(W, 95))),
        "rpm_rad_per_s": (float(np.percentile(Om, 5)), float(np.percentile(Om, 95))),
    }
    return LogCalibration(
        formation=Formation(layers),
        depth0_m=d0,
        depth_m=D,
        wob_n=W,
        rpm_rad_per_s=Om,
        rop_m_per_s=V,
        eps_wob_pa=eps_w,
        eps_torque_pa=eps_t,
        mse_teale_pa=mse,
        fit=fit,
        rop_model_m_per_s=v_model,
        within_10pct_test=float(np.mean(rel[~fit] < 0.1)),
        within_10pct_fit=float(np.mean(rel[fit] < 0.1)),
        envelope=env,
        notes=tuple(notes),
    )


def _friction(b: BitParams) -> tuple[float, float, float]:
    from drill_env.physics.bitrock import wear_flat_friction

    return wear_flat_friction(b.contact_strength_pa, b.radius_m, b.wear_flat_m, b.friction_mu, b.gamma)


def scenario_from_log(
    log: DrillingLog | str | Path, mapping: Any = None, *, name: str | None = None, **kwargs: Any
) -> tuple[Any, LogCalibration]:
    """A :class:`drill_env.envs.config.Scenario` with the log's formation profile, and the calibration.

    Args:
        log: a :class:`DrillingLog` or a data file (read with ``mapping``).
        mapping: the mapping when ``log`` is a path.
        name: scenario name (default ``"log:<file stem>"``).
        **kwargs: :func:`calibrate_formation` options.
    """
    from drill_env.envs.config import Scenario  # the environment is imported only here
    from drill_env.io.loader import load_log

    lg = log if isinstance(log, DrillingLog) else load_log(log, mapping)
    cal = calibrate_formation(lg, **kwargs)
    stem = Path(lg.source).stem or "log"
    return Scenario(name=name or f"log:{stem}", formation=cal.formation), cal
