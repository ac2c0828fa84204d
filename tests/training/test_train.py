"""Training runs: a tiny PPO run saves / reloads / predicts identically; resume after a crash; SAC and TD3 run;
atomic checkpoint files."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3", reason="needs stable-baselines3 and torch (extra `train`)")

from stable_baselines3.common.callbacks import BaseCallback

from agents import SB3Agent
from drill_env.envs.config import Scenario
from training.callbacks import latest_checkpoint
from training.train import train

SHORT = {"scenario": Scenario(name="short", duration_s=60.0)}
TINY_PPO = {"n_steps": 128, "batch_size": 256, "n_epochs": 2}


class Crash(BaseCallback):
    """Simulated interruption: the process dies (an exception nobody catches) at ``at`` timesteps."""

    def __init__(self, at: int) -> None:
        super().__init__()
        self.at = at

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.at:
            raise RuntimeError("simulated crash")
        return True


def _no_tmp_files(out: Path) -> None:
    assert not [p for p in out.rglob("*") if ".tmp" in p.name]


def test_tiny_ppo_trains_saves_reloads_and_predicts_identically(tmp_path: Path) -> None:
    out = tmp_path / "run"
    r = train(
        "ppo", seed=3, timesteps=2048, out=out, overrides=TINY_PPO, n_envs=4, env_kwargs=SHORT,
        checkpoint_freq=1024, eval_freq=1024, n_eval_episodes=2, progress=False, command="pytest",
    )  # fmt: skip
    assert r.timesteps >= 2048 and r.interrupted is None
    for name in ("model.zip", "vecnormalize.pkl", "config.yml", "command.txt", "summary.json",
                 "eval/evaluations.npz", "eval/best_model.zip", "eval/best_vecnormalize.pkl"):  # fmt: skip
        assert (out / name).is_file(), name
    assert list((out / "tb").rglob("events.out.tfevents*"))
    cfg = yaml.safe_load((out / "config.yml").read_text())
    assert cfg["algo"] == "ppo" and cfg["seed"] == 3 and cfg["eval_seeds"] == [10_000, 10_001]
    assert (
        cfg["resolved"]["algo_kwargs"]["n_steps"] == 128 and cfg["resolved"]["normalize"]["norm_obs"] is True
    )
    assert (out / "command.txt").read_text().strip() == "pytest"
    _no_tmp_files(out)

    rng = np.random.default_rng(0)
    obs = (rng.normal(size=(16, 12)) * [50, 5, 10, 1e-3, 1e-3, 40, 900, 5, 0.5, 100, 60, 120]).astype(
        np.float32
    )
    obs[:, [0, 5, 9, 10, 11]] = np.abs(obs[:, [0, 5, 9, 10, 11]])
    vn = r.model.get_vec_normalize_env()
    expected, _ = r.model.predict(vn.normalize_obs(obs), deterministic=True)
    expected_one, _ = r.model.predict(vn.normalize_obs(obs[0]), deterministic=True)
    for path in (out / "model.zip", out):  # a zip or the run folder
        agent = SB3Agent.load(path)
        assert agent.vecnormalize is not None
        got, _ = agent.predict(obs, deterministic=True)
        np.testing.assert_array_equal(got, expected)
        one, _ = agent.predict(obs[0])
        np.testing.assert_array_equal(one, expected_one)
    best = SB3Agent.load(out / "eval" / "best_model.zip")
    assert best.vecnormalize is not None

    with pytest.raises(ValueError, match="already holds a run"):
        train("ppo", timesteps=2048, out=out, overrides=TINY_PPO, n_envs=4, progress=False)


def test_resume_after_interruption(tmp_path: Path) -> None:
    out = tmp_path / "run"
    kw = dict(overrides=TINY_PPO, n_envs=4, env_kwargs=SHORT, checkpoint_freq=1024, eval_freq=10**9,
              n_eval_episodes=1, progress=False, command="pytest")  # fmt: skip
    with pytest.raises(RuntimeError, match="simulated crash"):
        train("ppo", seed=1, timesteps=5120, out=out, extra_callbacks=[Crash(2600)], **kw)
    ck = latest_checkpoint(out / "checkpoints")
    assert ck is not None
    assert 2600 - 1024 <= ck["timesteps"] <= 2600  # lost at most one checkpoint interval
    assert not (out / "model.zip").exists()
    assert Path(ck["vecnormalize"]).is_file()
    _no_tmp_files(out)
    r = train("ppo", seed=1, timesteps=5120, out=out, resume=True, **kw)
    assert r.timesteps >= 5120
    cfg = yaml.safe_load((out / "config.yml").read_text())
    assert cfg["resumes"][0]["from_timesteps"] == ck["timesteps"]
    assert cfg["resumes"][0]["env_seed"] != 1
    assert json.loads((out / "summary.json").read_text())["finished"] is True
    agent = SB3Agent.load(out / "model.zip")
    assert agent.model.num_timesteps == r.timesteps
    assert agent.predict(np.zeros((2, 12), dtype=np.float32))[0].shape == (2, 2)
    # resuming a finished run is a no-op that keeps the model
    r2 = train("ppo", seed=1, timesteps=5120, out=out, resume=True, **kw)
    assert r2.timesteps == r.timesteps


def test_latest_checkpoint_skips_a_bad_pointer(tmp_path: Path) -> None:
    out = tmp_path / "run"
    train("ppo", timesteps=1024, out=out, overrides=TINY_PPO, n_envs=4, env_kwargs=SHORT, checkpoint_freq=512,
          eval_freq=10**9, n_eval_episodes=1, progress=False)  # fmt: skip
    d = out / "checkpoints"
    good = latest_checkpoint(d)
    (d / "latest.json").write_text("{ half-writ")
    (d / f"model_{good['timesteps'] + 512}.zip").write_text("not a zip")
    assert latest_checkpoint(d)["timesteps"] == good["timesteps"]


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_off_policy_runs_and_checkpoints_replay_buffer(algo: str, tmp_path: Path) -> None:
    out = tmp_path / algo
    hp = {"learning_starts": 64, "buffer_size": 2000, "batch_size": 32, "gradient_steps": 1,
          "policy_kwargs": "dict(net_arch=[32, 32])"}  # fmt: skip
    r = train(algo, timesteps=256, out=out, overrides=hp, n_envs=2, env_kwargs=SHORT, checkpoint_freq=128,
              eval_freq=10**9, n_eval_episodes=1, progress=False)  # fmt: skip
    assert r.timesteps >= 256
    ck = latest_checkpoint(out / "checkpoints")
    assert Path(ck["replay_buffer"]).is_file()
    agent = SB3Agent.load(out / "model.zip")
    assert agent.label == algo
    assert agent.predict(np.zeros(12, dtype=np.float32))[0].shape == (2,)
