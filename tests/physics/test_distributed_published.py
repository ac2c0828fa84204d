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
    """The pulse arrivals to 1e-9. The stick-slip columns (period and peak bit speed of the limit cycle after 20 s of
    the Inclined_BHA run) are a long nonlinear integration: the same code on two x86-64 machines (AVX2 vs AVX-512
    hosts, numba compiling for the host) gave 3.876 / 3.903 s and 89.89 / 89.43 rpm, 0.7 % and 0.5 % apart; they
    are compared at 2 % (machine-dependent in the last digits; the table's dt column spans 3.876-3.915 s and
    89.2-93.6 rpm)."""
    want = _rows_by_key(load("distributed_convergence")["tables"]["dt"])[2.0]
    got = bench.dt_rows((2e-3,))[0]
    assert got[:3] == pytest.approx(want[:3], rel=1e-9, abs=1e-9)
    assert got[3:] == pytest.approx(want[3:], rel=2e-2)
