"""The console's server: a Starlette app with one WebSocket per tab and one background task that steps the session.

* ``GET /`` the page, ``/static/…`` its scripts (shipped in the package: no CDN), ``GET /api/state`` the session
  state, ``GET /api/stats`` the server's counters (steps, frames, bytes, its process CPU time) for benchmarks.
* ``/ws``: on connect the tab gets a ``hello`` (JSON: choices, ranges, the recent rows), then binary ``frame``
  messages (the rows stepped since the last frame with the state: :func:`~drill_env.console.frames.encode_frame`)
  and JSON ``state`` messages after each command (errors are in the state). The tab sends commands as JSON
  (``{"cmd": "set", "wob_kn": 90, "id": 7}``, see :class:`~drill_env.console.session.Session`).
* :class:`Runner` is the single background task: it steps the session at its speed (× real time: ``speed /
  env.dt`` steps per second, or as fast as it runs in slices of :data:`SLICE_S` so commands are never held up
  longer than that) and sends at most :data:`FRAME_HZ` frames a second to every tab, so every tab sees the same
  session. A tab that cannot keep up is resynchronised with a fresh ``hello`` instead of holding the others up.

Starlette and uvicorn are imported here only (the ``console`` extra).
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import math
import time
from pathlib import Path
from typing import Any

from drill_env.console.frames import encode_frame
from drill_env.console.session import ConsoleError, Job, Session

STATIC_DIR = Path(__file__).resolve().parent / "static"
FRAME_HZ = 20.0  # frames per second to the page, at most
SLICE_S = 0.01  # [s] longest run of env steps between two looks at the sockets (as fast as it runs)
YIELDS = 4  # loop turns between two slices: a command's hops (socket, handler, sender) all run in one gap
QUEUE_MAX = 64  # messages a slow tab may have waiting before it is resynchronised


def _dumps(msg: dict[str, Any]) -> str:
    return json.dumps(msg, separators=(",", ":"), allow_nan=False)


class Client:
    """One connected tab: a queue (text: JSON messages; bytes: binary frames) drained by its own sender task."""

    def __init__(self, ws: Any) -> None:
        self.ws = ws
        self.queue: asyncio.Queue[str | bytes] = asyncio.Queue()
        self.resync = False


class Runner:
    """Steps the session and fans its frames out to every tab (one per server)."""

    def __init__(self, session: Session, frame_hz: float = FRAME_HZ) -> None:
        self.session = session
        self.frame_dt = 1.0 / frame_hz
        self.clients: set[Client] = set()
        self.frames_sent = 0
        self.bytes_sent = 0
        self.messages_sent = 0
        self.wake = asyncio.Event()
        self._jobs: set[asyncio.Task[None]] = set()

    # ------------------------------------------------------------------ fan-out
    def broadcast(self, msg: dict[str, Any] | bytes) -> None:
        text = msg if isinstance(msg, bytes) else _dumps(msg)
        for c in list(self.clients):
            if c.queue.qsize() >= QUEUE_MAX:  # a tab that cannot keep up: start it over
                while not c.queue.empty():
                    c.queue.get_nowait()
                c.resync = True
            if c.resync:
                c.queue.put_nowait(_dumps(self.session.hello()))
                c.resync = False
            else:
                c.queue.put_nowait(text)
            self.messages_sent += 1
            self.bytes_sent += len(text)

    def send_state(self) -> None:
        self.broadcast({"type": "state", "state": self.session.state()})

    def flush(self) -> None:
        frame = self.session.take_frame()
        if frame is not None:
            self.frames_sent += 1
            parts = frame.pop("parts")
            frame["parts"] = [{"gen": p["gen"], "n": p["n"]} for p in parts]
            self.broadcast(encode_frame(frame, [p["rows"] for p in parts]))  # encoded once for every tab

    # ------------------------------------------------------------------ commands
    def handle(self, msg: Any) -> None:
        """A command from a tab: applied at once on the loop; slow work runs in a thread."""
        s = self.session
        try:
            if not isinstance(msg, dict):
                raise ConsoleError("a command is a JSON object with a 'cmd' key")
            job = s.command(msg)
        except Exception as exc:  # a bad command, a failing step: one line on the pages and the terminal
            s.fail(_one_line(exc))
            self.flush()
            self.send_state()
            return
        if job is not None:
            t = asyncio.get_running_loop().create_task(self.run_job(job))
            self._jobs.add(t)
            t.add_done_callback(self._jobs.discard)
        self.flush()
        self.send_state()
        self.wake.set()

    async def run_job(self, job: Job) -> None:
        s = self.session
        s.busy = job.label
        self.send_state()
        try:
            result = await asyncio.to_thread(job.work)
            s.busy = None
            job.done(result)
            s.error = None
        except Exception as exc:  # any failure of the work is a message on the page, never a dead session
            s.busy = None
            s.fail(_one_line(exc))
        finally:
            s.busy = None
        self.flush()
        self.send_state()
        self.wake.set()

    # ------------------------------------------------------------------ the stepping task
    async def run(self) -> None:
        s = self.session
        credit = 0.0
        last = time.perf_counter()
        next_frame = last
        while True:
            now = time.perf_counter()
            rate = s.steps_per_wall_s()
            if s.can_step():
                try:
                    if math.isinf(rate):
                        end = min(now + SLICE_S, max(next_frame, now + 1e-3))
                        while s.can_step() and time.perf_counter() < end:
                            s.advance()
                    else:
                        credit = min(credit + (now - last) * rate, 1.0 + rate * 0.25)
                        while credit >= 1.0 and s.can_step():
                            s.advance()
                            credit -= 1.0
                except Exception as exc:  # an env or agent that fails: pause, say why, keep serving
                    s.paused = True
                    s.fail(f"stepping failed, paused: {_one_line(exc)}")
                    self.send_state()
            else:
                credit = 0.0
            last = now
            now = time.perf_counter()
            if now >= next_frame:
                self.flush()
                next_frame = now + self.frame_dt
            if s.can_step() and math.isinf(rate):
                for _ in range(YIELDS):
                    await asyncio.sleep(0)
                continue
            wait = next_frame - now
            if s.can_step():
                wait = min(wait, max((1.0 - credit) / rate, 0.0))
            self.wake.clear()
            with contextlib.suppress(asyncio.TimeoutError):
                await asyncio.wait_for(self.wake.wait(), timeout=max(wait, 1e-3) if s.can_step() else 0.25)

    def stats(self) -> dict[str, Any]:
        return {
            "process_time_s": time.process_time(),
            "wall_s": time.perf_counter(),
            "steps": self.session.steps,
            "frames": self.frames_sent,
            "messages": self.messages_sent,
            "bytes": self.bytes_sent,
            "clients": len(self.clients),
            "speed": self.session.state()["speed"],
        }


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if isinstance(exc, ValueError | FileNotFoundError) else f"{type(exc).__name__}: {text}"


async def _serve_client(ws: Any, r: Runner, session: Session, disconnect: type[BaseException]) -> None:
    """One tab's WebSocket: its hello, then its commands in and the frames out until it goes (``disconnect``:
    starlette's ``WebSocketDisconnect``)."""
    await ws.accept()
    client = Client(ws)
    client.queue.put_nowait(_dumps(session.hello()))
    r.clients.add(client)
    session.clients = len(r.clients)

    async def sender() -> None:
        while True:
            msg = await client.queue.get()
            if isinstance(msg, bytes):
                await ws.send_bytes(msg)
            else:
                await ws.send_text(msg)

    send_task = asyncio.get_running_loop().create_task(sender())
    r.send_state()  # every tab sees the number of tabs
    try:
        while True:
            text = await ws.receive_text()
            try:
                msg = json.loads(text)
            except json.JSONDecodeError:
                msg = None
            r.handle(msg)
    except (disconnect, RuntimeError):
        pass
    finally:
        r.clients.discard(client)
        session.clients = len(r.clients)
        r.send_state()
        send_task.cancel()
        with contextlib.suppress(asyncio.CancelledError, Exception):
            await send_task


def make_app(session: Session, startup_jobs: tuple[Job, ...] = (), frame_hz: float = FRAME_HZ) -> Any:
    """The ASGI app serving ``session`` (the runner starts with the app and stops with it)."""
    from starlette.applications import Starlette
    from starlette.responses import FileResponse, JSONResponse
    from starlette.routing import Mount, Route, WebSocketRoute
    from starlette.staticfiles import StaticFiles
    from starlette.websockets import WebSocket, WebSocketDisconnect

    runner: dict[str, Runner] = {}

    @contextlib.asynccontextmanager
    async def lifespan(app: Any) -> Any:
        r = Runner(session, frame_hz)
        runner["r"] = r
        app.state.runner = r
        task = asyncio.get_running_loop().create_task(r.run())
        for job in startup_jobs:
            t = asyncio.get_running_loop().create_task(r.run_job(job))
            r._jobs.add(t)
            t.add_done_callback(r._jobs.discard)
        try:
            yield
        finally:
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task

    async def index(request: Any) -> Any:
        return FileResponse(STATIC_DIR / "index.html", headers={"Cache-Control": "no-store"})

    async def state(request: Any) -> Any:
        return JSONResponse(session.state())

    async def stats(request: Any) -> Any:
        return JSONResponse(runner["r"].stats())

    async def ws_endpoint(ws: WebSocket) -> None:
        await _serve_client(ws, runner["r"], session, WebSocketDisconnect)

    return Starlette(
        routes=[
            Route("/", index),
            Route("/api/state", state),
            Route("/api/stats", stats),
            WebSocketRoute("/ws", ws_endpoint),
            Mount("/static", StaticFiles(directory=STATIC_DIR), name="static"),
        ],
        lifespan=lifespan,
    )


def uvicorn_config(app: Any) -> Any:
    """uvicorn's settings for the console: quiet, no per-message compression (on one machine it costs CPU and
    saves nothing)."""
    import uvicorn

    return uvicorn.Config(
        app, log_level="warning", lifespan="on", access_log=False, ws_per_message_deflate=False
    )


class BackgroundServer:
    """The console served from a thread of this process (tests, benchmarks, notebooks): ``with
    BackgroundServer(session) as srv: srv.url``. Listens on 127.0.0.1 at ``port`` (0: any free one)."""

    def __init__(self, session: Session, port: int = 0, startup_jobs: tuple[Job, ...] = ()) -> None:
        from drill_env.console.cli import bind

        self.session = session
        self.sock = bind("127.0.0.1", port)
        self.port = int(self.sock.getsockname()[1])
        self.url = f"http://127.0.0.1:{self.port}/"
        self._jobs = startup_jobs
        self._server: Any = None
        self._thread: Any = None

    def __enter__(self) -> BackgroundServer:
        import threading

        import uvicorn

        self._server = uvicorn.Server(uvicorn_config(make_app(self.session, self._jobs)))
        self._thread = threading.Thread(target=self._server.run, kwargs={"sockets": [self.sock]}, daemon=True)
        self._thread.start()
        deadline = time.monotonic() + 30.0
        while not self._server.started:
            if not self._thread.is_alive() or time.monotonic() > deadline:
                raise RuntimeError("the console server did not start")
            time.sleep(0.02)
        return self

    def __exit__(self, *exc: object) -> None:
        self._server.should_exit = True
        self._thread.join(timeout=10.0)
        self.sock.close()
