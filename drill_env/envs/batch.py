"""Batched drilling simulator behind the Gymnasium shells (never imports gymnasium).

One :class:`BatchDrillingSim` holds B independent rigs. A control step is:
setpoints (rate-limited) → compiled rig + physics loop (:func:`drill_env.rig.loop.control_step`) → sensors
(:class:`drill_env.sensing.SensorBank`) → the measurement vector (:func:`drill_env.envs.step.measure_step`) → the
estimator at the sensor rate (:mod:`drill_env.envs.estimator`: the paper's compiled KF by default) →
:func:`drill_env.envs.step.finish_step` (wear, observation, reward terms, episode end and the ``info`` records).
The single env is the batch of size one, so single and vector envs run the same code.

State lives in named record arrays: ``params`` (PARAM_DTYPE), ``state`` (:class:`LumpedState`), ``rig`` and
``rig_state`` (RIG_DTYPE, RIG_STATE_DTYPE), ``env`` (ENV_DTYPE), ``stats`` (STATS_DTYPE) and ``info`` (INFO_DTYPE);
the estimator's rows ``est`` (B, 5) and its own state (``estimator.x``, ``estimator.P`` for the paper's KF).
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from drill_env.envs import step as _step
from drill_env.envs.config import (
    REWARD_MODES,
    TD_SENSED_MAX_PERIOD_S,
    DrillingEnvConfig,
    Scenario,
    get_scenario,
)
from drill_env.envs.distributed import DistributedString
from drill_env.envs.estimator import N_EST, PaperKF, make_estimator
from drill_env.envs.info import INFO_DTYPE, info_keys
from drill_env.envs.observation import OBSERVATION_MODES, obs_bounds
from drill_env.envs.spaces import info_arrays
from drill_env.envs.wob import step_mean_hookload
from drill_env.physics.formation import Formation
from drill_env.physics.lumped import LumpedState, check_dt, pack_params, set_steady_state
from drill_env.physics.static_elongation import ThermalProfile, static_elongation
from drill_env.rig import loop
from drill_env.rig.params import pack_rig
from drill_env.sensing import DOWNHOLE_CHANNEL_NAMES, SURFACE_CHANNEL_NAMES, SensorBank
from drill_env.units import M_PER_H, RPM

MAX_LAYERS = (
    12  # columns of the layer tables at first (widened for longer formations) and of random formations
)


class StepResult:
    """Arrays of one batched control step (length B); ``info`` is built from the info records on first access
    (the single env reads the records directly)."""

    __slots__ = ("_info", "info_keys", "info_table", "obs", "reward", "terminated", "truncated")

    def __init__(
        self,
        obs: np.ndarray,
        reward: np.ndarray,
        terminated: np.ndarray,
        truncated: np.ndarray,
        info_table: np.ndarray,
        info_keys: tuple[str, ...],
    ) -> None:
        self.obs = obs  # (B, N_OBS) float32
        self.reward = reward
        self.terminated = terminated
        self.truncated = truncated
        self._info: dict[str, np.ndarray] | None = None
        self.info_table = info_table  # (B,) INFO_DTYPE records
        self.info_keys = info_keys

    @property
    def info(self) -> dict[str, np.ndarray]:
        if self._info is None:
            self._info = info_arrays(self.info_table, self.info_keys)
        return self._info


def _settings(cfg: DrillingEnvConfig, dl_static_m: float, sensor_dt_s: float) -> np.ndarray:
    """The SETTINGS_DTYPE record (length-1 array) of a config."""
    rw, wear, rig, b = cfg.rewards, cfg.rig.wear, cfg.rig, cfg.model.bit
    s = np.zeros(1, _step.SETTINGS_DTYPE)
    s["dt_control_s"], s["sensor_dt_s"] = cfg.control_period_s, sensor_dt_s
    s["hole_depth0_m"], s["dl_static_m"], s["wob_ref_n"] = (
        cfg.string.bit_depth_md_m,
        dl_static_m,
        cfg.initial_wob_n,
    )
    s["obs_mode"] = OBSERVATION_MODES.index(cfg.observation)
    # the driller re-zeroes the indicator while the string hangs in slips; not on the distributed string, where a
    # string hanging still in a deviated well carries static wellbore friction of unknown sign
    s["retare_in_slips"] = cfg.rig_feedback == "sensed" and cfg.string_model == "lumped"
    s["wob_step_n"] = rig.wob_rate_limit_n_per_s * cfg.control_period_s
    s["rpm_step"] = rig.rpm_rate_limit_per_s * cfg.control_period_s
    s["contact_strength_pa"], s["gamma"] = b.contact_strength_pa, b.gamma
    s["w_rop"], s["rop_scale_m_per_h"] = rw.rop, rw.rop_scale_m_per_h
    s["w_vibration"], s["w_torque"], s["w_bounce"], s["ssi_cap"] = (
        rw.vibration,
        rw.torque,
        rw.bounce,
        rw.ssi_cap,
    )
    s["torque_limit_nm"], s["torque_trip_factor"] = rig.torque_limit_nm, rig.torque_trip_factor
    s["wear_coeff"], s["wear_critical_speed"] = wear.wear_coeff_m_per_n_m, wear.critical_speed_m_per_s
    s["max_wear_flat_m"] = wear.max_wear_flat_m
    s["cost_ssi_threshold"] = cfg.costs.stick_slip_index
    s["cost_off_bottom_fraction"] = cfg.costs.off_bottom_fraction
    s["reward_mode"] = REWARD_MODES.index(cfg.reward_mode)
    eco = cfg.economics
    s["rig_rate_usd_per_s"] = eco.rig_day_rate_usd / 86_400.0
    s["bit_cost_usd"] = eco.bit_cost_usd
    s["trip_speed_m_per_s"] = eco.trip_speed_m_per_h / M_PER_H
    s["cost_scale_usd_per_m"] = eco.cost_scale_usd_per_m
    s["string_model"] = _step.STRING_DISTRIBUTED if cfg.string_model == "distributed" else _step.STRING_LUMPED
    s["wob_correction"] = cfg.wob_correction
    if cfg.heave is not None:
        hv = cfg.heave
        s["heave_amplitude_m"], s["heave_omega"] = hv.amplitude_m, hv.omega_rad_per_s
        s["heave_gain"], s["heave_phase_error"] = (
            1.0 - hv.compensation_residual,
            hv.compensation_phase_error_rad,
        )
    return s


def resolve_num_threads(num_threads: int | str | None, max_threads: int) -> int:
    """The thread count of ``num_threads`` (an integer ≥ 1, capped at ``max_threads``; ``"auto"`` or None: all)."""
    if num_threads is None or num_threads == "auto":
        return max_threads
    if not (
        isinstance(num_threads, (int, np.integer)) and not isinstance(num_threads, bool) and num_threads >= 1
    ):
        raise ValueError(
            f"num_threads must be an integer in [1, {max_threads}], 'auto' or None, got {num_threads!r}"
        )
    return min(max_threads, int(num_threads))


class BatchDrillingSim:
    """B rigs stepping together. ``reset(env_ids, rngs, scenario)`` then ``step(wob_setpoint_n, rpm_setpoint)``.

    ``num_threads``: cores the rig + physics loop spreads the strings over (numba threads). The default, 1, is
    never slower than one core, also on a shared or loaded machine, where numba's OpenMP threads waiting for a core
    that another job holds make a threaded step several times slower; ``"auto"`` (or None) uses all of numba's
    threads (``NUMBA_NUM_THREADS``, by default the machine's cores: 1.9× on 2 idle cores, docs/scaling.md); an
    integer caps it. Results do not depend on it.
    """

    def __init__(self, config: DrillingEnvConfig, n_envs: int, num_threads: int | str | None = 1) -> None:
        if not (isinstance(n_envs, int) and n_envs >= 1):
            raise ValueError(f"n_envs must be an integer >= 1, got {n_envs!r}")
        max_threads = int(numba.config.NUMBA_NUM_THREADS)  # type: ignore[attr-defined]
        self.num_threads = min(n_envs, resolve_num_threads(num_threads, max_threads))
        self.config = cfg = config
        self.n = n = n_envs
        self.distributed = cfg.string_model == "distributed"
        model = cfg.model
        if self.distributed:  # the distributed string of cfg.well_string; the estimator's lumped view of it
            self.dist = DistributedString(cfg, n)
            model = self.dist.lumped
        else:
            check_dt(cfg.dt_phys_s, cfg.model, 120e6, 4.0 * cfg.rig.rpm_range[1] * RPM)
        self.samples = cfg.samples_per_step
        self.substeps = cfg.substeps_per_sample
        self.sensor_dt = cfg.sensors.sample_period_s
        self.estimator = make_estimator(cfg.estimator, n_envs, self.sensor_dt, cfg.kf_q, cfg.kf_r)
        self.est = np.zeros((n_envs, N_EST))  # the estimator's rows (ESTIMATE_FIELDS) per env
        self.bank = SensorBank(cfg.sensors, n_envs)
        self.ad_sensed = cfg.rig_feedback == "sensed"
        self.td_sensed = self.ad_sensed and cfg.sensors.sample_period_s <= TD_SENSED_MAX_PERIOD_S
        self.meas_buf = np.zeros((n_envs, cfg.samples_per_step, self.bank.n_channels))
        self._control_step = loop.control_step_for(self.bank.all_fast, self.num_threads > 1)
        hv = cfg.heave
        self.loop_settings = loop.LoopSettings(
            float(cfg.dt_phys_s), int(self.substeps), int(self.samples),
            float(cfg.rig.top_drive.speed_rate_limit_rad_per_s2), self.ad_sensed, self.td_sensed,
            0.0 if hv is None else hv.amplitude_m, 0.0 if hv is None else hv.omega_rad_per_s,
            float(self.bank.sample_period_s),
        )  # fmt: skip
        self.n_ch = self.bank.n_channels
        names = self.bank.channel_names
        if names[:4] != SURFACE_CHANNEL_NAMES or (len(names) > 4 and names[4:] != DOWNHOLE_CHANNEL_NAMES):
            raise ValueError(
                f"DrillingEnvConfig.sensors must report the channels {SURFACE_CHANNEL_NAMES} (then optionally "
                f"{DOWNHOLE_CHANNEL_NAMES}) in this order, got {names}"
            )
        self.wob_ref = cfg.initial_wob_n
        if (
            self.distributed
        ):  # eqs. 10–13 in the well (torque & drag), as the string's physics has no thermal term
            ws = cfg.well_string
            self.dl_static_m = static_elongation(
                ws, trajectory=ws.well_trajectory(), wob_n=self.wob_ref, mud_density_kg_per_m3=cfg.mud_density_kg_per_m3,
                friction_factor=self.dist.indicator.friction_factor, delta_p_inner_pa=0.0, delta_p_outer_pa=0.0,
                thermal=ThermalProfile.none(), bit_md_m=ws.bit_depth_md_m,
            ).total  # fmt: skip
        else:
            self.dl_static_m = static_elongation(
                cfg.string,
                wob_n=self.wob_ref,
                mud_density_kg_per_m3=cfg.mud_density_kg_per_m3,
                delta_p_inner_pa=0.0,
                delta_p_outer_pa=0.0,
                thermal=ThermalProfile.linear(36.0),  # 30 K/km geotherm over the 1200 m reference string
            ).total
        self.hole_depth0_m = cfg.string.bit_depth_md_m
        self.settings = _settings(cfg, self.dl_static_m, self.sensor_dt)
        self.state = LumpedState.zeros(n)
        self.params = np.repeat(pack_params(model)[None], n, 0)
        self.rig = np.repeat(pack_rig(cfg.rig)[None], n, 0)
        self.rig_state = np.zeros(n, loop.RIG_STATE_DTYPE)
        self.env = np.zeros(n, _step.ENV_DTYPE)
        self.stats = np.zeros(n, loop.STATS_DTYPE)
        self.true_buf = np.zeros((n, self.samples, loop.N_TRUE))
        # formation layers (tops, ε, μ), padded with +inf tops
        self.layers = (np.full((n, MAX_LAYERS), np.inf), np.zeros((n, MAX_LAYERS)), np.zeros((n, MAX_LAYERS)))
        self.last_meas = np.zeros((n, self.n_ch))
        self.scenario_names: list[str] = [""] * n
        self.formations: list[Formation | None] = [None] * n
        self.y_buf = np.zeros((n, self.samples, 2))
        low, high = obs_bounds(cfg)
        self.obs_low, self.obs_high = low.astype(np.float64), high.astype(np.float64)
        self.obs_buf = np.zeros((n, low.size))
        self.reward_buf = np.zeros(n)
        self.term_buf = np.zeros(n, dtype=np.bool_)
        self.trunc_buf = np.zeros(n, dtype=np.bool_)
        self.info_buf = np.zeros(n, INFO_DTYPE)
        self.info_keys = info_keys(self.n_ch > len(SURFACE_CHANNEL_NAMES))

    # ------------------------------------------------------------------ named views
    @property
    def wob_set(self) -> np.ndarray:
        """Slew-limited WOB setpoints [N] (the autodriller's command), a writable view."""
        return self.rig_state["wob_setpoint_n"]

    @property
    def rpm_set(self) -> np.ndarray:
        """Slew-limited RPM setpoints [rpm], a writable view."""
        return self.env["rpm_set"]

    @property
    def n_clipped(self) -> np.ndarray:
        """Actions clipped this episode, per env (a writable view)."""
        return self.env["n_clipped"]

    @n_clipped.setter
    def n_clipped(self, value: np.ndarray) -> None:
        self.env["n_clipped"] = value

    @property
    def time_s(self) -> np.ndarray:
        """Time since reset [s] per env (a view)."""
        return self.env["time_s"]

    @property
    def duration(self) -> np.ndarray:
        """Episode duration [s] per env (a view)."""
        return self.env["duration_s"]

    @property
    def wear_flat(self) -> np.ndarray:
        """Wear-flat length l [m] per env (a writable view)."""
        return self.env["wear_flat_m"]

    # ------------------------------------------------------------------ reset
    def reset(
        self, env_ids: np.ndarray | list[int], rngs: list[np.random.Generator], scenario: str | Scenario
    ) -> None:
        """Reset the given envs. ``rngs[j]`` is env ``env_ids[j]``'s generator; child generators are spawned from
        it for the formation, the disturbances and the sensor noise."""
        cfg = self.config
        sc = get_scenario(scenario)
        cfg.check_scenario(sc)
        ids = np.asarray(env_ids, dtype=np.int64)
        sensor_rngs = []
        noise_scale = np.ones(ids.size)
        tops, eps_l, mu_l = self.layers
        for j, i in enumerate(ids):
            rng_form, rng_dist, rng_sens = rngs[j].spawn(3)
            sensor_rngs.append(rng_sens)
            form = sc.formation if sc.formation is not None and not sc.randomize else None
            if form is None:
                form = Formation.random(rng_form, n_layers=(2, min(6, MAX_LAYERS)))
            wear0 = sc.initial_wear_flat_m
            self.env[i]["heave_phase"] = (
                0.0 if cfg.heave is None else float(rng_dist.uniform(0.0, 2.0 * math.pi))
            )
            if sc.randomize:
                wear0 *= float(rng_dist.uniform(0.8, 2.0))
                noise_scale[j] = float(rng_dist.uniform(0.5, 2.0))
            self.formations[i] = form
            self.scenario_names[i] = sc.name
            k = len(form.layers)
            if k > tops.shape[1]:  # a long formation (e.g. calibrated on a log): widen the layer tables
                pad = k - tops.shape[1]
                self.layers = (
                    np.pad(tops, ((0, 0), (0, pad)), constant_values=np.inf),
                    np.pad(eps_l, ((0, 0), (0, pad))),
                    np.pad(mu_l, ((0, 0), (0, pad))),
                )
                tops, eps_l, mu_l = self.layers
            tops[i] = np.inf
            tops[i, :k] = form.tops_m
            eps_l[i, :k] = [ly.rock_energy_pa for ly in form.layers]
            mu_l[i, :k] = [ly.friction_mu for ly in form.layers]
            e = self.env[i]
            e["wear_flat_m"] = e["wear0_m"] = wear0
            e["conn_interval_s"], e["conn_duration_s"] = sc.connection_interval_s, sc.connection_duration_s
            e["duration_s"] = sc.duration_s
            e["x0_m"] = self.state.x[i]  # the bit friction below is evaluated at depth 0 of the new formation
            _step.refresh_bit(
                self.settings, self.env, self.params, self.state.rec, self.layers, ids[j : j + 1]
            )
            eps0 = float(eps_l[i, 0])
            om0 = cfg.initial_rpm * RPM
            p = self.params[i]
            d0 = max(cfg.initial_wob_n - float(p["wf"]), 0.0) / (p["zeta"] * eps0 * p["radius"])
            v0 = om0 * d0 / (2.0 * math.pi)
            g = self.rig_state[i]
            if self.distributed:
                q = sc.pump_rate_m3_per_s
                ss = self.dist.reset_string(int(i), p, self.state.rec[i], v0=v0, om0=om0, eps0=eps0, pump=q)
                g["om_top"], g["td_integral"], g["v_top"], g["ad_integral"] = (
                    om0,
                    ss["surface_torque_nm"],
                    v0,
                    v0,
                )
                g["hookload_filtered"], g["om_cmd"] = ss["hookload_n"], om0
                g["hookload_ref_n"] = self.dist.free_rotating_hookload_n(om0, q)  # the naive indicator's zero
            else:
                ss = set_steady_state(
                    self.state, int(i), p, top_speed_m_per_s=v0, rotary_speed_rad_per_s=om0, rock_energy_pa=eps0,
                    axial_kick_m=1e-6,
                )  # fmt: skip
                g["om_top"], g["td_integral"], g["v_top"], g["ad_integral"] = om0, ss["tob_nm"], v0, v0
                g["hookload_filtered"], g["om_cmd"] = p["ws"] - ss["wob_n"], om0
                g["hookload_ref_n"] = p["ws"]
            g["wob_setpoint_n"], g["om_setpoint"], g["v_override"] = cfg.initial_wob_n, om0, np.nan
            e["rpm_set"] = cfg.initial_rpm
            e["time_s"] = 0.0
            e["x0_m"] = self.state.x[i]
            e["block0_m"] = self.state.u_top[i]
            e["md_prev_m"] = e["md_raw_prev_m"] = self.hole_depth0_m - self.dl_static_m
            e["n_clipped"] = 0
            e["phase"] = _step.PHASE_DRILLING
        true0 = np.empty((ids.size, loop.N_TRUE))
        if self.distributed:
            self.dist.true_now(self.rig_state, ids, true0)
        else:
            loop.true_now(self.params, self.state.rec, self.rig_state, ids, true0)
        if cfg.heave is not None:  # the block-position sensor moves with the vessel (drill_env.rig.heave)
            true0[:, loop.T_BLOCK] += cfg.heave.amplitude_m * np.sin(self.env["heave_phase"][ids])
        self.estimator.reset(ids, self.est)
        init_true = true0[:, : self.n_ch]
        self.bank.reset(sensor_rngs, init_true, env_ids=ids, noise_scale=noise_scale)
        self.last_meas[ids] = init_true
        g = self.rig_state
        reported = self.bank.last_reported(ids)
        g["hookload_sensed_n"][ids] = reported[:, loop.T_HOOKLOAD]
        g["om_top_sensed"][ids] = reported[:, loop.T_TD_SPEED]
        if self.ad_sensed:  # the weight indicator was zeroed off bottom with the sensor's calibration error,
            err = self.bank.calibration_error(ids)[:, loop.T_HOOKLOAD]  # and the autodriller reads the sensor
            g["hookload_ref_n"][ids] += err
            g["hookload_filtered"][ids] = reported[:, loop.T_HOOKLOAD]
        self.env["hl_tare_n"][ids] = g["hookload_ref_n"][ids]
        if self.distributed:
            self._correct_wob(ids, reported[:, loop.T_HOOKLOAD], g["v_top"][ids])

    def observe_reset(self, env_ids: np.ndarray | list[int] | None = None) -> StepResult:
        """Observation and ``info`` right after :meth:`reset` for ``env_ids`` (default all), without stepping."""
        ids = np.arange(self.n) if env_ids is None else np.asarray(env_ids, dtype=np.int64)
        k = ids.size
        obs = np.zeros((k, self.obs_low.size))
        info = np.zeros(k, INFO_DTYPE)
        true_buf = np.empty((k, loop.N_TRUE))
        if self.distributed:
            self.dist.true_now(self.rig_state, ids, true_buf)
        _step.reset_outputs(
            self.settings, self.env, self.rig_state, self.params, self.state.rec, self.stats, self.est,
            self.last_meas, self.layers, ids, true_buf, self.obs_low, self.obs_high,
            obs, info,
        )  # fmt: skip
        zeros = np.zeros(k, dtype=bool)
        return StepResult(obs.astype(np.float32), np.zeros(k), zeros, zeros.copy(), info, self.info_keys)

    # ------------------------------------------------------------------ step
    def step(self, wob_target_n: np.ndarray, rpm_target: np.ndarray, *, copy: bool = True) -> StepResult:
        """One control step of every env: setpoints [N], [rpm] (B,) → :class:`StepResult`.

        ``copy=False`` returns the sim's own reward, flag and info buffers (overwritten by the next step): for a
        caller that reads them at once (the single env)."""
        st = self.state
        c = self.settings
        _step.pre_step(
            c, self.env, self.rig_state, self.params, st.rec, self.layers,
            np.ascontiguousarray(wob_target_n, dtype=np.float64), np.ascontiguousarray(rpm_target, dtype=np.float64),
        )  # fmt: skip
        if self.distributed:  # its loop senses from draws made before it
            sensors, counts = self.bank.begin(self.samples)
            plan = None
        else:  # each string draws its sensor noise at the start of its (parallel) body in the loop
            sensors, counts, plan = self.bank.begin_deferred(self.samples)
        args = (
            self.loop_settings, self.params, self.rig, self.rig_state, st.rec, st.surf, self.env["eps_pa"],
            self.true_buf, self.stats, sensors, self.meas_buf, self.env["time_s"], self.env["heave_phase"], plan,
        )  # fmt: skip
        if self.num_threads > 1:
            numba.set_num_threads(self.num_threads)
        if self.distributed:
            self.dist.advance(
                self.loop_settings, self.params, self.rig, self.rig_state, st.rec, self.env, self.true_buf,
                self.stats, sensors, self.meas_buf, self.num_threads > 1,
            )  # fmt: skip
        else:
            self._control_step(*args)
        self.bank.end(sensors, counts)
        meas = self.meas_buf
        if self.distributed:  # the rig's WOB indicator on this step's sensed hook load (drill_env.envs.wob)
            hl = np.empty(self.n)
            step_mean_hookload(meas, loop.T_HOOKLOAD, self.last_meas, hl)
            self._correct_wob(np.arange(self.n), hl, self.stats["v_top_mean"])
        kf = self.estimator
        if isinstance(kf, PaperKF):  # the default: measurement, KF and the rest in one compiled call
            post_args = (
                c, self.env, self.rig_state, self.params, st.rec, self.stats, meas, kf.x, kf.P, kf.Q, kf.R, self.est,
                self.y_buf, self.last_meas, self.layers, self.obs_low, self.obs_high, self.obs_buf, self.reward_buf,
                self.term_buf, self.trunc_buf, self.info_buf,
            )  # fmt: skip
            if self.num_threads > 1:  # one chunk of envs per thread (the same numbers as the serial call)
                _step.post_step_paper_kf_parallel(*post_args, self.num_threads)
            else:
                _step.post_step_paper_kf(*post_args)
        else:
            _step.measure_step(c, self.env, self.rig_state, self.params, meas, self.y_buf)
            kf.run(self.y_buf, self.est)
            _step.finish_step(
                c, self.env, self.rig_state, self.params, st.rec, self.stats, meas, self.est, self.y_buf,
                self.last_meas, self.layers, self.obs_low, self.obs_high, self.obs_buf, self.reward_buf,
                self.term_buf, self.trunc_buf, self.info_buf,
            )  # fmt: skip
        if not copy:
            return StepResult(
                self.obs_buf.astype(np.float32), self.reward_buf, self.term_buf, self.trunc_buf, self.info_buf,
                self.info_keys,
            )  # fmt: skip
        return StepResult(
            obs=self.obs_buf.astype(np.float32),
            reward=self.reward_buf.copy(),
            terminated=self.term_buf.copy(),
            truncated=self.trunc_buf.copy(),
            info_table=self.info_buf.copy(),
            info_keys=self.info_keys,
        )

    def _correct_wob(self, ids: np.ndarray, hookload_n: np.ndarray, block_speed_m_per_s: np.ndarray) -> None:
        """The paper's WOB correction of the sensed hook load for the envs ``ids`` (into ``env.wob_corrected_n``);
        with ``wob_correction`` the autodriller's zero for the next step follows it while drilling."""
        e, g = self.env, self.rig_state
        q = self.dist.pump_drilling[ids] * (e["phase"][ids] == _step.PHASE_DRILLING)
        w = self.dist.indicator.corrected_wob_n(hookload_n, block_speed_m_per_s, e["rpm_set"][ids] * RPM, q)
        e["wob_corrected_n"][ids] = w
        if self.config.wob_correction:
            drilling = (e["phase"][ids] == _step.PHASE_DRILLING) & np.isfinite(w)
            g["hookload_ref_n"][ids[drilling]] = (w + hookload_n)[drilling]

    def __getstate__(self) -> dict[str, Any]:
        return self.__dict__.copy()
