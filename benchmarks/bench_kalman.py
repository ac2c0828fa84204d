"""Kalman benchmark: updates per second of the compiled ROP filter vs a plain NumPy loop and filterpy.

Run: ``python benchmarks/bench_kalman.py [--quick]``.

One "update" is one predict + correct step of one 4-state filter (the paper's model, dt = 0.01 s, Q and R of
§5.2). Printed for a batch of 1 and of 64 (``kf_run`` over a (B, T, 2) sequence, one core), next to the same
equations as a per-step NumPy loop (``numpy.linalg.solve`` gain, Joseph form) and filterpy's ``KalmanFilter``
(where installed), all in the same process, with the ratios. Figures are medians over repeats.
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

from drill_env.estimation import default_P0, kf_run, rop_model
from drill_env.estimation.rop_kf import rop_kf_run


def machine() -> str:
    return f"{platform.machine()} {os.cpu_count()} cpus, Python {platform.python_version()}"


def median_time(fn, repeats: int, clock=time.perf_counter) -> float:  # type: ignore[no-untyped-def]
    times = []
    for _ in range(repeats):
        t0 = clock()
        fn()
        times.append(clock() - t0)
    return statistics.median(times)


def numpy_loop(F, H, Q, R, ys: np.ndarray) -> np.ndarray:
    x = np.zeros(4)
    P = default_P0()
    eye = np.eye(4)
    out = np.empty((ys.shape[0], 4))
    for k, y in enumerate(ys):
        x = F @ x
        P = F @ P @ F.T + Q
        S = H @ P @ H.T + R
        K = np.linalg.solve(S, H @ P).T
        x = x + K @ (y - H @ x)
        A = eye - K @ H
        P = A @ P @ A.T + K @ R @ K.T
        out[k] = x
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    repeats = 3 if a.quick else 7
    n_total = 500_000 if a.quick else 4_000_000
    n_slow = 5_000 if a.quick else 20_000
    F, H, Q, R = rop_model(0.01)
    rng = np.random.default_rng(0)
    print(f"machine: {machine()}")
    print(f"{'batch':>6} {'structured rop_kf_run [M updates/s]':>36} {'generic kf_run [M updates/s]':>30}")
    rates = {}
    for b in (1, 64):
        T = n_total // b
        ys = rng.standard_normal((b, T, 2)) * 0.01
        x0 = np.zeros((b, 4))
        P0 = np.repeat(default_P0()[None], b, 0)
        out = np.empty((b, T, 4))
        kf_run(x0, P0, F, Q, H, R, ys[:, :10], False)  # compile
        rop_kf_run(x0.copy(), P0.copy(), 0.01, Q, R, ys[:, :10], out, True)

        def structured(ys=ys, x0=x0, P0=P0, out=out) -> None:
            rop_kf_run(x0.copy(), P0.copy(), 0.01, Q, R, ys, out, True)  # stores x̂(t|t) like kf_run

        t = median_time(lambda ys=ys, x0=x0, P0=P0: kf_run(x0, P0, F, Q, H, R, ys, False), repeats)
        ts = median_time(structured, repeats)
        rates[b] = b * T / ts
        print(f"{b:>6} {rates[b] / 1e6:>36.2f} {b * T / t / 1e6:>30.2f}")
    ys1 = rng.standard_normal((n_slow, 2)) * 0.01
    t_np = median_time(lambda: numpy_loop(F, H, Q, R, ys1), max(1, repeats // 2))
    np_rate = n_slow / t_np
    print(f"plain NumPy per-step loop: {np_rate / 1e6:.4f} M updates/s; compiled/NumPy ratio "
          f"{rates[1] / np_rate:.0f} (batch 1), {rates[64] / np_rate:.0f} (batch 64)")  # fmt: skip
    # same answers
    ref = numpy_loop(F, H, Q, R, ys1[:2000])
    got = kf_run(np.zeros((1, 4)), default_P0()[None], F, Q, H, R, ys1[None, :2000], False)[0][0]
    print(f"max |compiled - NumPy| over 2000 steps: {np.abs(ref - got).max():.2e}")
    try:
        from filterpy.kalman import KalmanFilter as FpKF
    except ImportError:
        print("filterpy not installed: its baseline skipped (pip install filterpy)")
        return
    f = FpKF(dim_x=4, dim_z=2)
    f.F, f.H, f.Q, f.R, f.P = F, H, Q, R, default_P0()

    def run_fp() -> None:
        for y in ys1:
            f.predict()
            f.update(y)

    fp_rate = n_slow / median_time(run_fp, max(1, repeats // 2))
    print(f"filterpy KalmanFilter: {fp_rate / 1e6:.4f} M updates/s; compiled/filterpy ratio "
          f"{rates[1] / fp_rate:.0f} (batch 1), {rates[64] / fp_rate:.0f} (batch 64)")  # fmt: skip


if __name__ == "__main__":
    main()
