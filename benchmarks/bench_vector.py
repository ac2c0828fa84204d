"""Vector env: scaling over cores and where the time of a step goes.

Run: ``python benchmarks/bench_vector.py [--quick] [--num-envs 64]``.

For the native vector env (default config: 1 s control period, 2 ms physics = 500 substeps per step, 100 Hz
sensors, the paper's KF) it prints env-steps/s with 1 and with all of numba's threads (the speed-up is the ratio,
the same process, wall clock), the bare batch physics kernel (``step_batch``, substeps/s) as the reference, the
vector env's substep throughput as a fraction of it (CPU time, one thread), and the time per step by stage: setpoints (pre_step), rig + physics +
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
from drill_env.params import paper_table2
from drill_env.physics.lumped import LumpedState, pack_params, set_steady_state, step_batch

ACTION = np.array([0.3, 0.4], dtype=np.float32)  # 101 kN, 152 rpm: steady drilling in the first layer


def env_rate(b: int, threads: int, n: int, repeats: int, clock=time.perf_counter) -> float:
    venv = DrillingVectorEnv(b, num_threads=threads)
    venv.reset(seed=0)
    acts = np.tile(ACTION, (b, 1))
    venv.step(acts)
    times = []
    for _ in range(repeats):
        t0 = clock()
        for _ in range(n):
            venv.step(acts)
        times.append(clock() - t0)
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
        t0 = time.process_time()
        step_batch(st, params, n_steps=n_steps, **kw)
        ts.append(time.process_time() - t0)
    return b * n_steps / statistics.median(ts)


def breakdown(b: int, n: int) -> dict[str, float]:
    """Share of each stage in the vector env's step, one thread, from cProfile's own time of the compiled calls
    (a compiled call's time is all its own) over ``n`` real steps; the rest is the Python around them."""
    import cProfile
    import pstats

    venv = DrillingVectorEnv(b, num_threads=1)
    venv.reset(seed=0)
    acts = np.tile(ACTION, (b, 1))
    venv.step(acts)
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(n):
        venv.step(acts)
    prof.disable()
    st = pstats.Stats(prof).stats  # type: ignore[attr-defined]
    total = sum(v[2] for v in st.values())  # tottime summed = the profiled run
    names = {
        "pre_step": "pre_step",
        "rig_physics_sensing": "control_step",
        "sensor draws (begin)": "begin",
        "measure + KF + finish": "post_step_paper_kf",
    }
    out = {k: sum(v[2] for key, v in st.items() if key[2].startswith(fn)) / total for k, fn in names.items()}
    out["python around them"] = 1.0 - sum(out.values())
    return out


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
    one = env_rate(b, 1, n, reps, clock=time.process_time)
    print(f"DrillingVectorEnv({b}), 1 thread: {one:,.0f} env-steps/s = {one * substeps / 1e6:.1f} M substeps/s "
          f"({one * substeps / kern:.2f}x the bare kernel)")  # fmt: skip
    bd = breakdown(b, 4 * n)
    print(f"share of the step by stage, 1 thread ({b} envs; cProfile own time of the compiled calls):")
    for k, v in bd.items():
        print(f"  {k:<24} {v:6.1%}")

    if cores > 1:  # wall time: the speed-up is what a user waits for (a loaded machine shows its load here)
        r1 = env_rate(b, 1, n, reps)
        rn = env_rate(b, cores, n, reps)
        print(
            f"wall clock: 1 thread {r1:,.0f}, {cores} threads {rn:,.0f} env-steps/s: speed-up {rn / r1:.2f}x"
        )


if __name__ == "__main__":
    main()
