"""The baseline table of docs/rl.md (``python -m training.evaluate … --results``) is what the code computes now."""

from __future__ import annotations

import pytest

from drill_env.published import load
from training.evaluate import evaluate
from training.evaluate_publish import COLUMNS


def test_published_rop_seeker_row_is_a_recompute() -> None:
    pub = load("evaluate_baselines")
    seeds_note = pub["notes"]
    assert "16 held-out seeds" in seeds_note
    (row,) = evaluate(["rop_seeker"], n_seeds=16, regret=True, figures=False, progress=False)
    for _, key, scale, _ in COLUMNS:
        want = pub["values"].get(f"rop_seeker_{key}")
        assert want is not None, key
        assert want == pytest.approx(row[key] * scale, rel=1e-9, abs=1e-9), key
