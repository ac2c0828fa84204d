"""The closed-loop benchmark's published numbers (``drill-env benchmark-closed-loop … --results FILE.json``).

Everything is rebuilt from the run's per-episode table (``runs.csv``, full precision) and ``config.json`` with the
benchmark's own :func:`~drill_env.observer_bench.closed_loop.aggregate` and
:func:`~drill_env.observer_bench.closed_loop.overall`, so the leaderboard a reader sees is the mean over the
published episodes by construction; a test recomputes the tables from the published ``cells`` and a few episodes
from scratch. The episode metrics are deterministic (seeded physics, sensing and observers); the env-steps/s
column of a run is a timing and is left out, so the file's method is ``deterministic``.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from drill_env.observer_bench.closed_loop import METRICS, ORACLE, aggregate, overall
from drill_env.published import record, table

__all__ = ["CELL_METRICS", "publish_closed_loop", "read_runs", "tables_from_rows"]

#: the per-episode metrics published (every metric but the timing)
CELL_METRICS = tuple(m for m in METRICS if m != "env_steps_per_s")


def read_runs(path: Path) -> list[dict[str, Any]]:
    """``runs.csv`` of a finished run as rows of numbers (the seed an int)."""
    with path.open(newline="", encoding="utf-8") as f:
        raw = list(csv.DictReader(f))
    rows = []
    for r in raw:
        row: dict[str, Any] = {k: r[k] for k in ("scenario", "controller", "observer")}
        row["seed"] = int(r["seed"])
        row.update({m: float(r[m]) for m in METRICS})
        rows.append(row)
    return rows


def _ci(m: float, lo: float, hi: float) -> str:
    if not math.isfinite(m):
        return "–"
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return f"{m:+.1f}"
    return f"{m:+.1f} [{lo:+.1f}, {hi:+.1f}]"


def _num(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def _bounds(r: dict[str, Any]) -> str:
    b, n = r["reference_bounds"], int(r["n_seeds"])
    if not math.isfinite(b):
        return "–"
    k = int(round((1.0 - b) * n))
    return "✓" if k == 0 else f"✗ {k}/{n}"


def _leaderboard(agg: Sequence[dict[str, Any]], scenario: str) -> dict[str, Any]:
    vpe = "value_of_perfect_estimation_m_per_h"
    key = "regret_vs_kf_paper_m_per_h"
    rows = []
    for r in agg:
        if r["scenario"] != scenario:
            continue
        tag = f" {r['vs_kf_paper']}" if r["vs_kf_paper"] in ("worse", "better") else ""
        rows.append([
            r["controller"], f"`{r['observer']}`", r["footage_rate_m_per_h"], _bounds(r),
            _ci(r["regret_m_per_h"], r["regret_ci_low_m_per_h"], r["regret_ci_high_m_per_h"]),
            _ci(r[vpe], r[f"{vpe}_ci_low"], r[f"{vpe}_ci_high"]),
            _ci(r[key], r[f"{key}_ci_low"], r[f"{key}_ci_high"]) + tag,
            _num(r["rop_rmse_m_per_h"]), 100.0 * r["stick_slip_time_frac"],
        ])  # fmt: skip
    return table(
        ["controller", "observer", "footage [m/h]", "reference bounds", "regret [m/h] (95 % CI)",
         "VPE [m/h] (95 % CI)", "Δ vs kf_paper [m/h] (95 % CI)", "ROP RMSE [m/h]", "stick-slip [%]"],
        rows, [None, None, ".1f", None, None, None, None, "sig3", ".0f"],
    )  # fmt: skip


def _overall(ov: Sequence[dict[str, Any]]) -> dict[str, Any]:
    rows = [
        [f"`{r['observer']}`", _num(r["mean_footage_rank"]), _num(r["mean_rmse_rank"]),
         _num(r["open_loop_rmse_rank"]), _num(r["mean_regret_m_per_h"]), _num(r["mean_footage_rate_m_per_h"]),
         _num(r["median_rop_rmse_m_per_h"]),
         f"{r['groups_worse_than_kf_paper']} / {r['groups_better_than_kf_paper']} of {r['groups']}"]
        for r in ov
    ]  # fmt: skip
    return table(
        ["observer", "footage rank", "closed-loop RMSE rank", "open-loop RMSE rank", "mean regret [m/h]",
         "mean footage [m/h]", "median ROP RMSE [m/h]", "worse / better than kf_paper"],
        rows, [None, ".2f", ".2f", ".2f", ".1f", ".1f", "sig3", None],
    )  # fmt: skip


def tables_from_rows(
    rows: Sequence[dict[str, Any]], config: dict[str, Any]
) -> tuple[dict[str, dict[str, Any]], dict[str, Any]]:
    """The published tables and values of a run, from its per-episode rows (``runs.csv``) and ``config.json``."""
    from drill_env.observer_bench.closed_loop_report import negative_regrets, summary_paragraph

    agg = aggregate(rows, intervals=not config["quick"])
    ov = overall(agg, config)
    scen = list(dict.fromkeys(r["scenario"] for r in agg))
    tables = {"overall": _overall(ov), **{f"leaderboard_{s}": _leaderboard(agg, s) for s in scen}}
    tables["cells"] = table(
        ["scenario", "controller", "observer", "seed", *CELL_METRICS],
        [[r["scenario"], r["controller"], r["observer"], int(r["seed"]), *(_num(r[m]) for m in CELL_METRICS)]
         for r in rows],
    )  # fmt: skip
    values: dict[str, Any] = {
        "n_seeds": len(config["seeds"]),
        "n_episodes": len(rows),
        "n_oracle_episodes": sum(r["controller"] == ORACLE for r in rows),
        "n_scenarios": len(scen),
        "n_controllers": len({r["controller"] for r in rows} - {ORACLE}),
        "n_observers": len({r["observer"] for r in rows if r["controller"] != ORACLE}),
        "episode_s": float(max(r["episode_s"] for r in rows)),
        # --duration of the run (0 or None: each scenario's own duration), to re-run a published episode
        "duration_arg_s": float(config.get("duration_s") or 0.0),
        "n_negative_regret_rows": len(negative_regrets(agg)),
        "summary": summary_paragraph(agg, ov, config),
    }
    bounds = [r["reference_bounds"] for r in agg if math.isfinite(r["reference_bounds"])]
    values["reference_bounds_frac"] = float(sum(bounds) / len(bounds)) if bounds else math.nan
    for s in scen:  # the figure: acting on raw ROP vs the paper's KF, rop_seeker
        for o in ("raw", "kf_paper"):
            r = next(
                (a for a in agg if (a["scenario"], a["controller"], a["observer"]) == (s, "rop_seeker", o)),
                None,
            )
            if r is not None:
                values[f"regret_{s}_rop_seeker_{o}"] = _ci(
                    r["regret_m_per_h"], r["regret_ci_low_m_per_h"], r["regret_ci_high_m_per_h"]
                )
                values[f"vpe_{s}_rop_seeker_{o}"] = _ci(
                    r["value_of_perfect_estimation_m_per_h"],
                    r["value_of_perfect_estimation_m_per_h_ci_low"],
                    r["value_of_perfect_estimation_m_per_h_ci_high"],
                )
    return tables, values


def publish_closed_loop(out_dir: str | Path, path: str | Path, command: str) -> Path:
    """Write the result file from a finished run's ``runs.csv`` and ``config.json`` in ``out_dir``."""
    out = Path(out_dir)
    rows = read_runs(out / "runs.csv")
    config = json.loads((out / "config.json").read_text(encoding="utf-8"))
    tables, values = tables_from_rows(rows, config)
    return record(
        path, name=Path(path).stem, command=command, method="deterministic",
        notes="episode metrics are deterministic (seeded); the run's env-steps/s timing is not published",
        values=values, formats={"reference_bounds_frac": ".3f", "episode_s": ",.0f"}, tables=tables,
    )  # fmt: skip
