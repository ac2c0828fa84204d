"""Distributed string in a deviated well: static agreement with torque & drag, friction, hydraulics, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from drill_env.params import DrillString, PipeSection
from drill_env.params.geometry import physics_d5_string
from drill_env.physics import correct_wob, static_elongation, torque_drag
from drill_env.physics.distributed import step_batch_distributed
from drill_env.physics.distributed_check import check_dt
from drill_env.physics.distributed_params import DistributedConfig, build_distributed, j_well_trajectory
from drill_env.physics.distributed_sim import simulate_distributed
from drill_env.physics.distributed_state import (
    DistributedState,
    node_hydraulic_loads,
    set_steady_state,
    stack_models,
)
from drill_env.physics.hydraulics import MudRheology, annular_flow, hydraulic_load_per_m
from drill_env.physics.static_elongation import ThermalProfile
from drill_env.physics.trajectory import Trajectory
from drill_env.physics.wellbore_friction import Wellbore, node_friction

MU = 0.25
DT = 2e-3  # [s]


@pytest.fixture(scope="module")
def jwell():  # type: ignore[no-untyped-def]
    traj = j_well_trajectory()
    s = physics_d5_string(3800.0, 200.0, trajectory=traj)
    return traj, s, build_distributed(s, wellbore=Wellbore(friction_cased=MU, friction_open=MU))


def _batch(m):  # type: ignore[no-untyped-def]
    params, grid = stack_models([m])
    return params, grid, DistributedState.for_models([m])


def _step(st, params, grid, n, v_top=0.0, om_top=0.0, eps=1e8, q=0.0, every=0):  # type: ignore[no-untyped-def]
    return step_batch_distributed(st, params, grid, rock_energy_pa=np.array([eps]), top_speed_m_per_s=np.array([v_top]),
                                  rotary_speed_rad_per_s=np.array([om_top]), dt_s=DT, n_steps=n,
                                  pump_rate_m3_per_s=np.array([q]), record_every=every)  # fmt: skip


def test_rotating_off_bottom_matches_torque_drag(jwell) -> None:  # type: ignore[no-untyped-def]
    """Hanging still, then the top drive starts: after the transient the hook load and the surface torque are the
    soft-string values within 0.5 % (the damping acts on the motion relative to the rig's: no steady load)."""
    traj, s, m = jwell
    params, grid, st = _batch(m)
    set_steady_state(st, 0, m, top_speed_m_per_s=0.0, rotary_speed_rad_per_s=0.0, rock_energy_pa=None)
    om = 10.0
    rec = _step(st, params, grid, 100_000, om_top=om, every=100)[0]  # 200 s
    td = torque_drag(traj, s, operation="rotating_off_bottom", friction_factor=MU)
    assert rec[-1, 6] == pytest.approx(td.hookload_n, rel=0.005)
    assert rec[-1, 7] == pytest.approx(td.surface_torque_nm, rel=0.005)
    # the static stretch is the static elongation (tension + drag, no pressure or thermal terms)
    se = static_elongation(s, trajectory=traj, friction_factor=MU, operation="rotating_off_bottom",
                           delta_p_inner_pa=0.0, delta_p_outer_pa=0.0, thermal=ThermalProfile.none())  # fmt: skip
    assert rec[-1, 8] == pytest.approx(se.total, rel=1e-3)


def test_steady_drilling_matches_torque_drag(jwell) -> None:  # type: ignore[no-untyped-def]
    traj, s, m = jwell
    v0, om = 20.0 / 3600.0, 12.0
    r = simulate_distributed(model=m, duration_s=30.0, dt_s=DT, top_speed_m_per_s=v0, rotary_speed_rad_per_s=om,
                             rock_energy_pa=60e6, record_every=100)  # fmt: skip
    ss = r.steady
    td = torque_drag(
        traj, s, operation="drilling", friction_factor=MU, wob_n=ss["wob_n"], tob_nm=ss["tob_nm"]
    )
    for hook, torque in ((ss["hookload_n"], ss["surface_torque_nm"]), (r.hookload[-1], r.surface_torque[-1])):
        assert hook == pytest.approx(td.hookload_n, rel=0.005)
        assert torque == pytest.approx(td.surface_torque_nm, rel=0.005)
    assert r.wob[-1] == pytest.approx(ss["wob_n"], rel=0.02)  # still drilling steadily
    assert r.stick_fraction == 0.0
    # The paper's WOB correction (§2.1) inverts torque & drag, which puts no axial drag on a rotating string; the
    # model keeps the axial part μ N V0/|V| of the combined law (0.7 % of μN here). The correction's error is
    # exactly that neglected drag, dH: small against the hook load, not against a 19 kN WOB.
    hook = float(r.hookload[-1])
    corr = correct_wob(hook, s, trajectory=traj, friction_factor=MU, mud_density_kg_per_m3=1200.0)
    d_h = (
        torque_drag(traj, s, operation="drilling", friction_factor=MU, wob_n=float(r.wob[-1])).hookload_n
        - hook
    )
    assert 0.0 < d_h < 0.005 * hook
    assert corr.wob_n - r.wob[-1] == pytest.approx(d_h, rel=0.02)


def test_naive_surface_wob_misses_the_drag_when_sliding(jwell) -> None:  # type: ignore[no-untyped-def]
    """Slide drilling (no rotation): the off-bottom-minus-on-bottom WOB a driller reads differs from the bit's by
    the axial drag; the WOB correction with sliding friction recovers the bit's within 2 %."""
    traj, s, m = jwell
    params, grid, st = _batch(m)
    set_steady_state(st, 0, m, top_speed_m_per_s=0.0, rotary_speed_rad_per_s=0.0, rock_energy_pa=None)
    off = float(st.rec[0]["hookload"])
    wob_true = 60e3
    # slacking off: the top goes down until the string sets the bit down on a rock it cannot drill (ε very large)
    set_steady_state(st, 0, m, top_speed_m_per_s=0.0, rotary_speed_rad_per_s=0.0, rock_energy_pa=None,
                     clearance_m=0.0)  # fmt: skip
    rec = _step(st, params, grid, 40_000, v_top=0.05, eps=1e12, every=100)[0]
    k = int(np.argmax(rec[:, 4] >= wob_true))
    assert k > 0
    hook, wob = rec[k, 6], rec[k, 4]
    naive = off - hook
    assert abs(naive - wob) > 0.2 * wob  # the drag hides a large part of the slack-off from the driller
    corr = correct_wob(float(hook), s, trajectory=traj, friction_factor=MU, sliding=True)
    assert corr.wob_n == pytest.approx(wob, rel=0.02)


def test_pulling_out_without_rotation_is_trip_out_and_rotation_reduces_drag(jwell) -> None:  # type: ignore[no-untyped-def]
    traj, s, m = jwell
    params, grid, st = _batch(m)
    set_steady_state(st, 0, m, top_speed_m_per_s=0.0, rotary_speed_rad_per_s=0.0, rock_energy_pa=None)
    rec = _step(st, params, grid, 60_000, v_top=-0.2, every=100)[0]  # the string breaks free and slides up
    trip = torque_drag(traj, s, operation="trip_out", friction_factor=MU).hookload_n
    free = torque_drag(traj, s, operation="rotating_off_bottom", friction_factor=MU).hookload_n
    assert rec[-1, 6] == pytest.approx(trip, rel=0.01)
    assert trip > free * 1.05
    # the same pull while rotating: axial friction μN v/|V| → most of the overpull disappears
    set_steady_state(st, 0, m, top_speed_m_per_s=-0.2, rotary_speed_rad_per_s=10.0, rock_energy_pa=None)
    rec2 = _step(st, params, grid, 20_000, v_top=-0.2, om_top=10.0, every=100)[0]
    assert free < rec2[-1, 6] < free + 0.5 * (trip - free)


def test_stuck_string_stays_stuck_without_chatter() -> None:
    """A node at rest under a sub-threshold load keeps v = ω = 0 exactly; above the threshold it slides and the
    friction never reverses its motion."""
    m, j, r, dt, cap = 500.0, 2.0, 0.0635, 1e-3, 1000.0
    v, w = 0.0, 0.0
    for _ in range(1000):
        v, w, fa, _tq = node_friction(v, w, v + dt * 800.0 / m, w, cap, 1.0, 1.2, r, m, j, dt)
        assert v == 0.0 and w == 0.0 and fa == pytest.approx(-800.0)
    v, w = 0.0, 0.0
    vs = []
    for _ in range(200):
        v, w, fa, _ = node_friction(v, w, v + dt * 1500.0 / m, w, cap, 1.0, 1.2, r, m, j, dt)
        vs.append(v)
    assert np.all(np.diff(vs) > 0.0) and fa == pytest.approx(-cap)  # kinetic friction once sliding
    # sliding down against friction with no drive: decelerates to exactly zero, no sign change
    v, w = 0.05, 0.0
    vs = []
    for _ in range(200):
        v, w, _, _ = node_friction(v, w, v, w, cap, 1.0, 1.0, r, m, j, dt)
        vs.append(v)
    assert min(vs) == 0.0 and vs[-1] == 0.0


def test_combined_friction_splits_between_axial_and_torsional() -> None:
    m, j, r, dt, cap = 500.0, 2.0, 0.0635, 1e-3, 1000.0
    v, w = 0.1, 0.1 / r  # contact point at 45°
    _, _, fa, tq = node_friction(v, w, v, w, cap, 1.0, 1.0, r, m, j, dt)
    assert fa == pytest.approx(-cap / np.sqrt(2.0))
    assert tq == pytest.approx(-cap * r / np.sqrt(2.0))


def test_hydraulic_force_changes_the_hook_load_by_f_hydraulic() -> None:
    """Pumps on in a vertical, drag-free well: the hook load falls by exactly −F_hydraulic of eq. 6, and comes back
    when the pump rate drops to zero (a connection)."""
    s = physics_d5_string()
    wb = Wellbore(casing_shoe_md_m=1500.0)
    m = build_distributed(s, wellbore=wb)
    params, grid, st = _batch(m)
    q = 2000.0 / 60000.0  # 2,000 L/min
    set_steady_state(st, 0, m, top_speed_m_per_s=0.0, rotary_speed_rad_per_s=0.0, rock_energy_pa=None)
    hook0 = float(st.rec[0]["hookload"])
    rec = _step(st, params, grid, 50_000, q=q, every=1000)[0]
    f_hyd = 0.0
    top = 0.0
    for sec in reversed(s.sections):  # top down, two annuli (casing and open hole) along the pipe
        for lo, hi in ((top, min(top + sec.length_m, 1500.0)), (max(top, 1500.0), top + sec.length_m)):
            if hi > lo:
                d_hole = wb.casing_id_m if hi <= 1500.0 else wb.open_hole_diameter_m
                f_hyd += hydraulic_load_per_m(q, d_hole, sec.od_m, 1200.0) * (hi - lo)
        top += sec.length_m
    assert f_hyd < -10e3  # the annular flow lifts the string by tens of kN
    assert rec[-1, 6] - hook0 == pytest.approx(f_hyd, rel=0.01)
    assert float(np.sum(node_hydraulic_loads(m, q))) == pytest.approx(f_hyd, rel=1e-9)
    # torque & drag with the same p_q = −G and τ_0 on a single-annulus string agrees
    g, tau = annular_flow(q, wb.open_hole_diameter_m, 0.127, 1200.0)
    one = DrillString((PipeSection(length_m=3000.0, od_m=0.127, id_m=0.10795),))
    m1 = build_distributed(one)
    td0 = torque_drag(Trajectory.vertical(3000.0), one).hookload_n
    td1 = torque_drag(
        Trajectory.vertical(3000.0), one, pressure_gradient_pa_per_m=-g, shear_stress_pa=tau
    ).hookload_n
    _, _, s1 = _batch(m1)
    set_steady_state(s1, 0, m1, top_speed_m_per_s=0.0, rotary_speed_rad_per_s=0.0, rock_energy_pa=None,
                     pump_rate_m3_per_s=q)  # fmt: skip
    assert float(s1.rec[0]["hookload"]) - td0 == pytest.approx(td1 - td0, rel=1e-9)
    # pumps off again: back to the static hook load
    rec = _step(st, params, grid, 50_000, q=0.0, every=1000)[0]
    assert rec[-1, 6] == pytest.approx(hook0, rel=1e-4)


def test_hydraulics_correlations() -> None:
    q, dh, do, rho = 0.01, 0.2159, 0.127, 1200.0  # laminar: Re ≈ 1,200
    newt = MudRheology(plastic_viscosity_pa_s=0.03, yield_point_pa=0.0)
    g, tau = annular_flow(q, dh, do, rho, newt)
    v = q / (np.pi / 4 * (dh**2 - do**2))
    assert g == pytest.approx(48.0 * 0.03 * v / (dh - do) ** 2)  # Newtonian slot flow
    assert tau == pytest.approx(g * (dh - do) / 4.0)
    pl = MudRheology(model="power_law", flow_index=1.0, consistency_pa_sn=0.03)
    assert annular_flow(q, dh, do, rho, pl)[0] == pytest.approx(g)  # n = 1 is Newtonian
    q_t = 0.06  # turbulent: Blasius on D_e = 0.816 Δ
    v_t = q_t / (np.pi / 4 * (dh**2 - do**2))
    d_e = 0.816 * (dh - do)
    re = rho * v_t * d_e / 0.03
    assert re > 4000.0
    assert annular_flow(q_t, dh, do, rho, newt)[0] == pytest.approx(
        2 * 0.0791 * re**-0.25 * rho * v_t**2 / d_e
    )
    bing = MudRheology()
    gs = np.array([annular_flow(qq, dh, do, rho, bing)[0] for qq in np.linspace(0.001, 0.08, 4000)])
    assert np.all(np.diff(gs) > 0.0)  # monotone through the turbulent transition ...
    assert np.max(np.diff(gs) / gs[:-1]) < 0.003  # ... and continuous: no jump at Re_a = 2100
    assert annular_flow(0.0, dh, do, rho, bing) == (0.0, 0.0)  # pumps off: no flow-induced force


def test_bad_input_names_the_field_and_bound() -> None:
    with pytest.raises(ValueError, match=r"md_m must be strictly increasing"):
        Trajectory(np.array([0.0, 1000.0, 900.0]), np.zeros(3), np.zeros(3))
    with pytest.raises(ValueError, match=r"friction_open must be in \[0, 1\]"):
        Wellbore(friction_open=-0.1)
    with pytest.raises(ValueError, match=r"friction_cased must be in \[0, 1\]"):
        Wellbore(friction_cased=-0.01)
    with pytest.raises(ValueError, match=r"mud_density_kg_per_m3 must be in \[500, 3000\]"):
        physics_d5_string(mud_density_kg_per_m3=100.0)
    with pytest.raises(ValueError, match=r"trajectory is shorter than the string"):
        physics_d5_string(trajectory=Trajectory.vertical(3000.0))
    with pytest.raises(ValueError, match=r"n_elements must be None or an integer in \[1, 20000\]"):
        DistributedConfig(n_elements=0)
    with pytest.raises(ValueError, match=r"element_length_m must be in \[1, 5000\]"):
        DistributedConfig(element_length_m=0.1)
    m = build_distributed(physics_d5_string(), config=DistributedConfig(n_elements=500))
    with pytest.raises(ValueError, match=r"dt_s = 0.005 s is outside the stable range \(0, 0.00\d+\] s for "
                                         r"n_elements = 500.*n_elements must be <= about \d+"):  # fmt: skip
        check_dt(5e-3, m, 1e8, 10.0)
    with pytest.raises(ValueError, match=r"dt_s must be a finite number > 0"):
        check_dt(-1e-3, m, 1e8, 10.0)
    with pytest.raises(ValueError, match=r"dt_s = .* outside the stable range"):
        simulate_distributed(model=m, duration_s=1.0, dt_s=5e-3, top_speed_m_per_s=0.0, rotary_speed_rad_per_s=5.0,
                             rock_energy_pa=1e8)  # fmt: skip
    with pytest.raises(ValueError, match=r"hole diameter .* must exceed the pipe OD"):
        build_distributed(physics_d5_string(), wellbore=Wellbore(open_hole_diameter_m=0.15))
    with pytest.raises(ValueError, match=r"pump_rate_m3_per_s must be in \[0, inf\)"):
        annular_flow(-0.01, 0.2159, 0.127, 1200.0)


def test_static_normal_force_is_the_reference_profile(jwell) -> None:  # type: ignore[no-untyped-def]
    """normal_force="static" fixes N at the quasi-static profile; at that operating point (rotating off bottom) it
    gives the same steady state as the dynamic N."""
    _, s, m = jwell
    ms = build_distributed(s, wellbore=m.wellbore, config=DistributedConfig(normal_force="static"))
    outs = []
    for mm in (m, ms):
        st = DistributedState.for_models([mm])
        outs.append(set_steady_state(st, 0, mm, top_speed_m_per_s=0.0, rotary_speed_rad_per_s=10.0,
                                     rock_energy_pa=None))  # fmt: skip
    assert outs[1]["surface_torque_nm"] == pytest.approx(outs[0]["surface_torque_nm"], rel=1e-9)
    assert outs[1]["hookload_n"] == pytest.approx(outs[0]["hookload_n"], rel=1e-12)


@pytest.mark.parametrize(
    ("v0", "om", "eps"), [(0.0, 10.0, None), (20.0 / 3600.0, 12.0, 60e6), (-0.2, 0.0, None)]
)
def test_steady_state_is_an_exact_equilibrium_of_the_kernel(jwell, v0, om, eps) -> None:  # type: ignore[no-untyped-def]
    """Rotating off bottom, drilling, pulling out (pumps on): 10 s from set_steady_state change nothing (1e-10)."""
    _, _, m = jwell
    params, grid, st = _batch(m)
    ss = set_steady_state(st, 0, m, top_speed_m_per_s=v0, rotary_speed_rad_per_s=om, rock_energy_pa=eps,
                          pump_rate_m3_per_s=0.03)  # fmt: skip
    rec = _step(st, params, grid, 5000, v_top=v0, om_top=om, eps=eps or 1e8, q=0.03, every=500)[0]
    np.testing.assert_allclose(rec[:, 6], ss["hookload_n"], rtol=1e-10)
    np.testing.assert_allclose(rec[:, 7], ss["surface_torque_nm"], rtol=1e-10, atol=1e-6)
    np.testing.assert_allclose(rec[:, 4], ss["wob_n"], rtol=1e-9)


@pytest.mark.parametrize(("dh", "do"), [(0.2159, 0.127), (0.31115, 0.127), (0.2159, 0.1651)])
def test_bingham_hydraulics_against_the_exact_concentric_annulus(dh: float, do: float) -> None:
    """The slot's exact (Buckingham) solution against the exact concentric annulus (Fredrickson & Bird): within
    0.7 % over the laminar flow rates from 0.5 L/s; both tend to the gel-breaking gradient 4 τ_y/Δ as Q → 0."""
    from drill_env.physics.hydraulics import RE_CRITICAL, bingham_annulus_exact

    bing, rho = MudRheology(), 1200.0
    pv, yp = bing.plastic_viscosity_pa_s, bing.yield_point_pa
    n_lam = 0
    for q in np.geomspace(5e-4, 0.06, 15):
        g, tau = annular_flow(q, dh, do, rho, bing)
        ge, tau_e = bingham_annulus_exact(q, dh, do, pv, yp)
        v = q / (np.pi / 4 * (dh**2 - do**2))
        re_a = (
            rho * v * 0.816 * (dh - do) / (ge * (dh - do) / 4 / (12 * v / (dh - do)))
        )  # laminar wall stress
        if re_a > 0.95 * RE_CRITICAL:  # the exact solution is laminar; turbulence starts at Re_a = 2100
            continue
        n_lam += 1
        assert g == pytest.approx(ge, rel=0.007), q
        assert tau_e * 0.9 < tau <= tau_e, (
            q
        )  # the slot's G Δ/4: up to 10 % below the annulus' inner-wall stress
    assert n_lam >= 8
    g0 = 4.0 * yp / (dh - do)
    assert annular_flow(1e-7, dh, do, rho, bing)[0] == pytest.approx(g0, rel=0.01)
    assert bingham_annulus_exact(1e-7, dh, do, pv, yp)[0] == pytest.approx(g0, rel=0.01)


def test_damping_does_not_load_the_steady_state(jwell) -> None:  # type: ignore[no-untyped-def]
    """Tripping out at 0.5 m/s and rotating at 120 rpm: the steady hook load and surface torque are torque & drag's
    (no Σ c V, Σ c Ω from the damping), while a vibration still dies out."""
    traj, s, m = jwell
    params, grid, st = _batch(m)
    ss = set_steady_state(st, 0, m, top_speed_m_per_s=-0.5, rotary_speed_rad_per_s=0.0, rock_energy_pa=None)
    trip = torque_drag(traj, s, operation="trip_out", friction_factor=MU).hookload_n
    assert ss["hookload_n"] == pytest.approx(trip, rel=0.003)
    om = 120.0 * 2 * np.pi / 60
    ss = set_steady_state(st, 0, m, top_speed_m_per_s=0.0, rotary_speed_rad_per_s=om, rock_energy_pa=None)
    td = torque_drag(traj, s, operation="rotating_off_bottom", friction_factor=MU)
    assert ss["surface_torque_nm"] == pytest.approx(td.surface_torque_nm, rel=0.003)
    # a kick: the string set in motion 0.05 m/s below the rig's speed; the damping takes the vibration out
    st.v[0, : m.n_nodes] -= 0.05
    rec = _step(st, params, grid, 30_000, om_top=om, every=50)[0]  # 60 s
    dev = np.abs(rec[:, 6] - ss["hookload_n"])
    assert dev[: len(dev) // 6].max() > 10.0 * dev[-len(dev) // 6 :].max()


def test_elements_are_split_at_survey_stations(jwell) -> None:  # type: ignore[no-untyped-def]
    """The J-well's stations (kick-off at 800 m, end of build at 1,400 m) are element edges, and the surface torque
    rotating off bottom is closer to torque & drag's than with elements straddling them."""
    traj, s, m = jwell
    assert {800.0, 1400.0} <= set(np.round(m.md_nodes_m, 6).tolist())
    wb = Wellbore(friction_cased=MU, friction_open=MU)
    m0 = build_distributed(s, wellbore=wb, config=DistributedConfig(split_at_stations=False))
    assert m0.n_elements == m.n_elements and not {800.0, 1400.0} & set(np.round(m0.md_nodes_m, 6).tolist())
    td = torque_drag(traj, s, operation="rotating_off_bottom", friction_factor=MU).surface_torque_nm
    err = []
    for mm in (m0, m):
        st = DistributedState.for_models([mm])
        out = set_steady_state(
            st, 0, mm, top_speed_m_per_s=0.0, rotary_speed_rad_per_s=10.0, rock_energy_pa=None
        )
        err.append(abs(out["surface_torque_nm"] / td - 1.0))
    assert err[1] < 0.5 * err[0] and err[1] < 0.002
    from drill_env.physics.distributed_check import max_stable_dt_s

    assert max_stable_dt_s(m, 1e8, 20.0) > 0.66 * max_stable_dt_s(
        m0, 1e8, 20.0
    )  # no short element: dt barely moves
