"""The calibration check of a real log before and after the hole size and the bit's torque, as a published result.

``python -m drill_env.io.calibration_report LOG [--mapping M] --log-bit-diameter-in 12.25,8.5@883 --results
docs/results/calibration_volve_f9a.json`` runs :func:`drill_env.io.scenario_from_log.calibrate_formation` twice on
the log: *before* (the log's WOB and surface torque taken as the model's 8.5" bit's, as issue 13 did) and *after*
(the sizes by depth, the string's rotating torque taken out), and records the held-out share within 10 %, the ε
median, the torque taken out, and the residual's structure by depth, RPM and WOB (``drill_env.published``; the
tables of ``docs/real-logs.md``). Deterministic: the same log gives the same numbers on any machine.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["DEPTH_EDGES_M", "RPM_EDGES", "WOB_EDGES_KN", "calibration_tables", "main"]

DEPTH_EDGES_M = (480.0, 600.0, 700.0, 800.0, 883.0, 930.0, 970.0, 1000.0, 1100.0, 1160.0, 1210.0)
RPM_EDGES = (0.0, 100.0, 110.0, 150.0, 190.0, 260.0)
WOB_EDGES_KN = (0.0, 50.0, 100.0, 150.0, 250.0)


def calibration_tables(log: Any, sizes: str | None, **kwargs: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(values, tables)`` of the before/after check (module docstring)."""
    from drill_env.io.holesize import IN_M
    from drill_env.io.scenario_from_log import calibrate_formation
    from drill_env.params.lumped import BitParams
    from drill_env.published import table

    model_in = (
        2.0 * BitParams().radius_m / IN_M
    )  # the log read as drilled with the model's bit (WOB x 1 exactly)
    before = calibrate_formation(log, torque_correction="none", log_bit_diameter_in=model_in, **kwargs)
    after = calibrate_formation(log, log_bit_diameter_in=sizes, **kwargs)
    sb, sa = before.summary(), after.summary()
    values = {
        "within_10pct_before_pct": 100.0 * sb["within_10pct_test"],
        "within_10pct_after_pct": 100.0 * sa["within_10pct_test"],
        "n_steady_before": sb["n_steady"],
        "n_steady_after": sa["n_steady"],
        "eps_median_before_mpa": sb["eps_median_mpa"],
        "eps_median_after_mpa": sa["eps_median_mpa"],
        "n_above_range_before": sb["n_above_eps_range"],
        "n_above_range_after": sa["n_above_eps_range"],
        "eps_torque_median_before_mpa": sb["eps_torque_median_mpa"],
        "eps_torque_median_after_mpa": sa["eps_torque_median_mpa"],
        "torque_removed_median_knm": sa["torque_removed_median_knm"],
        "torque_removed_pct": sa["torque_removed_pct"],
        "torque_correction": sa["torque_correction"],
        "n_torque_below_friction": sa["n_torque_below_friction"],
        "corr_before": sb["corr_rop_test"],
        "corr_after": sa["corr_rop_test"],
        "sizes": sizes or "",
        "n_samples_after": sa["n_samples"],
        "n_tared": int(np.sum(np.isfinite(after.torque_string_nm)))
        if after.torque_string_nm is not None
        else 0,
    }
    cols = (
        "from",
        "to",
        "steady samples",
        "within 10 % [%]",
        "median error [%]",
        "eps median [MPa]",
        "eps > 400",
        "WOB [kN]",
        "RPM",
        "ROP [m/h]",
    )
    fmts = (".0f", ".0f", ".0f", ".1f", "+.1f", ".0f", ".0f", ".0f", ".0f", ".1f")
    tables = {}
    for key, by, edges in (
        ("by_depth", "depth_m", DEPTH_EDGES_M),
        ("by_rpm", "rpm", RPM_EDGES),
        ("by_wob", "wob_kn", WOB_EDGES_KN),
    ):
        rows = [
            (r["lo"], r["hi"], r["n_steady"], 100.0 * r["within_10pct"], r["median_error_pct"],
             r["eps_median_mpa"], r["n_above_eps_range"], r["wob_median_kn"], r["rpm_median"],
             r["rop_median_m_per_h"])
            for r in after.residual_structure(by, edges)
        ]  # fmt: skip
        tables[key] = table(cols, rows, fmts)
    return values, tables


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m drill_env.io.calibration_report", description=__doc__)
    p.add_argument("log", help="the log (CSV + mapping, WITSML, LAS)")
    p.add_argument("--mapping", default=None, help="mapping TOML or shipped name")
    p.add_argument(
        "--log-bit-diameter-in", default=None, help="the log's bit sizes by depth, e.g. 12.25,8.5@883"
    )
    p.add_argument("--results", required=True, help="result file to write (docs/results/NAME.json)")
    p.add_argument("--name", default=None, help="result name (default: the file stem)")
    a = p.parse_args(argv)
    from drill_env.io.loader import load_log
    from drill_env.published import record

    try:
        log = load_log(a.log, a.mapping)
        values, tables = calibration_tables(log, a.log_bit_diameter_in)
    except (ValueError, OSError) as exc:
        print(f"calibration_report: error: {exc}", file=sys.stderr)
        return 2
    out = Path(a.results)
    cmd = f"python -m drill_env.io.calibration_report {Path(a.log).name}" + (
        f" --log-bit-diameter-in {a.log_bit_diameter_in}" if a.log_bit_diameter_in else ""
    )
    formats = {k: ".1f" for k, v in values.items() if isinstance(v, float)}
    record(out, name=a.name or out.stem, command=cmd, method="deterministic", values=values, formats=formats,
           tables=tables)  # fmt: skip
    print(
        f"wrote {out}: held out {values['within_10pct_before_pct']:.1f} % -> {values['within_10pct_after_pct']:.1f} %"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
