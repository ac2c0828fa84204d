"""Particle filter (sequential importance resampling) on the nonlinear process model.

Particles x_i = [ROP, Δz_bit, ΔL_dyn, β_d] follow the process map f of
:mod:`~drill_env.estimation.observers.nonlinear` plus process noise; the measurement is the paper's linear
y = C x + v (eq. 40, v ~ N(0, R)); NaN channels are skipped. Unlike a Kalman filter the process noise need not
be Gaussian: each particle's ROP takes, with probability ``jump_prob`` per step, an extra N(0, ``jump_std``²)
jump — a heavy-tailed mixture for formation changes and on/off-bottom transitions.

Proposal: because the Gaussian part of the noise enters additively and the measurement is linear-Gaussian, the
optimal importance density p(x_k | x_{k−1}, jump, y_k) is Gaussian with a gain shared by all particles
(Doucet, Godsill & Andrieu 2000):

    m_i = f(x_i) + jump_i,   S = C Q Cᵀ + R,   K = Q Cᵀ S⁻¹,   Σ = (I − K C) Q,
    x_i ~ N(m_i + K (y − C m_i), Σ),   log w_i += −½ (y − C m_i)ᵀ S⁻¹ (y − C m_i).

(A bootstrap proposal from N(m_i, Q) collapses with the paper's Q: its ΔL_dyn variance of 0.1 m² per step is
ten thousand times the measurement's.) The cloud is drawn from the prior (x0, P0) for ROP and β_d but placed
on the first complete sample for Δz_bit and ΔL_dyn (ΔL_dyn ~ N(y2, R22), Δz_bit ~ N(y1 + ΔL_dyn, R11)): a
prior of 1 m on depth against a 1 cm measurement would leave one surviving particle. Systematic resampling
when the effective sample size falls below ``resample_frac`` · N. Estimates are the weighted mean and
covariance of the particles.

Randomness: one ``numpy.random.Generator`` seeded from ``seed`` at every :meth:`reset` (never the global
state), so a run is reproducible and two filters with the same seed give identical estimates.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from drill_env.estimation.observers import tuned
from drill_env.estimation.observers.base import check_int, check_real
from drill_env.estimation.observers.model import FusedModelObserver
from drill_env.estimation.observers.nonlinear import (
    BETA_TAU_DEFAULT_S,
    DL_LIMIT_DEFAULT_M,
    ProcessModel,
    _propagate,
)
from drill_env.units import M_PER_H

__all__ = ["ParticleFilter"]


def _sqrt_psd(A: np.ndarray) -> np.ndarray:
    w, V = np.linalg.eigh(0.5 * (A + A.T))
    return V * np.sqrt(np.maximum(w, 0.0))


@numba.njit(cache=True)
def _pf_step(X, logw, draws, k, y, ok, H, gains, out):  # pragma: no cover - compiled
    """One step for all particles in place; returns the ESS (N when there was no measurement).

    ``draws`` = (normals (N, 5): columns 0–3 for the proposal noise, 4 for the jump size; uniforms (N,) for the
    jump events); ``k`` = (Δt, L_c, decay, jump probability, jump σ); ``gains`` = (K (4, m), L (4, 4) with
    Σ = L Lᵀ, Sinv (m, m)) for the rows ``ok`` of y (m = ok.sum(); m = 0: prediction); ``out`` = (x̂, P) written.
    """
    normals, uniforms = draws
    dt, l_c, decay, jump_prob, jump_std = k[0], k[1], k[2], k[3], k[4]
    K, L, Sinv = gains
    x_out, P_out = out
    n = X.shape[0]
    _propagate(X, dt, l_c, decay)
    m = 0
    for a in range(2):
        if ok[a]:
            m += 1
    yk = np.empty(m)
    Hk = np.empty((m, 4))
    r = 0
    for a in range(2):
        if ok[a]:
            yk[r] = y[a]
            for j in range(4):
                Hk[r, j] = H[a, j]
            r += 1
    e = np.empty(m)
    for i in range(n):
        if uniforms[i] < jump_prob:
            X[i, 0] += jump_std * normals[i, 4]
        for a in range(m):
            s = yk[a]
            for j in range(4):
                s -= Hk[a, j] * X[i, j]
            e[a] = s
        q = 0.0
        for a in range(m):
            for b in range(m):
                q += e[a] * Sinv[a, b] * e[b]
        logw[i] -= 0.5 * q
        for j in range(4):
            s = X[i, j]
            for a in range(m):
                s += K[j, a] * e[a]
            for k in range(4):
                s += L[j, k] * normals[i, k]
            X[i, j] = s
    # normalise (log-sum-exp), ESS, weighted mean and covariance
    mx = logw.max()
    tot = 0.0
    for i in range(n):
        tot += math.exp(logw[i] - mx)
    lz = mx + math.log(tot)
    s2 = 0.0
    for j in range(4):
        x_out[j] = 0.0
    for i in range(n):
        logw[i] -= lz
        w = math.exp(logw[i])
        s2 += w * w
        for j in range(4):
            x_out[j] += w * X[i, j]
    for j in range(4):
        for k in range(4):
            P_out[j, k] = 0.0
    for i in range(n):
        w = math.exp(logw[i])
        for j in range(4):
            dj = X[i, j] - x_out[j]
            for k in range(j, 4):
                P_out[j, k] += w * dj * (X[i, k] - x_out[k])
    for j in range(4):
        for k in range(j + 1, 4):
            P_out[k, j] = P_out[j, k]
    return 1.0 / s2


@numba.njit(cache=True)
def _systematic(X, logw, u0):  # pragma: no cover - compiled
    """Systematic resampling in place (weights reset to 1/N)."""
    n = X.shape[0]
    src = X.copy()
    c = math.exp(logw[0])
    j = 0
    for i in range(n):
        u = (u0 + i) / n
        while u > c and j < n - 1:
            j += 1
            c += math.exp(logw[j])
        X[i] = src[j]
    lw = -math.log(n)
    for i in range(n):
        logw[i] = lw


class ParticleFilter(FusedModelObserver):
    """Particle filter for the ROP state with the optimal Gaussian proposal (module docstring).

    Args:
        dt_s: sample period [s].
        n_particles: N, 10–100000.
        seed: seed of the filter's own generator (int ≥ 0).
        model, dl_limit_m, beta_tau_s: the process model (:class:`ProcessModel`).
        jump_prob: probability per step of a ROP jump for each particle, in [0, 1).
        jump_std_m_per_h: σ of a jump [m/h].
        resample_frac: resample when ESS < resample_frac · N, in (0, 1].
        kernel_h: bandwidth h ∈ [0, 1) of the Liu–West kernel applied after each resampling,
            x_i ← a x_i + (1 − a) x̄ + h L ε_i with a = √(1 − h²), P = L Lᵀ (0 = plain resampling).
        **shared: ``q``, ``r`` (process noise per 0.01 s step, scaled by Δt/0.01 s, and measurement noise;
            default the tuned ones), ``x0``, ``P0``, ``scale_q_with_dt``, ``track_nis`` (NIS from the predicted
            measurement moments of the particle cloud) of :class:`~drill_env.estimation.observers.model.ModelObserver`.
    """

    name = "pf"
    description = "particle filter (optimal proposal, Liu–West kernel), nonlinear model"

    def __init__(
        self,
        dt_s: float,
        *,
        n_particles: int = 300,
        seed: int = 0,
        model: str = "nonlinear",
        dl_limit_m: float = DL_LIMIT_DEFAULT_M,
        beta_tau_s: float = BETA_TAU_DEFAULT_S,
        jump_prob: float = tuned.PF_JUMP_PROB,
        jump_std_m_per_h: float = tuned.PF_JUMP_STD_M_PER_H,
        resample_frac: float = 0.5,
        kernel_h: float = tuned.PF_KERNEL_H,
        **shared: Any,
    ) -> None:
        super().__init__(dt_s, **shared)
        o = self.owner
        self.n_particles = check_int(o, "n_particles", n_particles, 10, 100_000)
        self.seed = check_int(o, "seed", seed, 0)
        self.f = ProcessModel(self.dt_s, model, dl_limit_m=dl_limit_m, beta_tau_s=beta_tau_s, owner=o)
        self.model = model
        self.jump_prob = check_real(o, "jump_prob", jump_prob, 0.0, 1.0, hi_open=True)
        self.jump_std = check_real(o, "jump_std_m_per_h", jump_std_m_per_h, 0.0, 1e5, unit="m/h") / M_PER_H
        self.resample_frac = check_real(o, "resample_frac", resample_frac, 0.0, 1.0, lo_open=True)
        self.kernel_h = check_real(o, "kernel_h", kernel_h, 0.0, 1.0, hi_open=True)
        self._L0 = _sqrt_psd(self._P0)
        # proposal gains for the three sample patterns: both channels, y1 only, y2 only; and pure prediction
        self._gains = {}
        for ok in ((True, True), (True, False), (False, True)):
            idx = np.array(ok)
            Hk = self.H[idx]
            S = Hk @ self.Q @ Hk.T + self.R[np.ix_(idx, idx)]
            Sinv = np.linalg.inv(S)
            K = self.Q @ Hk.T @ Sinv
            L = _sqrt_psd((np.eye(4) - K @ Hk) @ self.Q)
            self._gains[ok] = (np.ascontiguousarray(K), np.ascontiguousarray(L), np.ascontiguousarray(Sinv))
        self._gains[(False, False)] = (
            np.zeros((4, 0)),
            np.ascontiguousarray(_sqrt_psd(self.Q)),
            np.zeros((0, 0)),
        )
        self.reset()

    def start(self) -> None:
        self.rng = np.random.default_rng(self.seed)
        n = self.n_particles
        self._X = np.ascontiguousarray(self._x0 + self.rng.standard_normal((n, 4)) @ self._L0.T)
        self._logw = np.full(n, -math.log(n))
        self.ess = float(n)
        self._initialised = False

    def _init_from(self, y1: float, y2: float) -> None:
        """Place the cloud on the first complete sample: ΔL_dyn ~ N(y2, R22), Δz_bit ~ N(y1 + ΔL_dyn, R11)."""
        n = self.n_particles
        z = self.rng.standard_normal((n, 2))
        X = self._X
        X[:, 2] = y2 + math.sqrt(self.R[1, 1]) * z[:, 1]
        X[:, 1] = y1 + X[:, 2] + math.sqrt(self.R[0, 0]) * z[:, 0]
        self._logw[:] = -math.log(n)
        self._initialised = True

    def _initialise(self, y: np.ndarray, ok: np.ndarray) -> None:
        if ok[0] and ok[1] and not self._initialised:
            self._init_from(y[0], y[1])

    def innovation_nis(self, y: np.ndarray, ok: np.ndarray) -> tuple[float, int]:
        """NIS of the coming sample from the predicted cloud f(x_i) (jumps ignored) with weights w_i."""
        self._initialise(y, ok)  # the cloud the sample is scored against
        idx = ok.copy()
        w = np.exp(self._logw)
        Xp = self.f(self._X)
        Z = (Xp @ self.H.T)[:, idx]
        zh = w @ Z
        D = Z - zh
        Hk = self.H[idx]
        S = (D.T * w) @ D + Hk @ self.Q @ Hk.T + self.R[np.ix_(idx, idx)]
        e = y[idx] - zh
        return float(e @ np.linalg.solve(S, e)), int(idx.sum())

    def predict_update(self, y: np.ndarray, ok: np.ndarray) -> None:
        self._initialise(y, ok)
        self.advance(y, ok)  # its NIS is the one of :meth:`innovation_nis`

    def advance(self, y: np.ndarray, ok: np.ndarray) -> tuple[float, int]:
        """Propagate, weight and move the cloud (one compiled call), then resample when the ESS is low."""
        n = self.n_particles
        K, L, Sinv = self._gains[(bool(ok[0]), bool(ok[1]))]
        normals = self.rng.standard_normal((n, 5))
        uniforms = self.rng.random(n + 1)
        k = np.array([self.dt_s, self.f._l_c, self.f._decay, self.jump_prob, self.jump_std])
        self.ess = _pf_step(
            self._X, self._logw, (normals, uniforms), k, y, ok, self.H, (K, L, Sinv), (self._x, self._P)
        )
        if self.ess < self.resample_frac * n:
            _systematic(self._X, self._logw, float(uniforms[n]))
            if self.kernel_h > 0.0:
                # Liu–West shrinkage kernel: keeps the cloud's mean and covariance, restores its diversity
                h = self.kernel_h
                a = math.sqrt(1.0 - h * h)
                L = _sqrt_psd(self._P)
                self._X *= a
                self._X += (1.0 - a) * self._x + h * (self.rng.standard_normal((n, 4)) @ L.T)
        return math.nan, 0
