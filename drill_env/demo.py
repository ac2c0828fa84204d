"""``drill-env demo``: the main job on built-in defaults.

One episode of a baseline controller (the step-test ROP seeker of :mod:`agents.rop_seeker`, which acts on the
*estimated* ROP) on the default scenario of ``drill_env/RopControl-v0``. Writes into ``out``:

* ``demo_episode.png`` — strip charts: true vs estimated ROP, depth error of measured and corrected MD, WOB and
  torque, RPM and stick-slip, rock strength and bit wear (:func:`drill_env.render.figures.demo_figure`);
* ``demo_log.csv`` — one row per control step: time, action, setpoints, every observation entry, the reward and
  every ``info`` channel;
* ``summary.json`` — metres drilled, mean true and estimated ROP, the estimator's ROP error, stick-slip time,
  torque-limit violations, how the episode ended and the run time.
"""

from __future__ import annotations

import csv
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.atomicio import atomic_open, write_text
from drill_env.envs import OBS_FIELDS, DrillingEnv

COMPILE_NOTE_S = 2.0  # a first step slower than this was numba compiling (first run only; cached after)


def _controller(name: str, env: DrillingEnv) -> Any:
    try:
        from agents import make_baseline
    except ImportError as exc:  # pragma: no cover - agents ships with drill_env
        raise ImportError(
            "the demo's controller lives in the `agents` package installed with drill_env"
        ) from exc
    return make_baseline(name, config=env.config)


def _episode(
    env: DrillingEnv, agent: Any, seed: int, progress: bool
) -> tuple[list[list[float]], list[str], str, float]:
    """Run one episode: (rows of action, observation, reward and info; the info keys; how it ended; start depth)."""
    obs, info = env.reset(seed=seed)
    depth0 = info["bit_depth_true_m"]
    n_steps = round(env.sim.duration[0] / env.dt)
    rows: list[list[float]] = []
    info_keys: list[str] | None = None
    episode_start = np.array([True])
    end = "time limit"
    bar: Any = None
    for k in range(n_steps):
        if k == 1 and progress:  # after the first step, which compiles the kernels on a first run: a sane ETA
            from tqdm.auto import tqdm

            bar = tqdm(total=n_steps, initial=1, desc="demo episode (1 s steps)", unit="step")
        action, _ = agent.predict(obs, episode_start=episode_start, deterministic=True)
        episode_start = np.array([False])
        t_step = time.perf_counter()
        obs, reward, terminated, truncated, info = env.step(action)
        if k == 0 and time.perf_counter() - t_step > COMPILE_NOTE_S:
            print(
                f"demo: compiled the numba kernels in {time.perf_counter() - t_step:.0f} s (first run only)"
            )
        if bar is not None:
            bar.update(1)
        if info_keys is None:
            info_keys = [k for k, v in info.items() if not isinstance(v, str)]  # no name
        rows.append([*np.asarray(action, dtype=float).ravel().tolist(), *obs.tolist(), reward,
                     *(float(info[k]) for k in info_keys)])  # fmt: skip
        if terminated or truncated:
            end = (
                "bit worn out" if info["worn_out"] else "torque trip" if info["torque_trip"] else "time limit"
            )
            break
    if bar is not None:
        bar.close()
    assert info_keys is not None
    return rows, info_keys, end, depth0


def run_demo(
    out: Path,
    *,
    seed: int = 0,
    progress: bool = True,
    controller: str = "rop_seeker",
    scenario: str = "default",
) -> dict[str, Any]:
    """Run the demo episode and write its figure, log and summary into ``out`` (see the module docstring)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    env = DrillingEnv(scenario=scenario)
    agent = _controller(controller, env)
    rows, info_keys, end, depth0 = _episode(env, agent, seed, progress)
    elapsed = time.perf_counter() - t0
    header = ["action_wob", "action_rpm", *[f"obs_{f[0]}" for f in OBS_FIELDS], "reward", *info_keys]
    with atomic_open(out / "demo_log.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)
    log = np.array(rows)
    col = {k: log[:, i] for i, k in enumerate(header)}
    rop_err = col["rop_est_error_m_per_h"][30:]  # after the filter's start-up
    summary = {
        "controller": controller,
        "scenario": scenario,
        "seed": seed,
        "steps": len(rows),
        "episode_end": end,
        "metres_drilled": float(col["bit_depth_true_m"][-1] - depth0),
        "mean_rop_true_m_per_h": float(np.mean(col["rop_true_m_per_h"])),
        "mean_rop_est_m_per_h": float(np.mean(col["rop_est_m_per_h"])),
        "rop_est_rmse_m_per_h": float(np.sqrt(np.mean(rop_err**2))) if rop_err.size else float("nan"),
        "stick_slip_time_fraction": float(np.mean(col["stick_slip_index"] > 0.5)),
        "torque_limit_violations": int(np.sum(col["torque_over_limit"] > 0.5)),
        "final_md_error_uncorrected_m": float(col["md_error_uncorrected_m"][-1]),
        "final_md_error_corrected_m": float(col["md_error_corrected_m"][-1]),
        "run_time_s": elapsed,
    }
    write_text(out / "summary.json", json.dumps(summary, indent=2))
    from drill_env.render.figures import demo_figure

    demo_figure(
        col,
        out / "demo_episode.png",
        title=f"drill-env demo: {controller} on '{scenario}' (seed {seed}): {summary['metres_drilled']:.1f} m "
        f"in {len(rows) / 60:.0f} min, ended by {end}",
        wear_max_mm=1e3 * env.config.rig.wear.max_wear_flat_m,
        torque_limit_knm=1e-3 * env.config.rig.torque_limit_nm,
    )
    print(
        f"demo: {controller} drilled {summary['metres_drilled']:.1f} m in {len(rows)} s "
        f"(mean true ROP {summary['mean_rop_true_m_per_h']:.1f} m/h, estimated {summary['mean_rop_est_m_per_h']:.1f}"
        f" m/h; ended by {end}); written to {out} in {elapsed:.1f} s"
    )
    return summary
