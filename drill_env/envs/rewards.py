"""Reward terms, the constraint channel, the stick-slip severity and the episode-end rules of one control step.

Declared once in :data:`REWARD_TABLE` and :data:`COST_TABLE`; the ``info`` keys ``reward_<term>`` and
``cost_<term>`` are generated from them (:mod:`drill_env.envs.info`), the weights are the fields of
:class:`~drill_env.envs.config.RewardWeights` (copied into the settings record by name), and the reward is the sum
of the terms in table order:

    reward = reward_rop + reward_vibration + reward_torque + reward_bounce + reward_cost_per_metre

With ``reward_mode="rop"`` (the default):

* ``reward_rop = rop · clip(ROP_obs, ±3600 m/h) / rop_scale`` while drilling (ROP_obs from the observation source);
* ``reward_vibration = −vibration · SSI`` while drilling, SSI = (ω_max − ω_min)/(2 ω_mean) of the bit, capped;
* ``reward_torque = −torque · (T̄ − T_lim)⁺ / T_lim``;
* ``reward_bounce = −bounce · off-contact fraction`` while drilling;
* ``reward_cost_per_metre = 0``.

With ``reward_mode="cost_per_metre"`` the reward is the economic objective alone
(:class:`~drill_env.envs.config.DrillingEconomics`): ``reward_cost_per_metre = −(Φ(t) − Φ(t − Δt)) / cost_scale``
with Φ the bit run's cost per metre so far (:func:`section_cost`: rig time, stalls, bit wear, the run's trip),
Φ(0) = 0, so the return is −Φ(T) / cost_scale; the other four terms are 0 (what vibration, torque and bounce cost
a rig — wear, stalls, time — is in Φ).

Termination: the bit is worn out (wear flat ≥ max) or the step-mean torque exceeds trip factor × limit; truncation
at the scenario's duration. A new term: a row in :data:`REWARD_TABLE` and its line in :func:`reward_terms` (this
file), its weight in ``RewardWeights`` (:mod:`drill_env.envs.config`), and its test.
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb

from drill_env.tables import Field, names
from drill_env.units import M_PER_H

_STAGE = "finish_step: reward_terms"
REWARD_TABLE: tuple[Field, ...] = (
    Field("rop", "-", "estimated ROP / rop_scale while drilling (0 with reward_mode cost_per_metre)", _STAGE),
    Field("vibration", "-", "−weight · stick-slip severity while drilling (0 with cost_per_metre)", _STAGE),
    Field("torque", "-", "−weight · relative torque over the limit (0 with cost_per_metre)", _STAGE),
    Field("bounce", "-", "−weight · off-contact fraction while drilling (0 with cost_per_metre)", _STAGE),
    Field(
        "cost_per_metre",
        "-",
        "−(Φ(t) − Φ(t − Δt))/scale, Φ the bit run's cost per metre (reward_mode cost_per_metre), else 0",
        _STAGE,
    ),
)
COST_TABLE: tuple[Field, ...] = (
    Field(
        "stick_slip",
        "-",
        "1 if the stick-slip index exceeds CostLimits.stick_slip_index",
        "finish_step: cost_terms",
    ),
    Field(
        "torque",
        "-",
        "1 if the mean surface torque exceeds the rig's torque limit",
        "finish_step: cost_terms",
    ),
    Field(
        "off_bottom",
        "-",
        "1 if the bit is out of contact > CostLimits.off_bottom_fraction while drilling",
        "finish_step: cost_terms",
    ),
)
REWARD_TERMS = names(REWARD_TABLE)  # info["reward_<term>"]
COST_TERMS = names(COST_TABLE)  # info["cost_<term>"], summed in info["cost"]
REWARD_KEYS = tuple(f"reward_{t}" for t in REWARD_TERMS)
COST_KEYS = tuple(f"cost_{t}" for t in COST_TERMS)
NO_REWARD = (0.0,) * len(REWARD_TABLE)  # the terms of a step that has none (the reset's info)
NO_COST = (0.0,) * len(COST_TABLE)
MODE_ROP, MODE_COST_PER_METRE = 0, 1  # reward modes (REWARD_MODES order)


class RewardInputs(NamedTuple):
    """What the reward and cost terms of one step read (SI)."""

    rop_obs: float  # [m/s] ROP of the observation source
    ssi: float  # [-] stick-slip severity
    tq_mean: float  # [N·m] step-mean surface torque
    off_contact: float  # [-] fraction of the step without bit–rock contact
    drilling: bool  # the rig is drilling (not in a connection)
    d_objective: float  # [USD/m] Φ(t) − Φ(t − Δt): the step's change of the run's cost per metre


@nb.njit(cache=True, inline="always")
def stick_slip_index(om_min, om_max, om_mean, cap):
    """Stick-slip severity (ω_max − ω_min)/(2 ω_mean) over the step, capped (the cap also when ω̄ ≤ 0.1 rad/s)."""
    ssi = (om_max - om_min) / (2.0 * max(om_mean, 1e-9)) if om_mean > 0.1 else cap
    return min(ssi, cap)


@nb.njit(cache=True, inline="always")
def reward_terms(cfg, x):
    """The reward terms of :data:`REWARD_TABLE`, in its order, from :class:`RewardInputs` ``x``; ``cfg`` is the env's
    settings record (weights ``cfg.rewards``)."""
    w = cfg.rewards
    d = 1.0 if x.drilling else 0.0
    lim = cfg.torque_limit_nm
    r_rop = w.rop * min(max(x.rop_obs * M_PER_H, -3600.0), 3600.0) / w.rop_scale_m_per_h * d
    r_vib = -w.vibration * x.ssi * d
    r_tq = -w.torque * max(x.tq_mean - lim, 0.0) / lim
    r_b = -w.bounce * x.off_contact * d
    r_cpm = 0.0
    if cfg.reward_mode == MODE_COST_PER_METRE:
        r_rop, r_vib, r_tq, r_b = 0.0, 0.0, 0.0, 0.0
        r_cpm = -x.d_objective / cfg.cost_scale_usd_per_m
    return r_rop, r_vib, r_tq, r_b, r_cpm


@nb.njit(cache=True, inline="always")
def cost_terms(cfg, x):
    """Indicators of :data:`COST_TABLE` (the constraint channel, CostLimits ``cfg.costs``), in its order."""
    c_ss = 1.0 if x.ssi > cfg.costs.stick_slip_index else 0.0
    c_tq = 1.0 if x.tq_mean > cfg.torque_limit_nm else 0.0
    c_ob = 1.0 if (x.drilling and x.off_contact > cfg.costs.off_bottom_fraction) else 0.0
    return c_ss, c_tq, c_ob


@nb.njit(cache=True, inline="always")
def total(terms):
    """The sum of a tuple of terms, in order (the reward of its terms; ``info["cost"]`` of the cost terms)."""
    t = terms[0]
    for j in range(1, len(terms)):
        t += terms[j]
    return t


@nb.njit(cache=True, inline="always")
def section_cost(cfg, time_s, duration_s, ended, stalled, wear_used_m, bit_depth_m):
    """The bit run's cost so far C(t) [USD] (DrillingEconomics): rig time with ``stall_recovery`` after a torque
    trip, the bit by wear over its life, and one round trip from ``bit_depth_m`` per run, accrued with time
    (t / duration) while the episode runs and charged whole when it ends (whatever ends it)."""
    share = 1.0 if ended else min(time_s / duration_s, 1.0)
    t_trip = 2.0 * bit_depth_m / cfg.trip_speed_m_per_s
    t_rig = time_s + (cfg.stall_recovery_s if stalled else 0.0) + t_trip * share
    return (
        cfg.rig_rate_usd_per_s * t_rig + cfg.bit_cost_usd * max(wear_used_m, 0.0) / cfg.wear.max_wear_flat_m
    )


@nb.njit(cache=True, inline="always")
def cost_per_metre(cfg, time_s, metres, wear_used_m, bit_depth_m, worn):
    """Bourgoyne's eq. 1.16 so far, as ``info["cost_per_metre_usd"]`` has always reported it: (C_rig (t + t_trip)
    + C_bit · wear fraction) / metres, with a round trip only once the bit is worn out and no stall charge (not
    the objective: :func:`section_cost`)."""
    t_trip = 2.0 * bit_depth_m / cfg.trip_speed_m_per_s if worn else 0.0
    cost = (
        cfg.rig_rate_usd_per_s * (time_s + t_trip) + cfg.bit_cost_usd * wear_used_m / cfg.wear.max_wear_flat_m
    )
    return cost / max(metres, 0.01)


@nb.njit(cache=True, inline="always")
def episode_end(cfg, wear_flat_m, tq_mean_nm, time_s, duration_s):
    """(worn_out, torque_trip, terminated, truncated)."""
    worn = wear_flat_m >= cfg.wear.max_wear_flat_m
    trip = tq_mean_nm > cfg.torque_trip_factor * cfg.torque_limit_nm
    terminated = worn or trip
    truncated = (time_s >= duration_s - 1e-9) and not terminated
    return worn, trip, terminated, truncated
