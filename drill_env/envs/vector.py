"""The native vector environment: B rigs in one :class:`~drill_env.envs.batch.BatchDrillingSim` (one compiled call).

Created by ``gym.make_vec("drill_env/RopControl-v0", num_envs=B, vectorization_mode="vector_entry_point")``.
It behaves like ``SyncVectorEnv`` over B :class:`~drill_env.envs.drilling.DrillingEnv` with the same seeds
(``reset(seed=s)`` seeds env i with s + i) and Gymnasium's default next-step autoreset: the step after an
episode ends resets that env and returns its first observation with reward 0 and no termination.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from drill_env.envs.batch import BatchDrillingSim
from drill_env.envs.config import DrillingEnvConfig
from drill_env.envs.render import StripChart
from drill_env.envs.spaces import (
    action_space,
    check_actions,
    make_config,
    observation_space,
    rescale,
    scenario_from_options,
)


class DrillingVectorEnv(VectorEnv):
    """``num_envs`` drilling envs stepped together; see :class:`~drill_env.envs.drilling.DrillingEnv` for the
    spaces, rewards and episode rules. ``info`` holds arrays of length ``num_envs`` with a ``_key`` mask each."""

    metadata = {  # noqa: RUF012
        "render_modes": ["rgb_array"],
        "render_fps": 4,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        config: DrillingEnvConfig | None = None,
        render_mode: str | None = None,
        num_threads: int | str | None = 1,
        **overrides: Any,
    ) -> None:
        if not isinstance(num_envs, (int, np.integer)) or isinstance(num_envs, bool) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}"
            )
        max_steps = overrides.pop(
            "max_episode_steps", None
        )  # as gym.make_vec(..., max_episode_steps=N) passes it
        if max_steps is not None and not (
            isinstance(max_steps, (int, np.integer)) and not isinstance(max_steps, bool) and max_steps >= 1
        ):
            raise ValueError(f"max_episode_steps must be an integer >= 1 or None, got {max_steps!r}")
        self.max_episode_steps = None if max_steps is None else int(max_steps)
        self.config = make_config(config, overrides)
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self.single_action_space = action_space()
        self.single_observation_space = observation_space(self.config)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.sim = BatchDrillingSim(self.config, self.num_envs, num_threads=num_threads)
        self._rngs: list[np.random.Generator] = [seeding.np_random(None)[0] for _ in range(self.num_envs)]
        self._scenario = self.config.scenario
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._elapsed = np.zeros(self.num_envs, dtype=np.int64)  # steps since each env's reset
        self._started = False
        self._mask_keys: dict[tuple[str, ...], tuple[str, ...]] = {}  # "_key" names per info key set
        # one strip chart per env, kept only when rendering (render() returns one frame per env)
        self._charts = [StripChart() for _ in range(self.num_envs)] if render_mode is not None else []
        self.dt = self.config.control_period_s

    @property
    def np_randoms(self) -> list[np.random.Generator]:
        """The per-env generators (env i's equals a single env reset with seed + i)."""
        return self._rngs

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if seed is not None:
            seeds = (
                [seed + i for i in range(self.num_envs)]
                if isinstance(seed, (int, np.integer))
                else list(seed)
            )
            if len(seeds) != self.num_envs:
                raise ValueError(
                    f"reset: seed must be an int or a list of {self.num_envs} seeds, got {seed!r}"
                )
            for i, s in enumerate(seeds):
                if s is not None:
                    self._rngs[i] = seeding.np_random(int(s))[0]
        self._scenario = scenario_from_options(options, self._scenario)
        ids = np.arange(self.num_envs)
        self.sim.reset(ids, self._rngs, self._scenario)
        res = self.sim.observe_reset(ids)
        self._autoreset[:] = False
        self._elapsed[:] = 0
        self._started = True
        for chart in self._charts:
            chart.clear()
        info = self._with_masks(res.info)
        info["scenario"] = np.array(self.sim.scenario_names, dtype=object)  # as the single env's reset info
        info["_scenario"] = np.ones(self.num_envs, dtype=bool)
        return res.obs, info

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if not self._started:
            raise RuntimeError("DrillingVectorEnv.step called before reset()")
        a = check_actions(actions, self.num_envs, "DrillingVectorEnv.step")
        wob, rpm, clipped = rescale(a, self.config)
        sim = self.sim
        resetting = self._autoreset.copy()
        sim.n_clipped += clipped & ~resetting
        # envs that ended last step are reset now (their action is ignored); the others keep their setpoints
        wob = np.where(resetting, sim.wob_set, wob)
        rpm = np.where(resetting, sim.rpm_set, rpm)
        res = sim.step(wob, rpm, copy=False)  # the sim's buffers: every array below is a copy of them
        obs, reward = res.obs, res.reward.astype(np.float64)
        terminated, truncated = res.terminated.copy(), res.truncated.copy()
        info = res.info
        self._elapsed += 1
        if self.max_episode_steps is not None:  # Gymnasium's TimeLimit, per env
            truncated |= (self._elapsed >= self.max_episode_steps) & ~terminated
        if resetting.any():
            ids = np.flatnonzero(resetting)
            sim.reset(ids, [self._rngs[i] for i in ids], self._scenario)
            r0 = sim.observe_reset(ids)  # the same keys and types as a step's info
            obs = obs.copy()
            obs[ids] = r0.obs
            reward[ids] = 0.0
            terminated[ids] = False
            truncated[ids] = False
            self._elapsed[ids] = 0
            for i in ids if self._charts else ():
                self._charts[i].clear()
            info = {k: v.copy() for k, v in info.items()}
            for k, v in info.items():
                v[ids] = r0.info[k]
        self._autoreset = terminated | truncated
        out = self._with_masks(info)
        for env_index, chart in enumerate(self._charts):
            chart.append({k: v[env_index] for k, v in info.items()})
        return obs, reward, terminated, truncated, out

    def _with_masks(self, info: dict[str, np.ndarray]) -> dict[str, Any]:
        out: dict[str, Any] = dict(info)
        names = tuple(info)
        keys = self._mask_keys.get(names)
        if keys is None:  # the mask names of this key set, made once
            keys = self._mask_keys[names] = tuple(f"_{k}" for k in names)
        out.update(dict.fromkeys(keys, np.ones(self.num_envs, dtype=bool)))
        return out

    def render(self) -> Any:
        """Gymnasium's vector convention: a tuple of frames, one per env (the strip charts of
        :class:`~drill_env.envs.drilling.DrillingEnv`, H×W×3 uint8), in ``rgb_array`` mode; None otherwise.
        Each env keeps its own chart, drawn incrementally (a few ms per env and frame, benchmarks/bench_render.py)."""
        if self.render_mode != "rgb_array":
            return None
        return tuple(chart.rgb_array() for chart in self._charts)

    def close_extras(self, **kwargs: Any) -> None:
        for chart in getattr(self, "_charts", ()):  # absent when __init__ failed
            chart.close()
