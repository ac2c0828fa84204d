"""Analytic checks of the lumped RGD integrator: steady state (docs/physics.md §A.4), linear growth rates (§A.6),
stick-slip, bounce, the WOB-controlled variant, convergence in dt and parameter validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drill_env.params import BitParams, LumpedModel, LumpedStringParams, paper_table2
from drill_env.physics.lumped import LumpedState, pack_params, set_steady_state, simulate_lumped, step_batch
from drill_env.physics.stability import collocation_roots, linearize, newton_root, rightmost_root

V0, OM0 = 0.01, 10.0  # 36 m/h, 95.49 rpm (the table of docs/physics.md §A.4)


@pytest.mark.parametrize(
    ("eps", "w0", "t0", "x_off", "phi_off"),
    [
        (10e6, 11847.50, 618.38, -0.016925, -0.65925),
        (60e6, 32205.02, 2450.555, -0.0460072, -2.612532),
        (110e6, 52562.54, 4282.73, -0.0750893, -4.565812),
    ],
)
def test_steady_state_matches_physics_table(eps, w0, t0, x_off, phi_off):
    # docs/physics.md §A.4 table: W0, T0 and the spring offsets (relative damping) with the string offset W_s removed.
    model = paper_table2()
    state = LumpedState.zeros(1)
    ss = set_steady_state(
        state, 0, pack_params(model), top_speed_m_per_s=V0, rotary_speed_rad_per_s=OM0, rock_energy_pa=eps
    )
    assert ss["t_n0_s"] == pytest.approx(0.1570796, rel=1e-6)
    assert ss["d_n0_m"] == pytest.approx(1.570796e-3, rel=1e-6)
    assert ss["wob_n"] == pytest.approx(w0, abs=0.01)
    assert ss["tob_nm"] == pytest.approx(t0, abs=0.01)
    ws, ka, kt = model.string.submerged_weight_n, model.string.axial_stiffness_n_per_m, 938.0
    # X − U_top = (W_s − W0)/K_a, i.e. −W0/K_a once the W_s offset is taken out
    assert (state.x[0] - state.u_top[0]) - ws / ka == pytest.approx(x_off, abs=1e-6)
    assert state.phi[0] - state.theta_top[0] == pytest.approx(phi_off, abs=1e-5)
    assert kt == model.string.torsional_stiffness_nm_per_rad


def test_steady_state_is_an_equilibrium_of_the_integrator():
    # In a stable regime without a kick the simulation stays at the steady state (d_n = V0 t_n0 exactly).
    r = simulate_lumped(
        duration_s=5.0, dt_s=1e-3, top_speed_m_per_s=V0, rotary_speed_rad_per_s=OM0, rock_energy_pa=10e6
    )
    assert np.allclose(r.wob, r.steady["wob_n"], rtol=1e-4)
    assert np.allclose(r.tob, r.steady["tob_nm"], rtol=1e-4)
    assert np.allclose(r.omega, OM0, rtol=1e-5)
    assert np.allclose(r.v, V0, rtol=1e-4)
    # equal-length arrays starting at t = 0
    assert len({a.shape for a in (r.t, r.x, r.v, r.phi, r.omega, r.wob, r.tob)}) == 1
    assert r.t[0] == 0.0 and r.t[-1] == pytest.approx(5.0)


def _growth_rate(t, signal, amp_max):
    """Slope of log envelope over windows while the amplitude is in the linear range."""
    a = np.abs(signal)
    ok = a < amp_max
    last = np.argmin(ok) if not ok.all() else len(a)
    t, a = t[:last], a[:last]
    w = max((t[-1] - t[0]) / 12, 0.3)
    mids, logs = [], []
    for t0 in np.arange(t[0] + 0.2 * (t[-1] - t[0]), t[-1] - w, w / 2):
        m = (t >= t0) & (t < t0 + w)
        mids.append(t0 + w / 2)
        logs.append(np.log(a[m].max()))
    return np.polyfit(mids, logs, 1)[0]


@pytest.mark.parametrize(
    ("eps", "om", "duration"), [(10e6, 10.0, 20.0), (60e6, 20.0, 20.0), (30e6, 10.0, 12.0)]
)
def test_kick_grows_or_decays_at_rightmost_root(eps, om, duration):
    lin = linearize(V0, om, eps)
    s = rightmost_root(lin)
    assert abs(lin.characteristic(s)) < 1e-6 * abs(lin.characteristic(s + 1.0))
    kick = 1e-9 if s.real > 0 else 1e-6
    r = simulate_lumped(
        duration_s=duration,
        dt_s=1e-3,
        top_speed_m_per_s=V0,
        rotary_speed_rad_per_s=om,
        rock_energy_pa=eps,
        axial_kick_m=kick,
    )
    if s.real > 0:  # axial regenerative mode: watch x, stay linear (well below d_n0 ≈ mm)
        signal = r.x - (r.x[0] - kick) - V0 * r.t
    else:  # slowest mode is torsional: watch φ
        signal = r.phi - om * r.t
    rate = _growth_rate(r.t, signal, amp_max=2e-6 if s.real > 0 else np.inf)
    assert rate == pytest.approx(s.real, rel=0.03, abs=0.005), (rate, s)
    assert (rate > 0) == (s.real > 0)


def test_stability_threshold_grows_with_rotary_speed():
    # docs/physics.md §A.6: the regenerative threshold ε_crit grows roughly like Ω0²; high RPM stabilises.
    def crit(om):
        lo, hi = 1e6, 400e6
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            (lo, hi) = (mid, hi) if rightmost_root(linearize(V0, om, mid)).real < 0 else (lo, mid)
        return hi

    e10, e20 = crit(10.0), crit(20.0)
    assert e20 > 2.5 * e10
    # first-lobe estimate ε_crit ≈ M n Ω0²/(8 ζ a) = 26 MPa at 10 rad/s: same order of magnitude
    est = 3.4e4 * 4 * 10.0**2 / (8 * 0.6 * 0.108)
    assert 0.3 * est < e10 < 3.0 * est


def test_newton_converges_to_collocation_roots():
    lin = linearize(V0, OM0, 60e6)
    g = collocation_roots(lin, 40)
    g = g[np.argmax(g.real)]
    s = newton_root(lin, g)
    assert abs(s - g) < 0.05 * abs(g)


def test_stick_slip_in_hard_rock_at_low_rpm():
    r = simulate_lumped(
        duration_s=60.0,
        dt_s=1e-3,
        top_speed_m_per_s=V0,
        rotary_speed_rad_per_s=OM0,
        rock_energy_pa=110e6,
        axial_kick_m=1e-5,
    )
    late = r.t > 30.0
    stuck = np.mean(r.omega[late] <= 0.0)
    assert stuck > 0.01
    assert r.omega[late].max() > 2.0 * OM0  # peak bit speed several times Ω0
    assert np.all(r.omega >= 0.0)  # contact never lets the bit turn backwards
    # imposed V0: mean ROP still equals the block speed (docs/physics.md §A.6)
    assert (r.x[-1] - r.x[0]) / r.t[-1] == pytest.approx(V0, rel=0.05)
    assert np.all(np.isfinite(r.wob)) and np.all(r.wob >= 0.0)


def test_bit_bounce_gives_zero_force():
    r = simulate_lumped(
        duration_s=20.0,
        dt_s=1e-3,
        top_speed_m_per_s=V0,
        rotary_speed_rad_per_s=OM0,
        rock_energy_pa=60e6,
        axial_kick_m=1e-5,
    )
    off = r.wob == 0.0
    assert off.any(), "60 MPa at 10 rad/s should bounce"
    assert np.all(r.tob[off] == 0.0)


def test_off_bottom_when_block_lifts_then_tags_bottom_again():
    model = paper_table2()
    row = pack_params(model)
    st = LumpedState.zeros(1)
    set_steady_state(st, 0, row, top_speed_m_per_s=V0, rotary_speed_rad_per_s=OM0, rock_energy_pa=20e6)
    kw = dict(rock_energy_pa=np.array([20e6]), rotary_speed_rad_per_s=np.array([OM0]), dt_s=1e-3)
    hole_bottom = st.x[0]
    rec_up = step_batch(
        st, row[None], top_speed_m_per_s=np.array([-0.2]), n_steps=3000, record_every=1, **kw
    )[0]
    assert st.x[0] < hole_bottom - 0.1  # well off bottom
    assert np.all(rec_up["wob"][-500:] == 0.0)  # no WOB off bottom
    rec_dn = step_batch(st, row[None], top_speed_m_per_s=np.array([0.2]), n_steps=6000, record_every=1, **kw)[
        0
    ]
    assert rec_dn["wob"][-1] > 0.0  # back on bottom and cutting
    # the hole bottom remembered by the rock surface: WOB is zero until the bit is back at the old depth
    first_contact = np.argmax(rec_dn["wob"] > 0.0)
    assert rec_dn["x"][first_contact] >= hole_bottom - 2e-3


def test_wob_controlled_variant_reaches_rgd_steady_rop():
    # docs/physics.md §A.4 (ii): d0 = (W0 − σ a l)/(ζ ε a), V0 = Ω0 d0 / 2π. Stable case: ε = 10 MPa.
    model = paper_table2(axial_mode="wob")
    w0, eps = 11847.5, 10e6
    d0 = (w0 - 7776.0) / (0.6 * eps * 0.108)
    v_expected = OM0 * d0 / (2 * math.pi)
    r = simulate_lumped(
        duration_s=10.0,
        dt_s=1e-3,
        top_speed_m_per_s=v_expected,
        rotary_speed_rad_per_s=OM0,
        rock_energy_pa=eps,
        params=model,
    )
    rop = np.diff(r.x[-2001:]).mean() / 1e-3
    assert rop == pytest.approx(v_expected, rel=1e-3)


def test_convergence_in_dt():
    # Same stable transient at dt and dt/2: the difference shrinks at least linearly (first-order scheme).
    def run(dt):
        r = simulate_lumped(
            duration_s=4.0,
            dt_s=dt,
            top_speed_m_per_s=V0,
            rotary_speed_rad_per_s=OM0,
            rock_energy_pa=20e6,
            axial_kick_m=1e-4,
            record_every=int(round(1e-2 / dt)),
        )
        return r.phi

    p1, p2, p4 = run(1e-3), run(5e-4), run(2.5e-4)
    e1, e2 = np.abs(p1 - p4).max(), np.abs(p2 - p4).max()
    assert e2 < 0.7 * e1
    assert e1 < 1e-3  # rad, already converged at 1e-3 s


def test_batch_equals_single_strings():
    model = paper_table2()
    row = pack_params(model)
    eps = np.array([10e6, 60e6, 110e6])
    st = LumpedState.zeros(3)
    for i, e in enumerate(eps):
        set_steady_state(
            st, i, row, top_speed_m_per_s=V0, rotary_speed_rad_per_s=OM0, rock_energy_pa=e, axial_kick_m=1e-5
        )
    rec = step_batch(
        st,
        np.repeat(row[None], 3, 0),
        rock_energy_pa=eps,
        top_speed_m_per_s=np.full(3, V0),
        rotary_speed_rad_per_s=np.full(3, OM0),
        dt_s=1e-3,
        n_steps=2000,
        record_every=10,
    )
    for i, e in enumerate(eps):
        r = simulate_lumped(
            duration_s=2.0,
            dt_s=1e-3,
            top_speed_m_per_s=V0,
            rotary_speed_rad_per_s=OM0,
            rock_energy_pa=e,
            axial_kick_m=1e-5,
            record_every=10,
        )
        np.testing.assert_array_equal(rec[i]["x"], r.x[1:])
        np.testing.assert_array_equal(rec[i]["tob"], r.tob[1:])


@pytest.mark.parametrize(
    ("factory", "field"),
    [
        (lambda: LumpedStringParams(axial_stiffness_n_per_m=-1.0), "axial_stiffness_n_per_m"),
        (lambda: LumpedStringParams(mass_kg=0.0), "mass_kg"),
        (
            lambda: LumpedStringParams(torsional_damping_nm_s_per_rad=float("nan")),
            "torsional_damping_nm_s_per_rad",
        ),
        (lambda: BitParams(radius_m=0.0), "radius_m"),
        (lambda: BitParams(n_blades=0), "n_blades"),
        (lambda: BitParams(wear_flat_m=-1e-3), "wear_flat_m"),
        (lambda: LumpedModel(axial_mode="foo"), "axial_mode"),
    ],
)
def test_parameter_validation_names_field(factory, field):
    with pytest.raises(ValueError, match=field):
        factory()


def test_dt_the_integrator_cannot_hold_is_rejected():
    with pytest.raises(ValueError, match=r"dt_s .*allowed range"):
        simulate_lumped(
            duration_s=1.0, dt_s=0.05, top_speed_m_per_s=V0, rotary_speed_rad_per_s=OM0, rock_energy_pa=110e6
        )
    with pytest.raises(ValueError, match="rock_energy_pa"):
        simulate_lumped(
            duration_s=1.0, dt_s=1e-3, top_speed_m_per_s=V0, rotary_speed_rad_per_s=OM0, rock_energy_pa=-5.0
        )
    # the paper's own Euler step of 0.01 s is accepted
    r = simulate_lumped(
        duration_s=1.0, dt_s=0.01, top_speed_m_per_s=V0, rotary_speed_rad_per_s=OM0, rock_energy_pa=60e6
    )
    assert r.t.size == 101


def test_cutter_exposure_founder_in_interface_law_and_steady_state():
    from dataclasses import replace as dc_replace

    from drill_env.physics.bitrock import steady_state as bit_steady_state

    m = paper_table2()
    b = dc_replace(m.bit, cutter_exposure_m=2e-3, body_contact_stiffness_n_per_m=5e7)
    eps, om = 60e6, 10.0
    kw = dict(n_blades=b.n_blades, zeta=b.zeta, radius_m=b.radius_m, wf_n=b.friction_force_n,
              tf_nm=b.friction_torque_nm)  # fmt: skip
    body_t = 0.5 * b.friction_mu * b.gamma * b.radius_m
    for v0 in (0.005, 0.03):  # below and above the founder depth of cut
        ss = bit_steady_state(v0, om, eps, exposure_m=b.cutter_exposure_m, body_k_n_per_m=5e7,
                              body_torque_per_n_m=body_t, **kw)  # fmt: skip
        d_n = v0 * 2 * np.pi / (b.n_blades * om)
        cut = min(d_n, 2e-3)
        body = 5e7 * max(d_n - 2e-3, 0.0)
        w = b.n_blades * b.zeta * eps * b.radius_m * cut + body + b.friction_force_n
        t = 0.5 * b.n_blades * eps * b.radius_m**2 * cut + body_t * body + b.friction_torque_nm
        assert ss["wob_n"] == pytest.approx(w, rel=1e-12)
        assert ss["tob_nm"] == pytest.approx(t, rel=1e-12)
    with pytest.raises(ValueError, match="cutter_exposure_m"):
        dc_replace(m.bit, cutter_exposure_m=0.0)
