"""``drill-env console [--port P] [--host 127.0.0.1] [--no-browser] [--task NAME] [--observer SPEC] [--agent SPEC]
[--log PATH --mapping M]``: serve the driller's console and open it in the browser."""

from __future__ import annotations

import argparse
import errno
import ipaddress
import socket
import sys
import threading
from typing import Any

from drill_env.cliargs import seed

PROG = "drill-env console"
DEFAULT_PORT = 8765


def port(text: str) -> int:
    """A TCP port: an integer in [0, 65535] (0: any free port)."""
    try:
        v = int(text, 10)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a port must be an integer in [0, 65535], got {text!r}") from None
    if not 0 <= v <= 65535:
        raise argparse.ArgumentTypeError(f"a port must be an integer in [0, 65535], got {v}")
    return v


def speed(text: str) -> float:
    from drill_env.console.session import speed_value

    try:
        return speed_value(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def bind(host: str, port_: int) -> socket.socket:
    """A listening socket on ``host:port_``, or ValueError in one line (port in use, unknown host, …)."""
    try:
        infos = socket.getaddrinfo(host.strip("[]"), port_, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except socket.gaierror as exc:
        raise ValueError(f"--host {host}: cannot resolve it ({exc.strerror})") from None
    family, _, _, _, addr = infos[0]
    sock = socket.socket(family, socket.SOCK_STREAM)
    try:
        # a restart right after a stop may bind again; a second server on the port may not
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(addr)
        sock.listen(64)
    except OSError as exc:
        sock.close()
        if exc.errno == errno.EADDRINUSE:
            raise ValueError(
                f"--port {port_}: port {port_} on {host} is in use (another console or server?); choose another "
                "--port, or --port 0 for any free one"
            ) from None
        raise ValueError(
            f"--host {host} --port {port_}: cannot listen there ({exc.strerror or exc})"
        ) from None
    sock.setblocking(False)
    return sock


def _run(args: argparse.Namespace) -> int:
    if args.mapping is not None and args.log is None:
        raise ValueError("--mapping goes with --log PATH (the log it reads)")
    remote = not is_loopback(args.host)
    if remote and not args.allow_remote:
        raise ValueError(
            f"--host {args.host} is not a loopback address: anyone who reaches it could drive the console and "
            "make the server read files by path; add --allow-remote to serve it there anyway"
        )
    import starlette  # noqa: F401  (the `console` extra: fail here in one line, before any work)
    import uvicorn

    from drill_env.console.resolve import resolve_agent, resolve_observer, resolve_task
    from drill_env.console.server import make_app, uvicorn_config
    from drill_env.console.session import Session, log_path

    resolve_task(args.task)
    resolve_observer(args.observer)
    if args.log is not None:
        log_path(args.log)
    sock = bind(args.host, args.port)
    if remote:
        print(
            f"{PROG}: warning: serving on {args.host}, not only this machine: the console has no login, so "
            "anyone who reaches this address can drive it and read files by path",
            file=sys.stderr,
        )

    def report(line: str) -> None:
        print(f"{PROG}: error: {line}", file=sys.stderr, flush=True)

    try:
        session = Session(args.task, args.observer, args.seed, None, args.speed, report=report)
        if args.agent is not None:  # one line for a bad agent, here in the terminal (the page offers others)
            session.agent, session.agent_spec = resolve_agent(args.agent, session.sim.env), args.agent
    except Exception:
        sock.close()
        raise
    jobs = (session.replay_job(args.log, args.mapping),) if args.log is not None else ()
    app = make_app(session, jobs)
    host, port_ = sock.getsockname()[:2]
    shown = f"[{host}]" if ":" in str(host) else str(host)
    url = f"http://{shown}:{port_}/"
    print(
        f"{PROG}: serving {url} (task {args.task}, observer {args.observer}"
        + (f", agent {args.agent}" if args.agent else "")
        + (f", log {args.log}" if args.log else "")
        + "); Ctrl-C stops it",
        flush=True,
    )
    if not args.no_browser:
        threading.Timer(0.5, _open_browser, (url,)).start()
    try:
        uvicorn.Server(uvicorn_config(app)).run(sockets=[sock])
    finally:
        session.close()
        sock.close()
    return 0


def _open_browser(url: str) -> None:
    import webbrowser

    if not webbrowser.open(url):
        print(f"{PROG}: open {url} in a browser (none found to start)", file=sys.stderr)


def add_cli(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``drill-env console`` (the driller's console in the browser)."""
    from drill_env.console.resolve import DEFAULT_OBSERVER, DEFAULT_TASK

    p = subparsers.add_parser(
        "console",
        help="the driller's console in the browser: live strip charts, drive the well, hand over to an agent, "
        "replay a real log",
        description="Serve the driller's console on this machine and open it in the browser: strip charts of WOB, "
        "RPM, torque, hook load, ROP (true, the observer's estimate with its band, raw), depth and stick-slip; "
        "sliders (or arrow keys) for the WOB and RPM setpoints; pause, step, speed, reset with a seed; the task "
        "and the observer; an agent in control; a real log replayed through the observer. Every open tab sees "
        "the same session. Needs the `console` extra.",
    )
    p.add_argument(
        "--port", type=port, default=DEFAULT_PORT, help=f"TCP port (default {DEFAULT_PORT}; 0: any free)"
    )
    p.add_argument(
        "--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: this machine only)"
    )
    p.add_argument(
        "--allow-remote", action="store_true",
        help="allow a --host that is not a loopback address (the console has no login: a warning is printed)",
    )  # fmt: skip
    p.add_argument("--no-browser", action="store_true", help="do not open a browser")
    p.add_argument(
        "--task", default=DEFAULT_TASK,
        help="a scenario (default, random, connections, hard_rock, ..., deviated) or an env id such as "
        f"drill_env/RopControlDeviated-v0 (default {DEFAULT_TASK})",
    )  # fmt: skip
    p.add_argument(
        "--observer", default=DEFAULT_OBSERVER,
        help=f"the estimator in the loop: an observer of the registry (default {DEFAULT_OBSERVER}; ukf, kf_tuned, ...)",
    )  # fmt: skip
    p.add_argument(
        "--agent", default=None,
        help="start with an agent in control: a baseline name (rop_seeker, extremum_seeking, ...), an SB3 model "
        "zip / run folder or an RLlib checkpoint (pickles: load only files you trust)",
    )  # fmt: skip
    p.add_argument(
        "--log", default=None, metavar="PATH",
        help="replay this log (CSV + --mapping, WITSML, LAS; or a shipped dataset name such as pdc_sample1)",
    )  # fmt: skip
    p.add_argument(
        "--mapping", default=None, metavar="M", help="the log's mapping TOML or shipped mapping name"
    )
    p.add_argument("--seed", type=seed, default=0, help="seed of the first reset (default 0)")
    p.add_argument(
        "--speed", type=speed, default=10.0,
        help="× real time: 1, 2, 5, 10, 30, 100, 300 or max (default 10; the page changes it)",
    )  # fmt: skip
    p.set_defaults(func=_run)
    return p
