"""The reproductions' published numbers: ``drill-env reproduce CASE --results FILE.json`` turns a summary into a
:mod:`drill_env.published` result file (the tables and values the docs show). Only deterministic figures: the
compute times of a run are not published here (the benchmarks time them)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from drill_env.published import record, table

KF = "kf_paper"  # the paper's KF, by its registry name (one name everywhere)


def _case1(s: dict[str, Any]) -> dict[str, Any]:
    st = s["static_m"]
    conv = s["dynamic_elongation_m"]["converged_1e-3"]
    tables = {
        "static": table(
            ["term", "tension", "drag", "ballooning", "thermal", "total"],
            [["ΔL_static at the steady WOB [m]", st["tension"], st["drag"], st["ballooning"], st["thermal"],
              st["total"]]],
            [None, ".3f", ".3f", ".3f", ".3f", ".3f"],
        ),
    }  # fmt: skip
    values = {
        "static_total_m": st["total"],
        "dl_dyn_min_m": conv["min_m"],
        "dl_dyn_max_m": conv["max_m"],
        "dt_diff_1e3_mm": 1000.0 * s["dt_convergence"]["max_abs_diff_dl_dyn_1e-3_vs_2p5e-4_m"],
        "dt_diff_euler_mm": 1000.0 * s["dt_convergence"]["max_abs_diff_dl_dyn_euler_0p01_vs_2p5e-4_m"],
    }
    formats = {
        "static_total_m": ".3f",
        "dl_dyn_min_m": ".2f",
        "dl_dyn_max_m": "+.2f",
        "dt_diff_1e3_mm": ".0f",
        "dt_diff_euler_mm": ".0f",
    }
    dist = s.get("distributed")
    if dist is not None:  # --string distributed: the same start-up on the §D.5 string
        values.update({
            "dist_n_elements": dist["n_elements"],
            "dist_travel_time_s": dist["axial_travel_time_s"],
            "dist_rms_eq22_bit_mm": 1000.0 * dist["rms_eq22_bit_minus_strain_m"],
            "dist_rms_eq22_surface_mm": 1000.0 * dist["rms_eq22_surface_minus_strain_m"],
            "dist_off_bottom_pct": 100.0 * dist["bit_off_bottom_fraction"],
        })  # fmt: skip
        formats.update({
            "dist_n_elements": ".0f",
            "dist_travel_time_s": ".2f",
            "dist_rms_eq22_bit_mm": ".0f",
            "dist_rms_eq22_surface_mm": ".0f",
            "dist_off_bottom_pct": ".1f",
        })  # fmt: skip
    return {"values": values, "formats": formats, "tables": tables}


def _case2(s: dict[str, Any]) -> dict[str, Any]:
    allp, onb = s["rop_rmse_m_per_h"], s["rop_rmse_on_bottom_drilling_m_per_h"]
    rows = [
        ["raw d(MD)/dt at 0.01 s", allp["raw_differentiation_0p01s"], onb["raw_differentiation_0p01s"]],
        ["raw MD difference over 1 s", allp["raw_differentiation_1s"], onb["raw_differentiation_1s"]],
        [f"`{KF}` (the paper's Q, R)", allp["kalman_filter"], onb["kalman_filter"]],
    ]
    md = s["md_error_m"]
    tables = {
        "rmse": table(
            ["ROP estimate", "RMSE, all phases [m/h]", "RMSE, on-bottom drilling [m/h]"],
            rows,
            [None, ".1f", ".1f"],
        ),
        "md_error": table(
            ["measured depth", "RMSE against the true bit depth [m]"],
            [
                ["uncorrected", md["uncorrected_rmse"]],
                ["static correction only", md["static_only_rmse"]],
                [f"full correction (eq. 24 with {KF}'s ΔL_dyn)", md["corrected_rmse"]],
            ],
            [None, ".4f"],
        ),
    }
    values = {
        "rmse_kf_on_bottom_m_per_h": onb["kalman_filter"],
        "rmse_raw_1s_on_bottom_m_per_h": onb["raw_differentiation_1s"],
        "rmse_kf_all_m_per_h": allp["kalman_filter"],
        "md_error_uncorrected_m": md["uncorrected_rmse"],
        "md_error_static_m": md["static_only_rmse"],
        "md_error_full_m": md["corrected_rmse"],
    }
    formats = {
        "rmse_kf_on_bottom_m_per_h": ".1f",
        "rmse_raw_1s_on_bottom_m_per_h": ".1f",
        "rmse_kf_all_m_per_h": ".1f",
        "md_error_uncorrected_m": ".2f",
        "md_error_static_m": ".4f",
        "md_error_full_m": ".4f",
    }
    return {"values": values, "formats": formats, "tables": tables}


def _deviated(s: dict[str, Any]) -> dict[str, Any]:
    rows = [
        [h["wob_setpoint_kn"], h["wob_true_kn"], h["corrected_error_pct"], h["naive_error_pct"],
         h["naive_autodriller_wob_true_kn"]]
        for h in s["wob_per_hold"]
    ]  # fmt: skip
    e = s["estimator"]
    est_rows = [
        [label, e[k]["rop_rmse_m_per_h"], 100.0 * e[k]["dl_dyn_error_rms_m"], e[k]["stick_slip_index_mean"]]
        for k, label in (("lumped", "lumped string (vertical, the paper's)"), ("distributed_corrected", "distributed string (J-well)"))
    ]  # fmt: skip
    tables = {
        "wob": table(
            ["WOB setpoint [kN]", "true WOB [kN]", "corrected − true [%]", "naive − true [%]",
             "true WOB, autodriller on the naive WOB [kN]"],
            rows,
            [".0f", ".1f", "+.2f", "+.1f", ".0f"],
        ),
        "estimator": table(
            ["string", f"{KF} ROP RMSE [m/h]", "ΔL_dyn error RMS [cm]", "mean stick-slip index"],
            est_rows,
            [None, ".1f", ".1f", ".2f"],
        ),
    }  # fmt: skip
    return {"values": {}, "formats": {}, "tables": tables}


def _scenarios(s: dict[str, Any]) -> dict[str, Any]:
    from drill_env.reproduce.scenarios import results_parts

    return results_parts(s)


BUILDERS: dict[str, Callable[[dict[str, Any]], dict[str, Any]]] = {
    "case1": _case1,
    "case2": _case2,
    "deviated": _deviated,
    "scenarios": _scenarios,
}


def publish(case: str, summary: dict[str, Any], path: str | Path, command: str) -> Path:
    """Write the result file of ``case`` from its summary."""
    parts = BUILDERS[case](summary)
    return record(path, name=case, command=command, method="deterministic", **parts)
