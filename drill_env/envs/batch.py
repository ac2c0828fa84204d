"""Batched drilling simulator behind the Gymnasium shells (never imports gymnasium).

One :class:`BatchDrillingSim` holds B independent rigs. A control step is:
setpoints (rate-limited, :func:`drill_env.envs.step.pre_step`) → compiled rig + physics loop
(:func:`drill_env.rig.loop.control_step`, sensing each sample with :class:`drill_env.sensing.SensorBank`) → the
measurement vector, the estimator at the sensor rate and the rest (:mod:`drill_env.envs.post_step`: the paper's
compiled KF in one call by default; :mod:`drill_env.envs.estimator`) → :class:`StepResult`. The single env is the
batch of size one, so single and vector envs run the same code.

State lives in named records (:mod:`drill_env.envs.state`): ``settings`` (one SETTINGS_DTYPE record: the config's
constants), ``state`` (B ENV_STATE_DTYPE records: parameters, rig, string, step statistics, the env's own fields,
the estimator's rows), ``out`` (B STEP_OUT_DTYPE records: reward, flags, ``info``) and the layer table; the
attributes ``params``, ``rig``, ``rig_state``, ``stats``, ``env``, ``est`` are named views of ``state``.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

from drill_env.envs import step as _step
from drill_env.envs.batch_reset import reset_env, sensor_reset
from drill_env.envs.config import TD_SENSED_MAX_PERIOD_S, DrillingEnvConfig, Scenario, get_scenario
from drill_env.envs.distributed import DistributedString
from drill_env.envs.estimator import EnvMeasurements, PaperKF, env_sensor_spec, make_estimator
from drill_env.envs.info import INFO_DTYPE, info_keys
from drill_env.envs.observation import obs_bounds
from drill_env.envs.post_step import POST_STEPS
from drill_env.envs.reset_step import reset_outputs
from drill_env.envs.spaces import info_arrays
from drill_env.envs.state import ENV_STATE_DTYPE, LAYER_DTYPE, STEP_OUT_DTYPE, make_settings
from drill_env.envs.wob import step_mean_hookload
from drill_env.physics.formation import Formation
from drill_env.physics.lumped import LumpedState, check_dt, pack_params
from drill_env.physics.lumped_state import N_CELLS_DEFAULT
from drill_env.physics.static_elongation import ThermalProfile, static_elongation
from drill_env.rig import loop
from drill_env.rig.params import pack_rig
from drill_env.sensing import DOWNHOLE_CHANNEL_NAMES, SURFACE_CHANNEL_NAMES, SensorBank
from drill_env.sensing.channels import CH, N_TRUE
from drill_env.units import RPM

MAX_LAYERS = (
    12  # columns of the layer table at first (widened for longer formations) and of random formations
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


def _static_elongation_m(cfg: DrillingEnvConfig, dist: DistributedString | None) -> float:
    """ΔL_static at the reference WOB (eqs. 10–13): in the well (torque & drag, no thermal term: the distributed
    string's physics has none) or of the reference string with a 30 K/km geotherm."""
    if dist is not None:
        ws = cfg.well_string
        return static_elongation(
            ws, trajectory=ws.well_trajectory(), wob_n=cfg.initial_wob_n,
            mud_density_kg_per_m3=cfg.mud_density_kg_per_m3, friction_factor=dist.indicator.friction_factor,
            delta_p_inner_pa=0.0, delta_p_outer_pa=0.0, thermal=ThermalProfile.none(), bit_md_m=ws.bit_depth_md_m,
        ).total  # fmt: skip
    return static_elongation(
        cfg.string, wob_n=cfg.initial_wob_n, mud_density_kg_per_m3=cfg.mud_density_kg_per_m3,
        delta_p_inner_pa=0.0, delta_p_outer_pa=0.0, thermal=ThermalProfile.linear(36.0),
    ).total  # fmt: skip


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


class _StateView:
    """A named view of one field of a :class:`BatchDrillingSim`'s per-env records ``S`` (``sim.rig`` is
    ``sim.S["rig"]``); a ``writable`` one also takes an assignment into the field (``sim.n_clipped += c``)."""

    def __init__(self, key: str, doc: str, writable: bool = False) -> None:
        self.key, self.writable, self.__doc__ = key, writable, doc

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    def __get__(self, obj: Any, owner: type | None = None) -> np.ndarray:
        if obj is None:
            return self  # type: ignore[return-value]  # the class attribute: the descriptor itself
        return obj.S[self.key]

    def __set__(self, obj: Any, value: np.ndarray) -> None:
        if not self.writable:
            raise AttributeError(f"property {self.name!r} of {type(obj).__name__!r} object has no setter")
        obj.S[self.key] = value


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
        self.samples, self.substeps = cfg.samples_per_step, cfg.substeps_per_sample
        self.sensor_dt = cfg.sensors.sample_period_s
        self.estimator = make_estimator(cfg.estimator, n_envs, self.sensor_dt, cfg.kf_q, cfg.kf_r)
        self.bank = SensorBank(cfg.sensors, n_envs)
        self.n_ch = self.bank.n_channels
        self._check_channels(self.bank.channel_names)
        self.pump_m3_per_s = np.zeros(n_envs)  # [m³/s] each env's scenario pump rate while drilling
        self.ad_sensed = cfg.rig_feedback == "sensed"
        self.td_sensed = self.ad_sensed and cfg.sensors.sample_period_s <= TD_SENSED_MAX_PERIOD_S
        self._control_step = loop.control_step_for(self.bank.all_fast, self.num_threads > 1)
        self.wob_ref = cfg.initial_wob_n
        self.dl_static_m = _static_elongation_m(cfg, self.dist if self.distributed else None)
        self.hole_depth0_m = cfg.string.bit_depth_md_m
        hv = cfg.heave
        loop_rec = loop.loop_settings(
            float(cfg.dt_phys_s), int(self.substeps), int(self.samples),
            float(cfg.rig.top_drive.speed_rate_limit_rad_per_s2), self.ad_sensed, self.td_sensed,
            0.0 if hv is None else hv.amplitude_m, 0.0 if hv is None else hv.omega_rad_per_s,
            float(self.bank.sample_period_s),
        )  # fmt: skip
        low, high = obs_bounds(cfg)
        self.settings = make_settings(cfg, self.dl_static_m, (low, high), loop_rec)
        if isinstance(self.estimator, PaperKF):  # its Q and R live in the settings record (one copy)
            kf = self.estimator
            self.settings["kf_q"][0], self.settings["kf_r"][0] = kf.Q, kf.R
            kf.Q, kf.R = self.settings["kf_q"][0], self.settings["kf_r"][0]
        self.loop_settings = self.settings["loop"]  # (1,) LOOP_DTYPE view
        self.S = np.zeros(n, ENV_STATE_DTYPE)  # the per-env records (gymnax's EnvState)
        self.S["params"] = pack_params(model)
        self.rig_nominal = pack_rig(cfg.rig)
        self.rig_randomized = False  # a reset has drawn the rig's parameters (DomainRandomization)
        self.S["rig"] = self.rig_nominal
        self.state = LumpedState(self.S["string"], np.zeros((n, N_CELLS_DEFAULT)))
        self.layer_table = np.zeros((n, MAX_LAYERS), LAYER_DTYPE)
        self.layer_table["top_m"] = np.inf  # formation layers per env (top, ε, μ), padded with +inf tops
        self.scenario_names: list[str] = [""] * n
        self.formations: list[Formation | None] = [None] * n
        self.true_buf = np.zeros((n, self.samples, N_TRUE))
        self.meas_buf = np.zeros((n, self.samples, self.n_ch))
        self.y_buf = np.zeros((n, self.samples, 2))
        self.obs_buf = np.zeros((n, low.size))
        self.out = np.zeros(n, STEP_OUT_DTYPE)
        self.info_keys = info_keys(self.n_ch > len(SURFACE_CHANNEL_NAMES))
        self.sensor_spec = env_sensor_spec(self)
        # an observer that cannot serve the sensors fails here, at gym.make
        self.estimator.bind(self.sensor_spec)
        self.measurements = (
            None if isinstance(self.estimator, PaperKF) else EnvMeasurements(n, self.samples, self.n_ch)
        )

    @staticmethod
    def _check_channels(names: tuple[str, ...]) -> None:
        n_s = len(SURFACE_CHANNEL_NAMES)
        if names[:n_s] != SURFACE_CHANNEL_NAMES or (
            len(names) > n_s and names[n_s:] != DOWNHOLE_CHANNEL_NAMES
        ):
            raise ValueError(
                f"DrillingEnvConfig.sensors must report the channels {SURFACE_CHANNEL_NAMES} (then optionally "
                f"{DOWNHOLE_CHANNEL_NAMES}) in this order, got {names}"
            )

    # ------------------------------------------------------------------ named views
    params = _StateView(
        "params",
        "PARAM_DTYPE records of the lumped string (the estimator's view of the distributed one), a view.",
    )
    rig = _StateView("rig", "RIG_DTYPE records, a view.")
    rig_state = _StateView(
        "rig_state", "RIG_STATE_DTYPE records (the rig's state and commands), a writable view."
    )
    stats = _StateView("stats", "STATS_DTYPE records of the last step, a view.")
    est = _StateView(
        "est", "The estimator's rows (B, 5) (drill_env.envs.estimator.ESTIMATE_FIELDS), a writable view."
    )
    rpm_set = _StateView("rpm_set", "Slew-limited RPM setpoints [rpm], a writable view.")
    n_clipped = _StateView(
        "n_clipped", "Actions clipped this episode, per env (a writable view).", writable=True
    )
    time_s = _StateView("time_s", "Time since reset [s] per env (a view).")
    duration = _StateView("duration_s", "Episode duration [s] per env (a view).")
    wear_flat = _StateView("wear_flat_m", "Wear-flat length l [m] per env (a writable view).")

    @property
    def env(self) -> np.ndarray:
        """The per-env records (their env fields ``time_s``, ``wear_flat_m``, … and the rest), a writable view."""
        return self.S

    @property
    def last_meas(self) -> np.ndarray:
        """The rig's last step means (B, C) of each sensed channel, a writable view."""
        return self.S["last_meas"][:, : self.n_ch]

    @property
    def layers(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The layer table as (tops [m], ε [Pa], μ) arrays (B, n_layers), views (tops padded with +inf)."""
        t = self.layer_table
        return t["top_m"], t["eps_pa"], t["mu"]

    @property
    def info_buf(self) -> np.ndarray:
        """The last step's INFO_DTYPE records, a view."""
        return self.out["info"]

    @property
    def wob_set(self) -> np.ndarray:
        """Slew-limited WOB setpoints [N] (the autodriller's command), a writable view."""
        return self.S["rig_state"]["wob_setpoint_n"]

    # ------------------------------------------------------------------ reset
    def reset(
        self, env_ids: np.ndarray | list[int], rngs: list[np.random.Generator], scenario: str | Scenario
    ) -> None:
        """Reset the given envs. ``rngs[j]`` is env ``env_ids[j]``'s generator; child generators are spawned from
        it for the formation, the disturbances and the sensor noise."""
        sc = get_scenario(scenario)
        self.config.check_scenario(sc)
        ids = np.asarray(env_ids, dtype=np.int64)
        sensor_rngs, draws = [], []
        for j, i in enumerate(ids):
            rng_form, rng_dist, rng_sens = rngs[j].spawn(3)
            sensor_rngs.append(rng_sens)
            draws.append(reset_env(self, int(i), sc, rng_form, rng_dist))
            self.pump_m3_per_s[i] = sc.pump_rate_m3_per_s
        true0 = np.empty((ids.size, N_TRUE))
        if self.distributed:
            self.dist.true_now(self.S, ids, true0)
        else:
            loop.true_now(self.S, ids, true0)
        if (
            self.config.heave is not None
        ):  # the block-position sensor moves with the vessel (drill_env.rig.heave)
            true0[:, CH.block_position_m] += self.config.heave.amplitude_m * np.sin(
                self.S["heave_phase"][ids]
            )
        self.estimator.reset(ids, self.est)
        sensor_reset(self, ids, sensor_rngs, true0[:, : self.n_ch], draws)

    def observe_reset(self, env_ids: np.ndarray | list[int] | None = None) -> StepResult:
        """Observation and ``info`` right after :meth:`reset` for ``env_ids`` (default all), without stepping."""
        ids = np.arange(self.n) if env_ids is None else np.asarray(env_ids, dtype=np.int64)
        k = ids.size
        obs = np.zeros((k, self.obs_buf.shape[1]))
        out = np.zeros(k, STEP_OUT_DTYPE)
        true_buf = np.empty((k, N_TRUE))
        if self.distributed:
            self.dist.true_now(self.S, ids, true_buf)
        reset_outputs(self.settings, self.S, self.layer_table, ids, true_buf, obs, out)
        zeros = np.zeros(k, dtype=bool)
        return StepResult(
            obs.astype(np.float32), np.zeros(k), zeros, zeros.copy(), out["info"], self.info_keys
        )

    # ------------------------------------------------------------------ step
    def step(self, wob_target_n: np.ndarray, rpm_target: np.ndarray, *, copy: bool = True) -> StepResult:
        """One control step of every env: setpoints [N], [rpm] (B,) → :class:`StepResult`.

        ``copy=False`` returns the sim's own reward, flag and info buffers (overwritten by the next step): for a
        caller that reads them at once (the single env)."""
        c, S = self.settings, self.S
        _step.pre_step(
            c, S, self.layer_table, np.ascontiguousarray(wob_target_n, dtype=np.float64),
            np.ascontiguousarray(rpm_target, dtype=np.float64),
        )  # fmt: skip
        if self.num_threads > 1:
            numba.set_num_threads(self.num_threads)
        if self.distributed:  # its loop senses from draws made before it
            sensors, plan = self.bank.begin(self.samples)
            self.dist.advance(
                self.loop_settings, S, self.true_buf, sensors, self.meas_buf, self.num_threads > 1
            )
        else:  # each string draws its sensor noise at the start of its (parallel) body in the loop
            sensors, plan = self.bank.begin_deferred(self.samples)
            self._control_step(
                self.loop_settings, S, self.state.surf, self.true_buf, self.meas_buf, sensors, plan
            )
        self.bank.end(sensors, plan)
        meas = self.meas_buf
        if self.distributed:  # the rig's WOB indicator on this step's sensed hook load (drill_env.envs.wob)
            hl = np.empty(self.n)
            step_mean_hookload(meas, CH.hookload_n, S["last_meas"], hl)
            self._correct_wob(np.arange(self.n), hl, S["stats"]["v_top_mean"])
        kf = self.estimator
        if isinstance(kf, PaperKF):  # the default: measurement, KF and the rest in one compiled call
            POST_STEPS[self.num_threads > 1](
                c, S, meas, kf.x, kf.P, self.y_buf, self.layer_table, self.obs_buf, self.out, self.num_threads
            )
        else:
            _step.measure_step(c, S, meas, self.y_buf)
            assert self.measurements is not None
            kf.run(self.y_buf, self.est, self.measurements.fill(self, meas, self.y_buf))
            _step.finish_step(c, S, meas, self.y_buf, self.layer_table, self.obs_buf, self.out)
        out = self.out if not copy else self.out.copy()
        return StepResult(
            self.obs_buf.astype(np.float32), out["reward"], out["terminated"], out["truncated"], out["info"],
            self.info_keys,
        )  # fmt: skip

    def _correct_wob(self, ids: np.ndarray, hookload_n: np.ndarray, block_speed_m_per_s: np.ndarray) -> None:
        """The paper's WOB correction of the sensed hook load for the envs ``ids`` (into ``wob_corrected_n``); with
        ``wob_correction`` the autodriller's zero for the next step follows it while drilling."""
        S = self.S
        drilling = S["phase"][ids] == _step.PHASE_DRILLING
        q = self.dist.pump_drilling[ids] * drilling
        w = self.dist.indicator.corrected_wob_n(hookload_n, block_speed_m_per_s, S["rpm_set"][ids] * RPM, q)
        S["wob_corrected_n"][ids] = w
        if self.config.wob_correction:
            ok = drilling & np.isfinite(w)
            S["rig_state"]["hookload_ref_n"][ids[ok]] = (w + hookload_n)[ok]

    def __getstate__(self) -> dict[str, Any]:
        return self.__dict__.copy()


__all__ = ["INFO_DTYPE", "MAX_LAYERS", "BatchDrillingSim", "StepResult", "resolve_num_threads"]
