"""The env-innermost (structure-of-arrays) batch path of the distributed kernel equals the scalar path bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from drill_env.params.geometry import physics_d5_string
from drill_env.physics.distributed import step_batch_distributed
from drill_env.physics.distributed_params import DistributedConfig, build_distributed, j_well_trajectory
from drill_env.physics.distributed_soa import soa_flags
from drill_env.physics.distributed_state import DistributedState, set_steady_state, stack_models
from drill_env.physics.wellbore_friction import Wellbore

DT = 2e-3  # [s]
FIELDS = ("u", "v", "phi", "omega", "surf")


def _batch(wellbore: Wellbore, b: int, normal_force: str = "dynamic"):  # type: ignore[no-untyped-def]
    cfg = DistributedConfig(element_length_m=60.0, normal_force=normal_force)
    m = build_distributed(physics_d5_string(3800.0, 200.0, trajectory=j_well_trajectory()), wellbore=wellbore,
                          config=cfg)  # fmt: skip
    params, grid = stack_models([m] * b)
    states = []
    for _ in range(2):
        st = DistributedState.for_models([m] * b)
        for i in range(b):
            set_steady_state(st, i, m, top_speed_m_per_s=20.0 / 3600.0, rotary_speed_rad_per_s=12.0,
                             rock_energy_pa=60e6)  # fmt: skip
            st.u[i, m.n_elements] += 1e-4 * (1 + i)  # a kick: the strings leave the steady state differently
        states.append(st)
    return params, grid, states


def _run(st, params, grid, soa: bool, b: int, n: int = 1500) -> None:  # type: ignore[no-untyped-def]
    step_batch_distributed(st, params, grid, rock_energy_pa=np.linspace(40e6, 90e6, b),
                           top_speed_m_per_s=np.linspace(0.0, 60.0, b) / 3600.0,
                           rotary_speed_rad_per_s=np.linspace(0.5, 15.0, b), dt_s=DT, n_steps=n, soa=soa)  # fmt: skip


@pytest.mark.parametrize(
    ("wellbore", "normal_force", "b"),
    [
        (Wellbore(friction_cased=0.25, friction_open=0.25), "dynamic", 5),  # padding: 5 envs in a block of 8
        (Wellbore(friction_cased=0.3, friction_open=0.3, static_friction_ratio=1.5,
                  stribeck_velocity_m_per_s=0.03), "dynamic", 9),  # Stribeck decay, 9 envs in a block of 16
        (Wellbore(friction_cased=0.2, friction_open=0.25), "static", 3),
    ],
)  # fmt: skip
def test_soa_equals_scalar_bit_for_bit(wellbore: Wellbore, normal_force: str, b: int) -> None:
    params, grid, (a, c) = _batch(wellbore, b, normal_force)
    assert soa_flags(params) is not None
    _run(a, params, grid, False, b)
    _run(c, params, grid, True, b)
    assert np.ptp(a.omega[:, params[0]["n_el"]]) > 1.0  # the strings went different ways (the test can fail)
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(a, f), getattr(c, f), err_msg=f)
    for f in a.rec.dtype.names:
        np.testing.assert_array_equal(a.rec[f], c.rec[f], err_msg=f)


def test_soa_falls_back_for_mixed_element_counts() -> None:
    s = physics_d5_string(3800.0, 200.0, trajectory=j_well_trajectory())
    m1 = build_distributed(s, config=DistributedConfig(element_length_m=60.0))
    m2 = build_distributed(s, config=DistributedConfig(element_length_m=100.0))
    params, _ = stack_models([m1, m2])
    assert soa_flags(params) is None
