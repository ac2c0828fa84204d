"""The records of the batched env (gymnax style: the constants of a config, ``EnvParams``, and the state of each env,
``EnvState``) and the per-step output record, all numba records with named fields.

* :data:`SETTINGS_DTYPE` — one record of constants per config (:func:`make_settings`): control period, depth
  reference, observation mode, slew limits, the bit's σ and γ, the reward weights (``rewards``: the fields of
  :class:`~drill_env.envs.config.RewardWeights`), wear, constraint thresholds, economics, heave compensation, the
  observation bounds, the compiled KF's Q and R and the rig loop's constants (``loop``:
  :data:`~drill_env.rig.loop.LOOP_DTYPE`).
* :data:`ENV_STATE_DTYPE` — one record per env: the rig loop's records (``params``, ``rig``, ``rig_state``,
  ``string``, ``stats`` and its inputs, :func:`~drill_env.rig.loop.env_state_dtype`), the env's own fields
  :data:`ENV_FIELDS`, the estimator's rows ``est`` and the rig's last readings ``last_meas``.
* :data:`STEP_OUT_DTYPE` — one record per env and step: reward, the episode flags and the ``info`` record.
* :data:`LAYER_DTYPE` — the formation's layers per env, (B, n_layers) records (top, ε, μ; +inf tops as padding).
"""

from __future__ import annotations

import numpy as np

from drill_env.envs.config import REWARD_MODES, CostLimits, DrillingEnvConfig, RewardWeights
from drill_env.envs.estimator import N_EST
from drill_env.envs.info import INFO_DTYPE
from drill_env.envs.observation import N_OBS_MAX, OBSERVATION_MODES
from drill_env.rig.loop import LOOP_DTYPE, env_state_dtype, loop_settings
from drill_env.rig.params import WearParams
from drill_env.sensing.channels import N_TRUE
from drill_env.tables import dataclass_dtype, fill_from
from drill_env.units import M_PER_H

PHASE_DRILLING, PHASE_PICKUP, PHASE_SLIPS, PHASE_SLACKOFF = 0, 1, 2, 3
STRING_LUMPED, STRING_DISTRIBUTED = 0, 1  # values of SETTINGS_DTYPE.string_model


SETTINGS_DTYPE = np.dtype(
    [
        ("dt_control_s", "f8"),  # [s] control period
        ("hole_depth0_m", "f8"),  # [m] hole depth at reset (= MD_initial of eq. 35)
        ("dl_static_m", "f8"),  # [m] ΔL_static at the reference WOB (eqs. 10–13)
        ("wob_ref_n", "f8"),  # [N] the WOB inside ΔL_static
        ("obs_mode", "i8"),  # MODE_ESTIMATED | MODE_MEASURED | MODE_TRUE
        ("n_channels", "i8"),  # sensed channels C (4 surface, 7 with the downhole sub)
        (
            "retare_in_slips",
            "?",
        ),  # the driller re-zeroes the weight indicator while the string hangs in slips
        ("wob_step_n", "f8"),  # [N] setpoint slew limit per control period
        ("rpm_step", "f8"),  # [rpm] setpoint slew limit per control period
        ("contact_strength_pa", "f8"),  # [Pa] σ
        ("gamma", "f8"),  # [-] γ
        ("rewards", dataclass_dtype(RewardWeights)),  # RewardWeights, field by field
        ("torque_limit_nm", "f8"),  # [N·m]
        ("torque_trip_factor", "f8"),  # [-]
        ("wear", dataclass_dtype(WearParams)),  # WearParams, field by field
        ("costs", dataclass_dtype(CostLimits)),  # CostLimits, field by field
        ("reward_mode", "i8"),  # MODE_ROP | MODE_COST_PER_METRE
        ("rig_rate_usd_per_s", "f8"),  # DrillingEconomics in SI
        ("bit_cost_usd", "f8"),
        ("trip_speed_m_per_s", "f8"),
        ("cost_scale_usd_per_m", "f8"),
        ("stall_recovery_s", "f8"),  # [s] rig time charged per torque trip
        ("min_footage_m", "f8"),  # [m] the objective's footage floor
        ("heave_gain", "f8"),  # [-] 1 − residual of the heave compensation
        ("heave_phase_error", "f8"),  # [rad]
        ("string_model", "i8"),  # STRING_LUMPED | STRING_DISTRIBUTED
        (
            "wob_correction",
            "?",
        ),  # the autodriller's zero comes from the paper's WOB correction (drill_env.envs.wob)
        ("obs_low", "f8", (N_OBS_MAX,)),  # bounds per observation row (the first n rows of a config's layout)
        ("obs_high", "f8", (N_OBS_MAX,)),
        ("kf_q", "f8", (4, 4)),  # the compiled paper KF's Q and R (estimator "kf_paper"; zeros otherwise)
        ("kf_r", "f8", (2, 2)),
        ("loop", LOOP_DTYPE),  # the rig loop's constants (heave amplitude and frequency included)
    ],
    align=True,
)

ENV_FIELDS = [
    ("rpm_set", "f8"),  # [rpm] slew-limited RPM setpoint (the WOB setpoint is the rig's wob_setpoint_n)
    ("x0_m", "f8"),  # [m] bit position at reset
    ("block0_m", "f8"),  # [m] block position at reset
    ("md_prev_m", "f8"),  # [m] measured depth at the end of the last step
    ("wear_flat_m", "f8"),  # [m] wear-flat length l
    ("phase", "i8"),  # PHASE_*
    ("n_clipped", "i8"),  # actions clipped this episode
    ("conn_interval_s", "f8"),  # [s] 0: no connections
    ("conn_duration_s", "f8"),  # [s]
    ("duration_s", "f8"),  # [s] truncation time
    ("wear0_m", "f8"),  # [m] wear-flat length at reset
    ("md_raw_prev_m", "f8"),  # [m] uncompensated measured depth at the end of the last step
    ("hl_tare_n", "f8"),  # [N] hook load the weight indicator was zeroed on (naive surface WOB)
    ("wob_corrected_n", "f8"),  # [N] WOB from the WOB correction of the sensed hook load (eqs. 3–9)
    (
        "objective_prev_usd_per_m",
        "f8",
    ),  # [USD/m] Φ at the end of the last step (0 at reset; DrillingEconomics)
    ("wear_rate_factor", "f8"),  # [-] this episode's factor on the wear coefficient (domain randomisation; 1)
    ("est", "f8", (N_EST,)),  # the estimator's rows (drill_env.envs.estimator.ESTIMATE_FIELDS)
    (
        "last_meas",
        "f8",
        (N_TRUE,),
    ),  # the rig's step means of each channel, held through an outage (first C used)
]
ENV_DTYPE = np.dtype(
    ENV_FIELDS, align=True
)  # the env's own fields (ENV_STATE_DTYPE holds them at its top level)
ENV_STATE_DTYPE = env_state_dtype(ENV_FIELDS)

STEP_OUT_DTYPE = np.dtype(
    [("reward", "f8"), ("terminated", "?"), ("truncated", "?"), ("info", INFO_DTYPE)], align=True
)

LAYER_DTYPE = np.dtype([("top_m", "f8"), ("eps_pa", "f8"), ("mu", "f8")], align=True)


def make_settings(
    cfg: DrillingEnvConfig, dl_static_m: float, obs_bounds: tuple[np.ndarray, np.ndarray], loop: np.ndarray
) -> np.ndarray:
    """The :data:`SETTINGS_DTYPE` record (length-1 array: a record scalar costs ~2 µs per call to pass to numba)."""
    rig, b = cfg.rig, cfg.model.bit
    s = np.zeros(1, SETTINGS_DTYPE)
    r = s[0]
    r["dt_control_s"] = cfg.control_period_s
    r["hole_depth0_m"], r["dl_static_m"], r["wob_ref_n"] = (
        cfg.string.bit_depth_md_m,
        dl_static_m,
        cfg.initial_wob_n,
    )
    r["obs_mode"] = OBSERVATION_MODES.index(cfg.observation)
    r["n_channels"] = cfg.sensors.n_channels
    # the driller re-zeroes the indicator while the string hangs in slips; not on the distributed string, where a
    # string hanging still in a deviated well carries static wellbore friction of unknown sign
    r["retare_in_slips"] = cfg.rig_feedback == "sensed" and cfg.string_model == "lumped"
    r["wob_step_n"] = rig.wob_rate_limit_n_per_s * cfg.control_period_s
    r["rpm_step"] = rig.rpm_rate_limit_per_s * cfg.control_period_s
    r["contact_strength_pa"], r["gamma"] = b.contact_strength_pa, b.gamma
    fill_from(r["rewards"], cfg.rewards)
    fill_from(r["wear"], rig.wear)
    fill_from(r["costs"], cfg.costs)
    r["torque_limit_nm"], r["torque_trip_factor"] = rig.torque_limit_nm, rig.torque_trip_factor
    r["reward_mode"] = REWARD_MODES.index(cfg.reward_mode)
    eco = cfg.economics
    r["rig_rate_usd_per_s"] = eco.rig_day_rate_usd / 86_400.0
    r["bit_cost_usd"] = eco.bit_cost_usd
    r["trip_speed_m_per_s"] = eco.trip_speed_m_per_h / M_PER_H
    r["cost_scale_usd_per_m"] = eco.cost_scale_usd_per_m
    r["stall_recovery_s"] = eco.stall_recovery_h * 3600.0
    r["min_footage_m"] = eco.min_footage_m
    r["string_model"] = STRING_DISTRIBUTED if cfg.string_model == "distributed" else STRING_LUMPED
    r["wob_correction"] = cfg.wob_correction
    if cfg.heave is not None:
        r["heave_gain"] = 1.0 - cfg.heave.compensation_residual
        r["heave_phase_error"] = cfg.heave.compensation_phase_error_rad
    low, high = obs_bounds
    r["obs_low"][: low.size], r["obs_high"][: high.size] = low, high
    r["loop"] = loop[0]
    return s


__all__ = [
    "ENV_DTYPE",
    "ENV_FIELDS",
    "ENV_STATE_DTYPE",
    "LAYER_DTYPE",
    "PHASE_DRILLING",
    "PHASE_PICKUP",
    "PHASE_SLACKOFF",
    "PHASE_SLIPS",
    "SETTINGS_DTYPE",
    "STEP_OUT_DTYPE",
    "STRING_DISTRIBUTED",
    "STRING_LUMPED",
    "loop_settings",
    "make_settings",
]
