"""PPO-Lagrangian's callback: the penalty enters the rollout's rewards, the multiplier rises over budget and
falls back to 0 under it; the evaluation counts the cost through the safety wrapper."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("stable_baselines3", reason="needs stable-baselines3 and torch (extra `train`)")

from training.lagrangian import LagrangianCallback


class _Logger:
    def __init__(self) -> None:
        self.values: dict[str, float] = {}

    def record(self, key: str, value: float) -> None:
        self.values[key] = value


def _callback(**kw):  # type: ignore[no-untyped-def]
    cb = LagrangianCallback(cost_budget=10.0, reference_return=-5.0, lr=0.5, **kw)
    cb.model = SimpleNamespace(get_vec_normalize_env=lambda: None, logger=_Logger())
    cb.num_timesteps = 0
    return cb


def _episode(cb, cost_per_step: float, steps: int = 4):  # type: ignore[no-untyped-def]
    """Two envs for ``steps`` steps, the episodes ending at the last one; returns the rewards seen."""
    seen = []
    for k in range(steps):
        rewards = np.ones(2, dtype=np.float32)
        cb.locals = {"infos": [{"cost": cost_per_step}] * 2, "rewards": rewards,
                     "dones": np.full(2, k == steps - 1)}  # fmt: skip
        cb._on_step()
        seen.append(rewards.copy())
    cb._on_rollout_end()
    return np.array(seen)


def test_lambda_rises_over_budget_penalises_and_falls_back() -> None:
    cb = _callback()
    assert cb.kappa == pytest.approx(0.5)  # |J_ref| / d
    r = _episode(cb, 5.0)  # episode cost 20 > 10
    assert np.all(r == 1.0)  # lambda was 0 during this rollout
    assert cb.lam == pytest.approx(0.5 * (20 - 10) / 10)
    r = _episode(cb, 5.0)
    np.testing.assert_allclose(r, 1.0 - 0.5 * 0.5 * 5.0)  # r - lambda * kappa * c
    assert cb.lam == pytest.approx(1.0)
    for _ in range(5):
        _episode(cb, 0.0)  # under budget: lambda decreases to 0, never below
    assert cb.lam == 0.0
    assert cb.model.logger.values["lagrangian/lambda"] == 0.0


def test_fixed_lambda_is_unconstrained_ppo_and_bad_budget_refused() -> None:
    cb = _callback(learn_lambda=False)
    r = _episode(cb, 5.0)
    assert cb.lam == 0.0 and np.all(r == 1.0)
    assert cb.history[-1]["episode_cost"] == pytest.approx(20.0)
    with pytest.raises(ValueError, match="cost_budget must be > 0"):
        LagrangianCallback(cost_budget=0.0, reference_return=-1.0)


def _published():  # type: ignore[no-untyped-def]
    import json
    from pathlib import Path

    return json.loads((Path(__file__).resolve().parents[2] / "docs/results/safe_rl.json").read_text())


def test_published_table_is_the_mean_of_its_runs() -> None:
    pub = _published()
    runs = pub["tables"]["runs"]["rows"]
    for row in pub["tables"]["agents"]["rows"]:
        algo = "ppo_lagrangian" if row[0] == "PPO-Lagrangian" else "ppo"
        mine = [r for r in runs if r[0] == algo]
        assert row[1] == len(mine) == 3
        # footage, cost, return, final lambda, training episode cost, training rollouts over budget
        for j, k in ((2, 2), (3, 3), (5, 4), (6, 5), (7, 6), (8, 7)):
            assert row[j] == pytest.approx(np.mean([r[k] for r in mine]), rel=1e-12)
        assert (row[6] > 0) == (algo == "ppo_lagrangian")  # lambda moves only when it is learned


def test_published_result_is_what_docs_say() -> None:
    """docs/rl.md's reading of the table: both within budget at evaluation; PPO-Lagrangian over budget in fewer
    training rollouts and at a lower training episode cost; its footage within a few per cent of PPO's; λ > 0."""
    rows = {r[0]: r for r in _published()["tables"]["agents"]["rows"]}
    ppo, lag = rows["PPO (unconstrained)"], rows["PPO-Lagrangian"]
    assert ppo[4] == 0.0 and lag[4] == 0.0  # episodes over budget at evaluation
    assert lag[8] < ppo[8] and lag[7] < ppo[7]  # training: rollouts over budget, episode cost
    assert abs(lag[2] / ppo[2] - 1.0) < 0.05  # footage
    runs = [r for r in _published()["tables"]["runs"]["rows"] if r[0] == "ppo_lagrangian"]
    assert all(r[5] > 0 for r in runs)


@pytest.mark.slow
def test_published_runs_are_what_the_code_computes(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """Seed 0 of both agents retrained at the published budget and evaluated: the same footage, cost and λ."""
    import dataclasses

    from drill_env.suite import task
    from training.lagrangian import evaluate_run, train_one

    pub = _published()
    t = dataclasses.replace(task(pub["values"]["task"]), cost_budget=pub["values"]["cost_budget"])
    for algo, constrained in (("ppo", False), ("ppo_lagrangian", True)):
        rec = train_one(t, 0, pub["values"]["timesteps"], tmp_path / algo, constrained)
        ev = evaluate_run(t, tmp_path / algo / "model.zip")
        want = next(r for r in pub["tables"]["runs"]["rows"] if r[0] == algo and r[1] == 0)
        got = [np.mean(ev["metres_drilled"]), np.mean(ev["cost"]), np.mean(ev["return"]), rec["lambda"]]
        np.testing.assert_allclose(got, want[2:6], rtol=1e-6, err_msg=algo)
