"""The compiled parts of one batched control step around the rig loop (no gymnasium, no Python per-env loops).

    pre_step      setpoint slew limits, connection phase, layer ε and μ at the bit, W_f / T_f from the wear flat
    (rig loop: drill_env.rig.loop.control_step; sensors: drill_env.sensing.SensorBank)
    measure_step  the paper's measurement vector y per sample (eqs. 22, 35)
    (estimator: drill_env.envs.estimator — the compiled KF by default, any observer otherwise)
    finish_step   wear → the rig's view → truth → observation → reward → termination → info
    (post_step_paper_kf: measure_step + the KF + finish_step in one call, serial or over threads:
    drill_env.envs.post_step; reset_outputs: drill_env.envs.reset_step)

Each concern is a small inlined function in the module of its layer (:mod:`drill_env.estimation.measurement`,
:mod:`drill_env.physics.wear`, :mod:`drill_env.sensing.stats`, :mod:`drill_env.envs.observation`,
:mod:`drill_env.envs.rewards`, :mod:`drill_env.envs.info`); this module only wires them. State is named: the
settings record (:data:`~drill_env.envs.state.SETTINGS_DTYPE`, one per config), one
:data:`~drill_env.envs.state.ENV_STATE_DTYPE` record per env, one
:data:`~drill_env.envs.state.STEP_OUT_DTYPE` record per env and step; the sensor channels are read by name
(``CH.hookload_n``, generated from :data:`drill_env.sensing.channels.CHANNEL_TABLE`).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from drill_env.envs.info import Outcome, RigView, Truth, write_info
from drill_env.envs.observation import (
    MODE_ESTIMATED,
    MODE_MEASURED,
    MODE_TRUE,
    ObsSource,
    SurfaceView,
    write_observation,
)
from drill_env.envs.rewards import (
    RewardInputs,
    cost_per_metre,
    cost_terms,
    episode_end,
    reward_terms,
    section_cost,
    stick_slip_index,
    total,
)
from drill_env.envs.state import (
    PHASE_DRILLING,
    PHASE_PICKUP,
    PHASE_SLACKOFF,
    PHASE_SLIPS,
    STRING_DISTRIBUTED,
    STRING_LUMPED,
)
from drill_env.estimation.measurement import rig_measurement
from drill_env.physics.bitrock import wear_flat_friction
from drill_env.physics.depth import dynamic_elongation_lumped_c, measured_md
from drill_env.physics.formation import layer_of
from drill_env.physics.lumped_state import load_state
from drill_env.physics.wear import wear_increment
from drill_env.rig.heave import heave_estimate_m
from drill_env.sensing.channels import CH
from drill_env.sensing.stats import mean_or_hold, std_about
from drill_env.units import KN, KNM, RPM

PICKUP_LIFT_M = 1.0  # [m] block travel of a connection's pick-up
NO_DOWNHOLE = (np.nan, np.nan, np.nan)

__all__ = [
    "PHASE_DRILLING",
    "PHASE_PICKUP",
    "PHASE_SLACKOFF",
    "PHASE_SLIPS",
    "STRING_DISTRIBUTED",
    "STRING_LUMPED",
    "connection_phase",
    "finish_step",
    "measure_step",
    "pre_step",
    "refresh_bit",
]


@nb.njit(cache=True, inline="always")
def connection_phase(time_s, interval_s, duration_s):
    """(phase, block speed override [m/s], NaN = autodriller) of a connection schedule at ``time_s``."""
    if interval_s > 0.0:
        tc = (time_s % interval_s) - (interval_s - duration_s)
        if tc >= 0.0:
            v = PICKUP_LIFT_M / (0.25 * duration_s)
            if tc < 0.25 * duration_s:
                return PHASE_PICKUP, -v
            if tc < 0.75 * duration_s:
                return PHASE_SLIPS, 0.0
            return PHASE_SLACKOFF, v
    return PHASE_DRILLING, np.nan


@nb.njit(cache=True, inline="always")
def _update_bit(cfg, es, layers):
    """ε of the layer at the bit into ``es.eps_pa``; W_f, T_f from the wear flat and the layer's μ into the bit."""
    layer = layer_of(layers, es.string.x - es.x0_m)
    es.eps_pa = layer.eps_pa
    bit = es.params.bit
    bit.wf, bit.tf, bit.body_torque_per_n = wear_flat_friction(
        cfg.contact_strength_pa, bit.radius, es.wear_flat_m, layer.mu, cfg.gamma
    )


@nb.njit(cache=True)
def pre_step(settings, state, layers, wob_target, rpm_target):
    """Before the rig loop, for every env in place: slew-limit the setpoints, set the connection phase and the
    block-speed override, the layer's ε and the bit's friction (``layers``: (B, n_layers) LAYER_DTYPE records)."""
    cfg = settings[0]
    for i in range(state.shape[0]):
        es = state[i]
        g = es.rig_state
        w = min(max(wob_target[i], g.wob_setpoint_n - cfg.wob_step_n), g.wob_setpoint_n + cfg.wob_step_n)
        r = min(max(rpm_target[i], es.rpm_set - cfg.rpm_step), es.rpm_set + cfg.rpm_step)
        g.wob_setpoint_n, es.rpm_set = w, r
        ph, vo = connection_phase(es.time_s, es.conn_interval_s, es.conn_duration_s)
        es.phase = ph
        g.v_override = vo
        g.om_setpoint = 0.0 if ph == PHASE_SLIPS else r * RPM
        _update_bit(cfg, es, layers[i])


@nb.njit(cache=True)
def refresh_bit(settings, state, layers, ids):
    """:func:`pre_step`'s layer and bit update alone, for the envs ``ids`` (after a reset)."""
    cfg = settings[0]
    for j in range(ids.shape[0]):
        i = ids[j]
        _update_bit(cfg, state[i], layers[i])


@nb.njit(cache=True, inline="always")
def true_dynamic_elongation(cfg, es, s):
    """The true ΔL_dyn: the lumped string's (W_ref − W)/K_a form (eq. 22 on the true state ``s``), or the distributed
    string's integrated strain minus its value at the reference state (written by its rig loop)."""
    if cfg.string_model == STRING_DISTRIBUTED:
        return es.dl_true_m
    return dynamic_elongation_lumped_c(s.x, s.u_top, es.params.ws, cfg.wob_ref_n, es.params.ka)


@nb.njit(cache=True, inline="always")
def heave_compensation_m(cfg, es, t_s):
    """The rig's heave estimate at ``t_s``, subtracted from the sensed block position (0 on a fixed rig)."""
    o = cfg.loop
    return heave_estimate_m(o.heave_amplitude_m, o.heave_omega, es.heave_phase, cfg.heave_gain,
                            cfg.heave_phase_error, t_s)  # fmt: skip


@nb.njit(cache=True)
def measure_step(settings, state, meas, y):
    """1. measurement: y = [MD̃, ΔL_dyn] per env and sample (eqs. 35, 22) from the sensed block position and hook
    load into ``y`` (B, S, 2); NaN where a sample is missing."""
    cfg = settings[0]
    n_env, n_smp = meas.shape[0], meas.shape[1]
    hole0, dl_static = cfg.hole_depth0_m, cfg.dl_static_m
    md_start = hole0 - dl_static  # measured depth at reset: the tally
    for i in range(n_env):
        es = state[i]
        inv_ka = 1.0 / es.params.ka
        for k in range(n_smp):
            block = meas[i, k, CH.block_position_m]
            if cfg.loop.heave_amplitude_m > 0.0:  # the compensated depth (drill_env.rig.heave)
                block -= heave_compensation_m(cfg, es, es.time_s + (k + 1) * cfg.loop.sample_dt)
            rig_measurement(
                y[i, k], block, meas[i, k, CH.hookload_n], md_start, es.block0_m, hole0, dl_static,
                es.rig_state.hookload_ref_n, cfg.wob_ref_n, inv_ka,
            )  # fmt: skip


@nb.njit(cache=True, inline="always")
def downhole_means(means, n_ch):
    """The downhole sub's step means (kN, kN·m, rpm), NaN without a sub."""
    if n_ch > CH.wob_dh_n:
        return (means[CH.wob_dh_n] / KN, means[CH.tob_dh_nm] / KNM, means[CH.bit_speed_dh_rad_per_s] / RPM)
    return NO_DOWNHOLE


@nb.njit(cache=True, inline="always")
def _step_depths(cfg, es, smp, t_start):
    """Measured depth at the step end, heave compensated and raw: the mean over the last tenth of the samples
    (the last step's values through a full outage)."""
    n_smp = smp.shape[0]
    md_start = cfg.hole_depth0_m - cfg.dl_static_m
    md_sum, md_raw_sum, n_md = 0.0, 0.0, 0
    for k in range(n_smp - max(1, n_smp // 10), n_smp):
        v = smp[k, CH.block_position_m]
        if v == v:
            md_raw = measured_md(md_start, v, es.block0_m)
            md_raw_sum += md_raw
            if cfg.loop.heave_amplitude_m > 0.0:
                v -= heave_compensation_m(cfg, es, t_start + (k + 1) * cfg.loop.sample_dt)
                md_sum += measured_md(md_start, v, es.block0_m)
            else:
                md_sum += md_raw
            n_md += 1
    md_end = md_sum / n_md if n_md > 0 else es.md_prev_m
    md_raw_end = md_raw_sum / n_md if n_md > 0 else es.md_raw_prev_m
    return md_end, md_raw_end


@nb.njit(cache=True, inline="always")
def _rig_view(cfg, es, smp, means, t_start):
    """4. the rig's view: step means of every channel into ``means`` (held through a full outage), the measured
    depths and raw ROPs; the weight indicator re-zeroed in slips; the lumped string's WOB correction."""
    for ch in range(smp.shape[1]):
        means[ch] = mean_or_hold(smp, ch, es.last_meas[ch])
        es.last_meas[ch] = means[ch]
    md_end, md_raw_end = _step_depths(cfg, es, smp, t_start)
    rop_raw = (md_raw_end - es.md_raw_prev_m) / cfg.dt_control_s
    es.md_raw_prev_m = md_raw_end
    hl = means[CH.hookload_n]
    if cfg.retare_in_slips and es.phase == PHASE_SLIPS:  # off bottom, hanging still: zero the indicator
        es.hl_tare_n = hl
        if not cfg.wob_correction:
            es.rig_state.hookload_ref_n = hl
    if cfg.string_model == STRING_LUMPED:  # vertical and drag-free: the WOB correction is W_s − hook load
        es.wob_corrected_n = es.params.ws - hl
    rop_meas = (md_end - es.md_prev_m) / cfg.dt_control_s
    es.md_prev_m = md_end
    return RigView(md_end, md_raw_end, rop_meas, rop_raw, hl, downhole_means(means, smp.shape[1]))


@nb.njit(cache=True, inline="always")
def obs_source(cfg, es, view, truth, y_env):
    """6. rows 0–4 of the observation from the configured source: the estimator, raw measurements, the truth."""
    ex = es.est
    if cfg.obs_mode == MODE_ESTIMATED:
        return ObsSource(ex[0], ex[1], ex[2], ex[3], ex[4])
    if cfg.obs_mode == MODE_MEASURED:
        md_start = cfg.hole_depth0_m - cfg.dl_static_m
        return ObsSource(view.rop_meas, 0.0, view.md_end - md_start, mean_or_hold(y_env, 1, 0.0), 0.0)
    return ObsSource(truth.rop, 0.0, truth.depth, truth.dl_dyn, 0.0)


@nb.njit(cache=True, inline="always")
def surface_view(cfg, es, means, tq_std, true_wob):
    """The observation's surface rows: surface WOB (the true WOB in mode ``true``), hook load, torque, its spread,
    top-drive speed."""
    hl = means[CH.hookload_n]
    wob = (es.rig_state.hookload_ref_n - hl) if cfg.obs_mode != MODE_TRUE else true_wob
    return SurfaceView(wob, hl, means[CH.surface_torque_nm], tq_std, means[CH.topdrive_speed_rad_per_s])


@nb.njit(cache=True, inline="always")
def _outcome(cfg, es, src, truth, o):
    """7.–8. reward and cost terms and the episode's end into the step's out record ``o``: the :class:`Outcome`."""
    st = es.stats
    worn, trip, term, trunc = episode_end(cfg, es.wear_flat_m, st.tq_mean, es.time_s, es.duration_s)
    bit_depth = cfg.hole_depth0_m + truth.depth
    cpm = cost_per_metre(cfg, es.time_s, truth.depth, es.wear_flat_m - es.wear0_m, bit_depth, worn)
    cost = section_cost(
        cfg, es.time_s, es.duration_s, term or trunc, trip, es.wear_flat_m - es.wear0_m, bit_depth
    )
    phi = cost / max(truth.depth, cfg.min_footage_m)
    d_phi = phi - es.objective_prev_usd_per_m
    es.objective_prev_usd_per_m = phi
    x = RewardInputs(src.rop, truth.ssi, st.tq_mean, st.no_contact, es.phase == PHASE_DRILLING, d_phi)
    rw = reward_terms(cfg, x)
    o.reward = total(rw)
    o.terminated, o.truncated = term, trunc
    return Outcome(rw, cost_terms(cfg, x), cpm, cost, phi, worn, trip)


@nb.njit(cache=True)
def finish_step(settings, state, meas, y, layers, obs, out):
    """3–9, after the estimator (2) has written its estimate rows ``est`` of each env record: wear, the rig's view,
    truth, observation, reward, episode end and info, for every env in place (``out``: STEP_OUT_DTYPE records)."""
    cfg = settings[0]
    n_env, _, n_ch = meas.shape
    means = np.empty(n_ch)
    for i in range(n_env):
        es = state[i]
        st, s = es.stats, load_state(es.string)
        smp = meas[i]
        # 3. bit wear and time
        es.wear_flat_m += es.wear_rate_factor * wear_increment(
            st.wear_work, st.om_mean, es.params.bit.radius, cfg.wear.wear_coeff_m_per_n_m,
            cfg.wear.critical_speed_m_per_s,
        )  # fmt: skip
        t_start = es.time_s
        es.time_s += cfg.dt_control_s
        view = _rig_view(cfg, es, smp, means, t_start)  # 4.
        tq_std = std_about(smp, CH.surface_torque_nm, means[CH.surface_torque_nm])
        # 5. truth
        depth = s.x - es.x0_m
        truth = Truth((st.x_end - st.x_start) / cfg.dt_control_s, depth, true_dynamic_elongation(cfg, es, s),
                      stick_slip_index(st.om_min, st.om_max, st.om_mean, cfg.rewards.ssi_cap),
                      layer_of(layers[i], depth).eps_pa)  # fmt: skip
        # 6. observation
        src = obs_source(cfg, es, view, truth, y[i])
        sv = surface_view(cfg, es, means, tq_std, st.wob_mean)
        setpoints = (es.rig_state.wob_setpoint_n, es.rpm_set)
        write_observation(obs[i], src, sv, setpoints, view.downhole, cfg.obs_low, cfg.obs_high)
        # 7.–8. reward and episode end, 9. info
        o = out[i]
        write_info(o.info, cfg, es, view, truth, _outcome(cfg, es, src, truth, o))
