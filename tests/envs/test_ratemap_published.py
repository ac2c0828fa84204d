"""The published rate map (docs/results/rate_map.json, shown in docs/envs.md) is what the code computes now: the
optimum is the argmax of the published grid, not a corner, and the optimum's and the best corner's cells are
recomputed here (each cell is its own seeded env, so a cell can be rerun alone)."""

from __future__ import annotations

import numpy as np
import pytest

from drill_env.envs.config import DrillingEnvConfig, get_scenario
from drill_env.envs.ratemap import _simulate
from drill_env.published import load


def _cell(cfg, sc, wob_kn, rpm, k, seeds):
    keys = [(s, k) for s in seeds]
    r = _simulate((cfg, sc, np.full(len(keys), wob_kn * 1e3), np.full(len(keys), rpm), keys, False))
    return float(np.mean(r["depth"] / (sc.duration_s / 3600.0)))


def test_published_rate_map_equals_a_recompute():
    d = load("rate_map")
    v, t = d["values"], d["tables"]["footage"]
    rpm = [float(c) for c in t["columns"][1:]]
    wob = [r[0] for r in t["rows"]]
    grid = np.array([r[1:] for r in t["rows"]])
    i, j = np.unravel_index(int(np.argmax(grid)), grid.shape)
    assert (wob[i], rpm[j]) == pytest.approx((v["best_wob_kn"], v["best_rpm"]))
    assert not v["best_at_corner"] and 0 < i < len(wob) - 1 and 0 < j < len(rpm) - 1
    cfg = DrillingEnvConfig()
    sc = get_scenario("default")
    seeds = tuple(int(s) for s in v["seeds"].split())
    n_rpm = len(rpm)
    assert _cell(cfg, sc, wob[i], rpm[j], i * n_rpm + j, seeds) == pytest.approx(
        v["best_footage_m_per_h"], rel=1e-9
    )
    ci, cj = wob.index(v["corner_wob_kn"]), rpm.index(v["corner_rpm"])
    assert _cell(cfg, sc, wob[ci], rpm[cj], ci * n_rpm + cj, seeds) == pytest.approx(
        v["corner_footage_m_per_h"], rel=1e-9
    )
    assert v["corner_footage_m_per_h"] < 0.8 * v["best_footage_m_per_h"]
