"""Physics: the RGD lumped string with bit–rock law and delay, stability, formation, static and dynamic elongation,
soft-string torque & drag and the WOB-from-hook-load correction. Never imports gymnasium.

Public API:

* :func:`simulate_lumped` (paper eqs. 14–21) and the batch kernel :func:`step_batch` with :class:`LumpedState`;
* :func:`linearize`, :func:`rightmost_root` (docs/physics.md §A.6);
* :class:`Formation`, :class:`Layer`, :func:`paper_time_varying_rock_energy`;
* :func:`static_elongation` (paper eqs. 10–13), :class:`ThermalProfile`;
* :class:`Trajectory`, :func:`torque_drag` (hook load, surface torque);
* :func:`correct_wob`, :func:`correct_wob_series` (paper §2.1, eqs. 3–9, Fig. 1);
* :func:`dynamic_elongation_from_force` (eq. 22), :func:`corrected_md` (eq. 24), :func:`md_tilde` (eq. 35);
* distributed string (docs/physics.md §D): :func:`build_distributed` (:class:`DistributedConfig`, :class:`Wellbore`,
  :class:`MudRheology`) → :class:`DistributedModel`; :func:`simulate_distributed`; the batch kernel
  :func:`step_batch_distributed` over :class:`DistributedState` with :func:`stack_models` and
  :func:`set_distributed_steady_state`; :func:`max_stable_dt_s_distributed` / :func:`check_dt_distributed`.
"""

from drill_env.physics.bitrock import steady_state
from drill_env.physics.depth import (
    corrected_md,
    dynamic_elongation_from_force,
    dynamic_elongation_lumped,
    md_tilde,
    string_compliance_m_per_n,
)
from drill_env.physics.distributed import REC_FIELDS as DISTRIBUTED_REC_FIELDS
from drill_env.physics.distributed import SubstepOut, step_batch_distributed
from drill_env.physics.distributed_check import check_dt as check_dt_distributed
from drill_env.physics.distributed_check import closed_form_frequencies, discrete_frequencies
from drill_env.physics.distributed_check import max_stable_dt_s as max_stable_dt_s_distributed
from drill_env.physics.distributed_params import (
    DistributedConfig,
    DistributedModel,
    build_distributed,
    j_well_trajectory,
)
from drill_env.physics.distributed_sim import DistributedResult, simulate_distributed
from drill_env.physics.distributed_state import DistributedState, stack_models
from drill_env.physics.distributed_state import set_steady_state as set_distributed_steady_state
from drill_env.physics.formation import Formation, Layer, paper_time_varying_rock_energy
from drill_env.physics.hydraulics import MudRheology, annular_flow, hydraulic_load_per_m
from drill_env.physics.lumped import LumpedResult, LumpedState, simulate_lumped, step_batch
from drill_env.physics.stability import linearize, rightmost_root
from drill_env.physics.static_elongation import StaticElongationResult, ThermalProfile, static_elongation
from drill_env.physics.torque_drag import OPERATIONS, TorqueDragModel, TorqueDragResult, torque_drag
from drill_env.physics.trajectory import Trajectory, TrajectoryElements
from drill_env.physics.wellbore_friction import Wellbore
from drill_env.physics.wob_correction import (
    WobCorrectionError,
    WobCorrectionResult,
    WobCorrector,
    WobSeriesResult,
    correct_wob,
    correct_wob_series,
)

__all__ = [
    "DISTRIBUTED_REC_FIELDS",
    "OPERATIONS",
    "DistributedConfig",
    "DistributedModel",
    "DistributedResult",
    "DistributedState",
    "Formation",
    "Layer",
    "LumpedResult",
    "LumpedState",
    "MudRheology",
    "StaticElongationResult",
    "SubstepOut",
    "ThermalProfile",
    "TorqueDragModel",
    "TorqueDragResult",
    "Trajectory",
    "TrajectoryElements",
    "Wellbore",
    "WobCorrectionError",
    "WobCorrectionResult",
    "WobCorrector",
    "WobSeriesResult",
    "annular_flow",
    "build_distributed",
    "check_dt_distributed",
    "closed_form_frequencies",
    "correct_wob",
    "correct_wob_series",
    "corrected_md",
    "discrete_frequencies",
    "dynamic_elongation_from_force",
    "dynamic_elongation_lumped",
    "hydraulic_load_per_m",
    "j_well_trajectory",
    "linearize",
    "max_stable_dt_s_distributed",
    "md_tilde",
    "paper_time_varying_rock_energy",
    "rightmost_root",
    "set_distributed_steady_state",
    "simulate_distributed",
    "simulate_lumped",
    "stack_models",
    "static_elongation",
    "steady_state",
    "step_batch",
    "step_batch_distributed",
    "string_compliance_m_per_n",
    "torque_drag",
]
