"""Observer benchmark: metrics on analytic cases, scenarios from seeds, sensors, runner and the quick CLI
run."""

from __future__ import annotations

import csv
import dataclasses
import json
import math

import numpy as np
import pytest

from drill_env.estimation.observers import OBSERVERS
from drill_env.observer_bench import metrics, sensors
from drill_env.observer_bench.runner import run_observer
from drill_env.observer_bench.scenarios import SCENARIOS, scenario_names, simulate_scenario
from drill_env.sensing import ChannelSpec, SensorConfig, sense_record

# ---------------------------------------------------------------------------------------------------- metrics


def test_rmse_mae_bias_of_constants() -> None:
    est, true = np.full(50, 3.0), np.full(50, 1.0)
    assert metrics.rmse(est, true) == pytest.approx(2.0)
    assert metrics.mae(est, true) == pytest.approx(2.0)
    assert metrics.bias(est, true) == pytest.approx(2.0)
    alt = np.where(np.arange(50) % 2 == 0, 4.0, -2.0)  # ±3 about 1
    assert metrics.rmse(alt, true) == pytest.approx(3.0)
    assert metrics.bias(alt, true) == pytest.approx(0.0)
    assert metrics.rmse([1.0, np.nan], [1.0, 5.0]) == 0.0  # non-finite pairs skipped
    with pytest.raises(ValueError, match="length"):
        metrics.rmse([1.0], [1.0, 2.0])


@pytest.mark.parametrize("shift", [0, 1, 25, -40, 300])
def test_lag_of_a_shifted_signal_equals_the_shift(shift: int) -> None:
    rng = np.random.default_rng(0)
    base = np.cumsum(rng.standard_normal(6000))
    true = base[1000:5000]
    est = base[1000 - shift : 5000 - shift]  # est[t] = true[t − shift]: lags by `shift` samples
    assert metrics.lag_s(est, true, 0.01) == pytest.approx(shift * 0.01)
    assert metrics.lag_s(est, true, 1.0, max_lag_s=1000.0) == pytest.approx(float(shift))


def test_lag_fills_missing_estimates_and_validates() -> None:
    t = np.arange(2000) * 0.01
    true = np.sin(2 * np.pi * 0.2 * t)
    est = np.sin(2 * np.pi * 0.2 * (t - 0.5))
    est[::10] = np.nan
    assert metrics.lag_s(est, true, 0.01) == pytest.approx(0.5, abs=0.05)  # periodic: the nearest peak
    with pytest.raises(ValueError, match="dt_s"):
        metrics.lag_s(est, true, 0.0)


def test_nees_and_nis_of_consistent_errors() -> None:
    rng = np.random.default_rng(1)
    P = np.array([[4.0, 1.0], [1.0, 2.0]])
    e = rng.multivariate_normal([0.0, 0.0], P, size=20000)
    assert metrics.nees(e, np.broadcast_to(P, (20000, 2, 2))) == pytest.approx(1.0, abs=0.03)
    assert metrics.nees(e, np.broadcast_to(P / 4.0, (20000, 2, 2))) == pytest.approx(4.0, rel=0.03)
    assert metrics.nis_mean([2.0, 4.0, np.nan], [2, 2, 0]) == pytest.approx(1.5)


# ----------------------------------------------------------------------------------------------------
# scenarios


def test_scenarios_are_reproducible_from_seeds() -> None:
    a = simulate_scenario("formation_changes", 3, quick=True)
    b = simulate_scenario("formation_changes", 3, quick=True)
    c = simulate_scenario("formation_changes", 4, quick=True)
    np.testing.assert_array_equal(a.y, b.y)
    np.testing.assert_array_equal(a.rop_true, b.rop_true)
    assert not np.array_equal(a.y, c.y)
    with pytest.raises(ValueError, match="name"):
        simulate_scenario("moon_drilling", 0)
    with pytest.raises(ValueError, match="seed"):
        simulate_scenario("steady", -2)


def test_every_scenario_has_its_regime() -> None:
    assert set(scenario_names()) == {
        "steady", "formation_changes", "stick_slip", "bit_bounce", "tripping", "heavy_noise", "hold_dropouts",
        "rig_1hz", "rig_sensors", "sensor_drift",
    }  # fmt: skip
    d = {s: simulate_scenario(s, 0, quick=True) for s in scenario_names()}
    for s, x in d.items():
        assert x.dt_s == SCENARIOS[s].sample_s
        assert np.all(np.isfinite(x.rop_true)) and np.all(np.isfinite(x.dz_true))
        assert x.y.shape == (x.t.size, 2)
        # y1 + y2 is the bit-depth change where both are present and noiseless up to the sensors
    assert d["stick_slip"].meta["stick_fraction"] > 0.1
    assert d["bit_bounce"].meta["off_bottom_fraction"] > 0.1
    assert d["steady"].meta["stick_fraction"] == 0.0 and d["steady"].meta["off_bottom_fraction"] == 0.0
    r = d["steady"].rop_true[200:] * 3600.0
    assert 0.1 < np.ptp(r) / np.mean(r) < 0.25  # ±10 % hunting of the block speed
    assert d["tripping"].rop_true.min() < -0.1 and not d["tripping"].on_bottom.all()
    assert np.isnan(d["hold_dropouts"].y).mean() > 0.04
    assert d["rig_1hz"].dt_s == 1.0
    noise_h = np.std(d["heavy_noise"].y[:, 1] - d["heavy_noise"].dl_true)
    assert noise_h == pytest.approx(5 * math.sqrt(1e-3), rel=0.1)
    # rig_sensors: y from drill_env.sensing's raw block position and hook load (2 kN noise / K_a ≈ 3 mm on y2)
    rs = d["rig_sensors"]
    err2 = rs.y[:, 1] - rs.dl_true
    assert 1e-3 < np.nanstd(err2) < 1e-2
    assert 0.0 < np.isnan(rs.y).mean() < 0.05
    err1 = rs.y[:, 0] - (rs.dz_true - rs.dl_true)
    assert np.nanstd(err1) == pytest.approx(0.01, rel=0.3)  # the block channel's 1 cm noise


def test_input_sensors_hold_dropouts_outages_drift_through_sensing() -> None:
    n = 20000
    y = np.stack([np.arange(n) * 1e-3, np.zeros(n)], axis=1)
    ref = sensors.DepthReference(0.0, 0.0, 0.0, 1.0)
    cfg = sensors.input_config(
        noise_scale=0.0, hold_prob=0.3, dropout_prob=0.1, outages_per_run=2.0, duration_s=200.0
    )
    out, raw = sensors.measure(cfg, np.random.default_rng(2), y_true=y, raw_true=y, reference=ref)
    assert raw is None  # the input layout senses y itself
    nan = np.isnan(out[:, 0])
    assert 0.1 < nan.mean() < 0.3
    both = np.all(np.isnan(out), axis=1)
    assert both.mean() > 0.01 and np.all(nan[both])  # feed outages blank both channels together
    ok = ~nan
    assert np.all(np.isin(out[ok, 0], y[:, 0])) and np.all(out[ok, 0] <= y[ok, 0])  # truth now or earlier
    held = out[ok, 0] < y[ok, 0]  # a held reading repeats the last reported value
    assert 0.25 < held.mean() < 0.42  # 0.3 / (1 − 0.1) of the readings outside outages
    # the same errors straight from drill_env.sensing with the same generator: one error model
    again = sense_record(cfg, y, np.random.default_rng(2))
    np.testing.assert_array_equal(out, again)
    # drift: an exact per-sample random walk of σ √Δt
    d, _ = sensors.measure(
        sensors.input_config(noise_scale=1.0, drift_std_per_sqrt_s=(1e-2, 0.0))
        .with_channel(sensors.MD_TILDE, noise_std=0.0)
        .with_channel(sensors.DL_DYN, noise_std=0.0),
        np.random.default_rng(3),
        y_true=np.zeros((n, 2)),
        raw_true=np.zeros((n, 2)),
        reference=ref,
    )
    assert np.std(np.diff(d[:, 0])) == pytest.approx(1e-3, rel=0.05) and np.all(d[:, 1] == 0)
    with pytest.raises(ValueError, match="hold_prob"):
        sensors.input_config(hold_prob=1.5)


def test_rig_layout_derives_y_with_the_depth_equations() -> None:
    """Noiseless rig sensors: y is eq. (35) from block travel and eq. (22) from the hook load."""
    n = 500
    rng = np.random.default_rng(4)
    block = 0.2 + np.cumsum(np.full(n, 1e-4))
    hl = 5e5 + 1e3 * rng.standard_normal(n)
    raw = np.stack([block, hl, np.full(n, 1e4), np.full(n, 10.0)], axis=1)
    ref = sensors.DepthReference(0.2, 5.2e5, 3e4, 1.0 / 7e5)
    y, sensed = sensors.measure(
        SensorConfig.noiseless(), rng, y_true=np.zeros((n, 2)), raw_true=raw, reference=ref
    )
    np.testing.assert_array_equal(sensed, raw)  # noiseless: the sensed raw channels are the truth
    np.testing.assert_allclose(y[:, 0], block - 0.2, rtol=0, atol=1e-15)
    np.testing.assert_allclose(y[:, 1], (hl - (5.2e5 - 3e4)) / 7e5, rtol=1e-12)
    with pytest.raises(ValueError, match="channels must be"):
        sensors.measure(
            SensorConfig(surface=(ChannelSpec("other_m", "m"), ChannelSpec("hookload_n", "N"))),
            rng,
            y_true=np.zeros((n, 2)),
            raw_true=raw,
            reference=ref,
        )
    with pytest.raises(ValueError, match=r"sense_record: true must have shape \(T >= 1, 4\)"):
        sense_record(SensorConfig.noiseless(), raw[:, :2], rng)
    # the measurement records: block, hook load, WOB = W_s - hook load, torque and speed in driller's units
    rec = sensors.measurements(np.arange(n) * 0.01, 0.01, y, sensed, raw, ref, rng)
    np.testing.assert_allclose(rec["hookload_kn"], hl / 1e3)
    np.testing.assert_allclose(rec["wob_kn"], (5.2e5 - hl) / 1e3)
    assert np.allclose(rec["torque_knm"], 10.0) and np.allclose(rec["rpm"], 10.0 * 60 / (2 * np.pi))
    assert np.all(np.isnan(rec["pump_m3_per_s"])) and np.all(np.isnan(rec["wob_dh_kn"]))


def test_input_layout_measurements_carry_the_errors_of_y() -> None:
    """The input layout's hook load and block position are eqs. (22) and (35) inverted on the sensed y."""
    d = simulate_scenario("hold_dropouts", 0, quick=True)
    rec = d.measurements()
    assert rec.shape == d.t.shape and set(sensors.BENCH_FIELDS) == set(d.spec.channels)
    np.testing.assert_array_equal(np.isnan(rec["hookload_kn"]), np.isnan(d.y[:, 1]))  # its dropouts and holds
    np.testing.assert_array_equal(rec["md_m"], d.y[:, 0])
    ok = np.isfinite(rec["wob_kn"])
    assert 5.0 < np.median(rec["wob_kn"][ok]) < 200.0  # drilling WOB [kN] (ROP 15-40 m/h here)
    assert np.all(np.isfinite(rec["rpm"])) and 150.0 < np.median(rec["rpm"]) < 200.0  # 17-20 rad/s


def test_scenario_truth_is_consistent_and_sensors_are_sensing_configs(monkeypatch) -> None:
    for s in scenario_names():
        cfg = SCENARIOS[s].sensors(60.0)
        assert isinstance(cfg, SensorConfig) and cfg.sample_rate_hz == 100.0
    # with error-free sensors y is the truth: y1 = MD̃ = Δz_bit − ΔL_dyn (eq. 35, from block travel), y2 = ΔL_dyn
    quiet = dataclasses.replace(SCENARIOS["steady"], sensors=lambda d: sensors.input_config(noise_scale=0.0))
    monkeypatch.setitem(SCENARIOS, "steady", quiet)
    d = simulate_scenario("steady", 0, duration_s=20.0)
    np.testing.assert_allclose(d.y[:, 0], d.dz_true - d.dl_true, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(d.y[:, 1], d.dl_true)
    # the rig layout with error-free channels: eq. (22) from the hook load differs from the spring's ΔL_dyn
    # only by the axial damping force C_a (v − v_top) / K_a
    rig = dataclasses.replace(SCENARIOS["steady"], sensors=lambda d: SensorConfig.noiseless())
    monkeypatch.setitem(SCENARIOS, "steady", rig)
    r = simulate_scenario("steady", 0, duration_s=20.0)
    np.testing.assert_allclose(r.y[:, 0], d.y[:, 0], rtol=0, atol=1e-14)
    assert 0.0 < np.max(np.abs(r.y[:, 1] - d.dl_true)) < 1e-3


# ---------------------------------------------------------------------------------------------------- runner
# + CLI


def test_run_observer_scores_are_finite() -> None:
    data = simulate_scenario("steady", 0, duration_s=30.0)
    res = run_observer("kf_tuned", data, trace=True)
    for k in ("rop_rmse_m_per_h", "lag_s", "depth_rmse_m", "nees", "nis", "cost_us_per_step"):
        assert np.isfinite(res[k]), k
    assert res["rop_rmse_m_per_h"] < 5.0
    assert res["trace_t"].size == res["trace_rop_m_per_h"].size


def test_tuned_kf_beats_paper_kf_on_held_out_seeds() -> None:
    """The tuned Q came from seeds 1000+; check it on benchmark seeds it never saw."""
    for s in ("formation_changes", "bit_bounce"):
        data = simulate_scenario(s, 0, quick=True)
        a = run_observer("kf_tuned", data, cost=False)["rop_rmse_m_per_h"]
        b = run_observer("kf_paper", data, cost=False)["rop_rmse_m_per_h"]
        assert a < b, s


def test_benchmark_cli_quick_run(tmp_path) -> None:
    from drill_env.cli import main

    rc = main(["benchmark-observers", "--out", str(tmp_path), "--quick", "--workers", "2", "--no-progress"])
    assert rc == 0
    with (tmp_path / "leaderboard.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert {(r["scenario"], r["observer"]) for r in rows} == {
        (s, o) for s in scenario_names() for o in OBSERVERS
    }
    has_cov = {"kf_paper", "kf_tuned", "kf_no_dyn", "kf_steady", "kf_adaptive", "ukf", "pf", "rts"}
    for r in rows:
        keys = [
            "rop_rmse_m_per_h",
            "rop_mae_m_per_h",
            "rop_bias_m_per_h",
            "lag_s",
            "depth_rmse_m",
            "cost_us_per_step",
        ]
        if r["observer"] in has_cov:
            keys += ["nees", "nis"]
        for k in keys:
            assert math.isfinite(float(r[k])), (r["scenario"], r["observer"], k)
    md = (tmp_path / "leaderboard.md").read_text()
    assert all(o in md for o in OBSERVERS) and all(s in md for s in scenario_names())
    assert len((tmp_path / "summary.md").read_text()) > 200
    cfg = json.loads((tmp_path / "config.json").read_text())
    assert cfg["quick"] and cfg["seeds"] == [0]
    for f in cfg["figures"]:
        assert (tmp_path / f).stat().st_size > 1000
    assert (tmp_path / "leaderboard_overall.csv").exists() and (tmp_path / "runs.csv").exists()


def test_benchmark_cli_rejects_bad_names(tmp_path, capsys) -> None:
    from drill_env.cli import main

    rc = main(
        [
            "benchmark-observers",
            "--out",
            str(tmp_path),
            "--quick",
            "--scenarios",
            "steady,nope",
            "--workers",
            "1",
        ]
    )
    assert rc == 2
    assert "scenarios" in capsys.readouterr().err


def _csv_rows(path) -> list[dict]:  # type: ignore[no-untyped-def]
    """The rows without the cost timings (wall-clock measurements)."""
    with path.open(newline="") as fh:
        return [{k: v for k, v in r.items() if "cost_us_per_step" not in k} for r in csv.DictReader(fh)]


def test_benchmark_killed_mid_grid_recomputes_only_the_missing_tasks(tmp_path, monkeypatch) -> None:
    """A benchmark that dies after 2 of its 4 (scenario, seed, observer group) tasks, run again: only the 2
    missing tasks are computed, and the tables equal an uninterrupted run's (the cost timings aside)."""
    from drill_env.observer_bench import runner
    from drill_env.observer_bench.bench import benchmark_observers

    kw = dict(quick=True, workers=1, n_seeds=2, scenarios=["formation_changes"],
              observers=["kf_paper", "alpha_beta", "ukf"], figures=False, progress=False)  # fmt: skip
    real_task = runner._task
    calls: list[tuple] = []

    def dying_task(*args):  # type: ignore[no-untyped-def]
        if len(calls) == 2:
            raise KeyboardInterrupt  # the process is stopped here
        calls.append(args[:3])
        return real_task(*args)

    monkeypatch.setattr(runner, "_task", dying_task)
    out = tmp_path / "interrupted"
    with pytest.raises(KeyboardInterrupt):
        benchmark_observers(out, **kw)
    assert len(list((out / "cells").glob("*.pkl"))) == 2 and not (out / "leaderboard.csv").exists()
    calls.clear()
    monkeypatch.setattr(runner, "_task", lambda *a: (calls.append(a[:3]), real_task(*a))[1])
    benchmark_observers(out, **kw)
    assert len(calls) == 2  # only the missing tasks
    ref = tmp_path / "uninterrupted"
    benchmark_observers(ref, **kw)
    for name in ("runs.csv", "leaderboard.csv", "leaderboard_overall.csv"):
        assert _csv_rows(out / name) == _csv_rows(ref / name), name


def test_accuracy_vs_cost_log_axes_read_in_plain_numbers() -> None:
    """The accuracy-vs-cost figure's log axes are labelled 2, 5, 10, 20, … (not 2×10¹), minor ticks unlabelled."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from drill_env.observer_bench.report import plain_log_ticks

    fig, ax = plt.subplots()
    ax.scatter([1.5, 9.0, 80.0], [0.8, 3.0, 2000.0])
    ax.set(xscale="log", yscale="log")
    plain_log_ticks(ax)
    fig.canvas.draw()
    xs = [t.get_text() for t in ax.get_xticklabels() if t.get_text()]
    ys = [t.get_text() for t in ax.get_yticklabels() if t.get_text()]
    plt.close(fig)
    assert {"2", "5", "10", "20", "50"} <= set(xs) and {"1", "10", "100", "1,000"} <= set(ys)
    assert not any("10^" in s or "times" in s or "×" in s for s in xs + ys)
    assert not [t.get_text() for t in ax.get_xminorticklabels() if t.get_text()]
