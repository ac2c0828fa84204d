"""The economic objective of ``reward_mode="cost_per_metre"`` (DrillingEconomics): a stall or an idle bit never
pays, a stall is charged the time to free the string, the return is the run's cost per metre."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import drill_env  # noqa: F401
from drill_env.envs import DrillingEnvConfig
from drill_env.envs.config import DrillingEconomics
from drill_env.envs.spaces import setpoints_to_action


def _episode(wob_kn: float, rpm: float, seed: int, **kw: object) -> tuple[float, dict]:
    """Return and last info of one episode at a constant setpoint, in the cost-per-metre mode."""
    env = gym.make("drill_env/RopControl-v0", reward_mode="cost_per_metre", **kw)
    env.reset(seed=seed)
    cfg = env.unwrapped.config
    a = setpoints_to_action(np.array([wob_kn * 1e3]), np.array([rpm]), cfg)[0]
    ret, info = 0.0, {}
    for _ in range(env.spec.max_episode_steps):
        _, r, te, tr, info = env.step(a)
        ret += float(r)
        if te or tr:
            break
    env.close()
    return ret, info


@pytest.mark.parametrize("seed", [0, 1])
def test_stalling_and_idling_score_below_the_best_constant(seed: int) -> None:
    """The issue's case: 150 kN / 40 rpm stalls the string after ~30 s and 10 kN / 40 rpm hardly cuts; both used
    to beat 122 kN / 160 rpm (−22.9 vs −39.0 on seed 0, stalling dodged the per-step penalties and paid no trip)."""
    best, info_best = _episode(122.0, 160.0, seed)
    stall, info_stall = _episode(150.0, 40.0, seed)
    idle, info_idle = _episode(10.0, 40.0, seed)
    assert info_stall["torque_trip"] and not info_best["torque_trip"] and not info_idle["torque_trip"]
    assert stall < best and idle < best
    assert stall < 10 * best and idle < 10 * best  # not by a hair: by an order of magnitude
    for r, info in ((best, info_best), (stall, info_stall), (idle, info_idle)):  # the return is −Φ(T) / scale
        assert r == pytest.approx(-info["drilling_cost_per_metre_usd"] / 100.0, rel=1e-9)


def test_a_stall_is_charged_the_time_to_free_the_string_and_the_trip() -> None:
    eco = DrillingEconomics(stall_recovery_h=2.0)
    ret, info = _episode(150.0, 40.0, 0, economics=eco)
    assert info["torque_trip"]
    rate = eco.rig_day_rate_usd / 86400.0
    wear_used = info["wear_flat_mm"] / 1e3 - 1.2e-3
    t_trip = 2.0 * info["bit_depth_true_m"] / (eco.trip_speed_m_per_h / 3600.0)
    cost = rate * (info["time_s"] + 2.0 * 3600.0 + t_trip) + eco.bit_cost_usd * wear_used / 8e-3
    assert info["drilling_cost_usd"] == pytest.approx(cost, rel=1e-9)
    metres = info["bit_depth_true_m"] - DrillingEnvConfig().string.bit_depth_md_m
    assert info["drilling_cost_per_metre_usd"] == pytest.approx(cost / max(metres, 1.0), rel=1e-9)
    cheaper, _ = _episode(150.0, 40.0, 0, economics=DrillingEconomics(stall_recovery_h=0.0))
    assert cheaper > ret  # the recovery time is what the stall costs beyond the trip


def test_the_trip_accrues_with_time_and_is_whole_at_the_end() -> None:
    """While the run goes on, Φ carries t / duration of the trip; the step that ends the episode carries all of
    it, so the reward telescopes to −Φ(T) / scale whatever ends the run."""
    env = gym.make("drill_env/RopControl-v0", reward_mode="cost_per_metre").unwrapped
    env.reset(seed=3)
    eco, a = env.config.economics, np.array([0.2, 0.5], np.float32)
    rate = eco.rig_day_rate_usd / 86400.0
    for _ in range(100):
        _, _, te, tr, info = env.step(a)
    assert not (te or tr)
    t_trip = 2.0 * info["bit_depth_true_m"] / (eco.trip_speed_m_per_h / 3600.0)
    wear_used = info["wear_flat_mm"] / 1e3 - 1.2e-3
    accrued = rate * (100.0 + t_trip * 100.0 / 1800.0) + eco.bit_cost_usd * wear_used / 8e-3
    assert info["drilling_cost_usd"] == pytest.approx(accrued, rel=1e-9)


def test_economics_validation_names_the_field_and_range() -> None:
    with pytest.raises(ValueError, match=r"DrillingEconomics\.stall_recovery_h must be in \[0, 240\] h"):
        DrillingEconomics(stall_recovery_h=-1.0)
    with pytest.raises(ValueError, match=r"DrillingEconomics\.min_footage_m must be in"):
        DrillingEconomics(min_footage_m=0.0)


def test_published_before_and_after_are_what_the_code_computes() -> None:
    """docs/results/economics.json (docs/envs.md) against a fresh run; "before" is the issue's −22.9 / −29.4 (stall)
    and −39.0 / −39.8 (122 kN / 160 rpm), recomputed from the same episodes."""
    import json
    from pathlib import Path

    from drill_env.envs.economics import SEEDS, SETPOINTS, compare

    c = compare()
    np.testing.assert_allclose(c["before"][0], [-22.89, -29.37], atol=0.01)
    np.testing.assert_allclose(c["before"][2], [-38.96, -39.79], atol=0.01)
    assert np.all(c["after"][:2] < c["after"][2][None, :])
    pub = json.loads((Path(__file__).resolve().parents[2] / "docs/results/economics.json").read_text())
    rows = pub["tables"]["named"]["rows"]
    assert len(rows) == len(SETPOINTS) * len(SEEDS)
    for row in rows:
        j = [f"{w:g} kN / {r:g} rpm" for w, r, _ in SETPOINTS].index(row[0])
        k = SEEDS.index(row[2])
        assert row[6] == pytest.approx(c["before"][j, k], rel=1e-9)
        assert row[7] == pytest.approx(c["after"][j, k], rel=1e-9)
        assert row[8] == pytest.approx(c["cpm"][j, k], rel=1e-9)
