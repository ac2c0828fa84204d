"""Vector env: scaling over cores and where the time of a step goes.

Run: ``python benchmarks/bench_vector.py [--quick] [--num-envs 64]``.

For the native vector env (default config: 1 s control period, 2 ms physics = 500 substeps per step, 100 Hz
sensors, the paper's KF) it prints env-steps/s with 1 and with all of numba's threads (the speed-up is the ratio,
the same process), the bare batch physics kernel (``step_batch``, substeps/s) as the reference, the vector env's
substep throughput as a fraction of it, and the time per step by stage: setpoints (pre_step), rig + physics +
sensing loop, measurement, estimator, observation/reward/info (finish_step) and the Python around them.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from drill_env.envs import DrillingVectorEnv
from drill_env.envs import step as _step
from drill_env.params import paper_table2
from drill_env.physics.lumped import LumpedState, pack_params, set_steady_state, step_batch
from drill_env.rig import loop


def env_rate(b: int, threads: int, n: int, repeats: int) -> float:
    venv = DrillingVectorEnv(b, num_threads=threads)
    venv.reset(seed=0)
    acts = np.tile(np.array([0.3, 0.4], dtype=np.float32), (b, 1))
    venv.step(acts)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            venv.step(acts)
        times.append(time.perf_counter() - t0)
    return b * n / statistics.median(times)


def kernel_rate(b: int, n_steps: int, repeats: int) -> float:
    row = pack_params(paper_table2())
    st = LumpedState.zeros(b)
    for i in range(b):
        set_steady_state(st, i, row, top_speed_m_per_s=0.01, rotary_speed_rad_per_s=10.5, rock_energy_pa=60e6)
    params = np.repeat(row[None], b, 0)
    kw = dict(rock_energy_pa=np.full(b, 60e6), top_speed_m_per_s=np.full(b, 0.01),
              rotary_speed_rad_per_s=np.full(b, 10.5), dt_s=2e-3)  # fmt: skip
    step_batch(st, params, n_steps=100, **kw)
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        step_batch(st, params, n_steps=n_steps, **kw)
        ts.append(time.perf_counter() - t0)
    return b * n_steps / statistics.median(ts)


def breakdown(b: int, n: int) -> dict[str, float]:
    """Median seconds per step of each stage, one thread (the stages of BatchDrillingSim.step, timed apart)."""
    venv = DrillingVectorEnv(b, num_threads=1)
    venv.reset(seed=0)
    sim = venv.sim
    wob = np.full(b, 80e3)
    rpm = np.full(b, 120.0)
    sim.step(wob, rpm)
    stages: dict[str, list[float]] = {k: [] for k in ("pre_step", "rig_physics_sensing", "measurement", "estimator",
                                                      "finish_step", "total")}  # fmt: skip
    st = sim.state
    for _ in range(n):
        t0 = time.perf_counter()
        _step.pre_step(sim.settings, sim.env, sim.rig_state, sim.params, st.rec, sim.layers, wob, rpm)
        t1 = time.perf_counter()
        sensors, counts = sim.bank.begin(sim.samples)
        loop.control_step(
            sim.loop_settings,
            sim.params,
            sim.rig,
            sim.rig_state,
            st.rec,
            st.surf,
            sim.env["eps_pa"],
            sim.true_buf,
            sim.stats,
            sensors,
            sim.meas_buf,
            sim.env["time_s"],
            sim.env["heave_phase"],
        )
        sim.bank.end(sensors, counts)
        t2 = time.perf_counter()
        _step.measure_step(sim.settings, sim.env, sim.rig_state, sim.params, sim.meas_buf, sim.y_buf)
        t3 = time.perf_counter()
        sim.estimator.run(sim.y_buf, sim.est)
        t4 = time.perf_counter()
        _step.finish_step(sim.settings, sim.env, sim.rig_state, sim.params, st.rec, sim.stats, sim.meas_buf, sim.est,
                          sim.y_buf, sim.last_meas, sim.layers, sim.obs_low, sim.obs_high, sim.obs_buf,
                          sim.reward_buf, sim.term_buf, sim.trunc_buf, sim.info_buf)  # fmt: skip
        t5 = time.perf_counter()
        for k, v in zip(("pre_step", "rig_physics_sensing", "measurement", "estimator", "finish_step"),
                        (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4)):  # fmt: skip
            stages[k].append(v)
        t6 = time.perf_counter()
        venv.step(np.tile(np.array([0.0, 0.0], dtype=np.float32), (b, 1)))
        stages["total"].append(time.perf_counter() - t6)
    return {k: statistics.median(v) for k, v in stages.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--num-envs", type=int, default=64)
    a = ap.parse_args()
    b = a.num_envs
    n, reps = (10, 3) if a.quick else (40, 5)
    cores = int(numba.config.NUMBA_NUM_THREADS)
    print(f"machine: {platform.machine()} {os.cpu_count()} cpus, Python {platform.python_version()}, "
          f"numba {numba.__version__} ({cores} threads, layer {numba.config.THREADING_LAYER})")  # fmt: skip
    substeps = 500  # per env-step at the default config
    kern = kernel_rate(b, 500 if a.quick else 2000, reps)
    print(f"bare batch kernel step_batch ({b} strings, 1 thread): {kern / 1e6:.1f} M substeps/s")
    rates = {}
    for t in sorted({1, cores}):
        rates[t] = env_rate(b, t, n, reps)
        print(f"DrillingVectorEnv({b}), {t} thread(s): {rates[t]:,.0f} env-steps/s = "
              f"{rates[t] * substeps / 1e6:.1f} M substeps/s ({rates[t] * substeps / kern:.2f}x the bare kernel)")  # fmt: skip
    if cores > 1:
        print(f"speed-up 1 -> {cores} threads: {rates[cores] / rates[1]:.2f}x")
    bd = breakdown(b, n)
    total = bd["total"]
    print(f"time per step by stage, 1 thread ({b} envs; total {total * 1e3:.2f} ms):")
    for k in ("pre_step", "rig_physics_sensing", "measurement", "estimator", "finish_step"):
        print(f"  {k:<22} {bd[k] * 1e3:7.3f} ms  {bd[k] / total:6.1%}")
    rest = total - sum(bd[k] for k in bd if k != "total")
    print(f"  {'python around them':<22} {rest * 1e3:7.3f} ms  {rest / total:6.1%}")


if __name__ == "__main__":
    main()
