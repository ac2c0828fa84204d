"""Environment benchmark: steps per second of the single env and the native vector env vs SyncVectorEnv.

Run: ``python benchmarks/bench_env.py [--quick]``.

Default config (1 s control period, physics at 1e-3 s, 100 Hz sensors with the paper's noise and the Kalman
filter at the sensor rate, default scenario), a constant mid-range action. Prints the median over repeats of
env steps per second for: the single env (``DrillingEnv.step``), the native vector env of 64
(``DrillingVectorEnv``, one compiled call per step), and Gymnasium's ``SyncVectorEnv`` over 64 single envs as
the baseline, with the ratios and the real-time factor (simulated seconds per wall-clock second). One process,
one core.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import gymnasium as gym

from drill_env.envs import DrillingEnv, DrillingVectorEnv


def timed(step, n_steps: int, repeats: int, clock=time.perf_counter) -> float:  # type: ignore[no-untyped-def]
    times = []
    for _ in range(repeats):
        t0 = clock()
        for _ in range(n_steps):
            step()
        times.append(clock() - t0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--num-envs", type=int, default=64)
    a = ap.parse_args()
    repeats = 3 if a.quick else 5
    n_single = 500 if a.quick else 2000
    n_vec = 30 if a.quick else 100
    B = a.num_envs
    print(f"machine: {platform.machine()} {os.cpu_count()} cpus, Python {platform.python_version()}, "
          f"numba threads {os.environ.get('NUMBA_NUM_THREADS', 'default')}")  # fmt: skip

    env = DrillingEnv()
    env.reset(seed=0)
    act = np.array([-0.2, 0.1], dtype=np.float32)

    def single_step() -> None:
        _, _, te, tr, _ = env.step(act)
        if te or tr:
            env.reset()

    single_step()
    t = timed(single_step, n_single, repeats)
    single_rate = n_single / t
    dt = env.unwrapped.dt

    venv = DrillingVectorEnv(num_envs=B)
    venv.reset(seed=0)
    acts = np.tile(act, (B, 1))
    venv.step(acts)
    vec_rate = B * n_vec / timed(lambda: venv.step(acts), n_vec, repeats)

    sync = gym.vector.SyncVectorEnv([lambda: DrillingEnv() for _ in range(B)])
    sync.reset(seed=0)
    sync.step(acts)
    sync_rate = (
        B * n_vec / timed(lambda: sync.step(acts), max(5, n_vec // 3), repeats) * (max(5, n_vec // 3) / n_vec)
    )

    print(f"{'env':<34} {'env-steps/s':>12} {'real-time factor':>17}")
    print(f"{'DrillingEnv (single)':<34} {single_rate:>12.0f} {single_rate * dt:>17.0f}")
    print(f"{'DrillingVectorEnv (' + str(B) + ')':<34} {vec_rate:>12.0f} {vec_rate * dt:>17.0f}")
    print(f"{'SyncVectorEnv (' + str(B) + ' single envs)':<34} {sync_rate:>12.0f} {sync_rate * dt:>17.0f}")
    print(
        f"ratio native vector / SyncVectorEnv: {vec_rate / sync_rate:.1f}; vector / single: {vec_rate / single_rate:.1f}"
    )


if __name__ == "__main__":
    main()
