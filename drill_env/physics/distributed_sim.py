"""One distributed string from its steady state: :func:`simulate_distributed`, the analogue of ``simulate_lumped``.

The run starts at the kernel's exact steady state for the imposed top speeds
(:func:`~drill_env.physics.distributed_state.set_steady_state`, on bottom when ``rock_energy_pa`` is given and
``on_bottom``), plus an optional axial kick of the bit node, and is advanced by the batch kernel of
:mod:`drill_env.physics.distributed` with one string.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drill_env.params.geometry import physics_d5_string
from drill_env.physics.distributed import REC_FIELDS, step_batch_distributed
from drill_env.physics.distributed_check import check_dt
from drill_env.physics.distributed_params import DistributedModel, build_distributed
from drill_env.physics.distributed_state import DistributedState, set_steady_state, stack_models


@dataclass(frozen=True)
class DistributedResult:
    """Time series of :func:`simulate_distributed` (sample 0 is the initial state); SI units as REC_FIELDS."""

    t: np.ndarray  # [s]
    x: np.ndarray  # [m] bit position
    v: np.ndarray  # [m/s] bit velocity
    phi: np.ndarray  # [rad] bit angle
    omega: np.ndarray  # [rad/s] bit angular velocity
    wob: np.ndarray  # [N] downhole WOB
    tob: np.ndarray  # [N·m] torque on bit
    hookload: np.ndarray  # [N] at the top (after wave travel)
    surface_torque: np.ndarray  # [N·m] at the top drive
    elongation: np.ndarray  # [m] integrated strain u(L) − u(0)
    u_top: np.ndarray  # [m]
    theta_top: np.ndarray  # [rad]
    steady: dict[str, float]  # the initial steady state
    model: DistributedModel
    state: DistributedState  # the final state

    @property
    def stick_fraction(self) -> float:
        """Fraction of samples with the bit stuck (ω = 0)."""
        return float(np.mean(self.omega <= 0.0))


def simulate_distributed(
    *,
    duration_s: float,
    dt_s: float,
    top_speed_m_per_s: float,
    rotary_speed_rad_per_s: float,
    rock_energy_pa: float,
    axial_kick_m: float = 0.0,
    model: DistributedModel | None = None,
    pump_rate_m3_per_s: float = 0.0,
    on_bottom: bool = True,
    record_every: int = 1,
) -> DistributedResult:
    """Simulate one distributed string from its steady state for the imposed top speeds plus an axial kick.

    Args:
        duration_s: simulated time. # [s]
        dt_s: substep, inside :func:`~drill_env.physics.distributed_check.check_dt`'s range. # [s]
        top_speed_m_per_s: V0, block velocity. # [m/s]
        rotary_speed_rad_per_s: Ω0, top-drive speed (> 0 on bottom). # [rad/s]
        rock_energy_pa: ε (> 0). # [Pa]
        axial_kick_m: initial displacement of the bit node added to the steady state, in [-1, 1]. # [m]
        model: the discretised string; ``None``: :func:`~drill_env.params.geometry.physics_d5_string` with the
            default bit, wellbore, mud and config.
        pump_rate_m3_per_s: pump rate, ≥ 0. # [m³/s]
        on_bottom: start drilling (True) or rotating off bottom.
        record_every: keep every k-th substep.
    """
    m = build_distributed(physics_d5_string()) if model is None else model
    if not isinstance(m, DistributedModel):
        raise ValueError(f"model must be a DistributedModel or None, got {type(m).__name__}")
    for name, val in (("duration_s", duration_s), ("rock_energy_pa", rock_energy_pa)):
        if not (math.isfinite(val) and val > 0.0):
            raise ValueError(f"{name} must be finite and > 0, got {val!r}")
    if not (math.isfinite(rotary_speed_rad_per_s) and rotary_speed_rad_per_s >= 0.0) or (
        on_bottom and rotary_speed_rad_per_s <= 0.0
    ):
        raise ValueError(
            f"rotary_speed_rad_per_s must be finite and > 0 rad/s on bottom (>= 0 off), got {rotary_speed_rad_per_s!r}"
        )
    if not math.isfinite(top_speed_m_per_s) or abs(top_speed_m_per_s) > 10.0:
        raise ValueError(f"top_speed_m_per_s must be finite and in [-10, 10] m/s, got {top_speed_m_per_s!r}")
    if not math.isfinite(axial_kick_m) or abs(axial_kick_m) > 1.0:
        raise ValueError(f"axial_kick_m must be finite and in [-1, 1] m, got {axial_kick_m!r}")
    if not (math.isfinite(pump_rate_m3_per_s) and 0.0 <= pump_rate_m3_per_s <= 1.0):
        raise ValueError(f"pump_rate_m3_per_s must be in [0, 1] m³/s, got {pump_rate_m3_per_s!r}")
    if not (isinstance(record_every, int) and record_every >= 1):
        raise ValueError(f"record_every must be an integer >= 1, got {record_every!r}")
    check_dt(dt_s, m, rock_energy_pa, 4.0 * max(rotary_speed_rad_per_s, 1.0))
    params, grid = stack_models([m])
    state = DistributedState.for_models([m])
    ss = set_steady_state(state, 0, m, top_speed_m_per_s=top_speed_m_per_s,
                          rotary_speed_rad_per_s=rotary_speed_rad_per_s,
                          rock_energy_pa=rock_energy_pa if on_bottom else None,
                          pump_rate_m3_per_s=pump_rate_m3_per_s)  # fmt: skip
    n = m.n_elements
    state.u[0, n] += axial_kick_m
    r0 = state.rec[0]
    first = [state.u[0, n], state.v[0, n], state.phi[0, n], state.omega[0, n], r0["wob"], r0["tob"],
             r0["hookload"], r0["surface_torque"], state.u[0, n] - state.u[0, 0], state.u[0, 0], state.phi[0, 0]]  # fmt: skip
    rec = step_batch_distributed(
        state, params, grid, rock_energy_pa=np.array([rock_energy_pa]), top_speed_m_per_s=np.array([top_speed_m_per_s]),
        rotary_speed_rad_per_s=np.array([rotary_speed_rad_per_s]), dt_s=dt_s, n_steps=int(round(duration_s / dt_s)),
        pump_rate_m3_per_s=np.array([pump_rate_m3_per_s]), record_every=record_every,
    )[0]  # fmt: skip
    cols = np.vstack([np.array(first, dtype=float)[None, :], rec])
    t = np.arange(cols.shape[0]) * dt_s * record_every
    return DistributedResult(t=t, **{f: cols[:, k].copy() for k, f in enumerate(REC_FIELDS)}, steady=ss, model=m,
                             state=state)  # fmt: skip
