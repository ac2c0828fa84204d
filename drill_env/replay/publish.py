"""The replay table of docs/real-logs.md: the paper's KF on real logs against their depth progress.

``python -m drill_env.replay.publish [--data DIR] --results docs/results/replay_logs.json`` replays the full
SPE DSATS ``pdc_sample1`` log and the Volve F-9 A 30 s CSV (not shipped: ``DIR`` is the folder of the public
data, default ``$DRILL_ENV_DATA``) and the shipped ``pdc_sample1`` excerpt with the default options, and records
per log: samples, on-bottom fraction, the duration-weighted KF ROP over on-bottom segments ≥ 10 min divided by the
depth progress over the same segments, and the median per-segment relative difference
(:func:`drill_env.replay.segments.agreement`). ``tests/test_replay.py`` compares these with a fresh replay.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path
from typing import Any

__all__ = ["LOGS", "main", "replay_row"]

# (label, file relative to the data folder or "shipped:NAME", mapping, rig-state source)
LOGS: tuple[tuple[str, str, str], ...] = (
    ("SPE DSATS `pdc_sample1` (1 Hz, WITS codes)", "pdc_sample1/SampleData1.csv", "pdc_sample1"),
    ("Volve F-9 A 2009 (30 s, rules)", "volve_f9a/F-9A_time_30s.csv", "volve_f9a_time_30s"),
    (
        "the shipped excerpt `pdc_sample1` (`drill-env data pdc_sample1`)",
        "shipped:pdc_sample1",
        "pdc_sample1",
    ),
)


def _path(rel: str, data_dir: Path | None) -> Path | None:
    if rel.startswith("shipped:"):
        import drill_env.data

        return Path(drill_env.data.path(rel.split(":", 1)[1]))
    if data_dir is None:
        return None
    p = data_dir / rel
    return p if p.is_file() else None


def replay_row(path: Path, mapping: str) -> dict[str, Any]:
    """Samples, on-bottom fraction and the ≥ 10 min agreement of one log replayed with the default options."""
    from drill_env.replay import replay

    with tempfile.TemporaryDirectory() as tmp:
        s = replay(path, mapping, tmp, figure=False).summary
    a = s["agreement"]
    return {
        "n_samples": int(s["n_samples"]),
        "on_bottom_pct": 100.0 * float(s["on_bottom_fraction"]),
        "n_segments_10min": int(a["n_segments"]),
        "ratio_est_to_progress": float(a["ratio_est_to_progress"]),
        "median_rel_diff_pct": 100.0 * float(a["median_rel_diff"]),
        "ratio_log_to_progress": a.get("ratio_log_to_progress"),  # None: the log has no ROP channel
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m drill_env.replay.publish", description=__doc__.splitlines()[0]
    )
    p.add_argument("--data", type=Path, default=os.environ.get("DRILL_ENV_DATA"),
                   help="folder of the public real data (pdc_sample1/, volve_f9a/); default $DRILL_ENV_DATA")  # fmt: skip
    p.add_argument("--results", type=Path, default=Path("docs/results/replay_logs.json"))
    args = p.parse_args(argv)
    from drill_env.published import record, table

    data_dir = Path(args.data).expanduser().resolve() if args.data else None
    rows, values = [], {}
    for label, rel, mapping in LOGS:
        path = _path(rel, data_dir)
        if path is None:
            p.error(f"--data: {rel} not found under {data_dir} (the full logs are public, not shipped)")
        r = replay_row(path, mapping)
        key = rel.replace("shipped:", "shipped_").split("/")[0]
        values.update({f"{key}_{k}": v for k, v in r.items() if v is not None})
        rows.append([label, r["n_samples"], r["on_bottom_pct"], r["n_segments_10min"], r["ratio_est_to_progress"],
                     r["median_rel_diff_pct"], r["ratio_log_to_progress"]])  # fmt: skip
        print(f"{label}: {r}")
    cols = ["log", "samples", "on bottom [%]", "segments ≥ 10 min", "KF ROP / depth-progress ROP",
            "median per-segment difference [%]", "log's own ROP / depth progress"]  # fmt: skip
    record(
        args.results,
        name="replay_logs",
        command="python -m drill_env.replay.publish --data DIR --results docs/results/replay_logs.json",
        method="deterministic",
        values=values,
        tables={"replay": table(cols, rows, [None, ",.0f", ".1f", ".0f", ".3f", ".1f", ".3f"])},
        notes="default replay options (Q scaled by the log's period / 0.01 s); —: the log has no ROP channel",
    )
    print(f"wrote {args.results}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
