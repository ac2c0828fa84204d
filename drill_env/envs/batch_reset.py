"""The reset of one env of a :class:`~drill_env.envs.batch.BatchDrillingSim`: its formation and disturbances, the
string at steady drilling for the initial setpoints, the rig's state, and the sensors' reset with the rig's
readings (the weight indicator's zero carries the hook-load sensor's calibration error)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from drill_env.envs import step as _step
from drill_env.envs.config import Scenario
from drill_env.physics.formation import Formation
from drill_env.physics.lumped import set_steady_state
from drill_env.sensing.channels import CH
from drill_env.units import RPM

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
        g["hookload_ref_n"] = sim.dist.free_rotating_hookload_n(om0, q)  # the naive indicator's zero
    else:
        ss = set_steady_state(sim.state, i, p, top_speed_m_per_s=v0, rotary_speed_rad_per_s=om0, rock_energy_pa=eps0,
                              axial_kick_m=1e-6)  # fmt: skip
        g["om_top"], g["td_integral"], g["v_top"], g["ad_integral"] = om0, ss["tob_nm"], v0, v0
        g["hookload_filtered"], g["om_cmd"] = p["ws"] - ss["wob_n"], om0
        g["hookload_ref_n"] = p["ws"]
    g["wob_setpoint_n"], g["om_setpoint"], g["v_override"] = cfg.initial_wob_n, om0, np.nan


def reset_env(
    sim: BatchDrillingSim, i: int, sc: Scenario, rng_form: np.random.Generator, rng_dist: np.random.Generator
) -> float:
    """Reset env ``i`` to scenario ``sc`` (formation from ``rng_form``, heave phase and domain randomisation from
    ``rng_dist``); returns its sensor-noise factor."""
    cfg = sim.config
    form = sc.formation if sc.formation is not None and not sc.randomize else None
    if form is None:
        form = Formation.random(rng_form, n_layers=(2, min(6, sim.layer_table.shape[1])))
    e = sim.S[i]
    wear0 = sc.initial_wear_flat_m
    e["heave_phase"] = 0.0 if cfg.heave is None else float(rng_dist.uniform(0.0, 2.0 * math.pi))
    noise = 1.0
    if sc.randomize:
        wear0 *= float(rng_dist.uniform(0.8, 2.0))
        noise = float(rng_dist.uniform(0.5, 2.0))
    sim.formations[i] = form
    sim.scenario_names[i] = sc.name
    _set_formation(sim, i, form)
    e["wear_flat_m"] = e["wear0_m"] = wear0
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
    e["phase"] = _step.PHASE_DRILLING
    return noise


def sensor_reset(
    sim: BatchDrillingSim, ids: np.ndarray, rngs: list[np.random.Generator], init_true: np.ndarray,
    noise_scale: np.ndarray,
) -> None:  # fmt: skip
    """The sensors' reset on the true channels now, and the rig's readings, tare and weight indicator after it."""
    sim.bank.reset(rngs, init_true, env_ids=ids, noise_scale=noise_scale)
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
