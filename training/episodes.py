"""The evaluation harness's episode runner and its per-seed statistics (:mod:`training.evaluate` builds on them).

:func:`run_episodes` drives one agent through the native vector env, one episode per seed, and returns the
per-episode metrics that :mod:`training.evaluate`'s docstring defines; :func:`t_interval` (the tables),
:func:`bootstrap_interval` (the figures) and :func:`normalised_score` summarise them over seeds. Every name here
is also importable from :mod:`training.evaluate`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from drill_env.observer_bench.closed_loop_stats import finite_mean, t_interval  # noqa: F401  (t_interval: re-exported)

SSI_THRESHOLD = 0.5
_SUMS = ("rop_true", "rop_est", "ss", "tq", "steps", "ret", "trip", "worn")  # per-env running sums
_TRAJECTORY = ("time_s", "depth_m", "wob_kn", "rpm", "rop_true", "rop_est")  # env 0's recorded columns


@dataclass
class AgentResult:
    label: str
    per_episode: dict[str, np.ndarray]
    trajectory: dict[str, np.ndarray] = field(default_factory=dict)


def bootstrap_interval(
    x: np.ndarray, level: float = 0.95, n_boot: int = 2000, seed: int = 0
) -> tuple[float, float, float]:
    """Mean and the percentile-bootstrap interval (lo, hi) of the mean over seeds.

    Used for the figures: unlike the t-interval it stays inside the range of the data (so inside the physical
    range: no negative ROP or stick-slip time), which matters with few seeds (t = 12.7 at n = 2).
    """
    x, m = finite_mean(x)
    if x.size < 2:  # (NaN, NaN, NaN) when there is no finite value
        return m, m, m
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, x.size, size=(n_boot, x.size))].mean(axis=1)
    lo, hi = np.quantile(means, [0.5 - level / 2.0, 0.5 + level / 2.0])
    return m, float(lo), float(hi)


def normalised_score(x: np.ndarray, random_ref: float, oracle_ref: float) -> np.ndarray:
    """``(x − random_ref) / (oracle_ref − random_ref)`` (NaN when a reference is missing or they coincide)."""
    x = np.asarray(x, dtype=np.float64)
    span = oracle_ref - random_ref
    if not (math.isfinite(span) and span != 0.0):
        return np.full(x.shape, np.nan)
    return (x - random_ref) / span


def run_episodes(
    agent: Any,
    env_id: str,
    seeds: Sequence[int],
    observation: str = "estimated",
    env_kwargs: dict[str, Any] | None = None,
    record: bool = True,
) -> AgentResult:
    """One episode per seed in a vector env; returns the per-episode metrics (and env 0's trajectory)."""
    import gymnasium as gym

    import drill_env  # noqa: F401
    from drill_env.envs.config import get_scenario

    n = len(seeds)
    # the native DrillingVectorEnv: has ``config`` and takes a list of seeds, which VectorEnv's stubs do not know
    env: Any = gym.make_vec(
        env_id,
        num_envs=n,
        vectorization_mode="vector_entry_point",
        observation=observation,
        **(env_kwargs or {}),
    )
    cfg = env.unwrapped.config if hasattr(env, "unwrapped") else env.config
    duration_s = get_scenario(cfg.scenario).duration_s
    dt = cfg.control_period_s
    obs, _ = env.reset(seed=[int(s) for s in seeds])
    if hasattr(agent, "attach_env"):  # the oracle reads the truth from the simulator
        agent.attach_env(env)
    alive = np.ones(n, dtype=bool)
    start = np.ones(n, dtype=bool)
    acc = {k: np.zeros(n) for k in _SUMS}
    traj: dict[str, list[float]] = {k: [] for k in _TRAJECTORY}
    depth0 = None
    state = None
    for _ in range(int(round(duration_s / dt)) + 1):
        if hasattr(agent, "set_active"):  # the oracle plans only for episodes still counted
            agent.set_active(alive)
        action, state = agent.predict(obs, state=state, episode_start=start, deterministic=True)
        start[:] = False
        obs, reward, term, trunc, info = env.step(np.asarray(action, dtype=np.float32).reshape(n, 2))
        _add_step(acc, alive.astype(np.float64), reward, info)
        if record and alive[0]:
            depth0 = _record_step(traj, info, dt, depth0)
        alive &= ~(term | trunc)
        if not alive.any():
            break
    env.close()
    return AgentResult(
        getattr(agent, "label", type(agent).__name__),
        _per_episode(acc, seeds, dt, duration_s),
        {k: np.asarray(v) for k, v in traj.items()},
    )


def _add_step(acc: dict[str, np.ndarray], a: np.ndarray, reward: np.ndarray, info: dict[str, Any]) -> None:
    """One step of the envs still counted (``a``: 1.0 alive, 0.0 ended) into the running sums."""
    acc["rop_true"] += a * info["rop_true_m_per_h"]
    acc["rop_est"] += a * info["rop_est_m_per_h"]
    acc["ss"] += a * (info["stick_slip_index"] > SSI_THRESHOLD)
    acc["tq"] += a * info["torque_over_limit"]
    acc["steps"] += a
    acc["ret"] += a * reward
    acc["trip"] += a * info["torque_trip"]
    acc["worn"] += a * info["worn_out"]


def _record_step(
    traj: dict[str, list[float]], info: dict[str, Any], dt: float, depth0: float | None
) -> float:
    """Env 0's step into its trajectory; returns the depth the episode started at (set on the first step)."""
    if depth0 is None:
        depth0 = float(info["bit_depth_true_m"][0] - info["rop_true_m_per_h"][0] * dt / 3600.0)
    traj["time_s"].append(float(info["time_s"][0]))
    traj["depth_m"].append(float(info["bit_depth_true_m"][0]) - depth0)
    traj["wob_kn"].append(float(info["wob_setpoint_kn"][0]))
    traj["rpm"].append(float(info["rpm_setpoint"][0]))
    traj["rop_true"].append(float(info["rop_true_m_per_h"][0]))
    traj["rop_est"].append(float(info["rop_est_m_per_h"][0]))
    return depth0


def _per_episode(
    acc: dict[str, np.ndarray], seeds: Sequence[int], dt: float, duration_s: float
) -> dict[str, np.ndarray]:
    """The per-episode metrics (module docstring of :mod:`training.evaluate`) from the running sums."""
    dur_h = duration_s / 3600.0
    steps = np.maximum(acc["steps"], 1.0)
    return {
        "seed": np.asarray(seeds, dtype=np.int64),
        "rop_true_m_per_h": acc["rop_true"] * dt / 3600.0 / dur_h,
        "rop_est_m_per_h": acc["rop_est"] * dt / 3600.0 / dur_h,
        "stick_slip_fraction": acc["ss"] / steps,
        "torque_violation_steps": acc["tq"],
        "torque_trip": (acc["trip"] > 0).astype(np.float64),
        "worn_out": (acc["worn"] > 0).astype(np.float64),
        "metres_drilled": acc["rop_true"] * dt / 3600.0,
        "episode_s": acc["steps"] * dt,
        "return": acc["ret"],
    }
