"""``drill-env benchmark-closed-loop --out DIR [--quick] [--workers N] …`` (thin: calls
:func:`~drill_env.observer_bench.closed_loop.benchmark_closed_loop`)."""

from __future__ import annotations

import argparse
import os

from drill_env.cliargs import comma_list, seed
from drill_env.observer_bench.cli import add_bench_arguments

__all__ = ["add_cli"]


def _run(args: argparse.Namespace) -> int:
    from drill_env.cliargs import make_output_dir
    from drill_env.observer_bench.closed_loop import benchmark_closed_loop

    out = make_output_dir(args.out)
    res = benchmark_closed_loop(
        out,
        quick=args.quick,
        workers=args.workers if args.workers is not None else (os.cpu_count() or 1),
        n_seeds=args.seeds,
        scenarios=comma_list(args.scenarios),
        controllers=comma_list(args.controllers),
        observers=comma_list(args.observers),
        duration_s=args.duration,
        seed_base=args.seed_base,
        ray_address=args.ray,
        figures=not args.no_figures,
        progress=not args.no_progress,
        reuse_cells=not args.fresh,
        reference=not args.no_oracle,
    )
    print(
        f"closed-loop benchmark ({res['n_cells']} episodes) written to {args.out} in {res['elapsed_s']:.1f} s"
    )
    if res["quick"]:
        print(f"  quick run: a smoke test (n = {len(res['seeds'])} seeds), not for inference; means only")
    if args.results is not None:
        from drill_env.observer_bench.closed_loop_publish import publish_closed_loop

        cmd = f"drill-env benchmark-closed-loop{' --quick' if args.quick else ''} --out DIR --results {args.results}"
        print(f"results written to {publish_closed_loop(out, args.results, cmd)}")
    for r in res["overall"]:
        print(
            f"  {r['observer']:<12s} footage rank {r['mean_footage_rank']:.2f}  RMSE rank "
            f"{r['mean_rmse_rank']:.2f}  mean regret {r['mean_regret_m_per_h']:+.1f} m/h"
        )
    return 0


def add_cli(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``benchmark-closed-loop`` sub-command (sets ``func``)."""
    from drill_env.observer_bench.closed_loop import DEFAULT_SEED_BASE

    p = subparsers.add_parser(
        "benchmark-closed-loop",
        help="observers in the loop: footage rate, estimator regret, RMSE, stick-slip and cost per controller",
        description="Scenarios × controllers × observers × seeds, paired: each controller acts on each "
        "observer's ROP estimate inside the env; regret against the same controller acting on the truth. "
        "Writes leaderboard.csv/.md, overall.csv, runs.csv, summary.md, config.json and figures.",
    )
    add_bench_arguments(
        p,
        unit="episode",
        quick="2 scenarios, 4 observers, 3 seeds, 240 s episodes (< 2 min on 2 cores)",
        seeds="number of seeds (default 12, --quick 3)",
        results="also write the published tables (JSON; docs/results/closed_loop.json for the docs)",
        ray="run the episodes as Ray tasks (a local Ray, or the cluster at ADDR); same numbers",
    )
    p.add_argument("--seed-base", type=seed, default=DEFAULT_SEED_BASE, help="first seed")
    p.add_argument(
        "--duration", type=float, default=None, metavar="S",
        help="episode length [s] (default 0: each scenario's own duration, 1800 s; --quick 240)",
    )  # fmt: skip
    p.add_argument("--scenarios", default=None, help="comma-separated env scenarios (default: default,heave,"
                   "rig_1hz,hookload_drift)")  # fmt: skip
    p.add_argument(
        "--controllers", default=None,
        help="comma-separated baselines, module:Class or entry points of drill_env.controllers "
        "(default: rop_seeker,extremum_seeking,constant_best)",
    )  # fmt: skip
    p.add_argument(
        "--observers", default=None,
        help="comma-separated: truth, true_obs, raw (raw_diff_md), measured, causal registry names, module:Class "
        "or entry points of drill_env.observers "
        "(default: truth,true_obs,kf_paper,kf_tuned,kf_no_dyn,ukf,alpha_beta,measured,raw); truth is always added",
    )  # fmt: skip
    p.add_argument(
        "--no-oracle", action="store_true",
        help="no oracle episodes: the truth-fed run is the reference (no upper bound: regret can be negative)",
    )  # fmt: skip
    p.set_defaults(func=_run)
