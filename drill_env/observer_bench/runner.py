"""Run observers on scenarios and score them; the (scenario × seed × observer) matrix, optionally in parallel.

One task = one observer on one (scenario, seed) data set. A worker process simulates each data set once
(cached per process) and runs the observers given to it. An observer is a registry name, ``module:Class`` or an
installed entry point (:func:`~drill_env.estimation.observers.registry.resolve_observer`; rows use the entry's
name), bound to the data set's :class:`~drill_env.estimation.spec.SensorSpec` before its first sample. Observers
see the samples one at a time through ``step`` (None when both channels are missing) with the whole measurement
(``self.measurement``); an offline observer (the RTS smoother) is scored on its smoothed trajectory.
Cost is timed separately: a fresh observer without NIS tracking over the first ``COST_STEPS`` samples, median
of ``COST_REPEATS`` runs, divided by the number of steps (for the smoother the backward pass is included).
"""

from __future__ import annotations

import functools
import math
import os
import statistics
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from drill_env.estimation.observers.base import bind_observer, feed
from drill_env.estimation.observers.registry import OBSERVERS, resolve_observer
from drill_env.observer_bench import metrics
from drill_env.observer_bench.scenarios import ScenarioData, scenario_names, simulate_scenario
from drill_env.units import M_PER_H

__all__ = ["METRICS", "TraceSpec", "run_matrix", "run_observer"]

COST_STEPS = 2000
COST_REPEATS = 3
TRACE_HZ = 10.0  # rate of the traces kept for the figures
MAX_LAG_S = 15.0  # [s] lag search range (at most a quarter of the scored record)
METRICS = (
    "rop_rmse_m_per_h",
    "rop_mae_m_per_h",
    "rop_bias_m_per_h",
    "lag_s",
    "depth_rmse_m",
    "nees",
    "nis",
    "cost_us_per_step",
)


def observer_kwargs(name: str, data: ScenarioData) -> dict:
    """Per-run keyword arguments: the particle filter's generator is seeded from the data set's seed."""
    return {"seed": data.seed} if name == "pf" else {}


def make_bound(name: str, data: ScenarioData, **kw: Any) -> tuple[Any, str]:
    """Observer ``name`` built at the data set's period and bound to its spec; (observer, row label)."""
    entry = resolve_observer(name)
    kw = {**observer_kwargs(name, data), **kw}
    if entry.origin != "registry":
        kw.pop("track_nis", None)  # an outside observer takes its own parameters only
    obs = entry.build(data.dt_s, **kw)
    bind_observer(obs, data.spec, entry.label)
    return obs, entry.label


def _cov2(obs: Any) -> np.ndarray | None:
    """The (ROP, Δz_bit) covariance of an observer, or None without one."""
    f = getattr(obs, "rop_depth_cov", None)
    if callable(f):
        return f()
    P = getattr(obs, "P", None)
    return None if P is None else np.asarray(P, dtype=np.float64)[:2, :2].copy()


def _feed(obs, y: np.ndarray, rec: np.ndarray, record: bool):
    """Step ``obs`` through y (T, 2) with the measurement records ``rec`` (T,); returns (rop, dz, cov (T,2,2) or
    None, nis, dof) when ``record``."""
    n = y.shape[0]
    missing = np.all(np.isnan(y), axis=1)
    rows = [None if missing[k] else y[k] for k in range(n)]
    if not record:
        for k, r in enumerate(rows):
            feed(obs, r, rec[k])
        return None
    rop = np.empty(n)
    dz = np.empty(n)
    nis = np.full(n, np.nan)
    dof = np.zeros(n)
    has_cov = _cov2(obs) is not None
    cov = np.empty((n, 2, 2)) if has_cov else None
    for k, r in enumerate(rows):
        feed(obs, r, rec[k])
        rop[k] = obs.rop_m_per_s
        dz[k] = obs.dz_bit_m
        nis[k] = getattr(obs, "nis", math.nan)
        dof[k] = getattr(obs, "nis_dof", 0)
        if cov is not None:
            cov[k] = _cov2(obs)
    return rop, dz, cov, nis, dof


def _cost_us(name: str, data: ScenarioData) -> float:
    y = data.y[:COST_STEPS]
    rec = data.measurements()[:COST_STEPS]
    times = []
    for _ in range(COST_REPEATS):
        obs, _ = make_bound(name, data)
        t0 = time.perf_counter()
        _feed(obs, y, rec, record=False)
        if getattr(obs, "offline", False):
            obs.smoothed()
        times.append(time.perf_counter() - t0)
    return statistics.median(times) / y.shape[0] * 1e6


def run_observer(name: str, data: ScenarioData, *, trace: bool = False, cost: bool = True) -> dict:
    """Run observer ``name`` over ``data``; returns the metrics (:data:`METRICS`) and, with ``trace``, the ROP
    trace at :data:`TRACE_HZ` [m/h]."""
    obs, _ = make_bound(name, data, track_nis=True)
    rop, dz, cov, nis, dof = _feed(obs, data.y, data.measurements(), record=True)
    if getattr(obs, "offline", False):  # scored on its smoothed trajectory (the RTS smoother)
        xs, Ps = obs.smoothed()
        rop, dz, cov = xs[:, 0].copy(), xs[:, 1].copy(), Ps[:, :2, :2].copy()
    m = data.scored
    r_est, r_true = rop[m] * M_PER_H, data.rop_true[m] * M_PER_H
    out: dict[str, Any] = {
        "rop_rmse_m_per_h": metrics.rmse(r_est, r_true),
        "rop_mae_m_per_h": metrics.mae(r_est, r_true),
        "rop_bias_m_per_h": metrics.bias(r_est, r_true),
        "lag_s": metrics.lag_s(
            r_est, r_true, data.dt_s, max_lag_s=min(MAX_LAG_S, 0.25 * m.sum() * data.dt_s)
        ),
        "depth_rmse_m": metrics.rmse(dz[m], data.dz_true[m]),
        "nees": math.nan,
        "nis": metrics.nis_mean(nis[m], dof[m]),
        "cost_us_per_step": _cost_us(name, data) if cost else math.nan,
    }
    if cov is not None:
        err = np.stack([rop[m] - data.rop_true[m], dz[m] - data.dz_true[m]], axis=1)
        out["nees"] = metrics.nees(err, cov[m])
    if trace:
        k = max(1, round(1.0 / (TRACE_HZ * data.dt_s)))
        out["trace_t"] = data.t[::k].copy()
        out["trace_rop_m_per_h"] = rop[::k] * M_PER_H
        out["trace_true_m_per_h"] = data.rop_true[::k] * M_PER_H
    return out


@functools.lru_cache(maxsize=4)
def _data(scenario: str, seed: int, quick: bool) -> ScenarioData:
    return simulate_scenario(scenario, seed, quick=quick)


@dataclass(frozen=True)
class TraceSpec:
    """Which runs keep a trace for the figures: these scenarios, the first seed."""

    scenarios: tuple[str, ...] = ("formation_changes", "tripping")
    seed: int = 0


def _task(scenario: str, seed: int, observers: tuple[str, ...], quick: bool, trace: bool) -> list[dict]:
    data = _data(scenario, seed, quick)
    rows = []
    for name in observers:
        res = run_observer(name, data, trace=trace)
        rows.append({"scenario": scenario, "seed": seed, "observer": resolve_observer(name).label, **res})
    return rows


def _task_of(args: tuple) -> list[dict]:
    return _task(*args)


def describe_task(args: tuple) -> tuple:
    """What a task's rows depend on (its stored result's key): the task and its scenario's definition."""
    from drill_env.observer_bench.scenarios import SCENARIOS

    return args, SCENARIOS[args[0]]


def _check_names(kind: str, names: Iterable[str], allowed: Sequence[str]) -> tuple[str, ...]:
    names = tuple(names)
    bad = [n for n in names if n not in allowed]
    if bad or not names:
        raise ValueError(f"{kind} must be a non-empty subset of {tuple(allowed)}, got {list(names)}")
    return names


def check_observers(names: Iterable[str]) -> tuple[tuple[str, ...], dict[str, str]]:
    """The observer names as given and each one's row label; ValueError for an unknown name, an empty list or
    two names with one label."""
    names = tuple(names)
    if not names:
        raise ValueError(f"observers must be a non-empty list of {OBSERVERS}, module:Class or entry points")
    labels = {}
    for n in names:
        try:
            labels[n] = resolve_observer(n).label
        except ValueError as exc:
            raise ValueError(f"observers: {exc}") from None
    dup = sorted({v for v in labels.values() if list(labels.values()).count(v) > 1})
    if dup or len(set(names)) != len(names):
        raise ValueError(
            f"observers: label(s) {dup or sorted(set(names))} given more than once ({list(names)})"
        )
    return names, labels


def run_matrix(
    *,
    scenarios: Sequence[str] | None = None,
    observers: Sequence[str] | None = None,
    seeds: Sequence[int] = (0,),
    quick: bool = False,
    workers: int | None = None,
    progress: bool = True,
    traces: TraceSpec | None = TraceSpec(),
    ray: str | None = None,
    store: Any = None,
) -> list[dict]:
    """Score every observer on every (scenario, seed); returns one dict per run (keys: scenario, seed,
    observer, the :data:`METRICS`, and trace arrays where asked).

    Args:
        scenarios: subset of :data:`~drill_env.observer_bench.scenarios.SCENARIOS` (default all).
        observers: names of :data:`~drill_env.estimation.observers.OBSERVERS`, ``module:Class`` or entry points
            (default: the registry's).
        seeds: data-set seeds (scenario programme and sensor noise); disjoint from the tuning seeds.
        quick: the scenarios' quick durations.
        workers: processes (default: the CPU count); 1 runs in this process.
        progress: tqdm progress bar.
        traces: which runs keep ROP traces for the figures (None: none).
        ray: run the tasks as Ray tasks on a local Ray (``"local"``) or the cluster at this address instead of
            the process pool (:func:`drill_env.parallel.run_cells`); the same rows (timings aside).
        store: a :class:`~drill_env.cellstore.CellStore`: finished (scenario, seed, observer group) tasks are
            taken from it, new ones stored as they finish (a run killed mid-way recomputes only the rest).
    """
    scen = _check_names("scenarios", scenario_names() if scenarios is None else scenarios, scenario_names())
    obs, labels = check_observers(OBSERVERS if observers is None else observers)
    seeds = tuple(int(s) for s in seeds)
    if not seeds or any(s < 0 for s in seeds):
        raise ValueError(f"seeds must be a non-empty list of integers >= 0, got {list(seeds)}")
    n_workers = (os.cpu_count() or 1) if workers is None else int(workers)
    if n_workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers!r}")
    # split the observers of each data set into groups of similar cost so that the processes stay busy
    heavy = tuple(o for o in obs if o in ("ukf", "pf", "kf_adaptive"))
    light = tuple(o for o in obs if o not in heavy)
    groups = [g for g in ([light] + [(h,) for h in heavy]) if g]
    tasks = [
        (s, seed, g, quick, traces is not None and s in traces.scenarios and seed == traces.seed)
        for seed in seeds
        for s in scen
        for g in groups
    ]
    n_runs = len(scen) * len(seeds) * len(obs)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=n_runs, desc="observer benchmark", unit="run")

    def done(i: int, res: list[dict]) -> None:
        if bar is not None:
            bar.update(len(res))

    from drill_env.parallel import run_cells

    try:
        results = run_cells(
            _task_of, tasks, ray_address=ray, workers=None if ray is not None else n_workers, on_result=done,
            store=store, describe=describe_task,
        )  # fmt: skip
    finally:
        if bar is not None:
            bar.close()
    rows: list[dict] = [r for res in results for r in res]
    order = {
        (s, sd, labels[o]): i
        for i, (s, sd, o) in enumerate((s, sd, o) for sd in seeds for s in scen for o in obs)
    }
    rows.sort(key=lambda r: order[(r["scenario"], r["seed"], r["observer"])])
    return rows
