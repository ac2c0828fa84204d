"""Closed-loop observer benchmark: does the choice of ROP estimator change what a controller drills?

``drill-env benchmark-closed-loop --out DIR`` runs scenarios × controllers × observers × seeds, one episode per
cell, in the env itself (:class:`~drill_env.envs.DrillingVectorEnv`, the rig acting on its sensed signals), with
the observer in the loop (``DrillingEnvConfig(estimator=...)``): the controller reads the observer's ROP estimate
in its observation and steers WOB and RPM on it. Every observer of a (scenario, controller) is run on the same
seeds (same formation draws and sensor noise), so their differences are paired.

Observers (:func:`observer_setting`):

* ``truth``: the oracle of estimation, against which every regret is measured: the observation's estimate rows
  (ROP, its standard deviation, depth drilled, ΔL_dyn, its standard deviation) are replaced by the truth
  (``info["rop_true_m_per_h"]``, …) before the controller reads them; every other row (surface WOB, hook load,
  torque, top-drive speed) stays as sensed, so only the estimate differs from the observers' runs;
* ``true_obs``: the env's own ``observation="true"``, which also replaces the surface-WOB row by the true WOB (an
  ablation of WOB sensing as well as of estimation; not a regret reference: with hook-load drift the true WOB it
  shows disagrees with the sensed WOB the autodriller holds);
* ``raw``: the sample-to-sample derivative of measured depth (registry ``raw_diff_md``, the paper's "raw ROP");
* ``measured``: the env's ``observation="measured"`` rows, the measured-depth difference over one control period
  (the ROP a rig's depth tracker shows);
* every causal name of :data:`drill_env.estimation.observers.OBSERVERS` (``kf_paper``, the compiled default, and
  ``kf_tuned``, ``kf_no_dyn``, ``ukf``, ``alpha_beta``, …), ``module:Class`` or an installed entry point of the
  group ``drill_env.observers``.

Controllers are the baselines, ``module:Class`` or an entry point of ``drill_env.controllers``
(:func:`agents.make_baseline`). Rows use each entry's name (:func:`observer_label`, :func:`agents.controller_label`).

Per cell (one episode; :func:`run_cell`):

* ``footage_rate_m_per_h``: metres drilled (true bit depth) / the scheduled episode time, so that nothing counts
  after a termination (torque trip, worn-out bit), as in :mod:`training.evaluate` and ``drill-env map``;
* ``rop_rmse_m_per_h``: RMSE of the ROP the controller read (unclipped) against the true ROP of each control
  step, after the first ``RMSE_SETTLE_S`` s;
* ``stick_slip_time_frac``: fraction of the steps with stick-slip severity > ``SSI_THRESHOLD`` (as evaluate);
* ``cost``: mean of ``info["cost"]`` per step (stick-slip, torque-limit and off-bottom indicators);
* ``env_steps_per_s``: env steps per wall second of the episode (timed inside the worker, under its load).

The reference (:func:`make_cells` with ``reference=True``, the default): per (scenario, seed) one episode of the
``oracle`` controller (:class:`agents.OracleAgent`: a per-layer setpoint schedule planned on the true formation and
bit wear of that very episode), which does not depend on the observer. A (scenario, controller, seed)'s reference
footage is the best of the oracle's and of the same controller fed the truth: an upper bound of what any observer
can make that controller drill, up to the sensor noise of the run. Without oracle episodes the truth-fed run is the
reference (as before; it is no upper bound: a noisy estimate can make a seeker drill more).

Aggregated (:func:`aggregate`): means over seeds; ``regret_m_per_h`` = reference footage − footage(observer) per
seed, its mean and its paired 95 % Student-t interval over seeds, with ``reference`` naming the reference
(``oracle``, ``truth`` or ``max(oracle, truth)`` when it differs between seeds) and ``reference_bounds`` the
fraction of seeds where it does bound; ``value_of_perfect_estimation_m_per_h`` = footage(truth) −
footage(observer), the former regret, with its interval; and the same paired interval for the difference of
regret against the paper's KF (``regret − regret(kf_paper)`` = ``footage(kf_paper) − footage(observer)``).
"""

from __future__ import annotations

import math
import sys
import time
from collections import defaultdict
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any, NamedTuple

import numpy as np

__all__ = [
    "DEFAULT_CONTROLLERS",
    "DEFAULT_OBSERVERS",
    "DEFAULT_SCENARIOS",
    "Cell",
    "ObserverSetting",
    "aggregate",
    "available_observers",
    "benchmark_closed_loop",
    "inject_truth",
    "make_cells",
    "observer_setting",
    "overall",
    "paired_t_interval",
    "run_cell",
    "run_closed_loop",
]

TRUTH, TRUE_OBS, RAW, MEASURED, REFERENCE = "truth", "true_obs", "raw", "measured", "kf_paper"
ORACLE = "oracle"  # the reference controller: planned on the true formation, run once per (scenario, seed)
ORACLES = (TRUTH, TRUE_OBS)  # not estimators: not ranked
RAW_ESTIMATOR = "raw_diff_md"
DEFAULT_SCENARIOS = ("default", "heave", "rig_1hz", "hookload_drift")
DEFAULT_CONTROLLERS = ("rop_seeker", "extremum_seeking", "constant_best")
DEFAULT_OBSERVERS = (TRUTH, TRUE_OBS, "kf_paper", "kf_tuned", "kf_no_dyn", "ukf", "alpha_beta", MEASURED, RAW)
QUICK_SCENARIOS = ("heave", "hookload_drift")
QUICK_OBSERVERS = (TRUTH, "kf_paper", "alpha_beta", RAW)
DEFAULT_SEED_BASE = 300_000  # disjoint from training (0…), EvalCallback (10000…) and evaluate (100000…)
SSI_THRESHOLD = 0.5  # [-] stick-slip severity counted as stick-slip time (training.evaluate's threshold)
RMSE_SETTLE_S = 30.0  # [s] the observers' start-up transient left out of the ROP RMSE
METRICS = (
    "footage_rate_m_per_h",
    "rop_rmse_m_per_h",
    "stick_slip_time_frac",
    "cost",
    "metres_drilled",
    "episode_s",
    "torque_trip",
    "worn_out",
    "mean_wob_kn",
    "mean_rpm",
    "env_steps_per_s",
)


def available_observers() -> tuple[str, ...]:
    """Names :func:`observer_setting` accepts: ``truth``, ``true_obs``, ``raw``, ``measured`` and the causal
    registry names (``module:Class`` and entry points of ``drill_env.observers`` also work)."""
    from drill_env.envs.estimator import causal_observers

    return (TRUTH, TRUE_OBS, RAW, MEASURED, *causal_observers())


def observer_label(name: str) -> str:
    """The row label of an observer name: the name itself, or for ``module:Class`` / an entry point the entry's
    name (:func:`~drill_env.estimation.observers.registry.resolve_observer`)."""
    if name in available_observers():
        return name
    from drill_env.estimation.observers.registry import resolve_observer

    return resolve_observer(name).label


class ObserverSetting(NamedTuple):
    """How a cell of an observer label is run."""

    estimator: str  # DrillingEnvConfig.estimator
    observation: str  # DrillingEnvConfig.observation
    rop_read_from: str  # info key of the ROP the controller reads (for its RMSE)
    inject_truth: bool  # replace the estimate rows by the truth before the controller reads them


def observer_setting(name: str) -> ObserverSetting:
    """The :class:`ObserverSetting` of an observer label (module docstring).

    Raises:
        ValueError: for an unknown name, listing the available ones.
    """
    if name == TRUTH:
        return ObserverSetting(REFERENCE, "estimated", "rop_true_m_per_h", True)
    if name == TRUE_OBS:
        return ObserverSetting(REFERENCE, "true", "rop_true_m_per_h", False)
    if name == RAW:
        return ObserverSetting(RAW_ESTIMATOR, "estimated", "rop_est_m_per_h", False)
    if name == MEASURED:
        return ObserverSetting(REFERENCE, "measured", "rop_measured_m_per_h", False)
    names = available_observers()
    if name not in names:
        from drill_env.envs.estimator import check_estimator

        try:
            check_estimator(name)
        except ValueError as exc:
            raise ValueError(
                f"observer must be one of {names}, module:Class or an entry point, got {name!r}{_reason(exc)}"
            ) from None
    return ObserverSetting(name, "estimated", "rop_est_m_per_h", False)


def inject_truth(obs: np.ndarray, info: dict[str, np.ndarray], hole_depth0_m: float) -> np.ndarray:
    """The observation with its five estimate rows (ROP, its std, depth drilled, ΔL_dyn, its std) replaced by
    the truth of ``info`` (standard deviations 0), clipped to the observation bounds as the env clips."""
    from drill_env.envs.observation import OBS_FIELDS

    out = np.array(obs, dtype=np.float32, copy=True)
    true_rows = (
        info["rop_true_m_per_h"],
        np.zeros_like(info["rop_true_m_per_h"]),
        info["bit_depth_true_m"] - hole_depth0_m,
        info["dl_dyn_true_m"],
        np.zeros_like(info["rop_true_m_per_h"]),
    )
    for j, v in enumerate(true_rows):
        lo, hi = OBS_FIELDS[j][2], OBS_FIELDS[j][3]
        out[:, j] = np.clip(np.nan_to_num(np.asarray(v, dtype=np.float64)), lo, hi)
    return out


def _reason(exc: ValueError) -> str:
    """The part of an error worth repeating after "unknown name": not a second list of names."""
    text = str(exc)
    return (
        "" if text.startswith(("unknown", "DrillingEnvConfig")) or "must be one of" in text else f" ({text})"
    )


def _check_names(
    kind: str, given: Sequence[str], allowed: Sequence[str], check: Callable[[str], str] | None = None
) -> list[str]:
    """``given`` checked against ``allowed`` or, with ``check`` (a name -> its row label, ValueError when it is
    not usable), by it; ValueError listing the unknown names, or two names with one label."""
    given = list(given)
    if not given:
        raise ValueError(f"{kind}: at least one name is needed; choose from {sorted(allowed)}")
    bad, why, labels = [], [], []
    for g in given:
        if g in allowed:
            labels.append(g)
            continue
        try:
            if check is None:
                raise ValueError("unknown")
            labels.append(check(g))
        except ValueError as exc:
            bad.append(g)
            why.append(_reason(exc))
    if bad:
        outside = ", module:Class or an entry point" if check is not None else ""
        raise ValueError(
            f"{kind}: unknown name(s) {bad}; choose from {sorted(allowed)}{outside}{''.join(why)}"
        )
    dup = sorted({g for g in labels if labels.count(g) > 1})
    if dup:
        raise ValueError(f"{kind}: name(s) {dup} given more than once")
    return given


def _observer_check(name: str) -> str:
    label = observer_label(name)  # an outside observer that does not import fails here, saying why
    observer_setting(name)  # an offline one here, before any episode
    return label


@dataclass(frozen=True)
class Cell:
    """One episode: everything its result depends on (so serial and parallel runs give the same numbers)."""

    scenario: str
    controller: str
    observer: str
    seed: int
    duration_s: float  # [s] episode length (the scenario's duration, shortened in --quick)


def make_cells(
    scenarios: Sequence[str],
    controllers: Sequence[str],
    observers: Sequence[str],
    seeds: Sequence[int],
    duration_s: float | None = None,
    reference: bool = True,
) -> list[Cell]:
    """The full, paired matrix (every observer of a (scenario, controller) on the same seeds); names checked.

    ``duration_s`` None keeps each scenario's own duration. ``truth`` is added to the observers if absent (the
    value of perfect estimation needs it); ``reference``: one ``oracle`` episode per (scenario, seed) as well.
    """
    import agents
    from drill_env.envs.config import SCENARIOS

    scenarios = _check_names("scenarios", scenarios, list(SCENARIOS))
    controllers = _check_names("controllers", controllers, list(agents.BASELINES), agents.controller_label)
    observers = _check_names("observers", observers, available_observers(), _observer_check)
    if TRUTH not in observers:
        observers = [TRUTH, *observers]
    if not seeds:
        raise ValueError("seeds: at least one seed is needed")
    if duration_s is not None and not (1.0 <= float(duration_s) <= 7 * 86400.0):
        raise ValueError(f"duration_s (--duration) must be in [1, 604800] s, got {duration_s!r}")
    cells: list[Cell] = []
    for s in scenarios:
        dur = float(SCENARIOS[s].duration_s if duration_s is None else duration_s)
        if reference:
            cells.extend(Cell(s, ORACLE, TRUTH, int(seed), dur) for seed in seeds)
        for c in controllers:
            for o in observers:
                cells.extend(Cell(s, c, o, int(seed), dur) for seed in seeds)
    return cells


def cell_config(cell: Cell) -> Any:
    """The :class:`~drill_env.envs.config.DrillingEnvConfig` of a cell (the scenario's rig changes included)."""
    from drill_env.envs.config import DrillingEnvConfig, get_scenario

    setting = observer_setting(cell.observer)
    sc = replace(get_scenario(cell.scenario), duration_s=cell.duration_s)
    return DrillingEnvConfig.for_scenario(
        cell.scenario, scenario=sc, estimator=setting.estimator, observation=setting.observation
    )


def run_cell(cell: Cell) -> dict[str, Any]:
    """One episode of ``cell``: its row of metrics (module docstring) with the cell's keys."""
    import agents
    from drill_env.envs.vector import DrillingVectorEnv

    cfg = cell_config(cell)
    setting = observer_setting(cell.observer)
    rop_key = setting.rop_read_from
    env = DrillingVectorEnv(num_envs=1, config=cfg)
    agent = agents.make_baseline(cell.controller, config=cfg)
    dt = cfg.control_period_s
    n_steps = int(round(cell.duration_s / dt))
    settle = int(round(RMSE_SETTLE_S / dt))
    t0 = time.perf_counter()
    obs, info = env.reset(seed=[cell.seed])
    if hasattr(agent, "attach_env"):  # the oracle reads the truth of the simulator
        agent.attach_env(env)
    hole0 = cfg.string.length_m
    start = np.ones(1, dtype=bool)
    metres = ss = cost = sq = wob = rpm = 0.0
    n_sq = steps = 0
    trip = worn = False
    for k in range(n_steps):
        if setting.inject_truth:
            obs = inject_truth(obs, info, hole0)
        action, _ = agent.predict(obs, episode_start=start, deterministic=True)
        start[:] = False
        obs, _, term, trunc, info = env.step(np.asarray(action, dtype=np.float32).reshape(1, 2))
        rop_true = float(info["rop_true_m_per_h"][0])
        metres += rop_true * dt / 3600.0
        ss += float(info["stick_slip_index"][0] > SSI_THRESHOLD)
        cost += float(info["cost"][0])
        wob += float(info["wob_true_kn"][0])
        rpm += float(info["rpm_setpoint"][0])
        if k >= settle:
            sq += (float(info[rop_key][0]) - rop_true) ** 2
            n_sq += 1
        trip |= bool(info["torque_trip"][0])
        worn |= bool(info["worn_out"][0])
        steps += 1
        if term[0] or trunc[0]:
            break
    wall = time.perf_counter() - t0
    env.close()
    return {
        "scenario": cell.scenario,
        "controller": agents.controller_label(cell.controller),
        "observer": observer_label(cell.observer),
        "seed": cell.seed,
        "footage_rate_m_per_h": metres / (cell.duration_s / 3600.0),
        "rop_rmse_m_per_h": math.sqrt(sq / n_sq) if n_sq else math.nan,
        "stick_slip_time_frac": ss / steps,
        "cost": cost / steps,
        "metres_drilled": metres,
        "episode_s": steps * dt,
        "torque_trip": float(trip),
        "worn_out": float(worn),
        "mean_wob_kn": wob / steps,
        "mean_rpm": rpm / steps,
        "env_steps_per_s": steps / wall if wall > 0 else math.nan,
    }


def paired_t_interval(d: Sequence[float], level: float = 0.95) -> tuple[float, float, float]:
    """(mean, low, high): the Student-t interval of the mean of paired differences ``d`` (n − 1 degrees of
    freedom; the statistic of :func:`training.evaluate.t_interval`). One value: (d, NaN, NaN); all equal: a
    zero-width interval."""
    x = np.asarray(d, dtype=np.float64)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return math.nan, math.nan, math.nan
    m = float(x.mean())
    if x.size < 2:
        return m, math.nan, math.nan
    from scipy import stats

    half = float(stats.t.ppf(0.5 + level / 2.0, x.size - 1) * x.std(ddof=1) / math.sqrt(x.size))
    return m, m - half, m + half


def _reference(
    oracle: dict[int, dict[str, Any]], truth: dict[int, dict[str, Any]], seeds: Sequence[int]
) -> tuple[dict[int, float], str]:
    """The reference footage per seed (the best of the oracle's and the truth-fed run's) and its name."""
    key = "footage_rate_m_per_h"
    ref, which = {}, set()
    for k in seeds:
        o = oracle[k][key] if k in oracle else -math.inf
        t = truth[k][key] if k in truth else -math.inf
        if math.isfinite(max(o, t)):
            ref[k] = max(o, t)
            which.add(ORACLE if o >= t else TRUTH)
    name = "" if not which else which.pop() if len(which) == 1 else f"max({ORACLE}, {TRUTH})"
    return ref, name


def _paired(d: Sequence[float], n: int, intervals: bool) -> tuple[float, float, float]:
    """Mean and paired interval of ``d`` when it has one value per seed (``n``), else NaNs; intervals NaN when
    not ``intervals``."""
    if len(d) != n:
        return (math.nan,) * 3
    m, lo, hi = paired_t_interval(d)
    return (m, lo, hi) if intervals else (m, math.nan, math.nan)


def aggregate(rows: Sequence[dict[str, Any]], intervals: bool = True) -> list[dict[str, Any]]:
    """The leaderboard: one row per (scenario, controller, observer) (the ``oracle`` reference episodes are not
    rows), means over seeds, the regret against the reference, the value of perfect estimation and the regret
    difference against ``kf_paper`` with paired 95 % t-intervals (module docstring), ranked within each
    (scenario, controller) by footage rate (best first; rank 1 = most metres; ties share the mean rank).

    ``intervals`` False (``--quick``, a smoke test): the means only, every interval NaN and no significance tag.
    """
    by: dict[tuple[str, str, str], dict[int, dict[str, Any]]] = defaultdict(dict)
    oracle: dict[str, dict[int, dict[str, Any]]] = defaultdict(dict)
    for r in rows:
        if r["controller"] == ORACLE:
            oracle[r["scenario"]][int(r["seed"])] = r
        else:
            by[(r["scenario"], r["controller"], r["observer"])][int(r["seed"])] = r
    out: list[dict[str, Any]] = []
    groups = list(dict.fromkeys((s, c) for s, c, _ in by))
    fkey, key = "footage_rate_m_per_h", "regret_vs_kf_paper_m_per_h"
    for s, c in groups:
        truth = by.get((s, c, TRUTH), {})
        kf = by.get((s, c, REFERENCE), {})
        group = []
        for (s2, c2, o), per in by.items():
            if (s2, c2) != (s, c):
                continue
            seeds = sorted(per)
            row: dict[str, Any] = {"scenario": s, "controller": c, "observer": o, "n_seeds": len(seeds)}
            for m in METRICS:
                row[m] = float(np.mean([per[k][m] for k in seeds]))
            fr = {k: per[k][fkey] for k in seeds}
            ref, row["reference"] = _reference(oracle.get(s, {}), truth, seeds)
            row["reference_footage_m_per_h"] = float(np.mean(list(ref.values()))) if ref else math.nan
            d = [ref[k] - fr[k] for k in seeds if k in ref]
            row["regret_m_per_h"], row["regret_ci_low_m_per_h"], row["regret_ci_high_m_per_h"] = _paired(
                d, len(seeds), intervals
            )
            row["reference_bounds"] = float(np.mean([v >= 0.0 for v in d])) if d else math.nan
            d_t = [truth[k][fkey] - fr[k] for k in seeds if k in truth]
            vpe = "value_of_perfect_estimation_m_per_h"
            row[vpe], row[f"{vpe}_ci_low"], row[f"{vpe}_ci_high"] = _paired(d_t, len(seeds), intervals)
            d2 = [kf[k][fkey] - fr[k] for k in seeds if k in kf]
            row[key], row[f"{key}_ci_low"], row[f"{key}_ci_high"] = _paired(d2, len(seeds), intervals)
            lo, hi = row[f"{key}_ci_low"], row[f"{key}_ci_high"]
            row["vs_kf_paper"] = (
                "" if not (math.isfinite(lo) and math.isfinite(hi)) else
                "worse" if lo > 0 else "better" if hi < 0 else "same"
            )  # fmt: skip
            group.append(row)
        group.sort(key=lambda r: -r[fkey])
        fr_sorted = [r[fkey] for r in group]
        for r in group:
            ties = [i + 1 for i, v in enumerate(fr_sorted) if v == r[fkey]]
            r["footage_rank"] = float(np.mean(ties))
        out.extend(group)
    return out


def driven_controllers(
    agg: Sequence[dict[str, Any]], config: dict[str, Any] | None = None
) -> dict[str, bool]:
    """Whether each controller label of ``agg`` acts on the observation: from ``config["controller_uses_observation"]``
    when present (outside controllers), else its baseline's ``uses_observation``."""
    import agents

    known = dict((config or {}).get("controller_uses_observation", {}))
    out = {}
    for c in dict.fromkeys(r["controller"] for r in agg):
        out[c] = bool(known[c]) if c in known else bool(agents.make_baseline(c).uses_observation)
    return out


def overall(agg: Sequence[dict[str, Any]], config: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """Per observer (``truth`` not ranked), sorted by mean footage rank:

    * over the (scenario, controller) groups of observation-driven controllers: the mean rank by closed-loop
      footage rate, the mean rank by the ROP RMSE of that closed loop (1 = best), the mean regret and footage,
      and in how many groups the regret is significantly larger / smaller than the paper's KF's;
    * over the groups of open-loop controllers (``constant_best``: the trajectory does not depend on the
      observer), the mean rank by ROP RMSE: the open-loop accuracy ranking on the same scenarios and seeds.
    """
    driven = driven_controllers(agg, config)
    groups: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in agg:
        if r["observer"] not in ORACLES:
            groups[(r["scenario"], r["controller"])].append(r)
    stats: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    for (_, c), est in groups.items():
        by_rmse = sorted(est, key=lambda r: r["rop_rmse_m_per_h"])
        if not driven[c]:
            for r in est:
                stats[r["observer"]]["open_loop_rmse_rank"].append(by_rmse.index(r) + 1)
            continue
        by_fr = sorted(est, key=lambda r: -r["footage_rate_m_per_h"])
        for r in est:
            st = stats[r["observer"]]
            st["fr_rank"].append(by_fr.index(r) + 1)
            st["rmse_rank"].append(by_rmse.index(r) + 1)
            st["regret"].append(r["regret_m_per_h"])
            st["rmse"].append(r["rop_rmse_m_per_h"])
            st["footage"].append(r["footage_rate_m_per_h"])
            st["steps_per_s"].append(r["env_steps_per_s"])
            st["worse"].append(float(r["vs_kf_paper"] == "worse"))
            st["better"].append(float(r["vs_kf_paper"] == "better"))

    def mean(v: list[float]) -> float:
        return float(np.mean(v)) if v else math.nan

    def median(v: list[float]) -> float:
        return float(np.median(v)) if v else math.nan

    out = [
        {
            "observer": o,
            "groups": len(st["fr_rank"]),
            "mean_footage_rank": mean(st["fr_rank"]),
            "mean_rmse_rank": mean(st["rmse_rank"]),
            "open_loop_rmse_rank": mean(st["open_loop_rmse_rank"]),
            "mean_regret_m_per_h": mean(st["regret"]),
            "mean_footage_rate_m_per_h": mean(st["footage"]),
            "median_rop_rmse_m_per_h": median(st["rmse"]),
            "groups_worse_than_kf_paper": int(sum(st["worse"])),
            "groups_better_than_kf_paper": int(sum(st["better"])),
            "median_env_steps_per_s": median(st["steps_per_s"]),
        }
        for o, st in stats.items()
    ]
    out.sort(key=lambda r: (r["mean_footage_rank"], r["mean_regret_m_per_h"]))
    return out


def describe_cell(cell: Cell) -> tuple[Cell, Any]:
    """What a cell's result depends on: the cell and its full env config (scenario, rig, sensors, estimator …),
    the key of its stored result (:class:`drill_env.cellstore.CellStore`)."""
    return cell, cell_config(cell)


def run_closed_loop(
    cells: Sequence[Cell],
    *,
    workers: int | None = None,
    ray_address: str | None = None,
    on_result: Callable[[int, dict[str, Any]], None] | None = None,
    store: Any = None,
) -> list[dict[str, Any]]:
    """Run every cell (serially, in ``workers`` processes, or as Ray tasks); the rows in cell order. With a
    :class:`~drill_env.cellstore.CellStore` finished cells are reused and new ones stored as they finish."""
    from drill_env.parallel import run_cells

    return run_cells(run_cell, list(cells), ray_address=ray_address, workers=workers, on_result=on_result,
                     store=store, describe=describe_cell)  # fmt: skip


def _run_stored(
    cells: list[Cell], out: Any, workers: int | None, ray_address: str | None, progress: bool, reuse: bool
) -> list[dict[str, Any]]:
    """:func:`run_closed_loop` with a progress bar, every episode stored in ``out/cells`` as it finishes."""
    from drill_env.cellstore import CellStore

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(cells), desc="closed-loop", unit="episode")
    store = CellStore(out / "cells", salt="closed_loop", reuse=reuse)
    try:
        rows = run_closed_loop(
            cells, workers=workers, ray_address=ray_address, on_result=lambda i, r: bar and bar.update(1),
            store=store,
        )  # fmt: skip
    finally:
        if bar is not None:
            bar.close()
    if store.reused:
        print(f"closed-loop: {store.summary(len(cells))}", file=sys.stderr)
    return rows


QUICK_SEEDS, QUICK_DURATION_S = (
    3,
    240.0,
)  # --quick: 2 scenarios × 3 controllers × 4 observers × 3 seeds × 240 s
DEFAULT_SEEDS, DEFAULT_DURATION_S = 12, 0.0  # full run: 12 seeds, each scenario's own duration (1800 s)


def benchmark_closed_loop(
    out_dir: str | Any,
    *,
    quick: bool = False,
    workers: int | None = None,
    n_seeds: int | None = None,
    scenarios: Sequence[str] | None = None,
    controllers: Sequence[str] | None = None,
    observers: Sequence[str] | None = None,
    duration_s: float | None = None,
    seed_base: int = DEFAULT_SEED_BASE,
    ray_address: str | None = None,
    figures: bool = True,
    progress: bool = True,
    reuse_cells: bool = True,
    reference: bool = True,
) -> dict[str, Any]:
    """Run the matrix and write ``runs.csv``, ``leaderboard.{csv,md}``, ``overall.csv``, ``summary.md``,
    ``config.json`` and the figures (``closed_loop_regret.png``, ``closed_loop_regret_vs_rmse.png``) into
    ``out_dir``; returns the config with the leaderboard, the overall ranking and the summary.

    Every finished episode is stored in ``out_dir/cells`` as it finishes (keyed by the cell and its full env
    config); run again (after a kill), only the missing episodes are computed and the tables are those of an
    uninterrupted run. ``reuse_cells=False`` recomputes every episode (still storing them).

    Seeds ``seed_base … seed_base + n_seeds − 1`` (default 12, quick 3); episodes of ``duration_s`` (default
    0 = each scenario's own duration, 1800 s; quick 240 s).
    """
    import json
    from pathlib import Path

    from drill_env.atomicio import write_text
    from drill_env.observer_bench.closed_loop_report import summary_paragraph, write_figures, write_tables

    n = (QUICK_SEEDS if quick else DEFAULT_SEEDS) if n_seeds is None else n_seeds
    if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or not 1 <= n <= 1000:
        raise ValueError(f"n_seeds (--seeds) must be an integer in [1, 1000], got {n_seeds!r}")
    if workers is not None and (not isinstance(workers, (int, np.integer)) or workers < 1):
        raise ValueError(f"workers (--workers) must be an integer >= 1, got {workers!r}")
    if duration_s is None:
        duration_s = QUICK_DURATION_S if quick else DEFAULT_DURATION_S
    dur = None if duration_s == 0 else float(duration_s)
    seeds = list(range(int(seed_base), int(seed_base) + int(n)))
    scenarios = list(scenarios or (QUICK_SCENARIOS if quick else DEFAULT_SCENARIOS))
    controllers = list(controllers or DEFAULT_CONTROLLERS)
    observers = list(observers or (QUICK_OBSERVERS if quick else DEFAULT_OBSERVERS))
    cells = make_cells(
        scenarios, controllers, observers, seeds, dur, reference=reference
    )  # checks every name
    import agents

    uses_obs = {
        agents.controller_label(c): bool(getattr(agents.make_baseline(c), "uses_observation", True))
        for c in controllers
    }
    names = list(dict.fromkeys(c.observer for c in cells if c.controller != ORACLE))
    observers = [observer_label(o) for o in names]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rows = _run_stored(cells, out, workers, ray_address, progress, reuse_cells)
    elapsed = time.perf_counter() - t0
    agg = aggregate(rows, intervals=not quick)  # --quick is a smoke test: no intervals
    ov = overall(agg, {"controller_uses_observation": uses_obs})
    durations = sorted({c.duration_s for c in cells})
    config: dict[str, Any] = {
        "quick": bool(quick),
        "seeds": seeds,
        "scenarios": scenarios,
        "controllers": list(uses_obs),
        "controller_uses_observation": uses_obs,
        "observers": observers,
        "observer_settings": {lb: observer_setting(o)._asdict() for lb, o in zip(observers, names)},
        "duration_s": durations[0] if len(durations) == 1 else durations,
        "duration_desc": (f"{durations[0]:g} s" if len(durations) == 1 else "each scenario's duration"),
        "interval": (
            "none: a quick run is a smoke test, not for inference"
            if quick
            else "paired 95 % Student-t over seeds (n - 1 degrees of freedom)"
        ),
        "ssi_threshold": SSI_THRESHOLD,
        "rmse_settle_s": RMSE_SETTLE_S,
        "workers": workers,
        "ray_address": ray_address,
        "reference": "best of the oracle (planned on the true formation) and the truth-fed run"
        if reference
        else "the truth-fed run",
        "n_cells": len(cells),
        "elapsed_s": elapsed,
    }
    text = summary_paragraph(agg, ov, config)
    write_tables(out, rows, agg, ov, config, text)
    write_text(out / "summary.md", text + "\n")
    config["figures"] = write_figures(out, agg, config, prefix="closed_loop_") if figures else []
    write_text(out / "config.json", json.dumps(config, indent=2))
    return {**config, "leaderboard": agg, "overall": ov, "summary": text}
