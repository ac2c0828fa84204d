"""``drill-env train`` and ``drill-env evaluate`` smoke runs."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3", reason="needs stable-baselines3 and torch (extra `train`)")

from drill_env.cli import main


def test_cli_train_then_evaluate(tmp_path: Path, capsys) -> None:
    run = tmp_path / "run"
    rc = main(["train", "--algo", "ppo", "--timesteps", "512", "--n-envs", "2", "--seed", "4",
               "--hp", "n_steps=128", "batch_size=128", "n_epochs=1", "--checkpoint-freq", "256",
               "--eval-freq", "100000000", "--eval-episodes", "1", "--no-progress", "--out", str(run)])  # fmt: skip
    assert rc == 0
    assert (run / "model.zip").is_file() and (run / "vecnormalize.pkl").is_file()
    assert "--algo ppo" in (run / "command.txt").read_text()
    ev = tmp_path / "eval"
    rc = main(["evaluate", "--agents", "constant,rop_seeker", f"ppo={run / 'model.zip'}", "--seeds", "2",
               "--no-regret", "--no-figures", "--no-progress", "--out", str(ev)])  # fmt: skip
    assert rc == 0
    out = capsys.readouterr().out
    assert "| ppo |" in out and "| rop_seeker |" in out
    assert (ev / "results.csv").is_file()


def test_cli_errors(tmp_path: Path) -> None:
    assert main(["evaluate", "--agents", "nope", "--out", str(tmp_path), "--no-progress"]) == 2
    assert main(["train", "--algo", "ppo", "--env", "drill_env/RopControl-v0", "--hyperparams",
                 str(tmp_path), "--out", str(tmp_path / "r"), "--no-progress"]) == 2  # fmt: skip


def test_train_rounding_is_announced_and_algos_have_yaml(tmp_path: Path, capsys) -> None:
    from training.train import ALGOS, planned_timesteps, rounding_note
    from training.zoo import HYPERPARAMS_DIR

    assert all((HYPERPARAMS_DIR / f"{a}.yml").is_file() for a in ALGOS) and "ppo" in ALGOS
    assert planned_timesteps("ppo", 0, 20_000, 64, {"n_steps": 512}) == 32_768
    assert planned_timesteps("ppo", 0, 32_768, 64, {"n_steps": 512}) == 32_768
    assert planned_timesteps("sac", 0, 1001, 4, {}) == 1004
    assert planned_timesteps("td3", 0, 1001, 4, {"train_freq": [2, "step"]}) == 1008
    assert "32768" in rounding_note("ppo", 20_000, 32_768, 64, {"n_steps": 512})
    run = tmp_path / "run"
    rc = main(["train", "--algo", "ppo", "--timesteps", "300", "--n-envs", "2", "--hp", "n_steps=128",
               "batch_size=128", "n_epochs=1", "--eval-freq", "100000000", "--no-progress", "--out", str(run)])  # fmt: skip
    assert rc == 0
    err = capsys.readouterr().err
    assert "asked for 300, will run 512" in err and "No evaluation ran" in err
    assert str(run / "model.zip") in (run / "eval" / "NO_EVALUATION.txt").read_text()
    assert main(["train", "--algo", "ppo", "--out", str(run / "model.zip"), "--no-progress"]) == 2
