"""Vector env: where the time of a step goes, its substep throughput against the bare kernel, scaling over cores.

Run: ``python benchmarks/bench_vector.py [--quick] [--num-envs 64] [--rounds 5]``.

For the native vector env (default config: 1 s control period, 2 ms physics = 500 substeps per step, 100 Hz
sensors, the paper's KF; action 101 kN / 152 rpm, steady drilling in the first layer) it prints:

* the bare batch kernel ``step_batch`` (substeps/s, one thread) two ways: the fixed reference point it has always
  been measured at (10.5 rad/s, 60 MPa, steady state), and *like for like*: the env's own 64 strings, from the
  env's state, at the env's own top speeds and ε (the physics the env computes, without rig, sensors or KF);
* the vector env's env-steps/s and substeps/s (CPU time, one thread) and its ratio to both kernel figures;
* the time per step by stage, one thread, each stage timed on its own (CPU time, medians): setpoints
  (``pre_step``), sensor draws (``SensorBank.begin``: the compiled draws from each env's generator), the rig +
  physics + sensing loop (``control_step``) split into the physics alone (the like-for-like kernel) and the rest
  (top drive, autodriller, hook-load filter, statistics, per-sample sensing), measurement + KF + observation /
  reward / info (``post_step_paper_kf``) with the KF alone (``rop_kf_run``) and the Python around them
  (the whole step minus the stages); with threads the draws, the loop and the post-step run per env on the threads,
  the rest is serial: its share bounds the speed-up on k cores (Amdahl, printed for 2, 16 and 64);
* wall-clock scaling 1 → all of numba's threads, for the rig loop alone (the batch kernel the vector env runs) and
  for the whole vector env: ``--rounds`` interleaved rounds (1 thread, N threads, N threads, 1 thread, ...), median
  and min–max of the per-round ratios, and the load average before and after (other jobs on a shared machine
  take cores away from the N-thread runs first).
"""

from __future__ import annotations

import argparse
import copy
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from drill_env.envs import DrillingVectorEnv
from drill_env.envs import step as _step
from drill_env.envs.post_step import post_step_paper_kf
from drill_env.estimation.rop_kf import rop_kf_run
from drill_env.params import paper_table2
from drill_env.physics.lumped import LumpedState, pack_params, set_steady_state, step_batch

ACTION = np.array([0.3, 0.4], dtype=np.float32)  # 101 kN, 152 rpm: steady drilling in the first layer
SUBSTEPS = 500  # per env-step at the default config


def median_time(
    f: Callable[[], object], repeats: int, clock: Callable[[], float] = time.process_time
) -> float:
    f()
    ts = []
    for _ in range(repeats):
        t0 = clock()
        f()
        ts.append(clock() - t0)
    return statistics.median(ts)


def warm_env(b: int, threads: int) -> tuple[DrillingVectorEnv, np.ndarray]:
    venv = DrillingVectorEnv(b, num_threads=threads)
    venv.reset(seed=0)
    acts = np.tile(ACTION, (b, 1))
    for _ in range(5):
        venv.step(acts)
    return venv, acts


def env_rate(
    venv: DrillingVectorEnv, acts: np.ndarray, n: int, repeats: int, clock=time.process_time
) -> float:
    """env-steps/s over ``n`` steps, median of ``repeats``."""

    def run() -> None:
        for _ in range(n):
            venv.step(acts)

    return venv.num_envs * n / median_time(run, repeats, clock)


def kernel_rate(b: int, n_steps: int, repeats: int) -> float:
    """The reference point: ``step_batch`` of B paper strings at a steady state (10.5 rad/s, 60 MPa, 2 ms)."""
    row = pack_params(paper_table2())
    st = LumpedState.zeros(b)
    for i in range(b):
        set_steady_state(st, i, row, top_speed_m_per_s=0.01, rotary_speed_rad_per_s=10.5, rock_energy_pa=60e6)
    params = np.repeat(row[None], b, 0)
    kw = dict(rock_energy_pa=np.full(b, 60e6), top_speed_m_per_s=np.full(b, 0.01),
              rotary_speed_rad_per_s=np.full(b, 10.5), dt_s=2e-3)  # fmt: skip
    step_batch(st, params, n_steps=100, **kw)
    return b * n_steps / median_time(lambda: step_batch(st, params, n_steps=n_steps, **kw), repeats)


def like_for_like_kernel(venv: DrillingVectorEnv, repeats: int) -> tuple[float, float]:
    """``step_batch`` on copies of the env's strings at the env's own top speeds and ε for one control period:
    (substeps/s, seconds per period)."""
    sim = venv.sim
    b = sim.n
    params = sim.params.copy()
    kw = dict(rock_energy_pa=sim.env["eps_pa"].copy(), top_speed_m_per_s=sim.rig_state["v_top"].copy(),
              rotary_speed_rad_per_s=sim.rig_state["om_top"].copy(), dt_s=float(sim.config.dt_phys_s))  # fmt: skip
    n = sim.samples * sim.substeps

    def run() -> None:
        st = copy.deepcopy(sim.state)  # the same state every repeat (a fresh copy each time)
        step_batch(st, params, n_steps=n, **kw)

    copy_t = median_time(lambda: copy.deepcopy(sim.state), repeats)
    t = median_time(run, repeats) - copy_t
    return b * n / t, t


def breakdown(venv: DrillingVectorEnv, acts: np.ndarray, n: int, repeats: int) -> dict[str, float]:
    """Seconds per step by stage (one thread): the stages of ``BatchDrillingSim.step`` called one after the other
    on the live sim (so together they are real steps), each timed; the Python rest is the whole step minus them."""
    sim = venv.sim
    assert sim.num_threads == 1
    acc: dict[str, list[float]] = {k: [] for k in ("pre", "draws", "loop", "post", "kf", "step")}
    clk = time.process_time
    wob = np.full(sim.n, 101e3)
    rpm = np.full(sim.n, 152.0)
    for _ in range(repeats):
        t = dict.fromkeys(acc, 0.0)
        for _ in range(n):
            st, c, kf = sim.state, sim.settings, sim.estimator
            t0 = clk()
            _step.pre_step(c, sim.S, sim.layer_table, wob, rpm)
            t1 = clk()
            sensors, plan = sim.bank.begin(sim.samples)  # the draws, in one compiled call
            t2 = clk()
            sim._control_step(sim.loop_settings, sim.S, st.surf, sim.true_buf, sim.meas_buf, sensors, plan)
            t3 = clk()
            sim.bank.end(sensors, plan)
            x, P = kf.x.copy(), kf.P.copy()
            t4 = clk()
            post_step_paper_kf(
                c, sim.S, sim.meas_buf, kf.x, kf.P, sim.y_buf, sim.layer_table, sim.obs_buf, sim.out, 1
            )
            t5 = clk()
            rop_kf_run(x, P, kf.dt_s, kf.Q, kf.R, sim.y_buf, np.empty((0, 0, 4)), False)  # KF alone, again
            t6 = clk()
            venv.step(acts)
            t7 = clk()
            for k, d in zip(acc, (t1 - t0, t2 - t1, t3 - t2, t5 - t4, t6 - t5, t7 - t6)):
                t[k] += d / n
        for k in acc:
            acc[k].append(t[k])
    return {k: statistics.median(v) for k, v in acc.items()}


def loop_call(venv: DrillingVectorEnv) -> Callable[[], None]:
    """One call of the env's rig + physics + sensing loop (draws in the loop, as in a step), on its live state."""
    sim = venv.sim
    st = sim.state

    def run() -> None:
        sensors, plan = sim.bank.begin_deferred(sim.samples)
        sim._control_step(sim.loop_settings, sim.S, st.surf, sim.true_buf, sim.meas_buf, sensors, plan)
        sim.bank.end(sensors, plan)

    return run


def scaling(b: int, threads: int, n: int, rounds: int) -> dict[str, list[float]]:
    """Wall-clock rates, 1 thread and ``threads`` threads, interleaved round by round (order alternating)."""
    envs = {1: warm_env(b, 1), threads: warm_env(b, threads)}
    out: dict[str, list[float]] = {"env_1": [], "env_n": [], "loop_1": [], "loop_n": []}
    clk = time.perf_counter
    for r in range(rounds):
        order = [1, threads] if r % 2 == 0 else [threads, 1]
        for k in order:
            venv, acts = envs[k]
            tag = "1" if k == 1 else "n"
            if k > 1:
                numba.set_num_threads(k)
            lc = loop_call(venv)
            out[f"loop_{tag}"].append(b * n / median_time(lambda lc=lc: [lc() for _ in range(n)], 3, clk))
            out[f"env_{tag}"].append(env_rate(venv, acts, n, 3, clk))
    return out


def spread(v: list[float]) -> str:
    return f"median {statistics.median(v):.2f}x (min {min(v):.2f}, max {max(v):.2f}, {len(v)} rounds)"


STAGE_KEYS = ("pre_step", "sensor_noise", "physics", "rig_controllers", "kf", "obs_info", "python", "step")


def write_stages(path: str, column: str, rows: list[tuple[str, float]], b: int, ref: float, like: float,
                 a: argparse.Namespace) -> None:  # fmt: skip
    """The per-stage table (µs per step and ns per substep) into ``path``, column ``column``; the file's other
    columns (an earlier run's, e.g. ``before``) are kept, so one table shows a change's before and after."""
    import json

    from drill_env.published import record, table

    old: dict = {}
    if Path(path).exists():
        old = json.loads(Path(path).read_text()).get("values", {}).get("columns", {})
    cols = {k: v for k, v in old.items() if k != column}
    cols[column] = {k: t for k, (_, t) in zip(STAGE_KEYS, rows, strict=True)}
    cols[column]["ratio_reference"], cols[column]["ratio_like"] = ref, like
    order = {"before": 0, "after": 1}  # a change's before and after in that order, other columns behind
    cols = dict(sorted(cols.items(), key=lambda kv: order.get(kv[0], 2)))
    names = [r[0] for r in rows]
    head = ["stage"] + [f"{c}: {u}" for c in cols for u in ("µs per step", "ns per substep")]
    body = [[n] + [x for c in cols for x in (cols[c][k] * 1e6, cols[c][k] / (b * SUBSTEPS) * 1e9)]
            for n, k in zip(names, STAGE_KEYS)]  # fmt: skip
    values: dict = {"columns": cols}
    for c in cols:
        values[f"{c}_ratio_reference"], values[f"{c}_ratio_like"] = (
            cols[c]["ratio_reference"],
            cols[c]["ratio_like"],
        )
    cmd = f"python benchmarks/bench_vector.py --num-envs {b} --rounds 0 --results {path} --column {column}"
    record(path, name=Path(path).stem, command=cmd, method="cpu",
           notes=f"{b} envs, one numba thread, stages timed one by one (medians); columns: {', '.join(cols)}",
           values=values, formats={k: ".2f" for k in values if k != "columns"}, tables={"stages": table(head, body, [None] + [",.0f", ".1f"] * len(cols))})  # fmt: skip
    print(f"results written to {path} (column {column})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--num-envs", type=int, default=64)
    ap.add_argument(
        "--rounds", type=int, default=5, help="interleaved rounds of the wall-clock scaling (0: skip it)"
    )
    ap.add_argument("--results", default=None, help="write the per-stage table as a drill_env.published file")
    ap.add_argument(
        "--column",
        default="after",
        help="with --results: the table's column to (re)write (e.g. before, after)",
    )
    a = ap.parse_args()
    b = a.num_envs
    n, reps = (10, 3) if a.quick else (40, 5)
    cores = int(numba.config.NUMBA_NUM_THREADS)
    print(f"machine: {platform.machine()} {os.cpu_count()} cpus, Python {platform.python_version()}, "
          f"numba {numba.__version__} ({cores} threads), load average {os.getloadavg()[0]:.2f}")  # fmt: skip
    kern = kernel_rate(b, 500 if a.quick else 2000, reps)
    venv, acts = warm_env(b, 1)
    like, t_phys = like_for_like_kernel(venv, reps)
    one = env_rate(venv, acts, n, reps)
    sub = one * SUBSTEPS
    print(f"bare batch kernel step_batch ({b} strings, 1 thread, CPU time):")
    print(f"  reference point (10.5 rad/s, 60 MPa): {kern / 1e6:6.1f} M substeps/s")
    print(f"  like for like (the env's strings, speeds, eps): {like / 1e6:6.1f} M substeps/s")
    print(f"DrillingVectorEnv({b}), 1 thread: {one:,.0f} env-steps/s = {sub / 1e6:.1f} M substeps/s = "
          f"{sub / kern:.2f}x the reference kernel, {sub / like:.2f}x like for like")  # fmt: skip

    bd = breakdown(venv, acts, n, reps)
    step = bd["step"]
    rest = step - bd["pre"] - bd["draws"] - bd["loop"] - bd["post"]
    rows = [
        ("pre_step (setpoints, layers)", bd["pre"]),
        ("sensor draws", bd["draws"]),
        ("rig loop: physics alone", t_phys),
        ("rig loop: rig, stats, sensing", bd["loop"] - t_phys),
        ("KF (rop_kf_run)", bd["kf"]),
        ("measurement + obs/reward/info", bd["post"] - bd["kf"]),
        ("Python around them", rest),
    ]
    print(f"time per step by stage, 1 thread ({b} envs, CPU time, stages timed one by one; "
          f"step {step * 1e6:.0f} us):")  # fmt: skip
    for name, v in rows:
        print(f"  {name:<32} {v * 1e6:8.0f} us {v / step:6.1%}   {v / (b * SUBSTEPS) * 1e9:5.1f} ns/substep")
    if a.results:
        write_stages(a.results, a.column, [*rows, ("whole step", step)], b, sub / kern, sub / like, a)
    outside = step - bd["loop"]
    print(f"  outside the rig loop (draws, KF, measurement, obs/reward/info, Python): {outside / step:.1%}")
    serial = bd["pre"] + rest  # with threads, draws, loop and post run per env on the threads; these do not
    print(
        f"  serial with threads (pre_step + Python): {serial / step:.1%} -> Amdahl bound on the speed-up: "
        + ", ".join(
            f"{k} cores {1.0 / (serial / step + (1.0 - serial / step) / k):.2f}x" for k in (2, 16, 64)
        )
    )

    if cores > 1 and a.rounds > 0:
        load0 = os.getloadavg()
        sc = scaling(b, cores, n, a.rounds)
        load1 = os.getloadavg()
        print(f"wall clock, 1 -> {cores} threads, {a.rounds} interleaved rounds "
              f"(load average {load0[0]:.2f} before, {load1[0]:.2f} after):")  # fmt: skip
        for key, label in (("loop", "rig + physics + sensing loop"), ("env", "vector env")):
            r1, rn = sc[f"{key}_1"], sc[f"{key}_n"]
            ratios = [y / x for x, y in zip(r1, rn)]
            print(f"  {label:<30} {statistics.median(r1):>9,.0f} -> {statistics.median(rn):>9,.0f} env-steps/s, "
                  f"speed-up {spread(ratios)}")  # fmt: skip


if __name__ == "__main__":
    main()
