"""Spaces, actions and ``info`` conversion in one place: used by the single env, the native vector env, the SB3
VecEnv (``training.vec_env``) and the agents.

* :func:`observation_space`, :func:`action_space` — from a :class:`~drill_env.envs.config.DrillingEnvConfig`
  (12 rows, 15 with a downhole sub: :mod:`drill_env.envs.observation`);
* :func:`check_actions`, :func:`rescale`, :func:`setpoints_to_action` — the [-1, 1]² action box ↔ WOB [N], RPM;
* :func:`info_arrays` (vector: one array per key) and :func:`info_scalars` (single env: Python scalars) from the
  info records of :mod:`drill_env.envs.info`: floats, ``bool`` flags and ``int`` counts, the same keys and types at
  reset and at every step.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from drill_env.envs.config import ESTIMATION_PRESETS, DrillingEnvConfig, get_scenario
from drill_env.envs.info import info_keys
from drill_env.envs.observation import obs_bounds, obs_fields, obs_index

__all__ = [
    "ACTION_HIGH",
    "ACTION_LOW",
    "action_space",
    "check_actions",
    "info_arrays",
    "info_keys_of",
    "info_scalars",
    "make_config",
    "obs_bounds",
    "obs_fields",
    "obs_index",
    "observation_space",
    "rescale",
    "scenario_from_options",
    "setpoints_to_action",
]

ACTION_LOW, ACTION_HIGH = -1.0, 1.0


def observation_space(config: DrillingEnvConfig) -> spaces.Box:
    """``Box(low, high, (12,) or (15,), float32)`` of a config (units per row in :data:`OBS_FIELDS`)."""
    return spaces.Box(*obs_bounds(config), dtype=np.float32)


def action_space() -> spaces.Box:
    """``Box(-1, 1, (2,), float32)``: [WOB, RPM] setpoints, rescaled by :func:`rescale`."""
    return spaces.Box(ACTION_LOW, ACTION_HIGH, shape=(2,), dtype=np.float32)


def info_keys_of(config: DrillingEnvConfig) -> tuple[str, ...]:
    """The ``info`` keys a config reports (downhole-sub entries only with a downhole sub)."""
    return info_keys(config.sensors.include_downhole)


def check_actions(actions: Any, n_envs: int, owner: str, *, single: bool = False) -> np.ndarray:
    """Validate raw actions, shape (2,) for the single env or (n_envs, 2) for the vector env; NaN/inf or a wrong
    shape raise ValueError. Returns float64 (n_envs, 2)."""
    try:
        a = np.asarray(actions, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(
            f"{owner}: action must be real numbers in [-1, 1] of shape (2,), got {actions!r}"
        ) from None
    want = (2,) if single else (n_envs, 2)
    if a.shape != want:
        raise ValueError(
            f"{owner}: action must have shape {want} ([wob, rpm] in [-1, 1]), got shape {a.shape}"
        )
    if not np.all(np.isfinite(a)):
        raise ValueError(
            f"{owner}: action must be finite (NaN/inf given: {a.tolist()}); allowed range [-1, 1]"
        )
    return a.reshape(n_envs, 2)


def rescale(a: np.ndarray, config: DrillingEnvConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Clip to [-1, 1] and map linearly onto the WOB [N] and RPM [rpm] ranges; also return the clipped mask."""
    clipped = np.any((a < ACTION_LOW) | (a > ACTION_HIGH), axis=1)
    c = np.clip(a, ACTION_LOW, ACTION_HIGH)
    (w_lo, w_hi), (r_lo, r_hi) = config.rig.wob_range_n, config.rig.rpm_range
    wob = w_lo + 0.5 * (c[:, 0] + 1.0) * (w_hi - w_lo)
    rpm = r_lo + 0.5 * (c[:, 1] + 1.0) * (r_hi - r_lo)
    return wob, rpm, clipped


def setpoints_to_action(wob_n: Any, rpm: Any, config: DrillingEnvConfig) -> np.ndarray:
    """Inverse of :func:`rescale`: WOB [N] and RPM [rpm] setpoints to actions in [-1, 1] (float32)."""
    (w_lo, w_hi), (r_lo, r_hi) = config.rig.wob_range_n, config.rig.rpm_range
    aw = 2.0 * (np.asarray(wob_n, dtype=np.float64) - w_lo) / (w_hi - w_lo) - 1.0
    ar = 2.0 * (np.asarray(rpm, dtype=np.float64) - r_lo) / (r_hi - r_lo) - 1.0
    return np.stack([aw, ar], axis=-1).astype(np.float32)


def applied_setpoints(wob_n: Any, rpm: Any, config: DrillingEnvConfig) -> tuple[np.ndarray, np.ndarray]:
    """The setpoints the env applies when these are sent as actions (through float32 :func:`setpoints_to_action`
    and :func:`rescale`): what a batch simulation must hold to reproduce an agent's episode bit for bit."""
    a = np.clip(setpoints_to_action(np.atleast_1d(wob_n), np.atleast_1d(rpm), config), -1.0, 1.0)
    wob, r, _ = rescale(a.astype(np.float64), config)
    return wob, r


def info_arrays(table: np.ndarray, keys: tuple[str, ...]) -> dict[str, np.ndarray]:
    """``info`` of a batch: one array per key from the (B,) info records (floats, bool flags, int counts)."""
    return {k: table[k].copy() for k in keys}


def info_scalars(record: np.void, keys: tuple[str, ...]) -> dict[str, Any]:
    """``info`` of one env as Python scalars (float, bool, int) from its info record; ``keys`` is a prefix of the
    record's fields (:func:`drill_env.envs.info.info_keys`)."""
    return dict(zip(keys, record.item()[: len(keys)], strict=True))


def make_config(config: DrillingEnvConfig | None, overrides: dict[str, Any]) -> DrillingEnvConfig:
    """The config with keyword overrides (``scenario=``, ``observation=``, …); unknown keys raise ValueError."""
    if config is not None and not isinstance(config, DrillingEnvConfig):
        raise ValueError(f"config must be a DrillingEnvConfig, got {type(config).__name__}")
    known = set(DrillingEnvConfig.__dataclass_fields__)
    bad = sorted(set(overrides) - known)
    if bad:
        raise ValueError(f"unknown environment option(s) {bad}; allowed: {sorted(known)}")
    sc = overrides.get("scenario")
    if config is None and isinstance(sc, str) and sc in ESTIMATION_PRESETS:  # the scenario's rig changes
        return DrillingEnvConfig.for_scenario(sc, **{k: v for k, v in overrides.items() if k != "scenario"})
    cfg = config if config is not None else DrillingEnvConfig()
    return cfg.with_(**overrides) if overrides else cfg


def scenario_from_options(options: dict[str, Any] | None, default: Any) -> Any:
    """The scenario named in ``reset(options={"scenario": …})``, else ``default``."""
    if options is None or "scenario" not in options:
        return default
    return get_scenario(options["scenario"])


# the registered env ids' entry point; env_config: the config gym.make(env_id, **kwargs) builds (no SB3 needed)
DRILLING_ENTRY_POINT = "drill_env.envs.drilling:DrillingEnv"


def is_drilling_env(env_id: str) -> bool:
    try:
        return gym.spec(env_id).entry_point == DRILLING_ENTRY_POINT
    except gym.error.Error:
        return False


def env_config(env_id: str, env_kwargs: dict[str, Any] | None = None) -> DrillingEnvConfig:
    """The :class:`DrillingEnvConfig` that ``gym.make(env_id, **env_kwargs)`` would build."""
    kwargs = {**(gym.spec(env_id).kwargs or {}), **(env_kwargs or {})}
    kwargs.pop("render_mode", None)
    kwargs.pop("max_episode_steps", None)
    return make_config(kwargs.pop("config", None), kwargs)
