"""The paper's 4-state Kalman ROP estimator (Sui & Aadnøy 2025, §4, eqs. 30–47; docs/physics.md §C).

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
from typing import Any, NamedTuple

import numba
import numpy as np

from drill_env.estimation.kalman import (
    KernelSteps,
    SteadyState,
    kf_run,
    measurement,
    steady_state_gain,
    validate_model,
)
from drill_env.estimation.kf_kernels import _scratch as _generic_scratch
from drill_env.estimation.kf_kernels import _update_one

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


class _BatchView:
    """A batch array attribute of :class:`RopKalmanFilter` (``_x`` (B, 4), ``_P`` (B, 4, 4)): element 0 when the
    filter is single (``n_envs`` 1), else the whole batch; set in place (a value of the batch's size is reshaped to
    it, another is broadcast)."""

    def __init__(self, attr: str) -> None:
        self.attr = attr

    def __get__(self, obj: Any, owner: type | None = None) -> np.ndarray:
        if obj is None:
            return self  # type: ignore[return-value]  # the class attribute: the descriptor itself
        arr: np.ndarray = getattr(obj, self.attr)
        return arr[0] if obj.n_envs == 1 else arr

    def __set__(self, obj: Any, value: object) -> None:
        arr, dst = np.asarray(value, dtype=np.float64), getattr(obj, self.attr)
        dst[...] = arr.reshape(dst.shape) if arr.size == dst.size else arr


class RopKalmanFilter(KernelSteps):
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

    x = _BatchView("_x")
    """x̂ [ROP m/s, Δz_bit m, ΔL_dyn m, β_d m/s]: (4,) of a single filter, (n_envs, 4) of a batch (settable)."""
    P = _BatchView("_P")
    """The covariance of x̂: (4, 4) of a single filter, (n_envs, 4, 4) of a batch (settable)."""

    @property
    def rop_m_per_h(self) -> np.ndarray | float:
        """Current ROP estimate [m/h]."""
        v = self._x[:, 0] * 3600.0
        return float(v[0]) if self.n_envs == 1 else v

    # -- filtering --------------------------------------------------------------------------------------------
    def _model(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return self.F, self.Q, self.H, self.R

    def _measurement(self, y: object) -> np.ndarray:
        """y = [MD̃, ΔL_dyn] (2,) of a single filter or (n_envs, 2), as the (n_envs, 2) the kernels take."""
        n, m = self.n_envs, N_MEAS
        shape = "have shape ({1},) or ({0}, {1}), got"
        arr = measurement("RopKalmanFilter.step", y, n * m, "real numbers [MD̃ m, ΔL_dyn m]", shape, n, m)
        return np.ascontiguousarray(arr.reshape(n, m))

    def step(self, y: object | None) -> np.ndarray:
        """Predict (41, 43), then update with y = [MD̃, ΔL_dyn] (42, 44–47); returns a copy of x̂(t|t). A refused
        ``y`` (ValueError) leaves the filter as it was."""
        out = super().step(y)
        self.t += 1
        return out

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


class X4(NamedTuple):
    """The state x̂ (ROP, Δz_bit, ΔL_dyn, β_d) in registers."""

    x0: float
    x1: float
    x2: float
    x3: float


class M4(NamedTuple):
    """A 4 × 4 matrix (P or Q) in registers, row by row."""

    p00: float
    p01: float
    p02: float
    p03: float
    p10: float
    p11: float
    p12: float
    p13: float
    p20: float
    p21: float
    p22: float
    p23: float
    p30: float
    p31: float
    p32: float
    p33: float


@numba.njit(cache=True, inline="always")
def _load_m4(P):  # pragma: no cover - compiled
    return M4(P[0, 0], P[0, 1], P[0, 2], P[0, 3], P[1, 0], P[1, 1], P[1, 2], P[1, 3], P[2, 0], P[2, 1], P[2, 2],
              P[2, 3], P[3, 0], P[3, 1], P[3, 2], P[3, 3])  # fmt: skip


@numba.njit(cache=True, inline="always")
def _store(x, P, s, c):  # pragma: no cover - compiled
    """Write the register state ``s`` (:class:`X4`) and covariance ``c`` (:class:`M4`) into the arrays."""
    x[0], x[1], x[2], x[3] = s.x0, s.x1, s.x2, s.x3
    P[0, 0], P[0, 1], P[0, 2], P[0, 3] = c.p00, c.p01, c.p02, c.p03
    P[1, 0], P[1, 1], P[1, 2], P[1, 3] = c.p10, c.p11, c.p12, c.p13
    P[2, 0], P[2, 1], P[2, 2], P[2, 3] = c.p20, c.p21, c.p22, c.p23
    P[3, 0], P[3, 1], P[3, 2], P[3, 3] = c.p30, c.p31, c.p32, c.p33


@numba.njit(cache=True, inline="always")
def _apply_a(v0, v1, v2, v3, dt):  # pragma: no cover - compiled
    """A v for the paper's A = I + Δt e₁e₀ᵀ − Δt e₂e₃ᵀ (eq. 34 discretised): (v₀, v₁ + Δt v₀, v₂ − Δt v₃, v₃)."""
    return v0, v1 + dt * v0, v2 - dt * v3, v3


@numba.njit(cache=True, inline="always")
def _predict(s, c, q, dt):  # pragma: no cover - compiled
    """(41) x̂(t|t−1) = A x̂ and (43) P(t|t−1) = A P Aᵀ + Q: A on every column of P, then on every row of A P,
    then + Q (in this order: the numbers of the array form, bit for bit)."""
    x0, x1, x2, x3 = _apply_a(s.x0, s.x1, s.x2, s.x3, dt)
    p00, p01, p02, p03, p10, p11, p12, p13, p20, p21, p22, p23, p30, p31, p32, p33 = c
    p00, p10, p20, p30 = _apply_a(p00, p10, p20, p30, dt)  # A P, column by column
    p01, p11, p21, p31 = _apply_a(p01, p11, p21, p31, dt)
    p02, p12, p22, p32 = _apply_a(p02, p12, p22, p32, dt)
    p03, p13, p23, p33 = _apply_a(p03, p13, p23, p33, dt)
    p00, p01, p02, p03 = _apply_a(p00, p01, p02, p03, dt)  # (A P) Aᵀ, row by row
    p10, p11, p12, p13 = _apply_a(p10, p11, p12, p13, dt)
    p20, p21, p22, p23 = _apply_a(p20, p21, p22, p23, dt)
    p30, p31, p32, p33 = _apply_a(p30, p31, p32, p33, dt)
    return X4(x0, x1, x2, x3), M4(
        p00 + q.p00, p01 + q.p01, p02 + q.p02, p03 + q.p03, p10 + q.p10, p11 + q.p11, p12 + q.p12, p13 + q.p13,
        p20 + q.p20, p21 + q.p21, p22 + q.p22, p23 + q.p23, p30 + q.p30, p31 + q.p31, p32 + q.p32, p33 + q.p33,
    )  # fmt: skip


@numba.njit(cache=True, inline="always")
def _correct4(s, c, r, y1, y2):  # pragma: no cover - compiled
    """(44)–(47) with both entries of y finite, Joseph form: (ok, x̂(t|t), P(t|t)); ok False if S = C P Cᵀ + R is
    not positive definite. ``r`` = (R₀₀, R₀₁, R₁₁)."""
    r00, r01, r11 = r
    p00, p01, p02, p03, _p10, p11, p12, p13, _p20, p21, p22, p23, _p30, p31, p32, p33 = c
    # P Cᵀ (4×2) and S = C P Cᵀ + R (45)
    h00, h01, h10, h11, h20, h21, h30, h31 = p01 - p02, p02, p11 - p12, p12, p21 - p22, p22, p31 - p32, p32
    s00 = h10 - h20 + r00
    s01 = h20 + r01
    s11 = h21 + r11
    det = s00 * s11 - s01 * s01
    if not det > 0.0:
        return False, s, c
    inv = 1.0 / det
    i00, i01, i11 = s11 * inv, -s01 * inv, s00 * inv
    # (46) K = P Cᵀ S⁻¹
    k00, k01 = h00 * i00 + h01 * i01, h00 * i01 + h01 * i11
    k10, k11 = h10 * i00 + h11 * i01, h10 * i01 + h11 * i11
    k20, k21 = h20 * i00 + h21 * i01, h20 * i01 + h21 * i11
    k30, k31 = h30 * i00 + h31 * i01, h30 * i01 + h31 * i11
    # (44), (47)
    e1 = y1 - (s.x1 - s.x2)
    e2 = y2 - s.x2
    xn = X4(s.x0 + (k00 * e1 + k01 * e2), s.x1 + (k10 * e1 + k11 * e2), s.x2 + (k20 * e1 + k21 * e2),
            s.x3 + (k30 * e1 + k31 * e2))  # fmt: skip
    # Joseph form: M = (I − K C) P = P − K (P Cᵀ)ᵀ; P = M + (K R − M Cᵀ) Kᵀ (upper triangle, mirrored), row by
    # row (the entries of P and M that no later line reads are not computed: 0.0 stands in for them)
    hc0, hc1 = (h00, h10, h20, h30), (h01, h11, h21, h31)  # the columns of P Cᵀ
    kc0, kc1 = (k00, k10, k20, k30), (k01, k11, k21, k31)  # the columns of K
    m00, m01, m02, m03 = _rank2((p00, p01, p02, p03), -k00, hc0, -k01, hc1)
    _, m11, m12, m13 = _rank2((0.0, p11, p12, p13), -k10, hc0, -k11, hc1)
    _, m21, m22, m23 = _rank2((0.0, p21, p22, p23), -k20, hc0, -k21, hc1)
    _, m31, m32, m33 = _rank2((0.0, p31, p32, p33), -k30, hc0, -k31, hc1)
    w00, w01 = _kr_minus_mct(k00, k01, r, m01, m02)  # W = K R − M Cᵀ, row by row
    w10, w11 = _kr_minus_mct(k10, k11, r, m11, m12)
    w20, w21 = _kr_minus_mct(k20, k21, r, m21, m22)
    w30, w31 = _kr_minus_mct(k30, k31, r, m31, m32)
    q00, q01, q02, q03 = _rank2((m00, m01, m02, m03), w00, kc0, w01, kc1)
    _, q11, q12, q13 = _rank2((0.0, m11, m12, m13), w10, kc0, w11, kc1)
    _, _, q22, q23 = _rank2((0.0, 0.0, m22, m23), w20, kc0, w21, kc1)
    _, _, _, q33 = _rank2((0.0, 0.0, 0.0, m33), w30, kc0, w31, kc1)
    return True, xn, M4(q00, q01, q02, q03, q01, q11, q12, q13, q02, q12, q22, q23, q03, q13, q23, q33)


@numba.njit(cache=True, inline="always")
def _rank2(v, a, u, b, w):  # pragma: no cover - compiled
    """The row ``v + a u + b w`` (4-tuples), each entry summed as (v + a u) + b w: a row of M = P − K (P Cᵀ)ᵀ
    (a, b = −K's row) or of P(t|t) = M + W Kᵀ (a, b = W's row) in the Joseph form."""
    return (v[0] + a * u[0] + b * w[0], v[1] + a * u[1] + b * w[1], v[2] + a * u[2] + b * w[2],
            v[3] + a * u[3] + b * w[3])  # fmt: skip


@numba.njit(cache=True, inline="always")
def _kr_minus_mct(ka, kb, r, m1, m2):  # pragma: no cover - compiled
    """A row of W = K R − M Cᵀ for C = [[0, 1, −1, 0], [0, 0, 1, 0]]: K's row (ka, kb), R = (R₀₀, R₀₁, R₁₁), M's
    entries m₁, m₂ of that row."""
    return ka * r[0] + kb * r[1] - (m1 - m2), ka * r[1] + kb * r[2] - m2


@numba.njit(cache=True)
def rop_kf_run(x0, P0, dt, Q, R, y, out_x, store):  # pragma: no cover - compiled
    """Filter (B, T, 2) measurements in place from x0 (B, 4), P0 (B, 4, 4) (overwritten with the final state);
    writes x̂(t|t) into ``out_x`` (B, T, 4) when ``store``. Q (4, 4) and R (2, 2) are the model covariances."""
    H = np.zeros((2, 4))
    H[0, 1], H[0, 2], H[1, 2] = 1.0, -1.0, 1.0
    scratch = _generic_scratch(4, 2)
    for b in range(y.shape[0]):
        if not _rop_kf_one(x0[b], P0[b], (dt, Q, R, H), y[b], (out_x, b, store), scratch):
            raise ValueError("Kalman update: innovation covariance S = C P Cᵀ + R is not positive definite")


@numba.njit(cache=True, error_model="numpy")
def _rop_kf_one(x, P, model, yb, out, scratch):  # pragma: no cover - compiled
    """Filter b of :func:`rop_kf_run` over its T samples ``yb`` (T, 2) with ``model`` = (Δt, Q, R, H), x (4,) and
    P (4, 4) held in registers between samples (the same operations in the same order as the array form they
    replaced: the same numbers bit for bit, about twice as fast); ``out`` = (out_x, b, store): x̂(t|t) into
    ``out_x[b]`` when ``store``. Returns False if S = C P Cᵀ + R is not positive definite."""
    dt, Q, R, H = model
    out_x, b, store = out
    s, c, q = X4(x[0], x[1], x[2], x[3]), _load_m4(P), _load_m4(Q)
    r = (R[0, 0], R[0, 1], R[1, 1])
    for t in range(yb.shape[0]):
        s, c = _predict(s, c, q, dt)
        y1, y2 = yb[t, 0], yb[t, 1]
        if math.isfinite(y1) and math.isfinite(y2):
            ok, s, c = _correct4(s, c, r, y1, y2)
            if not ok:
                return False
        else:  # a missing entry: the generic masked update on the arrays
            _store(x, P, s, c)
            _generic_update(x, P, yb, t, H, R, scratch)
            s, c = X4(x[0], x[1], x[2], x[3]), _load_m4(P)
        if store:
            out_x[b, t, 0], out_x[b, t, 1], out_x[b, t, 2], out_x[b, t, 3] = s.x0, s.x1, s.x2, s.x3
    _store(x, P, s, c)
    return True


@numba.njit(cache=True)
def _generic_update(x, P, yb, t, H, R, scratch):  # pragma: no cover - compiled
    """The generic masked update of :mod:`drill_env.estimation.kf_kernels` for one filter (missing entries), out
    of line: inlined, it would slow the structured path."""
    _update_one(x, P, yb, t, H, R, scratch, 4, 2)
