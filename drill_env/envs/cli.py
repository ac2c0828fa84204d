"""``drill-env map``: the ROP / dysfunction map of constant setpoints (:mod:`drill_env.envs.ratemap`)."""

from __future__ import annotations

import argparse
import json
import time

from drill_env.cliargs import positive_int, seed


def _run_map(args: argparse.Namespace) -> int:
    from drill_env.cliargs import make_output_dir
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
    if args.results is not None:
        cmd = (
            f"drill-env map --scenario {args.scenario} --n-wob {args.n_wob} --n-rpm {args.n_rpm} --seeds "
            + " ".join(map(str, args.seeds))
        )
        print(f"results written to {publish_map(m, args.results, cmd + ' --results ' + str(args.results))}")
    return 0


def publish_map(m: object, path: str, command: str) -> object:
    """The map's published figures (:mod:`drill_env.published`): the optimum, the best corner, the whole grid."""
    from drill_env.published import record, table

    best = m.best()  # type: ignore[attr-defined]
    f = m.footage_rate_m_per_h  # type: ignore[attr-defined]
    nw, nr = f.shape
    corners = [(i, j) for i in (0, nw - 1) for j in (0, nr - 1)]
    ci, cj = max(corners, key=lambda c: f[c])
    wob, rpm = m.wob_kn, m.rpm  # type: ignore[attr-defined]
    rows = [[float(wob[i]), *map(float, f[i])] for i in range(nw)]
    return record(
        path, name="rate_map", command=command, method="deterministic",
        values={
            "best_wob_kn": best["wob_kn"], "best_rpm": best["rpm"], "best_footage_m_per_h": best["footage_rate_m_per_h"],
            "best_at_corner": best["at_corner"], "corner_wob_kn": float(wob[ci]), "corner_rpm": float(rpm[cj]),
            "corner_footage_m_per_h": float(f[ci, cj]), "seeds": " ".join(map(str, m.seeds)),  # type: ignore[attr-defined]
            "grid": f"{nw} × {nr}",
        },
        formats={
            "best_wob_kn": ".0f", "best_rpm": ".0f", "best_footage_m_per_h": ".0f", "corner_wob_kn": ".0f",
            "corner_rpm": ".0f", "corner_footage_m_per_h": ".0f",
        },
        tables={"footage": table(["WOB [kN] \\ RPM", *[f"{r:.0f}" for r in rpm]], rows, [".0f"] * (nr + 1))},
    )  # fmt: skip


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
        "--results", default=None, metavar="FILE.json", help="also write the published figures (JSON)"
    )
    p.add_argument(
        "--ray", nargs="?", const="local", default=None, metavar="ADDR",
        help="one Ray task per WOB row: a local Ray, or the cluster at ADDR (auto, host:6379); same map",
    )  # fmt: skip
    p.set_defaults(func=_run_map)
