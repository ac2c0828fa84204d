"""Physics benchmark: substeps per second of the compiled lumped RGD kernel vs the same code interpreted.

Run: ``python benchmarks/bench_physics.py [--quick]``.

At the default dt = 1e-3 s in a stick-slip regime (ε = 110 MPa, Ω0 = 10 rad/s, V0 = 0.01 m/s) it prints, for one
string and for a batch of 64, the compiled kernel's substeps/s (median of repeats, one core), the same kernel's
Python source run by the interpreter (numba's ``py_func`` with its callees swapped for their ``py_func`` too, so
it is exactly the same model, not a rewrite) and the ratio; then the paper's Case 2 (5500 s, 550,000 KF steps)
compute time: physics at 1e-3 s plus the Kalman filter at 0.01 s.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
import types
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from drill_env.params import paper_table2
from drill_env.physics import bitrock, lumped
from drill_env.physics.lumped import LumpedState, pack_params, set_steady_state, step_batch

DT = 1e-3
EPS, OM0, V0 = 110e6, 10.0, 0.01


def machine() -> str:
    return f"{platform.machine()} {platform.processor() or ''} {os.cpu_count()} cpus, Python {platform.python_version()}"


def make_batch(b: int) -> tuple[LumpedState, np.ndarray]:
    row = pack_params(paper_table2())
    st = LumpedState.zeros(b)
    for i in range(b):
        set_steady_state(st, i, row, top_speed_m_per_s=V0, rotary_speed_rad_per_s=OM0, rock_energy_pa=EPS,
                         axial_kick_m=1e-5 * (1 + i / b))  # fmt: skip
    return st, np.repeat(row[None], b, 0)


def compiled_rate(
    b: int, n_steps: int, repeats: int, clock: Callable[[], float] = time.perf_counter
) -> tuple[float, float]:
    st, params = make_batch(b)
    kw = dict(rock_energy_pa=np.full(b, EPS), top_speed_m_per_s=np.full(b, V0),
              rotary_speed_rad_per_s=np.full(b, OM0), dt_s=DT)  # fmt: skip
    step_batch(st, params, n_steps=20_000, **kw)  # compile + enter the stick-slip limit cycle
    times = []
    for _ in range(repeats):
        t0 = clock()
        step_batch(st, params, n_steps=n_steps, **kw)
        times.append(clock() - t0)
    # regime check after the timing: fraction of time the bit is stuck (ω = 0), sampled every 10 substeps
    rec = step_batch(st, params, n_steps=20_000, record_every=10, **kw)
    stuck = float(np.mean(rec["omega"] <= 0.0))
    return b * n_steps / statistics.median(times), stuck


def interpreted_run_batch() -> types.FunctionType:
    """``_run_batch`` with every compiled callee replaced by its Python source (same model, interpreted)."""
    from drill_env.physics import lumped_state

    gb = dict(bitrock.__dict__)
    gb["wrap_index"] = bitrock.wrap_index.py_func
    g = dict(lumped.__dict__)
    for name in ("surface_below", "write_surface", "interface_law"):
        g[name] = types.FunctionType(getattr(bitrock, name).py_func.__code__, gb)
    for name in ("load_state", "store_state"):
        g[name] = getattr(lumped_state, name).py_func
    for name in ("substep_consts", "substep", "_record"):
        g[name] = types.FunctionType(getattr(lumped, name).py_func.__code__, g)
    return types.FunctionType(lumped._run_batch.py_func.__code__, g)


def interpreted_rate(b: int, n_steps: int, clock: Callable[[], float] = time.perf_counter) -> float:
    st, params = make_batch(b)
    fn = interpreted_run_batch()
    rec = np.empty((b, 0), lumped.REC_DTYPE).view(np.recarray)
    inputs = np.empty((b, 4))
    inputs[:, 0], inputs[:, 1], inputs[:, 2], inputs[:, 3] = EPS, V0, OM0, 0.0  # ε, V_top, Ω_top, W_0
    t0 = clock()
    fn(params.view(np.recarray), inputs, st.rec.view(np.recarray), st.surf, (DT, n_steps, 0), rec)
    return b * n_steps / (clock() - t0)


def simulate_vs_step_batch(
    duration_s: float, repeats: int, clock: Callable[[], float] = time.perf_counter
) -> tuple[float, float]:
    """substeps/s of ``simulate_lumped`` (recording every substep) and of ``step_batch`` (no recording) on the
    same run (one string, from the same steady state plus kick)."""
    kw = dict(
        dt_s=DT, top_speed_m_per_s=V0, rotary_speed_rad_per_s=OM0, rock_energy_pa=EPS, axial_kick_m=1e-5
    )
    lumped.simulate_lumped(duration_s=1.0, **kw)  # compile
    n = round(duration_s / DT)
    t_sim, t_bat = [], []
    for _ in range(repeats):
        t0 = clock()
        lumped.simulate_lumped(duration_s=duration_s, record_every=1, **kw)
        t_sim.append(clock() - t0)
        st, params = make_batch(1)
        t0 = clock()
        step_batch(st, params, rock_energy_pa=np.full(1, EPS), top_speed_m_per_s=np.full(1, V0),
                   rotary_speed_rad_per_s=np.full(1, OM0), dt_s=DT, n_steps=n)  # fmt: skip
        t_bat.append(clock() - t0)
    return n / statistics.median(t_sim), n / statistics.median(t_bat)


def case2_compute(clock: Callable[[], float] = time.perf_counter) -> dict[str, float]:
    from drill_env.reproduce import case2

    case2.simulate(0, progress=False, duration_s=20.0)  # warm up / compile
    from drill_env.estimation import RopKalmanFilter

    t0 = clock()
    d = case2.simulate(0, progress=False)
    t1 = clock()
    RopKalmanFilter(dt_s=case2.SAMPLE_S).filter(d["y"])
    t2 = clock()
    return {"physics_s": t1 - t0, "kalman_s": t2 - t1, "total_s": t2 - t0, "kf_steps": float(d["y"].shape[0])}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="fewer steps and repeats")
    ap.add_argument("--no-case2", action="store_true")
    a = ap.parse_args()
    n_total = 400_000 if a.quick else 4_000_000
    repeats = 3 if a.quick else 7
    n_interp = 20_000 if a.quick else 100_000
    print(f"machine: {machine()}")
    print(
        f"model: paper Table 2 (M = 3.4e4 kg), dt = {DT} s, eps = {EPS / 1e6:g} MPa, Omega0 = {OM0} rad/s (stick-slip)"
    )
    print(
        f"{'batch':>6} {'compiled [M substeps/s]':>24} {'interpreted [M/s]':>18} {'ratio':>8} {'stuck time':>10}"
    )
    for b in (1, 64):
        rate, stuck = compiled_rate(b, max(1, n_total // b), repeats)
        slow = interpreted_rate(b, max(1, n_interp // b))
        print(f"{b:>6} {rate / 1e6:>24.2f} {slow / 1e6:>18.3f} {rate / slow:>8.0f} {stuck:>10.2f}")
    sim, bat = simulate_vs_step_batch(20.0 if a.quick else 100.0, repeats)
    print(f"simulate_lumped (records every substep) {sim / 1e6:.2f} M substeps/s vs step_batch (no records) "
          f"{bat / 1e6:.2f} M/s on the same run: ratio {sim / bat:.2f} (target >= 0.8)")  # fmt: skip
    if not a.no_case2:
        c = case2_compute()
        print(f"paper Case 2 ({c['kf_steps']:.0f} KF steps; physics at 1e-3 s): physics {c['physics_s']:.3f} s, "
              f"Kalman filter {c['kalman_s']:.3f} s, total {c['total_s']:.3f} s")  # fmt: skip


if __name__ == "__main__":
    main()
