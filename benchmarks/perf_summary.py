"""The headline figures of docs/performance.md, each beside a baseline measured in the same process, in CPU time.

Run: ``python benchmarks/perf_summary.py [--rounds 3] [--results docs/results/performance.json]``.

One process, one numba thread (``numba.set_num_threads(1)``), CPU time of the process (``time.process_time``: the
machine this runs on is shared, and CPU time is what a figure costs whatever else runs beside it). Each round
measures every figure once with its baseline right after it, so load hits both alike; printed and written are the
medians over the rounds of the figures, of the baselines and of the per-round ratios (figure / baseline). One
baseline per ratio, named in the row:

* the physics batch kernel ``step_batch`` (paper Table 2, dt = 1 ms, stick-slip: ε = 110 MPa, Ω0 = 10 rad/s) for
  1 and 64 strings against the same kernel's Python source run by the interpreter (``bench_physics.py``);
* ``simulate_lumped`` recording every substep against ``step_batch`` without records on the same run;
* the paper's Kalman filter (``rop_kf_run``, 1 and 64 filters) against the same equations as a NumPy per-step loop,
  and against filterpy's ``KalmanFilter`` where installed (``bench_kalman.py``);
* the paper's Case 2 (5,500 s, 550,000 KF steps: physics at 1 ms, then the filter) against its simulated time;
* ``DrillingEnv`` with the default config against real time (1 s of drilling per step), and the native
  ``DrillingVectorEnv`` of 64 envs (``num_threads=1``) against Gymnasium's ``SyncVectorEnv`` over 64 ``DrillingEnv``
  (``bench_env.py``);
* the vector env's substep throughput against the bare ``step_batch``, at the kernel's reference point and like for
  like (the env's own strings, speeds and ε), and the time of a vector step by stage (``bench_vector.py``);
* the distributed string (§D.5, 167 elements vertical; 134 in the J-well with wellbore friction) for 1 and 64
  strings against the lumped kernel in the same repeats (``bench_distributed.py``).

The load average (1 min) is read before and after and written with the results.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numba
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))

import bench_distributed  # noqa: E402
import bench_env  # noqa: E402
import bench_kalman  # noqa: E402
import bench_physics  # noqa: E402
import bench_vector  # noqa: E402

CLOCK = time.process_time


def physics_rows(rounds: int) -> list[dict]:
    out = []
    for b in (1, 64):
        fig, base = [], []
        for _ in range(rounds):
            fig.append(bench_physics.compiled_rate(b, 4_000_000 // b, 1, CLOCK)[0])
            base.append(bench_physics.interpreted_rate(b, max(1, 20_000 // b), CLOCK))
        out.append(row(f"physics `step_batch`, {b} string{'s' if b > 1 else ''}", fig, "M substeps/s", 1e-6,
                       "the same kernel interpreted (its Python source)", base, key=f"physics_b{b}"))  # fmt: skip
    fig, base = [], []
    for _ in range(rounds):
        s, bat = bench_physics.simulate_vs_step_batch(100.0, 1, CLOCK)
        fig.append(s)
        base.append(bat)
    out.append(row("`simulate_lumped`, recording every substep", fig, "M substeps/s", 1e-6,
                   "`step_batch` without records, same run", base, key="simulate_lumped"))  # fmt: skip
    return out


def kalman_rows(rounds: int) -> list[dict]:
    from drill_env.estimation import default_P0, rop_model
    from drill_env.estimation.rop_kf import rop_kf_run

    F, H, Q, R = rop_model(0.01)
    rng = np.random.default_rng(0)
    n_total, n_slow = 4_000_000, 10_000
    ys1 = rng.standard_normal((n_slow, 2)) * 0.01
    try:
        from filterpy.kalman import KalmanFilter as FpKF
    except ImportError:
        FpKF = None

    def kernel(b: int) -> Callable[[], None]:
        T = n_total // b
        ys = rng.standard_normal((b, T, 2)) * 0.01
        x0, P0 = np.zeros((b, 4)), np.repeat(default_P0()[None], b, 0)
        out = np.empty((b, T, 4))
        rop_kf_run(x0.copy(), P0.copy(), 0.01, Q, R, ys[:, :10], out, True)  # compile
        return lambda: rop_kf_run(x0.copy(), P0.copy(), 0.01, Q, R, ys, out, True)  # stores x̂(t|t)

    def run_fp() -> None:
        f = FpKF(dim_x=4, dim_z=2)
        f.F, f.H, f.Q, f.R, f.P = F, H, Q, R, default_P0()
        for y in ys1:
            f.predict()
            f.update(y)

    runs = {1: kernel(1), 64: kernel(64)}
    rates: dict[str, list[float]] = {"k1": [], "k64": [], "numpy": [], "filterpy": []}
    for _ in range(rounds):
        for b, fn in runs.items():
            rates[f"k{b}"].append(b * (n_total // b) / bench_kalman.median_time(fn, 1, CLOCK))
        loop = lambda: bench_kalman.numpy_loop(F, H, Q, R, ys1)  # noqa: E731
        rates["numpy"].append(n_slow / bench_kalman.median_time(loop, 1, CLOCK))
        if FpKF is not None:
            rates["filterpy"].append(n_slow / bench_kalman.median_time(run_fp, 1, CLOCK))
    out = []
    for b in (1, 64):
        name = f"paper's KF (`rop_kf_run`), {b} filter{'s' if b > 1 else ''}"
        out.append(row(name, rates[f"k{b}"], "M updates/s", 1e-6, "the same equations, NumPy per-step loop",
                       rates["numpy"], key=f"kf_b{b}_vs_numpy"))  # fmt: skip
        if FpKF is not None:
            out.append(row(name, rates[f"k{b}"], "M updates/s", 1e-6, "filterpy `KalmanFilter`",
                           rates["filterpy"], key=f"kf_b{b}_vs_filterpy"))  # fmt: skip
    return out


def case2_rows(rounds: int) -> tuple[list[dict], dict[str, float]]:
    from drill_env.reproduce import case2

    runs = [bench_physics.case2_compute(CLOCK) for _ in range(rounds)]
    tot = [r["total_s"] for r in runs]
    sim = [case2.DURATION_S] * rounds
    r = row(f"paper's Case 2 ({case2.DURATION_S:,.0f} s, {runs[0]['kf_steps']:,.0f} KF steps): physics + KF",
            tot, "s", 1.0, "the simulated time", sim, key="case2", ratio_of=lambda f, b: b / f)  # fmt: skip
    r["ratio_label"] = "real-time factor"
    extra = {
        "case2_physics_s": statistics.median(x["physics_s"] for x in runs),
        "case2_kalman_s": statistics.median(x["kalman_s"] for x in runs),
    }
    return [r], extra


def env_rows(rounds: int) -> list[dict]:
    import gymnasium as gym

    from drill_env.envs import DrillingEnv, DrillingVectorEnv

    act = np.array([-0.2, 0.1], dtype=np.float32)
    env = DrillingEnv()
    env.reset(seed=0)

    def single_step() -> None:
        _, _, te, tr, _ = env.step(act)
        if te or tr:
            env.reset()

    single_step()
    B, n_single, n_vec = 64, 2000, 40
    venv = DrillingVectorEnv(num_envs=B, num_threads=1)
    venv.reset(seed=0)
    acts = np.tile(act, (B, 1))
    venv.step(acts)
    sync = gym.vector.SyncVectorEnv([lambda: DrillingEnv() for _ in range(B)])
    sync.reset(seed=0)
    sync.step(acts)
    single, real, vec, syn = [], [], [], []
    for _ in range(rounds):
        single.append(n_single / bench_env.timed(single_step, n_single, 1, CLOCK))
        real.append(1.0 / env.unwrapped.dt)
        vec.append(B * n_vec / bench_env.timed(lambda: venv.step(acts), n_vec, 1, CLOCK))
        n_sync = max(5, n_vec // 4)
        syn.append(B * n_sync / bench_env.timed(lambda: sync.step(acts), n_sync, 1, CLOCK))
    r1 = row("`DrillingEnv`, default config (1 s step, 2 ms physics, 100 Hz sensors + KF)", single, "steps/s",
             1.0, "real time (1 s of drilling per step)", real, key="env_single")  # fmt: skip
    r1["ratio_label"] = "real-time factor"
    r2 = row("`DrillingVectorEnv`, 64 envs, `num_threads=1`", vec, "env-steps/s", 1.0,
             "`SyncVectorEnv` over 64 `DrillingEnv`", syn, key="vector_vs_sync")  # fmt: skip
    return [r1, r2]


def vector_rows(rounds: int) -> tuple[list[dict], list[list], dict[str, float]]:
    B, n = 64, 40
    venv, acts = bench_vector.warm_env(B, 1)
    sub, ref, like, bds, tphys = [], [], [], [], []
    for _ in range(rounds):
        ref.append(bench_vector.kernel_rate(B, 2000, 1))
        lk, tp = bench_vector.like_for_like_kernel(venv, 1)
        like.append(lk)
        tphys.append(tp)
        sub.append(bench_vector.env_rate(venv, acts, n, 1) * bench_vector.SUBSTEPS)
        bds.append(bench_vector.breakdown(venv, acts, n, 1))
    name = "`DrillingVectorEnv`, 64 envs, `num_threads=1`: substeps"
    rows = [
        row(name, sub, "M substeps/s", 1e-6, "bare `step_batch`, reference point (10.5 rad/s, 60 MPa, 2 ms)",
            ref, key="vector_vs_kernel_ref"),
        row(name, sub, "M substeps/s", 1e-6, "bare `step_batch`, like for like (the env's strings, speeds, ε)",
            like, key="vector_vs_kernel_like"),
    ]  # fmt: skip
    bd = {k: statistics.median(b[k] for b in bds) for k in bds[0]}
    t_phys = statistics.median(tphys)
    step = bd["step"]
    rest = step - bd["pre"] - bd["draws"] - bd["loop"] - bd["post"]
    stages = [
        ("setpoints, layers (`pre_step`)", bd["pre"]),
        ("sensor draws (each env's generator, compiled)", bd["draws"]),
        ("rig loop: the physics alone (`step_batch` like for like)", t_phys),
        ("rig loop: top drive, autodriller, hook-load filter, statistics, sensing", bd["loop"] - t_phys),
        ("the paper's KF (`rop_kf_run`)", bd["kf"]),
        ("measurement, observation, reward, info", bd["post"] - bd["kf"]),
        ("Python around the compiled calls", rest),
        ("whole step", step),
    ]
    per = B * bench_vector.SUBSTEPS
    table_rows = [[s, v * 1e6, 100 * v / step, v / per * 1e9] for s, v in stages]
    serial = (bd["pre"] + rest) / step
    extra = {
        "vector_serial_share_pct": 100 * serial,
        "vector_outside_loop_pct": 100 * (step - bd["loop"]) / step,
        "vector_physics_pct": 100 * t_phys / step,
        **{f"vector_amdahl_{k}_cores": 1.0 / (serial + (1.0 - serial) / k) for k in (2, 16, 64)},
    }
    return rows, table_rows, extra


def distributed_rows(rounds: int) -> list[dict]:
    out = []
    for b, n in ((1, 20_000), (64, 1_000)):
        lum = bench_distributed._lumped_runner(b, CLOCK)
        runners = {c: bench_distributed._distributed_runner(c, b, CLOCK) for c in ("vertical", "jwell")}
        rates: dict[str, list[float]] = {"lumped": [], "vertical": [], "jwell": []}
        for _ in range(rounds):
            rates["lumped"].append(b * 20 * n / lum(20 * n))
            for case, (run, ne) in runners.items():
                rates[case].append(b * n * ne / run(n))
        for case, (_, ne) in runners.items():
            what = "vertical, drag-free" if case == "vertical" else "J-well with wellbore friction"
            s = "s" if b > 1 else ""
            out.append(row(f"distributed string, {what} ({ne} elements, dt 2 ms), {b} string{s}", rates[case],
                           "M element-substeps/s", 1e-6, "lumped `step_batch` (Table 2, dt 1 ms), same repeats",
                           rates["lumped"], key=f"distributed_{case}_b{b}"))  # fmt: skip
    return out


def row(
    name: str,
    fig: list[float],
    unit: str,
    scale: float,
    base_name: str,
    base: list[float],
    *,
    key: str,
    ratio_of: Callable[[float, float], float] = lambda f, b: f / b,
) -> dict:
    """One figure with its baseline: medians of the rounds, the ratio as the median of the per-round ratios."""
    return {
        "key": key,
        "name": name,
        "unit": unit,
        "figure": statistics.median(fig) * scale,
        "baseline_name": base_name,
        "baseline": statistics.median(base) * scale,
        "ratio": statistics.median(ratio_of(f, b) for f, b in zip(fig, base, strict=True)),
        "ratio_label": "ratio",
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=3, help="rounds (>= 3; default 3): medians over them")
    ap.add_argument("--results", default=None, help="write the figures as a drill_env.published result file")
    a = ap.parse_args(argv)
    if a.rounds < 3:
        ap.error(f"--rounds must be >= 3 (medians of at least 3 rounds), got {a.rounds}")
    numba.set_num_threads(1)
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    rows = physics_rows(a.rounds) + kalman_rows(a.rounds)
    c2, extra = case2_rows(a.rounds)
    rows += c2 + env_rows(a.rounds)
    vrows, stages, vextra = vector_rows(a.rounds)
    rows += vrows + distributed_rows(a.rounds)
    extra.update(vextra)
    load1 = os.getloadavg()[0]
    wall = time.perf_counter() - t0
    print(f"{'benchmark':<90} {'median':>10} {'baseline':>10} {'ratio':>9}")
    for r in rows:
        print(f"{r['name'][:90]:<90} {r['figure']:>10.4g} {r['baseline']:>10.4g} {r['ratio']:>9.3g}  "
              f"{r['unit']}; baseline: {r['baseline_name']}")  # fmt: skip
    print("time per vector step by stage (64 envs, one thread):")
    for s, us, pct, ns in stages:
        print(f"  {s:<75} {us:8.0f} us {pct:5.1f} % {ns:6.1f} ns/substep")
    for k, v in extra.items():
        print(f"  {k}: {v:.4g}")
    print(f"{a.rounds} rounds in {wall:.0f} s wall; load average {load0:.1f} before, {load1:.1f} after")
    if a.results:
        from drill_env.published import record, table

        values: dict[str, float | str] = {}
        formats: dict[str, str] = {}
        for r in rows:
            for part in ("figure", "baseline", "ratio"):
                values[f"{r['key']}_{part}"] = r[part]
                formats[f"{r['key']}_{part}"] = "sig3"
        for k, v in extra.items():
            values[k] = v
            formats[k] = ".2f" if "amdahl" in k else ("sig3" if k.startswith("case2") else ".0f")
        values.update(load_average_before=load0, load_average_after=load1, rounds=a.rounds)
        formats.update(load_average_before=".1f", load_average_after=".1f")
        headline = table(
            ["benchmark", "median", "unit", "baseline (same process)", "baseline median", "ratio"],
            [[r["name"], r["figure"], r["unit"], r["baseline_name"], r["baseline"],
              _ratio_text(r)] for r in rows],
            [None, "sig3", None, None, "sig3", None],
        )  # fmt: skip
        stage_table = table(
            ["stage", "µs per step", "share of the step [%]", "ns per substep"],
            stages,
            [None, ",.0f", ".1f", ".1f"],
        )
        cmd = f"python benchmarks/perf_summary.py --rounds {a.rounds} --results {a.results}"
        record(
            a.results, name="performance", command=cmd, method="cpu",
            notes=(f"one numba thread; medians of {a.rounds} rounds, ratios the median of the per-round ratios; "
                   f"load average {load0:.1f} before, {load1:.1f} after"),
            values=values, formats=formats, tables={"headline": headline, "vector_stages": stage_table},
        )  # fmt: skip
        print(f"results written to {a.results}")
    return 0


def _ratio_text(r: dict) -> str:
    """The ratio as text: "1.48×", or "real-time factor 8,100" where the ratio has a name of its own."""
    from drill_env.published import fmt_cell

    v = fmt_cell(r["ratio"], "sig3")
    return f"{v}×" if r["ratio_label"] == "ratio" else f"{r['ratio_label']} {v}"


if __name__ == "__main__":
    raise SystemExit(main())
