"""The drilling simulator as an SB3 ``VecEnv`` (one compiled batch, SB3's same-step autoreset).

SB3 does not take Gymnasium ``VectorEnv``s, and ``DummyVecEnv`` over B single envs pays B Python round trips per
step. :class:`DrillingSB3VecEnv` drives one :class:`~drill_env.envs.batch.BatchDrillingSim` of B rigs, exactly as
:class:`~drill_env.envs.DrillingVectorEnv` does (same config overrides, same per-env seeding ``seed + i``, same
action clipping and ``info`` values), but with SB3's conventions: ``reset()`` returns observations only, an env
that ends is reset in the same step, its last observation in ``info["terminal_observation"]`` and
``info["TimeLimit.truncated"]`` set on truncation.

:func:`make_vec_env` picks it for ``drill_env`` ids and falls back to SB3's ``make_vec_env`` for other ids.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from stable_baselines3.common.vec_env import VecEnv

import drill_env  # noqa: F401  (registers the env ids)
from drill_env.envs.batch import BatchDrillingSim
from drill_env.envs.config import DrillingEnvConfig
from drill_env.envs.spaces import (  # noqa: F401  (re-exported)
    DRILLING_ENTRY_POINT,
    action_space,
    check_actions,
    env_config,
    info_keys_of,
    is_drilling_env,
    make_config,
    observation_space,
    rescale,
    scenario_from_options,
)


class DrillingSB3VecEnv(VecEnv):
    """B drilling envs in one batch with SB3's ``VecEnv`` API (module docstring).

    Args:
        num_envs: B.
        config: the env config (``env_config(env_id, kwargs)`` gives the registered one).
        seed: env i is seeded with ``seed + i`` at the first reset (None: fresh entropy).
        fixed_seeds: re-seed with the same seeds at every ``reset()`` (a fixed evaluation set).
        info_keys: ``info`` keys copied per env and step (None: all the config reports).
        num_threads: cores the batch spreads its strings over (1, the default: one core, never slower on a shared
            machine; ``"auto"`` or None: all of numba's threads; docs/scaling.md).
    """

    def __init__(
        self,
        num_envs: int,
        config: DrillingEnvConfig | None = None,
        seed: int | None = None,
        fixed_seeds: bool = False,
        info_keys: Sequence[str] | None = None,
        num_threads: int | str | None = 1,
    ) -> None:
        if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        self.config = config if config is not None else DrillingEnvConfig()
        self.render_mode = None
        super().__init__(int(num_envs), observation_space(self.config), action_space())
        self.sim = BatchDrillingSim(self.config, self.num_envs, num_threads=num_threads)
        self._scenario = self.config.scenario
        self._base_seed = seed
        self._fixed = bool(fixed_seeds)
        self._rngs = [seeding.np_random(None if seed is None else seed + i)[0] for i in range(self.num_envs)]
        available = info_keys_of(self.config)
        keys = available if info_keys is None else tuple(info_keys)
        bad = sorted(set(keys) - set(available))
        if bad:
            raise ValueError(f"unknown info keys {bad}; available: {list(available)}")
        self._info_keys = keys
        self._actions = np.zeros((self.num_envs, 2))

    # ------------------------------------------------------------------ VecEnv API
    def reset(self) -> np.ndarray:
        if self._fixed and self._base_seed is not None:
            self._rngs = [seeding.np_random(self._base_seed + i)[0] for i in range(self.num_envs)]
        for i, s in enumerate(self._seeds):
            if s is not None:
                self._rngs[i] = seeding.np_random(int(s))[0]
        self._scenario = scenario_from_options(self._options[0] if self._options else None, self._scenario)
        self._reset_seeds()
        self._reset_options()
        ids = np.arange(self.num_envs)
        self.sim.reset(ids, self._rngs, self._scenario)
        r = self.sim.observe_reset(ids)
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return r.obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = check_actions(
            np.asarray(actions).reshape(self.num_envs, -1), self.num_envs, "DrillingSB3VecEnv.step"
        )

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        sim = self.sim
        wob, rpm, clipped = rescale(self._actions, self.config)
        sim.n_clipped += clipped
        res = sim.step(wob, rpm)
        obs = res.obs.copy()
        term, trunc = res.terminated, res.truncated
        dones = term | trunc
        rows = res.info_table[list(self._info_keys)].tolist()  # Python floats, bools and ints per env
        infos: list[dict[str, Any]] = [dict(zip(self._info_keys, row, strict=True)) for row in rows]
        if dones.any():
            ids = np.flatnonzero(dones)
            for e in ids:
                infos[e]["terminal_observation"] = obs[e].copy()
                infos[e]["TimeLimit.truncated"] = bool(trunc[e] and not term[e])
            sim.reset(ids, [self._rngs[e] for e in ids], self._scenario)
            obs[ids] = sim.observe_reset(ids).obs
        return obs, res.reward.astype(np.float32), dones, infos

    def close(self) -> None:
        pass

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return [getattr(self, attr_name)] * len(list(self._get_indices(indices)))

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        setattr(self, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any
    ) -> list:
        fn = getattr(self, method_name)
        return [fn(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False] * len(list(self._get_indices(indices)))

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None] * self.num_envs


def make_vec_env(
    env_id: str,
    n_envs: int,
    seed: int | None = None,
    env_kwargs: dict[str, Any] | None = None,
    fixed_seeds: bool = False,
) -> VecEnv:
    """A monitored SB3 VecEnv for ``env_id``: :class:`DrillingSB3VecEnv` for drilling ids, else SB3's
    ``make_vec_env`` (``DummyVecEnv`` of ``Monitor``-wrapped envs)."""
    from stable_baselines3.common.vec_env import VecMonitor

    if is_drilling_env(env_id):
        venv = DrillingSB3VecEnv(n_envs, env_config(env_id, env_kwargs), seed=seed, fixed_seeds=fixed_seeds)
        return VecMonitor(venv)
    from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env

    return sb3_make_vec_env(env_id, n_envs=n_envs, seed=seed, env_kwargs=env_kwargs)
