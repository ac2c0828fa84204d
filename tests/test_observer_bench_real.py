"""Observer leaderboard on real logs (drill_env.observer_bench.real) on a synthetic log with a known ROP."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pint", reason="drill_env.io needs pint (pip install drill_env[logs])")

from drill_env.observer_bench.real import LEADERBOARD_COLUMNS, benchmark_real, causal_observers

ROPS = (20.0, 45.0, 12.0)  # [m/h]


def _log(tmp_path: Path) -> tuple[Path, dict]:
    rng = np.random.default_rng(0)
    lines = ["T,BITD,HOLED,WOB"]
    now, hole = 0.0, 1500.0
    for r in ROPS:
        for phase, dur in (("drill", 1800.0), ("conn", 600.0)):
            end = now + dur
            while now < end:
                if phase == "drill":
                    hole += r / 3600 * 5.0
                    bit, w = hole, 80.0
                else:
                    bit, w = hole - 5.0, 0.0
                lines.append(
                    f"{now:.1f},{bit + rng.normal(0, 0.005):.4f},{hole:.4f},{w + rng.normal(0, 2):.2f}"
                )
                now += 5.0
    p = tmp_path / "log.csv"
    p.write_text("\n".join(lines) + "\n")
    m = {
        "time": {"column": "T", "unit": "s"},
        "channels": {
            "bit_depth": {"column": "BITD", "unit": "m"},
            "hole_depth": {"column": "HOLED", "unit": "m"},
            "wob": {"column": "WOB", "unit": "kN"},
        },
    }
    return p, m


def test_causal_observers_exclude_the_smoother() -> None:
    names = causal_observers()
    assert names[0] == "kf" and "kf_paper" in names and "rts" not in names


def test_real_leaderboard_on_a_known_rop(tmp_path: Path) -> None:
    p, m = _log(tmp_path)
    res = benchmark_real(
        [(p, m)], tmp_path / "out", observers=["kf", "raw_diff_md", "alpha_beta"], figure=True
    )
    board = res["leaderboard"]
    assert [r["rank"] for r in board] == [1, 2, 3]
    for r in board:
        assert r["n_segments"] == 3 and r["duration_s"] > 5000
        assert r["mae_m_per_h"] < 1.5 and abs(r["bias_m_per_h"]) < 1.5
        assert r["corr_60s"] > 0.9 and 0.0 <= r["lag_s"] <= 300.0
    maes = [r["mae_m_per_h"] for r in board]
    assert maes == sorted(maes)
    segs = res["segments"]
    assert len(segs) == 9
    for s in segs:
        assert s["truth_m_per_h"] == pytest.approx(ROPS[s["segment"]], rel=0.02)
    with open(res["files"]["leaderboard_csv"], newline="") as fh:
        assert tuple(csv.DictReader(fh).fieldnames or ()) == LEADERBOARD_COLUMNS
    assert "| log | rank | observer |" in Path(res["files"]["leaderboard_md"]).read_text()
    assert Path(res["files"]["figure_png"]).stat().st_size > 10_000
    json.loads(Path(res["files"]["summary_json"]).read_text())
