"""The native vector env's default thread count against one thread, on an idle machine and beside a busy process.

Run: ``python benchmarks/bench_threads.py [--rounds 5] [--steps 300] [--results docs/results/threads.json]``.

Each configuration runs in a fresh process (the OpenMP runtime reads its settings once, at its start): the vector
env of 64 envs (``gym.make_vec(..., vectorization_mode="vector_entry_point")``) stepped ``--steps`` times after a
warm-up, timed in wall-clock time (threads exist to cut wall time). Configurations: ``num_threads=1``; the
default (``num_threads`` not given, i.e. what a user gets); and two threads with numba's OpenMP layer waiting
actively (``OMP_WAIT_POLICY=active``: what a user who opts into threads, ``num_threads="auto"`` or 2, gets from
numba's OpenMP layer; drill_env sets no wait policy, it defaults to one thread instead). Each runs
with the machine otherwise idle and with one CPU-bound process beside it (``python -c "while True: pass"``,
started by this script), in interleaved rounds; printed: medians and the ratio of each to ``num_threads=1`` in the
same condition.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = """
import json, sys, time
import numpy as np
import gymnasium as gym
import drill_env
kw = json.loads(sys.argv[1]); steps = int(sys.argv[2])
envs = gym.make_vec("drill_env/RopControl-v0", num_envs=64, vectorization_mode="vector_entry_point", **kw)
envs.reset(seed=0)
a = np.tile(np.array([0.6, 0.5], dtype=np.float32), (64, 1))
for _ in range(30):
    envs.step(a)
t0 = time.perf_counter()
for _ in range(steps):
    envs.step(a)
dt = time.perf_counter() - t0
print(json.dumps({"env_steps_per_s": 64 * steps / dt, "threads": envs.unwrapped.sim.num_threads
                  if hasattr(envs.unwrapped, "sim") else None}))
"""

CONFIGS = {
    "num_threads=1": ({"num_threads": 1}, {}),
    "default": ({}, {}),
    "2 threads, active OpenMP waiting": ({"num_threads": 2}, {"OMP_WAIT_POLICY": "active"}),
}


def run_child(kw: dict, env: dict, steps: int) -> dict:
    out = subprocess.run(
        [sys.executable, "-c", CHILD, json.dumps(kw), str(steps)],
        cwd=ROOT, env={**os.environ, **env}, capture_output=True, text=True, check=True,
    )  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--results", default=None)
    a = p.parse_args(argv)
    res: dict[tuple[str, str], list[float]] = {}
    for cond in ("idle", "one busy process"):
        hog = None
        if cond != "idle":
            hog = subprocess.Popen([sys.executable, "-c", "while True: pass"])
            time.sleep(1.0)
        try:
            for _ in range(a.rounds):
                for name, (kw, env) in CONFIGS.items():
                    r = run_child(kw, env, a.steps)
                    res.setdefault((cond, name), []).append(r["env_steps_per_s"])
        finally:
            if hog is not None:
                hog.kill()
                hog.wait()
    rows = []
    for cond in ("idle", "one busy process"):
        base = statistics.median(res[(cond, "num_threads=1")])
        for name in CONFIGS:
            m = statistics.median(res[(cond, name)])
            rows.append([cond, name, m, m / base])
            print(f"{cond:<18} {name:<36} {m:>10,.0f} env-steps/s  {m / base:5.2f}x one thread")
    if a.results:
        sys.path.insert(0, str(ROOT))
        from drill_env.published import record, table

        load = os.getloadavg()[0]
        record(
            a.results, name="threads", method="wall",
            command=f"python benchmarks/bench_threads.py --rounds {a.rounds} --steps {a.steps} --results {a.results}",
            notes=f"64 envs; medians of {a.rounds} interleaved rounds; load average {load:.1f} at the end",
            values={
                "default_vs_one_busy": next(r[3] for r in rows if r[0] != "idle" and r[1] == "default"),
                "default_vs_one_idle": next(r[3] for r in rows if r[0] == "idle" and r[1] == "default"),
            },
            formats={"default_vs_one_busy": ".2f", "default_vs_one_idle": ".2f"},
            tables={"threads": table(["machine", "configuration", "env-steps/s (median)", "vs num_threads=1"],
                                     rows, [None, None, ",.0f", ".2f"])},
        )  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
