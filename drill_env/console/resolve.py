"""What the console's ``--task``, ``--observer`` and ``--agent`` name: one small function each, on public APIs only.

* :func:`resolve_task` — a scenario of :data:`drill_env.envs.SCENARIOS` (``DrillingEnv(scenario=name)``) or a
  registered env id of :data:`drill_env.ENV_IDS` (``gym.make(env_id)``). A versioned task suite
  (``drill_env.suite.tasks("v1")``) adds its task names here.
* :func:`resolve_observer` — a causal name of :data:`drill_env.estimation.observers.OBSERVERS` (the env's
  ``estimator=``), ``module:Class`` or an installed entry point of ``drill_env.observers``.
* :func:`resolve_agent` — a baseline or reference by name (:func:`agents.make_baseline`), an RLlib checkpoint or
  run folder (:meth:`agents.RLlibAgent.load`) or an SB3 model zip / run folder (:meth:`agents.SB3Agent.load`); all
  with SB3's ``predict``.

Each raises ``ValueError`` with one line naming the value and what is allowed.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

DEVIATED_ENV_ID = "drill_env/RopControlDeviated-v0"
DEFAULT_TASK = "default"
DEFAULT_OBSERVER = "kf_paper"


@dataclass(frozen=True)
class Task:
    """A task the console can drive: its name and how to build its env with a given estimator."""

    name: str
    make: Callable[[str], Any]  # estimator name -> a Gymnasium env (not reset)


def task_names() -> tuple[str, ...]:
    """The tasks offered on the page: every scenario, then the deviated well's env id."""
    from drill_env.envs import SCENARIOS

    return (*SCENARIOS, DEVIATED_ENV_ID)


def resolve_task(name: str) -> Task:
    """The :class:`Task` called ``name`` (a scenario name or a registered env id of ``drill_env.ENV_IDS``)."""
    from drill_env import ENV_IDS
    from drill_env.envs import SCENARIOS

    if name in SCENARIOS:

        def make_scenario(estimator: str, scenario: str = name) -> Any:
            from drill_env.envs import DrillingEnv

            return DrillingEnv(scenario=scenario, estimator=estimator)

        return Task(name, make_scenario)
    if name in ENV_IDS:

        def make_id(estimator: str, env_id: str = name) -> Any:
            import gymnasium as gym

            return gym.make(env_id, estimator=estimator)

        return Task(name, make_id)
    raise ValueError(
        f"task {name!r}: unknown; choose a scenario ({', '.join(SCENARIOS)}) or an env id {ENV_IDS}"
    )


@functools.lru_cache(maxsize=1)
def observer_names() -> tuple[str, ...]:
    """Registry observers that run in the loop (the offline smoother ``rts`` is left out)."""
    from drill_env.estimation.observers import OBSERVERS, make_observer

    return tuple(n for n in OBSERVERS if not getattr(make_observer(n, 0.01), "offline", False))


def resolve_observer(spec: str) -> str:
    """The env's ``estimator=`` value for an observer spec: a causal registry name, ``module:Class`` or an entry
    point of ``drill_env.observers`` (:mod:`drill_env.plugins`)."""
    names = observer_names()
    if spec in names:
        return spec
    from drill_env.estimation.observers.registry import resolve_observer as resolve

    try:
        entry = resolve(spec)
    except ValueError:
        entry = None
    if entry is not None and entry.origin != "registry" and not entry.offline:  # module:Class, an entry point
        return spec
    raise ValueError(f"observer {spec!r}: unknown; choose one of {', '.join(names)}, or module:Class")


def agent_names() -> tuple[str, ...]:
    """Baselines and references known by name (``agents.BASELINES``, ``agents.REFERENCES``)."""
    import agents

    return (*agents.BASELINES, *agents.REFERENCES)


def resolve_agent(spec: str, env: Any) -> Any:
    """An agent with SB3's ``predict`` for ``env``: a baseline name, an RLlib checkpoint or an SB3 model path.

    Models are pickles: load only files you trust. Baselines get ``env``'s config (its setpoint ranges); an agent
    that reads the simulator (the ``oracle``) is attached to ``env``.
    """
    import agents
    from agents.rllib_agent import is_rllib_checkpoint

    config = getattr(env.unwrapped, "config", None)
    agent: Any
    if spec in agent_names() or (agents.is_controller_name(spec) and not Path(spec).expanduser().exists()):
        agent = agents.make_baseline(
            spec, config
        )  # a baseline, module:Class or a drill_env.controllers entry
    else:
        p = Path(spec).expanduser()
        if p.is_dir() and is_rllib_checkpoint(p):
            agent = agents.RLlibAgent.load(p, label=p.name)
        elif p.exists():
            agent = agents.SB3Agent.load(p, label=p.parent.name if p.is_file() else p.name)
        else:
            raise ValueError(
                f"agent {spec!r}: neither a baseline ({', '.join(agent_names())}) nor an existing model path "
                "(an SB3 model zip or run folder, an RLlib checkpoint)"
            )
    if hasattr(agent, "attach_env"):
        agent.attach_env(env)
    if not getattr(agent, "label", None):
        agent.label = spec
    return agent
