"""PPO-Lagrangian over SB3: constrained RL on the cost channel with a per-episode budget (issue 19).

OmniSafe does not install with the project's pins (``uv pip install --dry-run omnisafe``: omnisafe 0.5.0 takes
gymnasium 0.28.1 and pandas 2.0.3, the project needs gymnasium >= 1.1), so this is a small Lagrangian wrapper of
SB3's PPO (Ray, Achiam & Amodei 2019, "Benchmarking Safe Exploration"; the dual ascent of
Altman's constrained MDPs): the policy maximises J_r − λ (J_c − d), with J_c the episode's summed
``info["cost"]`` (:class:`drill_env.wrappers.SafetyGymnasiumWrapper`'s cost), d the task's ``cost_budget``, and the
multiplier λ ≥ 0 raised while the episodes of the last rollout were over budget:

    λ ← max(0, λ + η · (J̄_c − d) / d)                       (after every rollout)
    r'_t = r_t − λ · κ · c_t,   κ = |J_ref| / d              (every step, before VecNormalize's scaling)

κ turns a cost-step into reward units so that λ is dimensionless: at λ = 1 spending the whole budget costs as much
as the reference return |J_ref| (the task's ``constant_best``). :class:`LagrangianCallback` does both inside
:func:`training.train.train` (``extra_callbacks``): it subtracts the penalty from the rollout's rewards in place
(SB3 adds them to the buffer after the callback's ``on_step``; with VecNormalize the penalty is scaled by the
same return statistics as the reward) and updates λ at the end of each rollout. λ is saved beside the model
(``lagrangian.json``) and logged (``lagrangian/lambda``, ``lagrangian/episode_cost``).

``python -m training.lagrangian --task default --seeds 3 --timesteps 200000 --out DIR`` trains PPO-Lagrangian and
unconstrained PPO (the same code with λ fixed at 0) and evaluates both on the task's evaluation seeds: footage,
cost, return (``DIR/safe_rl.json``; ``--results`` for the docs, ``--cost-budget B`` for another budget than the
task's).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback


class LagrangianCallback(BaseCallback):
    """The Lagrangian penalty and the dual update (module docstring).

    Args:
        cost_budget: d, the per-episode budget (> 0).
        reference_return: J_ref, the scale of the task's return (its magnitude is used).
        lr: η, the dual step per rollout.
        initial_lambda: λ at the start.
        learn_lambda: False keeps λ fixed (λ = 0: unconstrained PPO through the same code).
    """

    def __init__(
        self, cost_budget: float, reference_return: float, lr: float = 0.05, initial_lambda: float = 0.0,
        learn_lambda: bool = True,
    ) -> None:  # fmt: skip
        super().__init__()
        if not cost_budget > 0:
            raise ValueError(f"LagrangianCallback: cost_budget must be > 0, got {cost_budget!r}")
        self.budget = float(cost_budget)
        self.kappa = abs(float(reference_return)) / self.budget
        self.lr = float(lr)
        self.lam = float(initial_lambda)
        self.learn_lambda = bool(learn_lambda)
        self._ep_cost: np.ndarray | None = None
        self._done_costs: list[float] = []
        self.history: list[dict[str, float]] = []

    def _on_step(self) -> bool:
        infos, rewards, dones = self.locals["infos"], self.locals["rewards"], self.locals["dones"]
        cost = np.array([float(i.get("cost", 0.0)) for i in infos])
        if self._ep_cost is None:
            self._ep_cost = np.zeros(cost.size)
        self._ep_cost += cost
        for j in np.flatnonzero(dones):
            self._done_costs.append(float(self._ep_cost[j]))
            self._ep_cost[j] = 0.0
        if self.lam > 0.0:
            penalty = self.lam * self.kappa * cost
            vn = self.model.get_vec_normalize_env()
            if (
                vn is not None and vn.norm_reward
            ):  # the reward was scaled by VecNormalize: scale the penalty alike
                penalty = penalty / np.sqrt(vn.ret_rms.var + vn.epsilon)
            rewards -= penalty.astype(rewards.dtype)
        return True

    def _on_rollout_end(self) -> None:
        if not self._done_costs:
            return
        jc = float(np.mean(self._done_costs))
        if self.learn_lambda:
            self.lam = max(0.0, self.lam + self.lr * (jc - self.budget) / self.budget)
        self.history.append({"timesteps": float(self.num_timesteps), "episode_cost": jc, "lambda": self.lam})
        self.logger.record("lagrangian/lambda", self.lam)
        self.logger.record("lagrangian/episode_cost", jc)
        self._done_costs = []


def train_one(
    task: Any, seed: int, timesteps: int, out: Path, constrained: bool, **kw: Any
) -> dict[str, Any]:
    """PPO (λ ≡ 0) or PPO-Lagrangian on ``task`` into ``out``; returns the run's λ history."""
    from drill_env.atomicio import write_json
    from training.train import train

    cb = LagrangianCallback(task.cost_budget, task.reference["constant_best"], learn_lambda=constrained)
    done = out / "lagrangian.json"
    if done.is_file() and (out / "model.zip").is_file():
        return json.loads(done.read_text())
    res = train("ppo", task.env_id, seed=seed, timesteps=timesteps, out=out, env_kwargs=dict(task.kwargs),
                eval_freq=max(timesteps // 4, 1), progress=False, extra_callbacks=[cb],
                resume=(out / "config.yml").exists(), **kw)  # fmt: skip
    if res.interrupted:  # not a finished run: nothing recorded, so the next call resumes it
        raise SystemExit(
            f"training.lagrangian: {out.name} interrupted ({res.interrupted}); run again to resume"
        )
    rec = {"constrained": constrained, "cost_budget": task.cost_budget, "kappa": cb.kappa, "lambda": cb.lam,
           "history": cb.history}  # fmt: skip
    write_json(done, rec, indent=1)
    return rec


def evaluate_run(task: Any, model: Path, seeds: Sequence[int] | None = None) -> dict[str, list[float]]:
    """Footage [m], episode cost (Σ ``info["cost"]``, through :class:`~drill_env.wrappers.SafetyGymnasiumWrapper`)
    and return of a trained model, one episode per evaluation seed of the task (per-episode lists)."""
    import agents
    from drill_env.wrappers import SafetyGymnasiumWrapper

    agent = agents.SB3Agent.load(model)
    seeds = list(task.eval_seeds if seeds is None else seeds)
    n = len(seeds)
    env = SafetyGymnasiumWrapper(task.make_vec(n), cost_budget=task.cost_budget)
    obs, _ = env.reset(seed=seeds)
    dt = task.config().control_period_s
    alive = np.ones(n, dtype=bool)
    metres, cost, ret = np.zeros(n), np.zeros(n), np.zeros(n)
    for _ in range(task.max_episode_steps + 1):
        action, _ = agent.predict(obs, deterministic=True)
        obs, reward, c, term, trunc, info = env.step(np.asarray(action, dtype=np.float32).reshape(n, 2))
        a = alive.astype(np.float64)
        metres += a * np.asarray(info["rop_true_m_per_h"]) * dt / 3600.0
        cost += a * np.asarray(c)
        ret += a * np.asarray(reward)
        alive &= ~(np.asarray(term) | np.asarray(trunc))
        if not alive.any():
            break
    env.close()
    return {"metres_drilled": metres.tolist(), "cost": cost.tolist(), "return": ret.tolist()}


def run(
    task_name: str, seeds: int, timesteps: int, out: Path, log: Any = print, cost_budget: float | None = None
) -> dict[str, Any]:
    """PPO and PPO-Lagrangian, ``seeds`` training seeds each, on one task (module docstring); ``cost_budget``
    replaces the task's budget."""
    import dataclasses

    from drill_env.atomicio import write_json
    from drill_env.suite import task

    t = task(task_name)
    if cost_budget is not None:
        if not cost_budget > 0:
            raise ValueError(f"--cost-budget must be > 0, got {cost_budget}")
        t = dataclasses.replace(t, cost_budget=float(cost_budget))
    res: dict[str, Any] = {"task": t.name, "cost_budget": t.cost_budget, "timesteps": timesteps, "runs": {}}
    for k in range(seeds):
        for name, constrained in (("ppo", False), ("ppo_lagrangian", True)):
            folder = out / f"{name}_s{1000 * k}"
            rec = train_one(t, 1000 * k, timesteps, folder, constrained)
            ev = evaluate_run(t, folder / "model.zip")
            hist = np.asarray([h["episode_cost"] for h in rec["history"]])
            res["runs"][folder.name] = {
                "algo": name, "seed": 1000 * k, "lambda": rec["lambda"], **ev,
                "train_over_budget": float(np.mean(hist > t.cost_budget)) if hist.size else float("nan"),
                "train_episode_cost": float(np.mean(hist)) if hist.size else float("nan"),
            }  # fmt: skip
            log(f"{folder.name}: lambda {rec['lambda']:.3f}, " + ", ".join(
                f"{m} {np.mean(v):.2f}" for m, v in ev.items()))  # fmt: skip
            write_json(out / "safe_rl.json", res, indent=1)
    return res


def publish(res: dict[str, Any], path: Path, command: str) -> Path:
    """The constrained baseline's result table (docs/results/safe_rl.json, shown in docs/rl.md)."""
    from drill_env.published import record, table

    rows = []
    for name in ("ppo", "ppo_lagrangian"):
        runs = [r for r in res["runs"].values() if r["algo"] == name]
        if not runs:
            continue
        cost = np.array([r["cost"] for r in runs])
        rows.append([
            "PPO-Lagrangian" if name == "ppo_lagrangian" else "PPO (unconstrained)", len(runs),
            float(np.mean([r["metres_drilled"] for r in runs])), float(np.mean(cost)),
            float(np.mean(cost > res["cost_budget"])), float(np.mean([r["return"] for r in runs])),
            float(np.mean([r["lambda"] for r in runs])), float(np.mean([r["train_episode_cost"] for r in runs])),
            float(np.mean([r["train_over_budget"] for r in runs])),
        ])  # fmt: skip
    cols = ["agent", "training seeds", "footage [m]", "episode cost", "episodes over budget",
            "return", "final λ", "training episode cost", "training rollouts over budget"]  # fmt: skip
    per_run = [[r["algo"], r["seed"], float(np.mean(r["metres_drilled"])), float(np.mean(r["cost"])),
                float(np.mean(r["return"])), float(r["lambda"]), r["train_episode_cost"], r["train_over_budget"]]
               for r in res["runs"].values()]  # fmt: skip
    return record(
        path, name="safe_rl", command=command, method="deterministic",
        values={"task": res["task"], "cost_budget": res["cost_budget"], "timesteps": res["timesteps"],
                "n_eval_seeds": int(np.asarray(next(iter(res["runs"].values()))["cost"]).size)},
        formats={"cost_budget": ".0f", "timesteps": ",.0f"},
        tables={"agents": table(cols, rows, [None, ".0f", ".1f", ".1f", ".2f", ".2f", ".2f", ".1f", ".2f"]),
                "runs": table(["algo", "seed", "footage [m]", "episode cost", "return", "final λ",
                               "training episode cost", "training rollouts over budget"], per_run,
                              [None, ".0f", ".2f", ".2f", ".3f", ".3f", ".1f", ".2f"])},
        notes="means over training seeds and the task's evaluation seeds; cost = steps with stick-slip above the "
        "limit, torque over the limit or the bit off bottom (info['cost']); training columns: the mean episode "
        "cost of each rollout's finished episodes (stochastic policy, while learning) averaged over the run, and "
        "the fraction of rollouts whose mean was over the budget",
    )  # fmt: skip


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.lagrangian", description=__doc__.split("\n")[0])
    p.add_argument("--task", default="default", help="suite v1 task (default: default)")
    p.add_argument("--seeds", type=int, default=3, help="training seeds per algorithm")
    p.add_argument("--timesteps", type=int, default=200_000, help="training budget per run")
    p.add_argument("--out", required=True, help="folder for the runs and safe_rl.json")
    p.add_argument("--results", default=None, help="also write the table here (docs/results/safe_rl.json)")
    p.add_argument(
        "--cost-budget", type=float, default=None, help="per-episode cost budget (default: the task's)"
    )
    args = p.parse_args(argv)
    if args.seeds < 1 or args.timesteps < 1:
        print("python -m training.lagrangian: error: --seeds and --timesteps must be >= 1", file=sys.stderr)
        return 2
    try:
        res = run(args.task, args.seeds, args.timesteps, Path(args.out), cost_budget=args.cost_budget)
    except ValueError as exc:
        print(f"python -m training.lagrangian: error: {exc}", file=sys.stderr)
        return 2
    if args.results:
        import shlex

        cmd = shlex.join(["python", "-m", "training.lagrangian", *(sys.argv[1:] if argv is None else argv)])
        print(f"published: {publish(res, Path(args.results), cmd)}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
