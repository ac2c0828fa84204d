"""Baseline drilling controllers with Stable-Baselines3's ``predict`` interface, and a loader for trained models.

Every agent has ``predict(observation, state=None, episode_start=None, deterministic=True) -> (action, state)``
for a single observation (12,) or a batch (N, 12), so it runs in SB3's ``evaluate_policy`` and in
``training.evaluate``. Controllers see only the observation (``drill_env.envs.OBS_FIELDS``), never ``info``.

=====================  ========================================================================================
name                   class
=====================  ========================================================================================
``constant``           :class:`ConstantSetpointAgent` at mid-range (80 kN, 120 rpm)
``constant_best``      :class:`ConstantSetpointAgent` at the default scenario's best constant point (122 kN, 160)
``random``             :class:`RandomAgent`
``rop_seeker``         :class:`RopSeekerAgent`: step tests / hill climbing on estimated ROP
``extremum_seeking``   :class:`ExtremumSeekingAgent`: dither ES on estimated ROP, stick-slip penalty
``extremum_seeking_mse``  :class:`ExtremumSeekingAgent` with the MSE constraint
``mse_founder``        :class:`MseFounderAgent`: WOB to the founder point by MSE surveillance
=====================  ========================================================================================

:data:`REFERENCES` holds the upper reference ``oracle`` (:class:`OracleAgent`: a per-layer setpoint schedule
planned on the true formation and bit wear; it reads the simulator, so it needs ``attach_env(env)``, which
``training.evaluate`` calls). It is not a baseline to beat, so it is not in :data:`BASELINES`; ``make_baseline``
and the evaluation harness know it by name.

``make_baseline(name, config=None, **params)`` builds one; :class:`SB3Agent` loads a trained model (with its
VecNormalize statistics) behind the same interface. ``name`` may also be ``module:Class`` or the name of an
installed entry point of the group ``drill_env.controllers`` (:mod:`drill_env.plugins`): a controller class (built
with ``config=`` when it takes it), a factory, or a controller object (copied) with ``predict``; its label is the
entry's name (:func:`controller_label`).
"""

from __future__ import annotations

import copy
import inspect
from collections.abc import Callable
from typing import Any

from agents.base import BaselineAgent, DrillerGuards, mse_from_obs
from agents.extremum_seeking import ExtremumSeekingAgent
from agents.mse_founder import MseFounderAgent
from agents.oracle import OracleAgent
from agents.rop_seeker import RopSeekerAgent
from agents.sb3_agent import SB3Agent
from agents.simple import ConstantSetpointAgent, RandomAgent
from drill_env.envs.config import DrillingEnvConfig

BASELINES: dict[str, Callable[..., BaselineAgent]] = {
    "constant": ConstantSetpointAgent,
    "constant_best": lambda **kw: ConstantSetpointAgent(**{"wob_kn": 122.0, "rpm": 160.0, **kw}),
    "random": RandomAgent,
    "rop_seeker": RopSeekerAgent,
    "extremum_seeking": ExtremumSeekingAgent,
    "extremum_seeking_mse": lambda **kw: ExtremumSeekingAgent(**{"constraint": "mse", **kw}),
    "mse_founder": MseFounderAgent,
}
REFERENCES: dict[str, Callable[..., BaselineAgent]] = {"oracle": OracleAgent}


def _outside(name: str) -> Any:
    """The loaded outside entry of a controller name (module:Class or an entry point), or None."""
    from drill_env.plugins import CONTROLLER_GROUP, load

    return load(name, CONTROLLER_GROUP, "controller")


def controller_names() -> tuple[str, ...]:
    """The baselines, the oracle and the installed entry points of ``drill_env.controllers``."""
    from drill_env.plugins import CONTROLLER_GROUP, entry_point_names

    known = (*BASELINES, *REFERENCES)
    return known + tuple(n for n in entry_point_names(CONTROLLER_GROUP) if n not in known)


def is_controller_name(name: str) -> bool:
    """Whether ``name`` names a controller (a baseline, the oracle, ``module:Class`` or an entry point), without
    importing it."""
    from drill_env.plugins import CONTROLLER_GROUP, entry_point_names, is_import_path

    return (
        name in BASELINES
        or name in REFERENCES
        or is_import_path(name)
        or name in entry_point_names(CONTROLLER_GROUP)
    )


def controller_label(name: str) -> str:
    """The label of a controller's rows: the baseline's name, the entry point's, or the class's own ``name``
    (else its class name) for ``module:Class``. ValueError for an unknown name."""
    if name in BASELINES or name in REFERENCES:
        return name
    entry = _outside(name)
    if entry is None:
        raise ValueError(
            f"unknown controller {name!r}; choose from {sorted(controller_names())}, or give module:Class"
        )
    return str(entry.label)


def make_baseline(name: str, config: DrillingEnvConfig | None = None, **params: Any) -> BaselineAgent:
    """A baseline (keys of :data:`BASELINES`), the oracle (:data:`REFERENCES`), ``module:Class`` or an entry point
    of ``drill_env.controllers`` by name, with optional tuning parameters."""
    known = {**BASELINES, **REFERENCES}
    if name in known:
        agent = known[name](config=config, **params)
        agent.label = name
        return agent
    entry = _outside(name)
    if entry is None:
        raise ValueError(
            f"unknown baseline {name!r}; choose from {sorted(controller_names())}, or module:Class"
        )
    obj = entry.obj
    if hasattr(obj, "predict") and not isinstance(obj, type):  # a controller object
        if params:
            raise ValueError(
                f"controller {name!r} is an object: it takes no parameters, got {sorted(params)}"
            )
        agent = copy.deepcopy(obj)
    elif callable(obj):
        try:
            takes_config = "config" in inspect.signature(obj).parameters
        except (TypeError, ValueError):
            takes_config = False
        agent = obj(config=config, **params) if takes_config else obj(**params)
    else:
        raise ValueError(
            f"controller {name!r}: {obj!r} is neither a controller class, a factory nor a controller"
        )
    if not callable(getattr(agent, "predict", None)):
        raise ValueError(
            f"controller {name!r}: {type(agent).__name__} has no predict(observation, ...) method"
        )
    try:
        agent.label = entry.label
    except AttributeError:
        pass
    return agent


__all__ = [
    "BASELINES",
    "REFERENCES",
    "BaselineAgent",
    "ConstantSetpointAgent",
    "DrillerGuards",
    "ExtremumSeekingAgent",
    "MseFounderAgent",
    "OracleAgent",
    "RLlibAgent",
    "RandomAgent",
    "RopSeekerAgent",
    "SB3Agent",
    "controller_label",
    "controller_names",
    "is_controller_name",
    "make_baseline",
    "mse_from_obs",
]


def __getattr__(name: str) -> Any:
    """``agents.RLlibAgent`` on first use, so that importing ``agents`` never imports Ray."""
    if name == "RLlibAgent":
        from agents.rllib_agent import RLlibAgent

        return RLlibAgent
    raise AttributeError(f"module 'agents' has no attribute {name!r}")
