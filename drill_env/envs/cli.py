"""``drill-env map``: the ROP / dysfunction map of constant setpoints (:mod:`drill_env.envs.ratemap`)."""

from __future__ import annotations

import argparse
import json
import time

from drill_env.cliargs import positive_int, seed


def _run_map(args: argparse.Namespace) -> int:
    from drill_env.cli import make_output_dir
    from drill_env.envs.ratemap import compute_map, write_map

    out = make_output_dir(args.out)
    t0 = time.perf_counter()
    m = compute_map(
        n_wob=args.n_wob, n_rpm=args.n_rpm, seeds=tuple(args.seeds), scenario=args.scenario,
        progress=not args.no_progress, ray=args.ray,
    )  # fmt: skip
    summary = write_map(m, out)
    print(f"map written to {args.out} in {time.perf_counter() - t0:.1f} s")
    print(json.dumps(summary["best_constant_setpoint"]))
    return 0


def add_cli(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "map", help="heat maps of true ROP and stick-slip over a WOB x RPM grid of constant setpoints"
    )
    p.add_argument("--out", required=True, help="output directory (created if absent)")
    p.add_argument("--scenario", default="default", help="scenario name (default: default)")
    p.add_argument("--n-wob", type=positive_int, default=11, help="grid points in WOB (default 11)")
    p.add_argument("--n-rpm", type=positive_int, default=9, help="grid points in RPM (default 9)")
    p.add_argument(
        "--seeds", type=seed, nargs="+", default=[0, 1], help="seeds averaged per point (default 0 1)"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--ray", nargs="?", const="local", default=None, metavar="ADDR",
        help="one Ray task per WOB row: a local Ray, or the cluster at ADDR (auto, host:6379); same map",
    )  # fmt: skip
    p.set_defaults(func=_run_map)
