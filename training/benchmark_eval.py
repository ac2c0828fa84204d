"""Phase 2 of :mod:`training.benchmark`: every agent (random, the classical baselines, the oracle, every trained
model) on each evaluation scenario's held-out seeds, one stored cell per (agent, scenario), then the merged
tables with the normalised scores. Every name here is also importable from :mod:`training.benchmark`."""

from __future__ import annotations

import csv
import json
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.atomicio import atomic_open, write_json, write_text
from training.benchmark_runs import CLASSICAL, RunSpec, env_id_of, model_path, read_per_episode, run_label


def agent_specs(runs: Sequence[RunSpec], out: Path, checkpoint: str = "final") -> list[Any]:
    """The agents of one evaluation: random, the classical baselines, the oracle (plans cached in
    ``out/oracle_cache``) and every trained model that exists."""
    from agents.oracle import OracleAgent
    from training.evaluate import AgentSpec, parse_agent

    cache = out / "oracle_cache"

    def oracle_factory(cfg: Any) -> Any:
        return OracleAgent(cfg, cache_dir=cache)

    specs: list[Any] = [parse_agent(n) for n in ("random", *CLASSICAL)]
    specs.append(AgentSpec("oracle", oracle_factory, False, "oracle", "reference oracle"))
    for r in runs:
        p = model_path(r, out, checkpoint)
        if not p.is_file():
            continue
        if r.algo == "recurrent_ppo" or r.frame_stack > 1:
            from training.benchmark_models import variant_spec

            specs.append(variant_spec(run_label(r), p, r.algo, r.frame_stack))
        else:
            specs.append(parse_agent(f"{run_label(r)}={p}"))
    return specs


def eval_seeds(n_seeds: int) -> list[int]:
    from training.evaluate import DEFAULT_SEED_BASE

    return list(range(DEFAULT_SEED_BASE, DEFAULT_SEED_BASE + n_seeds))


def eval_one(spec: Any, scenario: str, out: Path, n_seeds: int, log: Any = print) -> Path:
    """One agent on one evaluation scenario's held-out seeds into ``out/eval/<scenario>/agents/<label>/`` (the
    harness's files; kept when it exists for the same seeds). For the oracle its plans are made first, seed by
    seed, into ``out/oracle_cache`` (the slow part on random formations). CPU seconds in ``cpu.json``."""
    from agents.oracle import precompute_plans
    from training.evaluate import evaluate

    dest = out / "eval" / scenario / "agents" / spec.label
    seeds = eval_seeds(n_seeds)
    env_id = env_id_of(scenario)
    key = eval_key(spec, env_id, seeds)
    if key is not None and eval_done(dest, key):
        return dest
    c0 = time.process_time()
    planned = precompute_plans(env_id, seeds, out / "oracle_cache") if spec.name == "oracle" else 0
    c1 = time.process_time()
    evaluate([spec], env_id, n_seeds=n_seeds, out=dest, regret=False, figures=False, progress=False)
    c2 = time.process_time()
    write_json(dest / "cpu.json", {"seeds": seeds, "key": key, "oracle_plan_cpu_s": c1 - c0, "eval_cpu_s": c2 - c1,
                                   "oracle_plans_made": planned})  # fmt: skip  # last: it marks the cell done
    log(f"  eval {scenario} {spec.label}: {c2 - c0:.0f} CPU s")
    return dest


def eval_key(spec: Any, env_id: str, seeds: Sequence[int]) -> str | None:
    """The key of one (agent, evaluation scenario) cell: everything its result depends on (the agent's source:
    baseline name or a digest of its model files; the env id and its registered config; the held-out seeds);
    None for an agent without a source (always recomputed)."""
    from drill_env.cellstore import cell_key
    from training.vec_env import env_config

    if not spec.source:
        return None
    return cell_key(
        _key_namespace, (spec.label, spec.name, spec.source, env_id, env_config(env_id), list(seeds))
    )


def _key_namespace() -> None:
    """The function name in the cell keys of :func:`eval_one`: ``training.benchmark.eval_one``, where it was
    defined before ``training/benchmark.py`` was split, so the evaluations a benchmark folder holds stay valid."""


_key_namespace.__module__, _key_namespace.__qualname__ = "training.benchmark", "eval_one"


def eval_done(dest: Path, key: str) -> bool:
    """Whether ``dest`` holds a finished evaluation of the cell ``key`` (``cpu.json`` is written last)."""
    try:
        meta = json.loads((dest / "cpu.json").read_text())
    except (OSError, ValueError):
        return False
    return (
        meta.get("key") == key and (dest / "per_episode.csv").is_file() and (dest / "summary.json").is_file()
    )


def evaluate_scenario(
    runs: Sequence[RunSpec], scenario: str, out: Path, *, n_seeds: int = 16, checkpoint: str = "final",
    log: Any = print,
) -> Path:  # fmt: skip
    """Phase 2 for one evaluation scenario (module docstring): every agent with :func:`eval_one` (kept when
    done), then the merged ``out/eval/<scenario>/per_episode.csv``, ``results.csv`` / ``results.md`` (the
    harness's table) with the normalised scores against this scenario's random and oracle means."""
    from training.evaluate import METRICS, NORMALISE_REFERENCES, markdown_table, normalised_score, t_interval

    specs = agent_specs(runs, out, checkpoint)
    log(f"eval {scenario}: {len(specs)} agents on {n_seeds} held-out seeds")
    dirs = [eval_one(sp, scenario, out, n_seeds, log) for sp in specs]
    per = {sp.label: read_per_episode(d / "per_episode.csv")[sp.label] for sp, d in zip(specs, dirs)}
    name_of = {sp.name: sp.label for sp in specs if sp.name}
    lo, hi = (float(np.mean(per[name_of[r]]["rop_true_m_per_h"])) for r in NORMALISE_REFERENCES)
    rows = []
    for sp, d in zip(specs, dirs):
        pe = per[sp.label]
        pe["normalised_score"] = normalised_score(pe["rop_true_m_per_h"], lo, hi)
        row = json.loads((d / "summary.json").read_text())["rows"][0]
        row["agent"] = sp.label
        for m in METRICS:
            if m in pe:
                row[m], row[f"{m}_ci95"] = t_interval(pe[m])
        rows.append(row)
    dest = out / "eval" / scenario
    cols = list(next(iter(per.values())))
    with atomic_open(dest / "per_episode.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["agent", *cols])
        for lab, pe in per.items():
            for i in range(len(pe["seed"])):
                w.writerow([lab, *(f"{int(pe[k][i])}" if k == "seed" else f"{pe[k][i]:.9g}" for k in cols)])
    with atomic_open(dest / "results.csv", "w", newline="") as fh:
        w2 = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w2.writeheader()
        for r in rows:
            w2.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    write_text(dest / "results.md", markdown_table(rows))
    cpu = [json.loads((d / "cpu.json").read_text()) for d in dirs]
    write_json(dest / "benchmark_eval.json", {
        "labels": [sp.label for sp in specs], "seeds": eval_seeds(n_seeds), "env_id": env_id_of(scenario),
        "checkpoint": checkpoint, "oracle_plan_cpu_s": sum(c["oracle_plan_cpu_s"] for c in cpu),
        "eval_cpu_s": sum(c["eval_cpu_s"] for c in cpu),
    }, indent=1)  # fmt: skip
    return dest
