"""The single Gymnasium environment: a thin shell over :class:`~drill_env.envs.batch.BatchDrillingSim` (B = 1)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from drill_env.envs.batch import BatchDrillingSim
from drill_env.envs.config import DrillingEnvConfig
from drill_env.envs.observation import OBS_FIELDS, OBS_FIELDS_DOWNHOLE
from drill_env.envs.render import StripChart
from drill_env.envs.spaces import (
    action_space,
    check_actions,
    info_scalars,
    make_config,
    observation_space,
    rescale,
    scenario_from_options,
)


def _obs_table() -> str:
    rows = [
        f"    | {i:>2} | ``{name}`` | {unit} | [{lo:g}, {hi:g}] |"
        for i, (name, unit, lo, hi) in enumerate(OBS_FIELDS + OBS_FIELDS_DOWNHOLE)
    ]
    return "\n".join(["    | index | name | unit | bounds |", "    |---|---|---|---|", *rows])


class DrillingEnv(gym.Env):
    """Drill a stretch of hole choosing WOB and RPM, seeing the rig through its sensors and the paper's Kalman filter.

        ## Description
        An 8.5" PDC bit on the Richard–Germay–Detournay lumped string (paper Table 2, M = 3.4e4 kg; the state-dependent
        delay and stick / bounce of docs/physics.md §A) drills a layered formation. The agent sets WOB and RPM; a top-drive
        speed loop (stiff PI) and an autodriller (PI on surface WOB from hook load) turn them into block and top-drive
        motion. Sensors sample block position, hook load, surface torque and top-drive speed at 100 Hz (the paper's
        noise; ``SensorConfig.rig_1hz()`` and others in the config), and the rig acts on those readings: the
        autodriller on the sensed hook load with its weight indicator tared off bottom, the top drive on the sensed
        speed (``rig_feedback="true"`` for the ablation), so sensor faults reach the control loop. Inside each step
        the elongation-corrected depth (paper eqs. 22, 35) feeds the estimator at the sensor rate: the 4-state
        Kalman filter of Sui & Aadnøy (2025, eqs. 30–47) by default, any observer with ``estimator=…``.

        ## Action Space
        ``Box(-1, 1, (2,), float32)``: [WOB, RPM] setpoints mapped linearly onto ``rig.wob_range_n`` (default
        10–150 kN, 2.2–34 klbf) and ``rig.rpm_range`` (default 40–200 rpm), then slew-limited (10 kN/s, 10 rpm/s).
        Out-of-range actions are clipped and counted in ``info["n_action_clipped"]``; NaN/inf or a wrong shape raise
        ``ValueError``.

        ## Observation Space
        ``Box(low, high, (12,), float32)`` (15 with a downhole sub, ``sensors=SensorConfig.paper(include_downhole=True)``:
        rows 12–14, telemetry-delayed); rows 0–4 come from the source chosen by ``observation``
        (``"estimated"``: the KF state and its standard deviations; ``"measured"``: raw differences of the sensed
        depth; ``"true"``: the simulator's truth, for ablations):

    {table}

        ## Rewards
        ``reward = reward_rop + reward_vibration + reward_torque + reward_bounce + reward_cost_per_metre`` (each in
        ``info``): ``rop · ROP_obs / 50 m/h`` while drilling; ``−vibration · SSI`` (stick-slip severity
        (ω_max − ω_min)/(2 ω_mean) of the bit over the step, capped at 3); ``−torque · (T̄ − T_lim)⁺ / T_lim`` with
        T_lim = 18 kN·m; ``−bounce · (fraction of the step the bit was off bottom while drilling)``. Weights:
        ``DrillingEnvConfig.rewards``. ``reward_mode="cost_per_metre"`` replaces ``reward_rop`` by the drilling-cost
        equation (``DrillingEconomics``) as a terminal reward ``−(C/m)/scale``. Beside the reward, ``info["cost"]``
        is a constraint channel (safety-gymnasium convention): the sum of the indicators ``cost_stick_slip``,
        ``cost_torque`` and ``cost_off_bottom`` (``DrillingEnvConfig.costs``).

        ## Starting State
        Steady drilling at 40 kN and 100 rpm in the first layer, with a 1 µm axial kick; the KF starts at zero with a
        broad prior. Randomised scenarios draw the formation, bit–rock friction, initial wear and sensor-noise scale
        from child generators of the env's ``np_random``.

        ## Episode End
        Truncation at the scenario's duration (default 1800 s = 1800 steps). Termination when the bit is worn out
        (wear flat ≥ 8 mm; wear grows with sliding work and faster above 1 m/s cutter speed) or when the step-mean
        surface torque exceeds 1.5 × the torque limit (a stalled string the driller would pick up from).

        ## Arguments
        ``gym.make("drill_env/RopControl-v0", render_mode=None, config=None, **overrides)``: ``config`` a
        :class:`~drill_env.envs.config.DrillingEnvConfig`; ``overrides`` any of its fields, e.g.
        ``scenario="random"``, ``observation="true"``, ``estimator="ukf"``, ``rig_feedback="true"`` or
        ``reward_mode="cost_per_metre"``. ``reset(seed=…, options={"scenario": name})`` switches the scenario (names
        in ``drill_env.envs.SCENARIOS``). ``render_mode="rgb_array"`` returns strip charts. ``string_model=
        "distributed"`` drills with the distributed string of ``string`` (waves, wellbore friction, hydraulics;
        ``drill_env/RopControlDeviated-v0``: a 4,000 m J-well, the autodriller on the paper's WOB correction).

        ## Version History
        * v0: initial release. In place since: the rig acts on sensed signals by default (``rig_feedback="true"``
          restores the earlier behaviour bit for bit), ``estimator``, the constraint channel and ``reward_mode``;
          ``string_model``, ``wob_correction`` and the ``info`` keys ``wob_surface_naive_kn``, ``wob_corrected_kn``
          (the lumped string's results unchanged).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 4}  # noqa: RUF012

    def __init__(
        self, config: DrillingEnvConfig | None = None, render_mode: str | None = None, **overrides: Any
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}"
            )
        self.config = make_config(config, overrides)
        self.render_mode = render_mode
        self.action_space = action_space()
        self.observation_space = observation_space(self.config)
        self.sim = BatchDrillingSim(self.config, 1)
        self._scenario = self.config.scenario
        self._chart = StripChart()
        self._needs_reset = True
        self.dt = self.config.control_period_s

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self._scenario = scenario_from_options(options, self._scenario)
        self.sim.reset([0], [self.np_random], self._scenario)
        res = self.sim.observe_reset()
        self._chart.clear()
        self._needs_reset = False
        info = info_scalars(res.info_table[0], res.info_keys)
        info["scenario"] = self.sim.scenario_names[0]
        return res.obs[0], info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._needs_reset:
            raise RuntimeError("DrillingEnv.step called before reset() (or after the episode ended)")
        a = check_actions(action, 1, "DrillingEnv.step", single=True)
        wob, rpm, clipped = rescale(a, self.config)
        self.sim.n_clipped += clipped
        res = self.sim.step(wob, rpm, copy=False)  # read at once below
        info = info_scalars(res.info_table[0], res.info_keys)
        info["scenario"] = self.sim.scenario_names[0]  # as in reset info: one key set (Minari)
        terminated, truncated = bool(res.terminated[0]), bool(res.truncated[0])
        self._needs_reset = terminated or truncated
        if self.render_mode is not None:
            self._chart.append(info)
        if self.render_mode == "human":
            self.render()
        return res.obs[0], float(res.reward[0]), terminated, truncated, info

    def render(self) -> Any:  # an H×W×3 uint8 frame in rgb_array mode, else None
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        if self.render_mode == "rgb_array":
            return self._chart.rgb_array()
        self._chart.show()
        return None

    def close(self) -> None:
        self._chart.close()


DrillingEnv.__doc__ = (DrillingEnv.__doc__ or "").replace("{table}", _obs_table())
