"""Linear Kalman observers on the paper's model (eqs. 30–47) and variants.

* :class:`RopKF` — the paper's 4-state filter (:class:`~drill_env.estimation.rop_kf.RopKalmanFilter`), with
  the paper's Q/R (``kf_paper``) or the tuned ones (``kf_tuned``);
* :class:`NoDynKF` — the same kinematics without the dynamic-elongation channel: x = [ROP, MD̃], y = y1 only;
* :class:`SteadyStateKF` — constant gain K∞ from the DARE
  (:func:`~drill_env.estimation.kalman.steady_state_gain`);
* :class:`~drill_env.estimation.observers.adaptive.AdaptiveKF` and
  :class:`~drill_env.estimation.observers.smoother.RTSSmoother` live in their own modules and are importable
  from here.

Q scaling with the sample period: the paper's Q is per Δt = 0.01 s step. All filters here scale the given Q by
Δt / 0.01 s (:func:`~drill_env.estimation.rop_kf.q_at_rate`, the random-walk rule: variance grows linearly with
time), so the same Q means the same process at 1 Hz; at Δt = 0.01 s the matrices are exactly the paper's. R is
per sample and is not scaled.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from drill_env.estimation.kalman import (
    kf_predict_inplace,
    kf_update_inplace,
    steady_state_gain,
    validate_model,
)
from drill_env.estimation.observers import tuned
from drill_env.estimation.observers.adaptive import AdaptiveKF
from drill_env.estimation.observers.base import Observer, check_real, check_state
from drill_env.estimation.observers.model import ModelObserver, linear_nis, scaled_model
from drill_env.estimation.observers.smoother import RTSSmoother
from drill_env.estimation.rop_kf import PAPER_R_DIAG, RopKalmanFilter, q_at_rate
from drill_env.units import M_PER_H

__all__ = ["AdaptiveKF", "NoDynKF", "RTSSmoother", "RopKF", "SteadyStateKF", "linear_nis", "scaled_model"]


class RopKF(ModelObserver):
    """The paper's Kalman ROP estimator behind the observer interface (a :class:`RopKalmanFilter` inside).

    Args:
        dt_s: sample period [s].
        **model: ``q``, ``r`` (default: the paper's Q/R), ``x0``, ``P0``, ``scale_q_with_dt``, ``track_nis`` of
            :class:`~drill_env.estimation.observers.model.ModelObserver`.
    """

    name = "kf_paper"
    description = "paper's 4-state KF, paper Q/R"
    variants: ClassVar[Mapping[str, str]] = {"kf_tuned": "paper's 4-state KF, Q/R tuned on training seeds"}
    fixed: ClassVar[Mapping[str, Mapping[str, Any]]] = {
        "kf_tuned": {"q": tuned.TUNED_Q_DIAG, "r": tuned.TUNED_R_DIAG}
    }
    default_q = None  # the paper's Q and R
    default_r = None

    def __init__(self, dt_s: float, **model: Any) -> None:
        super().__init__(dt_s, **model)
        self.kf = RopKalmanFilter(dt_s=self.dt_s, q=self.Q, r=self.R, x0=self._x0, P0=self._P0)
        self.F, self.H, self.Q, self.R = self.kf.F, self.kf.H, self.kf.Q, self.kf.R
        self.reset()

    def start(self) -> None:
        self.kf.reset()

    def innovation_nis(self, y: np.ndarray, ok: np.ndarray) -> tuple[float, int]:
        return self.linear_nis(y)

    def predict(self) -> None:
        self.kf.predict()
        self.kf.t += 1

    def update(self, y: np.ndarray, ok: np.ndarray) -> None:
        self.kf.update(y)

    @property
    def x(self) -> np.ndarray:
        return self.kf.x

    @property
    def P(self) -> np.ndarray:
        return self.kf.P


class NoDynKF(Observer):
    """Constant-velocity KF on y1 alone (no dynamic-elongation channel): x = [ROP, MD̃].

    x(t+1) = [[1, 0], [Δt, 1]] x(t) + ξ, y1 = MD̃ = [0, 1] x + v; its depth state is the measured depth, so
    the dynamic elongation is neither estimated nor corrected.

    Args:
        dt_s: sample period [s].
        q: (q_ROP, q_MD) process variances per 0.01 s step (scaled by Δt / 0.01 s).
        r: y1 variance [m²].
        track_nis: compute :attr:`nis` at every update.
    """

    name = "kf_no_dyn"
    description = "2-state KF on y1 only (no dynamic-elongation channel)"
    state_fields = ("rop_m_per_s", "md_m")

    def __init__(
        self,
        dt_s: float,
        *,
        q: object = tuned.NO_DYN_Q_DIAG,
        r: float = PAPER_R_DIAG[0],
        x0: object = None,
        P0: object = None,
        track_nis: bool = False,
    ) -> None:
        super().__init__(dt_s, track_nis=track_nis)
        o = self.owner
        try:
            qd = np.asarray(q, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"{o}.q must be two variances (q_ROP, q_MD), got {q!r}") from None
        if qd.shape != (2,) or not np.all(np.isfinite(qd)) or np.any(qd < 0):
            raise ValueError(f"{o}.q must be two finite variances >= 0 (q_ROP, q_MD), got {q!r}")
        rr = check_real(o, "r", r, 0.0, math.inf, lo_open=True, hi_open=True, unit="m²")
        F = np.array([[1.0, 0.0], [self.dt_s, 1.0]])
        H = np.array([[0.0, 1.0]])
        self.F, self.Q, self.H, self.R = validate_model(
            F, q_at_rate(np.diag(qd), self.dt_s), H, [[rr]], owner=o
        )
        self._x0, self._P0 = check_state(o, x0, P0, 2, np.diag([(50.0 / M_PER_H) ** 2, 1.0]))
        self._y1 = np.empty((1, 1))
        self.reset()

    def innovation_nis(self, y: np.ndarray, ok: np.ndarray) -> tuple[float, int]:
        return linear_nis(self._x, self._P, self.F, self.Q, self.H, self.R, y[:1])  # type: ignore[arg-type]

    def predict(self) -> None:
        kf_predict_inplace(self._x[None], self._P[None], self.F, self.Q)  # type: ignore[index]

    def update(self, y: np.ndarray, ok: np.ndarray) -> None:
        if ok[0]:
            self._y1[0, 0] = y[0]
            kf_update_inplace(self._x[None], self._P[None], self._y1, self.H, self.R)  # type: ignore[index]


class SteadyStateKF(ModelObserver):
    """Constant-gain (stationary) Kalman filter: x = F x; x += K∞ (y − H x), K∞ from the DARE.

    A partial sample uses the column of K∞ of the channel present (the DARE of either channel alone has no
    stabilising solution: y2 alone does not see ROP, y1 alone cannot tell ROP from β_d). ``P`` is the
    stationary a-posteriori covariance after an update and is propagated (F P Fᵀ + Q) through missing samples.

    Args:
        dt_s: sample period [s].
        **model: ``q``, ``r`` (default: the tuned Q/R), ``x0``, ``scale_q_with_dt``, ``track_nis`` of
            :class:`~drill_env.estimation.observers.model.ModelObserver` (no ``P0``: P is the stationary one).
    """

    name = "kf_steady"
    description = "steady-state (DARE) gain KF, tuned Q/R"

    def __init__(self, dt_s: float, **model: Any) -> None:
        if "P0" in model:
            raise ValueError(f"{type(self).__name__}.P0 is not a parameter (P is the stationary covariance)")
        super().__init__(dt_s, **model)
        try:
            self.steady = steady_state_gain(self.F, self.H, self.Q, self.R)
        except ValueError as exc:
            raise ValueError(f"{self.owner}: {exc}") from None
        self.K = self.steady.K
        self._S = self.H @ self.steady.P_prior @ self.H.T + self.R
        self._Sinv = np.linalg.inv(self._S)
        self._P0 = self.steady.P_post
        self.reset()

    def predict(self) -> None:
        self._x = self.F @ self._x
        self._P = self.F @ self._P @ self.F.T + self.Q

    def predict_update(self, y: np.ndarray, ok: np.ndarray) -> None:
        self._x = self.F @ self._x  # the covariance after an update is the stationary one
        self.update(y, ok)

    def update(self, y: np.ndarray, ok: np.ndarray) -> None:
        x = self._x
        has1, has2 = ok[0], ok[1]
        e1 = (y[0] - (x[1] - x[2])) if has1 else 0.0
        e2 = (y[1] - x[2]) if has2 else 0.0
        x += self.K[:, 0] * e1 + self.K[:, 1] * e2
        self._P = self.steady.P_post.copy()
        if self.track_nis:
            if has1 and has2:
                e = np.array([e1, e2])
                self.nis, self.nis_dof = float(e @ self._Sinv @ e), 2
            else:
                i = 0 if has1 else 1
                self.nis, self.nis_dof = float((e1 if has1 else e2) ** 2 / self._S[i, i]), 1
