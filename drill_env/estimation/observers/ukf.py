"""Unscented Kalman filter on the nonlinear process model (:mod:`~drill_env.estimation.observers.nonlinear`).

Scaled unscented transform (Julier 2002; Wan & van der Merwe 2000) with 2n + 1 sigma points of (x, P):

    χ0 = x,  χ±i = x ± [√((n + λ) P)]_i,   λ = α² (n + κ) − n,
    Wm0 = λ/(n + λ), Wc0 = Wm0 + 1 − α² + β, Wm_i = Wc_i = 1/(2(n + λ)).

Prediction: x⁻ = Σ Wm f(χ), P⁻ = Σ Wc (f(χ) − x⁻)(·)ᵀ + Q. Update: sigma points are redrawn from (x⁻, P⁻) (so
the cross-covariance includes Q), Z = h(χ) = C χ (eq. 40), ẑ = Σ Wm Z, P_zz = Σ Wc (Z − ẑ)(·)ᵀ + R,
P_xz = Σ Wc (χ − x⁻)(Z − ẑ)ᵀ, K = P_xz P_zz⁻¹, x = x⁻ + K (y − ẑ), P = P⁻ − K P_zz Kᵀ; NaN channels are
skipped. With ``model="linear"`` the transform is exact and the filter equals the paper's KF up to round-off.
Written for this project from the textbook equations (compiled with numba, one call per step).
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from drill_env.estimation.observers.base import check_real
from drill_env.estimation.observers.model import FusedModelObserver, present_rows
from drill_env.estimation.observers.nonlinear import (
    BETA_TAU_DEFAULT_S,
    DL_LIMIT_DEFAULT_M,
    KNEE,
    ProcessModel,
    _propagate,
)

__all__ = ["UnscentedKF"]


@numba.njit(cache=True, inline="always")
def _chol4(A, L):  # pragma: no cover - compiled
    """Lower Cholesky factor of a symmetric PSD (n, n) matrix; a pivot lost to round-off becomes 0."""
    n = A.shape[0]
    for j in range(n):
        for i in range(n):
            L[i, j] = 0.0
    scale = 0.0
    for i in range(n):
        scale = max(scale, abs(A[i, i]))
    tiny = 1e-300 + 1e-15 * scale
    for j in range(n):
        d = A[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if d <= tiny:
            L[j, j] = 0.0
            continue
        ljj = math.sqrt(d)
        L[j, j] = ljj
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / ljj


@numba.njit(cache=True, inline="always")
def _sigmas(x, P, c, L, X):  # pragma: no cover - compiled
    """X (2n+1, n): x, x ± columns of chol(c P)."""
    n = x.shape[0]
    for i in range(n):
        for j in range(n):
            P[i, j] *= c
    _chol4(P, L)
    for i in range(n):
        for j in range(n):
            P[i, j] /= c
    for j in range(n):
        X[0, j] = x[j]
    for i in range(n):
        for j in range(n):
            X[1 + i, j] = x[j] + L[j, i]
            X[1 + n + i, j] = x[j] - L[j, i]


@numba.njit(cache=True)
def _ukf_step(x, P, Q, R, H, W, k, y, ok):  # pragma: no cover - compiled
    """One UKF step in place (module docstring): weights ``W`` = (Wm, Wc) rows, constants ``k`` = (c = n + λ, Δt,
    L_c, decay) of the process model; returns (NIS, dof), (NaN, 0) without a sample."""
    Wm, Wc = W[0], W[1]
    c, dt, l_c, decay = k[0], k[1], k[2], k[3]
    n = x.shape[0]
    ns = 2 * n + 1
    L = np.empty((n, n))
    X = np.empty((ns, n))
    _sigmas(x, P, c, L, X)
    _propagate(X, dt, l_c, decay)
    for j in range(n):
        s = 0.0
        for k in range(ns):
            s += Wm[k] * X[k, j]
        x[j] = s
    for i in range(n):
        for j in range(i, n):
            s = Q[i, j]
            for k in range(ns):
                s += Wc[k] * (X[k, i] - x[i]) * (X[k, j] - x[j])
            P[i, j] = s
            P[j, i] = s
    rows = present_rows(ok)
    m = rows.shape[0]
    if m == 0:
        return math.nan, 0
    _sigmas(x, P, c, L, X)
    Z = np.empty((ns, m))
    for k in range(ns):
        for a in range(m):
            s = 0.0
            for j in range(n):
                s += H[rows[a], j] * X[k, j]
            Z[k, a] = s
    zh = np.zeros(m)
    for a in range(m):
        for k in range(ns):
            zh[a] += Wm[k] * Z[k, a]
    Pzz = np.empty((m, m))
    for a in range(m):
        for b in range(m):
            s = R[rows[a], rows[b]]
            for k in range(ns):
                s += Wc[k] * (Z[k, a] - zh[a]) * (Z[k, b] - zh[b])
            Pzz[a, b] = s
    Pxz = np.zeros((n, m))
    for i in range(n):
        for a in range(m):
            s = 0.0
            for k in range(ns):
                s += Wc[k] * (X[k, i] - x[i]) * (Z[k, a] - zh[a])
            Pxz[i, a] = s
    Kt = np.linalg.solve(Pzz, Pxz.T)  # (m, n) = Kᵀ
    e = np.empty(m)
    for a in range(m):
        e[a] = y[rows[a]] - zh[a]
    w = np.linalg.solve(Pzz, e)
    nis = 0.0
    for a in range(m):
        nis += e[a] * w[a]
    for i in range(n):
        s = 0.0
        for a in range(m):
            s += Kt[a, i] * e[a]
        x[i] += s
    # P ← P − K Pzz Kᵀ = P − Pxz Kᵀ
    for i in range(n):
        for j in range(i, n):
            s = P[i, j]
            for a in range(m):
                s -= Pxz[i, a] * Kt[a, j]
            P[i, j] = s
    for i in range(n):
        for j in range(i + 1, n):
            P[j, i] = P[i, j]
    return nis, m


class UnscentedKF(FusedModelObserver):
    """UKF for x = [ROP, Δz_bit, ΔL_dyn, β_d] with the nonlinear (or linear) process model.

    Args:
        dt_s: sample period [s].
        model: ``"nonlinear"`` or ``"linear"`` (see :class:`ProcessModel`).
        dl_limit_m, beta_tau_s: parameters of the nonlinear model.
        alpha, beta, kappa: sigma-point spread (α ∈ (0, 1]), prior-distribution (β ≥ 0) and secondary
            (κ ≥ 0) parameters.
        **shared: ``q``, ``r`` (process noise per 0.01 s step, scaled by Δt/0.01 s, and measurement noise;
            default the tuned ones), ``x0``, ``P0``, ``scale_q_with_dt``, ``track_nis`` of
            :class:`~drill_env.estimation.observers.model.ModelObserver`. The default P0 has the ΔL_dyn variance
            reduced to (L_c/6)² for the nonlinear model: the prior's sigma points (±2σ) then stay inside the
            saturation's knee, where a broad prior would be squashed and leave a long transient.
    """

    name = "ukf"
    description = "unscented KF, nonlinear process model"

    def __init__(
        self,
        dt_s: float,
        *,
        model: str = "nonlinear",
        dl_limit_m: float = DL_LIMIT_DEFAULT_M,
        beta_tau_s: float = BETA_TAU_DEFAULT_S,
        alpha: float = 1.0,
        beta: float = 2.0,
        kappa: float = 0.0,
        **shared: Any,
    ) -> None:
        super().__init__(dt_s, **shared)
        o = self.owner
        self.f = ProcessModel(self.dt_s, model, dl_limit_m=dl_limit_m, beta_tau_s=beta_tau_s, owner=o)
        self.model = model
        a = check_real(o, "alpha", alpha, 0.0, 1.0, lo_open=True)
        b = check_real(o, "beta", beta, 0.0, 10.0)
        k = check_real(o, "kappa", kappa, 0.0, 100.0)
        n = 4
        lam = a * a * (n + k) - n
        if n + lam <= 0.0:
            raise ValueError(f"{o}.alpha, kappa give n + λ = {n + lam:g} <= 0")
        self._c = n + lam
        self._W = np.full((2, 2 * n + 1), 0.5 / self._c)  # Wm and Wc are its rows (views)
        self.Wm, self.Wc = self._W[0], self._W[1]
        self.Wm[0] = lam / self._c
        self.Wc[0] = lam / self._c + 1.0 - a * a + b
        if (
            shared.get("P0") is None and model == "nonlinear"
        ):  # keep the prior's sigma points inside the knee of the saturation
            self._P0[2, 2] = (KNEE * self.f.dl_limit_m / 3.0) ** 2
        self._k: np.ndarray | None = None
        self.reset()

    def advance(self, y: np.ndarray, ok: np.ndarray) -> tuple[float, int]:
        if self._k is None:  # the kernel's constants (c, Δt, L_c, decay), fixed at construction
            self._k = np.array([self._c, self.dt_s, self.f._l_c, self.f._decay])
        return _ukf_step(self._x, self._P, self.Q, self.R, self.H, self._W, self._k, y, ok)
