"""The statistics of :mod:`training.benchmark` (rliable, Agarwal et al. 2021): IQM with stratified-bootstrap
intervals, the probability of improvement, learning curves over training seeds and the paired per-seed
differences (the suite benchmark's hierarchical bootstrap is :mod:`training.bench_stats`). Every name here is also
importable from :mod:`training.benchmark`."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from training.benchmark_runs import RunSpec, read_per_episode, run_label


def _stratified(*arrays: np.ndarray, task_bootstrap: bool = False, seed: int = 0) -> Any:
    """rliable's stratified bootstrap of ``arrays`` (runs × tasks …): ``StratifiedBootstrap`` for one array,
    ``StratifiedIndependentBootstrap`` (each array resampled on its own) for several.

    rliable 1.2 hands ``random_state=`` to arch's bootstrap, which the arch releases that import under pandas 3
    (arch ≥ 8) call ``seed=``; this builds rliable's classes with the right keyword and otherwise leaves them
    alone. rliable draws its indices from NumPy's global generator: :func:`_conf_int` seeds it for the call.
    """
    from arch import bootstrap as arch_bs
    from rliable import library as rly

    if len(arrays) == 1:
        bs = rly.StratifiedBootstrap.__new__(rly.StratifiedBootstrap)
        _arch_init(arch_bs.IIDBootstrap, bs, arrays, seed)
        bs._args_shape = arrays[0].shape
        bs._num_tasks = arrays[0].shape[1]
        bs._parameters = [bs._num_tasks, task_bootstrap]
        bs._task_bootstrap = task_bootstrap
        bs._strata_indices = bs._get_strata_indices()
        return bs
    ibs = rly.StratifiedIndependentBootstrap.__new__(rly.StratifiedIndependentBootstrap)
    _arch_init(arch_bs.IndependentSamplesBootstrap, ibs, arrays, seed)
    ibs._args_shapes = [a.shape for a in arrays]
    ibs._kwargs_shapes = {}
    ibs._args_strata_indices = [ibs._get_strata_indices(a.shape) for a in arrays]
    ibs._kwargs_strata_indices = {}
    return ibs


def _arch_init(cls: Any, obj: Any, arrays: Sequence[np.ndarray], seed: int) -> None:
    try:
        cls.__init__(obj, *arrays, seed=seed)
    except TypeError:  # arch < 7
        cls.__init__(obj, *arrays, random_state=np.random.RandomState(seed))


def _conf_int(bs: Any, func: Any, reps: int, seed: int = 0) -> np.ndarray:
    """95 % percentile interval (2 × …) of ``func`` under the bootstrap ``bs``, reproducible for ``seed``."""
    state = np.random.get_state()  # noqa: NPY002 (rliable draws from the global generator)
    np.random.seed(seed)  # noqa: NPY002
    try:
        return np.asarray(bs.conf_int(func, reps=reps, size=0.95, method="percentile"))
    finally:
        np.random.set_state(state)  # noqa: NPY002


def iqm(scores: np.ndarray) -> float:
    """Interquartile mean over runs × tasks (rliable's ``aggregate_iqm``: the 25 % trimmed mean)."""
    from rliable import metrics

    return float(metrics.aggregate_iqm(np.asarray(scores)))


def interval_estimates(
    tables: dict[str, np.ndarray], reps: int = 5000, seed: int = 0
) -> dict[str, tuple[float, float, float, float]]:
    """{agent: (IQM, lo, hi, mean)}: rliable's stratified bootstrap 95 % interval of the IQM over runs and
    tasks (``task_bootstrap=True``)."""
    from rliable import metrics

    def f(x: np.ndarray) -> np.ndarray:
        return np.array([metrics.aggregate_iqm(x)])

    out: dict[str, tuple[float, float, float, float]] = {}
    for k, v in tables.items():
        v = np.asarray(v, dtype=np.float64)
        ci = _conf_int(_stratified(v, task_bootstrap=True, seed=seed), f, reps, seed)
        out[k] = (float(f(v)[0]), float(ci[0, 0]), float(ci[1, 0]), float(np.mean(v)))
    return out


def probability_of_improvement(
    x: np.ndarray, y: np.ndarray, reps: int = 5000, seed: int = 0
) -> tuple[float, float, float]:
    """P(X > Y) averaged over tasks (rliable: Mann–Whitney U / (n_x n_y) per task) and its stratified
    bootstrap 95 % interval (runs of X and of Y resampled independently within tasks)."""
    from rliable import metrics

    def f(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.array([metrics.probability_of_improvement(a, b)])

    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    ci = _conf_int(_stratified(x, y, seed=seed), f, reps, seed)
    return float(f(x, y)[0]), float(ci[0, 0]), float(ci[1, 0])


def learning_curves(
    runs: Sequence[RunSpec], out: Path, reps: int = 2000
) -> dict[str, dict[str, list[float]]]:
    """Validation return (EvalCallback's mean over its episodes) at each evaluation, IQM over training seeds
    with a 95 % bootstrap interval, per learned agent."""
    from rliable import metrics

    groups: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    n_episodes = 0
    for r in runs:
        npz = out / "runs" / r.folder / "eval" / "evaluations.npz"
        if npz.is_file():
            d = np.load(npz)
            groups.setdefault(r.label, []).append((d["timesteps"], d["results"].mean(axis=1)))
            n_episodes = int(d["results"].shape[1])
    curves: dict[str, dict[str, Any]] = {}
    for g, items in groups.items():
        # a resumed run's EvalCallback restarts its file: each point holds the runs that evaluated there
        steps = sorted({int(t) for ts, _ in items for t in ts})
        iqm_, lo, hi, n = [], [], [], []
        for t in steps:
            v = np.array([vals[list(ts).index(t)] for ts, vals in items if t in ts])[:, None]  # runs × 1 task
            point = float(metrics.aggregate_iqm(v))
            ci = (
                _conf_int(_stratified(v), lambda x: np.array([metrics.aggregate_iqm(x)]), reps)
                if len(v) > 1
                else None
            )
            iqm_.append(point)
            lo.append(float(ci[0, 0]) if ci is not None else point)
            hi.append(float(ci[1, 0]) if ci is not None else point)
            n.append(len(v))
        curves[g] = {
            "timesteps": steps,
            "iqm": iqm_,
            "lo": lo,
            "hi": hi,
            "runs": len(items),
            "runs_per_point": n,
            "episodes": n_episodes,
        }
    return curves


def paired_differences(
    runs: Sequence[RunSpec], scenario: str, out: Path, baseline: str, key: str = "rop_true_m_per_h"
) -> dict[str, dict[str, Any]]:
    """The harness's paired comparison for one evaluation scenario: per held-out seed, learned agent minus
    ``baseline`` in ``key``; mean over training seeds of each seed's difference, mean ± 95 % t-interval over
    seeds, and each training seed's mean difference."""
    from training.evaluate import t_interval

    per = read_per_episode(out / "eval" / scenario / "per_episode.csv")
    base = per[baseline][key]
    diffs: dict[str, list[np.ndarray]] = {}
    for r in runs:
        lab = run_label(r)
        if lab in per:
            diffs.setdefault(r.label, []).append(per[lab][key] - base)
    res: dict[str, dict[str, Any]] = {}
    for g, ds in diffs.items():
        d = np.stack(ds)
        m, h = t_interval(d.mean(axis=0))
        res[g] = {"mean": m, "ci95": h, "per_run": d.mean(axis=1).tolist(), "n_seeds": d.shape[1]}
    return res


def significant(p: tuple[float, float, float], paired: dict[str, Any] | None) -> bool:
    """A learned agent beats a baseline significantly: the 95 % interval of P(agent > baseline) lies above 1/2
    and the paired per-seed difference in true ROP is positive beyond its 95 % t-interval."""
    return p[1] > 0.5 and paired is not None and paired["mean"] - paired["ci95"] > 0
