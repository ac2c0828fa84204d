"""``drill-env scenario from-log LOG --out FILE.toml`` and ``drill-env scenario replay FILE.toml --out DIR``."""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path

from drill_env.cliargs import seed

_FROM_LOG_DESCRIPTION = """\
Build a scenario from a real log: the formation profile eps(depth) from the log's on-bottom WOB, RPM and ROP
(Teale's MSE with the bit's wear-flat friction removed as in the RGD law, so that the model's steady state at the
log's WOB and RPM gives the log's ROP; drill_env.io.scenario_from_log), in layers of --layer-m, plus the log's
WOB/RPM envelope and its schedule per layer. Writes FILE.toml (load it with drill_env.envs.Scenario.from_toml and
use it as env.reset(options={"scenario": sc}) or gym.make(id, scenario=sc)) and prints the calibration check:
the share of steady on-bottom samples whose steady-state model ROP, with the profile fitted on the other half of
the samples (two-fold cross-validation, --holdout), is within 10 % of the log's ROP."""

_REPLAY_DESCRIPTION = """\
Drive the env with the log's own WOB/RPM schedule (the [schedule] of a scenario TOML, by depth) over that
scenario and compare the model's ROP with the log's ROP per layer (drill_env.envs.log_schedule). Writes
schedule_replay.csv, schedule_replay.json and schedule_replay.png to --out."""


def _from_log(args: argparse.Namespace) -> int:
    from drill_env.io.scenario_from_log import scenario_from_log
    from drill_env.io.scenario_toml import write_scenario_toml

    out = Path(args.out).expanduser()
    if out.suffix.lower() != ".toml":
        raise ValueError(f"--out {args.out}: the scenario file must end in .toml")
    if out.exists() and out.is_dir():
        raise ValueError(f"--out {args.out}: is a folder; give a file name ending in .toml")
    if not out.parent.exists():
        raise ValueError(f"--out {args.out}: the folder {out.parent} does not exist")
    if not out.parent.is_dir():
        raise ValueError(f"--out {args.out}: {out.parent} is a file, not a folder")
    if not os.access(out.parent, os.W_OK):
        raise ValueError(f"--out {args.out}: the folder {out.parent} is not writable (permission denied)")
    sc, cal = scenario_from_log(
        args.log, args.mapping, name=args.name, layer_m=args.layer_m, holdout=args.holdout,
        holdout_block_m=args.holdout_block_m, log_bit_diameter_in=args.log_bit_diameter_in, passes=args.passes,
        setback_m=args.setback_m, torque_correction=args.torque_correction, survey=survey_arg(args.survey),
        friction_factor=args.friction_factor,
    )  # fmt: skip
    s = cal.summary()
    source = {
        "log": str(args.log),
        "mapping": str(args.mapping or ""),
        "depth0_m": cal.depth0_m,
        "wob_scale": cal.wob_scale,
        "bit_diameter_in": s["bit_diameter_in"],
        "torque_correction": cal.torque_correction,
        "holdout": cal.holdout,
        "passes": cal.passes,
        "within_10pct_test": cal.within_10pct_test,
        "within_10pct_test_all": cal.within_10pct_test_all,
        "corr_rop_test": s["corr_rop_test"],
        "notes": list(cal.notes),
    }
    env = {
        "wob_n": list(cal.envelope["wob_n"]),
        "rpm": [x * 60.0 / (2 * 3.141592653589793) for x in cal.envelope["rpm_rad_per_s"]],
    }
    try:
        write_scenario_toml(out, sc, source=source, envelope=env, schedule=cal.schedule())
    except OSError as exc:
        raise ValueError(f"--out {args.out}: cannot be written: {exc.strerror or exc}") from None
    for n in cal.notes:
        print(f"note: {n}")
    print(json.dumps({k: _finite(v) for k, v in s.items() if k != "notes"}, allow_nan=False))
    print(
        f"scenario {sc.name!r} ({len(sc.formation.layers)} layers of {cal.layer_m:g} m from {cal.depth0_m:.1f} m) "
        f"written to {out}; held-out ({cal.holdout}): {100 * cal.within_10pct_test:.1f} % of {s['n_steady']} steady "
        f"samples within 10 % of the log's ROP ({100 * cal.within_10pct_test_all:.1f} % of all "
        f"{s['n_samples']} on-bottom samples)"
    )
    return 0


def _finite(v: object) -> object:
    """NaN / inf as None (strict JSON)."""
    return None if isinstance(v, float) and not math.isfinite(v) else v


def survey_arg(text: str | None) -> object:
    """``--survey``: a survey CSV (md, inclination[, azimuth]) or ``LOG::MAPPING`` of a log with a TVD channel (its
    path with ``::`` and a mapping name or file); None when not given."""
    if text is None:
        return None
    if "::" in text:
        from drill_env.io.bit_torque import survey_from_tvd
        from drill_env.io.loader import load_log

        path, _, mapping = text.partition("::")
        lg = load_log(path, mapping or None)
        tvd, md = lg.get("tvd"), lg.get("hole_depth")
        if tvd is None or md is None:
            raise ValueError(
                f"--survey {text}: that log has no tvd and hole_depth channels to build a survey from"
            )
        return survey_from_tvd(md, tvd)
    return text


def _replay(args: argparse.Namespace) -> int:
    from drill_env.cliargs import make_output_dir
    from drill_env.envs.log_schedule import plot_schedule_replay, replay_schedule
    from drill_env.io.scenario_toml import load_scenario_toml, load_schedule_toml, read_scenario_toml

    sc = load_scenario_toml(args.scenario)
    sch = load_schedule_toml(args.scenario)
    out = make_output_dir(args.out)
    rep = replay_schedule(
        sc, sch, control_period_s=args.control_period, max_depth_m=args.max_depth, seed=args.seed
    )
    s = rep.summary()
    from drill_env.atomicio import write_text

    write_text(out / "schedule_replay.json", json.dumps(s, indent=2) + "\n")
    rep.write_csv(out / "schedule_replay.csv")
    if not args.no_figure:
        src = read_scenario_toml(args.scenario).get("source", {})
        d0 = float(src.get("depth0_m", 0.0))
        held = src.get("within_10pct_test")
        sub = (
            ""
            if held is None
            else f"; calibration held out ({src.get('holdout', '')}): {100 * held:.1f} % within 10 %"
        )
        plot_schedule_replay(rep, out / "schedule_replay.png", scenario=sc, schedule=sch, depth0_m=d0,
                             title=f"{sc.name}: the env replaying the log's WOB/RPM schedule{sub}")  # fmt: skip
    for n in rep.notes:
        print(f"note: {n}")
    print(
        f"replayed {s['drilled_m']:.1f} m in {s['model_time_h']:.1f} h of model time ({s['cpu_s']:.1f} s CPU): "
        f"env ROP vs log ROP over {s['n_layers_compared']} layers r = {rep.corr:.3f}, "
        f"{100 * rep.within_10pct:.1f} % of layers within 10 %; written to {args.out}"
    )
    return 0


def add_cli(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "scenario", help="scenarios from real logs: from-log (build + check), replay (the log's schedule)"
    )
    ss = p.add_subparsers(
        dest="scenario_command", required=True, help="from-log: calibrate a scenario on a log; replay: run it"
    )
    f = ss.add_parser(
        "from-log", help="formation profile eps(depth) from a real log, written as a scenario TOML",
        description=_FROM_LOG_DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter,
    )  # fmt: skip
    f.add_argument("log", help="the data file (CSV + mapping, WITSML 1.4.1.1, LAS 2.0)")
    f.add_argument("--out", required=True, help="the scenario file to write (.toml)")
    f.add_argument(
        "--mapping", default=None,
        help="mapping TOML or shipped name (drill_env/io/mappings/); optional as in `drill-env replay`",
    )  # fmt: skip
    f.add_argument("--name", default=None, help="scenario name (default log:<file stem>)")
    f.add_argument(
        "--layer-m", type=float, default=1.0, help="layer thickness of the profile [m] (default 1)"
    )
    f.add_argument(
        "--holdout", default="alternate", choices=("alternate", "depth_blocks"),
        help="two-fold cross-validation: alternate steady samples within each layer (default), or interleaved "
        "depth blocks of --holdout-block-m (the profile at depths it was not fitted on)",
    )  # fmt: skip
    f.add_argument(
        "--holdout-block-m", type=float, default=1.0, help="depth block of --holdout depth_blocks [m]"
    )
    f.add_argument(
        "--log-bit-diameter-in", default=None, metavar="SIZES",
        help="the log's bit [in] when it is not the model's 8.5 in: one size (12.25) or sizes by the depth each "
        "starts at (12.25,8.5@883: 12.25 in from the start, 8.5 in from 883 m MD); WOB and torque mapped per unit "
        "bit radius. Default: the mapping's [well] bit_diameter_in, else the log's hole_diameter channel",
    )  # fmt: skip
    f.add_argument(
        "--torque-correction", default="auto", choices=("auto", "tare", "torque_drag", "none"),
        help="take the string's rotating torque out of the surface torque: auto (the log's off-bottom rotating "
        "tare at the same RPM, plus torque & drag's WOB-dependent part with --survey), tare, torque_drag, none",
    )  # fmt: skip
    f.add_argument(
        "--survey", default=None, metavar="FILE",
        help="well path for torque & drag: a survey CSV (md, inclination[, azimuth] in m, deg) or LOG::MAPPING "
        "of a log with a TVD channel (e.g. a USROP file with the usrop mapping)",
    )  # fmt: skip
    f.add_argument(
        "--friction-factor", type=float, default=0.25, help="wellbore friction factor of torque & drag (0.25)"
    )
    f.add_argument(
        "--passes", default="last", choices=("last", "first", "all"),
        help="depths drilled twice (the depth steps back: a plug-back and sidetrack, a re-drill): keep the last "
        "pass at each depth (default: the hole that goes on to TD), the first, or mix them (all)",
    )  # fmt: skip
    f.add_argument(
        "--setback-m", type=float, default=1.0,
        help="a step back of the depth by more than this between two on-bottom samples starts a new pass [m] "
        "(default 1)",
    )  # fmt: skip
    f.set_defaults(func=_from_log)
    r = ss.add_parser(
        "replay",
        help="the env driven by the log's WOB/RPM schedule over the scenario; model vs log ROP",
        description=_REPLAY_DESCRIPTION,
    )
    r.add_argument("scenario", help="a scenario TOML written by `drill-env scenario from-log`")
    r.add_argument("--out", required=True, help="output directory (created if absent)")
    r.add_argument("--control-period", type=float, default=10.0, help="env step [s] (default 10)")
    r.add_argument("--max-depth", type=float, default=None, help="stop after this many metres (default: all)")
    r.add_argument("--seed", type=seed, default=0, help="sensor-noise seed (default 0)")
    r.add_argument("--no-figure", action="store_true", help="do not draw schedule_replay.png")
    r.set_defaults(func=_replay)
