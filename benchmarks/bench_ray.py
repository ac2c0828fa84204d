"""Ray benchmark: RLlib sampling throughput per env runner and in total, against SB3 PPO measured back to back in
the same run, and Ray's overhead per evaluation cell.

Run: ``python benchmarks/bench_ray.py [--quick] [--envs-per-runner 16] [--address ADDR]``.

1. **RLlib** (current API stack, PPO, the project's native vector env in each runner through
   ``gym_env_vectorize_mode="vector_entry_point"``): env steps/s sampled by one runner alone, and by 1 and 2
   runners at once (each runner's own rate and the total over the wall time of the parallel call); one full
   training iteration (sampling + learner, 10 epochs) in env steps/s.
2. **SB3 PPO** in this process, one core (torch 1 thread, ``NUMBA_NUM_THREADS=1`` unless set), the same envs per
   process (``training.vec_env``, one batch simulator) and the same network: the sampling loop of
   ``collect_rollouts`` (policy forward + VecEnv step) and one ``learn`` iteration with the same rollout and
   update sizes; measured before Ray starts and again after RLlib (back to back).
3. **Ray task overhead** per cell of :func:`drill_env.parallel.run_cells`: an empty cell (round trip of one task,
   and throughput of many), and a real evaluation cell (``training.evaluate``'s ``_episode_cell``: the constant
   baseline over N seeds), serial vs Ray with the CPUs of the machine, plus the first-call cost on a fresh worker
   (importing the package and loading the numba cache). The break-even cell length is printed.

Medians over repeats. The machine may be shared: run it when it is quiet and compare only numbers of one run.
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
# one numba thread per process (before numba is imported): SB3 here and every Ray worker (they inherit it) step
# their batch on one core, so "per runner" and "SB3, one process" compare one core with one core
os.environ.setdefault("NUMBA_NUM_THREADS", "1")

ENV_ID = "drill_env/RopControl-v0"


def _sample(runner, n: int):  # runs inside an env runner
    t0 = time.perf_counter()
    eps = runner.sample(num_timesteps=n, explore=True)
    dt = time.perf_counter() - t0
    return sum(len(e) for e in eps), dt


def rllib_part(n_runners: int, m: int, frag: int, repeats: int) -> dict[str, float]:
    from training.rllib import build_config

    hp = {"rollout_fragment_length": frag, "minibatch_size": min(2048, n_runners * m * frag)}
    algo = build_config(
        "PPO", ENV_ID, num_env_runners=n_runners, num_envs_per_env_runner=m, hp=hp
    ).build_algo()
    group = algo.env_runner_group
    n = m * frag
    group.foreach_env_runner(lambda w: _sample(w, n), local_env_runner=False)  # warm-up: reset, compile
    per, walls, totals = [], [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = group.foreach_env_runner(lambda w: _sample(w, n), local_env_runner=False)
        wall = time.perf_counter() - t0
        per += [k / dt for k, dt in res]
        walls.append(wall)
        totals.append(sum(k for k, _ in res) / wall)
    prev = algo.train()["env_runners"]["num_env_steps_sampled_lifetime"]  # warm-up (counts the samples above)
    it = []
    for _ in range(max(2, repeats // 2)):
        t0 = time.perf_counter()
        life = algo.train()["env_runners"]["num_env_steps_sampled_lifetime"]
        it.append((life - prev) / (time.perf_counter() - t0))
        prev = life
    algo.stop()
    return {
        "per_runner": statistics.median(per),
        "total": statistics.median(totals),
        "iteration": statistics.median(it),
    }


def sb3_part(m: int, frag: int, repeats: int) -> dict[str, float]:
    import torch
    from stable_baselines3 import PPO

    from training.vec_env import make_vec_env

    torch.set_num_threads(1)
    venv = make_vec_env(ENV_ID, m, seed=0)
    pk = dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=torch.nn.Tanh)
    model = PPO(
        "MlpPolicy", venv, n_steps=frag, batch_size=min(2048, m * frag), n_epochs=10, policy_kwargs=pk,
        device="cpu", seed=0,
    )  # fmt: skip
    obs = venv.reset()
    rates = []
    for rep in range(repeats + 1):
        t0 = time.perf_counter()
        for _ in range(frag):
            with torch.no_grad():
                a, _, _ = model.policy(torch.as_tensor(obs))
            obs, _, _, _ = venv.step(np.clip(a.numpy(), -1.0, 1.0))
        if rep:  # the first is the warm-up
            rates.append(m * frag / (time.perf_counter() - t0))
    it = []
    for _ in range(max(2, repeats // 2)):
        t0 = time.perf_counter()
        model.learn(total_timesteps=m * frag, reset_num_timesteps=False)
        it.append(m * frag / (time.perf_counter() - t0))
    venv.close()
    return {"sampling": statistics.median(rates), "iteration": statistics.median(it)}


def _noop(c: int) -> int:
    return c


def overhead_part(n_seeds: int, n_cells: int, repeats: int) -> dict[str, float]:
    import ray

    import agents
    from drill_env.parallel import run_cells
    from training.evaluate import AgentSpec, _episode_cell
    from training.vec_env import env_config

    rt = []
    task = ray.remote(num_cpus=1)(_noop)
    ray.get(task.remote(0))
    for _ in range(50):
        t0 = time.perf_counter()
        ray.get(task.remote(1))
        rt.append(time.perf_counter() - t0)
    k = 400
    t0 = time.perf_counter()
    run_cells(_noop, list(range(k)), ray_address="local")
    many = (time.perf_counter() - t0) / k

    cfg = env_config(ENV_ID, {"observation": "estimated"})
    spec = AgentSpec("constant", lambda c: agents.make_baseline("constant", c), False)
    seeds = list(range(100_000, 100_000 + n_seeds))
    cells = [
        (spec, cfg, ENV_ID, [s + 1000 * i for s in seeds], "estimated", {}, False) for i in range(n_cells)
    ]
    _episode_cell(cells[0])  # compiled in this process
    t0 = time.perf_counter()  # first round on fresh workers (import + numba cache load)
    run_cells(_episode_cell, cells, ray_address="local")
    first = time.perf_counter() - t0
    ser, par, lat, inside = [], [], [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run_cells(_episode_cell, cells)
        ser.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        run_cells(_episode_cell, cells, ray_address="local")
        par.append(time.perf_counter() - t0)
        for c in cells[:2]:  # one cell at a time: latency against the cell's own time in the worker
            t0 = time.perf_counter()
            ((_, sec),) = run_cells(_episode_cell, [c], ray_address="local")
            lat.append(time.perf_counter() - t0)
            inside.append(sec)
    return {
        "roundtrip_ms": 1e3 * statistics.median(rt),
        "per_task_many_ms": 1e3 * many,
        "cell_s": statistics.median(ser) / n_cells,
        "serial_s": statistics.median(ser),
        "ray_s": statistics.median(par),
        "first_round_s": first,
        "cell_overhead_s": statistics.median(np.subtract(lat, inside)),
        "cell_in_worker_s": statistics.median(inside),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats and smaller cells")
    ap.add_argument("--envs-per-runner", type=int, default=16, help="envs per runner / per SB3 process (16)")
    ap.add_argument("--fragment", type=int, default=128, help="steps per env per sample call (128)")
    ap.add_argument("--address", default=None, help="Ray cluster (default: a local Ray with 2 CPUs)")
    ap.add_argument("--skip-rllib", action="store_true")
    a = ap.parse_args()
    repeats = 3 if a.quick else 5
    import gymnasium
    import ray
    import torch

    print(f"machine: {platform.machine()} {os.cpu_count()} cpus, Python {platform.python_version()}, ray "
          f"{ray.__version__}, gymnasium {gymnasium.__version__}, torch {torch.__version__}, numba threads "
          f"{os.environ.get('NUMBA_NUM_THREADS', 'default')}; shared machines give noisy numbers")  # fmt: skip
    torch.set_num_threads(1)
    m, frag = a.envs_per_runner, a.fragment
    print(
        f"\n1-2. sampling throughput [env steps/s], {m} envs per runner / process, {frag} steps per env per call"
    )
    sb3_before = sb3_part(m, frag, repeats)  # before Ray starts (its idle workers cost CPU while they boot)
    if a.address:
        ray.init(address=a.address, log_to_driver=False)
    else:
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    rl = {} if a.skip_rllib else {n: rllib_part(n, m, frag, repeats) for n in (1, 2)}
    sb3_after = sb3_part(m, frag, repeats)  # and again after RLlib: back to back, drift visible
    sb3 = {k: statistics.median([sb3_before[k], sb3_after[k]]) for k in sb3_before}
    print(f"  SB3 PPO, this process, 1 core:   sampling {sb3['sampling']:8.0f} (before / after RLlib "
          f"{sb3_before['sampling']:.0f} / {sb3_after['sampling']:.0f})   iteration (+10 epochs) "
          f"{sb3['iteration']:8.0f}")  # fmt: skip
    for n, r in rl.items():
        print(f"  RLlib PPO, {n} env runner{'s' if n > 1 else ' '}:        per runner {r['per_runner']:8.0f}   "
              f"total {r['total']:8.0f} ({r['total'] / sb3['sampling']:.2f}x SB3)   iteration "
              f"{r['iteration']:8.0f} ({r['iteration'] / sb3['iteration']:.2f}x SB3)")  # fmt: skip
    n_seeds = 2 if a.quick else 4
    n_cells = 4
    o = overhead_part(n_seeds, n_cells, max(2, repeats // 2))
    cpus = ray.cluster_resources().get("CPU", 1)
    print(f"\n3. Ray task overhead (run_cells, {cpus:.0f} CPUs)")
    print(
        f"  empty cell: round trip {o['roundtrip_ms']:.2f} ms; {400} cells at once {o['per_task_many_ms']:.2f} ms each"
    )
    print(f"  evaluation cell (constant baseline, {n_seeds} seeds x 1800 steps): {o['cell_s']:.2f} s; "
          f"{n_cells} cells serial {o['serial_s']:.2f} s, Ray {o['ray_s']:.2f} s "
          f"({o['serial_s'] / o['ray_s']:.2f}x), first round on fresh workers {o['first_round_s']:.2f} s")  # fmt: skip
    over = o["cell_overhead_s"]
    warm = max(o["first_round_s"] - o["ray_s"], 0.0)
    print(f"  one cell at a time through Ray: {o['cell_in_worker_s']:.2f} s in the worker + {over * 1e3:.0f} ms "
          f"overhead (dispatch, arguments, result)")  # fmt: skip
    print(f"  -> with free cores Ray pays for cells longer than ~{over / max(cpus - 1, 1) * 1e3:.0f} ms on "
          f"{cpus:.0f} CPUs (cell > overhead / (CPUs - 1)); fresh workers cost ~{warm:.1f} s once (import + numba "
          f"cache); on a loaded machine the parallel speed-up is whatever cores are free")  # fmt: skip
    ray.shutdown()


if __name__ == "__main__":
    main()
