"""``drill-env replay LOG --mapping MAP --out DIR [--observer NAME] ...`` (argparse; calls :func:`replay`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from drill_env.replay.options import DYN_MODES, GATINGS, RIG_SOURCES

__all__ = ["add_cli"]

_DESCRIPTION = (
    "Replay a real drilling log (CSV with a TOML mapping, WITSML 1.4.1.1, LAS 2.0) through an ROP observer "
    "(default: the paper's Kalman filter, eqs. 30-47). Writes replay.csv, segments.csv, quality.json, "
    "summary.json and replay.png to --out."
)
_EPILOG = (
    "Off-bottom rows: with --gating segments (default) the estimate columns of replay.csv (rop_est_m_per_h, "
    "rop_est_std_m_per_h, dl_dyn_est_m) are empty cells (NaN) by design, the observer runs on the on-bottom "
    "segments only; with --gating continuous they are estimated everywhere. A replay that finds no on-bottom "
    "segment, or whose estimate is NaN on every on-bottom sample, prints the reason (missing channels, the rule "
    "that failed) on stderr, writes it to summary.json notes and exits with status 2; --allow-empty exits 0."
)


def _run(args: argparse.Namespace) -> int:
    from drill_env.io.csv_reader import find_shipped_mapping
    from drill_env.io.loader import sniff_format
    from drill_env.replay.pipeline import replay

    if args.mapping is None and Path(args.log).is_file() and sniff_format(args.log) == "csv":
        found = find_shipped_mapping(args.log)
        if found is not None:
            print(f"drill-env replay: mapping {Path(found.path).stem!r} (shipped, matched by the file name)")
    res = replay(
        args.log,
        args.mapping,
        args.out,
        args.observer,
        rig_source=args.rig_state,
        dyn_elongation=args.dyn_elongation,
        gating=args.gating,
        dt_s=args.dt,
        figure=not args.no_figure,
        allow_empty=args.allow_empty,
    )
    s = res.summary
    if s.get("index") == "depth":
        print(
            f"replay of {s['source']}: depth-indexed, {s['n_samples']} rows from {s['md_from_m']:.1f} to "
            f"{s['md_to_m']:.1f} m, {s['n_segments']} runs of drilled depth; estimator skipped (no clock)"
        )
        for n in s["notes"]:
            print(f"drill-env replay: note: {n}", file=sys.stderr)
        print(f"  written to {res.out_dir}: {', '.join(p.name for p in res.files.values())}")
        return 0
    a = s["agreement"]
    print(
        f"replay of {s['source']}: {s['n_samples']} samples, dt {s['dt_s']:.3g} s, {s['n_segments']} on-bottom "
        f"segments ({100 * s['on_bottom_fraction']:.1f} % on bottom, rig state from {s['rig_state_source']}), "
        f"{s['runtime_s']:.2f} s"
    )
    if a.get("n_segments"):
        print(
            f"  segments >= {a['min_duration_s']:g} s: estimate {a['rop_est_m_per_h']:.2f} m/h vs depth progress "
            f"{a['rop_progress_m_per_h']:.2f} m/h (ratio {a['ratio_est_to_progress']:.3f})"
        )
    for n in s["notes"]:  # fallbacks used, warnings, an empty replay accepted with --allow-empty
        print(f"drill-env replay: note: {n}", file=sys.stderr)
    print(f"  written to {res.out_dir}: {', '.join(p.name for p in res.files.values())}")
    return 0


def add_cli(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``replay LOG --mapping MAP --out DIR [--observer NAME]`` to the ``drill-env`` command line."""
    p = subparsers.add_parser(
        "replay",
        help="replay a real drilling log (CSV+mapping, WITSML 1.4.1.1, LAS 2.0) through an ROP observer",
        description=_DESCRIPTION,
        epilog=_EPILOG,
    )
    p.add_argument("log", help="the data file")
    p.add_argument(
        "--mapping",
        default=None,
        help=(
            "mapping TOML or shipped name (see drill_env/io/mappings/). Optional for WITSML/LAS; for a CSV without "
            "--mapping the shipped mapping whose [source] match globs fit the file name is used, and named"
        ),
    )
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument(
        "--observer",
        default="kf",
        help="observer: kf (the paper's filter, default), a name of drill_env.estimation.observers, module:Class "
        "or an installed entry point of drill_env.observers",
    )
    p.add_argument("--rig-state", default="auto", choices=RIG_SOURCES, help="rig-state source")
    p.add_argument("--dyn-elongation", default="auto", choices=DYN_MODES, help="how y2 = ΔL_dyn is built")
    p.add_argument("--gating", default="segments", choices=GATINGS, help="observer per segment or continuous")
    p.add_argument(
        "--dt", type=float, default=None, help="filter step [s] (default: median sampling interval)"
    )
    p.add_argument("--no-figure", action="store_true", help="do not draw replay.png")
    p.add_argument(
        "--allow-empty",
        action="store_true",
        help="exit 0 even when no on-bottom segment is found (batch jobs); the reason stays in summary.json",
    )
    p.set_defaults(func=_run)
    return p
