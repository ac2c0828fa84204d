"""Generic linear Kalman filter: batched numba kernels plus a thin class (paper §4.2, eqs. 41–47; docs/physics.md §C).

The model is x(t+1) = F x(t) + ξ(t), y(t) = H x(t) + v(t) with ξ ~ N(0, Q), v ~ N(0, R). The paper writes F as A
and H as C, and its input term B u is zero (eq. 37), so the prediction here carries no input. One filter step
is a prediction (eqs. 41, 43) followed by a correction (eqs. 42, 44–47):

    x̂(t|t−1) = A x̂(t−1|t−1) (+ B u(t−1), zero here)      (41)
    ŷ(t)      = C x̂(t|t−1)                                 (42)
    P(t|t−1)  = A P(t−1|t−1) Aᵀ + Q                        (43)
    e(t)      = y(t) − ŷ(t)                                (44)
    S(t)      = C P(t|t−1) Cᵀ + R                          (45)
    K(t)      = P(t|t−1) Cᵀ S⁻¹(t)                         (46)
    x̂(t|t)    = x̂(t|t−1) + K(t) e(t)                       (47)
    P(t|t)    = (I − K C) P(t|t−1) (I − K C)ᵀ + K R Kᵀ      (Joseph form)

The paper prints the short covariance update P(t|t) = (I − K C) P(t|t−1). Both are equal for the optimal gain;
the Joseph form stays symmetric positive semi-definite under round-off and for sub-optimal gains, so it is the
one used here (DESIGN.md, estimator bullet).

Missing data: an entry of y that is NaN removes that measurement row for that step (the update uses the finite
rows of y with the matching rows of H and the sub-block of R); an all-NaN row is no update at all, so the
state is the pure prediction (sensor dropout).

Layout: x is (B, n), P is (B, n, n), y is (B, m) per step or (B, T, m) for a sequence; F, Q (n, n), H (m, n) and
R (m, m) are shared by the batch. The kernels are ``@numba.njit(cache=True)`` and may be called from other
compiled code; they do not validate Q/R definiteness (the class and :func:`validate_model` do) but do check
shapes, since compiled code does not bounds-check.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.linalg

from drill_env.estimation.kf_kernels import (  # the compiled kernels, re-exported
    kf_predict,
    kf_predict_inplace,
    kf_run,
    kf_update,
    kf_update_inplace,
)

__all__ = [
    "KalmanFilter",
    "SteadyState",
    "kf_predict",
    "kf_predict_inplace",
    "kf_run",
    "kf_update",
    "kf_update_inplace",
    "observability_matrix",
    "steady_state_gain",
    "validate_model",
]

# ---------------------------------------------------------------------------------------------------------------
# Validation (Python side)
# ---------------------------------------------------------------------------------------------------------------

_SYM_RTOL = 1e-10  # relative symmetry tolerance of covariance matrices
_PSD_RTOL = 1e-12  # min eigenvalue allowed down to −_PSD_RTOL·max|eigenvalue| (round-off)


def _array(owner: str, name: str, value: object) -> np.ndarray:
    """``value`` as a new float64 C-contiguous array, or ``ValueError`` naming it."""
    try:
        return np.array(value, dtype=np.float64, order="C", copy=True)
    except (TypeError, ValueError):
        raise ValueError(f"{owner}.{name} must be a real array, got {value!r}") from None


def _matrix(owner: str, name: str, value: object, shape: tuple[int, ...]) -> np.ndarray:
    """A float64 C-contiguous finite copy of ``value`` with the given shape, or ``ValueError`` naming it."""
    arr = _array(owner, name, value)
    if arr.shape != shape:
        raise ValueError(f"{owner}.{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{owner}.{name} must be finite, got {arr!r}")
    return arr


def _check_covariance(owner: str, name: str, M: np.ndarray, *, definite: bool) -> None:
    """Symmetric and positive semi-definite (``definite=False``) or positive definite (``definite=True``)."""
    scale = max(1.0, float(np.max(np.abs(M)))) if M.size else 1.0
    if not np.allclose(M, M.T, rtol=0.0, atol=_SYM_RTOL * scale):
        raise ValueError(f"{owner}.{name} must be symmetric, got {M!r}")
    eig = np.linalg.eigvalsh(M)
    kind = "positive definite" if definite else "positive semi-definite"
    tol = _PSD_RTOL * max(float(np.max(np.abs(eig))), np.finfo(float).tiny)
    if (definite and eig[0] <= 0.0) or (not definite and eig[0] < -tol):
        raise ValueError(f"{owner}.{name} must be symmetric {kind}; its smallest eigenvalue is {eig[0]:g}")
    if definite:
        try:
            np.linalg.cholesky(M)
        except np.linalg.LinAlgError:
            raise ValueError(f"{owner}.{name} must be symmetric {kind} (Cholesky failed)") from None


def measurement(where: str, y: object, size: int, real: str, shape: str, *fill: object) -> np.ndarray:
    """``y`` as a float64 array of ``size`` values, finite or NaN (missing), or ``ValueError``: ``"<where>: y must
    be <real>"``, ``"<where>: y must <shape> <y's shape>"`` or an infinite value. ``real`` and ``shape`` are
    ``str.format`` templates of ``fill``, filled only for an error (this runs at every filter step)."""
    try:
        arr: np.ndarray | None = np.asarray(y, dtype=np.float64)
    except (TypeError, ValueError):
        arr = None
    why = (
        "be " + real.format(*fill) if arr is None
        else f"{shape.format(*fill)} {arr.shape}" if arr.size != size
        else "be finite or NaN (missing), got an infinite value" if np.any(np.isinf(arr))
        else ""
    )  # fmt: skip
    if arr is None or why:
        raise ValueError(f"{where}: y must {why}")
    return arr


class _ModelMatrix:
    """A model matrix attribute of :class:`KalmanFilter` (stored as ``_<name>``): set through :func:`_matrix` with
    the shape of the two named sizes, and checked as a covariance when ``definite`` is not None."""

    def __init__(self, rows: str, cols: str, definite: bool | None = None) -> None:
        self.rows, self.cols, self.definite = rows, cols, definite
        self.name = self.attr = ""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name, self.attr = name, f"_{name}"

    def __get__(self, obj: object, owner: type | None = None) -> np.ndarray:
        if obj is None:
            return self  # type: ignore[return-value]  # the class attribute: the descriptor itself
        return getattr(obj, self.attr)

    def __set__(self, obj: object, value: object) -> None:
        arr = _matrix("KalmanFilter", self.name, value, (getattr(obj, self.rows), getattr(obj, self.cols)))
        if self.definite is not None:
            _check_covariance("KalmanFilter", self.name, arr, definite=self.definite)
        setattr(obj, self.attr, arr)


def validate_model(
    F: object, Q: object, H: object, R: object, *, owner: str = "model"
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Check and convert a linear-Gaussian model; returns float64 copies ``(F, Q, H, R)``.

    Raises:
        ValueError: naming the parameter when a shape is wrong, an entry is not finite, Q is not symmetric
            positive semi-definite or R is not symmetric positive definite.
    """
    F_arr = _array(owner, "F", F)
    if F_arr.ndim != 2 or F_arr.shape[0] != F_arr.shape[1] or F_arr.shape[0] < 1:
        raise ValueError(f"{owner}.F must be a square (n, n) matrix, got shape {F_arr.shape}")
    n = F_arr.shape[0]
    H_arr = _array(owner, "H", H)
    if H_arr.ndim != 2 or H_arr.shape[1] != n or H_arr.shape[0] < 1:
        raise ValueError(f"{owner}.H must have shape (m, {n}), got shape {H_arr.shape}")
    m = H_arr.shape[0]
    F_out = _matrix(owner, "F", F, (n, n))
    Q_out = _matrix(owner, "Q", Q, (n, n))
    H_out = _matrix(owner, "H", H, (m, n))
    R_out = _matrix(owner, "R", R, (m, m))
    _check_covariance(owner, "Q", Q_out, definite=False)
    _check_covariance(owner, "R", R_out, definite=True)
    return F_out, Q_out, H_out, R_out


# ---------------------------------------------------------------------------------------------------------------
# Steady state and observability
# ---------------------------------------------------------------------------------------------------------------


class SteadyState(NamedTuple):
    """Stationary Kalman filter of a time-invariant model."""

    K: np.ndarray  # (n, m) K∞ = P∞ Hᵀ (H P∞ Hᵀ + R)⁻¹, eq. (46) at steady state
    P_prior: np.ndarray  # (n, n) P∞ = P(t|t−1) at steady state, solution of the DARE
    P_post: np.ndarray  # (n, n) P(t|t) at steady state, (I − K∞ H) P∞ (I − K∞ H)ᵀ + K∞ R K∞ᵀ


def steady_state_gain(F: object, H: object, Q: object, R: object) -> SteadyState:
    """Steady-state gain and covariances from the discrete algebraic Riccati equation.

    The a-priori covariance P∞ solves P = F P Fᵀ − F P Hᵀ (H P Hᵀ + R)⁻¹ H P Fᵀ + Q, which is scipy's DARE in the
    dual form ``solve_discrete_are(F.T, H.T, Q, R)``; then K∞ = P∞ Hᵀ (H P∞ Hᵀ + R)⁻¹ (eqs. 45–46) and the
    a-posteriori P(t|t) follows from the Joseph form. The running filter converges to these when (F, H) is
    detectable and (F, Q^½) stabilisable.

    Args:
        F: (n, n) state transition (the paper's A).
        H: (m, n) measurement matrix (the paper's C).
        Q: (n, n) symmetric PSD process noise covariance.
        R: (m, m) symmetric PD measurement noise covariance.

    Raises:
        ValueError: naming the parameter for bad shapes/values, or if the DARE has no stabilising solution.
    """
    F_a, Q_a, H_a, R_a = validate_model(F, Q, H, R, owner="steady_state_gain")
    try:
        P_prior = scipy.linalg.solve_discrete_are(F_a.T, H_a.T, Q_a, R_a)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ValueError(
            f"steady_state_gain: the Riccati equation has no stabilising solution for these F, H, Q, R ({exc})"
        ) from None
    P_prior = 0.5 * (P_prior + P_prior.T)
    S = H_a @ P_prior @ H_a.T + R_a
    K = scipy.linalg.solve(S, H_a @ P_prior, assume_a="pos").T
    I_KH = np.eye(F_a.shape[0]) - K @ H_a
    P_post = I_KH @ P_prior @ I_KH.T + K @ R_a @ K.T
    return SteadyState(K=K, P_prior=P_prior, P_post=0.5 * (P_post + P_post.T))


def observability_matrix(A: object, C: object) -> np.ndarray:
    """O = [C; C A; C A²; …; C Aⁿ⁻¹], shape (n·m, n); (A, C) is observable iff rank O = n (docs/physics.md §C.2).

    Raises:
        ValueError: if A is not square or C does not have n columns.
    """
    A_arr = np.asarray(A, dtype=np.float64)
    C_arr = np.asarray(C, dtype=np.float64)
    if A_arr.ndim != 2 or A_arr.shape[0] != A_arr.shape[1]:
        raise ValueError(f"observability_matrix.A must be square (n, n), got shape {A_arr.shape}")
    n = A_arr.shape[0]
    if C_arr.ndim != 2 or C_arr.shape[1] != n:
        raise ValueError(f"observability_matrix.C must have shape (m, {n}), got shape {C_arr.shape}")
    blocks = [C_arr]
    for _ in range(n - 1):
        blocks.append(blocks[-1] @ A_arr)
    return np.vstack(blocks)


# ---------------------------------------------------------------------------------------------------------------
# Thin class
# ---------------------------------------------------------------------------------------------------------------


class KernelSteps:
    """``predict`` / ``update`` / ``step`` of a filter whose state ``_x`` (B, n) and covariance ``_P`` (B, n, n) the
    compiled in-place kernels advance (:class:`KalmanFilter`, :class:`~drill_env.estimation.RopKalmanFilter`).
    A subclass gives its model as :meth:`_model` = (F, Q, H, R) and checks a sample in :meth:`_measurement`
    ((B, m), ValueError naming the filter); a refused sample changes nothing."""

    _x: np.ndarray
    _P: np.ndarray

    def _model(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover - abstract
        raise NotImplementedError

    def _measurement(self, y: object) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def predict(self) -> None:
        """x̂(t|t−1) = A x̂ (41); P(t|t−1) = A P Aᵀ + Q (43) (A is ``F``)."""
        F, Q, _, _ = self._model()
        kf_predict_inplace(self._x, self._P, F, Q)

    def update(self, y: object | None) -> None:
        """Correct with the sample ``y`` (eqs. 42, 44–47, Joseph form); None or NaN entries skip."""
        if y is not None:
            self._correct(self._measurement(y))

    def step(self, y: object | None) -> np.ndarray:
        """Predict, then update with ``y``; returns a copy of x̂(t|t). ``y`` is checked before the prediction, so a
        refused sample (ValueError) leaves the filter as it was."""
        y_arr = None if y is None else self._measurement(y)
        self.predict()
        if y_arr is not None:
            self._correct(y_arr)
        return np.array(self._x[0] if self._x.shape[0] == 1 else self._x)

    def _correct(self, y: np.ndarray) -> None:
        _, _, H, R = self._model()
        kf_update_inplace(self._x, self._P, y, H, R)


class KalmanFilter(KernelSteps):
    """One linear Kalman filter over the compiled kernels, with filterpy-like attributes.

    Attributes (validated on assignment; mutating an array in place bypasses the check):
        x: (dim_x,) state estimate. Default zeros.
        P: (dim_x, dim_x) symmetric PSD covariance. Default identity.
        F: (dim_x, dim_x) state transition (the paper's A). Default identity.
        Q: (dim_x, dim_x) symmetric PSD process noise. Default identity.
        H: (dim_z, dim_x) measurement matrix (the paper's C). Default zeros.
        R: (dim_z, dim_z) symmetric PD measurement noise. Default identity.

    ``predict()`` applies eqs. (41), (43); ``update(y)`` eqs. (42), (44)–(47) with the Joseph form, where
    ``y=None`` means no sample and NaN entries are skipped; ``step(y)`` is predict then update.
    """

    def __init__(self, dim_x: int, dim_z: int) -> None:
        for name, v in (("dim_x", dim_x), ("dim_z", dim_z)):
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < 1:
                raise ValueError(f"KalmanFilter.{name} must be an integer >= 1, got {v!r}")
        self.dim_x = int(dim_x)
        self.dim_z = int(dim_z)
        self._x = np.zeros((1, self.dim_x))
        self._P = np.eye(self.dim_x)[None, :, :].copy()
        self._F = np.eye(self.dim_x)
        self._Q = np.eye(self.dim_x)
        self._H = np.zeros((self.dim_z, self.dim_x))
        self._R = np.eye(self.dim_z)

    # -- attributes -------------------------------------------------------------------------------------------
    @property
    def x(self) -> np.ndarray:
        return self._x[0]

    @x.setter
    def x(self, value: object) -> None:
        arr = _array("KalmanFilter", "x", value)
        if arr.shape == (self.dim_x, 1):  # accept filterpy's column vector
            arr = arr[:, 0]
        self._x[0] = _matrix("KalmanFilter", "x", arr, (self.dim_x,))

    @property
    def P(self) -> np.ndarray:
        return self._P[0]

    @P.setter
    def P(self, value: object) -> None:
        P = _matrix("KalmanFilter", "P", value, (self.dim_x, self.dim_x))
        _check_covariance("KalmanFilter", "P", P, definite=False)
        self._P[0] = P

    F = _ModelMatrix("dim_x", "dim_x")
    Q = _ModelMatrix("dim_x", "dim_x", definite=False)
    H = _ModelMatrix("dim_z", "dim_x")
    R = _ModelMatrix("dim_z", "dim_z", definite=True)

    # -- filtering --------------------------------------------------------------------------------------------
    def _measurement(self, y: object) -> np.ndarray:
        n = self.dim_z
        arr = measurement(
            "KalmanFilter.update", y, n, "a real array of {} values", "have {} values, got shape", n
        )
        return arr.reshape(1, n)

    def _model(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return self._F, self._Q, self._H, self._R

    def steady_state_gain(self) -> SteadyState:
        """K∞, P∞ (a priori) and P(t|t) at steady state for the current F, H, Q, R (:func:`steady_state_gain`)."""
        return steady_state_gain(self._F, self._H, self._Q, self._R)
