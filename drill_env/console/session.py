"""One console session: the env (or a replayed log) being watched, who drives it, and the rows not yet sent.

Everything here is synchronous and runs on the server's event loop (:mod:`drill_env.console.server`), so no lock
is needed: commands and steps interleave, never overlap. A command that takes time (building an env for another
task or observer, loading and replaying a log) returns a :class:`Job` whose ``work`` the server runs in a thread
while the session holds still (``busy``), and whose ``done`` swaps the result in on the loop.

Sources: :class:`SimSource` steps a Gymnasium env (``env.step``; the setpoints from the sliders through
:func:`drill_env.envs.setpoints_to_action`, or from an agent's SB3 ``predict``); :class:`LogSource` plays the rows
of :func:`drill_env.replay.replay`'s result (the log's channels beside the observer's estimate) at the same speeds.
"""

from __future__ import annotations

import math
import tempfile
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.console.frames import FRAME_FIELDS, FRAME_KEYS, finite_or_none, json_columns
from drill_env.console.resolve import (
    DEFAULT_OBSERVER,
    DEFAULT_TASK,
    agent_names,
    observer_names,
    resolve_agent,
    resolve_observer,
    resolve_task,
    task_names,
)
from drill_env.console.sources import LogSource, SimSource

__all__ = ["ConsoleError", "Job", "LogSource", "Session", "SimSource", "log_path", "speed_value"]

SPEEDS: tuple[float, ...] = (1, 2, 5, 10, 30, 100, 300, math.inf)  # × real time (inf: as fast as it runs)
HISTORY_ROWS = 3600  # rows a newly opened tab receives (an hour of 1 s steps)
EVENTS_KEPT = 8
SLIDER_STEP = {"wob_kn": 1.0, "rpm": 1.0}


class ConsoleError(ValueError):
    """A bad command or input: one line for the page and the terminal."""


@dataclass
class Job:
    """Slow work of a command: ``work()`` runs in a thread, ``done(result)`` on the event loop."""

    label: str
    work: Callable[[], Any]
    done: Callable[[Any], None]


def speed_value(v: Any) -> float:
    """A speed from the page or the command line: one of :data:`SPEEDS` (``"max"`` for as fast as it runs)."""
    if isinstance(v, str) and v.strip().lower() in ("max", "inf"):
        return math.inf
    try:
        f = float(v)
    except (TypeError, ValueError):
        f = math.nan
    if f not in SPEEDS:
        allowed = ", ".join("max" if math.isinf(s) else f"{s:g}" for s in SPEEDS)
        raise ConsoleError(f"speed {v!r}: choose one of {allowed}")
    return f


def _replay_work(path: str, mapping: str | None, observer: str, out_dir: str) -> Any:
    from drill_env.replay import KF_ALIAS, replay

    # the paper's KF: replay's compiled fast path
    name = KF_ALIAS if observer == DEFAULT_OBSERVER else observer
    return replay(path, mapping or None, out_dir, name, figure=False)


def log_path(path: str) -> tuple[str, str | None]:
    """A log file path, or a shipped dataset name (``pdc_sample1``: its file and its mapping of the same name)."""
    p = Path(path).expanduser()
    if p.is_file():
        return str(p), None
    from drill_env import data

    if path in data.names():
        return str(data.path(path)), path
    raise ConsoleError(f"log {path!r}: no such file (nor a shipped dataset: {', '.join(data.names())})")


class Session:
    """The state of the console shared by every tab (see the module docstring)."""

    def __init__(
        self,
        task: str = DEFAULT_TASK,
        observer: str = DEFAULT_OBSERVER,
        seed: int = 0,
        agent: str | None = None,
        speed: float = 10.0,
        report: Callable[[str], None] | None = None,
    ) -> None:
        self.sim = SimSource(task, observer, seed)
        self.source: SimSource | LogSource = self.sim
        self.observer = observer
        self.wob_kn = float(self.sim.info["wob_setpoint_kn"])
        self.rpm = float(self.sim.info["rpm_setpoint"])
        self.agent: Any = None
        self.agent_spec: str | None = None
        self.agent_state: Any = None
        if agent is not None:
            self.agent, self.agent_spec = resolve_agent(agent, self.sim.env), agent
        self.speed = speed_value(speed)
        self.paused = False
        self.pause_at_end = False
        self.busy: str | None = None
        self.steps = 0  # env steps (and log rows) taken by this session
        self.ack = 0  # id of the last command applied
        self.ack_step = 0  # the step count when it was applied (later rows were stepped with it)
        self.error: str | None = None
        self.events: deque[str] = deque(maxlen=EVENTS_KEPT)
        self.history: deque[Any] = deque(maxlen=HISTORY_ROWS)  # rows (floats, NaN where missing)
        self.pending: list[tuple[int, list[Any]]] = []  # (generation, rows) not yet sent
        self.clients = 0  # tabs connected (kept by the server)
        self.generation = 0  # bumped when the charts must start over (reset, another task, a log)
        self.report = report or (lambda line: None)
        self._rate_t: deque[tuple[float, int]] = deque(maxlen=64)
        self._tmp = tempfile.TemporaryDirectory(prefix="drill_env_console_")
        self._n_replays = 0
        self._manual_action: tuple[Any, np.ndarray] = (None, np.zeros(2, np.float32))

    # ------------------------------------------------------------------ stepping
    def can_step(self) -> bool:
        if self.paused or self.busy is not None:
            return False
        return not (isinstance(self.source, LogSource) and self.source.finished)

    def steps_per_wall_s(self) -> float:
        """Rows per wall-clock second at the chosen speed (inf: as fast as it runs)."""
        return self.speed / self.source.dt_s

    def advance(self) -> None:
        """One step of the current source (an env step or a log row)."""
        src = self.source
        row: Any
        if isinstance(src, LogSource):
            row = src.step()
            if src.finished:
                self._event(f"replay finished: {src.n} rows of {Path(src.path).name}")
        else:
            row = src.step(self._action(src))
            if src.ended is not None:
                self._event(f"episode {src.episode} ended after {src.step_in_episode} steps: {src.ended}")
        self.steps += 1
        self.history.append(row)
        if not self.pending or self.pending[-1][0] != self.generation:
            self.pending.append((self.generation, []))
        self.pending[-1][1].append(row)
        if isinstance(src, SimSource) and src.ended is not None:
            src.reset(None)  # the episode sequence continues the seed's stream
            self._restart_charts()
            self.paused = self.pause_at_end

    def _action(self, src: SimSource) -> np.ndarray:
        from drill_env.envs import rescale, setpoints_to_action

        if self.agent is None:
            key = (self.wob_kn, self.rpm, src)
            if self._manual_action[0] != key:  # (computed once per slider position, not per step)
                self._manual_action = (key, setpoints_to_action(self.wob_kn * 1e3, self.rpm, src.config))
            return self._manual_action[1]
        action, self.agent_state = self.agent.predict(
            src.obs, state=self.agent_state, episode_start=np.array([src.episode_start]), deterministic=True
        )
        a = np.asarray(action, dtype=np.float32).reshape(2)
        wob, rpm, _ = rescale(a[None, :], src.config)  # the sliders follow the agent
        self.wob_kn, self.rpm = float(wob[0]) / 1e3, float(rpm[0])
        return a

    def _restart_charts(self) -> None:
        self.generation += 1
        self.history.clear()

    def _event(self, text: str) -> None:
        self.events.append(f"{time.strftime('%H:%M:%S')} {text}")

    def fail(self, text: str) -> None:
        """Record an error (shown on every page) and report it on the terminal."""
        self.error = text
        self._event(f"error: {text}")
        self.report(text)

    # ------------------------------------------------------------------ commands
    def command(self, msg: dict[str, Any]) -> Job | None:
        """Apply one command from a page; raise :class:`ConsoleError` for a bad one. Slow ones return a Job."""
        cmd = msg.get("cmd")
        handler = getattr(self, f"_cmd_{cmd}", None) if isinstance(cmd, str) else None
        if handler is None:
            raise ConsoleError(f"unknown command {cmd!r}")
        if self.busy is not None and cmd not in ("set", "pause", "run", "speed", "ping", "dismiss"):
            raise ConsoleError(f"busy ({self.busy}): try again when it is done")
        job: Job | None = handler(msg)
        ident = msg.get("id")
        if isinstance(ident, int):
            self.ack, self.ack_step = ident, self.steps
        if job is None:
            self.error = None if cmd not in ("ping", "dismiss") else self.error
        return job

    def _cmd_ping(self, msg: dict[str, Any]) -> None:
        return None

    def _cmd_dismiss(self, msg: dict[str, Any]) -> None:
        self.error = None

    def _cmd_set(self, msg: dict[str, Any]) -> None:
        if not isinstance(self.source, SimSource):
            raise ConsoleError("setpoints drive the simulator: switch back from the log replay first")
        for key, lo_hi in (("wob_kn", self.sim.wob_range_kn), ("rpm", self.sim.rpm_range)):
            if key not in msg:
                continue
            try:
                v = float(msg[key])
            except (TypeError, ValueError):
                v = math.nan
            lo, hi = lo_hi
            if not lo <= v <= hi:
                raise ConsoleError(f"{key} {msg[key]!r}: must be a number in [{lo:g}, {hi:g}]")
            setattr(self, key, v)
        if self.agent is not None:  # moving a slider takes control back
            self._take_back()

    def _cmd_pause(self, msg: dict[str, Any]) -> None:
        self.paused = True

    def _cmd_run(self, msg: dict[str, Any]) -> None:
        if isinstance(self.source, LogSource) and self.source.finished:
            raise ConsoleError("the replay is finished: replay the log again or go back to the simulator")
        self.paused = False

    def _cmd_step(self, msg: dict[str, Any]) -> None:
        self.paused = True
        if isinstance(self.source, LogSource) and self.source.finished:
            raise ConsoleError("the replay is finished")
        self.advance()

    def _cmd_speed(self, msg: dict[str, Any]) -> None:
        self.speed = speed_value(msg.get("speed"))

    def _cmd_pause_at_end(self, msg: dict[str, Any]) -> None:
        self.pause_at_end = bool(msg.get("value"))

    def _cmd_reset(self, msg: dict[str, Any]) -> None:
        from drill_env.cliargs import SEED_MAX

        seed = msg.get("seed", self.sim.seed)
        if isinstance(seed, str) and seed.strip().lstrip("-").isdigit():
            seed = int(seed)
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= SEED_MAX:
            raise ConsoleError(f"seed {seed!r}: must be an integer in [0, {SEED_MAX}]")
        self._close_log()
        self.sim.reset(seed)
        self.agent_state = None
        self._restart_charts()
        self._event(f"reset: task {self.sim.task}, seed {seed}")

    def _cmd_agent(self, msg: dict[str, Any]) -> Job:
        spec = str(msg.get("spec") or "").strip()
        if not spec:
            raise ConsoleError("agent: give a baseline name or a model path")
        env = self.sim.env

        def done(agent: Any) -> None:
            self.agent, self.agent_spec, self.agent_state = agent, spec, None
            self.sim.episode_start = True  # the agent starts its own state now
            self._event(f"agent {agent.label} drives")

        return Job(f"loading agent {spec}", lambda: resolve_agent(spec, env), done)

    def _cmd_manual(self, msg: dict[str, Any]) -> None:
        self._take_back()

    def _take_back(self) -> None:
        if self.agent is not None:
            self._event(f"control taken back from {self.agent.label}")
        self.agent, self.agent_spec, self.agent_state = None, None, None

    def _cmd_task(self, msg: dict[str, Any]) -> Job:
        name = str(msg.get("name"))
        resolve_task(name)  # an unknown name fails here, before any work
        return self._rebuild(name, self.sim.observer, f"building task {name}")

    def _cmd_observer(self, msg: dict[str, Any]) -> Job:
        spec = resolve_observer(str(msg.get("spec")))
        if isinstance(self.source, LogSource):  # the same log through another observer
            return self._replay_job(self.source.path, self.source.mapping, spec)
        return self._rebuild(self.sim.task, spec, f"building observer {spec}")

    def _rebuild(self, task: str, observer: str, label: str) -> Job:
        seed, spec = self.sim.seed, self.agent_spec

        def work() -> tuple[SimSource, Any]:
            src = SimSource(task, observer, seed)
            return src, None if spec is None else resolve_agent(spec, src.env)  # (an oracle reads its env)

        def done(result: tuple[SimSource, Any]) -> None:
            src, agent = result
            self._close_log()
            old, self.sim, self.source, self.observer = self.sim, src, src, observer
            old.close()
            if self.agent_spec is not None and agent is not None:
                self.agent, self.agent_state = agent, None
            self.wob_kn = min(max(self.wob_kn, src.wob_range_kn[0]), src.wob_range_kn[1])
            self.rpm = min(max(self.rpm, src.rpm_range[0]), src.rpm_range[1])
            self._restart_charts()
            self._event(f"task {task}, observer {observer}, seed {seed}: new episode")

        return Job(label, work, done)

    def _cmd_replay(self, msg: dict[str, Any]) -> Job:
        return self.replay_job(str(msg.get("path") or "").strip(), str(msg.get("mapping") or "").strip())

    def replay_job(self, path: str, mapping: str | None) -> Job:
        """Replay a log file (or a shipped dataset by name) through the session's observer."""
        p, shipped_mapping = log_path(path)
        return self._replay_job(p, mapping or shipped_mapping, self.observer)

    def _replay_job(self, path: str, mapping: str | None, observer: str) -> Job:
        self._n_replays += 1
        out = str(Path(self._tmp.name) / f"replay_{self._n_replays}")

        def done(result: Any) -> None:
            src = LogSource(result, path, mapping, observer)
            self._close_log()
            self.source, self.observer = src, observer
            self.paused = False
            self._restart_charts()
            self._event(f"replay of {src.summary}")

        return Job(
            f"replaying {Path(path).name} through {observer}",
            lambda: _replay_work(path, mapping, observer, out),
            done,
        )

    def _cmd_sim(self, msg: dict[str, Any]) -> None:
        if isinstance(self.source, LogSource):
            self._close_log()
            self._restart_charts()
            self.sim.reset(self.sim.seed)
            self._event("back to the simulator: new episode")

    def _close_log(self) -> None:
        if isinstance(self.source, LogSource):
            self.source.close()
            self.source = self.sim
            self.observer = self.sim.observer

    # ------------------------------------------------------------------ what the page receives
    def take_frame(self) -> dict[str, Any] | None:
        """The rows stepped since the last call, one part per chart generation (None: no rows): each part's
        ``rows`` an (n, len(FRAME_KEYS)) float array, NaN where missing (:func:`~drill_env.console.frames.encode_frame`
        sends it)."""
        if not self.pending:
            return None
        parts = [
            {"gen": gen, "n": len(rows), "rows": np.array(rows, dtype=np.float64)}
            for gen, rows in self.pending
        ]
        self.pending = []
        self._rate_t.append((time.perf_counter(), self.steps))
        return {"type": "frame", "parts": parts, "state": self.state()}

    def rate_steps_per_s(self) -> float:
        """Measured steps per wall second over the last frames (0 while paused or busy)."""
        if len(self._rate_t) < 2 or not self.can_step():
            return 0.0
        (t0, n0), (t1, n1) = self._rate_t[0], self._rate_t[-1]
        if time.perf_counter() - t1 > 2.0:
            return 0.0
        return (n1 - n0) / (t1 - t0) if t1 > t0 else 0.0

    def state(self) -> dict[str, Any]:
        src, sim = self.source, self.sim
        st: dict[str, Any] = {
            "source": src.kind,
            "task": sim.task,
            "observer": self.observer,
            "seed": sim.seed,
            "episode": sim.episode,
            "step": self.steps,
            "step_in_episode": sim.step_in_episode,
            "paused": self.paused,
            "pause_at_end": self.pause_at_end,
            "speed": "max" if math.isinf(self.speed) else self.speed,
            "busy": self.busy,
            "mode": "agent" if self.agent is not None else "manual",
            "agent": getattr(self.agent, "label", None),
            "wob_kn": self.wob_kn,
            "rpm": self.rpm,
            "ack": self.ack,
            "ack_step": self.ack_step,
            "error": self.error,
            "events": list(self.events),
            "gen": self.generation,
            "clients": self.clients,
            "steps_per_s": self.rate_steps_per_s(),
            "time_s": finite_or_none(sim.info["time_s"]),
            "layer": sim.layer(),
            "wob_range_kn": list(sim.wob_range_kn),
            "rpm_range": list(sim.rpm_range),
        }
        if isinstance(src, LogSource):
            st["log"] = {"path": src.path, "i": src.i, "n": src.n, "summary": src.summary}
            st["time_s"] = finite_or_none(src.rows[max(src.i - 1, 0), 0])
        return st

    def hello(self) -> dict[str, Any]:
        """What a newly opened tab receives: the choices, the ranges, the recent rows and the state."""
        from drill_env import data

        rows = np.array(self.history, dtype=np.float64).reshape(-1, len(FRAME_KEYS))
        cols = json_columns(rows)
        return {
            "type": "hello",
            "fields": [list(f) for f in FRAME_FIELDS],
            "tasks": list(task_names()),
            "observers": list(observer_names()),
            "agents": list(agent_names()),
            "speeds": ["max" if math.isinf(s) else s for s in SPEEDS],
            "datasets": [{"name": n, "path": str(data.path(n)), "mapping": n} for n in data.names()],
            "dt_s": self.source.dt_s,
            "gen": self.generation,
            "cols": cols,
            "state": self.state(),
        }

    def close(self) -> None:
        self.sim.close()
        self._tmp.cleanup()
