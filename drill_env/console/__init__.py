"""The driller's console in the browser: watch and drive a well live, the estimator against the truth, a real log.

``drill-env console [--port P] [--host 127.0.0.1] [--no-browser] [--task NAME] [--observer SPEC] [--agent SPEC]
[--log PATH --mapping M]`` serves a page on this machine (docs/console.md):

* :mod:`~drill_env.console.resolve` — what ``--task``, ``--observer`` and ``--agent`` name (one function each);
* :mod:`~drill_env.console.frames` — the columns streamed to the page, from the env's ``info`` and observation
  or from a replayed log;
* :mod:`~drill_env.console.session` — the session every tab shares: the env (``env.step`` on the public API) or
  the log's rows (:func:`drill_env.replay.replay`), who drives, the commands;
* :mod:`~drill_env.console.server` — the Starlette app, its WebSocket and the background task that steps;
* :mod:`~drill_env.console.cli` — the command; ``static/`` — the page and uPlot (MIT, shipped: no CDN).

The console sits on top of :mod:`drill_env.envs`; physics, sensing and estimation never import it. Starlette,
uvicorn and websockets are the ``console`` extra (``uv pip install -e ".[console]"``), imported only when served.
"""

from drill_env.console.cli import add_cli

__all__ = ["add_cli"]
