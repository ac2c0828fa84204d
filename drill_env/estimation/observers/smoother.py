"""Rauch–Tung–Striebel smoother: the offline upper bound of the causal observers.

The paper's KF runs forward (``step`` returns its causal estimate) and keeps the a-priori and a-posteriori
(x, P) of every step; :meth:`RTSSmoother.smoothed` runs the backward pass over the whole record,

    G_k = P⁺_k Fᵀ (P⁻_{k+1})⁻¹,   x^s_k = x⁺_k + G_k (x^s_{k+1} − x⁻_{k+1}),   P^s_k = P⁺_k + G_k (P^s_{k+1} − P⁻_{k+1}) G_kᵀ.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

from drill_env.estimation.kalman import kf_predict_inplace, kf_update_inplace
from drill_env.estimation.observers.model import ModelObserver

__all__ = ["RTSSmoother"]


@numba.njit(cache=True)
def _rts_backward(xf, Pf, xp, Pp, F):  # pragma: no cover - compiled
    """RTS backward pass: xf, Pf a-posteriori (T, n), (T, n, n); xp, Pp a-priori of the same steps."""
    T = xf.shape[0]
    xs = xf.copy()
    Ps = Pf.copy()
    for k in range(T - 2, -1, -1):
        # G = P⁺_k Fᵀ (P⁻_{k+1})⁻¹  ⇔  Gᵀ = (P⁻_{k+1})⁻¹ F P⁺_k
        Gt = np.linalg.solve(Pp[k + 1], F @ Pf[k])
        G = Gt.T
        xs[k] = xf[k] + G @ (xs[k + 1] - xp[k + 1])
        D = Ps[k + 1] - Pp[k + 1]
        Pk = Pf[k] + G @ D @ Gt
        Ps[k] = 0.5 * (Pk + Pk.T)
    return xs, Ps


class RTSSmoother(ModelObserver):
    """RTS smoother (module docstring) — an offline upper bound, not a real-time observer.

    Args:
        dt_s: sample period [s].
        **model: ``q``, ``r`` (default: the tuned Q/R; Q must be positive definite), ``x0``, ``P0``,
            ``scale_q_with_dt``, ``track_nis`` of :class:`~drill_env.estimation.observers.model.ModelObserver`.
    """

    name = "rts"
    description = "RTS smoother (offline upper bound), tuned Q/R"
    offline = True

    def __init__(self, dt_s: float, **model: Any) -> None:
        super().__init__(dt_s, **model)
        if np.linalg.eigvalsh(self.Q).min() <= 0.0:
            raise ValueError(f"{self.owner}.q must be positive definite for the backward pass")
        self.reset()

    def start(self) -> None:
        self._n = 0
        cap = 1024
        self._xf = np.empty((cap, 4))
        self._Pf = np.empty((cap, 4, 4))
        self._xp = np.empty((cap, 4))
        self._Pp = np.empty((cap, 4, 4))

    def _grow(self) -> None:
        cap = 2 * self._xf.shape[0]
        for name in ("_xf", "_Pf", "_xp", "_Pp"):
            old = getattr(self, name)
            new = np.empty((cap, *old.shape[1:]))
            new[: self._n] = old[: self._n]
            setattr(self, name, new)

    def innovation_nis(self, y: np.ndarray, ok: np.ndarray) -> tuple[float, int]:
        return self.linear_nis(y)

    def predict(self) -> None:
        """Prediction, recorded as this step's a-priori and (until an update) a-posteriori state."""
        if self._n == self._xf.shape[0]:
            self._grow()
        kf_predict_inplace(self._x[None], self._P[None], self.F, self.Q)
        k = self._n
        self._xp[k] = self._xf[k] = self._x
        self._Pp[k] = self._Pf[k] = self._P
        self._n = k + 1

    def update(self, y: np.ndarray, ok: np.ndarray) -> None:
        kf_update_inplace(self._x[None], self._P[None], self._yb, self.H, self.R)
        self._xf[self._n - 1] = self._x
        self._Pf[self._n - 1] = self._P

    def smoothed(self) -> tuple[np.ndarray, np.ndarray]:
        """Smoothed states (T, 4) and covariances (T, 4, 4) of all steps since the last reset."""
        n = self._n
        if n == 0:
            return np.empty((0, 4)), np.empty((0, 4, 4))
        return _rts_backward(self._xf[:n], self._Pf[:n], self._xp[:n], self._Pp[:n], self.F)
