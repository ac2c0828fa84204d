"""Kalman filter checks against independent implementations (plain NumPy here, filterpy where installed)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from drill_env.estimation import (
    KalmanFilter,
    RopKalmanFilter,
    kf_predict,
    kf_run,
    kf_update,
    observability_matrix,
    rop_model,
    steady_state_gain,
)


def reference_kf(x0, P0, F, Q, H, R, ys):
    """Textbook KF written independently: inverse-based gain, Joseph update, NaN rows dropped."""
    x, P = x0.copy(), P0.copy()
    out_x, out_p = [], []
    n = x.size
    for y in ys:
        x = F @ x
        P = F @ P @ F.T + Q
        ok = np.isfinite(y)
        if ok.any():
            Hk, Rk = H[ok], R[np.ix_(ok, ok)]
            S = Hk @ P @ Hk.T + Rk
            K = P @ Hk.T @ np.linalg.inv(S)
            x = x + K @ (y[ok] - Hk @ x)
            A = np.eye(n) - K @ Hk
            P = A @ P @ A.T + K @ Rk @ K.T
        out_x.append(x.copy())
        out_p.append(P.copy())
    return np.array(out_x), np.array(out_p)


def random_model(rng, n, m):
    F = np.eye(n) + 0.1 * rng.standard_normal((n, n))
    H = rng.standard_normal((m, n))
    A = rng.standard_normal((n, n))
    Q = 0.01 * A @ A.T + 1e-3 * np.eye(n)
    B = rng.standard_normal((m, m))
    R = 0.1 * B @ B.T + 0.05 * np.eye(m)
    return F, Q, H, R


@pytest.mark.parametrize(("n", "m"), [(4, 2), (3, 1), (5, 3)])
def test_kf_run_equals_independent_numpy_filter(n, m):
    rng = np.random.default_rng(n * 10 + m)
    F, Q, H, R = random_model(rng, n, m)
    T = 200
    ys = rng.standard_normal((T, m))
    ys[rng.random((T, m)) < 0.15] = np.nan  # scattered dropouts
    ys[50] = np.nan  # one step with no sample at all
    x0 = rng.standard_normal(n)
    P0 = np.eye(n) * 2.0
    ref_x, ref_p = reference_kf(x0, P0, F, Q, H, R, ys)
    xs, pdiag, _x, P = kf_run(x0[None], P0[None], F, Q, H, R, ys[None], True)
    np.testing.assert_allclose(xs[0], ref_x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(pdiag[0], np.diagonal(ref_p, axis1=1, axis2=2), rtol=0, atol=1e-9)
    np.testing.assert_allclose(P[0], ref_p[-1], atol=1e-9)


def test_rop_filter_matches_filterpy_on_random_sequence():
    filterpy = pytest.importorskip("filterpy.kalman", reason="filterpy is an optional dev dependency")
    rng = np.random.default_rng(7)
    kf = RopKalmanFilter(dt_s=0.01)
    ref = filterpy.KalmanFilter(dim_x=4, dim_z=2)
    ref.F, ref.H, ref.Q, ref.R = kf.F.copy(), kf.H.copy(), kf.Q.copy(), kf.R.copy()
    ref.x = np.zeros((4, 1))
    ref.P = kf.P.copy()
    for _ in range(500):
        y = rng.standard_normal(2) * 0.05
        x = kf.step(y)
        ref.predict()
        ref.update(y.reshape(2, 1))
        np.testing.assert_allclose(x, ref.x[:, 0], atol=1e-9)
        np.testing.assert_allclose(kf.P, ref.P, atol=1e-9)


def test_none_and_all_nan_mean_pure_prediction():
    F, H, Q, R = rop_model(0.01)
    kf = RopKalmanFilter(x0=[0.01, 1.0, 0.2, 0.0])
    x_pred, P_pred = kf_predict(kf._x, kf._P, F, Q)
    kf.step(None)
    np.testing.assert_array_equal(kf.x, x_pred[0])
    np.testing.assert_array_equal(kf.P, P_pred[0])
    x_upd, P_upd = kf_update(kf._x, kf._P, np.full((1, 2), np.nan), H, R)
    np.testing.assert_array_equal(x_upd, kf._x)
    np.testing.assert_array_equal(P_upd, kf._P)


def test_partial_nan_uses_remaining_row_only():
    rng = np.random.default_rng(3)
    kf_a = RopKalmanFilter()
    kf_b = RopKalmanFilter(r=[1e-4, 1e12])  # y2 practically ignored
    for _ in range(50):
        y = rng.standard_normal(2) * 0.01
        kf_a.step([y[0], np.nan])
        kf_b.step([y[0], 123.0])
    np.testing.assert_allclose(kf_a.x, kf_b.x, atol=1e-7)


def test_covariance_stays_symmetric_psd_over_long_run():
    rng = np.random.default_rng(0)
    kf = RopKalmanFilter()
    kf.filter(rng.standard_normal((20000, 2)) * 0.01)
    P = kf.P
    np.testing.assert_allclose(P, P.T, atol=1e-15)
    assert np.linalg.eigvalsh(P).min() > -1e-15


def test_steady_state_gain_equals_scipy_dare_and_running_filter():
    kf = RopKalmanFilter()
    F, H, Q, R = kf.F, kf.H, kf.Q, kf.R
    P = scipy.linalg.solve_discrete_are(F.T, H.T, Q, R)
    K_ref = P @ H.T @ np.linalg.inv(H @ P @ H.T + R)
    K = kf.steady_state_gain()
    assert K.shape == (4, 2)
    np.testing.assert_allclose(K, K_ref, rtol=1e-9, atol=1e-12)
    # A well-conditioned model: the running filter converges to the DARE gain.
    F2, Q2, H2, R2 = random_model(np.random.default_rng(5), 3, 2)
    F2 = 0.9 * F2 / max(1.0, np.abs(np.linalg.eigvals(F2)).max())
    ss = steady_state_gain(F2, H2, Q2, R2)
    f = KalmanFilter(3, 2)
    f.F, f.H, f.Q, f.R = F2, H2, Q2, R2
    for _ in range(400):
        f.predict()
        f.update(np.zeros(2))
    np.testing.assert_allclose(f.P, ss.P_post, rtol=1e-8, atol=1e-12)


def test_observability_singular_values_of_paper_model():
    F, H, _, _ = rop_model(0.01)
    O = observability_matrix(F, H)
    assert O.shape == (8, 4)
    assert np.linalg.matrix_rank(O) == 4
    np.testing.assert_allclose(
        np.linalg.svd(O, compute_uv=False), [3.236432, 1.236207, 0.036176, 0.013818], atol=2e-6
    )


def test_rop_estimate_tracks_constant_rop():
    """A bit drilling at 20 m/h seen through noisy MD̃ and ΔL_dyn: the estimate converges to 20 m/h."""
    rng = np.random.default_rng(1)
    dt, T = 0.01, 60000
    rop = 20.0 / 3600.0
    t = np.arange(1, T + 1) * dt
    dl = 0.02 * np.sin(2 * np.pi * 0.5 * t)
    z = rop * t
    ys = np.stack([z - dl + 0.01 * rng.standard_normal(T), dl + np.sqrt(1e-3) * rng.standard_normal(T)], 1)
    xs = RopKalmanFilter(dt).filter(ys)
    est = xs[-10000:, 0].mean() * 3600
    assert est == pytest.approx(20.0, abs=1.0)


def test_batch_equals_single_and_reset_subset():
    rng = np.random.default_rng(2)
    ys = rng.standard_normal((3, 100, 2)) * 0.01
    kb = RopKalmanFilter(n_envs=3)
    xb = kb.filter(ys)
    for i in range(3):
        xi = RopKalmanFilter().filter(ys[i])
        np.testing.assert_allclose(xb[i], xi, atol=1e-14)
    kb.reset([1])
    np.testing.assert_array_equal(kb.x[1], np.zeros(4))
    assert np.any(kb.x[0] != 0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"dt_s": 0.0}, "dt_s"),
        ({"dt_s": float("nan")}, "dt_s"),
        ({"q": [1, 1, 1]}, "q"),
        ({"q": [1, -1, 1, 1]}, "q"),
        ({"r": np.array([[1.0, 2.0], [0.0, 1.0]])}, "R"),
        ({"r": [0.0, 1.0]}, "R"),
        ({"x0": [0, 0]}, "x0"),
        ({"P0": -np.eye(4)}, "P0"),
        ({"n_envs": 0}, "n_envs"),
    ],
)
def test_bad_arguments_name_the_parameter(kwargs, match):
    with pytest.raises(ValueError, match=match):
        RopKalmanFilter(**kwargs)


def test_bad_measurements_raise():
    kf = RopKalmanFilter(x0=[0.01, 0.5, 0.1, 0.0])
    P = kf.P.copy()
    x = kf.x.copy()
    with pytest.raises(ValueError, match="shape"):
        kf.step([1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="infinite"):
        kf.step([np.inf, 0.0])
    with pytest.raises(ValueError, match="shape"):
        kf.filter(np.zeros((10, 3)))
    np.testing.assert_array_equal(kf.P, P)
    np.testing.assert_array_equal(kf.x, x)  # nothing was changed by the rejected calls


def test_a_refused_measurement_leaves_the_generic_filter_unchanged():
    from drill_env.estimation import KalmanFilter

    kf = KalmanFilter(dim_x=2, dim_z=1)
    kf.F = np.array([[1.0, 1.0], [0.0, 1.0]])
    kf.x = np.array([0.0, 1.0])
    x, P = kf.x.copy(), kf.P.copy()
    for bad, match in (([1.0, 2.0], "1 values"), ([np.inf], "infinite"), ("a", "real")):
        with pytest.raises(ValueError, match=match):
            kf.step(bad)
    np.testing.assert_array_equal(kf.x, x)  # no prediction was made for a refused sample
    np.testing.assert_array_equal(kf.P, P)
    kf.step([2.0])
    assert kf.x[0] != x[0]  # an accepted one predicts and updates


def test_structured_rop_kernel_equals_generic_kernel_with_dropouts():
    from drill_env.estimation.rop_kf import rop_kf_run

    rng = np.random.default_rng(11)
    F, H, Q, R = rop_model(0.02, q=[1e-7, 1e-8, 1e-3, 1e-9], r=np.array([[2e-4, 1e-5], [1e-5, 1e-3]]))
    B, T = 3, 3000
    y = rng.standard_normal((B, T, 2)) * 0.02
    y[rng.random((B, T, 2)) < 0.1] = np.nan
    x0 = rng.standard_normal((B, 4)) * 0.01
    P0 = np.repeat(np.diag([1e-4, 1.0, 1.0, 1e-4])[None], B, 0)
    xs, _, _xf, Pf = kf_run(x0, P0, F, Q, H, R, y, False)
    x1, P1, out = x0.copy(), P0.copy(), np.empty((B, T, 4))
    rop_kf_run(x1, P1, 0.02, Q, R, y, out, True)
    np.testing.assert_allclose(out, xs, rtol=0, atol=1e-12)
    np.testing.assert_allclose(P1, Pf, rtol=1e-10, atol=1e-18)
