"""Wall-clock times of the README's commands, first run (numba compiling) vs warm, as the README's timing table.

Run: ``python benchmarks/readme_timings.py [--repeats 3] [--skip-observers] [--suite]``.

Each command runs as a user runs it, in a fresh process (``python -m drill_env.cli …`` = ``drill-env …``), so the
times include interpreter start-up and imports. "First run" uses an empty numba cache (a fresh temporary
``NUMBA_CACHE_DIR`` per command), so that command's kernels compile; "warm" reruns reuse its cache. The baseline row is the same-process
cost every command pays: ``python -c "import drill_env"`` with the warm cache. Prints a Markdown table with the
machine named, the median and the range (min–max) of the warm runs, and the ratio warm median / start-up.
``--suite`` also times the default test suite once (``python -m pytest -q``, several minutes).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

COMMANDS: dict[str, list[str]] = {
    "drill-env demo": ["-m", "drill_env.cli", "demo", "--no-progress", "--out", "{out}"],
    "drill-env reproduce case1": [
        "-m",
        "drill_env.cli",
        "reproduce",
        "case1",
        "--no-progress",
        "--out",
        "{out}",
    ],
    "drill-env reproduce case2": [
        "-m",
        "drill_env.cli",
        "reproduce",
        "case2",
        "--no-progress",
        "--out",
        "{out}",
    ],
    "drill-env benchmark-observers --quick": [
        "-m",
        "drill_env.cli",
        "benchmark-observers",
        "--quick",
        "--no-progress",
        "--out",
        "{out}",
    ],
}


def run(args: list[str], env: dict[str, str], out: Path) -> float:
    cmd = [sys.executable, *(a.replace("{out}", str(out)) for a in args)]
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=ROOT, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}, Python {platform.python_version()}"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--repeats", type=int, default=3, help="warm runs per command (default 3)")
    p.add_argument("--skip-observers", action="store_true", help="leave out benchmark-observers --quick")
    p.add_argument("--suite", action="store_true", help="also time the default test suite once")
    p.add_argument(
        "--results", default=None, help="also write the table as a drill_env.published result file"
    )
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="readme_timings_") as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(tmp) / "numba"), "PYTHONPATH": str(ROOT)}
        rows = []
        for k, (name, cmd) in enumerate(COMMANDS.items()):
            if args.skip_observers and "observers" in name:
                continue
            env = {**env, "NUMBA_CACHE_DIR": str(Path(tmp) / f"numba{k}")}
            first = run(cmd, env, Path(tmp) / "first")
            warm = [run(cmd, env, Path(tmp) / f"warm{k}") for k in range(max(args.repeats, 1))]
            rows.append((name, first, warm))
            print(
                f"{name}: first {first:.1f} s, warm {', '.join(f'{w:.1f}' for w in warm)} s", file=sys.stderr
            )
        base = [run(["-c", "import drill_env"], env, Path(tmp)) for _ in range(max(args.repeats, 1))]
        suite = None
        if args.suite:
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"], cwd=ROOT, env=env,
                           check=False, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
            suite = time.perf_counter() - t0
    b = statistics.median(base)
    print(f"Machine: {machine()}; load average {os.getloadavg()[0]:.1f} at the end.\n")
    print("| command | first run (compiles numba kernels) | warm: median (range) | warm / start-up |")
    print("|---|---|---|---|")
    for name, first, warm in rows:
        m = statistics.median(warm)
        print(f"| `{name}` | {first:.1f} s | {m:.1f} s ({min(warm):.1f}–{max(warm):.1f}) | {m / b:.0f}× |")
    print(
        f'| start-up: `python -c "import drill_env"` (baseline) | | {b:.2f} s ({min(base):.2f}–{max(base):.2f}) | 1× |'
    )
    if suite is not None:
        print(f"| `python -m pytest` (default suite, warm cache) | | {suite / 60:.1f} min (one run) | |")
    if args.results:
        from drill_env.published import record, table

        trows = [[f"`{name}`", first, statistics.median(warm), f"{min(warm):.1f}–{max(warm):.1f}",
                  statistics.median(warm) / b] for name, first, warm in rows]  # fmt: skip
        trows.append(
            ['start-up: `python -c "import drill_env"`', None, b, f"{min(base):.2f}–{max(base):.2f}", 1.0]
        )
        load = os.getloadavg()[0]
        record(
            args.results, name="command_timings", method="wall",
            command="python benchmarks/readme_timings.py --repeats " + str(args.repeats) + " --results " + args.results,
            notes=f"load average {load:.1f} at the end; first run: empty numba cache; warm: median of the repeats",
            values={"load_average": load},
            formats={"load_average": ".1f"},
            tables={"commands": table(
                ["command", "first run [s] (compiles)", "warm: median [s]", "warm: range [s]", "warm / start-up"],
                trows, [None, ".1f", ".1f", None, ".0f"],
            )},
        )  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
