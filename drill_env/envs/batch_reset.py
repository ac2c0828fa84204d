"""The reset of one env of a :class:`~drill_env.envs.batch.BatchDrillingSim`: its formation and disturbances, the
string at steady drilling for the initial setpoints, the rig's state, and the sensors' reset with the rig's
readings (the weight indicator's zero carries the hook-load sensor's calibration error)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from drill_env.envs import step as _step
from drill_env.envs.config import Scenario
from drill_env.envs.randomization import DEFAULT, DomainRandomization, Draw, randomization_of
from drill_env.physics.formation import Formation
from drill_env.physics.lumped import set_steady_state
from drill_env.sensing.channels import CH
from drill_env.units import RPM

NO_DRAW = Draw()  # an episode without domain randomisation

if TYPE_CHECKING:
    from drill_env.envs.batch import BatchDrillingSim


def _set_formation(sim: BatchDrillingSim, i: int, form: Formation) -> None:
    """Env ``i``'s layers into the layer table (widened for a long formation, e.g. one calibrated on a log)."""
    k = len(form.layers)
    t = sim.layer_table
    if k > t.shape[1]:
        wide = np.zeros((t.shape[0], k), t.dtype)
        wide["top_m"] = np.inf
        wide[:, : t.shape[1]] = t
        sim.layer_table = t = wide
    row = t[i]
    row["top_m"] = np.inf
    row["top_m"][:k] = form.tops_m
    row["eps_pa"][:k] = [ly.rock_energy_pa for ly in form.layers]
    row["mu"][:k] = [ly.friction_mu for ly in form.layers]


def _steady_start(sim: BatchDrillingSim, i: int, sc: Scenario) -> None:
    """String ``i`` in steady drilling at the initial setpoints on the first layer, and the rig's state to match."""
    cfg = sim.config
    e = sim.S[i]
    eps0 = float(sim.layer_table[i]["eps_pa"][0])
    om0 = cfg.initial_rpm * RPM
    p = e["params"]
    bit = p["bit"]
    d0 = max(cfg.initial_wob_n - float(bit["wf"]), 0.0) / (bit["zeta"] * eps0 * bit["radius"])
    v0 = om0 * d0 / (2.0 * math.pi)
    g = e["rig_state"]
    if sim.distributed:
        q = sc.pump_rate_m3_per_s
        ss = sim.dist.reset_string(i, p, sim.state.rec[i], v0=v0, om0=om0, eps0=eps0, pump=q)
        e["elong_ref_m"] = sim.dist.elong_ref[i]
        g["om_top"], g["td_integral"], g["v_top"], g["ad_integral"] = om0, ss["surface_torque_nm"], v0, v0
        g["hookload_filtered"], g["om_cmd"] = ss["hookload_n"], om0
        g["hookload_ref_n"] = sim.dist.free_rotating_hookload_n(
            om0, q, sim.dist.env_models[i]
        )  # the naive zero
    else:
        ss = set_steady_state(sim.state, i, p, top_speed_m_per_s=v0, rotary_speed_rad_per_s=om0, rock_energy_pa=eps0,
                              axial_kick_m=1e-6)  # fmt: skip
        g["om_top"], g["td_integral"], g["v_top"], g["ad_integral"] = om0, ss["tob_nm"], v0, v0
        g["hookload_filtered"], g["om_cmd"] = p["ws"] - ss["wob_n"], om0
        g["hookload_ref_n"] = p["ws"]
    g["wob_setpoint_n"], g["om_setpoint"], g["v_override"] = cfg.initial_wob_n, om0, np.nan


def _formation(
    sim: BatchDrillingSim, sc: Scenario, dr: DomainRandomization | None, rng: np.random.Generator
) -> Formation:
    """The episode's formation: drawn by ``dr`` when it randomises one, else the scenario's (the layer table widens
    for a longer one)."""
    if dr is not None and dr.randomizes_formation:
        return dr.formation(rng)
    if sc.formation is not None:
        return sc.formation
    return DEFAULT.formation(rng)  # a scenario without a formation, with a randomisation that keeps it


def _apply_draw(sim: BatchDrillingSim, i: int, d: Draw) -> None:
    """The rig's and the string's draws of env ``i`` (its rig record and string from the nominal ones)."""
    e = sim.S[i]
    e["wear_rate_factor"] = d.wear_rate_factor
    if d.autodriller_gain_factor != 1.0 or sim.rig_randomized:
        e["rig"] = sim.rig_nominal
        e["rig"]["ad_kp"] *= d.autodriller_gain_factor
        e["rig"]["ad_ki"] *= d.autodriller_gain_factor
        sim.rig_randomized = True
    if sim.distributed:
        sim.dist.set_geometry(i, d.string_friction_factor, d.inclination_factor)


def reset_env(
    sim: BatchDrillingSim, i: int, sc: Scenario, rng_form: np.random.Generator, rng_dist: np.random.Generator
) -> Draw:
    """Reset env ``i`` to scenario ``sc`` (formation from ``rng_form``, heave phase and the domain randomisation's
    draws from ``rng_dist``: :mod:`drill_env.envs.randomization`); returns the episode's :class:`Draw`."""
    cfg = sim.config
    dr = randomization_of(cfg, sc)
    form = _formation(sim, sc, dr, rng_form)
    e = sim.S[i]
    e["heave_phase"] = 0.0 if cfg.heave is None else float(rng_dist.uniform(0.0, 2.0 * math.pi))
    d = dr.draw(rng_dist) if dr is not None else NO_DRAW
    sim.formations[i] = form
    sim.scenario_names[i] = sc.name
    _set_formation(sim, i, form)
    e["wear_flat_m"] = e["wear0_m"] = sc.initial_wear_flat_m * d.initial_wear_factor
    _apply_draw(sim, i, d)
    e["conn_interval_s"], e["conn_duration_s"] = sc.connection_interval_s, sc.connection_duration_s
    e["duration_s"] = sc.duration_s
    e["x0_m"] = sim.state.x[i]  # the bit friction below is evaluated at depth 0 of the new formation
    _step.refresh_bit(sim.settings, sim.S, sim.layer_table, np.array([i], dtype=np.int64))
    _steady_start(sim, i, sc)
    e["rpm_set"] = cfg.initial_rpm
    e["time_s"] = 0.0
    e["x0_m"] = sim.state.x[i]
    e["block0_m"] = sim.state.u_top[i]
    e["md_prev_m"] = e["md_raw_prev_m"] = sim.hole_depth0_m - sim.dl_static_m
    e["n_clipped"] = 0
    e["objective_prev_usd_per_m"] = 0.0
    e["phase"] = _step.PHASE_DRILLING
    return d


def sensor_reset(
    sim: BatchDrillingSim, ids: np.ndarray, rngs: list[np.random.Generator], init_true: np.ndarray,
    draws: list[Draw],
) -> None:  # fmt: skip
    """The sensors' reset on the true channels now (with the episodes' noise factors and calibration offsets), and
    the rig's readings, tare and weight indicator after it."""
    noise_scale = np.array([d.sensor_noise_factor for d in draws])
    offsets = None
    if any(d.hookload_offset_n or d.torque_offset_nm for d in draws):
        offsets = np.zeros((ids.size, sim.n_ch))
        offsets[:, CH.hookload_n] = [d.hookload_offset_n for d in draws]
        offsets[:, CH.surface_torque_nm] = [d.torque_offset_nm for d in draws]
    sim.bank.reset(rngs, init_true, env_ids=ids, noise_scale=noise_scale, extra_offset=offsets)
    sim.S["last_meas"][ids, : sim.n_ch] = init_true
    g = sim.rig_state
    reported = sim.bank.last_reported(ids)
    g["hookload_sensed_n"][ids] = reported[:, CH.hookload_n]
    g["om_top_sensed"][ids] = reported[:, CH.topdrive_speed_rad_per_s]
    if sim.ad_sensed:  # the weight indicator was zeroed off bottom with the sensor's calibration error,
        err = sim.bank.calibration_error(ids)[:, CH.hookload_n]  # and the autodriller reads the sensor
        g["hookload_ref_n"][ids] += err
        g["hookload_filtered"][ids] = reported[:, CH.hookload_n]
    sim.S["hl_tare_n"][ids] = g["hookload_ref_n"][ids]
    if sim.distributed:
        sim._correct_wob(ids, reported[:, CH.hookload_n], g["v_top"][ids])
