"""docs/results/physics_items.json (docs/physics.md §D.1, §D.4, §D.6) holds what benchmarks/bench_physics_items.py
computes now: the element split at survey stations, the hydraulics against the exact annulus, the damping's steady
load before and after."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from drill_env.published import load

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_physics_items.py"


@pytest.fixture(scope="module")
def bench():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("bench_physics_items", BENCH)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_published_physics_items_equal_a_recompute(bench) -> None:  # type: ignore[no-untyped-def]
    pub = load("physics_items")
    assert pub["tables"]["split"]["rows"] == [
        pytest.approx(r, rel=1e-9, abs=1e-12) for r in bench.split_rows()
    ]
    rows, cont = bench.hydraulics_rows()
    for got, want in zip(rows, pub["tables"]["hydraulics"]["rows"], strict=True):
        assert got[0] == want[0] and got[1:] == pytest.approx(want[1:], rel=1e-7)
    vals = {**cont, **bench.damping_values()}
    for k, v in vals.items():
        assert pub["values"][k] == pytest.approx(v, rel=1e-7, abs=1e-9), k
    # the claims of the page: the split halves the error at 30 m, the new gradient is within 1 % where the old one
    # was tens of per cent off, the damping no longer loads the steady state
    s30 = pub["tables"]["split"]["rows"][0]
    assert abs(s30[3]) < 0.5 * abs(s30[2])
    assert all(r[4] < 1.0 < 30.0 < r[3] for r in rows)
    assert abs(vals["trip_hook_error_after_pct"]) < 0.01 < 1.0 < vals["trip_hook_error_before_pct"]
