"""The distributed string's published convergence tables (docs/results/distributed_convergence.json, shown in
docs/model.md) are what the code computes now: a few rows recomputed (the whole table:
``python benchmarks/bench_distributed.py --tables --no-speed --results docs/results/distributed_convergence.json``)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from drill_env.published import load

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def bench():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import bench_distributed

    return bench_distributed


def _rows_by_key(t):
    return {round(r[0], 6): r for r in t["rows"]}


@pytest.mark.parametrize("ds", [200.0, 30.0])
def test_element_length_rows_equal_a_recompute(bench, ds):
    want = _rows_by_key(load("distributed_convergence")["tables"]["element_length"])[ds]
    got = bench.element_rows((ds,))[0]
    assert got == pytest.approx(want, rel=1e-9, abs=1e-9)


def test_dt_row_equals_a_recompute(bench):
    want = _rows_by_key(load("distributed_convergence")["tables"]["dt"])[2.0]
    got = bench.dt_rows((2e-3,))[0]
    assert got == pytest.approx(want, rel=1e-9, abs=1e-9)
