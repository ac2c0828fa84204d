"""Minari (offline-RL datasets) records the env with its infos and recovers it (issue 12, integration fixes).

``minari.DataCollector(..., record_infos=True)`` requires the reset ``info`` and every step ``info`` to share one
structure (key set and types); it failed with a pytree error while ``scenario`` was in the reset info only.
"""

from __future__ import annotations

import numpy as np
import pytest

minari = pytest.importorskip("minari", reason="needs minari (extra `offline`: pip install -e '.[offline]')")
pytest.importorskip("h5py", reason="needs h5py (extra `offline`: pip install -e '.[offline]')")
pytest.importorskip(
    "jax", reason="needs jax for minari.DataCollector (extra `offline`: pip install -e '.[offline]')"
)

import gymnasium as gym  # noqa: E402

import drill_env  # noqa: E402,F401  (registers the env ids)


def test_minari_records_two_episodes_with_infos_and_recovers_the_env(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    base = gym.make("drill_env/RopControl-v0", max_episode_steps=15)
    obs_shape = base.observation_space.shape
    assert obs_shape is not None
    env = minari.DataCollector(base, record_infos=True)
    actions = np.random.default_rng(0)
    rewards = []
    for seed in (0, 1):
        env.reset(seed=seed)
        done, total = False, 0.0
        while not done:
            _, r, term, trunc, _ = env.step(actions.uniform(-1.0, 1.0, size=2).astype(np.float32))
            total += r
            done = term or trunc
        rewards.append(total)
    ds = env.create_dataset(
        dataset_id="drill_env/test-random-v0",
        algorithm_name="uniform random",
        author="drill_env tests",
        author_email="tests@example.invalid",
        code_permalink="https://example.invalid/drill_env",
        description="two short episodes",
    )
    env.close()

    assert ds.total_episodes == 2 and ds.total_steps == 30
    episodes = list(ds.iterate_episodes())
    for ep, total in zip(episodes, rewards, strict=True):
        assert len(ep.actions) == 15 and ep.observations.shape == (16, *obs_shape)
        assert float(np.sum(ep.rewards)) == pytest.approx(total, rel=1e-6)
        # infos: one entry for the reset and one per step, the physics fields recorded as numbers
        assert len(ep.infos["rop_est_m_per_h"]) == 16
        assert np.all(np.isfinite(ep.infos["rop_est_m_per_h"]))
        assert np.all(np.diff(ep.infos["time_s"]) > 0)
    recovered = ds.recover_environment()
    assert recovered.spec is not None and recovered.spec.id == "drill_env/RopControl-v0"
    obs, info = recovered.reset(seed=0)
    assert recovered.observation_space.contains(obs) and "scenario" in info
    recovered.close()


def test_step_info_has_the_reset_info_keys_and_types() -> None:
    env = gym.make("drill_env/RopControl-v0")
    _, reset_info = env.reset(seed=3)
    _, _, _, _, step_info = env.step(env.action_space.sample())
    assert set(reset_info) == set(step_info)
    for key, value in reset_info.items():
        assert type(value) is type(step_info[key]), key
    env.close()
