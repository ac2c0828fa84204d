"""Observers: interface, convergence, missing samples, equivalences (KF, DARE, UKF-linear, RTS) and checks."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from drill_env.estimation import RopKalmanFilter
from drill_env.estimation.observers import DESCRIPTIONS, OBSERVERS, Observer, ObserverLike, make_observer
from drill_env.estimation.observers import tuned as tuned_mod

DT = 0.01
ROP = 20.0 / 3600.0  # [m/s]


def ramp(n: int, dt: float = DT, rop: float = ROP, dl: float = 0.004) -> np.ndarray:
    """Noiseless constant-ROP data: Δz = rop·t, constant ΔL_dyn = dl, y = [Δz − ΔL, ΔL]."""
    t = np.arange(1, n + 1) * dt
    return np.stack([rop * t - dl, np.full(n, dl)], axis=1)


def model_data(seed: int, n: int, q=tuned_mod.TUNED_Q_DIAG, r=(1e-4, 1e-3)) -> tuple[np.ndarray, np.ndarray]:
    """Data drawn from the paper's linear model itself (so the KF is the optimal filter): (x (n,4), y
    (n,2))."""
    from drill_env.estimation import rop_model

    F, H, Q, R = rop_model(DT, q, r)
    rng = np.random.default_rng(seed)
    x = np.array([ROP, 0.0, 0.0, 0.0])
    xs, ys = [], []
    Lq, Lr = np.sqrt(np.diag(Q)), np.sqrt(np.diag(R))
    for _ in range(n):
        x = F @ x + Lq * rng.standard_normal(4)
        xs.append(x)
        ys.append(H @ x + Lr * rng.standard_normal(2))
    return np.array(xs), np.array(ys)


def run(obs: Observer, ys) -> np.ndarray:
    """Step ``obs`` through ``ys``; an observer that requires measurement fields (the drilling-response law's
    WOB and RPM) sees a constant 50 kN, 100 rpm sample (kept in ``self.measurement`` for later steps)."""
    if not getattr(obs, "requires", ()):
        return np.array([obs.step(y) for y in ys])
    from drill_env.estimation.spec import no_measurement

    m = no_measurement()
    m["wob_kn"], m["rpm"] = 50.0, 100.0
    return np.array([obs.step(y, m) for y in ys])


def test_registry_lists_every_observer() -> None:
    expected = {
        "raw_diff_md", "raw_diff_corrected", "moving_average", "savgol", "alpha_beta", "kf_paper", "kf_tuned",
        "kf_no_dyn", "kf_steady", "kf_adaptive", "ukf", "pf", "rts", "response_rls",
    }  # fmt: skip
    assert set(OBSERVERS) == expected and isinstance(OBSERVERS, tuple)
    for name in OBSERVERS:
        obs = make_observer(name, DT)
        assert isinstance(obs, Observer) and obs.name == name
        assert isinstance(obs.rop_m_per_s, float)
        assert obs.x.ndim == 1 and (obs.P is None or obs.P.shape == (obs.x.size, obs.x.size))


@pytest.mark.parametrize("name", OBSERVERS)
def test_converges_on_noiseless_ramp(name: str) -> None:
    obs = make_observer(name, DT)
    ys = ramp(6000)
    run(obs, ys)
    est = obs.smoothed()[0][-1, 0] if obs.offline else obs.rop_m_per_s
    tol = 1.0 if name == "pf" else 0.25  # [m/h] of 20 m/h after 60 s (the particle filter: Monte Carlo error)
    assert est == pytest.approx(ROP, abs=tol / 3600.0)
    if name not in ("raw_diff_md", "kf_no_dyn"):  # these two carry the measured (uncorrected) depth
        assert obs.dz_bit_m == pytest.approx(ROP * 60.0, abs=2e-3)


@pytest.mark.parametrize("name", OBSERVERS)
def test_converges_at_1hz(name: str) -> None:
    obs = make_observer(name, 1.0)
    run(obs, ramp(600, dt=1.0))
    est = obs.smoothed()[0][-1, 0] if obs.offline else obs.rop_m_per_s
    assert est == pytest.approx(ROP, abs=0.5 / 3600.0)


@pytest.mark.parametrize("name", OBSERVERS)
def test_missing_samples_are_pure_prediction(name: str) -> None:
    obs = make_observer(name, DT)
    ys = ramp(500)
    run(obs, ys)
    x_prev = obs.x.copy()
    out = obs.step(None)
    assert np.all(np.isfinite(out))
    if name in ("kf_paper", "kf_tuned", "kf_steady", "kf_adaptive", "rts", "kf_no_dyn"):
        np.testing.assert_allclose(out, obs.F @ x_prev, rtol=1e-12, atol=1e-15)
        assert math.isnan(obs.nis)
    elif name == "ukf":  # the unscented mean of f (exact for the linear model, see the UKF–KF test)
        np.testing.assert_allclose(out, obs.f(x_prev), rtol=1e-2, atol=1e-12)
    elif name != "pf":  # kinematic observers: ROP held, depth extrapolated
        assert out[0] == x_prev[0]
        assert out[1] == pytest.approx(x_prev[1] + x_prev[0] * DT, rel=1e-12)
    # a NaN channel, a whole NaN sample and a burst of None: no exception, estimate stays finite
    for y in ([np.nan, ys[0, 1]], [ys[0, 0] + ROP * 5.02, np.nan], [np.nan, np.nan], *([None] * 200)):
        assert np.all(np.isfinite(obs.step(y)))
    assert np.isfinite(obs.rop_m_per_s)


def test_kf_observer_equals_rop_kalman_filter() -> None:
    rng = np.random.default_rng(3)
    _, ys = model_data(1, 2000)
    ys[rng.random(ys.shape) < 0.1] = np.nan
    for name, q in (("kf_paper", None), ("kf_tuned", tuned_mod.TUNED_Q_DIAG)):
        obs = make_observer(name, DT)
        ref = RopKalmanFilter(dt_s=DT, q=q, r=None if q is None else tuned_mod.TUNED_R_DIAG)
        for y in ys:
            a = obs.step(None if np.all(np.isnan(y)) else y)
            b = ref.step(y)
            np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(obs.P, ref.P)
        obs.reset()
        ref.reset()
        np.testing.assert_array_equal(obs.x, ref.x)


def test_steady_state_gain_equals_dare() -> None:
    obs = make_observer("kf_steady", DT)
    F, H, Q, R = obs.F, obs.H, obs.Q, obs.R
    P = scipy.linalg.solve_discrete_are(F.T, H.T, Q, R)
    K = P @ H.T @ np.linalg.inv(H @ P @ H.T + R)
    np.testing.assert_allclose(obs.K, K, rtol=1e-6, atol=1e-12)
    # the stationary a-posteriori covariance is a fixed point of the time-varying filter's Riccati recursion
    kf = make_observer("kf_tuned", DT, P0=obs.steady.P_post)
    kf.step([0.01, 0.002])
    np.testing.assert_allclose(kf.P, obs.steady.P_post, rtol=1e-6, atol=1e-18)
    np.testing.assert_allclose(obs.P, obs.steady.P_post)
    # with that start the two filters give the same estimates
    _, ys = model_data(2, 500)
    kf = make_observer("kf_tuned", DT, P0=obs.steady.P_post)
    for y in ys:
        np.testing.assert_allclose(obs.step(y), kf.step(y), rtol=1e-5, atol=1e-12)


def test_rts_smoother_beats_the_filter() -> None:
    xs, ys = model_data(4, 5000)
    kf = make_observer("kf_tuned", DT)
    est = run(kf, ys)
    rts = make_observer("rts", DT)
    fwd = run(rts, ys)
    np.testing.assert_allclose(fwd, est, rtol=1e-12, atol=1e-15)  # its forward pass is the same filter
    sm, Ps = rts.smoothed()
    sl = slice(500, None)
    e_kf = np.sqrt(np.mean((est[sl, 0] - xs[sl, 0]) ** 2))
    e_rts = np.sqrt(np.mean((sm[sl, 0] - xs[sl, 0]) ** 2))
    assert e_rts <= e_kf
    assert np.all(
        np.diagonal(Ps, axis1=1, axis2=2) <= np.diagonal(rts._Pf[:5000], axis1=1, axis2=2) * (1 + 1e-9)
    )


def test_ukf_with_linear_model_matches_kf() -> None:
    _, ys = model_data(5, 3000)
    ys[::7, 1] = np.nan
    ys[::11, 0] = np.nan
    ukf = make_observer("ukf", DT, model="linear")
    kf = make_observer("kf_tuned", DT)
    for k, y in enumerate(ys):
        y = None if k % 13 == 0 else y
        a, b = ukf.step(y), kf.step(y)
        np.testing.assert_allclose(a, b, rtol=1e-7, atol=1e-10)
    np.testing.assert_allclose(ukf.P, kf.P, rtol=1e-5, atol=1e-14)


def test_particle_filter_is_seeded_and_deterministic() -> None:
    _, ys = model_data(6, 400)
    a = run(make_observer("pf", DT, seed=7), ys)
    b = run(make_observer("pf", DT, seed=7), ys)
    c = run(make_observer("pf", DT, seed=8), ys)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    pf = make_observer("pf", DT, seed=7)
    run(pf, ys[:100])
    pf.reset()
    np.testing.assert_array_equal(run(pf, ys), a)


def test_adaptive_kf_keeps_covariances_psd() -> None:
    rng = np.random.default_rng(9)
    _, ys = model_data(7, 6000)
    ys[2000:2100] += 0.5 * rng.standard_normal((100, 2))  # a noise burst
    ys[rng.random(ys.shape) < 0.05] = np.nan
    ys[4000:4300] = np.nan
    obs = make_observer("kf_adaptive", DT, tau_s=1.0)
    for y in ys:
        obs.step(y)
        for M in (obs.P, obs.Q):
            w = np.linalg.eigvalsh(M)
            assert w.min() >= -1e-12 * max(w.max(), 1e-300)
            np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(obs.R).min() > 0
    assert np.all(np.isfinite(obs.x))


def test_kf_nis_is_consistent_on_model_data() -> None:
    _, ys = model_data(8, 4000)
    obs = make_observer("kf_tuned", DT, track_nis=True)
    v = []
    for y in ys:
        obs.step(y)
        v.append(obs.nis / obs.nis_dof)
    assert np.mean(v[200:]) == pytest.approx(1.0, abs=0.1)


def test_kinematic_hold_of_delta_l_on_missing_y2() -> None:
    obs = make_observer("raw_diff_corrected", DT)
    obs.step([1.0, 0.1])
    obs.step([1.01, np.nan])  # y2 missing: ΔL_dyn held at 0.1
    assert obs.dz_bit_m == pytest.approx(1.11)
    assert obs.rop_m_per_s == pytest.approx(0.01 / DT)


@pytest.mark.parametrize(
    ("name", "kw", "param"),
    [
        ("nonexistent", {}, "name"),
        ("kf_paper", {"dt_s": -1.0}, r"RopKF\.dt_s must be in \(0, 60\] s"),
        ("raw_diff_md", {"dt_s": "0.01"}, r"RawDifferentiator\.dt_s must be a real number in \(0, 60\] s"),
        ("moving_average", {"window_s": 0.0}, r"MovingAverage\.window_s must be in \(0, 3600\] s"),
        ("savgol", {"order": 7}, r"SavitzkyGolay\.order must be an integer \[1, 4\]"),
        ("savgol", {"order": 2.0}, r"SavitzkyGolay\.order must be an integer"),
        ("alpha_beta", {"alpha": 0.5}, "beta"),
        ("alpha_beta", {"tau_s": float("nan")}, "tau_s"),
        ("kf_tuned", {"q": [1.0, 2.0]}, "q"),
        ("kf_paper", {"r": [-1.0, 1.0]}, "r"),
        ("kf_no_dyn", {"r": 0.0}, "r"),
        ("kf_adaptive", {"q_floor": 2.0}, r"AdaptiveKF\.q_floor must be in \[0, 1\]"),
        ("kf_adaptive", {"tau_s": math.inf}, r"AdaptiveKF\.tau_s must be finite and in \(0, 1e\+06\] s"),
        ("ukf", {"model": "cubic"}, "model"),
        ("ukf", {"alpha": 0.0}, r"UnscentedKF\.alpha must be in \(0, 1\]"),
        ("ukf", {"alpha": True}, r"UnscentedKF\.alpha must be a real number in \(0, 1\]"),
        ("pf", {"n_particles": 3}, r"ParticleFilter\.n_particles must be an integer \[10, 100000\]"),
        ("pf", {"seed": -1}, r"ParticleFilter\.seed must be an integer >= 0"),
        ("pf", {"jump_prob": 1.0}, r"ParticleFilter\.jump_prob must be in \[0, 1\)"),
        ("pf", {"jump_std_m_per_h": -1.0}, r"jump_std_m_per_h must be in \[0, 100000\] m/h"),
        ("kf_steady", {"P0": np.eye(4)}, r"SteadyStateKF\.P0"),
        ("kf_tuned", {"r": [1e-4, 1e-3]}, r"\['r'\] are fixed for observer 'kf_tuned'"),
        ("raw_diff_corrected", {"track_nis": 1}, "track_nis"),
        ("rts", {"q": [1e-8, 1e-8, 0.0, 1e-9]}, "q"),
        ("kf_paper", {"bogus": 1}, "bogus"),
        ("kf_tuned", {"q": [1e-8] * 4}, "q"),
    ],
)
def test_bad_names_and_parameters_raise_value_error(name: str, kw: dict, param: str) -> None:
    dt = kw.pop("dt_s", DT)
    with pytest.raises(ValueError, match=param):
        make_observer(name, dt, **kw)


@pytest.mark.parametrize("y", [[1.0], [1.0, 2.0, 3.0], [np.inf, 0.0], "ab"])
def test_bad_measurements_raise_value_error(y) -> None:
    for name in ("savgol", "kf_paper", "pf"):
        with pytest.raises(ValueError, match="y"):
            make_observer(name, DT).step(y)


# ---------------------------------------------------------------------------------------------------------------
# the base class: template, descriptions, the interface


class _LastValue(Observer):
    """A minimal observer written against the template: only predict and update (ROP = y1 per second)."""

    name = "last_value"
    description = "test: ROP = the newest y1 divided by one second"

    def __init__(self, dt_s: float) -> None:
        super().__init__(dt_s)
        self.calls: list[str] = []
        self.reset()

    def start(self) -> None:
        self.calls.append("start")

    def predict(self) -> None:
        self.calls.append("predict")
        self._x[1] += self._x[0] * self.dt_s

    def update(self, y: np.ndarray, ok: np.ndarray) -> None:
        self.calls.append(f"update{int(ok[0])}{int(ok[1])}")
        if ok[0]:
            self._x[:] = (y[0], y[0])


def test_minimal_subclass_runs_through_the_template() -> None:
    obs = _LastValue(0.5)
    assert obs.calls == ["start"] and obs.x.tolist() == [0.0, 0.0]
    out = obs.step([2.0, 0.1])
    assert out.tolist() == [2.0, 2.0] and out is not obs.x  # a copy
    out[0] = 99.0
    assert obs.rop_m_per_s == 2.0 and obs.dz_bit_m == 2.0
    obs.step(None)  # no sample: prediction only
    assert obs.x.tolist() == [2.0, 3.0]
    obs.step([np.nan, 0.3])  # one channel present: predict then update with the mask
    assert obs.calls[1:] == ["predict", "update11", "predict", "predict", "update01"]
    assert obs.x.tolist() == [2.0, 4.0]
    # no covariance: P None, and everything derived from it says so
    assert obs.P is None and obs.rop_depth_cov() is None and not obs.has_covariance
    assert math.isnan(obs.nis) and obs.nis_dof == 0
    assert obs.rop_m_per_h == pytest.approx(2.0 * 3600.0)
    assert isinstance(obs, ObserverLike)
    with pytest.raises(ValueError, match=r"_LastValue\.step: y must have 2 values"):
        obs.step([1.0])
    obs.reset()
    assert obs.x.tolist() == [0.0, 0.0] and obs.calls[-1] == "start"
    with pytest.raises(ValueError, match=r"_LastValue\.dt_s must be in \(0, 60\] s"):
        _LastValue(0.0)


def test_subclass_without_predict_or_update_is_rejected() -> None:
    class OnlyPredict(Observer):
        def predict(self) -> None:
            pass

    with pytest.raises(TypeError, match="OnlyPredict must implement predict"):
        OnlyPredict(0.01)
    with pytest.raises(TypeError, match="Observer must implement"):
        Observer(0.01)


def test_every_registry_observer_has_its_class_description() -> None:
    assert tuple(DESCRIPTIONS) == OBSERVERS
    texts = set()
    for name in OBSERVERS:
        obs = make_observer(name, DT)
        text = DESCRIPTIONS[name]
        assert isinstance(text, str) and len(text) > 10, name
        assert text == type(obs).describe(name)  # the text lives on the class
        texts.add(text)
        assert isinstance(obs, ObserverLike)
        assert obs.has_covariance == (obs.P is not None)
        assert (obs.rop_depth_cov() is None) == (obs.P is None)
    assert len(texts) == len(OBSERVERS)  # variants of one class are described apart
    with pytest.raises(KeyError, match="no configuration"):
        type(make_observer("kf_paper", DT)).describe("ukf")


def test_one_validator_and_one_q_scaling() -> None:
    from drill_env.estimation.observers import base
    from drill_env.estimation.rop_kf import PAPER_Q_DIAG, q_at_rate
    from drill_env.params import _validate

    assert base.check_real is _validate.check_real and base.check_int is _validate.check_int
    assert _validate.check_range("o", "v", 2, 0.0, 3.0) == 2.0  # returns the value (was None)
    for name in ("kf_paper", "ukf", "rts"):
        obs = make_observer(name, 1.0, q=PAPER_Q_DIAG)
        np.testing.assert_array_equal(obs.Q, q_at_rate(np.diag(PAPER_Q_DIAG), 1.0))
    np.testing.assert_array_equal(make_observer("kf_paper", DT).Q, np.diag(PAPER_Q_DIAG))  # paper default
    kf = make_observer("kf_paper", 1.0, scale_q_with_dt=False)
    np.testing.assert_array_equal(kf.Q, np.diag(PAPER_Q_DIAG))
