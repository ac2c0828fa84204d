"""The drilling-response-law observer (drill_env.estimation.observers.response): it identifies the law, follows a
WOB step without lag, reads WOB and RPM from the measurement and is refused without them."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from drill_env.estimation.observers import make_observer
from drill_env.estimation.spec import MEASUREMENT_FIELDS, SensorSpec, no_measurement

ROOT = Path(__file__).resolve().parents[2]


def _law(wob_kn: float, rpm: float, w_f_kn: float = 10.0, k: float = 1.2e-6) -> float:
    """V = k Ω (W − W_f) [m/s] (the RGD law's form), Ω in rpm, W in kN."""
    return max(k * rpm * (wob_kn - w_f_kn), 0.0)


def _drive(obs, dt: float, wob: np.ndarray, rpm: np.ndarray, noise: float = 0.0, seed: int = 0):
    rng = np.random.default_rng(seed)
    z, est, true = 0.0, [], []
    m = no_measurement()
    for w, n in zip(wob, rpm):
        v = _law(w, n)
        z += v * dt
        m["wob_kn"], m["rpm"] = w, n
        obs.step([z + noise * rng.standard_normal(), 0.0], m)
        est.append(obs.rop_m_per_s)
        true.append(v)
    return np.array(est), np.array(true)


def test_identifies_the_law_and_follows_a_wob_step_at_once() -> None:
    dt = 1.0
    t = np.arange(1200)
    wob = np.where((t // 100) % 2 == 0, 60.0, 100.0)  # WOB steps every 100 s: both parameters excited
    rpm = np.where((t // 150) % 2 == 0, 120.0, 160.0)
    obs = make_observer("response_rls", dt)
    est, true = _drive(obs, dt, wob, rpm, noise=2e-3)
    late = t >= 600
    rel = np.abs(est[late] - true[late]) / true[late]
    assert np.median(rel) < 0.02  # identified: within 2 % of the law
    # a WOB step is followed at once (the law at the new WOB), where a KF on depth lags
    kf = make_observer("kf_paper", dt)
    est_kf, _ = _drive(kf, dt, wob, rpm, noise=2e-3)
    k = 1000  # a step (t = 1000 s: 100 -> 60 kN)
    assert wob[k] != wob[k - 1]
    assert abs(est[k + 1] - true[k + 1]) < 0.1 * true[k + 1] < abs(est_kf[k + 1] - true[k + 1])


def test_reads_the_measurement_and_is_refused_without_wob_and_rpm() -> None:
    obs = make_observer("response_rls", 0.01)
    assert obs.requires == ("wob_kn", "rpm")
    with pytest.raises(
        ValueError, match=r"'response_rls' needs the measurement field\(s\) \['wob_kn', 'rpm'\]"
    ):
        obs.bind(SensorSpec(dt_s=1.0, channels=("t_s", "md_m", "dl_dyn_m"), source="depth-only"))
    obs.bind(SensorSpec(dt_s=1.0, channels=MEASUREMENT_FIELDS))
    assert obs.dt_s == 1.0  # rebound at the sensor period
    # off bottom (WOB below min_wob_kn): ROP 0 and the law's parameters are not updated
    m = no_measurement()
    m["wob_kn"], m["rpm"] = 1.0, 100.0
    theta = obs._x[1:].copy()
    for k in range(5):
        obs.step([0.01 * k, 0.0], m)
    assert obs.rop_m_per_s == 0.0 and np.array_equal(obs._x[1:], theta) and obs.dz_bit_m > 0.0
    # a missing reading holds the last one
    m["wob_kn"], m["rpm"] = 80.0, 120.0
    obs.step([0.05, 0.0], m)
    u = obs._u.copy()
    m["wob_kn"] = math.nan
    obs.step([0.06, 0.0], m)
    np.testing.assert_array_equal(obs._u, u)
    assert obs.P.shape == (4, 4) and obs.x.shape == (4,) and obs.rop_depth_cov().shape == (2, 2)
    with pytest.raises(ValueError, match=r"ResponseRLS.q_theta"):
        make_observer("response_rls", 0.01, q_theta=-1.0)


def test_published_comparison_cell_is_what_the_code_computes() -> None:
    path = ROOT / "docs" / "results" / "response_observer.json"
    if not path.exists():
        pytest.skip(f"{path} not written (python benchmarks/response_observer.py --results {path})")
    from drill_env.observer_bench.closed_loop import Cell, run_cell

    runs = json.loads(path.read_text())["tables"]["runs"]["rows"]
    want = next(r for r in runs if r[:4] == ["rig_1hz", "constant_best", "response_rls", 300000])
    dur = float(json.loads(path.read_text())["values"]["duration_s"])
    got = run_cell(Cell("rig_1hz", "constant_best", "response_rls", 300000, dur))
    assert got["rop_rmse_m_per_h"] == pytest.approx(want[4], rel=1e-9)
