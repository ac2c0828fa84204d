"""The observation and ``info`` right after a reset, through the step's writers (compiled)."""

from __future__ import annotations

import numba as nb

from drill_env.envs.info import Outcome, RigView, Truth, write_info
from drill_env.envs.observation import (
    MODE_ESTIMATED,
    MODE_MEASURED,
    MODE_TRUE,
    ObsSource,
    SurfaceView,
    write_observation,
)
from drill_env.envs.rewards import NO_COST, NO_REWARD
from drill_env.envs.state import STRING_LUMPED
from drill_env.envs.step import downhole_means, true_dynamic_elongation
from drill_env.physics.formation import layer_of
from drill_env.physics.lumped_state import load_state
from drill_env.rig.loop import sample_true
from drill_env.sensing.channels import CH

__all__ = ["reset_outputs"]


@nb.njit(cache=True, inline="always")
def _reset_stats(es, s, t):
    """Fill the step statistics with the instantaneous state ``s`` and true channels ``t`` (a step of length 0)."""
    st, g = es.stats, es.rig_state
    st.x_start, st.x_end = s.x, s.x
    st.om_min, st.om_max, st.om_mean = s.omega, s.omega, s.omega
    st.stick, st.no_contact = (1.0 if s.omega <= 0.0 else 0.0), (1.0 if s.wob <= 0.0 else 0.0)
    st.tq_mean, st.tq_max = t[CH.surface_torque_nm], t[CH.surface_torque_nm]
    st.wob_mean, st.tob_mean, st.hl_mean = s.wob, s.tob, t[CH.hookload_n]
    st.sat, st.wear_work, st.v_top_mean = 0.0, 0.0, g.v_top
    st.wob_surf_mean = g.hookload_ref_n - es.last_meas[CH.hookload_n]


@nb.njit(cache=True, inline="always")
def _reset_source(cfg, es, s):
    """Rows 0–4 at reset: the estimator's rows, zeros (measured), or the bit's instantaneous velocity (true)."""
    ex = es.est
    if cfg.obs_mode == MODE_ESTIMATED:
        return ObsSource(ex[0], ex[1], ex[2], ex[3], ex[4])
    if cfg.obs_mode == MODE_MEASURED:
        return ObsSource(0.0, 0.0, 0.0, 0.0, 0.0)
    return ObsSource(s.v, 0.0, 0.0, 0.0, 0.0)


@nb.njit(cache=True)
def reset_outputs(settings, state, layers, ids, true_buf, obs, out):
    """Observation and info of the envs ``ids`` right after a reset (rows j of ``obs`` / ``out``), through the
    step's writers: ROP is the bit's instantaneous velocity, the rig's channels the last (initial) readings, the
    torque spread 0; the step statistics of each env are filled with the instantaneous state (a step of zero
    length). ``true_buf`` (len(ids), N_TRUE): the true channels now (filled here for the lumped string; the
    caller's from the distributed string)."""
    cfg = settings[0]
    for j in range(ids.shape[0]):
        i = ids[j]
        es = state[i]
        g, p, s, t = es.rig_state, es.params, load_state(es.string), true_buf[j]
        if cfg.string_model == STRING_LUMPED:
            sample_true(t, p, s, g.om_top, g.v_top)
        _reset_stats(es, s, t)
        meas = es.last_meas
        hl = meas[CH.hookload_n]
        dh = downhole_means(meas, cfg.n_channels)
        wob_surf = (g.hookload_ref_n - hl) if cfg.obs_mode != MODE_TRUE else s.wob
        sv = SurfaceView(wob_surf, hl, meas[CH.surface_torque_nm], 0.0, meas[CH.topdrive_speed_rad_per_s])
        write_observation(obs[j], _reset_source(cfg, es, s), sv, (g.wob_setpoint_n, es.rpm_set), dh, cfg.obs_low,
                          cfg.obs_high)  # fmt: skip
        depth = s.x - es.x0_m
        if cfg.string_model == STRING_LUMPED:
            es.wob_corrected_n = p.ws - hl
        truth = Truth(s.v, depth, true_dynamic_elongation(cfg, es, s), 0.0, layer_of(layers[i], depth).eps_pa)
        view = RigView(es.md_prev_m, es.md_raw_prev_m, 0.0, 0.0, hl, dh)
        nothing = Outcome(NO_REWARD, NO_COST, 0.0, 0.0, 0.0, False, False)
        write_info(out[j].info, cfg, es, view, truth, nothing)
