"""``drill-env benchmark-observers --out DIR [--quick] [--workers N] …`` (thin: calls
:func:`benchmark_observers`)."""

from __future__ import annotations

import argparse

from drill_env.cliargs import comma_list, positive_int

__all__ = ["add_bench_arguments", "add_cli"]


def _run(args: argparse.Namespace) -> int:
    from drill_env.cliargs import make_output_dir
    from drill_env.observer_bench.bench import benchmark_observers

    if args.real is not None:  # the leaderboard on real drilling logs
        from drill_env.observer_bench.real import run_real

        make_output_dir(args.out)
        return run_real(args)

    res = benchmark_observers(
        make_output_dir(args.out),
        quick=args.quick,
        workers=args.workers,
        n_seeds=args.seeds,
        scenarios=comma_list(args.scenarios),
        observers=comma_list(args.observers),
        figures=not args.no_figures,
        progress=not args.no_progress,
        ray=args.ray,
        reuse_cells=not args.fresh,
    )
    print(f"observer benchmark written to {args.out} in {res['elapsed_s']:.1f} s")
    if args.results is not None:
        from drill_env.observer_bench.publish import publish_open_loop

        cmd = "drill-env benchmark-observers" + (" --quick" if args.quick else "")
        cmd += f" --seeds {args.seeds}" if args.seeds else ""
        print(
            f"results written to {publish_open_loop(args.out, args.results, cmd + ' --results ' + args.results)}"
        )
    for r in res["overall"][:5]:
        print(
            f"  {r['observer']:<20s} RMSE ratio {r['rmse_ratio_geomean']:.2f}  lag {r['median_lag_s']:.1f} s"
        )
    return 0


def add_cli(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``benchmark-observers`` sub-command (sets ``func``)."""
    p = subparsers.add_parser(
        "benchmark-observers",
        help="score every ROP observer on every scenario (leaderboard CSV + Markdown, figures)",
    )
    add_bench_arguments(
        p,
        unit="task",
        quick="short scenarios and one seed (< 1 min on 2 cores)",
        seeds="number of seeds (default 3, --quick 1)",
        results="also write the published tables (JSON)",
        ray="Ray tasks instead of the process pool: a local Ray, or the cluster at ADDR (auto, host:6379)",
    )
    p.add_argument("--scenarios", default=None, help="comma-separated subset of the scenarios")
    p.add_argument(
        "--observers",
        default=None,
        help="comma-separated observers: registry names, module:Class or entry points of drill_env.observers",
    )
    from drill_env.observer_bench.real import add_real_arguments

    add_real_arguments(p)
    p.set_defaults(func=_run)


def add_bench_arguments(p: argparse.ArgumentParser, *, unit: str, quick: str, seeds: str, results: str,
                        ray: str) -> None:  # fmt: skip
    """The options of both benchmark commands (``benchmark-observers``, ``benchmark-closed-loop``): ``--out``,
    ``--quick``, ``--workers``, ``--seeds``, ``--no-figures``, ``--results``, ``--no-progress``, ``--fresh`` and
    ``--ray``; ``unit`` is what ``--fresh`` recomputes (task, episode), the others are the commands' help texts."""
    p.add_argument("--out", required=True, help="output directory (created if absent)")
    p.add_argument("--quick", action="store_true", help=quick)
    p.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        help="local processes (default: CPU count; 1 = in-process)",
    )
    p.add_argument("--seeds", type=positive_int, default=None, help=seeds)
    p.add_argument("--no-figures", action="store_true", help="tables only")
    p.add_argument("--results", default=None, metavar="FILE.json", help=results)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--fresh", action="store_true",
        help=f"recompute every {unit} (default: reuse the {unit}s an earlier run with the same settings stored in "
        "OUT/cells, e.g. one that was interrupted)",
    )  # fmt: skip
    p.add_argument("--ray", nargs="?", const="local", default=None, metavar="ADDR", help=ray)
