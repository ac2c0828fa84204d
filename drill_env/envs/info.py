"""The ``info`` of every step (and reset) as one named record per env: the truth beside what the rig and the
estimator see, the reward terms and the episode flags.

:data:`INFO_TABLE` is the single table of keys (name, unit, meaning, the stage that writes it, NaN policy, numpy
type); the ``reward_<term>`` and ``cost_<term>`` rows are generated from :data:`~drill_env.envs.rewards.REWARD_TABLE`
and :data:`~drill_env.envs.rewards.COST_TABLE`. :data:`INFO_DTYPE` is the record the compiled step writes
(:func:`write_info`: ``f.rop_true_m_per_h = …``). Conversion to Gymnasium's ``info`` dicts is in
:mod:`drill_env.envs.spaces`. Reset and step report the same keys with the same types. A new key: a row here and
its line in :func:`write_info`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np
from numba import literal_unroll

from drill_env.envs.rewards import COST_KEYS, COST_TABLE, REWARD_KEYS, REWARD_TABLE, total
from drill_env.physics.depth import corrected_md_c
from drill_env.tables import Field, names, record_dtype
from drill_env.units import KN, KNM, M_PER_H, MM_PER_M, MPA, RPM

_R, _C = "finish_step: reward_terms", "finish_step: cost_terms"
_EST = "the estimator (drill_env.envs.estimator)"
_TRUTH = "finish_step: the truth (state and step statistics)"
_VIEW = "finish_step: the rig's view (step means of the sensed channels)"
_STATS = "rig loop: step statistics (STATS_DTYPE)"
_FLAG = "finish_step: episode_end"
_DH_NAN = "NaN without a downhole sub (the key is then not reported)"

INFO_TABLE: tuple[Field, ...] = (
    *(Field(f"reward_{r.name}", r.unit, f"reward term: {r.meaning}", _R) for r in REWARD_TABLE),
    Field("cost", "-", "constraint channel: " + " + ".join(COST_KEYS), _C),
    *(Field(f"cost_{r.name}", r.unit, r.meaning, _C) for r in COST_TABLE),
    Field(
        "cost_per_metre_usd",
        "USD/m",
        "Bourgoyne's eq. 1.16 so far: rig time, bit by wear, a trip once worn out (no stall or expected-trip "
        "charge; the objective is drilling_cost_per_metre_usd)",
        _C,
    ),
    Field(
        "drilling_cost_usd",
        "USD",
        "the bit run's cost so far C(t): rig time with stall recovery, bit by wear, the run's trip accrued with "
        "time and whole at the end (DrillingEconomics)",
        _C,
    ),
    Field(
        "drilling_cost_per_metre_usd",
        "USD/m",
        "the economic objective Φ(t) = C(t) / max(metres, min_footage_m) (reward_mode cost_per_metre)",
        _C,
    ),
    Field("rop_true_m_per_h", "m/h", "true ROP: bit advance over the step", _TRUTH),
    Field("rop_est_m_per_h", "m/h", "the estimator's ROP", _EST),
    Field("rop_measured_m_per_h", "m/h", "raw ROP: measured-depth difference over the step", _VIEW),
    Field("rop_est_error_m_per_h", "m/h", "estimated minus true ROP", _EST),
    Field(
        "rop_est_std_m_per_h",
        "m/h",
        "the estimator's ROP standard deviation",
        _EST,
        "NaN when the estimator reports none (no covariance)",
    ),
    Field("bit_depth_true_m", "m", "true bit depth", _TRUTH),
    Field("md_measured_m", "m", "measured depth (tally + block travel)", _VIEW, "held through a full outage"),
    Field("md_corrected_m", "m", "elongation-corrected depth (paper eq. 24)", _EST),
    Field(
        "md_raw_m", "m", "measured depth before heave compensation (= md_measured_m on a fixed rig)", _VIEW
    ),
    Field("rop_raw_m_per_h", "m/h", "raw ROP from the uncompensated measured depth", _VIEW),
    Field("md_error_uncorrected_m", "m", "measured minus true depth", _VIEW),
    Field("md_error_corrected_m", "m", "corrected minus true depth", _EST),
    Field("dl_dyn_true_m", "m", "true dynamic elongation", _TRUTH),
    Field("dl_dyn_est_m", "m", "the estimator's dynamic elongation", _EST),
    Field("stick_slip_index", "-", "(ω_max − ω_min)/(2 ω_mean) of the bit over the step, capped", _TRUTH),
    Field("stick_fraction", "-", "fraction of the step with the bit stuck", _STATS),
    Field("bit_speed_min_rpm", "rpm", "bit speed, minimum over the step", _STATS),
    Field("bit_speed_max_rpm", "rpm", "bit speed, maximum over the step", _STATS),
    Field("bit_speed_mean_rpm", "rpm", "bit speed, mean over the step", _STATS),
    Field("off_contact_fraction", "-", "fraction of the step without bit–rock contact", _STATS),
    Field("wob_true_kn", "kN", "true downhole WOB, mean over the step", _STATS),
    Field(
        "wob_surface_naive_kn",
        "kN",
        "surface WOB a driller reads: tared off-bottom minus sensed on-bottom hook load",
        _VIEW,
    ),
    Field(
        "wob_corrected_kn",
        "kN",
        "WOB from the paper's correction of the sensed hook load (eqs. 3–9, torque & drag)",
        "finish_step (lumped) / BatchDrillingSim._correct_wob (distributed)",
        "NaN when the correction has no solution",
    ),
    Field("wob_setpoint_kn", "kN", "WOB setpoint after the slew limit", "pre_step"),
    Field("rpm_setpoint", "rpm", "RPM setpoint after the slew limit", "pre_step"),
    Field("tob_true_knm", "kN·m", "true torque on bit, mean over the step", _STATS),
    Field("surface_torque_true_knm", "kN·m", "true surface torque, mean over the step", _STATS),
    Field("surface_torque_max_knm", "kN·m", "true surface torque, maximum over the step", _STATS),
    Field("torque_over_limit", "-", "mean surface torque above the rig's limit", _STATS, dtype="?"),
    Field(
        "topdrive_saturated_fraction", "-", "fraction of the step with the top-drive motor saturated", _STATS
    ),
    Field("mse_mpa", "MPa", "Teale mechanical specific energy from the true downhole means", _TRUTH),
    Field("wear_flat_mm", "mm", "bit wear-flat length", "finish_step: wear"),
    Field("rock_energy_mpa", "MPa", "intrinsic specific energy ε of the layer at the bit", _TRUTH),
    Field(
        "phase",
        "-",
        "0 drilling, 1 pick-up, 2 in slips, 3 slack-off",
        "pre_step: connection_phase",
        dtype="i8",
    ),
    Field("time_s", "s", "time since reset", "finish_step"),
    Field("worn_out", "-", "the bit is worn out (terminates)", _FLAG, dtype="?"),
    Field("torque_trip", "-", "mean torque above trip factor × limit (terminates)", _FLAG, dtype="?"),
    Field(
        "n_action_clipped",
        "-",
        "actions clipped into the box so far this episode",
        "the env shell",
        dtype="i8",
    ),
    Field(
        "wob_downhole_kn", "kN", "downhole sub: telemetered WOB (only with a downhole sub)", _VIEW, _DH_NAN
    ),
    Field(
        "tob_downhole_knm", "kN·m", "downhole sub: telemetered TOB (only with a downhole sub)", _VIEW, _DH_NAN
    ),
    Field(
        "bit_rpm_downhole",
        "rpm",
        "downhole sub: telemetered bit speed (only with a downhole sub)",
        _VIEW,
        _DH_NAN,
    ),
)
# (key, numpy type, unit, meaning): the table's public form before issue 22
INFO_FIELDS: tuple[tuple[str, str, str, str], ...] = tuple(
    (f.name, f.dtype, f.unit, f.meaning) for f in INFO_TABLE
)
INFO_KEYS = names(INFO_TABLE)
DOWNHOLE_INFO_KEYS = INFO_KEYS[-3:]
INFO_DTYPE = record_dtype(INFO_TABLE)
PHASE_NAMES = ("drilling", "pick-up", "in slips", "slack-off")  # info["phase"] values


def info_keys(has_downhole: bool) -> tuple[str, ...]:
    """The keys a config reports: the downhole-sub entries only when the sensors have one."""
    return INFO_KEYS if has_downhole else INFO_KEYS[: -len(DOWNHOLE_INFO_KEYS)]


class RigView(NamedTuple):
    """What the rig saw over the step (SI): measured depths, raw ROPs, the step-mean hook load, the downhole sub's
    step means (kN, kN·m, rpm; NaN without one)."""

    md_end: float  # [m] measured depth at the step end (heave compensated)
    md_raw: float  # [m] and uncompensated
    rop_meas: float  # [m/s] measured-depth difference over the step
    rop_raw: float  # [m/s] from the uncompensated depth
    hookload: float  # [N] step mean of the sensed hook load
    downhole: tuple[float, float, float]


class Truth(NamedTuple):
    """The truth of the step (SI)."""

    rop: float  # [m/s] bit advance over the step
    depth: float  # [m] drilled since reset
    dl_dyn: float  # [m] true dynamic elongation
    ssi: float  # [-] stick-slip severity
    eps: float  # [Pa] ε of the layer at the bit


class Outcome(NamedTuple):
    """Reward and cost terms (table order), the cost per metre and the end flags of the step."""

    rewards: tuple[float, ...]  # REWARD_TABLE order
    costs: tuple[float, ...]  # COST_TABLE order
    cpm: float  # [USD/m] Bourgoyne's eq. 1.16 so far
    cost_usd: float  # [USD] the bit run's cost C(t)
    objective: float  # [USD/m] Φ(t)
    worn: bool
    trip: bool


@nb.njit(cache=True, inline="always")
def write_terms(f, out):
    """The ``reward_<term>`` and ``cost_<term>`` fields and ``cost`` of info record ``f`` from :class:`Outcome`."""
    j = 0
    for key in literal_unroll(REWARD_KEYS):
        f[key] = out.rewards[j]
        j += 1
    j = 0
    for key in literal_unroll(COST_KEYS):
        f[key] = out.costs[j]
        j += 1
    f.cost = total(out.costs)
    f.cost_per_metre_usd = out.cpm
    f.drilling_cost_usd = out.cost_usd
    f.drilling_cost_per_metre_usd = out.objective
    f.worn_out, f.torque_trip = out.worn, out.trip


@nb.njit(cache=True, inline="always")
def write_info(f, cfg, es, view, truth, out):
    """Fill the info record ``f`` (:data:`INFO_TABLE`) of env record ``es`` from the step's :class:`RigView`,
    :class:`Truth` and :class:`Outcome` (``cfg``: the settings record)."""
    st, ex, hole0 = es.stats, es.est, cfg.hole_depth0_m
    write_terms(f, out)
    f.rop_true_m_per_h = truth.rop * M_PER_H
    f.rop_est_m_per_h = ex[0] * M_PER_H
    f.rop_measured_m_per_h = view.rop_meas * M_PER_H
    f.rop_est_error_m_per_h = (ex[0] - truth.rop) * M_PER_H
    f.rop_est_std_m_per_h = ex[1] * M_PER_H if ex[1] >= 0.0 else np.nan  # negative: not reported
    f.bit_depth_true_m = hole0 + truth.depth
    md_corr = corrected_md_c(view.md_end, cfg.dl_static_m, ex[3])
    f.md_measured_m = view.md_end
    f.md_corrected_m = md_corr
    f.md_error_uncorrected_m = view.md_end - (hole0 + truth.depth)
    f.md_error_corrected_m = md_corr - (hole0 + truth.depth)
    f.dl_dyn_true_m = truth.dl_dyn
    f.dl_dyn_est_m = ex[3]
    f.stick_slip_index = truth.ssi
    f.stick_fraction = st.stick
    f.bit_speed_min_rpm = st.om_min / RPM
    f.bit_speed_max_rpm = st.om_max / RPM
    f.bit_speed_mean_rpm = st.om_mean / RPM
    f.off_contact_fraction = st.no_contact
    f.wob_true_kn = st.wob_mean / KN
    f.wob_surface_naive_kn = (es.hl_tare_n - view.hookload) / KN
    f.wob_corrected_kn = es.wob_corrected_n / KN
    f.wob_setpoint_kn = es.rig_state.wob_setpoint_n / KN
    f.rpm_setpoint = es.rpm_set
    f.tob_true_knm = st.tob_mean / KNM
    f.surface_torque_true_knm = st.tq_mean / KNM
    f.surface_torque_max_knm = st.tq_max / KNM
    f.torque_over_limit = st.tq_mean > cfg.torque_limit_nm
    f.topdrive_saturated_fraction = st.sat
    # Teale mechanical specific energy W/(π a²) + T Ω/(π a² V) from the true downhole means
    radius = es.params.bit.radius
    area = math.pi * radius * radius
    f.mse_mpa = (st.wob_mean / area + st.tob_mean * st.om_mean / (area * max(truth.rop, 1e-6))) / MPA
    f.wear_flat_mm = es.wear_flat_m * MM_PER_M
    f.rock_energy_mpa = truth.eps / MPA
    f.phase = es.phase
    f.time_s = es.time_s
    f.n_action_clipped = es.n_clipped
    f.wob_downhole_kn, f.tob_downhole_knm, f.bit_rpm_downhole = view.downhole
    f.md_raw_m = view.md_raw
    f.rop_raw_m_per_h = view.rop_raw * M_PER_H


__all__ = [
    "DOWNHOLE_INFO_KEYS",
    "INFO_DTYPE",
    "INFO_FIELDS",
    "INFO_KEYS",
    "INFO_TABLE",
    "PHASE_NAMES",
    "info_keys",
    "write_info",
]
