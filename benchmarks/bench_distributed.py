"""Distributed-string benchmark: element-substeps per second against the lumped kernel, and convergence tables.

Run: ``python benchmarks/bench_distributed.py [--quick] [--tables] [--drillsim PATH]``.

Speed: the compiled batch kernel (:func:`drill_env.physics.distributed.step_batch_distributed`) on the docs/physics.md
§D.5 string (4,800 m pipe + 200 m collars, 167 elements of ≤ 30 m) at dt = 2 ms, (a) vertical and drag-free,
(b) in a 4,000 m J-well (60° tangent) with wellbore friction, drilling at 20 m/h and 115 rpm; one string and a batch
of 64, medians of repeats on one core, next to the lumped kernel (:func:`drill_env.physics.step_batch`, paper
Table 2, dt = 1 ms, stick-slip regime) in the same process. An element-substep is one element advanced by one
substep; the lumped model is one element.

Tables (``--tables``): convergence in element length (discrete natural frequencies against the closed form,
steady hook load and surface torque on the J-well against torque & drag, the stable dt) and in dt (pulse travel
times against L/c, stick-slip period and peak bit speed of drillsim's Inclined_BHA case).

``--drillsim PATH``: times drillsim (Open-Source-Drilling-Community/Dixit-Drillstring-Model-2023, a checkout at
PATH with its dependencies installed) on its ``Tests/Test Cases/Vertical_BHA`` and ``Inclined_BHA`` sheets beside
our model of the same string; skipped when no path is given.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "physics"))

from drill_env.params import paper_table2
from drill_env.params.geometry import physics_d5_string
from drill_env.physics import step_batch, torque_drag
from drill_env.physics.distributed import step_batch_distributed
from drill_env.physics.distributed_check import (
    closed_form_frequencies,
    discrete_frequencies,
    max_stable_dt_s,
)
from drill_env.physics.distributed_params import DistributedConfig, build_distributed, j_well_trajectory
from drill_env.physics.distributed_state import DistributedState, set_steady_state, stack_models
from drill_env.physics.lumped import LumpedState, pack_params
from drill_env.physics.lumped import set_steady_state as lumped_steady
from drill_env.physics.wellbore_friction import Wellbore
from drill_env.units import RPM

DT = 2e-3  # [s]
V0, OM0, EPS = 20.0 / 3600.0, 12.0, 60e6  # drilling point of the J-well case


def machine() -> str:
    return f"{platform.machine()} {os.cpu_count()} cpus, Python {platform.python_version()}"


def _models(case: str, element_length_m: float = 30.0):  # type: ignore[no-untyped-def]
    cfg = DistributedConfig(element_length_m=element_length_m)
    if case == "vertical":
        return build_distributed(physics_d5_string(), wellbore=Wellbore.frictionless(), config=cfg)
    traj = j_well_trajectory()
    s = physics_d5_string(3800.0, 200.0, trajectory=traj)
    return build_distributed(s, wellbore=Wellbore(friction_cased=0.25, friction_open=0.25), config=cfg)


def _distributed_runner(case: str, b: int, clock=time.perf_counter, soa: bool | None = None):  # type: ignore[no-untyped-def]
    m = _models(case)
    models = [m] * b
    params, grid = stack_models(models)
    st = DistributedState.for_models(models)
    for i in range(b):
        set_steady_state(st, i, m, top_speed_m_per_s=V0, rotary_speed_rad_per_s=OM0, rock_energy_pa=EPS)
        st.u[i, m.n_elements] += 1e-5 * (1 + i / b)
    kw = dict(rock_energy_pa=np.full(b, EPS), top_speed_m_per_s=np.full(b, V0),
              rotary_speed_rad_per_s=np.full(b, OM0), dt_s=DT, soa=soa)  # fmt: skip
    step_batch_distributed(st, params, grid, n_steps=2000, **kw)  # compile and settle

    def run(n_steps: int) -> float:
        t0 = clock()
        step_batch_distributed(st, params, grid, n_steps=n_steps, **kw)
        return clock() - t0

    return run, m.n_elements


def _lumped_runner(b: int, clock=time.perf_counter):  # type: ignore[no-untyped-def]
    row = pack_params(paper_table2())
    st = LumpedState.zeros(b)
    for i in range(b):
        lumped_steady(st, i, row, top_speed_m_per_s=0.01, rotary_speed_rad_per_s=10.0, rock_energy_pa=110e6,
                      axial_kick_m=1e-5 * (1 + i / b))  # fmt: skip
    params = np.repeat(row[None], b, 0)
    kw = dict(rock_energy_pa=np.full(b, 110e6), top_speed_m_per_s=np.full(b, 0.01),
              rotary_speed_rad_per_s=np.full(b, 10.0), dt_s=1e-3)  # fmt: skip
    step_batch(st, params, n_steps=20_000, **kw)

    def run(n_steps: int) -> float:
        t0 = clock()
        step_batch(st, params, n_steps=n_steps, **kw)
        return clock() - t0

    return run


CASES = {  # label: (case, string layout of the batch kernel: None its default, False the scalar path)
    "vertical": ("vertical", None),
    "jwell": ("jwell", None),
    "vertical, scalar path": ("vertical", False),
    "jwell, scalar path": ("jwell", False),
}


def speed(quick: bool, results: str | None = None) -> None:
    """Lumped and distributed timings (CPU time) interleaved repeat by repeat, so machine noise hits both alike;
    medians of the rates and of the per-repeat ratios. For B = 64 the default (the env-innermost layout with
    wellbore friction) and the scalar path run side by side."""
    n1, n64, rep = (5_000, 500, 3) if quick else (50_000, 2_000, 7)
    clk = time.process_time
    print(f"{'kernel':<52} {'B':>3} {'M element-substeps/s':>21} {'vs lumped':>10} {'x real time':>12}")
    rows, values = [], {}
    for b, n in ((1, n1), (64, n64)):
        lum = _lumped_runner(b, clk)
        labels = ("vertical", "jwell") if b == 1 else tuple(CASES)
        runners = {lab: _distributed_runner(CASES[lab][0], b, clk, CASES[lab][1]) for lab in labels}
        rates: dict[str, list[float]] = {"lumped": [], **{lab: [] for lab in labels}}
        for _ in range(rep):
            rates["lumped"].append(b * 20 * n / lum(20 * n))
            for lab, (run, ne) in runners.items():
                rates[lab].append(b * n * ne / run(n))
        lr = statistics.median(rates["lumped"])
        print(
            f"{'lumped (Table 2, dt 1 ms)':<52} {b:>3} {lr / 1e6:>21.1f} {1.0:>10.2f} {lr * 1e-3 / b:>12.0f}"
        )
        for lab, (_, ne) in runners.items():
            r = statistics.median(rates[lab])
            ratio = statistics.median([x / y for x, y in zip(rates[lab], rates["lumped"], strict=True)])
            label = f"distributed {lab} ({ne} el., dt 2 ms)"
            print(f"{label:<52} {b:>3} {r / 1e6:>21.1f} {ratio:>10.2f} {r / ne * DT / b:>12.0f}")
            rows.append([f"distributed, {lab} ({ne} elements)", b, r / 1e6, ratio])
            values[f"{lab.replace(', ', '_').replace(' ', '_')}_b{b}"] = r / 1e6
        if b == 64:
            for case in ("jwell", "vertical"):
                pr = [x / y for x, y in zip(rates[case], rates[f"{case}, scalar path"], strict=True)]
                values[f"{case}_b64_vs_scalar"] = statistics.median(pr)
                print(
                    f"  {case}, B = 64: default / scalar path {values[f'{case}_b64_vs_scalar']:.2f}x (median of repeats)"
                )
    if results:
        from drill_env.published import record, table

        tab = table(
            ["kernel", "B", "M element-substeps/s", "vs lumped step_batch"], rows, [None, ".0f", ".1f", ".2f"]
        )
        record(results, name="distributed_speed", method="cpu", values=values, formats=dict.fromkeys(values, ".2f"),
               command=f"python benchmarks/bench_distributed.py{' --quick' if quick else ''} --speed-results {results}",
               notes=f"one numba thread, CPU time; medians of {rep} interleaved repeats", tables={"speed": tab})  # fmt: skip
        print(f"results written to {results}")


ELEMENT_LENGTHS_M = (200.0, 100.0, 50.0, 30.0, 15.0, 7.5)
DTS_S = (0.25e-3, 0.5e-3, 1e-3, 2e-3, 4e-3)


def element_rows(lengths: tuple[float, ...] = ELEMENT_LENGTHS_M) -> list[list[float]]:
    """Convergence in element length: [ds_max, N, axial f1..f3 error %, torsional f1..f3 error %, J-well hook
    load error %, J-well surface torque error % (the damping loads no steady state since issue 20), stable dt ms]."""
    s = physics_d5_string()
    fa0, ft0 = closed_form_frequencies(s, "axial"), closed_form_frequencies(s, "torsional")
    traj = j_well_trajectory()
    sj = physics_d5_string(3800.0, 200.0, trajectory=traj)
    td = torque_drag(traj, sj, operation="rotating_off_bottom", friction_factor=0.25)
    rows = []
    for ds in lengths:
        cfg = DistributedConfig(element_length_m=ds)
        m = build_distributed(s, config=cfg)
        ea = (discrete_frequencies(m, "axial") / fa0 - 1) * 100
        et = (discrete_frequencies(m, "torsional") / ft0 - 1) * 100
        mj = build_distributed(sj, wellbore=Wellbore(friction_cased=0.25, friction_open=0.25), config=cfg)
        st = DistributedState.for_models([mj])
        out = set_steady_state(
            st, 0, mj, top_speed_m_per_s=0.0, rotary_speed_rad_per_s=10.0, rock_energy_pa=None
        )
        eh = (out["hookload_n"] / td.hookload_n - 1) * 100
        eq = (out["surface_torque_nm"] / td.surface_torque_nm - 1) * 100
        rows.append([ds, float(m.n_elements), *map(float, ea), *map(float, et), float(eh), float(eq),
                     1e3 * max_stable_dt_s(m, 1e8, 20.0)])  # fmt: skip
    return rows


def dt_rows(dts: tuple[float, ...] = DTS_S) -> list[list[float]]:
    """Convergence in dt (30 m elements): [dt ms, axial and torsional pulse arrival error vs L/c %, drillsim
    Inclined_BHA stick-slip period s, median peak bit speed rpm]."""
    import test_distributed_stickslip as tss
    from test_distributed import _free_string
    from test_distributed_stickslip import _bit_rpm_series, _cycle_peaks, drillsim_inclined_bha

    s = physics_d5_string()
    c_a, c_t = np.sqrt(2.07e11 / 7850.0), np.sqrt(7.96e10 / 7850.0)
    collar, pipe = s.sections
    rows = []
    for dt in dts:
        errs = []
        for kind, c, zp, zc in (("axial", c_a, pipe.steel_area_m2, collar.steel_area_m2),
                                ("torsional", c_t, pipe.polar_moment_m4, collar.polar_moment_m4)):  # fmt: skip
            _, params, grid, st = _free_string()
            n = int(2.0 / dt)
            rec = step_batch_distributed(st, params, grid, rock_energy_pa=np.array([1e8]),
                                         top_speed_m_per_s=np.array([0.01 if kind == "axial" else 0.0]),
                                         rotary_speed_rad_per_s=np.array([1.0 if kind == "torsional" else 0.0]),
                                         dt_s=dt, n_steps=n, record_every=1)[0]  # fmt: skip
            sig = rec[:, 1] / 0.01 if kind == "axial" else rec[:, 3]
            first = 4.0 * zp / (zp + zc)
            t = (np.arange(sig.size) + 1) * dt
            errs.append(float((t[np.argmax(sig > 0.5 * first)] / (s.length_m / c) - 1) * 100))
        old = tss.DT
        tss.DT = dt
        try:
            tt, rpm, _ = _bit_rpm_series(drillsim_inclined_bha())
        finally:
            tss.DT = old
        k = tt > 20.0
        tp, pk = _cycle_peaks(tt[k], rpm[k], 60.0, 1.5)
        rows.append([dt * 1e3, errs[0], errs[1], float(np.mean(np.diff(tp))), float(np.median(pk))])
    return rows


ELEMENT_COLUMNS = ["max element [m]", "elements (§D.5 string)", "axial f1 error [%]", "axial f2 error [%]",
                   "axial f3 error [%]", "torsional f1 error [%]", "torsional f2 error [%]", "torsional f3 error [%]",
                   "J-well hook load vs T&D [%]", "J-well torque vs T&D [%]", "stable dt [ms]"]  # fmt: skip
DT_COLUMNS = ["dt [ms]", "axial arrival vs L/c [%]", "torsional arrival vs L/c [%]",
              "Inclined_BHA stick-slip period [s]", "median peak bit speed [rpm]"]  # fmt: skip


def tables(results: str | None = None) -> None:
    er, dr = element_rows(), dt_rows()
    print("\nConvergence in element length")
    print(" ".join(f"{c[:14]:>14}" for c in ELEMENT_COLUMNS))
    for r in er:
        print(" ".join(f"{v:>14.4g}" for v in r))
    print("\nConvergence in dt (30 m elements): pulse travel time vs L/c, drillsim Inclined_BHA stick-slip")
    print(" ".join(f"{c[:14]:>14}" for c in DT_COLUMNS))
    for r in dr:
        print(" ".join(f"{v:>14.4g}" for v in r))
    if results:
        from drill_env.published import record, table

        record(
            results, name="distributed_convergence", method="deterministic",
            command=f"python benchmarks/bench_distributed.py --tables --results {results}",
            tables={
                "element_length": table(ELEMENT_COLUMNS, er, [".1f", ".0f"] + ["+.3f"] * 6 + ["+.4f", "+.2f", ".1f"]),
                "dt": table(DT_COLUMNS, dr, [".2f", "+.2f", "+.2f", ".2f", ".1f"]),
            },
        )  # fmt: skip
        print(f"results written to {results}")


def _commit_of(root: Path) -> str:
    """`` (<short hash>)`` of a git checkout at ``root``, or nothing when it is not one."""
    r = subprocess.run(
        ["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True, text=True
    )
    return f" ({r.stdout.strip()})" if r.returncode == 0 and r.stdout.strip() else ""


def drillsim(path: str, results: str | None = None, repeats: int = 3) -> None:
    """Time drillsim's ``driver.main_driver(sheet, out, "stribeck", save_pickle=False)`` (RK45, max step 1 ms) on
    its Vertical_BHA and Inclined_BHA sheets (60 s simulated each) in a subprocess, then ours on Inclined_BHA (the
    case tests/physics/test_distributed_stickslip.py compares with drillsim's stick-slip): CPU time of the run
    (``time.process_time`` inside drillsim's process; ours after a compiling run), medians of ``repeats``."""
    root = Path(path)
    pkg = root / "drillsim-main"
    if not (pkg / "drillsim").exists():
        print(f"--drillsim {path}: no drillsim-main/drillsim there; skipped")
        return
    import tempfile

    theirs: dict[str, float] = {}
    for case in ("Vertical_BHA", "Inclined_BHA"):
        sheet = root / "Tests" / "Test Cases" / case / "Input" / "EM_drill_sim_input_sheet.xlsx"
        runs = []
        for _ in range(repeats):
            with tempfile.TemporaryDirectory() as out:
                code = ("import time; from drillsim.driver import main_driver; t = time.process_time(); "
                        f"main_driver(r'{sheet}', r'{out}', 'stribeck', save_pickle=False); "
                        "print(time.process_time() - t)")  # fmt: skip
                res = subprocess.run([sys.executable, "-c", code], cwd=pkg, capture_output=True, text=True)
            if res.returncode != 0:
                raise SystemExit(f"drillsim {case} failed (rc {res.returncode}): {res.stderr[-500:]}")
            runs.append(float(res.stdout.strip().splitlines()[-1]))
        theirs[case] = statistics.median(runs)
        print(f"drillsim {case}: {theirs[case]:.2f} s CPU for 60 s simulated (median of {repeats})")
    from test_distributed_stickslip import _bit_rpm_series, drillsim_inclined_bha

    m = drillsim_inclined_bha()
    _bit_rpm_series(m, 2.0)  # compile

    def ours_once() -> float:
        t0 = time.process_time()
        _bit_rpm_series(m)
        return time.process_time() - t0

    ours = statistics.median(ours_once() for _ in range(repeats))
    ratio = theirs["Inclined_BHA"] / ours
    print(f"ours Inclined_BHA ({m.n_elements} elements, dt 2 ms): {ours:.4f} s CPU for 60 s simulated; "
          f"drillsim / ours {ratio:,.0f}x")  # fmt: skip
    if results:
        from drill_env.published import record, table

        rows = [["drillsim, Vertical_BHA (RK45, max step 1 ms)", theirs["Vertical_BHA"], 60.0 / theirs["Vertical_BHA"]],
                ["drillsim, Inclined_BHA (RK45, max step 1 ms)", theirs["Inclined_BHA"], 60.0 / theirs["Inclined_BHA"]],
                [f"drill_env, Inclined_BHA ({m.n_elements} elements, dt 2 ms)", ours, 60.0 / ours]]  # fmt: skip
        tab = table(
            ["simulator, case", "CPU s for 60 s simulated", "× real time"], rows, [None, ".3g", ",.1f"]
        )
        record(results, name="drillsim_speed", method="cpu", values={"inclined_ratio": ratio},
               formats={"inclined_ratio": ",.0f"}, tables={"speed": tab},
               command=f"python benchmarks/bench_distributed.py --no-speed --drillsim <checkout> --drillsim-results {results}",
               notes=f"drillsim: Open-Source-Drilling-Community/Dixit-Drillstring-Model-2023{_commit_of(root)}, its own "
               f"sheets, 'stribeck' friction; CPU time, medians of {repeats} runs")  # fmt: skip
        print(f"results written to {results}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer substeps and repeats")
    ap.add_argument("--tables", action="store_true", help="print the convergence tables")
    ap.add_argument("--results", default=None, help="with --tables: write them as a drill_env.published file")
    ap.add_argument(
        "--speed-results", default=None, help="write the speed table as a drill_env.published file"
    )
    ap.add_argument("--no-speed", action="store_true", help="skip the speed measurement")
    ap.add_argument(
        "--drillsim", default="", help="path of a drillsim checkout (Dixit-Drillstring-Model-2023)"
    )
    ap.add_argument(
        "--drillsim-results", default=None, help="with --drillsim: write its table (drill_env.published)"
    )
    a = ap.parse_args()
    print(machine())
    if not a.no_speed:
        speed(a.quick, a.speed_results)
    if a.tables:
        tables(a.results)
    if a.drillsim:
        drillsim(a.drillsim, a.drillsim_results)
    print(f"(RPM constant check: 40 rpm = {40 * RPM:.4f} rad/s)")


if __name__ == "__main__":
    main()
