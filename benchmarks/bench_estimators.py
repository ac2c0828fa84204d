"""Estimator cost inside the env: env steps per second of the single env with each estimator in the loop.

Run: ``python benchmarks/bench_estimators.py [--quick] [--scenario NAME] [--estimators a,b]``.

One ``DrillingVectorEnv`` of one env per estimator (``DrillingEnvConfig(estimator=...)``; the default scenario:
1 s control period, 100 Hz sensors, so 100 observer samples per env step), a constant mid-range action. The
estimators are timed interleaved, repeat by repeat, against the compiled default (``kf_paper``) in the same
process, so machine load hits them alike; prints the median env-steps/s over the repeats, the median per-repeat
ratio to ``kf_paper`` and the estimator's own cost per env step (env step time minus the compiled default's,
i.e. what the observer adds above the compiled KF). ``observation="true"`` and ``"measured"`` run the compiled
KF too and are listed for completeness. One process, one core; the machine may be shared (say so with the
numbers).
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

from drill_env.envs import DrillingEnvConfig, DrillingVectorEnv
from drill_env.envs.estimator import DEFAULT_ESTIMATOR, causal_observers

SLOW = ("pf",)  # the particle filter: about 40 µs per sample, left out unless asked for


def make_env(scenario: str, estimator: str, observation: str = "estimated") -> DrillingVectorEnv:
    cfg = DrillingEnvConfig.for_scenario(scenario, estimator=estimator, observation=observation)
    env = DrillingVectorEnv(num_envs=1, config=cfg)
    env.reset(seed=0)
    return env


def time_steps(env: DrillingVectorEnv, n_steps: int, act: np.ndarray) -> float:
    """Wall seconds of ``n_steps`` env steps (re-seeded when an episode ends)."""
    t0 = time.perf_counter()
    for _ in range(n_steps):
        _, _, te, tr, _ = env.step(act)
        if te[0] or tr[0]:
            env.reset(seed=0)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer steps and repeats")
    ap.add_argument("--scenario", default="default", help="env scenario (default: default, 100 Hz sensors)")
    ap.add_argument("--estimators", default=None, help="comma-separated (default: every causal one but pf)")
    a = ap.parse_args()
    repeats = 3 if a.quick else 5
    n_steps = 40 if a.quick else 200
    names = (
        [s for s in a.estimators.split(",") if s]
        if a.estimators
        else [n for n in causal_observers() if n not in SLOW]
    )
    if DEFAULT_ESTIMATOR in names:
        names.remove(DEFAULT_ESTIMATOR)
    cases = [(DEFAULT_ESTIMATOR, "estimated")] + [(n, "estimated") for n in names]
    cases += [(DEFAULT_ESTIMATOR, "true"), (DEFAULT_ESTIMATOR, "measured")]
    print(
        f"machine: {platform.machine()} {os.cpu_count()} cpus, Python {platform.python_version()}; "
        f"scenario {a.scenario!r}; {n_steps} env steps x {repeats} repeats, interleaved; load average "
        f"{os.getloadavg()[0]:.1f}"
    )
    act = np.array([[-0.2, 0.1]], dtype=np.float32)
    envs = {c: make_env(a.scenario, *c) for c in cases}
    spp = envs[cases[0]].config.samples_per_step
    for env in envs.values():  # warm-up: numba loads, first-step allocations
        time_steps(env, 5, act)
    times: dict[tuple[str, str], list[float]] = {c: [] for c in cases}
    for _ in range(repeats):
        for c, env in envs.items():
            times[c].append(time_steps(env, n_steps, act))
    base = times[cases[0]]
    print(f"{'estimator':<22s} {'env-steps/s':>12s} {'ratio to kf_paper':>18s} {'added µs/env-step':>18s} "
          f"{'added µs/sample':>16s}")  # fmt: skip
    for c in cases:
        label = c[0] if c[1] == "estimated" else f"observation={c[1]}"
        if c == cases[0]:
            label += " (compiled)"
        rate = n_steps / statistics.median(times[c])
        ratio = statistics.median(b / t for b, t in zip(base, times[c], strict=True))
        added = statistics.median((t - b) / n_steps * 1e6 for b, t in zip(base, times[c], strict=True))
        print(f"{label:<22s} {rate:12.0f} {ratio:18.3f} {added:18.0f} {added / spp:16.1f}")


if __name__ == "__main__":
    main()
