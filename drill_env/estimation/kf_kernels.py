"""Compiled kernels of the generic linear Kalman filter (:mod:`drill_env.estimation.kalman`: the equations, the
missing-data rule and the layout are in its docstring; paper §4.2, eqs. 41–47).

The per-element helpers take the filter's scratch arrays as one :class:`Scratch` tuple and the sizes n, m; they
are inlined into their callers, which call them with literal sizes for the paper's model (n = 4, m = 2).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

__all__ = [
    "Scratch",
    "kf_predict",
    "kf_predict_inplace",
    "kf_run",
    "kf_update",
    "kf_update_inplace",
]


class Scratch(NamedTuple):
    """Scratch arrays of one filter step (allocated once per kernel call by :func:`_scratch`)."""

    xt: np.ndarray  # (n,) A x̂
    T: np.ndarray  # (n, n) A P
    e: np.ndarray  # (m,) innovation (44)
    Hm: np.ndarray  # (m, n) C with missing rows zeroed
    Rm: np.ndarray  # (m, m) R with missing rows decoupled
    PHt: np.ndarray  # (n, m) P Cᵀ
    L: np.ndarray  # (m, m) LDLᵀ factor of S (45)
    dinv: np.ndarray  # (m,) 1/D
    K: np.ndarray  # (n, m) gain (46)
    M: np.ndarray  # (n, n) (I − K C) P
    W: np.ndarray  # (n, m) K R − M Cᵀ


# ---------------------------------------------------------------------------------------------------------------
# Compiled kernels: one element of the batch
# ---------------------------------------------------------------------------------------------------------------


# The helpers take the sizes n, m as arguments and are inlined into their callers, which call them with literal
# sizes for the paper's model (n = 4, m = 2): LLVM then unrolls the fixed-size loops (about 4x faster than
# the same code with run-time sizes). Any other size runs the same code with run-time bounds.
_SPECIAL_N = 4  # state dimension of the paper's ROP model (eq. 34)
_SPECIAL_M = 2  # measurement dimension of the paper's ROP model (eq. 40)


@numba.njit(cache=True, inline="always")
def _sym_plus_abt(P, base, A, B, n, k):  # pragma: no cover - compiled
    """``P = base + A Bᵀ`` for a result known to be symmetric: the upper triangle summed in the order base, then
    A[i, 0] B[j, 0], A[i, 1] B[j, 1], …, and mirrored (exactly symmetric). ``P`` must not alias ``A`` or ``B``.
    The last step of (43) and of the Joseph-form update."""
    for i in range(n):
        for j in range(i, n):
            s = base[i, j]
            for a in range(k):
                s += A[i, a] * B[j, a]
            P[i, j] = s
            P[j, i] = s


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
    # (43) P(t|t−1) = A P Aᵀ + Q = Q + (A P) Aᵀ, built on the upper triangle and mirrored (exactly symmetric)
    for i in range(n):
        for j in range(n):
            s = 0.0
            for k in range(n):
                s += F[i, k] * P[k, j]
            T[i, j] = s
    _sym_plus_abt(P, Q, T, F, n, n)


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
def _correct(x, P, sc, n, m):  # pragma: no cover - compiled
    """Correction with the masked Cm = Hm, Rm of :func:`_mask_rows` (in :class:`Scratch` ``sc``), in place: eqs.
    (45)–(47), Joseph form."""
    e, Hm, Rm, PHt, L, dinv, K, M, W = sc.e, sc.Hm, sc.Rm, sc.PHt, sc.L, sc.dinv, sc.K, sc.M, sc.W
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
    _sym_plus_abt(P, M, W, K, n, m)


@numba.njit(cache=True, inline="always")
def _update_one(x, P, y, t, H, R, sc, n, m):  # pragma: no cover - compiled
    """Correction for one element with the finite entries of ``y[t]`` (no-op if none is finite)."""
    if _mask_rows(x, y, t, H, R, sc.e, sc.Hm, sc.Rm, n, m) > 0:
        _correct(x, P, sc, n, m)
    # else no sample: x̂(t|t) = x̂(t|t−1) and P(t|t) = P(t|t−1)


@numba.njit(cache=True, inline="always")
def _run_loop(x, P, model, y, out, sc, n, m):  # pragma: no cover - compiled
    """Predict then update along the time axis of y (B, T, m) with ``model`` = (F, Q, H, R), storing x̂(t|t) and,
    when ``out`` = (xs, pdiag) has a non-empty pdiag, diag P(t|t)."""
    F, Q, H, R = model
    xs, pdiag = out
    store_cov_diag = pdiag.shape[0] > 0
    # the scratch arrays taken out of the tuple once, not at every step: measured 1.4-1.6x on kf_run (64 x 2000)
    xt, T, e, Hm, Rm = sc.xt, sc.T, sc.e, sc.Hm, sc.Rm
    for b in range(y.shape[0]):
        xb = x[b]
        Pb = P[b]
        yb = y[b]
        for t in range(y.shape[1]):
            _predict_one(xb, Pb, F, Q, xt, T, n)
            if _mask_rows(xb, yb, t, H, R, e, Hm, Rm, n, m) > 0:  # _update_one, its extraction hoisted
                _correct(xb, Pb, sc, n, m)
            for i in range(n):
                xs[b, t, i] = xb[i]
            if store_cov_diag:
                for i in range(n):
                    pdiag[b, t, i] = Pb[i, i]


@numba.njit(cache=True)
def _scratch(n, m):  # pragma: no cover - compiled
    """:class:`Scratch` of one filter step (allocated once per kernel call, never per element or step)."""
    return Scratch(
        np.empty(n), np.empty((n, n)), np.empty(m), np.empty((m, n)), np.empty((m, m)), np.empty((n, m)),
        np.empty((m, m)), np.empty(m), np.empty((n, m)), np.empty((n, n)), np.empty((n, m)),
    )  # fmt: skip


@numba.njit(cache=True)
def _check_matrix(A, rows, cols, message):  # pragma: no cover - compiled
    if A.shape[0] != rows or A.shape[1] != cols:
        raise ValueError(message)


@numba.njit(cache=True)
def _check_state(x, P):  # pragma: no cover - compiled
    """The state dimension n of x (B, n), after checking that P is (B, n, n)."""
    n = x.shape[1]
    if P.shape[0] != x.shape[0] or P.shape[1] != n or P.shape[2] != n:
        raise ValueError("P must have shape (B, n, n) with B, n from x (B, n)")
    return n


@numba.njit(cache=True)
def _check_predict_shapes(x, P, F, Q):  # pragma: no cover - compiled
    n = _check_state(x, P)
    _check_matrix(F, n, n, "F must have shape (n, n) with n from x (B, n)")
    _check_matrix(Q, n, n, "Q must have shape (n, n) with n from x (B, n)")


@numba.njit(cache=True)
def _check_update_shapes(x, P, m, H, R):  # pragma: no cover - compiled
    n = _check_state(x, P)
    _check_matrix(H, m, n, "H must have shape (m, n) with m from y and n from x")
    _check_matrix(R, m, m, "R must have shape (m, m) with m from y")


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
    sc = _scratch(n, m)
    if n == _SPECIAL_N and m == _SPECIAL_M:
        for b in range(x.shape[0]):
            _update_one(x[b], P[b], y, b, H, R, sc, _SPECIAL_N, _SPECIAL_M)
    else:
        for b in range(x.shape[0]):
            _update_one(x[b], P[b], y, b, H, R, sc, n, m)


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
    sc = _scratch(n, m)
    if n == _SPECIAL_N and m == _SPECIAL_M:
        _run_loop(x, P, (F, Q, H, R), y, (xs, pdiag), sc, _SPECIAL_N, _SPECIAL_M)
    else:
        _run_loop(x, P, (F, Q, H, R), y, (xs, pdiag), sc, n, m)
    return xs, pdiag, x, P
