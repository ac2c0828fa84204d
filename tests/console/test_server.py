"""The console's server on a real socket: the page and its scripts, two tabs on one session, commands, bad input."""

from __future__ import annotations

import json
import math
import socket
import time
import urllib.request

import numpy as np
import pytest

pytest.importorskip(
    "starlette", reason='the console needs the `console` extra: uv pip install -e ".[console]"'
)
pytest.importorskip("uvicorn", reason='the console needs the `console` extra: uv pip install -e ".[console]"')
ws_client = pytest.importorskip("websockets.sync.client", reason="the test's WebSocket client (websockets)")

from drill_env.cli import main  # noqa: E402
from drill_env.console.frames import FRAME_KEYS, decode_frame  # noqa: E402
from drill_env.console.server import BackgroundServer  # noqa: E402
from drill_env.console.session import Session  # noqa: E402


def get(url: str) -> tuple[int, bytes]:
    with urllib.request.urlopen(url, timeout=10) as r:
        return r.status, r.read()


def receive(ws, kind: str, timeout: float = 10.0, where=lambda m: True) -> dict:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        data = ws.recv(timeout=max(end - time.monotonic(), 0.01))
        msg = decode_frame(data) if isinstance(data, bytes) else json.loads(data)
        if msg["type"] == kind and where(msg):
            return msg
    raise AssertionError(f"no {kind} message within {timeout} s")


@pytest.fixture(scope="module")
def server():
    session = Session(speed=100.0)
    with BackgroundServer(session) as srv:
        yield srv
    session.close()


def test_page_and_scripts_are_served_from_the_package(server):
    status, html = get(server.url)
    assert status == 200 and b'id="step-count"' in html
    assert b"//cdn" not in html and b"https://" not in html  # works offline: nothing from elsewhere
    status, js = get(server.url + "static/uPlot.iife.min.js")
    assert status == 200 and js.startswith(b"/*! https://github.com/leeoniya/uPlot (v1.6.32) */")
    assert get(server.url + "static/uPlot.LICENSE")[1].startswith(b"The MIT License")
    assert get(server.url + "static/console.js")[0] == 200


def test_two_tabs_see_one_session(server):
    ws_url = server.url.replace("http", "ws") + "ws"
    with ws_client.connect(ws_url) as a, ws_client.connect(ws_url) as b:
        ha, hb = receive(a, "hello"), receive(b, "hello")
        assert "default" in ha["tasks"] and ha["speeds"][-1] == "max" and hb["dt_s"] == 1.0
        f1 = receive(a, "frame")
        f2 = receive(a, "frame", where=lambda m: m["state"]["step"] > f1["state"]["step"])
        assert f2["state"]["step"] > f1["state"]["step"]  # the env steps in the background
        rows = f2["parts"][-1]["rows"]  # binary frames: float64 rows of the frame's columns
        assert rows.shape[1] == len(FRAME_KEYS) and np.all(np.diff(rows[:, 0]) == 1.0)  # one row per 1 s step
        a.send(json.dumps({"cmd": "set", "wob_kn": 77.0, "id": 41}))
        # the other tab sees the command applied, and then the env's setpoint reach it (slew 10 kN/s)
        st = receive(b, "state", where=lambda m: m["state"]["ack"] == 41)["state"]
        assert st["wob_kn"] == 77.0 and st["clients"] == 2

        def reached(m):
            return any(
                v is not None and abs(v - 77.0) < 1e-3
                for p in m["parts"]
                for v in p["cols"]["wob_setpoint_kn"]
            )

        receive(b, "frame", where=reached)
        a.send(json.dumps({"cmd": "task", "name": "nope", "id": 42}))
        st = receive(b, "state", where=lambda m: m["state"]["error"] is not None)["state"]
        assert st["error"].startswith("task 'nope': unknown")
        a.send("not json")
        st = receive(a, "state", where=lambda m: "JSON object" in (m["state"]["error"] or ""))["state"]
        assert st["step"] > 0  # the session goes on after bad input
    _, body = get(server.url + "api/stats")
    stats = json.loads(body)
    assert stats["steps"] > 0 and stats["frames"] > 0 and stats["process_time_s"] > 0


def test_port_in_use_bad_port_and_unknown_task_are_one_line(server, capsys):
    assert main(["console", "--no-browser", "--port", str(server.port)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        f"drill-env console: error: --port {server.port}: port {server.port} on 127.0.0.1 is in use (another "
        "console or server?); choose another --port, or --port 0 for any free one"
    )
    assert main(["console", "--no-browser", "--task", "nope"]) == 2
    err = capsys.readouterr().err.strip()
    assert (
        err.startswith("drill-env console: error: task 'nope': unknown; choose a scenario")
        and "\n" not in err
    )
    assert main(["console", "--no-browser", "--observer", "rts"]) == 2
    assert "observer 'rts': unknown" in capsys.readouterr().err
    assert main(["console", "--no-browser", "--log", "/no/such.csv"]) == 2
    assert "log '/no/such.csv': no such file" in capsys.readouterr().err
    assert main(["console", "--no-browser", "--mapping", "pdc_sample1"]) == 2
    assert "--mapping goes with --log" in capsys.readouterr().err
    assert main(["console", "--no-browser", "--host", "0.0.0.0"]) == 2
    assert "add --allow-remote" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["console", "--port", "70000"])
    assert exc.value.code == 2
    assert "argument --port: a port must be an integer in [0, 65535], got 70000" in capsys.readouterr().err


def test_a_log_that_fails_to_load_is_shown_on_the_page(tmp_path):
    bad = tmp_path / "broken.csv"
    bad.write_text("nothing,useful\n1,2\n")
    session = Session(speed=math.inf)
    try:
        with BackgroundServer(session, startup_jobs=(session.replay_job(str(bad), "pdc_sample1"),)) as srv:
            with ws_client.connect(srv.url.replace("http", "ws") + "ws") as ws:
                st = receive(ws, "state", timeout=30, where=lambda m: m["state"]["error"] is not None)[
                    "state"
                ]
                assert "\n" not in st["error"] and st["source"] == "sim" and st["busy"] is None
                f = receive(ws, "frame")  # the simulator goes on
                assert f["state"]["step"] > 0
    finally:
        session.close()


def test_the_loopback_check():
    from drill_env.console.cli import is_loopback

    assert is_loopback("127.0.0.1") and is_loopback("localhost") and is_loopback("::1")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.0.2.1") and not is_loopback("example.org")
    with socket.socket() as s:  # a port a test holds is refused in one line
        s.bind(("127.0.0.1", 0))
        s.listen(1)
        from drill_env.console.cli import bind

        with pytest.raises(ValueError, match=r"is in use \(another console or server\?\)"):
            bind("127.0.0.1", s.getsockname()[1])
