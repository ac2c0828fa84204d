"""The open-loop observer benchmark's published numbers (``drill-env benchmark-observers --results FILE.json``):
the leaderboard (ROP RMSE per scenario, the overall ratio, the cost per sample) and every (scenario, seed,
observer) cell's RMSE, from which a test recomputes a few cells. RMSEs are deterministic; the cost column is a
timing (CPU time per sample, this machine), so the file's method is ``mixed``."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from drill_env.published import record, table


def _read(path: Path) -> list[dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def _num(text: str) -> float | None:
    v = float(text)
    return None if math.isnan(v) else v


def publish_open_loop(out_dir: str | Path, path: str | Path, command: str) -> Path:
    """Write the result file from a finished run's ``leaderboard.csv``, ``leaderboard_overall.csv`` and
    ``runs.csv`` in ``out_dir``."""
    out = Path(out_dir)
    agg = _read(out / "leaderboard.csv")
    ov = _read(out / "leaderboard_overall.csv")
    runs = _read(out / "runs.csv")
    scen = list(dict.fromkeys(r["scenario"] for r in agg))
    rmse = {(r["observer"], r["scenario"]): _num(r["rop_rmse_m_per_h"]) for r in agg}
    rows: list[list[Any]] = []
    for o in ov:
        name = o["observer"] + (" (offline)" if o["offline"] == "True" else "")
        rows.append([f"`{name}`", *(rmse.get((o["observer"], s)) for s in scen),
                     float(o["rmse_ratio_geomean"]), _num(o["median_cost_us_per_step"])])  # fmt: skip
    fmts: list[str | None] = [None, *(["sig3"] * len(scen)), ".2f", ".1f"]
    leaderboard = table(["observer", *scen, "overall ratio", "cost [µs/sample]"], rows, fmts)
    cells = table(
        ["scenario", "seed", "observer", "rop_rmse_m_per_h"],
        [[r["scenario"], int(r["seed"]), r["observer"], _num(r["rop_rmse_m_per_h"])] for r in runs],
    )
    seeds = sorted({int(r["seed"]) for r in runs})
    best = min((o for o in ov if o["offline"] != "True"), key=lambda o: float(o["rmse_ratio_geomean"]))
    kf = next((o for o in ov if o["observer"] == "kf_paper"), None)
    values: dict[str, Any] = {
        "n_seeds": len(seeds),
        "n_scenarios": len(scen),
        "n_observers": len(ov),
        "best_causal": best["observer"],
        "best_causal_ratio": float(best["rmse_ratio_geomean"]),
    }
    if kf is not None:
        values["kf_paper_ratio"] = float(kf["rmse_ratio_geomean"])
    fmt_extra = {}
    for o in ov:  # per observer: the overall ratio, the median depth error and NEES
        n = o["observer"]
        values[f"ratio_{n}"] = float(o["rmse_ratio_geomean"])
        values[f"depth_mm_{n}"] = 1e3 * float(o["median_depth_rmse_m"])
        values[f"nees_{n}"] = _num(o["median_nees"])
        fmt_extra.update({f"ratio_{n}": ".2f", f"depth_mm_{n}": ".1f", f"nees_{n}": ".2g"})
    return record(
        path, name=Path(path).stem, command=command, method="mixed",
        notes="RMSE columns are deterministic; the cost column is CPU time per sample on this machine",
        values=values, formats={"best_causal_ratio": ".2f", **({"kf_paper_ratio": ".2f"} if kf else {}), **fmt_extra},
        tables={"leaderboard": leaderboard, "cells": cells},
    )  # fmt: skip
