"""Wrappers: :class:`SafetyGymnasiumWrapper`, the safety-gymnasium step for constrained RL.

``SafetyGymnasiumWrapper(gym.make(task.env_id, **task.kwargs), cost_budget=task.cost_budget)`` steps as
safety-gymnasium's envs do, ``(obs, reward, cost, terminated, truncated, info)``, with ``cost == info["cost"]``: the
constraint channel of :data:`drill_env.envs.rewards.COST_TABLE` (stick-slip above the limit, torque over the rig's
limit, the bit off bottom while drilling; 0 or 1 each). It also keeps the episode's cost so far
(:attr:`episode_cost`) and the budget a constrained method keeps it under (:attr:`cost_budget`, the task's
``cost_budget`` in :mod:`drill_env.suite`). Not a :class:`gymnasium.Wrapper`: its ``step`` returns six values,
which Gymnasium's wrappers and checkers do not expect; put Gymnasium wrappers inside it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["SafetyGymnasiumWrapper"]


class SafetyGymnasiumWrapper:
    """The safety-gymnasium API over a drilling env (module docstring).

    Args:
        env: a drilling env (single, from ``gym.make``, or the native vector env; its ``info`` has ``"cost"``).
        cost_budget: the per-episode cost budget (None: no budget; :attr:`cost_budget` is then ``inf``).
    """

    def __init__(self, env: Any, cost_budget: float | None = None) -> None:
        if cost_budget is not None and not (isinstance(cost_budget, (int, float)) and cost_budget >= 0):
            raise ValueError(
                f"SafetyGymnasiumWrapper: cost_budget must be a number >= 0 or None, got {cost_budget!r}"
            )
        self.env = env
        self.cost_budget = float("inf") if cost_budget is None else float(cost_budget)
        self.episode_cost: Any = 0.0

    def __getattr__(self, name: str) -> Any:  # spaces, spec, unwrapped, render, ... of the wrapped env
        if name.startswith("_") or name == "env":
            raise AttributeError(name)
        return getattr(self.env, name)

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        cost = info.get("cost", 0.0)
        self.episode_cost = np.zeros_like(np.asarray(cost, dtype=np.float64)) if np.ndim(cost) else 0.0
        return obs, info

    def step(self, action: Any) -> tuple[Any, Any, Any, Any, Any, dict[str, Any]]:
        """``(obs, reward, cost, terminated, truncated, info)`` with ``cost == info["cost"]``."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        if "cost" not in info:
            raise KeyError(
                "SafetyGymnasiumWrapper: the wrapped env's info has no 'cost' (not a drilling env?)"
            )
        cost = info["cost"]
        if np.ndim(cost):  # a vector env: per-env totals, restarted where an episode ended
            cost = np.asarray(cost, dtype=np.float64)
            self.episode_cost = np.where(self._ended, 0.0, self.episode_cost) + cost
            self._ended = np.asarray(terminated) | np.asarray(truncated)
        else:
            cost = float(cost)
            self.episode_cost += cost
        return obs, reward, cost, terminated, truncated, info

    _ended: Any = False

    @property
    def over_budget(self) -> Any:
        """The episode's cost so far exceeds the budget."""
        return np.asarray(self.episode_cost) > self.cost_budget

    def close(self) -> None:
        self.env.close()

    def __repr__(self) -> str:
        return f"SafetyGymnasiumWrapper({self.env!r}, cost_budget={self.cost_budget:g})"
