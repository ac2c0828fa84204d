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

import math
from typing import NamedTuple

import numba
import numpy as np
import scipy.linalg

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
# Compiled kernels: one element of the batch
# ---------------------------------------------------------------------------------------------------------------


# The helpers take the sizes n, m as arguments and are inlined into their callers, which call them with literal
# sizes for the paper's model (n = 4, m = 2): LLVM then unrolls the fixed-size loops (about 4x faster than
# the same code with run-time sizes). Any other size runs the same code with run-time bounds.
_SPECIAL_N = 4  # state dimension of the paper's ROP model (eq. 34)
_SPECIAL_M = 2  # measurement dimension of the paper's ROP model (eq. 40)


@numba.njit(cache=True, inline="always")
def _predict_one(x, P, F, Q, xt, T, n):  # pragma: no cover - compiled
    """Prediction for one element, in place: eqs. (41) and (43). ``xt`` (n,), ``T`` (n, n) are scratch."""
    # (41) x̂(t|t−1) = A x̂(t−1|t−1)   (B u = 0, eq. 37)
    for i in range(n):
        s = 0.0
        for k in range(n):
            s += F[i, k] * x[k]
        xt[i] = s
    for i in range(n):
        x[i] = xt[i]
    # (43) P(t|t−1) = A P Aᵀ + Q, built on the upper triangle and mirrored (exactly symmetric)
    for i in range(n):
        for j in range(n):
            s = 0.0
            for k in range(n):
                s += F[i, k] * P[k, j]
            T[i, j] = s
    for i in range(n):
        for j in range(i, n):
            s = Q[i, j]
            for k in range(n):
                s += T[i, k] * F[j, k]
            P[i, j] = s
            P[j, i] = s


@numba.njit(cache=True, inline="always")
def _mask_rows(x, y, t, H, R, e, Hm, Rm, n, m):  # pragma: no cover - compiled
    """Innovation (eqs. 42, 44) for the row ``y[t]`` with missing (non-finite) entries decoupled.

    For a missing row i the copy Hm gets a zero row, e_i = 0 and Rm gets a unit diagonal and zero coupling in
    row and column i. Then S is block diagonal, the i-th column of P Cᵀ is zero and so is the i-th gain column:
    the update equals the one with the finite rows of C and the matching block of R only (exactly; the extra
    terms are exact zeros), while the compiled code keeps the fixed sizes n, m. Returns the number of finite
    entries. (Indexing ``y[t, i]`` and keeping a single code path keeps the compiled loop ~3x faster.)
    """
    mf = 0
    for i in range(m):
        fi = math.isfinite(y[t, i])
        if fi:
            mf += 1
        # (42) ŷ_i = C_i x̂(t|t−1);  (44) e_i = y_i − ŷ_i
        s = 0.0
        for j in range(n):
            h = H[i, j] if fi else 0.0
            Hm[i, j] = h
            s += h * x[j]
        e[i] = (y[t, i] - s) if fi else 0.0
        for j in range(m):
            if fi and math.isfinite(y[t, j]):
                Rm[i, j] = R[i, j]
            else:
                Rm[i, j] = 1.0 if i == j else 0.0
    return mf


@numba.njit(cache=True, inline="always")
def _correct(x, P, e, Hm, Rm, PHt, L, dinv, K, M, W, n, m):  # pragma: no cover - compiled
    """Correction with the masked Cm = Hm, Rm of :func:`_mask_rows`, in place: eqs. (45)–(47), Joseph form.

    ``PHt``, ``K``, ``W`` (n, m), ``L`` (m, m), ``dinv`` (m,) and ``M`` (n, n) are scratch.
    """
    # PHt = P(t|t−1) Cmᵀ  (n × m)
    for i in range(n):
        for a in range(m):
            s = 0.0
            for k in range(n):
                s += P[i, k] * Hm[a, k]
            PHt[i, a] = s
    # (45) S = Cm P Cmᵀ + Rm (lower triangle), factorised in place as S = L D Lᵀ with unit lower L (the
    # diagonal of L holds D, dinv holds 1/D). D > 0 iff S is positive definite (always, when R is PD, P PSD).
    for a in range(m):
        for b in range(a + 1):
            s = Rm[a, b]
            for k in range(n):
                s += Hm[a, k] * PHt[k, b]
            L[a, b] = s
    for j in range(m):
        d = L[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k] * L[k, k]
        if not d > 0.0:
            raise ValueError("Kalman update: innovation covariance S = C P Cᵀ + R is not positive definite")
        L[j, j] = d
        dinv[j] = 1.0 / d
        for i in range(j + 1, m):
            s = L[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k] * L[k, k]
            L[i, j] = s * dinv[j]
    # (46) K = P Cmᵀ S⁻¹: each row k_r solves S k_rᵀ = (PHt)_rᵀ (S symmetric): L z = b, then Lᵀ k = D⁻¹ z
    for r in range(n):
        for a in range(m):
            s = PHt[r, a]
            for k in range(a):
                s -= L[a, k] * K[r, k]
            K[r, a] = s
        for a in range(m - 1, -1, -1):
            s = K[r, a] * dinv[a]
            for k in range(a + 1, m):
                s -= L[k, a] * K[r, k]
            K[r, a] = s
    # (47) x̂(t|t) = x̂(t|t−1) + K e
    for i in range(n):
        s = 0.0
        for a in range(m):
            s += K[i, a] * e[a]
        x[i] += s
    # Joseph form P(t|t) = (I − K C) P (I − K C)ᵀ + K R Kᵀ (the paper prints the short form (I − K C) P),
    # evaluated in factored order: M = (I − K C) P = P − K (P Cᵀ)ᵀ, then
    # M (I − K C)ᵀ + K R Kᵀ = M + (K R − M Cᵀ) Kᵀ on the upper triangle, mirrored (exactly symmetric).
    for i in range(n):
        for j in range(n):
            s = P[i, j]
            for a in range(m):
                s -= K[i, a] * PHt[j, a]
            M[i, j] = s
    for i in range(n):  # W = K Rm − M Cmᵀ
        for a in range(m):
            s = 0.0
            for b in range(m):
                s += K[i, b] * Rm[b, a]
            for k in range(n):
                s -= M[i, k] * Hm[a, k]
            W[i, a] = s
    for i in range(n):
        for j in range(i, n):
            s = M[i, j]
            for a in range(m):
                s += W[i, a] * K[j, a]
            P[i, j] = s
            P[j, i] = s


@numba.njit(cache=True, inline="always")
def _update_one(x, P, y, t, H, R, e, Hm, Rm, PHt, L, dinv, K, M, W, n, m):  # pragma: no cover - compiled
    """Correction for one element with the finite entries of ``y[t]`` (no-op if none is finite)."""
    if _mask_rows(x, y, t, H, R, e, Hm, Rm, n, m) > 0:
        _correct(x, P, e, Hm, Rm, PHt, L, dinv, K, M, W, n, m)
    # else no sample: x̂(t|t) = x̂(t|t−1) and P(t|t) = P(t|t−1)


@numba.njit(cache=True, inline="always")
def _run_loop(x, P, F, Q, H, R, y, xs, pdiag, store_cov_diag, scratch, n, m):  # pragma: no cover - compiled
    """Predict then update along the time axis of y (B, T, m), storing x̂(t|t) (and diag P(t|t))."""
    xt, T, e, Hm, Rm, PHt, L, dinv, K, M, W = scratch
    for b in range(y.shape[0]):
        xb = x[b]
        Pb = P[b]
        yb = y[b]
        for t in range(y.shape[1]):
            _predict_one(xb, Pb, F, Q, xt, T, n)
            _update_one(xb, Pb, yb, t, H, R, e, Hm, Rm, PHt, L, dinv, K, M, W, n, m)
            for i in range(n):
                xs[b, t, i] = xb[i]
            if store_cov_diag:
                for i in range(n):
                    pdiag[b, t, i] = Pb[i, i]


@numba.njit(cache=True)
def _scratch(n, m):  # pragma: no cover - compiled
    """Scratch arrays of one filter step (allocated once per kernel call, never per element or step)."""
    return (
        np.empty(n),  # xt: A x̂
        np.empty((n, n)),  # T: A P
        np.empty(m),  # e: innovation (44)
        np.empty((m, n)),  # Hm: C with missing rows zeroed
        np.empty((m, m)),  # Rm: R with missing rows decoupled
        np.empty((n, m)),  # PHt: P Cᵀ
        np.empty((m, m)),  # L: LDLᵀ factor of S (45)
        np.empty(m),  # dinv: 1/D
        np.empty((n, m)),  # K: gain (46)
        np.empty((n, n)),  # M: (I − K C) P
        np.empty((n, m)),  # W: K R − M Cᵀ
    )


@numba.njit(cache=True)
def _check_predict_shapes(x, P, F, Q):  # pragma: no cover - compiled
    n = x.shape[1]
    if P.shape[0] != x.shape[0] or P.shape[1] != n or P.shape[2] != n:
        raise ValueError("P must have shape (B, n, n) with B, n from x (B, n)")
    if F.shape[0] != n or F.shape[1] != n:
        raise ValueError("F must have shape (n, n) with n from x (B, n)")
    if Q.shape[0] != n or Q.shape[1] != n:
        raise ValueError("Q must have shape (n, n) with n from x (B, n)")


@numba.njit(cache=True)
def _check_update_shapes(x, P, m, H, R):  # pragma: no cover - compiled
    n = x.shape[1]
    if P.shape[0] != x.shape[0] or P.shape[1] != n or P.shape[2] != n:
        raise ValueError("P must have shape (B, n, n) with B, n from x (B, n)")
    if H.shape[0] != m or H.shape[1] != n:
        raise ValueError("H must have shape (m, n) with m from y and n from x")
    if R.shape[0] != m or R.shape[1] != m:
        raise ValueError("R must have shape (m, m) with m from y")


# ---------------------------------------------------------------------------------------------------------------
# Compiled kernels: public batched API
# ---------------------------------------------------------------------------------------------------------------


@numba.njit(cache=True)
def kf_predict_inplace(x, P, F, Q):  # pragma: no cover - compiled
    """Prediction step for a batch, in place (eqs. 41, 43).

    Args:
        x: (B, n) a-posteriori states x̂(t−1|t−1), overwritten by x̂(t|t−1).
        P: (B, n, n) covariances P(t−1|t−1), overwritten by P(t|t−1).
        F: (n, n) state transition A (eq. 36 for the ROP model).
        Q: (n, n) symmetric process noise covariance (its upper triangle is used).
    """
    _check_predict_shapes(x, P, F, Q)
    n = x.shape[1]
    xt = np.empty(n)
    T = np.empty((n, n))
    if n == _SPECIAL_N:
        for b in range(x.shape[0]):
            _predict_one(x[b], P[b], F, Q, xt, T, _SPECIAL_N)
    else:
        for b in range(x.shape[0]):
            _predict_one(x[b], P[b], F, Q, xt, T, n)


@numba.njit(cache=True)
def kf_update_inplace(x, P, y, H, R):  # pragma: no cover - compiled
    """Correction step for a batch, in place (eqs. 42, 44–47, Joseph-form covariance).

    Args:
        x: (B, n) predicted states x̂(t|t−1), overwritten by x̂(t|t).
        P: (B, n, n) predicted covariances, overwritten by P(t|t).
        y: (B, m) measurements; NaN entries are skipped (partial update), an all-NaN row is no update.
        H: (m, n) measurement matrix C (eq. 40 for the ROP model).
        R: (m, m) symmetric positive definite measurement noise covariance.
    """
    m = y.shape[1]
    _check_update_shapes(x, P, m, H, R)
    if y.shape[0] != x.shape[0]:
        raise ValueError("y must have shape (B, m) with B from x (B, n)")
    n = x.shape[1]
    _xt, _T, e, Hm, Rm, PHt, L, dinv, K, M, W = _scratch(n, m)
    if n == _SPECIAL_N and m == _SPECIAL_M:
        for b in range(x.shape[0]):
            _update_one(x[b], P[b], y, b, H, R, e, Hm, Rm, PHt, L, dinv, K, M, W, _SPECIAL_N, _SPECIAL_M)
    else:
        for b in range(x.shape[0]):
            _update_one(x[b], P[b], y, b, H, R, e, Hm, Rm, PHt, L, dinv, K, M, W, n, m)


@numba.njit(cache=True)
def kf_predict(x, P, F, Q):  # pragma: no cover - compiled
    """Pure prediction (eqs. 41, 43): returns new ``(x, P)`` and leaves the inputs untouched."""
    xn = x.copy()
    Pn = P.copy()
    kf_predict_inplace(xn, Pn, F, Q)
    return xn, Pn


@numba.njit(cache=True)
def kf_update(x, P, y, H, R):  # pragma: no cover - compiled
    """Pure correction (eqs. 42, 44–47, Joseph form): returns new ``(x, P)``; NaN entries of y are skipped."""
    xn = x.copy()
    Pn = P.copy()
    kf_update_inplace(xn, Pn, y, H, R)
    return xn, Pn


@numba.njit(cache=True)
def kf_run(x0, P0, F, Q, H, R, y, store_cov_diag):  # pragma: no cover - compiled
    """Filter whole sequences in one compiled call: predict then update at every step.

    Args:
        x0: (B, n) initial a-posteriori states x̂(−1|−1) (the state before the first sample).
        P0: (B, n, n) initial covariances.
        F, Q, H, R: shared model matrices (see :func:`kf_predict_inplace`, :func:`kf_update_inplace`).
        y: (B, T, m) measurements; NaN entries are skipped as in :func:`kf_update_inplace`.
        store_cov_diag: also return the diagonal of P(t|t) at every step.

    Returns:
        ``(xs, pdiag, x_final, P_final)``: xs (B, T, n) the estimates x̂(t|t); pdiag (B, T, n) the diagonals of
        P(t|t), or an empty (0, 0, n) array when ``store_cov_diag`` is false; the state and covariance after the
        last step (new arrays; the inputs are untouched).
    """
    nb = y.shape[0]
    nt = y.shape[1]
    m = y.shape[2]
    n = x0.shape[1]
    _check_predict_shapes(x0, P0, F, Q)
    _check_update_shapes(x0, P0, m, H, R)
    if nb != x0.shape[0]:
        raise ValueError("y must have shape (B, T, m) with B from x0 (B, n)")
    x = x0.copy()
    P = P0.copy()
    xs = np.empty((nb, nt, n))
    if store_cov_diag:
        pdiag = np.empty((nb, nt, n))
    else:
        pdiag = np.empty((0, 0, n))
    scratch = _scratch(n, m)
    if n == _SPECIAL_N and m == _SPECIAL_M:
        _run_loop(x, P, F, Q, H, R, y, xs, pdiag, store_cov_diag, scratch, _SPECIAL_N, _SPECIAL_M)
    else:
        _run_loop(x, P, F, Q, H, R, y, xs, pdiag, store_cov_diag, scratch, n, m)
    return xs, pdiag, x, P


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


class KalmanFilter:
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

    @property
    def F(self) -> np.ndarray:
        return self._F

    @F.setter
    def F(self, value: object) -> None:
        self._F = _matrix("KalmanFilter", "F", value, (self.dim_x, self.dim_x))

    @property
    def Q(self) -> np.ndarray:
        return self._Q

    @Q.setter
    def Q(self, value: object) -> None:
        Q = _matrix("KalmanFilter", "Q", value, (self.dim_x, self.dim_x))
        _check_covariance("KalmanFilter", "Q", Q, definite=False)
        self._Q = Q

    @property
    def H(self) -> np.ndarray:
        return self._H

    @H.setter
    def H(self, value: object) -> None:
        self._H = _matrix("KalmanFilter", "H", value, (self.dim_z, self.dim_x))

    @property
    def R(self) -> np.ndarray:
        return self._R

    @R.setter
    def R(self, value: object) -> None:
        R = _matrix("KalmanFilter", "R", value, (self.dim_z, self.dim_z))
        _check_covariance("KalmanFilter", "R", R, definite=True)
        self._R = R

    # -- filtering --------------------------------------------------------------------------------------------
    def _measurement(self, y: object) -> np.ndarray:
        try:
            arr = np.asarray(y, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError(f"KalmanFilter.update: y must be a real array of {self.dim_z} values") from None
        if arr.shape != (self.dim_z,):
            raise ValueError(
                f"KalmanFilter.update: y must have {self.dim_z} values, got shape {np.asarray(y).shape}"
            )
        if np.any(np.isinf(arr)):
            raise ValueError("KalmanFilter.update: y must be finite or NaN (missing), got an infinite value")
        return arr[None, :]

    def predict(self) -> None:
        """x̂(t|t−1) = F x̂ (41), P(t|t−1) = F P Fᵀ + Q (43)."""
        kf_predict_inplace(self._x, self._P, self._F, self._Q)

    def update(self, y: object | None) -> None:
        """Correct with measurement ``y`` (dim_z,) (eqs. 42, 44–47, Joseph form); None or NaN entries skip."""
        if y is None:
            return
        kf_update_inplace(self._x, self._P, self._measurement(y), self._H, self._R)

    def step(self, y: object | None) -> np.ndarray:
        """Predict then update; returns a copy of the a-posteriori state x̂(t|t)."""
        self.predict()
        self.update(y)
        return self.x.copy()

    def steady_state_gain(self) -> SteadyState:
        """K∞, P∞ (a priori) and P(t|t) at steady state for the current F, H, Q, R (:func:`steady_state_gain`)."""
        return steady_state_gain(self._F, self._H, self._Q, self._R)
