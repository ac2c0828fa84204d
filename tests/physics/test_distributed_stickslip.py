"""Torsional stick-slip of the distributed string, against drillsim's published test case.

Reference: ExxonMobil's drillsim (Dixit et al., Open-Source-Drilling-Community/Dixit-Drillstring-Model-2023),
``Tests/Test Cases/Inclined_BHA``: input sheet ``Input/EM_drill_sim_input_sheet.xlsx`` (2,500 m of 5⅞" × 5.045"
pipe, 18.3 m of 4½" × 2½" HWDP, 83 m of 6" × 2" collars, 12¼" hole; vertical to 1,500 m, built to 60° at 2,100 m;
mud 13.436 ppg; μ_s = 0.5, μ = 0.25, Stribeck velocity 0.03 m/s; E = 210 GPa, G = 61 GPa; 40 m elements; top drive
ramped to 40 rpm in 1 s, 0.1 m/h) and its result figure ``Inclined_BHA.png``: stick-slip with the bit between 0 and
about 85–95 rpm, a cycle of about 3.8 s (11 cycles between 16.5 s and 58 s), the bit at rest about a quarter of it.
"""

from __future__ import annotations

import numpy as np
import pytest

from drill_env.params import BitParams, DrillString, PipeSection
from drill_env.params.geometry import physics_d5_string
from drill_env.physics.distributed import step_batch_distributed
from drill_env.physics.distributed_params import DistributedConfig, build_distributed
from drill_env.physics.distributed_sim import simulate_distributed
from drill_env.physics.distributed_state import DistributedState, set_steady_state, stack_models
from drill_env.physics.trajectory import Trajectory
from drill_env.physics.wellbore_friction import Wellbore
from drill_env.units import RPM

IN = 0.0254  # [m per inch]
PPG = 119.826  # [kg/m³ per ppg]
DT = 2e-3  # [s]


def drillsim_inclined_bha():  # type: ignore[no-untyped-def]
    mat = {"youngs_modulus_pa": 2.1e11, "shear_modulus_pa": 6.1e10, "density_kg_per_m3": 7850.0}
    secs = (
        PipeSection(length_m=83.062, od_m=6 * IN, id_m=2 * IN, kind="collar", **mat),
        PipeSection(length_m=18.3, od_m=4.5 * IN, id_m=2.5 * IN, kind="hwdp", **mat),
        PipeSection(length_m=2500.0, od_m=5.875 * IN, id_m=5.045 * IN, kind="pipe", **mat),
    )
    traj = Trajectory(np.array([0, 500, 1000, 1500, 2100, 2500, 4000.0]), np.array([0, 0, 0, 0, 60, 60, 60.0]),
                      np.zeros(7))  # fmt: skip
    string = DrillString(secs, mud_density_kg_per_m3=13.436 * PPG, trajectory=traj)
    wb = Wellbore(casing_id_m=12.25 * IN, open_hole_diameter_m=12.25 * IN, friction_cased=0.25, friction_open=0.25,
                  static_friction_ratio=2.0, stribeck_velocity_m_per_s=0.03)  # fmt: skip
    return build_distributed(string, BitParams(radius_m=6.125 * IN), wellbore=wb,
                             config=DistributedConfig(element_length_m=40.0))  # fmt: skip


def _bit_rpm_series(m, duration_s: float = 60.0):  # type: ignore[no-untyped-def]
    params, grid = stack_models([m])
    st = DistributedState.for_models([m])
    set_steady_state(st, 0, m, top_speed_m_per_s=0.0, rotary_speed_rad_per_s=0.0, rock_energy_pa=None,
                     clearance_m=0.0)  # fmt: skip
    kw = {"rock_energy_pa": np.array([13.8e6]), "top_speed_m_per_s": np.array([0.1 / 3600.0]), "dt_s": DT}
    for k in range(100):  # the ramp to 40 rpm in 1 s
        step_batch_distributed(st, params, grid, rotary_speed_rad_per_s=np.array([40 * RPM * (k + 1) / 100]),
                               n_steps=5, **kw)  # fmt: skip
    rec = step_batch_distributed(st, params, grid, rotary_speed_rad_per_s=np.array([40 * RPM]),
                                 n_steps=int((duration_s - 1.0) / DT), record_every=5, **kw)[0]  # fmt: skip
    t = 1.0 + np.arange(1, rec.shape[0] + 1) * 5 * DT
    return t, rec[:, 3] / RPM, rec


def _cycle_peaks(t: np.ndarray, rpm: np.ndarray, above: float, gap_s: float) -> tuple[np.ndarray, np.ndarray]:
    idx = [
        i for i in range(1, rpm.size - 1) if rpm[i] >= rpm[i - 1] and rpm[i] > rpm[i + 1] and rpm[i] > above
    ]
    sel: list[int] = []
    for i in idx:
        if not sel or t[i] - t[sel[-1]] > gap_s:
            sel.append(i)
        elif rpm[i] > rpm[sel[-1]]:
            sel[-1] = i
    return t[sel], rpm[sel]


def test_drillsim_inclined_bha_stick_slip() -> None:
    t, rpm, _ = _bit_rpm_series(drillsim_inclined_bha())
    k = t > 20.0
    tp, peaks = _cycle_peaks(t[k], rpm[k], 60.0, 1.5)
    period = float(np.mean(np.diff(tp)))
    assert period == pytest.approx(3.8, rel=0.10)
    assert 75.0 < float(np.median(peaks)) < 105.0
    stuck = float(np.mean(rpm[k] <= 0.0))
    assert 0.1 < stuck < 0.45
    assert float(np.mean(rpm[k])) == pytest.approx(40.0, rel=0.05)  # the bit keeps the top drive's mean speed


def test_without_velocity_weakening_the_same_string_does_not_stick() -> None:
    """Plain Coulomb (no Stribeck decay, μ_s = μ): the drillsim case rotates without stick-slip, as expected of a
    friction law without negative damping."""
    m = drillsim_inclined_bha()
    wb = Wellbore(
        casing_id_m=12.25 * IN, open_hole_diameter_m=12.25 * IN, friction_cased=0.25, friction_open=0.25
    )
    m2 = build_distributed(m.string, m.bit, wellbore=wb, config=m.config)
    t, rpm, _ = _bit_rpm_series(m2, 40.0)
    assert float(np.min(rpm[t > 20.0])) > 5.0


def test_long_vertical_string_sticks_at_low_rpm_on_bottom() -> None:
    """docs/physics.md §D.5 string on bottom at 30 rpm, ε = 110 MPa: the bit–rock law (with its delay) makes the bit stall
    repeatedly and overshoot the top-drive speed; at 100 rpm and ε = 60 MPa it drills smoothly."""
    m = build_distributed(physics_d5_string())
    kw = {
        "dt_s": DT,
        "top_speed_m_per_s": 10.0 / 3600.0,
        "axial_kick_m": 1e-4,
        "model": m,
        "record_every": 10,
    }
    slow = simulate_distributed(duration_s=120.0, rotary_speed_rad_per_s=30 * RPM, rock_energy_pa=110e6, **kw)  # type: ignore[arg-type]
    k = slow.t > 60.0
    assert np.mean(slow.omega[k] <= 0.0) > 0.1
    assert np.max(slow.omega[k]) > 2.0 * 30 * RPM
    fast = simulate_distributed(duration_s=120.0, rotary_speed_rad_per_s=100 * RPM, rock_energy_pa=60e6, **kw)  # type: ignore[arg-type]
    assert np.min(fast.omega[fast.t > 60.0]) > 0.8 * 100 * RPM
