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
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from drill_env.observer_bench.closed_loop_names import (
    DEFAULT_CONTROLLERS,
    DEFAULT_OBSERVERS,
    DEFAULT_SCENARIOS,
    DEFAULT_SEED_BASE,
    MEASURED,
    METRICS,
    ORACLE,
    ORACLES,
    QUICK_OBSERVERS,
    QUICK_SCENARIOS,
    RAW,
    RAW_ESTIMATOR,
    REFERENCE,
    RMSE_SETTLE_S,
    SSI_THRESHOLD,
    TRUE_OBS,
    TRUTH,
    ObserverSetting,
    _check_names,
    _observer_check,
    available_observers,
    inject_truth,
    observer_label,
    observer_setting,
)
from drill_env.observer_bench.closed_loop_stats import (
    aggregate,
    driven_controllers,
    overall,
    paired_t_interval,
)

__all__ = [
    "DEFAULT_CONTROLLERS",
    "DEFAULT_OBSERVERS",
    "DEFAULT_SCENARIOS",
    "DEFAULT_SEED_BASE",
    "MEASURED",
    "METRICS",
    "ORACLE",
    "ORACLES",
    "QUICK_OBSERVERS",
    "QUICK_SCENARIOS",
    "RAW",
    "RAW_ESTIMATOR",
    "REFERENCE",
    "RMSE_SETTLE_S",
    "SSI_THRESHOLD",
    "TRUE_OBS",
    "TRUTH",
    "Cell",
    "ObserverSetting",
    "aggregate",
    "available_observers",
    "benchmark_closed_loop",
    "cell_config",
    "describe_cell",
    "driven_controllers",
    "inject_truth",
    "make_cells",
    "observer_label",
    "observer_setting",
    "overall",
    "paired_t_interval",
    "run_cell",
    "run_closed_loop",
]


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


# --quick: 2 scenarios × 3 controllers × 4 observers × 3 seeds × 240 s
QUICK_SEEDS, QUICK_DURATION_S = 3, 240.0
DEFAULT_SEEDS, DEFAULT_DURATION_S = 12, 0.0  # full run: 12 seeds, each scenario's own duration (1800 s)


def _matrix(
    quick: bool,
    n_seeds: int | None,
    workers: int | None,
    scenarios: Sequence[str] | None,
    controllers: Sequence[str],
    observers: Sequence[str] | None,
    duration_s: float | None,
    seed_base: int,
    reference: bool,
) -> tuple[list[Cell], list[int]]:
    """The cells and seeds of :func:`benchmark_closed_loop`'s arguments (defaults filled in, every value and
    name checked before any episode)."""
    n = (QUICK_SEEDS if quick else DEFAULT_SEEDS) if n_seeds is None else n_seeds
    if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or not 1 <= n <= 1000:
        raise ValueError(f"n_seeds (--seeds) must be an integer in [1, 1000], got {n_seeds!r}")
    if workers is not None and (not isinstance(workers, (int, np.integer)) or workers < 1):
        raise ValueError(f"workers (--workers) must be an integer >= 1, got {workers!r}")
    if duration_s is None:
        duration_s = QUICK_DURATION_S if quick else DEFAULT_DURATION_S
    dur = None if duration_s == 0 else float(duration_s)
    seeds = list(range(int(seed_base), int(seed_base) + int(n)))
    cells = make_cells(
        list(scenarios or (QUICK_SCENARIOS if quick else DEFAULT_SCENARIOS)),
        list(controllers),
        list(observers or (QUICK_OBSERVERS if quick else DEFAULT_OBSERVERS)),
        seeds,
        dur,
        reference=reference,
    )  # checks every name
    return cells, seeds


def _run_config(
    cells: Sequence[Cell],
    seeds: list[int],
    controllers: Sequence[str],
    quick: bool,
    workers: int | None,
    ray_address: str | None,
    reference: bool,
) -> dict[str, Any]:
    """``config.json`` of a run (what the tables and the summary say about it; ``elapsed_s`` NaN until the run
    has been timed)."""
    import agents

    scenarios = list(dict.fromkeys(c.scenario for c in cells))  # the given order (no name twice)
    uses_obs = {
        agents.controller_label(c): bool(getattr(agents.make_baseline(c), "uses_observation", True))
        for c in controllers
    }
    names = list(dict.fromkeys(c.observer for c in cells if c.controller != ORACLE))
    observers = [observer_label(o) for o in names]
    durations = sorted({c.duration_s for c in cells})
    return {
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
        "elapsed_s": math.nan,
    }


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

    controllers = list(controllers or DEFAULT_CONTROLLERS)
    cells, seeds = _matrix(
        quick, n_seeds, workers, scenarios, controllers, observers, duration_s, seed_base, reference
    )
    config = _run_config(cells, seeds, controllers, quick, workers, ray_address, reference)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rows = _run_stored(cells, out, workers, ray_address, progress, reuse_cells)
    config["elapsed_s"] = time.perf_counter() - t0
    agg = aggregate(rows, intervals=not quick)  # --quick is a smoke test: no intervals
    ov = overall(agg, {"controller_uses_observation": config["controller_uses_observation"]})
    text = summary_paragraph(agg, ov, config)
    write_tables(out, rows, agg, ov, config, text)
    write_text(out / "summary.md", text + "\n")
    config["figures"] = write_figures(out, agg, config, prefix="closed_loop_") if figures else []
    write_text(out / "config.json", json.dumps(config, indent=2))
    return {**config, "leaderboard": agg, "overall": ov, "summary": text}
