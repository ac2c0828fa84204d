"""CPU cost of the suite benchmark's training runs and the projected CPU-hours of the full run.

``python benchmarks/bench_suite_budget.py [--results docs/results/suite_budget.json]``

For PPO and SAC on a lumped task (``default``) and on ``deviated`` (the distributed string), in this process:
train ``n1`` and ``n2`` steps (:func:`training.train.train`, no evaluation), the CPU time per env step being the
difference over ``n2 − n1`` (so imports, numba loading and SB3's setup cancel); then the cost of one validation
evaluation (EvalCallback's 8 episodes, the suite's validation seeds) from the harness's episodes of a trained
model. Projection: a run = budget × CPU per step + the ``--eval-points`` validation evaluations + one evaluation
on the evaluation seeds; the full run = ``--seeds`` × (every lumped task + deviated) × (PPO + SAC). CPU time is
``time.process_time`` (the norm on this shared machine); the figures are this machine's, under its load.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from tempfile import TemporaryDirectory

STEPS = {"ppo": (16_384, 49_152), "sac": (3_000, 7_000)}
STEPS_DEVIATED = {"ppo": (4_096, 12_288), "sac": (1_500, 3_500)}  # deviated: PPO rollouts of 256 x 16 envs
HP = {"sac": {"learning_starts": 1_000}, "ppo": {}}


def cpu_per_step(algo: str, name: str, steps: tuple[int, int], folder: Path) -> tuple[float, Path]:
    from drill_env.suite import task
    from training.train import train

    t = task(name)
    cpu = []
    for n in (steps[0], *steps):  # the first run warms up (imports, numba's cache, SB3's setup), not counted
        c0 = time.process_time()
        out = folder / f"{algo}_{name}_{n}_{len(cpu)}"
        train(algo, t.env_id, seed=0, timesteps=n, out=out, env_kwargs=dict(t.kwargs),
              eval_freq=10**9, checkpoint_freq=10**9, progress=False, overrides=dict(HP[algo]))  # fmt: skip
        cpu.append(time.process_time() - c0)
    return (cpu[2] - cpu[1]) / (steps[1] - steps[0]), out / "model.zip"


def eval_cpu(model: Path, name: str, n: int = 8) -> float:
    from agents import SB3Agent
    from drill_env.suite import task
    from training.evaluate import run_episodes

    t = task(name)
    agent = SB3Agent.load(model)
    c0 = time.process_time()
    run_episodes(agent, t.env_id, list(t.validation_seeds[:n]), env_kwargs=dict(t.kwargs), record=False)
    return time.process_time() - c0


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--results", default=None, help="write docs/results/suite_budget.json")
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--eval-points", type=int, default=6)
    args = p.parse_args()
    import os

    from drill_env.suite import tasks
    from training.suite_benchmark import DEFAULT_TIMESTEPS

    load_start = os.getloadavg()[
        0
    ]  # the machine's load, stated with the figures (CPU time still moves with it)
    lumped = [t.name for t in tasks("v1") if t.name != "deviated"]
    per_step: dict[tuple[str, str], float] = {}
    ev: dict[tuple[str, str], float] = {}
    with TemporaryDirectory() as d:
        for algo in ("ppo", "sac"):
            for name, steps in (("default", STEPS[algo]), ("deviated", STEPS_DEVIATED[algo])):
                per_step[algo, name], model = cpu_per_step(algo, name, steps, Path(d))
                ev[algo, name] = eval_cpu(model, name)
                print(f"{algo} {name}: {1e3 * per_step[algo, name]:.3f} ms CPU per env step, one 8-episode "
                      f"evaluation {ev[algo, name]:.1f} CPU s", flush=True)  # fmt: skip
    run_s = {k: DEFAULT_TIMESTEPS[k[0]] * v + (args.eval_points + 1) * ev[k] for k, v in per_step.items()}
    total_s = args.seeds * sum(
        run_s[a, "default"] * len(lumped) + run_s[a, "deviated"] for a in ("ppo", "sac")
    )
    for k, v in run_s.items():
        print(f"one {k[0]} run on {k[1]} ({DEFAULT_TIMESTEPS[k[0]]:,} steps): {v / 60:.1f} CPU min")
    print(
        f"full run ({args.seeds} seeds x {len(lumped) + 1} tasks x 2 algorithms): {total_s / 3600:.1f} CPU-hours"
    )
    if args.results:
        from drill_env.published import record, table

        rows = [[a, n, DEFAULT_TIMESTEPS[a], 1e3 * per_step[a, n], ev[a, n], run_s[a, n] / 60]
                for a in ("ppo", "sac") for n in ("default", "deviated")]  # fmt: skip
        record(
            args.results, name="suite_budget", method="cpu",
            command="python benchmarks/bench_suite_budget.py --results " + args.results,
            values={"total_cpu_h": total_s / 3600, "seeds": args.seeds, "n_tasks": len(lumped) + 1},
            formats={"total_cpu_h": ".1f"},
            tables={"runs": table(["algo", "task", "steps per run", "CPU per env step [ms]",
                                   "8-episode evaluation [CPU s]", "one run [CPU min]"], rows,
                                  [None, None, ",.0f", ".3f", ".1f", ".1f"])},
            notes="lumped tasks cost as default (the same lumped model); CPU time on this machine, 1-minute load "
            f"average {load_start:.1f} at the start of the measurement",
        )  # fmt: skip
        print(f"published: {args.results}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
