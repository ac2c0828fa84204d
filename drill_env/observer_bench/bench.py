"""The benchmark run behind ``drill-env benchmark-observers``: matrix, tables, summary paragraph, figures."""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from drill_env.atomicio import write_text
from drill_env.cellstore import CellStore
from drill_env.observer_bench.report import aggregate, overall, summary_paragraph, write_figures, write_tables
from drill_env.observer_bench.runner import TraceSpec, run_matrix
from drill_env.observer_bench.scenarios import SCENARIOS, scenario_names
from drill_env.observer_bench.tuning import TRAIN_SEEDS

__all__ = ["DEFAULT_SEEDS", "benchmark_observers"]

DEFAULT_SEEDS = 3  # full run; --quick uses one


def benchmark_observers(
    out_dir: str | Path,
    *,
    quick: bool = False,
    workers: int | None = None,
    n_seeds: int | None = None,
    scenarios: Sequence[str] | None = None,
    observers: Sequence[str] | None = None,
    figures: bool = True,
    progress: bool = True,
    ray: str | None = None,
    reuse_cells: bool = True,
) -> dict:
    """Run the observer × scenario × seed matrix and write ``leaderboard.{csv,md}``,
    ``leaderboard_overall.csv``, ``runs.csv``, ``summary.md``, ``config.json`` and the figures into
    ``out_dir``; returns the config with the overall leaderboard.

    Seeds are 0 … n_seeds − 1 (default 3, quick 1); the tuning seeds (1000+) are never used here. ``ray``
    (``"local"`` or a cluster address) runs the tasks as Ray tasks instead of the process pool.

    Every finished (scenario, seed, observer group) task is stored in ``out_dir/cells`` as it finishes; run again
    (after a kill), only the missing tasks are computed and the tables equal an uninterrupted run's (the
    ``cost_us_per_step`` timings of reused tasks are those measured when they ran). ``reuse_cells=False``
    recomputes every task.
    """
    n = (1 if quick else DEFAULT_SEEDS) if n_seeds is None else int(n_seeds)
    if n < 1 or n > 100:
        raise ValueError(f"n_seeds must be in [1, 100], got {n_seeds!r}")
    seeds = list(range(n))
    assert not set(seeds) & set(TRAIN_SEEDS)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    store = CellStore(out / "cells", salt="observer_bench", reuse=reuse_cells)
    rows = run_matrix(
        scenarios=scenarios,
        observers=observers,
        seeds=seeds,
        quick=quick,
        workers=workers,
        progress=progress,
        traces=TraceSpec() if figures else None,
        ray=ray,
        store=store,
    )
    elapsed = time.perf_counter() - t0
    if store.reused:
        print(f"benchmark-observers: {store.summary(store.reused + store.computed)}", file=sys.stderr)
    agg = aggregate(rows)
    ov = overall(agg)
    scen = list(dict.fromkeys(r["scenario"] for r in agg))
    config = {
        "quick": bool(quick),
        "seeds": seeds,
        "train_seeds": list(TRAIN_SEEDS),
        "scenarios": {
            s: {
                "description": SCENARIOS[s].description,
                "duration_s": SCENARIOS[s].quick_duration_s if quick else SCENARIOS[s].duration_s,
                "sample_s": SCENARIOS[s].sample_s,
                "settle_s": SCENARIOS[s].settle_s,
            }
            for s in (scen or scenario_names())
        },
        "observers": [r["observer"] for r in ov],
        "workers": workers,
        "ray": ray,
        "elapsed_s": elapsed,
    }
    write_tables(out, rows, agg, ov, config)
    text = summary_paragraph(agg, ov, config)
    write_text(out / "summary.md", text + "\n")
    config["figures"] = write_figures(out, rows, agg, ov) if figures else []
    write_text(out / "config.json", json.dumps(config, indent=2))
    return {**config, "overall": ov, "summary": text}
