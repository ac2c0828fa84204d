"""``training/RESULTS.md``, the report of ``python -m training.benchmark --suite v1``, against the records it was
written from (``training/RESULTS.json``, written beside it by the same command): every score, interval and
budget recomputed from the runs' evaluation returns and CPU times, the learning-curve table from the stored
curves, and the report's text rendered again from them, character for character. (Retraining a run is not
done here: that is the suite's slow whole-path test at a tiny budget.)"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from drill_env.suite import task, tasks

ROOT = Path(__file__).resolve().parents[2]
MD, JS = ROOT / "training" / "RESULTS.md", ROOT / "training" / "RESULTS.json"


def _stored() -> dict:
    return json.loads(JS.read_text())


def _mismatches(a: object, b: object, where: str = "") -> list[str]:
    """Where the nested structures ``a`` and ``b`` differ (numbers to 1e-12 relative); empty when they agree."""
    if isinstance(a, dict):
        if not isinstance(b, dict) or set(a) != set(b):
            return [f"{where}: keys {sorted(a)} vs {sorted(b) if isinstance(b, dict) else b!r}"]
        return [m for k in a for m in _mismatches(a[k], b[k], f"{where}/{k}")]
    if isinstance(a, list | tuple):
        if not isinstance(b, list | tuple) or len(a) != len(b):
            return [f"{where}: {a!r} vs {b!r}"]
        return [m for i, (x, y) in enumerate(zip(a, b)) for m in _mismatches(x, y, f"{where}[{i}]")]
    if isinstance(a, float):
        return [] if b == pytest.approx(a, rel=1e-12, abs=1e-12) else [f"{where}: {a!r} vs {b!r}"]
    return [] if a == b else [f"{where}: {a!r} vs {b!r}"]


def test_scores_are_recomputed_from_the_records() -> None:
    from training.suite_benchmark import summarise

    st = _stored()
    s = summarise(st["records"], st["version"], reps=st["bootstrap_reps"])
    s = json.loads(json.dumps(s))  # tuples as the JSON has them
    stored = {k: v for k, v in st["scores"].items() if k not in ("learning", "provenance")}
    assert stored["per_task"] and _mismatches(stored, s) == []


def test_records_are_the_suite_protocol() -> None:
    """Every run was scored on its task's evaluation seeds, its model selected on the validation seeds, at the
    budget the report states; five training seeds per (algorithm, task) and the eight tasks, deviated included."""
    st = _stored()
    recs = st["records"]
    budget = st["scores"]["budget"]["timesteps"]
    names = {r["task"] for r in recs}
    assert names == {t.name for t in tasks("v1")}
    for r in recs:
        t = task(r["task"], st["version"])
        assert r["eval_seeds"] == list(t.eval_seeds) and len(r["return"]) == len(t.eval_seeds)
        assert r["selected"] == "validation best" and r["timesteps"] == budget[r["algo"]]
    for a in {r["algo"] for r in recs}:
        for n in names:
            assert sorted(r["seed"] for r in recs if r["algo"] == a and r["task"] == n) == [
                0,
                1000,
                2000,
                3000,
                4000,
            ]
    assert sum(t.estimation_hard for t in map(task, names)) >= 3


def test_learning_table_is_the_stored_curves() -> None:
    from training.suite_figures import instability

    st = _stored()
    for n, per in st["curves"].items():
        for a, c in per.items():
            got = instability({"runs": np.asarray(c["runs"])})
            assert _mismatches(st["scores"]["learning"][n][a], got) == []
            assert np.asarray(c["runs"]).shape[0] == 5


def test_report_text_is_rendered_from_the_stored_numbers() -> None:
    from training.suite_benchmark import markdown

    st = _stored()
    text = markdown(st["scores"], st["version"], st["command"], st["n_seeds"], figure=st["figure"])
    assert MD.read_text() == text
    assert (MD.parent / st["figure"]).resolve().is_file()
