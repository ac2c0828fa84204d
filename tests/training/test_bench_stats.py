"""The hierarchical bootstrap of the suite benchmark: intervals that carry the training-seed spread."""

from __future__ import annotations

import numpy as np
import pytest

from training import bench_stats as bs


def test_iqm_is_the_25_percent_trimmed_mean() -> None:
    x = np.arange(8.0).reshape(2, 4)  # 0..7: the middle half is 2, 3, 4, 5
    assert bs.iqm(x) == pytest.approx(3.5)
    assert bs.iqm(np.array([1.0, 1.0, 1.0, 100.0])) == pytest.approx(1.0)


def test_resample_draws_training_seeds_then_evaluation_seeds() -> None:
    rows, cols = bs.resample_indices(np.random.default_rng(0), 5, 16)
    assert rows.shape == (5, 1) and cols.shape == (5, 16)
    assert rows.max() < 5 and cols.max() < 16
    assert len({tuple(c) for c in cols}) == 5  # each drawn training seed has its own evaluation seeds


def test_disagreeing_training_seeds_widen_the_paired_interval() -> None:
    """Five training seeds whose mean differences span −9 … +10 on 16 seeds with little episode noise: the t-interval
    over seeds of the seed-mean difference says ±0.2; the hierarchical interval covers zero."""
    rng = np.random.default_rng(1)
    offsets = np.array([-8.9, -2.0, 3.0, 7.5, 10.5])
    base = rng.normal(100.0, 5.0, 16)
    agent = base[None, :] + offsets[:, None] + rng.normal(0.0, 0.3, (5, 16))
    mean, lo, hi = bs.paired_difference({"t": agent}, {"t": base}, reps=2000)
    assert mean == pytest.approx(offsets.mean(), abs=0.2)
    assert lo < 0.0 < hi and hi - lo > 8.0
    d = (agent - base[None, :]).mean(axis=0)  # what the old report did: seeds only
    half = 2.13 * d.std(ddof=1) / np.sqrt(16)
    assert half < 0.5


def test_probability_of_improvement_and_its_interval() -> None:
    base = np.linspace(0.0, 1.0, 16)
    better = np.tile(base + 0.1, (5, 1))
    p, lo, hi = bs.probability_of_improvement({"t": better}, {"t": base}, reps=500)
    assert p == 1.0 and lo == 1.0 and hi == 1.0
    same = np.tile(base, (5, 1))
    assert bs.probability_of_improvement({"t": same}, {"t": base}, reps=100)[0] == 0.5
    mixed = np.vstack([base + 0.1] * 3 + [base - 0.1] * 2)
    p, lo, hi = bs.probability_of_improvement({"t": mixed}, {"t": base}, reps=2000)
    assert p == pytest.approx(0.6) and lo < 0.5 < hi  # 3 of 5 training seeds: not significant


def test_pooled_iqm_over_tasks_and_the_profile() -> None:
    a = {"x": np.full((3, 8), 1.0), "y": np.full((3, 8), 0.0)}
    p, lo, hi = bs.iqm_interval(a, reps=200)
    assert p == pytest.approx(0.5) and lo <= p <= hi
    prof = bs.profile(a, np.array([-0.5, 0.5, 1.5]), reps=50)
    np.testing.assert_allclose(prof["fraction"], [1.0, 0.5, 0.0])
    assert np.all(prof["lo"] <= prof["fraction"]) and np.all(prof["fraction"] <= prof["hi"])
