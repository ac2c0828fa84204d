"""The console in a real browser: `drill-env console --port 0 --no-browser` rendered by headless Chromium.

Debian's Chromium (``apt-get install -y chromium``) driven by Playwright (the ``dev`` extra); the test skips, naming
the install command, when either is absent (Playwright's own browser download is not used).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
]
pytest.importorskip(
    "starlette", reason='the console needs the `console` extra: uv pip install -e ".[console]"'
)
pytest.importorskip("uvicorn", reason='the console needs the `console` extra: uv pip install -e ".[console]"')
sync_api = pytest.importorskip(
    "playwright.sync_api", reason='the browser test needs Playwright: uv pip install -e ".[dev]"'
)
if not CHROMIUM.is_file():
    pytest.skip(
        "the browser test needs Debian's Chromium at /usr/bin/chromium: apt-get install -y chromium",
        allow_module_level=True,
    )


@pytest.fixture(scope="module")
def console_url():
    """`drill-env console --port 0 --no-browser` in a child process; its URL from the line it prints."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    cmd = [sys.executable, "-m", "drill_env.cli", "console", "--port", "0", "--no-browser", "--speed", "30"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        line = proc.stdout.readline()  # the first run compiles the numba kernels: this can take minutes
        m = re.search(r"serving (http://127\.0\.0\.1:\d+/)", line)
        if m is None:
            proc.kill()
            pytest.fail(f"drill-env console did not start: {line!r} {proc.stderr.read()!r}")
        yield m.group(1)
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    assert proc.returncode in (0, -15), proc.stderr.read()


def wait_for(fn, timeout: float, what: str):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        v = fn()
        if v:
            return v
        time.sleep(0.1)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def charts_drawn(png: Path, boxes: list[dict]) -> list[float]:
    """Per chart, the fraction of strongly coloured pixels (the series; grid, axes and text are grey)."""
    import matplotlib.image as mpimg

    img = mpimg.imread(png)[..., :3]
    assert img.std() > 0.05  # not a blank page
    out = []
    for b in boxes:
        x0, y0 = int(b["x"]), int(b["y"])
        patch = img[y0 : y0 + int(b["height"]), x0 : x0 + int(b["width"])]
        sat = patch.max(axis=-1) - patch.min(axis=-1)
        out.append(float(np.mean(sat > 0.35)))
    return out


def test_console_in_headless_chromium(console_url, tmp_path):
    with sync_api.sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            tempfile.mkdtemp(prefix="chromium_", dir=tmp_path),  # a fresh user-data-dir
            executable_path=str(CHROMIUM),
            headless=True,
            args=CHROMIUM_FLAGS,
            viewport={"width": 1500, "height": 950},
        )
        errors: list[str] = []
        page = ctx.new_page()
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(console_url)

        def step() -> int:
            return int(page.inner_text("#step-count"))

        # step-count grows: the env runs in the server's background task
        n0 = wait_for(step, 120, "the first steps")  # (minutes only with a cold numba cache)
        wait_for(lambda: step() > n0 + 20, 30, "step-count to grow")

        # move the WOB slider with the mouse: the env's own setpoint (info wob_setpoint_kn) follows it
        box = page.locator("#wob").bounding_box()
        page.mouse.move(box["x"] + 4, box["y"] + box["height"] / 2)
        page.mouse.down()
        page.mouse.move(box["x"] + 0.62 * box["width"], box["y"] + box["height"] / 2, steps=8)
        page.mouse.up()
        target = float(page.input_value("#wob"))
        assert 80.0 < target < 110.0

        def env_setpoint() -> float:
            return float(page.inner_text("#val-wob_setpoint_kn"))

        wait_for(lambda: abs(env_setpoint() - target) < 0.1, 30, f"wob_setpoint_kn to reach {target} kN")
        series = page.evaluate("window.consoleData.wob_setpoint_kn.slice(-400)")
        assert min(v for v in series if v is not None) < target - 20  # it was lower before the slider moved

        # switch the observer: a new env with that estimator, still stepping
        page.select_option("#observer", "alpha_beta")
        wait_for(lambda: "alpha_beta" in page.inner_text("#events"), 30, "the observer switch")
        n1 = step()
        wait_for(lambda: step() > n1 + 10 and page.evaluate("window.consoleData.time_s.length") > 10, 30,
                 "steps with the new observer")  # fmt: skip
        wait_for(lambda: page.evaluate("window.consoleStats.draws") > 5, 10, "chart redraws")
        sim_png = tmp_path / "console_sim.png"
        page.screenshot(path=str(sim_png))
        boxes = [
            page.locator(f"#chart-{c} canvas").bounding_box()
            for c in ("wob", "rpm", "rop", "depth", "hookload")
        ]
        drawn = charts_drawn(sim_png, boxes)
        assert all(f > 0.002 for f in drawn), drawn

        # replay the shipped log (drill-env data pdc_sample1, mapping pdc_sample1) through the observer
        page.select_option("#speed", "max")
        page.select_option("#dataset", "pdc_sample1")
        assert page.input_value("#log-mapping") == "pdc_sample1"
        assert page.input_value("#log-path").endswith("SampleData1.csv")
        page.click("#replay-btn")
        wait_for(
            lambda: page.inner_text("#source") == "replay", 240, "the replay to start"
        )  # cold cache: compiles
        wait_for(
            lambda: page.evaluate("window.consoleData.time_s.length") > 300, 30, "log rows on the charts"
        )
        wait_for(
            lambda: page.evaluate("window.consoleData.rop_est_m_per_h.filter(v => v !== null).length") > 50,
            30, "the observer's estimate on the log",
        )  # fmt: skip
        time.sleep(0.3)
        log_png = tmp_path / "console_log.png"
        page.screenshot(path=str(log_png))
        boxes = [
            page.locator(f"#chart-{c} canvas").bounding_box() for c in ("rop", "depth", "hookload", "torque")
        ]
        drawn = charts_drawn(log_png, boxes)
        assert all(f > 0.002 for f in drawn), drawn
        assert page.locator("#message").is_hidden()  # no error on the page
        assert errors == []  # no script error in the page
        ctx.close()
