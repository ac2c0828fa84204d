"""Adaptive Kalman filter: the paper's model with Q and R re-estimated from innovations and residuals.

After the (Joseph-form) update with innovation d = y − H x⁻ and residual ε = y − H x⁺ (Akhlaghi, Zhou & Huang
2017, residual form of Mohamed & Schwarz 1999):

    R ← a R + (1 − a) (ε εᵀ + H P⁺ Hᵀ)        (E[ε εᵀ] = R − H P⁺ Hᵀ)
    Q ← a Q + (1 − a) (K d dᵀ Kᵀ)              (E[K d dᵀ Kᵀ] = P⁻ − P⁺ ≈ Q for F ≈ I)

on the rows present, with a = exp(−Δt/τ). Both increments are PSD, so Q stays PSD and R PD; a floor
``q_floor`` × Q₀ is added to the Q used, so that no direction of the state stops being corrected. Prediction and
correction are one compiled call per sample.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from drill_env.estimation.observers import tuned
from drill_env.estimation.observers.base import check_real
from drill_env.estimation.observers.model import FusedModelObserver, present_rows

__all__ = ["AdaptiveKF"]


@numba.njit(cache=True)
def _adaptive_step(x, P, QR, Q0, F, H, k, y, ok):  # pragma: no cover - compiled
    """One adaptive-KF step in place (:class:`AdaptiveKF`) with the current ``QR`` = (Q, R) (re-estimated in place)
    and ``k`` = (a, q_floor, adapt Q, adapt R) (flags as 1/0); returns (NIS, dof), (NaN, 0) if no sample."""
    Q, R = QR
    a, q_floor, adapt_q, adapt_r = k[0], k[1], k[2] != 0.0, k[3] != 0.0
    n = x.shape[0]
    xp = F @ x
    Pp = F @ P @ F.T + Q + q_floor * Q0
    rows = present_rows(ok)
    m = rows.shape[0]
    if m == 0:
        x[:] = xp
        P[:, :] = 0.5 * (Pp + Pp.T)
        return math.nan, 0
    Hk = np.empty((m, n))
    Rk = np.empty((m, m))
    yk = np.empty(m)
    for i in range(m):
        Hk[i] = H[rows[i]]
        yk[i] = y[rows[i]]
        for j in range(m):
            Rk[i, j] = R[rows[i], rows[j]]
    d = yk - Hk @ xp
    PHt = Pp @ Hk.T
    S = Hk @ PHt + Rk
    K = np.linalg.solve(S, PHt.T).T
    xn = xp + K @ d
    A = np.eye(n) - K @ Hk
    Pn = A @ Pp @ A.T + K @ Rk @ K.T
    Pn = 0.5 * (Pn + Pn.T)
    w = np.linalg.solve(S, d)
    nis = 0.0
    for i in range(m):
        nis += d[i] * w[i]
    eps = yk - Hk @ xn
    HPH = Hk @ Pn @ Hk.T
    b = 1.0 - a
    if adapt_r:
        for i in range(m):
            for j in range(m):
                R[rows[i], rows[j]] = a * Rk[i, j] + b * ((eps[i] * eps[j]) + 0.5 * (HPH[i, j] + HPH[j, i]))
    if adapt_q:
        Kd = K @ d
        for i in range(n):
            for j in range(i, n):
                v = a * Q[i, j] + b * (Kd[i] * Kd[j])
                Q[i, j] = v
                Q[j, i] = v
    x[:] = xn
    P[:, :] = Pn
    return nis, m


class AdaptiveKF(FusedModelObserver):
    """Adaptive KF (module docstring): ``adapt`` chooses which covariances are re-estimated.

    Args:
        dt_s: sample period [s].
        tau_s: memory of the covariance estimates [s].
        q_floor: fraction of Q₀ always kept in Q, in [0, 1].
        adapt: ``"qr"``, ``"q"`` or ``"r"``: which covariances are re-estimated.
        **model: ``q``, ``r`` (the initial Q per 0.01 s step and R; default the tuned ones), ``x0``, ``P0``,
            ``scale_q_with_dt``, ``track_nis`` of :class:`~drill_env.estimation.observers.model.ModelObserver`.
    """

    name = "kf_adaptive"
    description = "adaptive KF, Q/R by innovation/residual covariance matching"

    def __init__(
        self,
        dt_s: float,
        *,
        tau_s: float = tuned.ADAPTIVE_TAU_S,
        q_floor: float = tuned.ADAPTIVE_Q_FLOOR,
        adapt: str = tuned.ADAPTIVE_ADAPT,
        **model: Any,
    ) -> None:
        super().__init__(dt_s, **model)
        o = self.owner
        self.Q0, self.R0 = self.Q, self.R
        self.tau_s = check_real(o, "tau_s", tau_s, 0.0, 1e6, lo_open=True, unit="s")
        self.q_floor = check_real(o, "q_floor", q_floor, 0.0, 1.0)
        if adapt not in ("qr", "q", "r"):
            raise ValueError(f"{o}.adapt must be 'qr', 'q' or 'r', got {adapt!r}")
        self.adapt = adapt
        self.a = math.exp(-self.dt_s / self.tau_s)
        self.reset()

    def start(self) -> None:
        self.Q = self.Q0.copy()
        self.R = self.R0.copy()

    def advance(self, y: np.ndarray, ok: np.ndarray) -> tuple[float, int]:
        k = np.array([self.a, self.q_floor, "q" in self.adapt, "r" in self.adapt], dtype=np.float64)
        return _adaptive_step(self._x, self._P, (self.Q, self.R), self.Q0, self.F, self.H, k, y, ok)
