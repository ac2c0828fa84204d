"""The statistics of the suite benchmark: IQM, probability of improvement and paired differences with intervals
from a **hierarchical bootstrap** (training seeds, then evaluation seeds), per task and aggregated over tasks.

A learned agent on a task has a score matrix ``(training seeds R × evaluation seeds S)``; a baseline or a
reference one row. One bootstrap replicate draws R training seeds with replacement, then, for each drawn training
seed, S evaluation seeds with replacement (Davison & Hinkley 1997, §3.8; Saravanan et al. 2020), so an interval
carries both the spread between training seeds and the finite set of held-out episodes — a paired difference
whose training seeds disagree gets a wide interval. Comparisons against a baseline resample the baseline's
evaluation seeds with the agent's (the same episodes: paired). Over several tasks each task is resampled on its
own (stratified) and the normalised scores pooled.

* IQM: the 25 % trimmed mean of all (training seed, evaluation seed) scores (rliable's ``aggregate_iqm``).
* P(X > Y): per evaluation seed, the fraction of X's training seeds that beat Y there (ties count ½), averaged
  over seeds and tasks (rliable's probability of improvement against a one-run baseline).
* intervals: the 2.5 and 97.5 % percentiles of the replicates.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

LEVEL = 0.95


def iqm(scores: np.ndarray) -> float:
    """Interquartile mean: the mean of the middle half of all values (25 % trimmed at each end)."""
    from scipy import stats

    return float(stats.trim_mean(np.asarray(scores, dtype=np.float64).ravel(), 0.25))


def resample_indices(rng: np.random.Generator, n_runs: int, n_seeds: int) -> tuple[np.ndarray, np.ndarray]:
    """One hierarchical replicate: (rows (R, 1), columns (R, S)) into an (R, S) matrix: R training seeds drawn with
    replacement, then S evaluation seeds with replacement for each of them."""
    rows = rng.integers(0, n_runs, size=(n_runs, 1))
    cols = rng.integers(0, n_seeds, size=(n_runs, n_seeds))
    return rows, cols


def _percentiles(reps: np.ndarray) -> tuple[float, float]:
    lo, hi = np.percentile(reps, [50 * (1 - LEVEL), 50 * (1 + LEVEL)])
    return float(lo), float(hi)


def interval(
    tables: Mapping[str, np.ndarray],
    stat: Callable[[dict[str, np.ndarray]], float],
    reps: int = 2000,
    seed: int = 0,
    paired: Mapping[str, np.ndarray] | None = None,
) -> tuple[float, float, float]:
    """(point, lo, hi) of ``stat`` over the tasks' matrices ``tables`` {task: (R, S)} under the hierarchical
    bootstrap; ``paired`` {task: (S,)} baseline rows resampled on the same evaluation seeds (``stat`` then gets
    ``{task: matrix}`` and ``{"<task>/baseline": (R, S) matrix of the baseline on those seeds}``)."""
    rng = np.random.default_rng(seed)

    def sample(draw: bool) -> dict[str, np.ndarray]:
        out: dict[str, np.ndarray] = {}
        for t, m in tables.items():
            m = np.atleast_2d(np.asarray(m, dtype=np.float64))
            if draw:
                rows, cols = resample_indices(rng, *m.shape)
            else:
                rows, cols = np.arange(m.shape[0])[:, None], np.tile(np.arange(m.shape[1]), (m.shape[0], 1))
            out[t] = m[rows, cols]
            if paired is not None:
                out[f"{t}/baseline"] = np.asarray(paired[t], dtype=np.float64)[cols]
        return out

    point = stat(sample(False))
    values = np.array([stat(sample(True)) for _ in range(reps)])
    lo, hi = _percentiles(values)
    return float(point), lo, hi


def iqm_interval(
    tables: Mapping[str, np.ndarray], reps: int = 2000, seed: int = 0
) -> tuple[float, float, float]:
    """IQM of the pooled scores of ``tables`` {task: (R, S)} and its hierarchical-bootstrap interval."""
    return interval(tables, lambda d: iqm(np.concatenate([v.ravel() for v in d.values()])), reps, seed)


def _poi(d: dict[str, np.ndarray]) -> float:
    vals = []
    for k, x in d.items():
        if k.endswith("/baseline"):
            continue
        y = d[f"{k}/baseline"]
        vals.append(float(np.mean((x > y) + 0.5 * (x == y))))
    return float(np.mean(vals))


def probability_of_improvement(
    agent: Mapping[str, np.ndarray], baseline: Mapping[str, np.ndarray], reps: int = 2000, seed: int = 0
) -> tuple[float, float, float]:
    """P(agent > baseline) (module docstring) over the tasks of ``agent`` {task: (R, S)} against ``baseline``
    {task: (S,)}, with its hierarchical-bootstrap interval (the baseline paired on the evaluation seeds)."""
    return interval(agent, _poi, reps, seed, paired=baseline)


def paired_difference(
    agent: Mapping[str, np.ndarray], baseline: Mapping[str, np.ndarray], reps: int = 2000, seed: int = 0
) -> tuple[float, float, float]:
    """Mean of agent − baseline over training seeds × evaluation seeds (× tasks), paired per evaluation seed, with
    its hierarchical-bootstrap interval (which includes the spread between training seeds)."""

    def mean_diff(d: dict[str, np.ndarray]) -> float:
        return float(
            np.mean([np.mean(x - d[f"{k}/baseline"]) for k, x in d.items() if not k.endswith("/baseline")])
        )

    return interval(agent, mean_diff, reps, seed, paired=baseline)


def profile(
    scores: Mapping[str, np.ndarray], taus: np.ndarray, reps: int = 500, seed: int = 0
) -> dict[str, Any]:
    """Performance profile: the fraction of pooled scores above each τ, with a hierarchical-bootstrap band."""
    rng = np.random.default_rng(seed)

    def frac(d: Mapping[str, np.ndarray]) -> np.ndarray:
        v = np.concatenate([np.ravel(x) for x in d.values()])
        return (v[:, None] > taus[None, :]).mean(axis=0)

    mats = {t: np.atleast_2d(np.asarray(m, dtype=np.float64)) for t, m in scores.items()}
    point = frac(mats)
    reps_ = []
    for _ in range(reps):
        d = {}
        for t, m in mats.items():
            rows, cols = resample_indices(rng, *m.shape)
            d[t] = m[rows, cols]
        reps_.append(frac(d))
    arr = np.array(reps_)
    lo, hi = np.percentile(arr, [50 * (1 - LEVEL), 50 * (1 + LEVEL)], axis=0)
    return {"tau": taus, "fraction": point, "lo": lo, "hi": hi}


__all__ = [
    "LEVEL",
    "interval",
    "iqm",
    "iqm_interval",
    "paired_difference",
    "probability_of_improvement",
    "profile",
    "resample_indices",
]
