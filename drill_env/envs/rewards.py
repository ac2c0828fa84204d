"""Reward terms, the stick-slip severity and the episode-end rules of one control step, compiled.

    reward = reward_rop + reward_vibration + reward_torque + reward_bounce

* ``reward_rop = rop · clip(ROP_obs, ±3600 m/h) / rop_scale`` while drilling (ROP_obs from the observation source);
* ``reward_vibration = −vibration · SSI`` while drilling, SSI = (ω_max − ω_min)/(2 ω_mean) of the bit, capped;
* ``reward_torque = −torque · (T̄ − T_lim)⁺ / T_lim``;
* ``reward_bounce = −bounce · off-contact fraction`` while drilling.

Termination: the bit is worn out (wear flat ≥ max) or the step-mean torque exceeds trip factor × limit; truncation
at the scenario's duration. Changing the reward: the weights are :class:`~drill_env.envs.config.RewardWeights`;
a new term is one line in :func:`reward_terms`, one field in :data:`drill_env.envs.info.INFO_FIELDS` and its name in
:data:`REWARD_TERMS`.
"""

from __future__ import annotations

import numba as nb

from drill_env.units import M_PER_H

REWARD_TERMS = ("rop", "vibration", "torque", "bounce", "cost_per_metre")  # info["reward_<term>"]
COST_TERMS = ("stick_slip", "torque", "off_bottom")  # info["cost_<term>"], summed in info["cost"]
MODE_ROP, MODE_COST_PER_METRE = 0, 1  # reward modes (REWARD_MODES order)


@nb.njit(cache=True, inline="always")
def stick_slip_index(om_min, om_max, om_mean, cap):
    """Stick-slip severity (ω_max − ω_min)/(2 ω_mean) over the step, capped (the cap also when ω̄ ≤ 0.1 rad/s)."""
    ssi = (om_max - om_min) / (2.0 * max(om_mean, 1e-9)) if om_mean > 0.1 else cap
    return min(ssi, cap)


@nb.njit(cache=True, inline="always")
def reward_terms(cfg, rop_obs_m_per_s, ssi, tq_mean_nm, off_contact_fraction, drilling):
    """(reward_rop, reward_vibration, reward_torque, reward_bounce); ``cfg`` is the env's settings record."""
    d = 1.0 if drilling else 0.0
    lim = cfg.torque_limit_nm
    r_rop = cfg.w_rop * min(max(rop_obs_m_per_s * M_PER_H, -3600.0), 3600.0) / cfg.rop_scale_m_per_h * d
    r_vib = -cfg.w_vibration * ssi * d
    r_tq = -cfg.w_torque * max(tq_mean_nm - lim, 0.0) / lim
    r_b = -cfg.w_bounce * off_contact_fraction * d
    return r_rop, r_vib, r_tq, r_b


@nb.njit(cache=True, inline="always")
def cost_terms(cfg, ssi, tq_mean_nm, off_contact_fraction, drilling):
    """Indicators (cost_stick_slip, cost_torque, cost_off_bottom) of the constraint channel (CostLimits)."""
    c_ss = 1.0 if ssi > cfg.cost_ssi_threshold else 0.0
    c_tq = 1.0 if tq_mean_nm > cfg.torque_limit_nm else 0.0
    c_ob = 1.0 if (drilling and off_contact_fraction > cfg.cost_off_bottom_fraction) else 0.0
    return c_ss, c_tq, c_ob


@nb.njit(cache=True, inline="always")
def cost_per_metre(cfg, time_s, metres, wear_used_m, bit_depth_m, worn):
    """Drilling cost per metre so far (DrillingEconomics): (C_rig (t + t_trip) + C_bit · wear fraction) / metres."""
    t_trip = 2.0 * bit_depth_m / cfg.trip_speed_m_per_s if worn else 0.0
    cost = cfg.rig_rate_usd_per_s * (time_s + t_trip) + cfg.bit_cost_usd * wear_used_m / cfg.max_wear_flat_m
    return cost / max(metres, 0.01)


@nb.njit(cache=True, inline="always")
def episode_end(cfg, wear_flat_m, tq_mean_nm, time_s, duration_s):
    """(worn_out, torque_trip, terminated, truncated)."""
    worn = wear_flat_m >= cfg.max_wear_flat_m
    trip = tq_mean_nm > cfg.torque_trip_factor * cfg.torque_limit_nm
    terminated = worn or trip
    truncated = (time_s >= duration_s - 1e-9) and not terminated
    return worn, trip, terminated, truncated
