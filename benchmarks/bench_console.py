"""The driller's console: update rate, latency and the server's CPU cost per env step, against the bare env.

Run: ``python benchmarks/bench_console.py [--rounds 3] [--window 8] [--results docs/results/console.json]
[--screenshot docs/figures/console.png]``.

``drill-env console --port 0 --no-browser`` runs in a child process; headless Chromium (Debian's, /usr/bin/chromium,
driven by Playwright) opens 1 or 3 tabs on it. Per configuration and round, over ``--window`` seconds of wall time:

* **update rate**: env steps per second (the server's counter), frames sent per second, and chart redraws per
  second in each tab (the page counts its own redraws; the median over tabs);
* **latency**: the page's own WOB slider moved by script every 0.25 s: command to acknowledgement (the state
  message carrying the command's id, the round trip through the server, as the page sees it) and command to the
  first chart redraw that shows a step taken with the new setpoint; and the same round trip for a Python
  WebSocket client beside the tabs (the server's own part, without a page to draw);
* **server CPU per env step**: the server process's CPU time (``time.process_time`` read through its
  ``/api/stats``: the env, the frames, the sockets, every thread) over the steps it took; the baseline is the bare
  ``DrillingEnv`` (same task and setpoints, episodes reset as they end) stepped in this process in the same round
  while the console is paused.

Configurations: as fast as it runs (``max``) with 1 and 3 tabs, and ×10 real time with 1 tab (what a user
watches: 10 steps a second; there the CPU per step holds the server's fixed cost of its loop and frames).
Printed: medians over the rounds and the ratio of the console's CPU per step to the bare env's.
``--screenshot`` also saves the page with an agent driving the default task (the docs' figure).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--no-first-run"]  # fmt: skip
CONFIGS = (("max", 1), ("max", 3), ("10", 1))  # (speed, tabs)


def start_server(*args: str) -> tuple[subprocess.Popen, str]:
    cmd = [
        sys.executable,
        "-m",
        "drill_env.cli",
        "console",
        "--port",
        "0",
        "--no-browser",
        "--speed",
        "max",
        *args,
    ]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})  # fmt: skip
    line = proc.stdout.readline()
    m = re.search(r"serving (http://\S+/)", line)
    if m is None:
        proc.kill()
        raise SystemExit(f"drill-env console did not start: {line!r} {proc.stderr.read()!r}")
    return proc, m.group(1)


def stats(url: str) -> dict:
    with urllib.request.urlopen(url + "api/stats", timeout=10) as r:
        return json.loads(r.read())


def read(ws, timeout: float = 30.0) -> dict:
    """The next message of a tab: JSON text, or a binary frame (its header is enough here)."""
    data = ws.recv(timeout=timeout)
    if isinstance(data, bytes):
        n = int.from_bytes(data[:4], "little")
        return json.loads(data[4 : 4 + n])
    return json.loads(data)


def command(url: str, **cmd: object) -> None:
    """One command over a short-lived WebSocket (a control tab), waiting for its acknowledgement."""
    from websockets.sync.client import connect

    with connect(url.replace("http", "ws") + "ws", max_size=None) as ws:
        read(ws)  # hello
        ws.send(json.dumps({**cmd, "id": 10**9}))
        end = time.monotonic() + 30
        while time.monotonic() < end:
            m = read(ws)
            st = m.get("state", {})
            if st.get("ack") == 10**9 and st.get("busy") is None:
                return
    raise RuntimeError(f"no acknowledgement of {cmd}")


def bare_env_cpu_per_step(n: int) -> float:
    """CPU seconds per step of the bare env: the console's default task at its initial setpoints."""
    from drill_env.envs import DrillingEnv, setpoints_to_action

    env = DrillingEnv(scenario="default")
    env.reset(seed=0)
    a = setpoints_to_action(40e3, 100.0, env.config)
    for _ in range(50):
        env.step(a)
    t0 = time.process_time()
    for _ in range(n):
        _, _, te, tr, _ = env.step(a)
        if te or tr:
            env.reset()
    dt = time.process_time() - t0
    env.close()
    return dt / n


def page_stats(page) -> dict:
    return page.evaluate(
        "({draws: consoleStats.draws, frames: consoleStats.frames, ack: consoleStats.ackMs.slice(),"
        " effect: consoleStats.effectMs.slice()})"
    )


def measure(ctx, url: str, speed: str, tabs: int, window_s: float) -> dict:
    command(url, cmd="reset", seed=0)
    command(url, cmd="set", wob_kn=40.0, rpm=100.0)
    command(url, cmd="speed", speed=speed)
    command(url, cmd="run")
    pages = []
    for _ in range(tabs):
        pg = ctx.new_page()
        pg.goto(url)
        pg.wait_for_function("consoleStats.draws > 2", timeout=60_000)
        pages.append(pg)
    time.sleep(1.0)
    s0, p0 = stats(url), [page_stats(p) for p in pages]
    t_end = time.monotonic() + window_s
    k = 0
    while time.monotonic() < t_end:  # the driller moves the slider: 40 <-> 60 kN
        k += 1
        pages[0].evaluate(
            "v => { const el = document.getElementById('wob'); el.value = String(v);"
            " el.dispatchEvent(new Event('input')); el.dispatchEvent(new Event('change')); }",
            40 + 20 * (k % 2),
        )
        time.sleep(0.25)
    time.sleep(0.3)
    s1, p1 = stats(url), [page_stats(p) for p in pages]
    ack_py = python_client_ack_ms(url, 20)  # the server's part of the latency, the tabs still open
    for pg in pages:
        pg.close()
    command(url, cmd="pause")
    wall = s1["wall_s"] - s0["wall_s"]
    steps = s1["steps"] - s0["steps"]
    ack = p1[0]["ack"][len(p0[0]["ack"]) :]
    effect = p1[0]["effect"][len(p0[0]["effect"]) :]
    return {
        "steps_per_s": steps / wall,
        "frames_per_s": (s1["frames"] - s0["frames"]) / wall,
        "draws_per_s": statistics.median((b["draws"] - a["draws"]) / wall for a, b in zip(p0, p1)),
        "cpu_ms_per_step": 1e3 * (s1["process_time_s"] - s0["process_time_s"]) / max(steps, 1),
        "cpu_share": (s1["process_time_s"] - s0["process_time_s"]) / wall,
        "kb_per_s": (s1["bytes"] - s0["bytes"]) / wall / 1e3,
        "ack_ms": ack,
        "effect_ms": effect,
        "ack_py_ms": ack_py,
    }


def python_client_ack_ms(url: str, n: int) -> list[float]:
    """Command to acknowledgement seen by a Python WebSocket client (no page to draw: the server's own part)."""
    from websockets.sync.client import connect

    out = []
    with connect(url.replace("http", "ws") + "ws", max_size=None) as ws:
        read(ws)
        for i in range(1, n + 1):
            t0 = time.perf_counter()
            ws.send(json.dumps({"cmd": "set", "wob_kn": 40.0 + 20 * (i % 2), "id": 2 * 10**9 + i}))
            while read(ws).get("state", {}).get("ack") != 2 * 10**9 + i:
                pass
            out.append(1e3 * (time.perf_counter() - t0))
            time.sleep(0.1)
    return out


def pct(xs: list[float], q: float) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(round(q * (len(xs) - 1))))] if xs else float("nan")


def screenshot(ctx, path: str) -> None:
    """A fresh console with the extremum-seeking baseline drilling the default task: its first ten minutes (at ×30),
    the cursor on the entry into the limestone stringer so the legends show the values there."""
    proc, url = start_server("--agent", "extremum_seeking", "--speed", "30")  # the same episode every time
    try:
        pg = ctx.new_page()
        pg.set_viewport_size({"width": 1600, "height": 1000})
        pg.goto(url)
        pg.wait_for_function(
            "consoleData.time_s.length > 0 && consoleData.time_s.at(-1) >= 600", timeout=120_000
        )
        command(url, cmd="pause")
        time.sleep(0.3)
        x = pg.evaluate(  # the first second in the hardest layer, in pixels of the ROP chart's plot area
            "() => { const d = consoleData, e = d.rock_energy_mpa, m = Math.max(...e.filter(v => v !== null));"
            " const t = d.time_s[e.indexOf(m)]; const u = consoleCharts().find(c => c.id === 'rop').u;"
            " return u.valToPos(t, 'x'); }"
        )
        box = pg.locator("#chart-rop .u-over").bounding_box()
        pg.mouse.move(box["x"] + x, box["y"] + 0.5 * box["height"])
        time.sleep(0.5)
        pg.screenshot(path=path)
        pg.close()
    finally:
        proc.terminate()
        proc.wait(timeout=20)
    print(f"screenshot written to {path}")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--window", type=float, default=8.0, help="seconds of wall time per measurement")
    p.add_argument("--results", default=None)
    p.add_argument("--screenshot", default=None, metavar="PNG")
    a = p.parse_args(argv)
    from playwright.sync_api import sync_playwright

    if not Path(CHROMIUM).is_file():
        raise SystemExit("needs Debian's Chromium at /usr/bin/chromium: apt-get install -y chromium")
    proc, url = start_server()
    res: dict[tuple[str, int], list[dict]] = {}
    bare: list[float] = []
    try:
        with sync_playwright() as pw:
            ctx = pw.chromium.launch_persistent_context(
                tempfile.mkdtemp(prefix="chromium_"), executable_path=CHROMIUM, headless=True, args=FLAGS,
                viewport={"width": 1500, "height": 950},
            )  # fmt: skip
            for r in range(a.rounds):
                command(url, cmd="pause")
                bare.append(bare_env_cpu_per_step(3000))
                for speed, tabs in CONFIGS:
                    m = measure(ctx, url, speed, tabs, a.window)
                    res.setdefault((speed, tabs), []).append(m)
                    print(f"round {r + 1} ×{speed} {tabs} tab(s): {m['steps_per_s']:,.0f} steps/s, "
                          f"{m['frames_per_s']:.1f} frames/s, {m['draws_per_s']:.1f} redraws/s, "
                          f"{m['cpu_ms_per_step']:.3f} ms CPU/step (bare env {1e3 * bare[-1]:.3f})", flush=True)  # fmt: skip
            if a.screenshot:
                screenshot(ctx, a.screenshot)
            ctx.close()
    finally:
        proc.terminate()
        proc.wait(timeout=20)
    bare_ms = 1e3 * statistics.median(bare)
    rows, values = [], {"bare_env_cpu_ms_per_step": bare_ms}
    for (speed, tabs), ms in res.items():
        med = {k: statistics.median(m[k] for m in ms) for k in ("steps_per_s", "frames_per_s", "draws_per_s",
                                                                 "cpu_ms_per_step", "cpu_share", "kb_per_s")}  # fmt: skip
        ack = [x for m in ms for x in m["ack_ms"]]
        eff = [x for m in ms for x in m["effect_ms"]]
        ack_py = [x for m in ms for x in m["ack_py_ms"]]
        label = (
            f"{'as fast as it runs' if speed == 'max' else '×' + speed}, {tabs} tab{'s' if tabs > 1 else ''}"
        )
        rows.append([label, med["steps_per_s"], med["frames_per_s"], med["draws_per_s"], pct(ack, 0.5),
                     pct(ack, 0.9), pct(eff, 0.5), pct(ack_py, 0.5), med["cpu_ms_per_step"], med["cpu_ms_per_step"] / bare_ms,
                     100 * med["cpu_share"]])  # fmt: skip
        key = f"{speed}_{tabs}"
        values |= {f"steps_per_s_{key}": med["steps_per_s"], f"draws_per_s_{key}": med["draws_per_s"],
                   f"frames_per_s_{key}": med["frames_per_s"], f"cpu_ms_per_step_{key}": med["cpu_ms_per_step"],
                   f"cpu_ratio_{key}": med["cpu_ms_per_step"] / bare_ms, f"ack_ms_{key}": pct(ack, 0.5),
                   f"effect_ms_{key}": pct(eff, 0.5), f"ack_py_ms_{key}": pct(ack_py, 0.5), f"cpu_percent_{key}": 100 * med["cpu_share"]}  # fmt: skip
        print(f"{label:<32} {med['steps_per_s']:>8,.0f} steps/s {med['frames_per_s']:5.1f} frames/s "
              f"{med['draws_per_s']:5.1f} redraws/s  ack {pct(ack, 0.5):5.1f} ms (p90 {pct(ack, 0.9):5.1f})  "
              f"to chart {pct(eff, 0.5):5.1f} ms  server ack {pct(ack_py, 0.5):5.1f} ms  {med['cpu_ms_per_step']:.3f} ms CPU/step = "
              f"{med['cpu_ms_per_step'] / bare_ms:.2f}× the bare env ({bare_ms:.3f} ms)")  # fmt: skip
    if a.results:
        sys.path.insert(0, str(ROOT))
        from drill_env.published import record, table

        load = os.getloadavg()[0]
        values["load_average"] = load
        fmt = {k: (",.0f" if k.startswith(("steps", "ack_ms", "effect")) else ".1f" if k.startswith(("draws", "frames", "ack_py"))
                   else ".0f" if k.startswith("cpu_percent") else ".2f" if k.startswith("cpu_ratio")
                   else ".1f" if k == "load_average" else ".3f") for k in values}  # fmt: skip
        record(
            a.results, name="console", method="mixed",
            command=f"python benchmarks/bench_console.py --rounds {a.rounds} --window {a.window:g} --results {a.results}",
            notes=f"headless Chromium tabs on drill-env console (default task, kf_paper); medians of {a.rounds} "
                  f"rounds of {a.window:g} s; CPU per step from the server's process_time; load average {load:.1f} "
                  "(1 min) at the end",
            values=values, formats=fmt,
            tables={"console": table(
                ["speed, tabs", "env steps/s", "frames/s sent", "redraws/s per tab", "ack [ms] median",
                 "ack [ms] p90", "to chart [ms] median", "ack, Python client [ms]", "server CPU [ms/step]", "vs bare env", "server CPU [% of a core]"],
                rows, [None, ",.0f", ".1f", ".1f", ".0f", ".0f", ".0f", ".1f", ".3f", ".2f", ".0f"])},
        )  # fmt: skip
        print(f"results written to {a.results}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
