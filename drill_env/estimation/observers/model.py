"""The paper's 4-state model (eqs. 30–40) as the model-based observers share it.

* :func:`scaled_model` — (F, H, Q, R) at Δt with Q given per 0.01 s step and scaled by Δt / 0.01 s
  (:func:`~drill_env.estimation.rop_kf.q_at_rate`, the random-walk rule: variance grows linearly with time), so
  the same Q means the same process at 1 Hz; at Δt = 0.01 s the matrices are exactly the paper's. R is per
  sample and is not scaled.
* :func:`linear_nis` — the NIS of the coming linear update.
* :class:`ModelObserver` — the shared constructor of the observers on x = [ROP, Δz_bit, ΔL_dyn, β_d]: the model
  from (q, r, scale_q_with_dt), the initial state (x0, P0), a covariance; :class:`FusedModelObserver` for those
  whose prediction and correction are one compiled call.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numba
import numpy as np

from drill_env.estimation.observers import tuned
from drill_env.estimation.observers.base import NO_SAMPLE, Observer, check_state
from drill_env.estimation.rop_kf import STATE_FIELDS, default_P0, q_at_rate, rop_model

__all__ = [
    "CLASS_DEFAULT",
    "FusedModelObserver",
    "ModelObserver",
    "linear_nis",
    "present_rows",
    "scaled_model",
]


@numba.njit(cache=True, inline="always")
def present_rows(ok):  # pragma: no cover - compiled
    """Indices (int64) of the measurement channels present (``ok`` True), for the compiled updates."""
    m = 0
    for i in range(ok.shape[0]):
        if ok[i]:
            m += 1
    rows = np.empty(m, dtype=np.int64)
    r = 0
    for i in range(ok.shape[0]):
        if ok[i]:
            rows[r] = i
            r += 1
    return rows


def scaled_model(
    owner: str, dt_s: float, q: object, r: object, scale_q_with_dt: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The paper's (F, H, Q, R) at ``dt_s`` with Q given per 0.01 s step and scaled by Δt / 0.01 s."""
    if not isinstance(scale_q_with_dt, bool):
        raise ValueError(f"{owner}.scale_q_with_dt must be a bool, got {scale_q_with_dt!r}")
    try:
        F, H, Q, R = rop_model(dt_s, q, r)
    except ValueError as exc:
        raise ValueError(f"{owner}: {exc}") from None
    if scale_q_with_dt:
        Q = q_at_rate(Q, dt_s)
    return F, H, Q, R


def linear_nis(
    x: np.ndarray, P: np.ndarray, F: np.ndarray, Q: np.ndarray, H: np.ndarray, R: np.ndarray, y: np.ndarray
) -> tuple[float, int]:
    """NIS eᵀ S⁻¹ e of the coming update, from (x, P) before the prediction (NaN rows skipped)."""
    ok = np.isfinite(y)
    k = int(ok.sum())
    if k == 0:
        return math.nan, 0
    xp = F @ x
    Pp = F @ P @ F.T + Q
    Hk = H[ok]
    e = y[ok] - Hk @ xp
    S = Hk @ Pp @ Hk.T + R[np.ix_(ok, ok)]
    return float(e @ np.linalg.solve(S, e)), k


class _ClassDefault:
    """Marker of a keyword left at the class's default (``default_q`` / ``default_r``)."""

    def __repr__(self) -> str:
        return "<class default>"


CLASS_DEFAULT: Any = _ClassDefault()


class ModelObserver(Observer):
    """Base of the observers on the paper's 4-state model: ``F, H, Q, R``, ``_x0``, ``_P0`` set and checked.

    The keywords below are shared by every subclass (which takes them as ``**model``); a subclass writes only
    its own parameters, its ``default_q`` / ``default_r`` and its predict/update.

    Args:
        dt_s: sample period [s].
        q: process noise per 0.01 s step (length-4 diagonal or 4×4); default the class's ``default_q``
            (None is the paper's Q).
        r: measurement noise (length-2 diagonal or 2×2); default the class's ``default_r`` (None: the paper's).
        x0, P0: initial state and covariance (default zeros and
            :func:`~drill_env.estimation.rop_kf.default_P0`).
        scale_q_with_dt: scale Q by Δt / 0.01 s (module docstring).
        track_nis: compute :attr:`nis` at every update.
    """

    state_fields = STATE_FIELDS
    _P0: np.ndarray  # every model observer has a covariance
    _P: np.ndarray
    default_q: ClassVar[object] = tuned.TUNED_Q_DIAG
    default_r: ClassVar[object] = tuned.TUNED_R_DIAG

    def __init__(
        self,
        dt_s: float,
        *,
        q: object = CLASS_DEFAULT,
        r: object = CLASS_DEFAULT,
        x0: object = None,
        P0: object = None,
        scale_q_with_dt: bool = True,
        track_nis: bool = False,
    ) -> None:
        super().__init__(dt_s, track_nis=track_nis)
        q = self.default_q if q is CLASS_DEFAULT else q
        r = self.default_r if r is CLASS_DEFAULT else r
        self.F, self.H, self.Q, self.R = scaled_model(self.owner, self.dt_s, q, r, scale_q_with_dt)
        self._x0, self._P0 = check_state(self.owner, x0, P0, 4, default_P0())

    def linear_nis(self, y: np.ndarray) -> tuple[float, int]:
        """:func:`linear_nis` of the current state with this model."""
        return linear_nis(self.x, self.P, self.F, self.Q, self.H, self.R, y)  # type: ignore[arg-type]


class FusedModelObserver(ModelObserver):
    """A :class:`ModelObserver` whose prediction and correction are one compiled call: the subclass writes
    ``advance(y, ok) -> (NIS, dof)`` (``ok`` all False: prediction only, (NaN, 0))."""

    def advance(self, y: np.ndarray, ok: np.ndarray) -> tuple[float, int]:
        raise NotImplementedError(f"{self.owner}.advance")

    def predict(self) -> None:
        self.advance(self._y, NO_SAMPLE)

    def predict_update(self, y: np.ndarray, ok: np.ndarray) -> None:
        nis, dof = self.advance(y, ok)
        if self.track_nis:
            self.nis, self.nis_dof = nis, dof
