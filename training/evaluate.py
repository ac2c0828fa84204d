"""Evaluation harness: agents over a fixed set of held-out scenario seeds, a table with confidence intervals.

``python -m training.evaluate --agents constant rop_seeker ppo=runs/ppo_default_s0/model.zip --out runs/eval``
(also ``drill-env evaluate …``). An agent is a baseline name (``agents.BASELINES``), a saved SB3 model (``.zip``
or run folder; ``label=path`` names it), an RLlib checkpoint or ``training.rllib`` run folder
(``agents.RLlibAgent``) — anything with SB3's ``predict``. ``--ray [ADDR]`` runs the (agent, observation) cells as
Ray tasks with the same numbers. Each agent drives the native vector env
(``gym.make_vec(..., vectorization_mode="vector_entry_point")``), one episode per seed, seeds
``seed_base … seed_base + n − 1`` (default 100000…: disjoint from training's 0… and EvalCallback's 10000…).

Per episode (the scenario's full duration; after a termination nothing more is drilled):

* ``rop_true_m_per_h`` — metres drilled / scenario duration (the footage rate, mean true ROP counting 0 after
  the bit is pulled or the string stalls; what ``drill-env map`` scores);
* ``rop_est_m_per_h`` — the same with the Kalman estimate the agent saw;
* ``regret_m_per_h`` — estimator-induced regret: true footage rate of the same agent and seed acting on the
  truth (``observation="true"``) minus acting on the estimate (paired per seed). Zero by construction for
  open-loop agents; for a policy trained on estimates, the truth is out of its training distribution (rows 1, 4
  of the observation, the standard deviations, are 0 there);
* ``stick_slip_fraction`` — fraction of the episode's steps with stick-slip severity > 0.5;
* ``torque_violation_steps`` — steps with mean surface torque above the limit; ``torque_trip``, ``worn_out``;
* ``metres_drilled``, ``episode_s``, ``return``;
* ``normalised_score`` — ``(agent − random) / (oracle − random)`` on ``rop_true_m_per_h``, the references being
  the mean footage rates of the ``random`` baseline and the ``oracle`` (:class:`agents.OracleAgent`) over this
  run's seeds (D4RL's normalised return, per scenario): 0 is random, 1 the oracle. Filled only when both are
  among the agents (``--agents … random oracle``), else NaN.

Means over seeds with 95 % Student-t intervals. Writes ``results.csv``, ``results.md``, ``per_episode.csv``,
``summary.json``, ``rop_bars.png`` and ``trajectories.png`` (first seed of every agent).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.cellstore import file_digest
from drill_env.cliargs import positive_int, seed
from training.cli import add_env_kwargs, parse_env_kwargs
from training.episodes import (  # re-exported: the harness's public names live here too
    SSI_THRESHOLD,
    AgentResult,
    bootstrap_interval,
    normalised_score,
    run_episodes,
    t_interval,
)
from training.evaluate_outputs import markdown_table, write_outputs

__all__ = [
    "DEFAULT_SEED_BASE", "FRESH_HELP", "METRICS", "NORMALISE_REFERENCES", "OBSERVATION_MODES",
    "RESERVED_ENV_KWARGS", "SSI_THRESHOLD", "TRUST_NOTE", "AgentResult", "AgentSpec", "add_arguments",
    "bootstrap_interval", "describe_cell", "evaluate", "main", "markdown_table", "normalised_score",
    "parse_agent", "run_episodes", "run_from_args", "sb3_source", "t_interval", "tabulate", "write_outputs",
]  # fmt: skip

METRICS = (
    "rop_true_m_per_h",
    "rop_est_m_per_h",
    "regret_m_per_h",
    "stick_slip_fraction",
    "torque_violation_steps",
    "torque_trip",
    "worn_out",
    "metres_drilled",
    "episode_s",
    "return",
    "normalised_score",
)
NORMALISE_REFERENCES = ("random", "oracle")  # baseline names whose mean true ROP are the 0 and the 1
DEFAULT_SEED_BASE = 100_000


@dataclass
class AgentSpec:
    """How to build an agent afresh (so every run starts from the same internal state)."""

    label: str
    factory: Callable[[Any], Any]  # config -> agent
    uses_observation: bool = True
    name: str = ""  # the baseline's name (``random``, ``oracle``, …) whatever its label; "" for models
    source: str = (
        ""  # what the factory builds from (baseline name, model files' digest): part of a cell's key;
    )
    # "" means unknown, and such an agent's cells are always recomputed


OBSERVATION_MODES = ("estimated", "measured", "true")
RESERVED_ENV_KWARGS = ("num_envs", "vectorization_mode")  # set by the harness itself


def parse_agent(spec: str, vecnormalize: bool = True) -> AgentSpec:
    """``name`` (baseline), ``path`` (SB3 zip or run folder) or ``label=path`` / ``label=name``.

    A model is loaded with :meth:`agents.SB3Agent.load`, which unpickles the ``vecnormalize.pkl`` found beside it
    (and SB3 itself unpickles parts of the zip): load only files you trust. ``vecnormalize=False`` ignores the
    statistics file (raw observations go to the policy).
    """
    import agents

    label, _, target = spec.partition("=") if "=" in spec else ("", "", spec)
    if (
        agents.is_controller_name(target) and not Path(target).exists()
    ):  # a baseline, module:Class, entry point
        probe = agents.make_baseline(target)

        def baseline_factory(cfg: Any, t: str = target) -> Any:
            return agents.make_baseline(t, cfg)

        return AgentSpec(
            label or agents.controller_label(target), baseline_factory, getattr(probe, "uses_observation", True),
            target, f"baseline {target}",
        )  # fmt: skip
    p = Path(target)
    from agents.rllib_agent import is_rllib_checkpoint

    if p.is_dir() and is_rllib_checkpoint(p):  # an RLlib checkpoint or training.rllib run folder

        def rllib_factory(cfg: Any, p: Path = p, lab: str = label or p.name) -> Any:
            return agents.RLlibAgent.load(p, label=lab)

        from agents.rllib_agent import checkpoint_dir

        source = f"rllib {p.resolve()} {file_digest(checkpoint_dir(p))}"
        return AgentSpec(label or p.name, rllib_factory, True, "", source)
    if p.exists():
        if not label:
            label = p.parent.name if p.is_file() else p.name

        def sb3_factory(cfg: Any, p: Path = p, lab: str = label) -> Any:
            return agents.SB3Agent.load(p, label=lab, vecnormalize=None if vecnormalize else False)

        return AgentSpec(label, sb3_factory, True, "", sb3_source(p, vecnormalize))
    raise ValueError(
        f"agent {spec!r}: neither a baseline ({sorted(agents.BASELINES)}), the oracle "
        f"({sorted(agents.REFERENCES)}), module:Class, an entry point of drill_env.controllers nor an existing "
        "model path"
    )


def sb3_source(path: str | Path, vecnormalize: bool = True) -> str:
    """An SB3 model's part of a cell key: its path and a digest of the files its agent loads (the zip, the
    statistics beside it, the run's config.yml that names the algorithm)."""
    from agents.sb3_agent import stats_path_for

    p = Path(path)
    model = p / "model.zip" if p.is_dir() else p
    files = [model, model.parent / "config.yml", model.parent.parent / "config.yml"]
    if vecnormalize:
        files.append(stats_path_for(model))
    return f"sb3 {model.resolve()} vecnormalize={vecnormalize} {file_digest(*files)}"


def evaluate(
    agent_specs: Sequence[str | AgentSpec],
    env_id: str = "drill_env/RopControl-v0",
    *,
    n_seeds: int = 16,
    seed_base: int = DEFAULT_SEED_BASE,
    out: str | Path | None = None,
    regret: bool = True,
    env_kwargs: dict[str, Any] | None = None,
    figures: bool = True,
    progress: bool = True,
    vecnormalize: bool = True,
    ray: str | None = None,
    reuse_cells: bool = True,
) -> list[dict[str, Any]]:
    """Evaluate every agent; returns one row per agent (``<metric>`` mean and ``<metric>_ci95`` half-width) and
    writes the files listed in the module docstring into ``out`` (when given).

    With ``out``, every finished (agent, observation mode) cell is stored in ``out/cells`` at once, keyed by all
    it depends on (the agent's source, i.e. its baseline name or a digest of its model files, the env config,
    env id, options, seeds, observation mode); run again after a kill, only the missing cells are computed and
    the tables equal an uninterrupted run's (``seconds`` of a reused cell is the one it took when it ran).
    ``reuse_cells=False`` recomputes every cell.

    ``env_kwargs`` may hold ``observation`` (``estimated`` — the default —, ``measured`` or ``true``): what the
    agents see; the regret runs always see ``true``. ``num_envs`` / ``vectorization_mode`` are the harness's own
    and refused; other unknown options are refused by the env (ValueError naming them).

    ``ray`` (``"local"`` or a cluster address) runs every (agent, observation mode) as a Ray task
    (:func:`drill_env.parallel.run_cells`); the tables equal the serial run's (only ``seconds`` differs). Model
    paths must exist on the worker nodes too.
    """
    from drill_env.envs.spaces import env_config

    kw = dict(env_kwargs or {})
    observation = str(kw.pop("observation", "estimated"))
    if observation not in OBSERVATION_MODES:
        raise ValueError(f"env option observation must be one of {OBSERVATION_MODES}, got {observation!r}")
    reserved = sorted(set(kw) & set(RESERVED_ENV_KWARGS))
    if reserved:
        raise ValueError(f"env option(s) {reserved} are set by the evaluation harness (one env per seed)")
    specs = [s if isinstance(s, AgentSpec) else parse_agent(s, vecnormalize) for s in agent_specs]
    if out is not None:
        from drill_env.cli import make_output_dir

        make_output_dir(out)
    if not specs:
        raise ValueError("no agents to evaluate")
    if n_seeds < 1:
        raise ValueError(f"n_seeds must be >= 1, got {n_seeds}")
    seeds = list(range(seed_base, seed_base + n_seeds))
    cfg = env_config(env_id, {**kw, "observation": observation})
    cfg_true = cfg.with_(observation="true")
    # one cell per (agent, observation mode): serial, or Ray tasks with ``ray`` (the same numbers either way)
    cells = [(spec, cfg, env_id, seeds, observation, kw, True) for spec in specs]
    if regret:
        cells += [(spec, cfg_true, env_id, seeds, "true", kw, False) for spec in specs]
    done = _run_cells(cells, out, ray, progress, reuse_cells)
    rows, results = tabulate(specs, done, regret, n_seeds)
    if out is not None:
        write_outputs(
            Path(out), rows, results, env_id=env_id, seeds=seeds, env_kwargs=env_kwargs, figures=figures
        )
    return rows


def _run_cells(
    cells: list[tuple], out: str | Path | None, ray: str | None, progress: bool, reuse: bool
) -> list[tuple[AgentResult, float]]:
    """The cells of :func:`evaluate` with a progress bar, stored in ``out/cells`` (taken from there when done)."""
    from drill_env.parallel import run_cells

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(cells), desc="evaluate", unit="run")
    store = None
    if out is not None:
        from drill_env.cellstore import CellStore

        store = CellStore(Path(out) / "cells", salt="evaluate", reuse=reuse)
    try:
        done = run_cells(_episode_cell, cells, ray_address=ray, on_result=lambda i, r: bar and bar.update(1),
                         store=store, describe=describe_cell)  # fmt: skip
    finally:
        if bar is not None:
            bar.close()
    if store is not None and store.reused:
        print(f"evaluate: {store.summary(len(cells))}", file=sys.stderr)
    return done


def tabulate(
    specs: Sequence[AgentSpec], done: Sequence[tuple[AgentResult, float]], regret: bool, n_seeds: int
) -> tuple[list[dict[str, Any]], list[AgentResult]]:
    """One row per agent from the cells of :func:`evaluate` (``done``: the agents' cells, then with ``regret``
    their truth-fed cells): the paired regret, the normalised score against this run's references, the
    :data:`METRICS` with t-intervals, the seconds of both cells."""
    rows: list[dict[str, Any]] = []
    results: list[AgentResult] = []
    ref = {spec.name: done[k][0].per_episode["rop_true_m_per_h"].mean() for k, spec in enumerate(specs)}
    lo, hi = (ref.get(r, math.nan) for r in NORMALISE_REFERENCES)
    for k, spec in enumerate(specs):
        res, seconds = done[k]
        res.label = spec.label
        if regret:
            res_t, seconds_t = done[len(specs) + k]
            seconds += seconds_t
            res.per_episode["regret_m_per_h"] = (
                res_t.per_episode["rop_true_m_per_h"] - res.per_episode["rop_true_m_per_h"]
            )
            res.per_episode["rop_true_on_truth_m_per_h"] = res_t.per_episode["rop_true_m_per_h"]
        else:
            res.per_episode["regret_m_per_h"] = np.full(n_seeds, np.nan)
        res.per_episode["normalised_score"] = normalised_score(res.per_episode["rop_true_m_per_h"], lo, hi)
        row: dict[str, Any] = {
            "agent": spec.label,
            "n_seeds": n_seeds,
            "uses_observation": spec.uses_observation,
        }
        for m in METRICS:
            row[m], row[f"{m}_ci95"] = t_interval(res.per_episode[m])
        row["seconds"] = round(seconds, 2)
        rows.append(row)
        results.append(res)
    return rows, results


def describe_cell(cell: tuple) -> tuple:
    """What a cell's result depends on (the key of its stored result): the agent by its source (an agent with
    no source, e.g. a user's own factory, is described by the factory: never reused), the env config, env id,
    seeds, observation mode, env options and whether the trajectory is recorded."""
    spec, cfg, env_id, seeds, observation, kw, record = cell
    agent = (spec.label, spec.name, spec.source, spec.uses_observation) if spec.source else spec.factory
    return agent, cfg, env_id, [int(s) for s in seeds], observation, kw, record


def _episode_cell(cell: tuple) -> tuple[AgentResult, float]:
    """One (agent, observation mode) run over all seeds, with its wall time (a cell of :func:`evaluate`)."""
    spec, cfg, env_id, seeds, observation, kw, record = cell
    t0 = time.perf_counter()
    res = run_episodes(spec.factory(cfg), env_id, seeds, observation, kw, record=record)
    return res, time.perf_counter() - t0


# ---------------------------------------------------------------------- command line
FRESH_HELP = (
    "recompute every cell (default: reuse the cells an earlier run with the same settings stored in OUT/cells, "
    "e.g. one that was interrupted)"
)


def add_arguments(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.add_argument(
        "--agents", nargs="+", default=None, metavar="AGENT",
        help="baseline names, module:Class, entry points of drill_env.controllers, SB3 model paths or label=path (comma-separated also accepted; default: all "
        "baselines). Model files are pickles: load only files you trust",
    )  # fmt: skip
    p.add_argument("--env", default="drill_env/RopControl-v0", help="registered env id")
    p.add_argument("--seeds", type=positive_int, default=16, help="number of held-out seeds (default 16)")
    p.add_argument("--seed-base", type=seed, default=DEFAULT_SEED_BASE, help="first held-out seed")
    p.add_argument("--out", default="runs/eval", help="output folder (default runs/eval)")
    p.add_argument("--no-regret", action="store_true", help="skip the observation='true' runs")
    add_env_kwargs(
        p,
        ", e.g. observation=measured (what the agents see: estimated | measured | true); unknown options are "
        "refused",
    )
    p.add_argument(
        "--no-vecnormalize",
        action="store_true",
        help="load models without the vecnormalize.pkl beside them (the policy gets raw observations)",
    )
    p.add_argument("--no-figures", action="store_true", help="tables only")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--fresh", action="store_true", help=FRESH_HELP)
    p.add_argument("--results", default=None, metavar="FILE.json",
                   help="also write the table as a published result (docs/results/evaluate_baselines.json)")  # fmt: skip
    p.add_argument(
        "--ray", nargs="?", const="local", default=None, metavar="ADDR",
        help="run the (agent, observation) cells as Ray tasks: a local Ray, or the cluster at ADDR (auto, "
        "host:6379); same numbers as the serial run",
    )  # fmt: skip
    return p


def _argv() -> list[str]:
    """This command's arguments (without ``evaluate`` when it came through ``drill-env evaluate``)."""
    a = sys.argv[1:]
    return a[1:] if a[:1] == ["evaluate"] else a


def run_from_args(args: argparse.Namespace) -> int:
    import agents

    specs = [s for item in (args.agents or list(agents.BASELINES)) for s in item.split(",") if s]
    rows = evaluate(
        specs, args.env, n_seeds=args.seeds, seed_base=args.seed_base, out=args.out, regret=not args.no_regret,
        env_kwargs=parse_env_kwargs(args), figures=not args.no_figures,
        progress=not args.no_progress, vecnormalize=not args.no_vecnormalize, ray=args.ray,
        reuse_cells=not getattr(args, "fresh", False),
    )  # fmt: skip
    print(markdown_table(rows), end="")
    print(f"written to {args.out}")
    if args.results:
        from training.evaluate_publish import publish

        seeds = list(range(args.seed_base, args.seed_base + args.seeds))
        print(f"results written to {publish(args.results, rows, _argv(), env_id=args.env, seeds=seeds)}")
    return 0


TRUST_NOTE = (
    "Model files are pickles (SB3's zip and the vecnormalize.pkl beside it): loading one can run code, so load "
    "only files you trust."
)


def main(argv: Sequence[str] | None = None) -> int:
    from training.cli import run_main

    return run_main(
        "python -m training.evaluate", __doc__, add_arguments, run_from_args, argv, epilog=TRUST_NOTE
    )


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
