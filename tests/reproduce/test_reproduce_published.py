"""The reproductions' published numbers (docs/results/case1|case2|deviated.json) are what the code computes now.

case1 and case2 are compared with the golden recordings (which tests/test_golden.py compares with the code to
1e-12); the deviated reproduction is recomputed (about 10 s).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from drill_env.published import load
from drill_env.reproduce.publish import BUILDERS

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = ROOT / "tests" / "data" / "golden"


def _unflatten(npz: Path, texts: Path) -> dict:
    """A golden recording back into the summary's nesting ("a/b" keys)."""
    out: dict = {}
    data = np.load(npz)
    for k in data.files:
        d = out
        *parents, leaf = k.split("/")
        for p in parents:
            d = d.setdefault(p, {})
        d[leaf] = float(data[k][0]) if data[k].size == 1 else data[k]
    return out


def _assert_same(want: dict, got: dict, rtol: float) -> None:
    assert set(want["values"]) == set(got["values"])
    for k, v in want["values"].items():
        assert got["values"][k] == pytest.approx(v, rel=rtol, abs=1e-12), k
    assert set(want["tables"]) == set(got["tables"])
    for name, t in want["tables"].items():
        g = got["tables"][name]
        assert t["columns"] == g["columns"] and len(t["rows"]) == len(g["rows"]), name
        for rw, rg in zip(t["rows"], g["rows"], strict=True):
            for a, b in zip(rw, rg, strict=True):
                if a is None or b is None:
                    assert a is b, (name, rw)
                elif isinstance(a, (int, float)) and not isinstance(a, bool):
                    assert b == pytest.approx(a, rel=rtol, abs=1e-12), (name, rw)
                else:
                    assert a == b, (name, rw)


@pytest.mark.parametrize("case", ["case1", "case2"])
def test_published_case_equals_the_golden_recording(case, tmp_path):
    summary = _unflatten(GOLDEN / f"reproduce_{case}.npz", GOLDEN / f"reproduce_{case}.json")
    if (
        case == "case1"
    ):  # the published case1 includes the distributed string (not in the golden): recompute it
        from drill_env.reproduce import case1

        summary["distributed"] = json.loads(json.dumps(case1.run_distributed(tmp_path), default=float))
    want = BUILDERS[case](summary)
    got = load(case)
    assert got["method"] == "deterministic"
    _assert_same(want, got, rtol=1e-9)


def test_published_deviated_equals_a_recompute(tmp_path):
    from drill_env.reproduce import deviated

    summary = json.loads(json.dumps(deviated.run(tmp_path, seed=0, progress=False), default=float))
    _assert_same(BUILDERS["deviated"](summary), load("deviated"), rtol=1e-9)


def test_the_comparison_can_fail():
    got = load("case2")
    bad = json.loads(json.dumps(got))
    bad["values"]["rmse_kf_on_bottom_m_per_h"] *= 1 + 1e-6
    with pytest.raises(AssertionError):
        _assert_same(got, bad, rtol=1e-9)


def test_published_scenarios_equal_a_recompute():
    from drill_env.reproduce import scenarios

    summary = json.loads(json.dumps(scenarios.run(None, progress=False), default=float))
    _assert_same(BUILDERS["scenarios"](summary), load("scenarios"), rtol=1e-9)
