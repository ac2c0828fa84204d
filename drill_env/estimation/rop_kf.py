"""The paper's 4-state Kalman ROP estimator (Sui & Aadnøy 2025, §4, eqs. 30–47; PHYSICS.md §C).

State x = [ROP, Δz_bit, ΔL_dynamic, β_d] in SI units (m/s, m, m, m/s):

    ROP(t+1)   = ROP(t) + ξ1                                  (30)
    Δz_bit(t+1) = Δz_bit(t) + ROP(t) Δt + ξ2                    (31)
    ΔL_dyn(t+1) = ΔL_dyn(t) − β_d(t) Δt + ξ3                    (32)
    β_d(t+1)   = β_d(t) + ξ4                                    (33)

i.e. x(t+1) = A x(t) + ξ with (34)–(36)

    A = [[1, 0, 0, 0], [Δt, 1, 0, 0], [0, 0, 1, −Δt], [0, 0, 0, 1]]

and two measurements (38)–(40): y1 = MD̃ = Δz_bit − ΔL_dyn (corrected measured depth change, eq. 35) and
y2 = ΔL_dyn from eq. (22):

    C = [[0, 1, −1, 0], [0, 0, 1, 0]]

Paper defaults: Δt = 0.01 s, Q = diag(1e-8, 10^-7.5, 1e-1, 1e-9), R = diag(1e-4, 1e-3). The paper gives no
initial state; here x̂(−1|−1) = 0 and P(−1|−1) = diag((50 m/h)², 1 m², 1 m², (0.01 m/s)²): a broad prior that
the first few seconds of data overrule (the Case 2 scores skip the first 10 s).

The filter equations (41)–(47) are in :mod:`drill_env.estimation.kalman`; this module only builds the model and
wraps it. ROP is in m/s inside the filter; multiply by 3600 for m/h.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from drill_env.estimation.kalman import (
    SteadyState,
    _update_one,
    kf_predict_inplace,
    kf_run,
    kf_update_inplace,
    steady_state_gain,
    validate_model,
)
from drill_env.estimation.kalman import _scratch as _generic_scratch

__all__ = [
    "PAPER_DT_S",
    "PAPER_Q_DIAG",
    "PAPER_R_DIAG",
    "STATE_FIELDS",
    "RopKalmanFilter",
    "default_P0",
    "q_at_rate",
    "rop_kf_run",
    "rop_model",
]

PAPER_DT_S = 0.01  # [s] sample period of the paper's Case 2
PAPER_Q_DIAG = (1e-8, 10.0**-7.5, 1e-1, 1e-9)  # process noise variances (ROP, Δz_bit, ΔL_dyn, β_d), §5.2
PAPER_R_DIAG = (1e-4, 1e-3)  # measurement noise variances (y1 = MD̃ [m²], y2 = ΔL_dyn [m²]), §5.2
STATE_FIELDS = ("rop_m_per_s", "dz_bit_m", "dl_dyn_m", "beta_d_m_per_s")
N_STATE = 4
N_MEAS = 2


def _cov(name: str, value: object, n: int, default: tuple[float, ...]) -> np.ndarray:
    if value is None:
        return np.diag(np.asarray(default, dtype=np.float64))
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"rop_model.{name} must be a length-{n} diagonal or an ({n}, {n}) matrix") from None
    if arr.ndim == 0:
        raise ValueError(
            f"rop_model.{name} must be a length-{n} diagonal or an ({n}, {n}) matrix, got a scalar"
        )
    if arr.shape == (n,):
        if not np.all(np.isfinite(arr)) or np.any(arr < 0):
            raise ValueError(f"rop_model.{name} diagonal entries must be finite and >= 0, got {arr.tolist()}")
        return np.diag(arr)
    if arr.shape == (n, n):
        return arr.copy()
    raise ValueError(f"rop_model.{name} must have shape ({n},) or ({n}, {n}), got {arr.shape}")


def rop_model(
    dt_s: float = PAPER_DT_S, q: object = None, r: object = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The paper's model matrices ``(F, H, Q, R)`` = (A, C, Q, R) of eqs. (34)–(40).

    Args:
        dt_s: sample period Δt [s], in (0, 60].
        q: process noise covariance, a length-4 diagonal or a (4, 4) matrix; None is the paper's.
        r: measurement noise covariance, a length-2 diagonal or a (2, 2) matrix; None is the paper's.

    Raises:
        ValueError: naming the argument, for a bad Δt or a Q/R that is not symmetric PSD / PD.
    """
    dt = float(dt_s)
    if not np.isfinite(dt) or not 0.0 < dt <= 60.0:
        raise ValueError(f"rop_model.dt_s must be in (0, 60] s, got {dt_s!r}")
    F = np.eye(N_STATE)
    F[1, 0] = dt  # Δz_bit += ROP Δt  (31)
    F[2, 3] = -dt  # ΔL_dyn −= β_d Δt  (32)
    H = np.array([[0.0, 1.0, -1.0, 0.0], [0.0, 0.0, 1.0, 0.0]])  # (38)–(40)
    Q = _cov("q", q, N_STATE, PAPER_Q_DIAG)
    R = _cov("r", r, N_MEAS, PAPER_R_DIAG)
    F, Q, H, R = validate_model(F, Q, H, R, owner="rop_model")
    return F, H, Q, R


def q_at_rate(Q: np.ndarray, dt_s: float) -> np.ndarray:
    """The paper's Q is per 0.01 s step (Table 3): Q · Δt / 0.01 s keeps its per-second intensity at Δt.

    The one place this scaling is written; the env, the replay and the observers call it.
    """
    return Q * (float(dt_s) / PAPER_DT_S)


def default_P0() -> np.ndarray:
    """Initial covariance P(−1|−1) used when none is given (module docstring)."""
    return np.diag([(50.0 / 3600.0) ** 2, 1.0, 1.0, 0.01**2])


class RopKalmanFilter:
    """The paper's ROP Kalman filter, for one string or a batch of ``n_envs`` independent ones.

    ``step(y)`` runs one prediction (41, 43) and one update (42, 44–47, Joseph form) and returns x̂(t|t);
    ``y=None`` (or NaN entries) means no sample: the state is then the prediction only. ``filter(ys)`` runs a
    whole sequence in one compiled call. State units: ROP [m/s], Δz_bit [m], ΔL_dyn [m], β_d [m/s].

    Args:
        dt_s: sample period Δt [s] (paper: 0.01).
        q: process noise covariance (length-4 diagonal or 4×4); None is the paper's Q.
        r: measurement noise covariance (length-2 diagonal or 2×2); None is the paper's R.
        x0: initial state (4,); default zeros.
        P0: initial covariance (4, 4); default :func:`default_P0`.
        n_envs: number of independent filters in the batch (state arrays get a leading axis when > 1).

    Attributes:
        x: state estimate, (4,) or (n_envs, 4) — a view; assign to change it.
        P: covariance, (4, 4) or (n_envs, 4, 4).
        F, H, Q, R: the model matrices (A, C, Q, R of the paper).
    """

    def __init__(
        self,
        dt_s: float = PAPER_DT_S,
        q: object = None,
        r: object = None,
        x0: object = None,
        P0: object = None,
        n_envs: int = 1,
    ) -> None:
        if not isinstance(n_envs, (int, np.integer)) or isinstance(n_envs, bool) or n_envs < 1:
            raise ValueError(f"RopKalmanFilter.n_envs must be an integer >= 1, got {n_envs!r}")
        self.dt_s = float(dt_s)
        self.n_envs = int(n_envs)
        self.F, self.H, self.Q, self.R = rop_model(dt_s, q, r)
        x0_arr = np.zeros(N_STATE) if x0 is None else np.asarray(x0, dtype=np.float64)
        if x0_arr.shape != (N_STATE,) or not np.all(np.isfinite(x0_arr)):
            raise ValueError(f"RopKalmanFilter.x0 must be 4 finite values, got {x0!r}")
        P0_arr = default_P0() if P0 is None else np.asarray(P0, dtype=np.float64)
        if P0_arr.shape != (N_STATE, N_STATE) or not np.all(np.isfinite(P0_arr)):
            raise ValueError(f"RopKalmanFilter.P0 must be a finite (4, 4) matrix, got shape {P0_arr.shape}")
        if not np.allclose(P0_arr, P0_arr.T) or np.linalg.eigvalsh(0.5 * (P0_arr + P0_arr.T)).min() < 0:
            raise ValueError("RopKalmanFilter.P0 must be symmetric positive semi-definite")
        self._x0 = x0_arr
        self._P0 = P0_arr
        self.reset()

    # -- state ------------------------------------------------------------------------------------------------
    def reset(self, env_ids: object = None) -> None:
        """Restore x0, P0 for all filters (or only for ``env_ids`` of the batch)."""
        if env_ids is None or not hasattr(self, "_x"):
            self._x = np.tile(self._x0, (self.n_envs, 1))
            self._P = np.tile(self._P0, (self.n_envs, 1, 1))
            self.t = 0
            return
        ids = np.asarray(env_ids, dtype=np.int64)
        self._x[ids] = self._x0
        self._P[ids] = self._P0

    @property
    def x(self) -> np.ndarray:
        return self._x[0] if self.n_envs == 1 else self._x

    @x.setter
    def x(self, value: object) -> None:
        arr = np.asarray(value, dtype=np.float64)
        self._x[...] = arr.reshape(self._x.shape) if arr.size == self._x.size else arr

    @property
    def P(self) -> np.ndarray:
        return self._P[0] if self.n_envs == 1 else self._P

    @P.setter
    def P(self, value: object) -> None:
        arr = np.asarray(value, dtype=np.float64)
        self._P[...] = arr.reshape(self._P.shape) if arr.size == self._P.size else arr

    @property
    def rop_m_per_h(self) -> np.ndarray | float:
        """Current ROP estimate [m/h]."""
        v = self._x[:, 0] * 3600.0
        return float(v[0]) if self.n_envs == 1 else v

    # -- filtering --------------------------------------------------------------------------------------------
    def _y(self, y: object) -> np.ndarray:
        try:
            arr = np.asarray(y, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError("RopKalmanFilter.step: y must be real numbers [MD̃ m, ΔL_dyn m]") from None
        if arr.size != self.n_envs * N_MEAS:
            raise ValueError(
                f"RopKalmanFilter.step: y must have shape ({N_MEAS},) or ({self.n_envs}, {N_MEAS}), got {arr.shape}"
            )
        if np.any(np.isinf(arr)):
            raise ValueError("RopKalmanFilter.step: y must be finite or NaN (missing), got an infinite value")
        return np.ascontiguousarray(arr.reshape(self.n_envs, N_MEAS))

    def predict(self) -> None:
        """x̂(t|t−1) = A x̂ (41); P(t|t−1) = A P Aᵀ + Q (43)."""
        kf_predict_inplace(self._x, self._P, self.F, self.Q)

    def update(self, y: object | None) -> None:
        """Correct with y = [MD̃, ΔL_dyn] (42, 44–47); None or NaN entries skip."""
        if y is None:
            return
        kf_update_inplace(self._x, self._P, self._y(y), self.H, self.R)

    def step(self, y: object | None) -> np.ndarray:
        """Predict, then update with ``y``; returns a copy of x̂(t|t)."""
        y_arr = None if y is None else self._y(y)  # validate before touching the state
        self.predict()
        if y_arr is not None:
            kf_update_inplace(self._x, self._P, y_arr, self.H, self.R)
        self.t += 1
        return self.x.copy()

    def filter(
        self, ys: object, *, return_cov_diag: bool = False
    ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """Filter a sequence from the current state in one compiled call and keep the final state.

        Args:
            ys: (T, 2) for one filter or (n_envs, T, 2) for the batch; NaN entries are missing samples.
            return_cov_diag: also return the diagonal of P(t|t) at every step.

        Returns:
            x̂(t|t) as (T, 4) or (n_envs, T, 4) [and the covariance diagonals of the same shape].
        """
        arr = np.asarray(ys, dtype=np.float64)
        single = arr.ndim == 2
        if single:
            arr = arr[None]
        if arr.ndim != 3 or arr.shape[0] != self.n_envs or arr.shape[2] != N_MEAS:
            raise ValueError(
                f"RopKalmanFilter.filter: ys must have shape (T, 2) or ({self.n_envs}, T, 2), got {np.asarray(ys).shape}"
            )
        if np.any(np.isinf(arr)):
            raise ValueError(
                "RopKalmanFilter.filter: ys must be finite or NaN (missing), got an infinite value"
            )
        if return_cov_diag:
            xs, pdiag, x, P = kf_run(
                self._x, self._P, self.F, self.Q, self.H, self.R, np.ascontiguousarray(arr), True
            )
            self._x[...] = x
            self._P[...] = P
        else:  # the structured kernel (same equations, in place)
            xs = np.empty((arr.shape[0], arr.shape[1], N_STATE))
            pdiag = np.empty((0, 0, N_STATE))
            rop_kf_run(self._x, self._P, self.dt_s, self.Q, self.R, np.ascontiguousarray(arr), xs, True)
        self.t += arr.shape[1]
        if single and self.n_envs == 1:
            xs, pdiag = xs[0], pdiag[0] if return_cov_diag else pdiag
        return (xs, pdiag) if return_cov_diag else xs

    # -- steady state -----------------------------------------------------------------------------------------
    def steady_state(self) -> SteadyState:
        """K∞, the a-priori P∞ (DARE solution) and the a-posteriori P at steady state."""
        return steady_state_gain(self.F, self.H, self.Q, self.R)

    def steady_state_gain(self) -> np.ndarray:
        """The stationary gain K∞ (4, 2) = P∞ Cᵀ (C P∞ Cᵀ + R)⁻¹ with P∞ from the DARE (eqs. 43, 45, 46)."""
        return self.steady_state().K


# ---------------------------------------------------------------------------------------------------------------
# Structured kernel for the paper's model: the same equations (41)–(47), Joseph form, with the sparsity of
# A = I + Δt e₁e₀ᵀ − Δt e₂e₃ᵀ and C = [[0, 1, −1, 0], [0, 0, 1, 0]] written out (about 3x fewer flops than the
# generic kernel). Steps where an entry of y is missing fall back to the generic masked update. Equal to
# :func:`drill_env.estimation.kalman.kf_run` on the paper's model to round-off (tests/estimation).
# ---------------------------------------------------------------------------------------------------------------


@numba.njit(cache=True)
def rop_kf_run(x0, P0, dt, Q, R, y, out_x, store):  # pragma: no cover - compiled
    """Filter (B, T, 2) measurements in place from x0 (B, 4), P0 (B, 4, 4) (overwritten with the final state);
    writes x̂(t|t) into ``out_x`` (B, T, 4) when ``store``. Q (4, 4) and R (2, 2) are the model covariances."""
    F = np.eye(4)
    F[1, 0] = dt
    F[2, 3] = -dt
    H = np.zeros((2, 4))
    H[0, 1], H[0, 2], H[1, 2] = 1.0, -1.0, 1.0
    scratch = _generic_scratch(4, 2)
    PHt = np.empty((4, 2))
    K = np.empty((4, 2))
    M = np.empty((4, 4))
    W = np.empty((4, 2))
    r00, r01, r11 = R[0, 0], R[0, 1], R[1, 1]
    for b in range(y.shape[0]):
        x = x0[b]
        P = P0[b]
        for t in range(y.shape[1]):
            # (41) x̂(t|t−1) = A x̂
            x[1] += dt * x[0]
            x[2] -= dt * x[3]
            # (43) P(t|t−1) = A P Aᵀ + Q: rows then columns of A acting (row1 += dt row0, row2 −= dt row3)
            for j in range(4):
                P[1, j] += dt * P[0, j]
                P[2, j] -= dt * P[3, j]
            for i in range(4):
                P[i, 1] += dt * P[i, 0]
                P[i, 2] -= dt * P[i, 3]
            for i in range(4):
                for j in range(4):
                    P[i, j] += Q[i, j]
            y1, y2 = y[b, t, 0], y[b, t, 1]
            if math.isfinite(y1) and math.isfinite(y2):
                # P Cᵀ (4×2) and S = C P Cᵀ + R (45)
                for i in range(4):
                    PHt[i, 0] = P[i, 1] - P[i, 2]
                    PHt[i, 1] = P[i, 2]
                s00 = PHt[1, 0] - PHt[2, 0] + r00
                s01 = PHt[2, 0] + r01
                s11 = PHt[2, 1] + r11
                det = s00 * s11 - s01 * s01
                if not det > 0.0:
                    raise ValueError(
                        "Kalman update: innovation covariance S = C P Cᵀ + R is not positive definite"
                    )
                inv = 1.0 / det
                i00, i01, i11 = s11 * inv, -s01 * inv, s00 * inv
                # (46) K = P Cᵀ S⁻¹
                for i in range(4):
                    K[i, 0] = PHt[i, 0] * i00 + PHt[i, 1] * i01
                    K[i, 1] = PHt[i, 0] * i01 + PHt[i, 1] * i11
                # (44), (47)
                e1 = y1 - (x[1] - x[2])
                e2 = y2 - x[2]
                for i in range(4):
                    x[i] += K[i, 0] * e1 + K[i, 1] * e2
                # Joseph form: M = (I − K C) P = P − K (P Cᵀ)ᵀ; P = M + (K R − M Cᵀ) Kᵀ (upper triangle, mirrored)
                for i in range(4):
                    for j in range(4):
                        M[i, j] = P[i, j] - K[i, 0] * PHt[j, 0] - K[i, 1] * PHt[j, 1]
                for i in range(4):
                    W[i, 0] = K[i, 0] * r00 + K[i, 1] * r01 - (M[i, 1] - M[i, 2])
                    W[i, 1] = K[i, 0] * r01 + K[i, 1] * r11 - M[i, 2]
                for i in range(4):
                    for j in range(i, 4):
                        v = M[i, j] + W[i, 0] * K[j, 0] + W[i, 1] * K[j, 1]
                        P[i, j] = v
                        P[j, i] = v
            else:
                _generic_update(x, P, y[b], t, H, R, scratch)
            if store:
                for i in range(4):
                    out_x[b, t, i] = x[i]


@numba.njit(cache=True)
def _generic_update(x, P, yb, t, H, R, scratch):  # pragma: no cover - compiled
    """The generic masked update of :mod:`drill_env.estimation.kalman` for one filter (missing entries)."""
    _xt, _T, e, Hm, Rm, PHt, L, dinv, K, M, W = scratch
    _update_one(x, P, yb, t, H, R, e, Hm, Rm, PHt, L, dinv, K, M, W, 4, 2)
