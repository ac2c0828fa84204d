"""The compiled control-step loop: rig (top-drive PI + autodriller) around the lumped string, sampled by sensors.

One call advances a batch of B strings by one control period: ``n_samples`` sensor intervals of ``substeps``
physics substeps each. Per substep (in this order):

1. top drive (:func:`top_drive`): T_string = K_t (Θ_top − Φ) + C_t (Ω_top − Φ̇); T_motor = PI(Ω_set − Ω_top)
   saturated at the torque and power limits; J_td Ω̇_top = T_motor − T_string (conditional-integration anti-windup);
2. autodriller (:func:`autodriller`): hook load HL, first-order filtered; WOB_surface = HL_ref − HL_f;
   V_block = clip(PI(WOB_set − WOB_surface), −v_up, v_rop) — or a scenario override of the block speed;
3. one physics substep of :func:`drill_env.physics.lumped.substep` with V_top = V_block and Ω_top.

At each sensor instant it writes the true channels (block position, hook load, surface torque, top-drive speed,
WOB, TOB, bit speed, bit position), senses them (:func:`drill_env.sensing._kernel.sense_sample`: noise, drift,
dropouts, hold, delay) and, with sensed feedback, hands the readings to the rig: the autodriller's hook load and the
top-drive loop's speed are the last valid readings (held through a dropout), so sensor faults reach the control
loop as on a rig. With ``ad_sensed``/``td_sensed`` False (``rig_feedback="true"``, for ablations) the controllers
act on the true values. At the end it writes the per-step statistics (:data:`STATS_DTYPE`) used by rewards and
``info``.

Each string is one record of :func:`env_state_dtype` (the gymnax-style per-env state): its parameters ``params``
(PARAM_DTYPE), the rig's ``rig`` (:data:`~drill_env.rig.params.RIG_DTYPE`) and ``rig_state``
(:data:`RIG_STATE_DTYPE`: state and commands), the string's ``string`` (STATE_DTYPE), the step statistics
``stats`` and the loop's inputs (ε at the bit, time, heave phase, pump rate); the caller adds its own fields. The
loop's constants are one :data:`LOOP_DTYPE` record. Kernel variants (fast-path sensing or not, serial or over
numba's threads) come from one factory, :func:`_make_control_step`.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numba as nb
import numpy as np

from drill_env.physics.lumped import substep, substep_consts
from drill_env.physics.lumped_state import (
    PARAM_DTYPE,
    STATE_DTYPE,
    hookload_n,
    load_state,
    store_state,
    string_torque_nm,
)
from drill_env.rig.heave import vessel_heave_m
from drill_env.rig.params import RIG_DTYPE
from drill_env.sensing._kernel import run_plan, sense_sample, sense_sample_fast
from drill_env.sensing.channels import CH, N_TRUE

__all__ = ["CH", "LOOP_DTYPE", "N_TRUE", "RIG_STATE_DTYPE", "STATS_DTYPE", "control_step", "control_step_for"]

RIG_STATE_DTYPE = np.dtype(
    [
        ("om_top", "f8"),  # [rad/s] top-drive speed Ω_top
        ("td_integral", "f8"),  # [N·m] speed-loop integrator
        ("v_top", "f8"),  # [m/s] block velocity
        ("ad_integral", "f8"),  # [m/s] autodriller integrator
        ("hookload_filtered", "f8"),  # [N] the hook load the autodriller reads
        ("om_cmd", "f8"),  # [rad/s] ramped speed command
        # commands, set before each control step
        ("wob_setpoint_n", "f8"),  # [N]
        ("om_setpoint", "f8"),  # [rad/s]
        ("hookload_ref_n", "f8"),  # [N] off-bottom hook load the weight indicator is zeroed on
        ("v_override", "f8"),  # [m/s] block speed imposed by the scenario (NaN: autodriller)
        # the rig's last valid readings (sensed feedback)
        ("hookload_sensed_n", "f8"),  # [N]
        ("om_top_sensed", "f8"),  # [rad/s]
    ],
    align=True,
)

STATS_DTYPE = np.dtype(
    [
        ("x_start", "f8"),  # [m] bit position at the start of the step
        ("x_end", "f8"),  # [m] and at its end
        ("om_min", "f8"),  # [rad/s] bit speed: min, max, mean over the substeps
        ("om_max", "f8"),
        ("om_mean", "f8"),
        ("stick", "f8"),  # [-] fraction of substeps with the bit stuck (Φ̇ ≤ 0)
        ("no_contact", "f8"),  # [-] fraction of substeps without bit–rock contact (W = 0)
        ("tq_mean", "f8"),  # [N·m] string torque at the top drive: mean, max
        ("tq_max", "f8"),
        ("wob_mean", "f8"),  # [N] true WOB, mean
        ("tob_mean", "f8"),  # [N·m] true TOB, mean
        ("hl_mean", "f8"),  # [N] true hook load, mean
        ("sat", "f8"),  # [-] fraction of substeps with the top-drive motor saturated
        ("wear_work", "f8"),  # [N·m] ∫ W a |Φ̇| dt, sliding work for the bit wear
        ("v_top_mean", "f8"),  # [m/s] block velocity, mean
        ("wob_surf_mean", "f8"),  # [N] surface WOB the autodriller sees, mean
    ],
    align=True,
)

LOOP_DTYPE = np.dtype(
    [
        ("dt", "f8"),  # [s] physics substep
        ("substeps", "i8"),  # per sensor sample
        ("n_samples", "i8"),  # sensor samples per control period
        ("om_rate_limit", "f8"),  # [rad/s²] top-drive setpoint ramp
        ("ad_sensed", "?"),  # the autodriller acts on the sensed hook load (else on the true one)
        ("td_sensed", "?"),  # the top-drive loop acts on the sensed speed (else on the drive's own)
        ("heave_amplitude_m", "f8"),  # [m] vessel heave the block-position sensor sees (0: a fixed rig)
        ("heave_omega", "f8"),  # [rad/s]
        ("sample_dt", "f8"),  # [s] sensor period
    ],
    align=True,
)

# the loop's inputs and outputs per string beside the records (set before each step / written by the loop)
LOOP_FIELDS = [
    ("eps_pa", "f8"),  # [Pa] ε of the layer at the bit (input)
    ("time_s", "f8"),  # [s] since reset, at the start of the step (input)
    ("heave_phase", "f8"),  # [rad] φ₀ of the vessel heave (input)
    ("pump_m3_per_s", "f8"),  # [m³/s] pump rate this step (input; the distributed string's hydraulics)
    ("elong_ref_m", "f8"),  # [m] integrated strain at the reference state (distributed string, set at reset)
    ("dl_true_m", "f8"),  # [m] true dynamic elongation of the distributed string at the step end (written)
]


def env_state_dtype(extra: list[tuple[Any, ...]]) -> np.dtype:
    """The per-string record of the loop (module docstring) with the caller's own fields ``extra`` added."""
    nested = [("params", PARAM_DTYPE), ("rig", RIG_DTYPE), ("rig_state", RIG_STATE_DTYPE), ("string", STATE_DTYPE),
              ("stats", STATS_DTYPE)]  # fmt: skip
    return np.dtype(nested + LOOP_FIELDS + list(extra), align=True)


def loop_settings(
    dt: float, substeps: int, n_samples: int, om_rate_limit: float, ad_sensed: bool, td_sensed: bool,
    heave_amplitude_m: float, heave_omega: float, sample_dt: float,
) -> np.ndarray:  # fmt: skip
    """The :data:`LOOP_DTYPE` record (a length-1 array: a record scalar costs ~2 µs per call to pass to numba)."""
    o = np.zeros(1, LOOP_DTYPE)
    o["dt"], o["substeps"], o["n_samples"], o["om_rate_limit"] = dt, substeps, n_samples, om_rate_limit
    o["ad_sensed"], o["td_sensed"] = ad_sensed, td_sensed
    o["heave_amplitude_m"], o["heave_omega"], o["sample_dt"] = heave_amplitude_m, heave_omega, sample_dt
    return o


@nb.njit(cache=True, inline="always")
def top_drive(r, om_cmd, om_set, om_top, om_meas, td_int, t_string, om_rate_limit, dt):
    """One substep of the top-drive speed loop acting on the speed ``om_meas`` it measures (Ω_top itself, or the
    sensed reading): returns (Ω_cmd, Ω_top, integrator, saturated)."""
    step_om = om_rate_limit * dt
    if om_set > om_cmd + step_om:
        om_cmd += step_om
    elif om_set < om_cmd - step_om:
        om_cmd -= step_om
    else:
        om_cmd = om_set
    err = om_cmd - om_meas
    t_lim = r.td_max_torque
    if abs(om_top) > 1e-6 and r.td_max_power / abs(om_top) < t_lim:
        t_lim = r.td_max_power / abs(om_top)
    t_motor = r.td_kp * err + td_int
    sat = False
    if t_motor > t_lim:
        t_motor = t_lim
        sat = True
        if err < 0.0:
            td_int += r.td_ki * err * dt
    elif t_motor < -t_lim:
        t_motor = -t_lim
        sat = True
        if err > 0.0:
            td_int += r.td_ki * err * dt
    else:
        td_int += r.td_ki * err * dt
    om_top += dt * (t_motor - t_string) / r.td_inertia
    return om_cmd, om_top, td_int, sat


@nb.njit(cache=True, inline="always")
def autodriller(r, w_surf, wob_set, v_override, ad_int, dt):
    """One substep of the autodriller on surface WOB (or the scenario's block speed): returns (V_block, integrator)."""
    if v_override == v_override:  # not NaN: scenario override (pick-up, slips, slack-off)
        return v_override, (v_override if v_override > 0.0 else 0.0)
    err_w = wob_set - w_surf
    v_cmd = r.ad_kp * err_w + ad_int
    if v_cmd > r.ad_max_feed:
        v_cmd = r.ad_max_feed
    elif v_cmd < -r.ad_max_pickup:
        v_cmd = -r.ad_max_pickup
    else:
        ad_int += r.ad_ki * err_w * dt
    return v_cmd, ad_int


# --- the rig's side of one substep and of one sensor instant, shared by this loop and the distributed one
# (drill_env.rig.loop_distributed): only the string model between them differs. Inlined scalar functions: the
# compiled loops are the same as if written out (results bit for bit; speed measured in benchmarks/).


class RigLocals(NamedTuple):
    """The rig's state of record ``g`` as locals inside the substep loop (:func:`load_rig` / :func:`store_rig`)."""

    om_top: float  # [rad/s] Ω_top
    td_int: float  # [N·m] speed-loop integrator
    v_top: float  # [m/s] block velocity
    ad_int: float  # [m/s] autodriller integrator
    hl_f: float  # [N] filtered hook load
    om_cmd: float  # [rad/s] ramped speed command
    hl_fb: float  # [N] last valid hook-load reading
    om_fb: float  # [rad/s] last valid top-drive speed reading


@nb.njit(cache=True, inline="always")
def load_rig(g):
    """The rig's state of record ``g`` as :class:`RigLocals`."""
    return RigLocals(
        g.om_top, g.td_integral, g.v_top, g.ad_integral, g.hookload_filtered, g.om_cmd, g.hookload_sensed_n,
        g.om_top_sensed,
    )  # fmt: skip


@nb.njit(cache=True, inline="always")
def store_rig(g, q):
    """Write the :class:`RigLocals` ``q`` back into record ``g``."""
    g.hookload_sensed_n, g.om_top_sensed = q.hl_fb, q.om_fb
    g.om_top, g.td_integral, g.v_top, g.ad_integral, g.hookload_filtered, g.om_cmd = (
        q.om_top, q.td_int, q.v_top, q.ad_int, q.hl_f, q.om_cmd
    )  # fmt: skip


@nb.njit(cache=True, inline="always")
def rig_substep(o, r, g, q, t_string, hl, alpha, dt):
    """Steps 1–2 of the module docstring for one substep: the top drive against the string torque ``t_string`` at
    the top, on its own speed or the last reading ``q.om_fb``; the autodriller on the filtered hook load, the true
    ``hl`` or the last reading ``q.hl_fb`` (``o.td_sensed``, ``o.ad_sensed``), with filter gain ``alpha``.

    Returns (the new :class:`RigLocals`, saturated, WOB_surface)."""
    om_meas = q.om_fb if o.td_sensed else q.om_top
    om_cmd, om_top, td_int, sat = top_drive(
        r, q.om_cmd, g.om_setpoint, q.om_top, om_meas, q.td_int, t_string, o.om_rate_limit, dt
    )
    hl_f = q.hl_f + alpha * ((q.hl_fb if o.ad_sensed else hl) - q.hl_f)
    w_surf = g.hookload_ref_n - hl_f
    v_top, ad_int = autodriller(r, w_surf, g.wob_setpoint_n, g.v_override, q.ad_int, dt)
    return RigLocals(om_top, td_int, v_top, ad_int, hl_f, om_cmd, q.hl_fb, q.om_fb), sat, w_surf


@nb.njit(cache=True, inline="always")
def rig_readings(meas_row, q):
    """The rig's :class:`RigLocals` ``q`` with the last valid hook-load and top-drive speed readings after sensed
    row ``meas_row`` (NaN: a dropout, the rig holds the last one)."""
    hl_fb, om_fb = q.hl_fb, q.om_fb
    hl_read, om_read = meas_row[CH.hookload_n], meas_row[CH.topdrive_speed_rad_per_s]
    if hl_read == hl_read:
        hl_fb = hl_read
    if om_read == om_read:
        om_fb = om_read
    return RigLocals(q.om_top, q.td_int, q.v_top, q.ad_int, q.hl_f, q.om_cmd, hl_fb, om_fb)


class StepSums(NamedTuple):
    """Running statistics of one control step over its substeps (:func:`sums_add`; :func:`store_stats` turns them
    into the :data:`STATS_DTYPE` record)."""

    om_min: float  # [rad/s] bit speed
    om_max: float
    om_sum: float
    n_stick: int  # substeps with Φ̇ ≤ 0
    n_no_contact: int  # substeps with W ≤ 0
    n_sat: int  # substeps with the top-drive motor saturated
    tq_sum: float  # [N·m] string torque at the top
    tq_max: float
    wob_sum: float  # [N]
    tob_sum: float  # [N·m]
    hl_sum: float  # [N] true hook load
    wear_work: float  # [N·m] ∫ W a |Φ̇| dt
    v_top_sum: float  # [m/s]
    wob_surf_sum: float  # [N]


@nb.njit(cache=True, inline="always")
def sums_start():
    """Empty :class:`StepSums`."""
    return StepSums(1e300, -1e300, 0.0, 0, 0, 0, 0.0, -1e300, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


class Substep(NamedTuple):
    """What one substep adds to the :class:`StepSums`."""

    om_bit: float  # [rad/s] bit speed
    wob: float  # [N] true WOB
    tob: float  # [N·m] true TOB
    t_string: float  # [N·m] string torque at the top
    hl: float  # [N] true hook load
    w_surf: float  # [N] surface WOB the autodriller sees
    v_top: float  # [m/s] block velocity
    sat: bool  # the top-drive motor saturated


@nb.njit(cache=True, inline="always")
def sums_add(a, x, radius, dt):
    """:class:`StepSums` ``a`` with one more :class:`Substep` ``x`` (bit radius and Δt for the wear-flat work)."""
    return StepSums(
        min(a.om_min, x.om_bit),
        max(a.om_max, x.om_bit),
        a.om_sum + x.om_bit,
        a.n_stick + (x.om_bit <= 0.0),
        a.n_no_contact + (x.wob <= 0.0),
        a.n_sat + x.sat,
        a.tq_sum + x.t_string,
        max(a.tq_max, x.t_string),
        a.wob_sum + x.wob,
        a.tob_sum + x.tob,
        a.hl_sum + x.hl,
        a.wear_work + x.wob * abs(x.om_bit) * radius * dt,  # wear-flat work ∝ W · a · |Φ̇| · dt
        a.v_top_sum + x.v_top,
        a.wob_surf_sum + x.w_surf,
    )


@nb.njit(cache=True, inline="always")
def store_stats(st, a, x_start, x_end, inv_n):
    """Write :class:`StepSums` ``a`` of a step of 1/``inv_n`` substeps into :data:`STATS_DTYPE` record ``st``."""
    st.x_start, st.x_end = x_start, x_end
    st.om_min, st.om_max, st.om_mean = a.om_min, a.om_max, a.om_sum * inv_n
    st.stick, st.no_contact = a.n_stick * inv_n, a.n_no_contact * inv_n
    st.tq_mean, st.tq_max = a.tq_sum * inv_n, a.tq_max
    st.wob_mean, st.tob_mean, st.hl_mean = a.wob_sum * inv_n, a.tob_sum * inv_n, a.hl_sum * inv_n
    st.sat, st.wear_work = a.n_sat * inv_n, a.wear_work
    st.v_top_mean, st.wob_surf_mean = a.v_top_sum * inv_n, a.wob_surf_sum * inv_n


@nb.njit(cache=True, inline="always")
def add_heave(o, row, phase, t_s):
    """The block-position sensor moves with the vessel, the string does not (drill_env.rig.heave): add the heave
    at time ``t_s`` to the true row ``row`` (nothing on a fixed rig)."""
    if o.heave_amplitude_m > 0.0:
        row[CH.block_position_m] += vessel_heave_m(o.heave_amplitude_m, o.heave_omega, phase, t_s)


@nb.njit(cache=True, inline="always")
def write_true(o, block, hookload, torque, td_speed, wob, tob, bit_speed, bit_pos):
    """Write one row of true channels (:data:`~drill_env.sensing.channels.CHANNEL_TABLE`) into ``o`` (N_TRUE,):
    what both string models report at a sensor instant."""
    o[CH.block_position_m] = block
    o[CH.hookload_n] = hookload
    o[CH.surface_torque_nm] = torque
    o[CH.topdrive_speed_rad_per_s] = td_speed
    o[CH.wob_dh_n] = wob
    o[CH.tob_dh_nm] = tob
    o[CH.bit_speed_dh_rad_per_s] = bit_speed
    o[CH.bit_position_m] = bit_pos


@nb.njit(cache=True, inline="always")
def sample_true(o, p, s, om_top, v_top):
    """Write the true channels of lumped string state ``s`` into ``o`` (N_TRUE,)."""
    write_true(
        o, s.u_top, hookload_n(p.ka, p.ca, s.x, s.u_top, s.v, v_top),
        string_torque_nm(p.kt, p.ct, s.theta_top, s.phi, om_top, s.omega), om_top, s.wob, s.tob, s.omega, s.x,
    )  # fmt: skip


@nb.njit(cache=True)
def true_now(state, ids, out):
    """True channels of the lumped strings ``ids`` right now (after a reset), into ``out`` (len(ids), N_TRUE)."""
    for j in range(ids.shape[0]):
        es = state[ids[j]]
        g = es.rig_state
        sample_true(out[j], es.params, load_state(es.string), g.om_top, g.v_top)


@nb.njit(cache=True, error_model="numpy")
def advance_rig(i, o, state, surf, true_out, meas_out, sensors, plan, fast):
    """Advance string ``i`` by one control period in place (module docstring); arguments as :func:`control_step`,
    ``fast`` a compile-time constant (only one of the two sensing functions is compiled in)."""
    nb.literally(fast)
    chp, chs, sen, draws, lmask, buf = sensors
    # this string's sensor draws, when left to the loop (SensorBank.begin_deferred)
    run_plan(plan, i, sensors)
    dt, substeps, n_samples = o.dt, o.substeps, o.n_samples
    inv_n = 1.0 / (substeps * n_samples)
    es = state[i]
    p, r, g = es.params, es.rig, es.rig_state
    srf = surf[i]
    c = substep_consts(p, srf.shape[0], dt)
    s = load_state(es.string)
    q = load_rig(g)
    e = es.eps_pa
    alpha = dt / r.ad_filter_s if r.ad_filter_s > dt else 1.0
    x_start = s.x
    a = sums_start()
    for k in range(n_samples):
        for _ in range(substeps):
            # 1.–2. top drive and autodriller (rig_substep) on the string's torque and hook load at the top
            t_string = string_torque_nm(p.kt, p.ct, s.theta_top, s.phi, q.om_top, s.omega)
            hl = hookload_n(p.ka, p.ca, s.x, s.u_top, s.v, q.v_top)
            q, sat, w_surf = rig_substep(o, r, g, q, t_string, hl, alpha, dt)
            # 3. physics
            s = substep(p, c, e, q.v_top, q.om_top, 0.0, s, srf, dt)
            a = sums_add(
                a, Substep(s.omega, s.wob, s.tob, t_string, hl, w_surf, q.v_top, sat), p.bit.radius, dt
            )
        sample_true(true_out[i, k], p, s, q.om_top, q.v_top)
        add_heave(o, true_out[i, k], es.heave_phase, es.time_s + (k + 1) * o.sample_dt)
        if fast:  # a compile-time constant (literally): only one of the two calls is compiled in
            sense_sample_fast(chp, chs, sen, draws, lmask, buf, i, k, true_out, meas_out)
        else:
            sense_sample(chp, chs, sen, draws, lmask, buf, i, k, true_out, meas_out)
        q = rig_readings(meas_out[i, k], q)
    store_state(es.string, s)
    store_rig(g, q)
    store_stats(es.stats, a, x_start, s.x, inv_n)


# The per-sample sensing function is chosen when compiling (advance_rig's ``fast`` is a literal): calling the
# general sense_sample where every channel takes its fast path slows the loop (its out-of-line branch alone costs
# a third of the vector env's throughput), and passing the function from Python costs ~20 µs of dispatch a call.
# So four kernels from one factory: serial / parallel × fast-path sensing (SensorBank.all_fast) / general.


def _make_control_step(fast: bool, parallel: bool):
    """The control-step kernel for a sensor suite (``fast``: every channel on the fast path) over numba's threads
    (``parallel``) or one after the other: strings are independent, so the results are the same."""

    @nb.njit(cache=True, parallel=parallel, error_model="numpy")
    def control_step(o, state, surf, true_out, meas_out, sensors, plan):
        """Advance B strings by one control period in place (module docstring).

        Args:
            o: the :data:`LOOP_DTYPE` record; state: the per-string records (:func:`env_state_dtype`, B); surf:
            rock-surface memories (B, n_cells); true_out: (B, n_samples, N_TRUE) written; meas_out: (B, n_samples,
            C) the readings, NaN where missing (written); sensors: the bank's
            :class:`~drill_env.sensing._kernel.SensorArrays` of this step; plan: its
            :class:`~drill_env.sensing._kernel.StepDraws` (deferred: each string draws its sensor noise at the
            start of its body).
        """
        if parallel:  # read here so that the variants' cache keys differ (numba keys a closure by its cells)
            pass
        for i in nb.prange(state.shape[0]):
            advance_rig(i, o[0], state, surf, true_out, meas_out, sensors, plan, fast)

    return control_step


CONTROL_STEPS = {
    (fast, par): _make_control_step(fast, par) for fast in (False, True) for par in (False, True)
}
control_step = CONTROL_STEPS[False, False]


def control_step_for(all_fast: bool, parallel: bool):
    """The control-step kernel for a sensor suite (``SensorBank.all_fast``) and a thread choice."""
    return CONTROL_STEPS[bool(all_fast), bool(parallel)]
