"""Before/after speed of a change, in one run: the same measurements on two source trees, interleaved.

Run: ``python benchmarks/compare_versions.py --baseline DIR [--rounds 5]`` where DIR is a checkout of the
baseline (e.g. ``git worktree add /tmp/base <commit>``). Each round runs every measurement once in a fresh
process per tree (alternating which tree goes first), so machine noise hits both alike; it prints the median
over rounds per tree and the ratio new / baseline. Times are the process's CPU time (``time.process_time``), which
other load on a shared machine does not inflate the way it does wall time; on an idle core they are equal. One core. Measurements use only the public API both trees share:

* ``physics_1`` / ``physics_64``: ``step_batch`` substeps/s (dt = 1 ms, ε = 110 MPa stick-slip), 1 and 64 strings;
* ``simulate``: ``simulate_lumped`` substeps/s recording every substep;
* ``env_single``: ``DrillingEnv`` steps/s; ``env_vector64``: ``DrillingVectorEnv`` env-steps/s with 64 envs.

With ``--extended`` (what issue 22's refactor of tables, records and kernels touches, besides the above):

* ``env_rig1hz``: the env on the ``rig_1hz`` sensors (the general sensing path, drift, dropouts), steps/s;
* ``env_deviated``: ``RopControlDeviated-v0`` (the distributed string and its loop), steps/s;
* ``env_alpha_beta`` / ``env_ukf``: an observer of the registry in the loop (``ObserverBank``), steps/s;
* ``vector_rig1hz_64``: the vector env on ``rig_1hz`` (64 envs, one thread), env-steps/s;
* ``kf_run_64``: the generic KF ``kf_run`` on the paper's model, 64 filters × 2000 samples, updates/s;
* ``rop_kf_64``: the structured paper KF (``RopKalmanFilter.filter``), 64 × 2000 samples, updates/s;
* ``sense_rig_64``: ``SensorBank.sense`` with the rig preset, 64 envs × 100 samples, samples/s;
* ``ukf_step`` / ``pf_step``: one observer's ``step(y)`` (UKF; particle filter), steps/s;
* ``distributed_1``: ``step_batch_distributed``, one 1,200 m string in 30 m elements, element-substeps/s;
* ``wob_series``: ``correct_wob_series`` on 200 hook loads (paper Table 1 string), corrections/s;
* ``distributed_jwell_64``: ``step_batch_distributed``, 64 J-well strings (134 elements, wellbore friction) on
  the batch's default layout, element-substeps/s;
* ``deviated_vector64``: the vector env of 64 ``RopControlDeviated-v0`` (one thread), env-steps/s.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
from pathlib import Path

SNIPPET = r"""
import json, statistics, time
import numpy as np
from drill_env.params import paper_table2
from drill_env.physics.lumped import LumpedState, pack_params, set_steady_state, step_batch, simulate_lumped
import gymnasium as gym
import drill_env

def med(f, reps=5):
    f()
    ts = []
    for _ in range(reps):
        t0 = time.process_time(); f(); ts.append(time.process_time() - t0)
    return statistics.median(ts)

out = {}
row = pack_params(paper_table2())
for b in (1, 64):
    st = LumpedState.zeros(b)
    for i in range(b):
        set_steady_state(st, i, row, top_speed_m_per_s=0.01, rotary_speed_rad_per_s=10.0, rock_energy_pa=110e6,
                         axial_kick_m=1e-5 * (1 + i / b))
    params = np.repeat(row[None], b, 0)
    kw = dict(rock_energy_pa=np.full(b, 110e6), top_speed_m_per_s=np.full(b, 0.01),
              rotary_speed_rad_per_s=np.full(b, 10.0), dt_s=1e-3)
    step_batch(st, params, n_steps=20_000, **kw)
    n = 2_000_000 // b
    out[f"physics_{b}"] = b * n / med(lambda: step_batch(st, params, n_steps=n, **kw))
kw = dict(dt_s=1e-3, top_speed_m_per_s=0.01, rotary_speed_rad_per_s=10.0, rock_energy_pa=110e6, axial_kick_m=1e-5)
out["simulate"] = 100_000 / med(lambda: simulate_lumped(duration_s=100.0, **kw))
env = gym.make("drill_env/RopControl-v0").unwrapped
env.reset(seed=0)
a = np.array([-0.2, 0.1], dtype=np.float32)
def run_single():
    for _ in range(500):
        _, _, te, tr, _ = env.step(a)
        if te or tr:
            env.reset()
out["env_single"] = 500 / med(run_single)
try:  # one core for both trees (the new one would use every core by default)
    venv = gym.make_vec("drill_env/RopControl-v0", num_envs=64, vectorization_mode="vector_entry_point", num_threads=1)
except (TypeError, ValueError):  # the baseline has no num_threads
    venv = gym.make_vec("drill_env/RopControl-v0", num_envs=64, vectorization_mode="vector_entry_point")
venv.reset(seed=0)
acts = np.tile(a, (64, 1))
def run_vec():
    for _ in range(30):
        venv.step(acts)
out["env_vector64"] = 64 * 30 / med(run_vec)
if EXTENDED:
    def env_rate(n, env_id="drill_env/RopControl-v0", **kw):
        e = gym.make(env_id, **kw).unwrapped
        e.reset(seed=0)
        def run():
            for _ in range(n):
                _, _, te, tr, _ = e.step(a)
                if te or tr:
                    e.reset()
        return n / med(run)
    out["env_rig1hz"] = env_rate(300, scenario="rig_1hz")
    out["env_deviated"] = env_rate(20, "drill_env/RopControlDeviated-v0")
    out["env_alpha_beta"] = env_rate(20, estimator="alpha_beta")
    out["env_ukf"] = env_rate(5, estimator="ukf")
    try:
        vr = gym.make_vec("drill_env/RopControl-v0", num_envs=64, vectorization_mode="vector_entry_point",
                          num_threads=1, scenario="rig_1hz")
    except (TypeError, ValueError):
        vr = gym.make_vec("drill_env/RopControl-v0", num_envs=64, vectorization_mode="vector_entry_point",
                          scenario="rig_1hz")
    vr.reset(seed=0)
    def run_vr():
        for _ in range(5):
            vr.step(acts)
    out["vector_rig1hz_64"] = 64 * 5 / med(run_vr)
    from drill_env.estimation import RopKalmanFilter, default_P0, kf_run, rop_model
    A, C, Q, R = rop_model(0.01)
    rng = np.random.default_rng(0)
    ys = rng.normal(size=(64, 2000, 2)) * 1e-2
    x0, P0 = np.zeros((64, 4)), np.repeat(default_P0()[None], 64, 0)
    out["kf_run_64"] = 64 * 2000 / med(lambda: kf_run(x0, P0, A, Q, C, R, ys, False))
    kf = RopKalmanFilter(0.01, n_envs=64)
    out["rop_kf_64"] = 64 * 2000 / med(lambda: kf.filter(ys))
    from drill_env.sensing import SensorBank, SensorConfig
    bank = SensorBank(SensorConfig.rig(), 64)
    bank.reset([np.random.default_rng(i) for i in range(64)], np.array([10.0, 4e5, 1e4, 10.0]))
    true = np.tile(np.array([10.0, 4e5, 1e4, 10.0]), (64, 100, 1))
    out["sense_rig_64"] = 64 * 100 / med(lambda: bank.sense(true))
    from drill_env.estimation.observers import make_observer
    y = np.array([0.01, 0.001])
    for name, n in (("ukf", 2000), ("pf", 100)):
        ob = make_observer(name, 0.01)
        ob.reset()
        def run_ob(ob=ob, n=n):
            for _ in range(n):
                ob.step(y)
        out[f"{name}_step"] = n / med(run_ob)
    from drill_env.params import BitParams, reference_rgd_string
    from drill_env.physics.distributed import step_batch_distributed
    from drill_env.physics.distributed_params import build_distributed
    from drill_env.physics.distributed_state import DistributedState, set_steady_state, stack_models
    m = build_distributed(reference_rgd_string(), BitParams())
    dst = DistributedState.for_models([m])
    set_steady_state(dst, 0, m, top_speed_m_per_s=0.01, rotary_speed_rad_per_s=10.0, rock_energy_pa=60e6)
    dpar, grid = stack_models([m])
    dkw = dict(rock_energy_pa=np.array([60e6]), top_speed_m_per_s=np.array([0.01]),
               rotary_speed_rad_per_s=np.array([10.0]), dt_s=2e-3, n_steps=2000)
    out["distributed_1"] = m.n_elements * 2000 / med(lambda: step_batch_distributed(dst, dpar, grid, **dkw))
    from drill_env.params.geometry import physics_d5_string
    from drill_env.physics.distributed_params import DistributedConfig, j_well_trajectory
    from drill_env.physics.wellbore_friction import Wellbore
    mj = build_distributed(physics_d5_string(3800.0, 200.0, trajectory=j_well_trajectory()),
                           wellbore=Wellbore(friction_cased=0.25, friction_open=0.25),
                           config=DistributedConfig(element_length_m=30.0))
    jst = DistributedState.for_models([mj] * 64)
    for i in range(64):
        set_steady_state(jst, i, mj, top_speed_m_per_s=20.0 / 3600.0, rotary_speed_rad_per_s=12.0,
                         rock_energy_pa=60e6)
        jst.u[i, mj.n_elements] += 1e-5 * (1 + i / 64)
    jpar, jgrid = stack_models([mj] * 64)
    jkw = dict(rock_energy_pa=np.full(64, 60e6), top_speed_m_per_s=np.full(64, 20.0 / 3600.0),
               rotary_speed_rad_per_s=np.full(64, 12.0), dt_s=2e-3, n_steps=1000)
    out["distributed_jwell_64"] = 64 * mj.n_elements * 1000 / med(
        lambda: step_batch_distributed(jst, jpar, jgrid, **jkw))
    vd = gym.make_vec("drill_env/RopControlDeviated-v0", num_envs=64, vectorization_mode="vector_entry_point",
                      num_threads=1)
    vd.reset(seed=0)
    def run_vd():
        for _ in range(3):
            vd.step(acts)
    out["deviated_vector64"] = 64 * 3 / med(run_vd)
    from drill_env.physics.wob_correction import correct_wob_series
    hl = np.linspace(2.0e6, 2.2e6, 200)
    out["wob_series"] = 200 / med(lambda: correct_wob_series(hl))
print(json.dumps(out))
"""


def measure(tree: Path, cache: Path, extended: bool = False) -> dict[str, float]:
    env = {**os.environ, "PYTHONPATH": str(tree), "NUMBA_CACHE_DIR": str(cache)}
    code = f"EXTENDED = {bool(extended)}\n" + SNIPPET
    r = subprocess.run(
        [sys.executable, "-c", code], cwd=tree, env=env, capture_output=True, text=True, check=False
    )
    if r.returncode != 0:
        raise SystemExit(f"measurement failed in {tree}:\n{r.stderr[-3000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--baseline", required=True, type=Path, help="checkout of the baseline version")
    ap.add_argument(
        "--new", type=Path, default=Path(__file__).resolve().parents[1], help="the new tree (this one)"
    )
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument(
        "--extended", action="store_true", help="also the measurements of the module docstring's list"
    )
    ap.add_argument(
        "--results", default=None, help="write the table as a drill_env.published file (docs/results/…)"
    )
    ap.add_argument("--label", default="", help="with --results: what the baseline is, for the table's note")
    a = ap.parse_args()
    trees = {"baseline": a.baseline.resolve(), "new": a.new.resolve()}
    caches = {k: Path(f"/tmp/drill_env_bench_cache_{k}") for k in trees}
    for k in trees:  # compile once outside the timing
        measure(trees[k], caches[k], a.extended)
    runs: dict[str, list[dict[str, float]]] = {k: [] for k in trees}
    for r in range(a.rounds):
        order = ["baseline", "new"] if r % 2 == 0 else ["new", "baseline"]
        for k in order:
            runs[k].append(measure(trees[k], caches[k], a.extended))
    print(f"machine: {platform.machine()} {os.cpu_count()} cpus, Python {platform.python_version()}; "
          f"medians of {a.rounds} interleaved rounds")  # fmt: skip
    print(f"{'measurement':<14} {'baseline':>14} {'new':>14} {'new/baseline':>13}   (unit)")
    units = {"physics_1": "substeps/s", "physics_64": "substeps/s", "simulate": "substeps/s",
             "env_single": "steps/s", "env_vector64": "env-steps/s"}  # fmt: skip
    if a.extended:
        units.update({"env_rig1hz": "steps/s", "env_deviated": "steps/s", "env_alpha_beta": "steps/s",
                      "env_ukf": "steps/s", "vector_rig1hz_64": "env-steps/s", "kf_run_64": "updates/s",
                      "rop_kf_64": "updates/s", "sense_rig_64": "samples/s", "ukf_step": "steps/s",
                      "pf_step": "steps/s", "distributed_1": "element-substeps/s", "wob_series": "corrections/s",
                      "distributed_jwell_64": "element-substeps/s", "deviated_vector64": "env-steps/s"})  # fmt: skip
    rows, values = [], {}
    for key, unit in units.items():
        b = statistics.median(x[key] for x in runs["baseline"])
        n = statistics.median(x[key] for x in runs["new"])
        print(f"{key:<14} {b:>14,.0f} {n:>14,.0f} {n / b:>13.2f}   {unit}")
        rows.append([key, b, n, n / b, unit])
        values[key] = n / b
    if a.results:
        sys.path.insert(0, str(trees["new"]))
        from drill_env.published import record, table

        cmd = (
            f"python benchmarks/compare_versions.py --baseline <{a.label or 'baseline'}> --rounds {a.rounds}"
        )
        cmd += (" --extended" if a.extended else "") + f" --results {a.results}"
        tab = table(
            ["measurement", "baseline", "new", "new / baseline", "unit"],
            rows,
            [None, ",.0f", ",.0f", ".2f", None],
        )
        record(a.results, name=Path(a.results).stem, command=cmd, method="cpu", values=values,
               formats=dict.fromkeys(values, ".2f"), tables={"versions": tab},
               notes=f"baseline: {a.label or a.baseline}; medians of {a.rounds} interleaved rounds, a fresh process per "
               "tree and round, one core")  # fmt: skip
        print(f"results written to {a.results}")


if __name__ == "__main__":
    main()
