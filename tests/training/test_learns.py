"""A learner learns: PPO trained for two rollouts (32,768 steps, ~5 CPU s here, well inside the 60 s the issue
allows on two cores) beats the ``random`` reference of the suite's ``default`` task on its evaluation seeds.

The margin was measured before this test was written (``training.train`` seeds 0–4, 32,768 steps, the 8
evaluation seeds of ``tasks("v1")`` ``default``): mean return −9.9, −10.2, −8.7, −8.0, −6.2 against random's
−13.7, so the test is not on a knife's edge; the seed is fixed so a failure is a change of behaviour, not luck."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3", reason="needs stable-baselines3 and torch (extra `train`)")

from agents import RandomAgent, SB3Agent
from drill_env.suite import task
from training.evaluate import run_episodes
from training.train import train

STEPS = 2 * 256 * 64  # two PPO rollouts of the shipped hyperparameters (n_steps 256 × 64 envs)


def test_ppo_trained_briefly_beats_random_on_the_default_task(tmp_path: Path) -> None:
    t = task("default")
    seeds = list(t.eval_seeds)
    res = train("ppo", t.env_id, seed=0, timesteps=STEPS, out=tmp_path / "ppo", env_kwargs=dict(t.kwargs),
                eval_freq=10**9, checkpoint_freq=10**9, progress=False)  # fmt: skip
    assert res.timesteps == STEPS
    ppo = run_episodes(SB3Agent.load(tmp_path / "ppo" / "model.zip"), t.env_id, seeds,
                       env_kwargs=dict(t.kwargs), record=False).per_episode["return"]  # fmt: skip
    rnd = run_episodes(RandomAgent(seed=0, config=t.config()), t.env_id, seeds, env_kwargs=dict(t.kwargs),
                       record=False).per_episode["return"]  # fmt: skip
    np.testing.assert_allclose(rnd, t.per_seed["random"], rtol=1e-9)  # the suite's random reference
    assert ppo.mean() > rnd.mean() + 1.0, (ppo, rnd)
