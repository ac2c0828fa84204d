"""Command line: ``drill-env <command> …`` (thin: every command calls a library function)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from drill_env.cliargs import make_output_dir, missing_extra_message, seed

COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {}


def _command(
    name: str,
) -> Callable[[Callable[[argparse.Namespace], int]], Callable[[argparse.Namespace], int]]:
    def deco(fn: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
        COMMANDS[name] = fn
        return fn

    return deco


def _print_summary(summary: dict, keys: Sequence[str]) -> None:
    for k in keys:
        if k in summary:
            print(f"  {k}: {json.dumps(summary[k], indent=None, default=float)}")


@_command("reproduce")
def _reproduce(args: argparse.Namespace) -> int:
    out = make_output_dir(args.out if args.out is not None else Path("drill_env_reproduce") / args.case)
    t0 = time.perf_counter()
    if args.case != "case1" and args.string != "lumped":
        print(f"drill-env reproduce: --string {args.string} applies to case1 only", file=sys.stderr)
        return 2
    if args.case == "case1":
        from drill_env.reproduce import case1

        s = case1.run(out, progress=not args.no_progress, string=args.string)
        print(f"case1 ({args.string} string) written to {out} in {time.perf_counter() - t0:.1f} s")
        _print_summary(s, ("static_m", "dynamic_elongation_m", "dt_convergence", "distributed"))
    elif args.case == "scenarios":
        from drill_env.reproduce import scenarios

        s = scenarios.run(out, progress=not args.no_progress)
        print(f"scenarios written to {out} in {time.perf_counter() - t0:.1f} s")
    elif args.case == "deviated":
        from drill_env.reproduce import deviated

        s = deviated.run(out, seed=args.seed, progress=not args.no_progress)
        print(f"deviated written to {out} in {time.perf_counter() - t0:.1f} s")
        _print_summary(s, ("wob_per_hold", "estimator"))
    else:
        from drill_env.reproduce import case2

        s = case2.run(out, seed=args.seed, progress=not args.no_progress)
        print(f"case2 written to {out} in {time.perf_counter() - t0:.1f} s")
        _print_summary(s, ("rop_rmse_m_per_h", "md_error_m", "compute_s"))
    if args.results is not None:
        from drill_env.reproduce.publish import publish

        cmd = f"drill-env reproduce {args.case}" + (f" --seed {args.seed}" if args.seed else "")
        if args.string != "lumped":
            cmd += f" --string {args.string}"
        print(
            f"results written to {publish(args.case, s, args.results, cmd + ' --results ' + str(args.results))}"
        )
    return 0


@_command("demo")
def _demo(args: argparse.Namespace) -> int:
    from drill_env.demo import run_demo

    s = run_demo(make_output_dir(args.out), seed=args.seed, progress=not args.no_progress)
    if args.results is not None:
        cmd = "drill-env demo" + (f" --seed {args.seed}" if args.seed else "") + f" --results {args.results}"
        print(f"results written to {publish_demo(s, args.results, cmd)}")
    return 0


DEMO_VALUES = {  # summary key -> format of the published demo figures (docs/quickstart.md)
    "metres_drilled": ".1f",
    "steps": ",.0f",
    "mean_rop_true_m_per_h": ".1f",
    "mean_rop_est_m_per_h": ".1f",
    "rop_est_rmse_m_per_h": ".1f",
    "final_md_error_uncorrected_m": ".2f",
    "final_md_error_corrected_m": ".3f",
}


def publish_demo(summary: dict, path: str, command: str) -> Path:
    """The demo's published figures (deterministic: its compute time is not among them)."""
    from drill_env.published import record

    values = {k: summary[k] for k in DEMO_VALUES} | {
        "controller": summary["controller"],
        "end": summary["episode_end"],
    }
    return record(
        path, name="demo", command=command, method="deterministic", values=values, formats=DEMO_VALUES
    )


@_command("data")
def _data(args: argparse.Namespace) -> int:
    from drill_env import data

    if args.name is None:
        for n in data.names():
            print(f"{n}\t{data.path(n)}")
    else:
        print(data.path(args.name))
    return 0


# Modules that add their own sub-commands: each defines ``add_cli(subparsers)`` which adds one parser and sets
# ``func=<callable(args) -> int>`` as its default.
_COMMAND_MODULES = (
    "drill_env.replay",
    "drill_env.observer_bench.cli",
    "drill_env.observer_bench.closed_loop_cli",
    "drill_env.envs.cli",
    "drill_env.envs.scenario_cli",
    "drill_env.cache",
    "drill_env.console",
    "drill_env.ropbench.cli",
    "training.cli",
    "training.dataset",
)


def _add_module_commands(sub: argparse._SubParsersAction) -> None:
    import importlib
    import importlib.util

    for name in _COMMAND_MODULES:
        try:
            found = importlib.util.find_spec(name) is not None
        except ModuleNotFoundError:  # parent package absent (e.g. `training` not installed)
            found = False
        if found:
            importlib.import_module(name).add_cli(sub)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="drill-env",
        description="drill_env: drilling-control environment, RGD physics, depth correction and ROP observers.",
        epilog="Start with `drill-env demo`; every command has --help.",
    )
    sub = p.add_subparsers(dest="command", required=True)
    _add_module_commands(sub)

    r = sub.add_parser("reproduce", help="reproduce the paper's case studies (figures + summary.json)")
    r.add_argument(
        "case",
        choices=["case1", "case2", "deviated", "scenarios"],
        help="case1: start-up transient; case2: 5500 s of operations; deviated: the WOB and depth corrections on "
        "the distributed string in a J-well (drill_env/RopControlDeviated-v0); scenarios: the KF and the raw depth "
        "difference against the true ROP in the scenarios where estimation is hard",
    )
    r.add_argument(
        "--string",
        choices=["lumped", "distributed"],
        default="lumped",
        help="case1's string: the paper's lumped model (default) or the distributed string of the same 5,000 m, "
        "with the dynamic elongation as integrated strain beside the paper's lumped formula",
    )
    r.add_argument(
        "--out", default=None, help="output directory (created if absent; default ./drill_env_reproduce/CASE)"
    )
    r.add_argument("--seed", type=seed, default=0, help="sensor-noise seed (case2, deviated; default 0)")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.add_argument(
        "--results", default=None, metavar="FILE.json",
        help="also write the published figures as a drill_env.published result file (e.g. docs/results/case2.json)",
    )  # fmt: skip

    d = sub.add_parser(
        "demo",
        help="the main job on built-in defaults: an episode of a baseline controller",
        description="One episode of the step-test ROP seeker on the default scenario: strip-chart figure, CSV log "
        "of every step and summary.json. The first run compiles the numba kernels (about 10 s; cached after).",
    )
    d.add_argument("--out", default="drill_env_demo", help="output directory (default: ./drill_env_demo)")
    d.add_argument(
        "--seed",
        type=seed,
        default=0,
        help="seed passed to env.reset (sensor noise); default 0",
    )
    d.add_argument("--no-progress", action="store_true", help="no progress bar")
    d.add_argument(
        "--results", default=None, metavar="FILE.json", help="also write the published figures (JSON)"
    )

    a = sub.add_parser("data", help="list the drilling logs shipped with the package, or print one's path")
    a.add_argument(
        "name", nargs="?", default=None, help="dataset name (e.g. pdc_sample1); none: list them all"
    )
    return p


def _numba_cache_present() -> bool:
    """Whether this installation has compiled numba kernels cached (False on the very first run)."""
    import os

    root = os.environ.get("NUMBA_CACHE_DIR") or str(Path(__file__).resolve().parent)
    return any(True for _ in Path(root).rglob("*.nbi"))


def _first_run_notice(command: str) -> None:
    if command in ("data", "cache") or _numba_cache_present():
        return
    print(
        f"drill-env {command}: compiling the numba kernels ({FIRST_COMPILE_S}, once: they are cached for later runs)",
        file=sys.stderr,
        flush=True,
    )


# the first run's compile time of `drill-env demo` (benchmarks/readme_timings.py measures it)
FIRST_COMPILE_S = "about 30-60 s on 2 cores"


def main(argv: Sequence[str] | None = None) -> int:
    from drill_env.atomicio import AtomicWriteError

    args = build_parser().parse_args(argv)
    try:
        _first_run_notice(args.command)
        if getattr(args, "func", None) is not None:
            return int(args.func(args))
        return COMMANDS[args.command](args)
    except KeyboardInterrupt:
        print(f"\ndrill-env {args.command}: interrupted", file=sys.stderr)
        return 130
    except (
        ValueError,
        FileNotFoundError,
        AtomicWriteError,
    ) as exc:  # AtomicWriteError: a full disk, one line
        print(f"drill-env {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except ModuleNotFoundError as exc:
        msg = missing_extra_message(exc.name or "")
        if msg is None:
            raise
        print(f"drill-env {args.command}: error: {msg}", file=sys.stderr)
        return 2
    except OSError as exc:  # a full disk, a read-only folder, … (AtomicWriteError: one line naming the path)
        from drill_env.atomicio import AtomicWriteError

        if not isinstance(exc, AtomicWriteError) and exc.filename is None:
            raise
        what = str(exc) if isinstance(exc, AtomicWriteError) else f"{exc.filename}: {exc.strerror}"
        print(f"drill-env {args.command}: error: {what}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
