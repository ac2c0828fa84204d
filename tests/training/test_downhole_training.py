"""The downhole sub's 15-row observation through every shell: the SB3 VecEnv, a short PPO run and the agents.

Before the spaces were built in one place (``drill_env.envs.spaces``) the SB3 VecEnv declared the fixed 12-row
box while the simulator wrote 15 rows with a downhole sub.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3", reason="needs stable-baselines3 and torch (extra `train`)")

from agents import make_baseline
from drill_env.envs import DrillingEnv, DrillingEnvConfig, obs_fields
from drill_env.envs.config import Scenario
from drill_env.sensing import SensorConfig
from training.train import train
from training.vec_env import DrillingSB3VecEnv

DOWNHOLE = {
    "sensors": SensorConfig.paper(include_downhole=True),
    "scenario": Scenario(name="short", duration_s=40.0),
}


def test_sb3_vec_env_declares_the_downhole_observation() -> None:
    cfg = DrillingEnvConfig(**DOWNHOLE)
    venv = DrillingSB3VecEnv(2, cfg, seed=0)
    obs = venv.reset()
    assert venv.observation_space.shape == (15,) == obs.shape[1:]
    assert venv.observation_space.shape == DrillingEnv(cfg).observation_space.shape
    obs, _, _, _ = venv.step(np.zeros((2, 2), dtype=np.float32))
    assert venv.observation_space.contains(obs[0].astype(np.float32))
    assert np.any(obs[:, 12:] != 0.0)  # the telemetered rows carry readings


def test_ppo_trains_a_few_hundred_steps_with_the_downhole_sub(tmp_path: Path) -> None:
    r = train(
        "ppo", seed=0, timesteps=256, out=tmp_path / "run", overrides={"n_steps": 64, "batch_size": 64, "n_epochs": 1},
        n_envs=2, env_kwargs=DOWNHOLE, checkpoint_freq=10_000, eval_freq=10_000, n_eval_episodes=1, progress=False,
        command="pytest",
    )  # fmt: skip
    assert r.timesteps >= 256
    assert (tmp_path / "run" / "model.zip").is_file()


def test_baselines_read_the_config_layout() -> None:
    cfg = DrillingEnvConfig(**DOWNHOLE)
    env = DrillingEnv(cfg)
    obs, _ = env.reset(seed=0)
    agent = make_baseline("rop_seeker", config=cfg)
    action, _ = agent.predict(obs)
    assert action.shape == (2,) and np.all(np.abs(action) <= 1.0)
    with pytest.raises(ValueError, match=f"{len(obs_fields(cfg))} values"):
        make_baseline("rop_seeker", config=cfg).predict(obs[:12])
