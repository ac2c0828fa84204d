"""Zoo-format hyperparameter files: safe parsing, every env id, the resolved kwargs build real models."""

from __future__ import annotations

import pytest

pytest.importorskip("stable_baselines3", reason="needs stable-baselines3 and torch (extra `train`)")

import torch
import yaml

import drill_env
from drill_env.envs.config import DrillingEnvConfig, Scenario
from training import zoo
from training.vec_env import DrillingSB3VecEnv


def test_parse_expression_literals_and_whitelist() -> None:
    v = zoo.parse_expression(
        "dict(log_std_init=-0.7, net_arch=dict(pi=[64, 64], vf=[64]), activation_fn=nn.Tanh)"
    )
    assert v == {
        "log_std_init": -0.7,
        "net_arch": {"pi": [64, 64], "vf": [64]},
        "activation_fn": torch.nn.Tanh,
    }
    assert zoo.parse_expression("{'norm_obs': True, 'norm_reward': False}") == {
        "norm_obs": True,
        "norm_reward": False,
    }
    assert zoo.parse_expression("th.optim.AdamW") is torch.optim.AdamW
    assert zoo.parse_expression("(1, 'episode')") == (1, "episode")


@pytest.mark.parametrize(
    "text",
    [
        "__import__('os').system('true')",
        "os.system",
        "dict(**x)",
        "lambda: 1",
        "[1] * 3",
        "nn.Module",
        "open('f')",
    ],
)
def test_parse_expression_rejects_code(text: str) -> None:
    with pytest.raises(ValueError):
        zoo.parse_expression(text)


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_files_cover_every_env_and_resolve(algo: str) -> None:
    path = zoo.hyperparams_file(algo)
    data = yaml.safe_load(path.read_text())
    assert set(drill_env.ENV_IDS) <= set(data)
    short = DrillingEnvConfig(scenario=Scenario(name="short", duration_s=20.0))
    for env_id in drill_env.ENV_IDS:
        res = zoo.resolve(zoo.load_hyperparams(algo, env_id))
        assert res["n_envs"] >= 1 and res["n_timesteps"] > 0 and res["policy"] == "MlpPolicy"
        assert res["normalize"] is not None
        lr = res["algo_kwargs"]["learning_rate"]
        assert isinstance(lr, float) or 0 < lr(1.0) < 1e-2
    from agents.sb3_agent import algo_class

    kw = zoo.resolve(zoo.load_hyperparams(algo, drill_env.ENV_IDS[0]))["algo_kwargs"]
    model = algo_class(algo)("MlpPolicy", DrillingSB3VecEnv(8, short, seed=0), device="cpu", **kw)
    assert model.gamma == kw["gamma"]
    assert zoo.describe({"k": kw})  # YAML-safe view
    yaml.safe_dump(zoo.describe({"k": kw}))


def test_resolve_zoo_keys() -> None:
    res = zoo.resolve(
        {"n_envs": 4, "n_timesteps": 1e5, "normalize": True, "learning_rate": "lin_3e-4", "train_freq": [1, "episode"],
         "noise_type": "normal", "noise_std": 0.3, "policy_kwargs": {"net_arch": [32]}}
    )  # fmt: skip
    assert res["n_envs"] == 4 and res["n_timesteps"] == 100_000 and res["normalize"] == {}
    lr = res["algo_kwargs"]["learning_rate"]
    assert lr(1.0) == pytest.approx(3e-4) and lr(0.5) == pytest.approx(1.5e-4)
    assert res["algo_kwargs"]["train_freq"] == (1, "episode")
    assert res["algo_kwargs"]["action_noise"] is not None
    assert zoo.resolve({"normalize": "false"})["normalize"] is None
    with pytest.raises(ValueError, match="unsupported"):
        zoo.resolve({"frame_stack": 4})


def test_unknown_env_id(tmp_path) -> None:
    with pytest.raises(ValueError, match="no hyperparameters"):
        zoo.load_hyperparams("ppo", "Nope-v0")
    with pytest.raises(FileNotFoundError):
        zoo.hyperparams_file("ppo", tmp_path)
