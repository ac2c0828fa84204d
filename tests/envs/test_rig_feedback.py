"""The rig acts on what it senses (issue 10): autodriller on the sensed hook load with a tared weight indicator,
top-drive loop on the sensed speed; ``rig_feedback="true"`` as the ablation."""

from __future__ import annotations

import numpy as np
import pytest

from drill_env.envs import DrillingEnv
from drill_env.envs.config import Scenario
from drill_env.sensing import HOOKLOAD, SensorConfig

ACT = np.array([0.3, 0.4], dtype=np.float32)
N = 400


def _run(n: int = N, seed: int = 0, **kw: object) -> tuple[DrillingEnv, dict[str, np.ndarray]]:
    env = DrillingEnv(**kw)
    env.reset(seed=seed)
    rows: dict[str, list] = {}
    for _ in range(n):
        *_, info = env.step(ACT)
        for k in ("wob_true_kn", "rop_true_m_per_h", "bit_depth_true_m", "surface_torque_true_knm"):
            rows.setdefault(k, []).append(info[k])
    return env, {k: np.array(v) for k, v in rows.items()}


def test_true_feedback_trajectory_does_not_depend_on_the_sensors() -> None:
    _, noisy = _run(rig_feedback="true", sensors=SensorConfig.rig())
    _, clean = _run(rig_feedback="true", sensors=SensorConfig.noiseless())
    for k in noisy:
        np.testing.assert_array_equal(noisy[k], clean[k])
    # with sensed feedback the same two suites give different true trajectories: the faults reach the loop
    _, noisy_s = _run(sensors=SensorConfig.rig())
    _, clean_s = _run(sensors=SensorConfig.noiseless())
    assert not np.array_equal(noisy_s["wob_true_kn"], clean_s["wob_true_kn"])


def test_a_calibration_offset_present_at_the_tare_cancels() -> None:
    offset = 30e3  # [N] 3 t of hook-load calibration error
    _, clean = _run(sensors=SensorConfig.noiseless())
    _, biased = _run(sensors=SensorConfig.noiseless().with_channel(HOOKLOAD, bias=offset))
    np.testing.assert_allclose(biased["wob_true_kn"], clean["wob_true_kn"], rtol=1e-6, atol=1e-6)
    # without the tare the driller would hold the setpoint minus the offset: the correction is not trivial
    assert offset / 1e3 > 100 * np.abs(biased["wob_true_kn"] - clean["wob_true_kn"]).max()


def test_hookload_drift_after_the_tare_moves_the_true_wob_by_about_the_drift() -> None:
    cfg = SensorConfig.noiseless().with_channel(HOOKLOAD, drift_std_per_sqrt_s=600.0)  # [N/√s]
    _, clean = _run(sensors=SensorConfig.noiseless())
    env, drifting = _run(sensors=cfg)
    bank = env.sim.bank
    ch = bank.channel_names.index(HOOKLOAD)
    drift_kn = float(bank._drift_prev[0, ch]) / 1e3  # the drift of the last knot, ~1 s ago
    assert abs(drift_kn) > 3.0, "the seed should drift by several kN over the episode"
    moved = np.mean(drifting["wob_true_kn"][-20:] - clean["wob_true_kn"][-20:])
    # sensed HL = true HL + d, surface WOB = tare − sensed: holding the setpoint puts d more on the bit
    assert moved == pytest.approx(drift_kn, rel=0.25, abs=1.0)
    # the ablation ignores the drift
    _, ablated = _run(sensors=cfg, rig_feedback="true")
    _, truth = _run(sensors=SensorConfig.noiseless(), rig_feedback="true")
    np.testing.assert_array_equal(ablated["wob_true_kn"], truth["wob_true_kn"])


def test_the_indicator_is_retared_in_slips_at_a_connection() -> None:
    sc = Scenario(name="conn", connection_interval_s=200.0, connection_duration_s=60.0, duration_s=400.0)
    offset = 20e3
    env = DrillingEnv(scenario=sc, sensors=SensorConfig.noiseless().with_channel(HOOKLOAD, bias=offset))
    env.reset(seed=0)
    ws = float(env.sim.params["ws"][0])
    assert env.sim.rig_state["hookload_ref_n"][0] == pytest.approx(ws + offset)
    phases = []
    for _ in range(200):
        *_, info = env.step(ACT)
        phases.append(info["phase"])
    assert 2 in phases  # the string hung in slips
    # off bottom and still, the sensed hook load is the string weight plus the offset again
    assert env.sim.rig_state["hookload_ref_n"][0] == pytest.approx(ws + offset, rel=1e-4)
    env2 = DrillingEnv(scenario=sc, rig_feedback="true")
    env2.reset(seed=0)
    for _ in range(200):
        env2.step(ACT)
    assert env2.sim.rig_state["hookload_ref_n"][0] == ws  # the ablation keeps the true reference


def test_rig_feedback_is_validated() -> None:
    with pytest.raises(ValueError, match="rig_feedback must be one of"):
        DrillingEnv(rig_feedback="perfect")


# ---------------------------------------------------------------- constraint channel and drilling economics


def test_cost_channel_sums_its_indicators_and_flags_stick_slip() -> None:
    from drill_env.envs.rewards import COST_TERMS

    env = DrillingEnv(scenario=Scenario(name="hard", duration_s=120.0))
    env.reset(seed=0)
    seen = set()
    for _ in range(120):
        _, _, te, tr, info = env.step(
            np.array([1.0, -1.0], dtype=np.float32)
        )  # high WOB, low RPM: stick-slip
        parts = [info[f"cost_{k}"] for k in COST_TERMS]
        assert all(p in (0.0, 1.0) for p in parts) and info["cost"] == sum(parts)
        assert info["cost_stick_slip"] == float(info["stick_slip_index"] > env.config.costs.stick_slip_index)
        assert info["cost_torque"] == float(info["torque_over_limit"])
        seen.update(k for k in COST_TERMS if info[f"cost_{k}"])
        if te or tr:
            break
    assert "stick_slip" in seen


def test_cost_per_metre_reward_telescopes_to_the_bit_runs_cost_per_metre() -> None:
    from drill_env.envs.rewards import REWARD_TERMS

    sc = Scenario(name="short", duration_s=60.0)
    env = DrillingEnv(scenario=sc, reward_mode="cost_per_metre")
    env.reset(seed=0)
    eco = env.config.economics
    total = 0.0
    for _ in range(60):
        _, r, te, tr, info = env.step(ACT)
        assert r == pytest.approx(sum(info[f"reward_{k}"] for k in REWARD_TERMS), abs=1e-12)
        assert (
            info["reward_rop"]
            == info["reward_vibration"]
            == info["reward_torque"]
            == info["reward_bounce"]
            == 0
        )
        total += r
    assert tr and not te
    metres = info["bit_depth_true_m"] - env.sim.hole_depth0_m
    wear_used = (info["wear_flat_mm"] / 1e3) - float(env.sim.env["wear0_m"][0])
    rate = eco.rig_day_rate_usd / 86400.0
    # Bourgoyne's eq. 1.16 as info["cost_per_metre_usd"] always reported it: no trip while the bit is usable
    legacy = (rate * 60.0 + eco.bit_cost_usd * wear_used / 8e-3) / metres
    assert info["cost_per_metre_usd"] == pytest.approx(legacy, rel=1e-9)
    # the run's cost: 60 s of rig time, the bit by wear and the round trip (charged whole at the end)
    t_trip = 2.0 * info["bit_depth_true_m"] / (eco.trip_speed_m_per_h / 3600.0)
    cost = rate * (60.0 + t_trip) + eco.bit_cost_usd * wear_used / 8e-3
    assert info["drilling_cost_usd"] == pytest.approx(cost, rel=1e-9)
    assert info["drilling_cost_per_metre_usd"] == pytest.approx(cost / metres, rel=1e-9)
    assert total == pytest.approx(-cost / metres / eco.cost_scale_usd_per_m, rel=1e-9)
    with pytest.raises(ValueError, match="reward_mode must be one of"):
        DrillingEnv(reward_mode="profit")
