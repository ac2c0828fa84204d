"""Static elongation (paper eqs. 10–14, docs/physics.md §B.1/§B.3) against closed forms."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from drill_env.params.geometry import GRAVITY_M_PER_S2, DrillString, PipeSection, paper_table1_string
from drill_env.physics.static_elongation import StaticElongationResult, ThermalProfile, static_elongation
from drill_env.physics.trajectory import Trajectory

G = GRAVITY_M_PER_S2
NO_P: dict[str, Any] = {"delta_p_inner_pa": 0.0, "delta_p_outer_pa": 0.0}
NO_T = ThermalProfile.none()


def _table1() -> tuple[PipeSection, float, float, float]:
    sec = paper_table1_string().sections[0]
    w_b = G * sec.steel_area_m2 * (sec.density_kg_per_m3 - 1200.0)
    return sec, w_b, sec.youngs_modulus_pa * sec.steel_area_m2, sec.length_m


def test_paper_table1_defaults() -> None:
    sec, w_b, ea, length = _table1()
    r = static_elongation()
    assert r.tension == pytest.approx(w_b * length**2 / (2 * ea), rel=1e-12)
    r2 = (sec.od_m / sec.id_m) ** 2
    nu, e = sec.poisson_ratio, sec.youngs_modulus_pa
    assert r.ballooning == pytest.approx(-(2 * nu * length / e) * (35e6 - r2 * 15e6) / (r2 - 1), rel=1e-12)
    assert r.thermal == pytest.approx(12e-6 * 5000.0 * 200.0, rel=1e-12)
    assert r.drag == 0.0
    assert r.hydrostatic == 0.0
    assert r.total == pytest.approx(r.tension + r.drag + r.ballooning + r.thermal, rel=1e-15)
    # the numbers themselves: 3.977 m stretch, −0.543 m ballooning, 12 m thermal
    assert (round(r.tension, 3), round(r.ballooning, 3), round(r.thermal, 3)) == (3.976, -0.543, 12.0)
    d = r.as_dict()
    assert set(d) == {"tension", "drag", "ballooning", "thermal", "hydrostatic", "total"}
    assert d["total"] == pytest.approx(r.total)


@pytest.mark.parametrize("wob", [0.0, 5e4, 2e5])
def test_vertical_tension_with_wob(wob: float) -> None:
    _, w_b, ea, length = _table1()
    r = static_elongation(wob_n=wob, **NO_P, thermal=NO_T)
    assert r.tension == pytest.approx(w_b * length**2 / (2 * ea) - wob * length / ea, rel=1e-12)
    assert r.total == pytest.approx(r.tension, rel=1e-15)
    # the neutral point sits WOB/w_b above the bit
    if wob > 0:
        assert r.torque_drag is not None
        assert r.torque_drag.neutral_point_md_m == pytest.approx(length - wob / w_b, rel=1e-10)


@pytest.mark.parametrize("operation", ["trip_out", "trip_in", "rotating_off_bottom", "drilling"])
def test_no_drag_in_a_vertical_well(operation: str) -> None:
    r = static_elongation(operation=operation, friction_factor=0.4)
    assert r.drag == pytest.approx(0.0, abs=1e-12)


def test_ballooning_hydrostatic_closed_form() -> None:
    sec, _, _, length = _table1()
    r2 = (sec.od_m / sec.id_m) ** 2
    nu, e = sec.poisson_ratio, sec.youngs_modulus_pa
    dri, dro, dpi, dpo = 300.0, 100.0, 2e6, 1e6
    r = static_elongation(
        delta_p_inner_pa=dpi,
        delta_p_outer_pa=dpo,
        delta_rho_inner_kg_per_m3=dri,
        delta_rho_outer_kg_per_m3=dro,
    )
    expect = -(nu * length**2 / e) * G * (dri - r2 * dro) / (r2 - 1) - (2 * nu * length / e) * (
        dpi - r2 * dpo
    ) / (r2 - 1)
    assert r.ballooning == pytest.approx(expect, rel=1e-10)
    # net external pressure lengthens the string
    assert static_elongation(delta_p_inner_pa=0.0, delta_p_outer_pa=10e6).ballooning > 0.0


def test_hydrostatic_compression_option() -> None:
    sec, _, _, length = _table1()
    nu, e = sec.poisson_ratio, sec.youngs_modulus_pa
    r = static_elongation(hydrostatic_compression=True)
    assert r.hydrostatic == pytest.approx(-(1 - 2 * nu) * 1200.0 * G * length**2 / (2 * e), rel=1e-10)
    assert r.total == pytest.approx(static_elongation().total + r.hydrostatic, rel=1e-12)


def test_thermal_profiles() -> None:
    beta, length = 12e-6, 5000.0
    uni = static_elongation(**NO_P, thermal=ThermalProfile.uniform(150.0)).thermal
    lin = static_elongation(**NO_P, thermal=ThermalProfile.linear(150.0)).thermal
    geo = static_elongation(**NO_P, thermal=ThermalProfile.geothermal(5.0, 0.03)).thermal
    assert uni == pytest.approx(beta * length * 150.0, rel=1e-12)
    assert lin == pytest.approx(beta * length * 150.0 / 2, rel=1e-12)
    assert lin == pytest.approx(uni / 2, rel=1e-12)
    assert geo == pytest.approx(beta * (5.0 * length + 0.03 * length**2 / 2), rel=1e-12)
    assert static_elongation(thermal=NO_T).thermal == 0.0


@pytest.mark.parametrize(("operation", "sign"), [("trip_out", 1.0), ("trip_in", -1.0), ("drilling", 0.0)])
def test_straight_inclined_hole(operation: str, sign: float) -> None:
    # F = (L − s) w_b (cos α ± μ sin α) − WOB ⇒ ΔL_F = w_b cos α L²/2EA − WOB L/EA, ΔL_drag = ±μ w_b sin α L²/2EA
    alpha, mu, length, wob = math.radians(35.0), 0.3, 3000.0, 4e4
    s = DrillString((PipeSection(length_m=length, od_m=0.127, id_m=0.10795),))
    tr = Trajectory(np.array([0.0, length]), np.full(2, 35.0), np.zeros(2))
    sec = s.sections[0]
    w_b = sec.buoyed_weight_per_m(1200.0)
    ea = sec.youngs_modulus_pa * sec.steel_area_m2
    r = static_elongation(
        s, trajectory=tr, wob_n=wob, friction_factor=mu, operation=operation, **NO_P, thermal=NO_T
    )
    assert r.tension == pytest.approx(
        w_b * math.cos(alpha) * length**2 / (2 * ea) - wob * length / ea, rel=1e-10
    )
    assert r.drag == pytest.approx(
        sign * mu * w_b * math.sin(alpha) * length**2 / (2 * ea), rel=1e-10, abs=1e-12
    )


def test_capstan_like_bend_drag() -> None:
    # weightless string in a 90° build with tension T0 at the bit, pulled out: F(σ) = T0 exp(μ κ σ), so
    # ΔL_drag = T0/(EA) [(e^{μβ} − 1)/(μκ) − L] and ΔL_tension = T0 L/(EA)
    length, mu, t0 = 300.0, 0.3, 1e5
    beta = math.pi / 2
    kappa = beta / length
    sec = PipeSection(length_m=length, od_m=0.127, id_m=0.10795, density_kg_per_m3=1200.0)
    ea = sec.youngs_modulus_pa * sec.steel_area_m2
    tr = Trajectory(np.array([0.0, length]), np.array([0.0, 90.0]), np.zeros(2))
    kw: dict[str, Any] = {"wob_n": -t0, "friction_factor": mu, "operation": "trip_out", "thermal": NO_T}
    r = static_elongation(DrillString((sec,)), trajectory=tr, **kw, **NO_P, max_element_length_m=1.0)
    assert r.tension == pytest.approx(t0 * length / ea, rel=1e-10)
    assert r.drag == pytest.approx(t0 / ea * ((math.exp(mu * beta) - 1) / (mu * kappa) - length), rel=1e-5)
    assert r.torque_drag is not None
    assert r.torque_drag.hookload_n == pytest.approx(t0 * math.exp(mu * beta), rel=1e-6)


def test_two_section_string_equals_sum_of_parts() -> None:
    collar = PipeSection(
        length_m=250.0, od_m=0.1651, id_m=0.0714, kind="collar", thermal_expansion_per_k=11e-6
    )
    pipe = PipeSection(length_m=3750.0, od_m=0.127, id_m=0.10795, youngs_modulus_pa=2.05e11)
    both = DrillString((collar, pipe))
    tr = Trajectory.vertical(4000.0)
    wob = 1.5e5
    kw: dict[str, Any] = {
        "delta_p_inner_pa": 20e6,
        "delta_p_outer_pa": 5e6,
        "thermal": ThermalProfile.uniform(80.0),
    }
    full = static_elongation(both, trajectory=tr, wob_n=wob, **kw)
    lower = static_elongation(DrillString((collar,)), trajectory=tr, bit_md_m=4000.0, wob_n=wob, **kw)
    w_collar = collar.buoyed_weight_per_m(1200.0) * collar.length_m
    upper = static_elongation(
        DrillString((pipe,)), trajectory=tr, bit_md_m=3750.0, wob_n=wob - w_collar, **kw
    )
    for name in ("tension", "ballooning", "thermal", "total"):
        assert getattr(full, name) == pytest.approx(getattr(lower, name) + getattr(upper, name), rel=1e-12)
    # and the closed form of each part
    w1, w2 = collar.buoyed_weight_per_m(1200.0), pipe.buoyed_weight_per_m(1200.0)
    ea1, ea2 = collar.youngs_modulus_pa * collar.steel_area_m2, pipe.youngs_modulus_pa * pipe.steel_area_m2
    l1, l2 = 250.0, 3750.0
    expect = (w1 * l1**2 / 2 - wob * l1) / ea1 + (w2 * l2**2 / 2 + (w1 * l1 - wob) * l2) / ea2
    assert full.tension == pytest.approx(expect, rel=1e-12)
    assert full.thermal == pytest.approx(80.0 * (11e-6 * l1 + 12e-6 * l2), rel=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"friction_factor": -0.01}, "friction_factor"),
        ({"mud_density_kg_per_m3": 450.0}, "mud_density_kg_per_m3"),
        ({"wob_n": float("nan")}, "wob_n"),
        ({"delta_p_inner_pa": float("inf")}, "delta_p_inner_pa"),
        ({"operation": "jarring"}, "operation"),
        ({"thermal": 200.0}, "thermal"),
        ({"trajectory": Trajectory.vertical(4000.0)}, "trajectory is shorter"),
        ({"string": "5in pipe"}, "string"),
    ],
)
def test_validation(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        static_elongation(**kwargs)


def test_thermal_profile_and_result_validation() -> None:
    with pytest.raises(ValueError, match="kind"):
        ThermalProfile("exponential")
    with pytest.raises(ValueError, match="gradient_k_per_m"):
        ThermalProfile.geothermal(0.0, 1.0)
    with pytest.raises(ValueError, match="tension"):
        StaticElongationResult(tension=float("nan"), drag=0.0, ballooning=0.0, thermal=0.0)
