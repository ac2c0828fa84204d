"""`drill_env/RopControlDeviated-v0` speed: env-steps/s single and vector-64 on one core, beside the lumped env.

Run: ``python benchmarks/bench_deviated.py [--quick] [--rounds 3] [--ppo STEPS] [--results PATH]``.

Each env steps a fixed action (60 kN, 120 rpm) after a warm-up step (compilation); CPU time of this process
(``time.process_time``, one numba thread) and wall time, medians of ``--rounds`` interleaved rounds, so other load on
a shared machine inflates the wall figures but not the CPU ones. Reported: env-steps/s, the real-time factor
(simulated seconds per CPU second: env-steps/s × the 1 s control period), the distributed string's element count and
element-substeps/s inside the env (500 substeps of 2 ms per step), and the ratios to the lumped
``drill_env/RopControl-v0`` measured in the same rounds. The deviated vector env runs twice: on its env-innermost
loop (:mod:`drill_env.rig.loop_distributed_soa`, what it uses) and on the scalar loop (one string after the other,
what it used before issue 23), same results, so the speed-up of the layout is measured in the same process.

``--ppo STEPS``: RL on the deviated task — stable-baselines3 PPO (``MlpPolicy``, n_steps 64) learning for STEPS
env-steps through the SB3 VecEnv of 64 deviated envs (``training.vec_env.make_vec_env``), CPU env-steps/s of the
whole loop (sampling + updates) and of the sampling alone (``collect_rollouts``).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import gymnasium as gym
import numpy as np

import drill_env  # noqa: F401
from drill_env.envs import setpoints_to_action

IDS = {"lumped": "drill_env/RopControl-v0", "distributed": "drill_env/RopControlDeviated-v0"}


def _single(env_id: str, n: int) -> tuple[float, float]:
    env = gym.make(env_id)
    env.reset(seed=0)
    a = setpoints_to_action(60e3, 120.0, env.unwrapped.config)
    env.step(a)
    c, w = time.process_time(), time.perf_counter()
    for _ in range(n):
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return n / (time.process_time() - c), n / (time.perf_counter() - w)


def _vector(env_id: str, n: int, b: int = 64, soa: bool = True) -> tuple[float, float]:
    env = gym.make_vec(env_id, num_envs=b, vectorization_mode="vector_entry_point", num_threads=1)
    if not soa:
        env.unwrapped.sim.dist.soa = False
    env.reset(seed=0)
    cfg = gym.make(env_id).unwrapped.config
    a = np.repeat(setpoints_to_action(60e3, 120.0, cfg)[None], b, 0)
    env.step(a)
    c, w = time.process_time(), time.perf_counter()
    for _ in range(n):
        env.step(a)
    return n * b / (time.process_time() - c), n * b / (time.perf_counter() - w)


def ppo_rate(steps: int, b: int = 64) -> tuple[float, float]:
    """(env-steps/s of PPO's learn, of its rollout collection alone), CPU time, on 64 deviated envs."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)  # one core, like the env (CPU time counts every thread)

    from training.vec_env import make_vec_env

    venv = make_vec_env(IDS["distributed"], b, seed=0)
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=512, n_epochs=2, verbose=0, seed=0, device="cpu")
    model.learn(b * 64)  # warm-up (compilation, the first rollout)
    t = time.process_time()
    model.learn(steps, reset_num_timesteps=False)
    learn = steps / (time.process_time() - t)
    from stable_baselines3.common.callbacks import CallbackList

    cb = CallbackList([])
    cb.init_callback(model)
    t = time.process_time()
    model.collect_rollouts(model.env, cb, model.rollout_buffer, n_rollout_steps=64)
    return learn, 64 * b / (time.process_time() - t)


MODES = ("single", "vector64", "vector64_scalar_loop")


def measure(rounds: int, quick: bool) -> dict[tuple[str, str], tuple[float, float]]:
    """Medians (CPU, wall env-steps/s) of each env and mode over interleaved rounds."""
    n1, nv = (100, 4) if quick else (600, 20)
    res: dict[tuple[str, str], list[tuple[float, float]]] = {}
    for _ in range(rounds):
        for name, env_id in IDS.items():
            k = 1 if name == "distributed" else 10
            res.setdefault((name, "single"), []).append(_single(env_id, k * n1))
            res.setdefault((name, "vector64"), []).append(_vector(env_id, k * nv))
            if name == "distributed":
                res.setdefault((name, MODES[2]), []).append(_vector(env_id, nv, soa=False))
    return {
        key: (statistics.median(r[0] for r in v), statistics.median(r[1] for r in v))
        for key, v in res.items()
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer steps")
    ap.add_argument("--rounds", type=int, default=3, help="interleaved rounds (median reported)")
    ap.add_argument("--ppo", type=int, default=0, help="also time SB3 PPO for this many env-steps (0: skip)")
    ap.add_argument("--results", default=None, help="write the figures as a drill_env.published file")
    args = ap.parse_args()
    load0 = os.getloadavg()[0]
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
          f"load average {load0:.1f}; one numba thread")  # fmt: skip
    med = measure(args.rounds, args.quick)
    n_el = gym.make(IDS["distributed"]).unwrapped.sim.dist.n_elements
    print(f"distributed string: {n_el} elements (≤ 30 m), 500 substeps of 2 ms per 1 s step")
    print(f"{'env':<12} {'mode':<21} {'CPU steps/s':>12} {'wall steps/s':>13} {'M el-substeps/s':>16}")
    rows = []
    for (name, mode), (cpu, wall) in med.items():
        els = cpu * 500 * (n_el if name == "distributed" else 1) / 1e6
        print(f"{name:<12} {mode:<21} {cpu:>12,.0f} {wall:>13,.0f} {els:>16.1f}")
        rows.append([IDS[name], mode.replace("_", " "), cpu, els])
    d, lu = (lambda m: med["distributed", m][0]), (lambda m: med["lumped", m][0])
    values = {
        "vector_vs_single": d("vector64") / d("single"),
        "vector_vs_scalar_loop": d("vector64") / d(MODES[2]),
        "single_vs_lumped_single": d("single") / lu("single"),
        "vector_vs_lumped_vector": d("vector64") / lu("vector64"),
        "deviated_single": d("single"),
        "deviated_vector64": d("vector64"),
        "lumped_single": lu("single"),
    }
    for k, v in values.items():
        print(f"{k}: {v:,.3f}")
    if args.ppo:
        values["ppo_learn"], values["ppo_sampling"] = ppo_rate(args.ppo)
        print(f"PPO on 64 deviated envs: {values['ppo_learn']:,.0f} env-steps/s learning (sampling + updates), "
              f"{values['ppo_sampling']:,.0f} sampling alone (CPU time)")  # fmt: skip
    if args.results:
        from drill_env.published import record, table

        cmd = f"python benchmarks/bench_deviated.py --rounds {args.rounds} --ppo {args.ppo} --results {args.results}"
        tab = table(
            ["env", "mode", "env-steps/s (CPU)", "M element-substeps/s"], rows, [None, None, ",.0f", ".1f"]
        )
        fm = {k: (",.0f" if v > 50 else ".2f") for k, v in values.items()}
        record(args.results, name="deviated_speed", command=cmd, method="cpu", values=values, formats=fm,
               notes=f"one numba thread; medians of {args.rounds} interleaved rounds; load average {load0:.1f} "
                     f"before, {os.getloadavg()[0]:.1f} after", tables={"rates": tab})  # fmt: skip
        print(f"results written to {args.results}")


if __name__ == "__main__":
    main()
