"""The closed-loop benchmark's published tables (docs/results/closed_loop.json, shown in
docs/observer-benchmarks.md) are what the code computes now: the leaderboards, the overall ranking and the summary
are rebuilt here from the published per-episode cells with the benchmark's own aggregation, and a few episodes are
re-run from scratch (the whole run: ``drill-env benchmark-closed-loop --workers 2 --out DIR --results
docs/results/closed_loop.json``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drill_env.observer_bench.closed_loop_publish import CELL_METRICS, tables_from_rows
from drill_env.published import load

RES = "closed_loop"


@pytest.fixture(scope="module")
def published():
    return load(RES)


def _rows(published) -> list[dict]:  # type: ignore[no-untyped-def]
    t = published["tables"]["cells"]
    rows = []
    for r in t["rows"]:
        row = dict(zip(t["columns"], r, strict=True))
        for m in CELL_METRICS:
            row[m] = math.nan if row[m] is None else float(row[m])
        row["env_steps_per_s"] = math.nan  # a timing: not published
        rows.append(row)
    return rows


def test_the_published_run_is_a_full_one(published) -> None:  # type: ignore[no-untyped-def]
    v = published["values"]
    assert v["n_seeds"] >= 8 and v["n_scenarios"] >= 4
    assert v["n_episodes"] == len(published["tables"]["cells"]["rows"])
    assert "Quick run" not in v["summary"]


def test_tables_are_the_aggregate_of_the_published_episodes(published) -> None:  # type: ignore[no-untyped-def]
    rows = _rows(published)
    config = {"seeds": sorted({int(r["seed"]) for r in rows}), "quick": False,
              "duration_s": published["values"]["duration_arg_s"]}  # fmt: skip
    tables, values = tables_from_rows(rows, config)
    for key, t in tables.items():
        if key == "cells":
            continue
        assert t["columns"] == published["tables"][key]["columns"], key
        for got, want in zip(t["rows"], published["tables"][key]["rows"], strict=True):
            for g, w in zip(got, want, strict=True):
                if isinstance(w, float):
                    assert g == pytest.approx(w, rel=1e-9), (key, want)
                else:
                    assert g == w, (key, want)
    for k, want in published["values"].items():
        got = values[k]
        assert (got == pytest.approx(want, rel=1e-9)) if isinstance(want, float) else got == want, k


@pytest.mark.parametrize("k", [0, 1])
def test_published_episodes_equal_a_rerun(published, k: int) -> None:  # type: ignore[no-untyped-def]
    from drill_env.envs.config import get_scenario
    from drill_env.observer_bench.closed_loop import Cell, run_cell

    rows = _rows(published)
    # a cheap observer's episode, drawn at random (the oracle's planning and the UKF are covered by the goldens)
    cheap = [r for r in rows if r["observer"] in ("kf_paper", "raw", "truth", "alpha_beta", "measured")
             and r["controller"] != "oracle"]  # fmt: skip
    r = cheap[int(np.random.default_rng(k).integers(len(cheap)))]
    duration = published["values"]["duration_arg_s"] or get_scenario(r["scenario"]).duration_s
    got = run_cell(Cell(r["scenario"], r["controller"], r["observer"], int(r["seed"]), duration))
    for m in CELL_METRICS:
        if math.isnan(r[m]):
            assert math.isnan(got[m]), m
        else:
            assert got[m] == pytest.approx(r[m], rel=1e-9, abs=1e-12), (m, r)
