"""The fit of :func:`drill_env.io.scenario_from_log.calibrate_formation` and its check (the law and the hold-out: that
module's docstring): the specific energies of the usable samples, the per-layer median profile, the model's steady
ROP with it (docs/physics.md §A.4 (ii); paper eqs. 18–19) and the two-fold cross-validation."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from drill_env.io.calibration_steps import BitFriction, CalibrationOptions, Samples
from drill_env.params.lumped import BitParams
from drill_env.physics.formation import EPS_MAX_PA, EPS_MIN_PA


@dataclass(frozen=True)
class Energies:
    """Per-sample specific energies and the torques they came from (module docstring of scenario_from_log)."""

    eps_wob_pa: np.ndarray  # ε_W # [Pa]
    eps_torque_pa: np.ndarray  # ε_T # [Pa]
    mse_teale_pa: np.ndarray  # Teale's MSE # [Pa]
    torque_bit_nm: np.ndarray  # on the model's bit # [N·m]
    torque_surface_nm: np.ndarray  # [N·m]
    torque_string_nm: np.ndarray  # [N·m]
    torque_correction: str


@dataclass(frozen=True)
class CrossValidation:
    """The profile fitted on all steady samples and the two-fold held-out prediction."""

    depth0_m: float  # [m]
    layer: np.ndarray  # layer index of each sample
    fold: np.ndarray
    profile_pa: np.ndarray  # ε per layer, fitted on all steady samples # [Pa]
    rop_heldout_m_per_s: np.ndarray  # [m/s]
    rop_model_m_per_s: np.ndarray  # [m/s]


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


def energies(s: Samples, bf: BitFriction, tq_surf: np.ndarray, tq_string: np.ndarray, how: str) -> Energies:
    """ε_W, ε_T (friction torque removed) and Teale's MSE of the samples (module docstring of scenario_from_log)."""
    b, a_model = bf.bit, bf.radius_m
    W, Om, V = s.wob_n, s.omega_rad_per_s, s.rop_m_per_s
    eps_w = (W - bf.wf_n) * Om / (2.0 * math.pi * b.zeta * a_model * V)
    tq_bit = tq_surf - np.nan_to_num(tq_string)
    Tq = tq_bit * s.scale**2
    eps_t = (Tq - bf.tf_nm) * Om / (math.pi * a_model**2 * V)
    mse = W / (math.pi * a_model**2) + Om * Tq / (math.pi * a_model**2 * V)
    return Energies(eps_w, eps_t, mse, Tq, tq_surf, tq_string, how)


def cross_validate(
    s: Samples, eps_w: np.ndarray, bf: BitFriction, opts: CalibrationOptions, src: str
) -> CrossValidation:
    """Two-fold cross-validation of the per-layer median profile (module docstring), and the profile on all.

    Raises:
        ValueError: a fold without steady samples.
    """
    st, D, W, Om = s.steady, s.depth_m, s.wob_n, s.omega_rad_per_s
    n = s.index.size
    d0 = float(D.min())
    k = ((D - d0) // opts.layer_m).astype(np.int64)
    n_layers = int(k.max()) + 1
    if opts.holdout == "alternate":
        fold = np.zeros(n, dtype=np.int64)
        for j in np.unique(k[st]):
            m = np.flatnonzero(st & (k == j))  # time order
            fold[m] = np.arange(m.size) % 2
        fold[~st] = (np.arange(n)[~st]) % 2
    else:
        fold = (((D - d0) // opts.holdout_block_m).astype(np.int64) % 2).astype(np.int64)
    v_held = np.full(n, np.nan)
    for f in (0, 1):
        train = st & (fold != f)
        if not train.any() or not np.any(fold == f):
            raise ValueError(f"{src}: the hold-out ({opts.holdout}) leaves a fold without steady samples")
        prof_f = _profile(k, eps_w, train, n_layers)
        m = fold == f
        v_held[m] = steady_rop(W[m], Om[m], prof_f[k[m]], bf.bit, bf.wf_n)
    prof = _profile(k, eps_w, st, n_layers)
    v_model = steady_rop(W, Om, prof[k], bf.bit, bf.wf_n)
    return CrossValidation(d0, k, fold, prof, v_held, v_model)


def diagnostic_notes(
    s: Samples, e: Energies, cv: CrossValidation, bf: BitFriction, notes: list[str]
) -> tuple[int, int]:
    """Note the steady samples beyond the model's ε range and those with less bit torque than the bit's friction;
    returns their counts."""
    st, b = s.steady, bf.bit
    n_steady = int(np.sum(st))
    above = int(np.sum(st & (e.eps_wob_pa > EPS_MAX_PA)))
    if above:
        notes.append(
            f"{above} of {n_steady} steady samples need eps > {EPS_MAX_PA / 1e6:g} MPa on the model's bit (the model "
            "drills them faster than the log whatever eps; a larger bit in the log: log_bit_diameter_in)"
        )
    Tq = e.torque_bit_nm
    with np.errstate(invalid="ignore", divide="ignore"):
        low_torque = st & np.isfinite(Tq) & (2.0 * Tq / (bf.radius_m * s.wob_n) < b.friction_mu * b.gamma)
    n_low_torque = int(low_torque.sum())
    if n_low_torque:
        rel_lt = np.abs(cv.rop_heldout_m_per_s[low_torque] / s.rop_m_per_s[low_torque] - 1.0) < 0.1
        notes.append(
            f"{n_low_torque} of {n_steady} steady samples carry less bit torque than the bit's friction alone would "
            f"at their WOB (2T/(aW) < mu*gamma = {b.friction_mu * b.gamma:g}): there the WOB is not all on the bit "
            f"(sliding, drag) or the torque not all from it (a downhole motor); {100 * np.mean(rel_lt):.1f} % of "
            "them within 10 % held out"
        )
    return above, n_low_torque
