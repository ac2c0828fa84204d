"""Baseline controllers: SB3 interface (single / batch, episode_start), evaluate_policy, and the ROP seeker's
advantage over the constant mid-range setpoint on the default scenario."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import VecMonitor

import agents
import drill_env  # noqa: F401
from agents.base import N_OBS, mse_from_obs
from drill_env.envs.config import DrillingEnvConfig, Scenario
from drill_env.envs.spaces import rescale
from training.evaluate import run_episodes
from training.vec_env import DrillingSB3VecEnv

SHORT = Scenario(name="short", duration_s=60.0)
NAMES = sorted(agents.BASELINES)


@pytest.fixture(scope="module")
def short_cfg() -> DrillingEnvConfig:
    return DrillingEnvConfig(scenario=SHORT)


@pytest.mark.parametrize("name", NAMES)
def test_evaluate_policy_runs(name: str, short_cfg: DrillingEnvConfig) -> None:
    venv = VecMonitor(DrillingSB3VecEnv(2, short_cfg, seed=0))
    agent = agents.make_baseline(name, short_cfg)
    mean, std = evaluate_policy(agent, venv, n_eval_episodes=2, deterministic=True)
    assert np.isfinite(mean) and np.isfinite(std)


@pytest.mark.parametrize("name", NAMES)
def test_predict_single_and_batch(name: str) -> None:
    env = gym.make("drill_env/RopControl-v0")
    obs, _ = env.reset(seed=1)
    agent = agents.make_baseline(name)
    a1, state = agent.predict(obs, episode_start=np.array([True]))
    assert a1.shape == (2,) and state is None
    assert np.all(np.abs(a1) <= 1.0)
    batch = np.stack([obs, obs, obs])
    ab, _ = agent.predict(batch, episode_start=np.ones(3, dtype=bool))
    assert ab.shape == (3, 2) and ab.dtype == np.float32
    for _ in range(30):  # a few steps of a real episode
        obs, *_ = env.step(a1)
        a1, _ = agent.predict(obs)
        assert np.all(np.isfinite(a1)) and np.all(np.abs(a1) <= 1.0)
    with pytest.raises(ValueError):
        agent.predict(np.zeros(N_OBS - 1))


def test_constant_maps_to_its_setpoints() -> None:
    cfg = DrillingEnvConfig()
    a, _ = agents.ConstantSetpointAgent(80.0, 120.0).predict(np.zeros((2, N_OBS)))
    wob, rpm, clipped = rescale(a.astype(np.float64), cfg)
    np.testing.assert_allclose(wob, 80e3, rtol=1e-5)
    np.testing.assert_allclose(rpm, 120.0, rtol=1e-5)
    assert not clipped.any()


def test_random_agent_reproducible() -> None:
    obs = np.zeros((4, N_OBS))
    a = agents.RandomAgent(seed=3).predict(obs)[0]
    b = agents.RandomAgent(seed=3).predict(obs)[0]
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, agents.RandomAgent(seed=4).predict(obs)[0])


@pytest.mark.parametrize("name", ["rop_seeker", "extremum_seeking", "mse_founder"])
def test_episode_start_resets_only_that_env(name: str) -> None:
    venv = gym.make_vec("drill_env/RopControl-v0", num_envs=2, vectorization_mode="vector_entry_point")
    obs, _ = venv.reset(seed=5)
    agent = agents.make_baseline(name)
    start = np.array([True, True])
    for _ in range(40):
        act, _ = agent.predict(obs, episode_start=start)
        start[:] = False
        obs, *_ = venv.step(act)
    before = {k: v.copy() for k, v in agent.state.items()}
    fresh = agent._new_state(2)
    agent.predict(obs, episode_start=np.array([False, True]))
    # env 1 restarted from the fresh state (then advanced one step); env 0 carried on from its own state
    changed_0 = any(not np.array_equal(agent.state[k][0], before[k][0]) for k in before)
    assert changed_0 or name == "mse_founder"
    first_step = agents.make_baseline(name)
    first_step.predict(obs[1:2], episode_start=np.array([True]))
    for k in fresh:
        np.testing.assert_allclose(agent.state[k][1], first_step.state[k][0], err_msg=k)


def test_mse_from_obs_matches_teale_on_truth() -> None:
    """In steady drilling with true observations, the surface MSE equals the simulator's downhole Teale MSE."""
    env = gym.make("drill_env/RopControl-v0", observation="true")
    obs, _ = env.reset(seed=0)
    a = agents.ConstantSetpointAgent(80.0, 140.0).predict(obs)[0]
    vals = []
    for t in range(60):
        obs, _, _, _, info = env.step(a)
        if t >= 40:
            vals.append((float(mse_from_obs(obs)), info["mse_mpa"]))
    est, true = np.array(vals).mean(0)
    assert est == pytest.approx(true, rel=0.1)


def test_rop_seeker_beats_constant_midrange_fast() -> None:
    """Fast variant: the first 400 s (shale into sandstone) on the default scenario, two seeds."""
    short = Scenario(name="first400", duration_s=400.0)
    seeds = [100, 101]
    kw = {"scenario": short}
    seeker = run_episodes(agents.make_baseline("rop_seeker"), "drill_env/RopControl-v0", seeds, env_kwargs=kw)
    const = run_episodes(agents.make_baseline("constant"), "drill_env/RopControl-v0", seeds, env_kwargs=kw)
    assert seeker.per_episode["rop_true_m_per_h"].mean() > const.per_episode["rop_true_m_per_h"].mean()


def test_rop_seeker_beats_constant_midrange_full_episode() -> None:
    """A full default episode (1800 s, ≈ 2 s of compute): the constant mid-range setpoint stalls in the limestone."""
    seeds = [100, 101]
    seeker = run_episodes(agents.make_baseline("rop_seeker"), "drill_env/RopControl-v0", seeds)
    const = run_episodes(agents.make_baseline("constant"), "drill_env/RopControl-v0", seeds)
    s, c = seeker.per_episode["rop_true_m_per_h"], const.per_episode["rop_true_m_per_h"]
    assert np.all(s > 1.5 * c), (s, c)
    assert const.per_episode["torque_trip"].all()
    assert not seeker.per_episode["torque_trip"].any()
