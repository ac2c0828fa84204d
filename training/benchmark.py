"""Benchmark learned agents the way the field reports: several training seeds, held-out formations, rliable.

``python -m training.benchmark --algos ppo sac --seeds 5 --scenarios default random --timesteps 600000 --out DIR``

Three phases (``--phase``, default all of them; a finished phase's files are reused, so re-running the command
only does what is missing):

1. **train** — every (algorithm, training scenario, seed) with :func:`training.train.train` into
   ``DIR/runs/<algo>_<scenario>_s<seed>/`` (SB3 / torch seed ``1000·k`` for the k-th seed, so the training envs
   ``seed + i`` of different seeds never overlap; EvalCallback's validation seeds 10000… give the learning
   curves). A run with a ``model.zip`` and a finished ``summary.json`` is skipped; an unfinished one resumes.
   ``--jobs N`` trains N runs at once (one numba thread each). ``recurrent_ppo`` (sb3-contrib's RecurrentPPO:
   the observation is the estimator's state, not the formation) and ``--frame-stack K`` go through
   :mod:`training.benchmark_models`.
2. **eval** — for every evaluation scenario one :func:`training.evaluate.evaluate` of all classical baselines,
   the oracle and every trained model on the same held-out seeds ``100000…`` (disjoint from training and
   validation), into ``DIR/eval/<scenario>/`` (``per_episode.csv`` and the harness's tables, with the
   ``normalised_score`` column).
3. **report** — ``DIR/report.md``, ``DIR/scores.json`` and the figures, from the per-episode files:

   * the score of an episode is its normalised footage rate ``(agent − random) / (oracle − random)``, the
     references being the mean true ROP of ``random`` and ``oracle`` on that scenario's held-out seeds (D4RL's
     normalised return): 0 is random, 1 is the oracle;
   * a learned agent (``<algo>@<train scenario>``) has a score matrix (training seeds × tasks), a task being
     one held-out seed of one evaluation scenario, an entry the score of that seed's episode; a baseline has one
     row (it is not trained);
   * IQM (interquartile mean, the 25 % trimmed mean over runs × tasks) and its 95 % stratified-bootstrap
     interval (rliable, Agarwal et al. 2021, resampling runs within tasks and tasks: ``task_bootstrap``, so a
     baseline's interval reflects the finite set of held-out formations), per evaluation scenario and overall;
   * the probability of improvement ``P(X > Y)`` (Mann–Whitney, averaged over tasks) of every learned agent
     over the best classical baseline of each scenario (highest mean score), with its bootstrap interval;
   * performance profiles (fraction of runs × tasks with a score above τ) with bootstrap bands;
   * learning curves: IQM over training seeds of the validation return at each evaluation, with 95 % bootstrap
     intervals;
   * the harness's paired comparison: per held-out seed, learned agent minus the best classical baseline in
     true ROP [m/h], mean ± 95 % t-interval over (training seed, held-out seed) pairs, and per training seed.

``--results-md PATH`` also writes the report there (``training/RESULTS_footage.md``; with ``--suite``,
``training/RESULTS.md``).
"""

from __future__ import annotations

import argparse
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from drill_env.atomicio import write_text
from drill_env.cliargs import positive_int
from training.benchmark_eval import (
    agent_specs,
    eval_done,
    eval_key,
    eval_one,
    eval_seeds,
    evaluate_scenario,
)
from training.benchmark_figures import agent_styles, make_figures, score_axis
from training.benchmark_report import NEEDS, compute_budget, report, score_tables
from training.benchmark_runs import (
    BENCH_ALGOS,
    CLASSICAL,
    PHASES,
    REFERENCES,
    SCENARIO_ENV_IDS,
    SEED_STRIDE,
    RunSpec,
    env_id_of,
    model_path,
    parse_timesteps,
    plan_runs,
    read_per_episode,
    run_label,
)
from training.benchmark_stats import (
    interval_estimates,
    iqm,
    learning_curves,
    paired_differences,
    probability_of_improvement,
    significant,
)
from training.benchmark_train import (
    LOCK_NAME,
    acquire_run_lock,
    run_done,
    train_all,
    train_one,
    watch_parent,
)

__all__ = [
    "BENCH_ALGOS", "CLASSICAL", "LOCK_NAME", "NEEDS", "PHASES", "REFERENCES", "SCENARIO_ENV_IDS", "SEED_STRIDE",
    "RunSpec", "acquire_run_lock", "add_arguments", "agent_specs", "agent_styles", "compute_budget", "env_id_of",
    "eval_done", "eval_key", "eval_one", "eval_seeds", "evaluate_scenario", "interval_estimates", "iqm",
    "learning_curves", "main", "make_figures", "model_path", "paired_differences", "parse_hp", "parse_timesteps",
    "plan_runs", "probability_of_improvement", "read_per_episode", "report", "run_done", "run_from_args",
    "run_label", "score_axis", "score_tables", "significant", "train_all", "train_one", "watch_parent",
]  # fmt: skip


# ---------------------------------------------------------------------- command line
def add_arguments(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.add_argument("--algos", nargs="+", default=["ppo", "sac"], choices=BENCH_ALGOS, help="algorithms")
    p.add_argument(
        "--seeds", type=positive_int, default=5, help="training seeds per (algorithm, scenario) (default 5)"
    )
    p.add_argument(
        "--scenarios", nargs="+", default=None, metavar="SCENARIO",
        help=f"train and evaluate on these ({', '.join(SCENARIO_ENV_IDS)}; default: default random)",
    )  # fmt: skip
    p.add_argument(
        "--train-scenarios", nargs="+", default=None, metavar="SCENARIO", help="override --scenarios"
    )
    p.add_argument(
        "--eval-scenarios", nargs="+", default=None, metavar="SCENARIO", help="override --scenarios"
    )
    p.add_argument(
        "--timesteps", nargs="+", default=None, metavar="N|ALGO=N",
        help="training budget: one N for every algorithm, or algo=N items (required without --suite)",
    )  # fmt: skip
    p.add_argument("--out", required=True, help="benchmark folder")
    p.add_argument("--suite", default=None, metavar="VERSION",
                   help="benchmark a task suite (drill_env.suite, e.g. v1): training/suite_benchmark.py")  # fmt: skip
    p.add_argument("--tasks", nargs="+", default=None, metavar="TASK", help="with --suite: these tasks only")
    p.add_argument(
        "--phase", nargs="+", default=list(PHASES), choices=PHASES, help="phases to run (default all)"
    )
    p.add_argument("--jobs", type=positive_int, default=1, help="training runs at once (default 1)")
    p.add_argument(
        "--eval-seeds", type=positive_int, default=None,
        help="held-out seeds per evaluation scenario (default 16; with --suite: the task's, or its first N)",
    )  # fmt: skip
    p.add_argument(
        "--eval-points", type=positive_int, default=6, help="validation evaluations per run (learning curves)"
    )
    p.add_argument("--val-episodes", type=positive_int, default=8, help="validation episodes per evaluation")
    p.add_argument(
        "--frame-stack", type=positive_int, default=1, help="stack the last K observations (1: none)"
    )
    p.add_argument(
        "--hp", nargs="*", default=None, metavar="ALGO:KEY=VALUE",
        help="hyperparameter overrides of one algorithm, e.g. sac:gradient_steps=1 (YAML values)",
    )  # fmt: skip
    p.add_argument(
        "--hyperparams", default=None, help="zoo-format YAML file or folder (default: the package's)"
    )
    p.add_argument("--checkpoint", choices=("final", "best"), default="final",
                   help="evaluate the final model or EvalCallback's best on the validation seeds")  # fmt: skip
    p.add_argument(
        "--bootstrap-reps", type=positive_int, default=5000, help="bootstrap replications (rliable)"
    )
    p.add_argument("--results-md", default=None, help="also write the report to this file")
    p.add_argument("--no-figures", action="store_true", help="no figures")
    p.add_argument("--figure-dir", default=None, help="write the figures here (default: the --out folder)")
    return p


def parse_hp(items: Sequence[str] | None) -> dict[str, dict[str, Any]]:
    import yaml

    out: dict[str, dict[str, Any]] = {}
    for item in items or ():
        algo, sep, kv = item.partition(":")
        if not sep or "=" not in kv:
            raise ValueError(f"--hp must be algo:key=value, got {item!r}")
        k, v = kv.split("=", 1)
        out.setdefault(algo, {})[k.strip()] = yaml.safe_load(v)
    return out


def run_from_args(args: argparse.Namespace, argv: Sequence[str] | None = None) -> int:
    if args.suite is not None:
        from training.suite_benchmark import run_suite

        return run_suite(args, argv)
    if args.tasks:
        raise ValueError("--tasks needs --suite (without it: --scenarios)")
    if not args.timesteps:
        raise ValueError("--timesteps is required (without --suite)")
    if args.eval_seeds is None:
        args.eval_seeds = 16
    scen = args.scenarios or ["default", "random"]
    train_sc = args.train_scenarios or scen
    eval_sc = args.eval_scenarios or scen
    for s in eval_sc:
        env_id_of(s)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    steps = parse_timesteps(args.timesteps, args.algos)
    runs = plan_runs(args.algos, train_sc, args.seeds, steps, args.frame_stack)
    cmd = shlex.join(["python", "-m", "training.benchmark", *(sys.argv[1:] if argv is None else argv)])
    with (out / "command.txt").open("a") as fh:
        fh.write(cmd + "\n")
    if "train" in args.phase:
        train_all(runs, out, jobs=args.jobs, eval_points=args.eval_points, n_eval_episodes=args.val_episodes,
                  hp=parse_hp(args.hp), hyperparams=args.hyperparams,
                  eval_after=eval_sc if "eval" in args.phase else (), n_eval_seeds=args.eval_seeds,
                  checkpoint=args.checkpoint)  # fmt: skip
    if "eval" in args.phase:
        for s in eval_sc:
            evaluate_scenario(runs, s, out, n_seeds=args.eval_seeds, checkpoint=args.checkpoint)
    if "report" in args.phase:
        text = report(
            runs,
            eval_sc,
            out,
            reps=args.bootstrap_reps,
            figures=not args.no_figures,
            command=cmd,
            figure_dir=Path(args.figure_dir) if args.figure_dir else None,
            link_base=Path(args.results_md).parent if args.results_md else None,
        )
        if args.results_md:
            write_text(args.results_md, text)
        print(f"report: {out / 'report.md'}" + (f" and {args.results_md}" if args.results_md else ""))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    from training.cli import run_main

    return run_main(
        "python -m training.benchmark", __doc__, add_arguments, lambda args: run_from_args(args, argv), argv
    )


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
