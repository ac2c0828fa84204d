"""The two sources a console session plays: a task's env (:class:`SimSource`) and a replayed log
(:class:`LogSource`), each giving one frame row (:data:`~drill_env.console.frames.FRAME_KEYS`) per step."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from drill_env.console.frames import FRAME_KEYS, SIM_FROM_OBS, log_columns, sim_row
from drill_env.console.resolve import resolve_observer, resolve_task

__all__ = ["LogSource", "SimSource"]


class SimSource:
    """A task's env, stepped with the slider setpoints or an agent's actions."""

    kind = "sim"

    def __init__(self, task: str, observer: str, seed: int) -> None:
        self.task = task
        self.observer = observer
        self.env = resolve_task(task).make(resolve_observer(observer))
        self.config = self.env.unwrapped.config
        from drill_env.envs import obs_index

        rows = obs_index(self.config)
        self.obs_rows = {k: rows[k] for k in SIM_FROM_OBS}  # the frame's columns read from the observation
        self.dt_s = float(self.env.unwrapped.dt)
        (lo, hi), (rlo, rhi) = self.config.rig.wob_range_n, self.config.rig.rpm_range
        self.wob_range_kn = (lo / 1e3, hi / 1e3)
        self.rpm_range = (float(rlo), float(rhi))
        self.episode = 0
        self.seed = seed
        self.reset(seed)

    def reset(self, seed: int | None) -> None:
        self.obs, self.info = self.env.reset(seed=seed)
        if seed is not None:
            self.seed = seed
        self.episode += 1
        self.step_in_episode = 0
        self.episode_start = True
        self.ended: str | None = None
        self.depth0_m = float(self.info["bit_depth_true_m"])
        from drill_env.envs import get_scenario

        self.formation = getattr(get_scenario(str(self.info.get("scenario", self.task))), "formation", None)

    def step(self, action: np.ndarray) -> list[float]:
        self.obs, _, terminated, truncated, self.info = self.env.step(action)
        self.step_in_episode += 1
        self.episode_start = False
        if terminated or truncated:
            why = [w for w in ("torque_trip", "worn_out") if self.info.get(w)]
            self.ended = " and ".join(w.replace("_", " ") for w in why) or (
                "time limit" if truncated else "terminated"
            )
        return sim_row(self.info, self.obs, self.obs_rows)

    def layer(self) -> str:
        """The formation layer at the bit: its name (fixed formations) and ε."""
        eps = float(self.info["rock_energy_mpa"])
        name = ""
        if self.formation is not None:
            depth = float(self.info["bit_depth_true_m"]) - self.depth0_m
            ly = self.formation.layers[int(self.formation.index_at(depth))]
            if abs(ly.rock_energy_pa / 1e6 - eps) < 1e-6 * max(1.0, eps):  # the layer the env drills in
                name = ly.name
        return f"{name} (ε {eps:.0f} MPa)" if name else f"ε {eps:.0f} MPa"

    def close(self) -> None:
        self.env.close()


class LogSource:
    """The rows of a replayed log, played back one sample per step."""

    kind = "log"

    def __init__(self, result: Any, path: str, mapping: str | None, observer: str) -> None:
        cols = log_columns(result.columns, result.log)
        self.rows = np.column_stack([cols[k] for k in FRAME_KEYS])
        self.n = self.rows.shape[0]
        self.i = 0
        self.path, self.mapping, self.observer = path, mapping, observer
        self.dt_s = float(result.summary["dt_s"])
        s = result.summary
        self.summary = (
            f"{Path(path).name}: {s['n_samples']} samples every {s['dt_s']:.3g} s, {s['n_segments']} on-bottom "
            f"segments ({100 * s['on_bottom_fraction']:.0f} % on bottom), observer {s['observer']}"
        )

    def step(self) -> np.ndarray:
        row = self.rows[self.i]
        self.i += 1
        return row

    @property
    def finished(self) -> bool:
        return self.i >= self.n

    def close(self) -> None:
        pass
