"""The reference scores of a task suite (``drill_env/suite/<version>.json``).

``python -m training.suite_references --suite v1`` (``--tasks default random`` for some; ``--cache DIR`` keeps
the oracle's plans). Per task (:mod:`drill_env.suite`):

1. ``constant_best``: every constant setpoint of the 11 × 9 grid over the rig's WOB and RPM ranges (``drill-env
   map``'s) for one whole episode on each *validation* seed (one batched simulation); the setpoint with the best
   mean return;
2. ``random`` (``agents.RandomAgent(seed=0)``), ``constant_best`` at that setpoint and the ``oracle``
   (``agents.OracleAgent(**ORACLE)``, its plans made seed by seed) on every *evaluation* seed through
   the evaluation harness (:func:`training.evaluate.run_episodes`, the native vector env): their per-seed returns
   and mean.

Every number is deterministic (seeded); the file records them per seed so a test can recompute any subset.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

GRID = (11, 9)  # WOB × RPM points over the rig's ranges (drill-env map's grid)
# the suite's oracle: the whole grid's best constant for the very episode first (so it is never below constant_best
# on an episode it replays), then two rounds of per-layer local search, on the task's return
ORACLE: dict[str, Any] = {"objective": "return", "coarse_stride": 1, "passes": 2, "replay": True}


def constant_grid_returns(task: Any, seeds: Sequence[int], grid: tuple[int, int] = GRID) -> dict[str, Any]:
    """Mean return of every constant setpoint of the grid over ``seeds`` (one batched simulation of the task's
    config; env ``(point, seed)`` seeded as the harness seeds an episode): ``{"wob_n", "rpm", "mean"}`` arrays."""
    from drill_env.envs.batch import BatchDrillingSim
    from drill_env.envs.config import get_scenario
    from drill_env.envs.spaces import applied_setpoints

    cfg = task.config()
    (wob_lo, wob_hi), (rpm_lo, rpm_hi) = cfg.rig.wob_range_n, cfg.rig.rpm_range
    wob = np.linspace(wob_lo, wob_hi, grid[0])
    rpm = np.linspace(rpm_lo, rpm_hi, grid[1])
    pts = [(w, r) for w in wob for r in rpm]
    n = len(pts) * len(seeds)
    sim = BatchDrillingSim(cfg, n)
    sim.reset(np.arange(n), [np.random.default_rng(int(s)) for _ in pts for s in seeds], cfg.scenario)
    w_set, r_set = applied_setpoints(
        np.repeat([p[0] for p in pts], len(seeds)), np.repeat([p[1] for p in pts], len(seeds)), cfg
    )  # as the env applies them
    ret, alive = np.zeros(n), np.ones(n, dtype=bool)
    steps = int(round(get_scenario(cfg.scenario).duration_s / cfg.control_period_s))
    for _ in range(steps):
        res = sim.step(w_set, r_set)
        ret += np.where(alive, res.reward, 0.0)
        alive &= ~(res.terminated | res.truncated)
        if not alive.any():
            break
    mean = ret.reshape(len(pts), len(seeds)).mean(axis=1)
    return {"wob_n": np.array([p[0] for p in pts]), "rpm": np.array([p[1] for p in pts]), "mean": mean}


def best_constant(task: Any, seeds: Sequence[int] | None = None) -> tuple[float, float, float]:
    """(WOB [kN], RPM, mean validation return) of the grid's best constant setpoint on ``seeds`` (default: the
    task's validation seeds)."""
    g = constant_grid_returns(task, task.validation_seeds if seeds is None else seeds)
    j = int(np.argmax(g["mean"]))
    return float(g["wob_n"][j]) / 1e3, float(g["rpm"][j]), float(g["mean"][j])


def reference_agents(task: Any, setpoint: tuple[float, float], cache_dir: Path | None) -> dict[str, Any]:
    """The three reference agents of a task, built for its config."""
    from agents import ConstantSetpointAgent, OracleAgent, RandomAgent

    cfg = task.config()
    return {
        "random": RandomAgent(seed=0, config=cfg),
        "constant_best": ConstantSetpointAgent(setpoint[0], setpoint[1], config=cfg),
        "oracle": OracleAgent(cfg, cache_dir=cache_dir, **ORACLE),
    }


def episode_scores(agent: Any, task: Any, seeds: Sequence[int]) -> dict[str, np.ndarray]:
    """The harness's per-episode metrics of ``agent`` on ``seeds`` of ``task`` (``return`` is the score)."""
    from training.evaluate import run_episodes

    return run_episodes(
        agent, task.env_id, list(seeds), env_kwargs=dict(task.kwargs), record=False
    ).per_episode


def oracle_scores(task: Any, seeds: Sequence[int], cache_dir: Path | None) -> np.ndarray:
    """The oracle's returns on ``seeds``, its plans made one seed at a time (cached in ``cache_dir``)."""
    from agents import OracleAgent

    out = []
    for s in seeds:
        agent = OracleAgent(task.config(), cache_dir=cache_dir, **ORACLE)
        out.append(float(episode_scores(agent, task, [s])["return"][0]))
    return np.asarray(out)


def task_references(task: Any, cache_dir: Path | None = None, log: Any = print) -> dict[str, Any]:
    """The reference entry of one task (module docstring), with CPU seconds."""
    c0 = time.process_time()
    wob_kn, rpm, val = best_constant(task)
    log(f"{task.name}: constant_best {wob_kn:g} kN / {rpm:g} rpm (validation return {val:.4f})")
    agents = reference_agents(task, (wob_kn, rpm), cache_dir)
    per_seed: dict[str, list[float]] = {}
    for name in ("random", "constant_best"):
        per = episode_scores(agents[name], task, task.eval_seeds)
        per_seed[name] = [float(x) for x in per["return"]]
    per_seed["oracle"] = [float(x) for x in oracle_scores(task, task.eval_seeds, cache_dir)]
    ref = {k: float(np.mean(v)) for k, v in per_seed.items()}
    log(f"{task.name}: " + ", ".join(f"{k} {v:.4f}" for k, v in ref.items()))
    return {
        "reference": ref,
        "constant_best_setpoint": {"wob_kn": wob_kn, "rpm": rpm, "validation_return": val},
        "per_seed": per_seed,
        "cpu_s": time.process_time() - c0,
    }


def write_references(version: str, names: Sequence[str] | None, path: Path, cache_dir: Path | None) -> dict:
    """Compute the references of ``names`` (default all) and merge them into ``path`` (atomically)."""
    import json

    from drill_env.atomicio import write_json
    from drill_env.suite import tasks

    data: dict[str, Any] = (
        json.loads(path.read_text()) if path.is_file() else {"version": version, "tasks": {}}
    )
    data.update({"version": version, "score": "return (reward_mode cost_per_metre: -cost per metre / 100 USD/m)",
                 "command": "python -m training.suite_references --suite " + version})  # fmt: skip
    for t in tasks(version):
        if names and t.name not in names:
            continue
        data["tasks"][t.name] = task_references(t, cache_dir)
        write_json(path, data, indent=1)  # keep what is done
    return data


def publish(version: str, path: Path) -> Path:
    """The suite's reference table (``docs/results/suite_<version>.json``, shown in docs/rl.md) from the package's
    stored references (what ``drill_env.suite.tasks`` returns)."""
    from drill_env.published import record, table
    from drill_env.suite import tasks

    rows = []
    for t in tasks(version):
        r, sp = t.reference, t.constant_best_setpoint
        rows.append([t.name, t.env_id.split("/")[-1], t.kwargs.get("scenario", "—"),
                     None if sp is None else f"{sp[0]:g} kN / {sp[1]:g} rpm",
                     r.get("random"), r.get("constant_best"), r.get("oracle"),
                     None if not r else t.normalised(r["constant_best"])])  # fmt: skip
    cols = ["task", "env id", "scenario", "constant_best setpoint", "random", "constant_best", "oracle",
            "constant_best normalised"]  # fmt: skip
    return record(
        path, name=f"suite_{version}", method="deterministic",
        command=f"python -m training.suite_references --suite {version} --results {path}",
        values={"n_eval_seeds": len(tasks(version)[0].eval_seeds),
                "n_validation_seeds": len(tasks(version)[0].validation_seeds)},
        tables={"references": table(cols, rows, [None, None, None, None, ".2f", ".2f", ".2f", ".2f"])},
        notes="score = episode return of reward_mode='cost_per_metre' (-cost per metre / 100 USD/m), mean over "
        "the evaluation seeds; stored in drill_env/suite/" + version + ".json",
    )  # fmt: skip


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m training.suite_references", description=__doc__.split("\n")[0]
    )
    p.add_argument("--suite", default="v1", help="suite version (default v1)")
    p.add_argument("--tasks", nargs="*", default=None, help="only these tasks (default all)")
    p.add_argument(
        "--out", default=None, help="reference file (default: the package's drill_env/suite/<v>.json)"
    )
    p.add_argument("--cache", default=None, help="folder for the oracle's plans")
    p.add_argument(
        "--results", default=None, help="also write the reference table here (docs/results/suite_v1.json)"
    )
    p.add_argument(
        "--publish-only", action="store_true", help="only write --results from the stored references"
    )
    args = p.parse_args(argv)
    from drill_env import suite

    if args.suite not in suite.VERSIONS:
        print(
            f"python -m training.suite_references: error: --suite must be one of {suite.VERSIONS}",
            file=sys.stderr,
        )
        return 2
    out = Path(args.out) if args.out else Path(suite.__file__).parent / f"{args.suite}.json"
    if not args.publish_only:
        write_references(args.suite, args.tasks, out, Path(args.cache) if args.cache else None)
        print(f"references: {out}")
        suite.tasks.cache_clear()
    if args.results:
        if args.out:
            print("--results publishes the package's references, not --out's", file=sys.stderr)
        print(f"published: {publish(args.suite, Path(args.results))}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
