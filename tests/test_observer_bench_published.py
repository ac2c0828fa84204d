"""The open-loop observer benchmark's published tables (docs/results/observer_benchmark.json, shown in
docs/observer-benchmarks.md) are what the code computes now: the leaderboard's RMSE cells are the means of the
published per-seed cells, and a few per-seed cells are recomputed here (each is one observer on one seeded data
set; the whole run: ``drill-env benchmark-observers --out DIR --results docs/results/observer_benchmark.json``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drill_env.published import load

RES = "observer_benchmark"


@pytest.fixture(scope="module")
def published():
    return load(RES)


def test_leaderboard_is_the_mean_of_the_cells(published):
    cells = published["tables"]["cells"]["rows"]
    lb = published["tables"]["leaderboard"]
    scen = lb["columns"][1:-2]
    for row in lb["rows"]:
        name = row[0].strip("`").replace(" (offline)", "")
        for s, v in zip(scen, row[1:-2], strict=True):
            vals = [c[3] for c in cells if c[0] == s and c[2] == name and c[3] is not None]
            if v is None:
                continue
            assert v == pytest.approx(float(np.mean(vals)), rel=1e-9), (name, s)


@pytest.mark.parametrize("k", [0, 1, 2])
def test_published_cells_equal_a_recompute(published, k):
    from drill_env.observer_bench.runner import _task

    cells = published["tables"]["cells"]["rows"]
    rng = np.random.default_rng(k)
    # a cheap observer on a random data set; the expensive (pf, ukf) are covered by the golden quick table
    cheap = [
        c for c in cells if c[2] in ("kf_paper", "kf_tuned", "alpha_beta", "raw_diff_md") and c[3] is not None
    ]
    scenario, seed, observer, want = cheap[int(rng.integers(len(cheap)))]
    got = _task(scenario, int(seed), (observer,), False, False)[0]["rop_rmse_m_per_h"]
    assert not math.isnan(got)
    assert got == pytest.approx(want, rel=1e-9), (scenario, seed, observer)
