"""Annular mud hydraulics: the flow-induced axial force on the string (the paper's eq. 6; docs/physics.md §D.4).

    F_hydraulic = ∫₀ᴸ (A_o p_q − π d_o τ_0) ds

Pump rate Q flows down the bore and up the annulus between the pipe (outer diameter d_o) and the hole (diameter
D). In the annulus the frictional pressure loss per length G = −dp_f/dσ (σ up from the bit) and the shear stress
on the pipe's outer wall τ_0 (upward) both **lift** the string. With the sign convention of
:mod:`drill_env.physics.torque_drag` (σ measured up from the bit, a positive ``pressure_gradient_pa_per_m``
raises the hook load) the paper's p_q is the gradient along σ, p_q = −G, so the load per length added to the
tension gradient is −(A_o G + π d_o τ_0) and F_hydraulic < 0 with the pumps on. Bore flow adds no net effective
force (its pressure loss and its wall shear cancel on the pipe); bit-nozzle jet forces are not modelled.

Correlations (the concentric annulus as a slot of gap h = Δ/2, Bourgoyne, Millheim, Chenevert & Young, *Applied
Drilling Engineering*, SPE Textbook Series 2, 1986, §4.6), with Δ = D − d_o and v̄ = Q / (π/4 (D² − d_o²)):

* Bingham plastic (plastic viscosity μ_p, yield point τ_y), laminar: the **exact** slot solution (Buckingham–Reiner)
  v̄ = τ_w h / (6 μ_p) · (1 − 3/2 r + 1/2 r³), r = τ_y/τ_w, solved for the wall stress τ_w (Newton), G = 4 τ_w / Δ
  (:func:`buckingham_slot_wall_stress_c`). It tends to the gel-breaking gradient 4 τ_y / Δ as Q → 0 (flow starts
  when the wall stress reaches the yield point). Checked against the exact concentric-annulus solution
  (:func:`bingham_annulus_exact`, Fredrickson & Bird 1958) for 0.5–50 L/s of the default mud in 5" pipe in 8½" and
  12¼" hole and 6½" collars in 8½" hole: within 0.5 % (docs/physics.md §D.4). An earlier release used its
  linearisation G = 48 μ_p v̄ / Δ² + 6 τ_y / Δ (API RP 13D's form), 5–46 % high there and 1.5× the gel-breaking
  gradient as Q → 0.
* Power law (flow index n, consistency K), laminar (exact for the slot): γ_w = (2n + 1)/n · 4 v̄/Δ, τ_w = K γ_w^n,
  G = 4 τ_w / Δ.
* Apparent viscosity (both): the Newtonian one with the same wall stress, μ_a = τ_w / (12 v̄ / Δ).
* Turbulent (both): Blasius, Fanning f = 0.0791 Re^−0.25 on the equivalent diameter D_e = 0.816 Δ with
  Re = ρ v̄ D_e / μ (μ = μ_p for Bingham, μ_a for power law), G_t = 2 f ρ v̄² / D_e. Turbulence starts at
  Re_a = ρ v̄ D_e / μ_a = 2100 and is full at 4000; between them G = G_l + w (G_t − G_l) with the smooth step
  w = 3x² − 2x³, x = (Re_a − 2100)/1900, where G_t > G_l (else G_l): G is continuous in Q (an earlier release
  jumped from G_l to G_t at Re_a = 2100).
* Pipe-wall shear from the force balance on the annular fluid, τ_0 = G Δ / 4 (equal wall stresses, slot limit).

Validity (stated, not enforced beyond the checks below): concentric annulus, d_o/D ≳ 0.3 for the slot
approximation (within a few per cent of the exact annulus solution for Newtonian flow), Bingham τ_y small against
the wall stress (Buckingham slot expansion), power law 0.1 ≤ n ≤ 1, Blasius for 3·10³ ≲ Re ≲ 10⁵, isothermal
incompressible mud, pipe not moving (surge/swab ignored). At Q = 0 there is no flow-induced force; for Q → 0⁺ the
Bingham gradient tends to 4 τ_y / Δ, the gel-breaking gradient.

Public names: :class:`MudRheology`, :data:`RHEOLOGY_MODELS`, :func:`annular_flow`, :func:`annular_flow_c`
(compiled, for the string kernels), :func:`hydraulic_load_per_m`, :func:`bingham_annulus_exact` (the reference).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb

from drill_env.params._validate import check_range, non_negative

RHEOLOGY_MODELS = ("bingham", "power_law")
BINGHAM, POWER_LAW = 0, 1  # compiled model codes
RE_CRITICAL = 2100.0  # [-] laminar–turbulent transition on the apparent viscosity: turbulence starts
RE_TURBULENT = 4000.0  # [-] fully turbulent (the blend between them keeps G continuous)
SLOT_EQUIVALENT_DIAMETER = 0.816  # [-] D_e / (D − d_o) for turbulent annular flow (Bourgoyne et al. 1986)


@dataclass(frozen=True)
class MudRheology:
    """Mud rheology for the annular pressure loss.

    Attributes:
        model: ``"bingham"`` (plastic viscosity, yield point) or ``"power_law"`` (flow index, consistency).
        plastic_viscosity_pa_s: μ_p, Bingham, in [0, 1]. # [Pa·s]
        yield_point_pa: τ_y, Bingham, in [0, 100]. # [Pa]
        flow_index: n, power law, in [0.1, 1]. # [-]
        consistency_pa_sn: K, power law, in [0, 50]. # [Pa·sⁿ]
    """

    model: str = "bingham"
    plastic_viscosity_pa_s: float = 0.020  # [Pa·s] 20 cP, a typical water-based mud
    yield_point_pa: float = 7.0  # [Pa] ≈ 15 lbf/100 ft²
    flow_index: float = 0.6  # [-]
    consistency_pa_sn: float = 0.5  # [Pa·sⁿ]

    def __post_init__(self) -> None:
        o = type(self).__name__
        if self.model not in RHEOLOGY_MODELS:
            raise ValueError(f"{o}.model must be one of {RHEOLOGY_MODELS}, got {self.model!r}")
        check_range(o, "plastic_viscosity_pa_s", self.plastic_viscosity_pa_s, 0.0, 1.0, unit="Pa·s")
        check_range(o, "yield_point_pa", self.yield_point_pa, 0.0, 100.0, unit="Pa")
        check_range(o, "flow_index", self.flow_index, 0.1, 1.0)
        check_range(o, "consistency_pa_sn", self.consistency_pa_sn, 0.0, 50.0, unit="Pa·sⁿ")

    @property
    def code(self) -> int:
        """Compiled model code (``BINGHAM`` or ``POWER_LAW``)."""
        return BINGHAM if self.model == "bingham" else POWER_LAW


@nb.njit(cache=True)
def buckingham_slot_wall_stress_c(v: float, h: float, pv: float, yp: float) -> float:
    """Wall shear stress τ_w of a Bingham fluid in a slot of gap h at mean velocity v: the exact slot solution
    (Buckingham–Reiner), v = τ_w h / (6 μ_p) · (1 − 3/2 r + 1/2 r³), r = τ_y / τ_w ≤ 1, solved by Newton's method
    from the linearised root τ_w = 6 μ_p v / h + 3/2 τ_y (the old slot formula, an upper bound). # [Pa]"""
    if v <= 0.0:
        return yp
    if yp <= 0.0:
        return 6.0 * pv * v / h
    c = h / (6.0 * pv) if pv > 0.0 else 1e300
    t = 6.0 * pv * v / h + 1.5 * yp
    for _ in range(60):
        r = yp / t
        f = c * t * (1.0 - 1.5 * r + 0.5 * r * r * r) - v
        df = c * (1.0 - r * r * r)  # d/dt of c (t − 1.5 yp + 0.5 yp³/t²)
        if df <= 0.0:
            break
        t_new = t - f / df
        if t_new <= yp:
            t_new = 0.5 * (t + yp)
        if abs(t_new - t) <= 1e-12 * t:
            t = t_new
            break
        t = t_new
    return t


@nb.njit(cache=True)
def annular_flow_c(
    q: float, d_hole: float, d_o: float, rho: float, model: int, pv: float, yp: float, n: float, k: float
) -> tuple[float, float]:
    """(G, τ_0): annular frictional pressure gradient and pipe-wall shear for pump rate ``q`` (module docstring).

    Args:
        q: pump rate, ≥ 0 (negative is taken as 0: no reverse circulation). # [m³/s]
        d_hole: hole (or casing inner) diameter D > d_o. # [m]
        d_o: pipe outer diameter. # [m]
        rho: mud density. # [kg/m³]
        model: ``BINGHAM`` or ``POWER_LAW``.
        pv, yp: μ_p [Pa·s], τ_y [Pa]. n, k: flow index [-], consistency [Pa·sⁿ].

    Returns:
        G [Pa/m] (≥ 0, pressure rising downward) and τ_0 [Pa] (≥ 0, upward on the pipe).
    """
    gap = d_hole - d_o
    if q <= 0.0 or gap <= 0.0:
        return 0.0, 0.0
    v = q / (0.25 * math.pi * (d_hole * d_hole - d_o * d_o))
    if model == BINGHAM:
        tau_w = buckingham_slot_wall_stress_c(v, 0.5 * gap, pv, yp)
        mu_t = pv
    else:
        gamma_w = (2.0 * n + 1.0) / n * 4.0 * v / gap
        tau_w = k * gamma_w**n
        mu_t = 0.0
    g_lam = 4.0 * tau_w / gap
    mu_a = tau_w / (12.0 * v / gap)  # apparent viscosity: the Newtonian one with the same wall stress
    if model != BINGHAM:
        mu_t = mu_a
    d_e = SLOT_EQUIVALENT_DIAMETER * gap
    g = g_lam
    if mu_a > 0.0 and mu_t > 0.0:
        re_a = rho * v * d_e / mu_a
        if re_a > RE_CRITICAL:
            re = rho * v * d_e / mu_t
            g_turb = 2.0 * 0.0791 * re**-0.25 * rho * v * v / d_e
            if g_turb > g_lam:  # blended over Re_a in [2100, 4000]: G continuous and rising with Q
                x = min((re_a - RE_CRITICAL) / (RE_TURBULENT - RE_CRITICAL), 1.0)
                w = x * x * (3.0 - 2.0 * x)
                g = g_lam + w * (g_turb - g_lam)
    return g, 0.25 * g * gap


@nb.njit(cache=True, inline="always")
def hydraulic_load_c(g: float, tau0: float, d_o: float) -> float:
    """Axial load per length added to the tension gradient, A_o p_q − π d_o τ_0 with p_q = −G (eq. 6). # [N/m]"""
    return -(0.25 * math.pi * d_o * d_o * g + math.pi * d_o * tau0)


def annular_flow(
    pump_rate_m3_per_s: float,
    hole_diameter_m: float,
    pipe_od_m: float,
    mud_density_kg_per_m3: float,
    rheology: MudRheology | None = None,
) -> tuple[float, float]:
    """(G [Pa/m], τ_0 [Pa]) of :func:`annular_flow_c` with validated inputs.

    Raises:
        ValueError: naming the parameter (negative pump rate, hole not larger than the pipe, …).
    """
    o = "annular_flow"
    rh = MudRheology() if rheology is None else rheology
    if not isinstance(rh, MudRheology):
        raise ValueError(f"{o}.rheology must be a MudRheology or None, got {type(rh).__name__}")
    non_negative(o, "pump_rate_m3_per_s", pump_rate_m3_per_s, "m³/s")
    check_range(o, "pipe_od_m", pipe_od_m, 0.0, 2.0, lo_open=True, unit="m")
    check_range(o, "hole_diameter_m", hole_diameter_m, pipe_od_m, 3.0, lo_open=True, unit="m (> pipe_od_m)")
    check_range(o, "mud_density_kg_per_m3", mud_density_kg_per_m3, 500.0, 3000.0, unit="kg/m³")
    return annular_flow_c(
        float(pump_rate_m3_per_s), float(hole_diameter_m), float(pipe_od_m), float(mud_density_kg_per_m3),
        rh.code, rh.plastic_viscosity_pa_s, rh.yield_point_pa, rh.flow_index, rh.consistency_pa_sn,
    )  # fmt: skip


def hydraulic_load_per_m(
    pump_rate_m3_per_s: float,
    hole_diameter_m: float,
    pipe_od_m: float,
    mud_density_kg_per_m3: float,
    rheology: MudRheology | None = None,
) -> float:
    """A_o p_q − π d_o τ_0 of eq. 6 for one section (≤ 0: the annular flow lifts the string). # [N/m]"""
    g, tau0 = annular_flow(pump_rate_m3_per_s, hole_diameter_m, pipe_od_m, mud_density_kg_per_m3, rheology)
    return hydraulic_load_c(g, tau0, float(pipe_od_m))


def bingham_annulus_exact(
    pump_rate_m3_per_s: float,
    hole_diameter_m: float,
    pipe_od_m: float,
    plastic_viscosity_pa_s: float,
    yield_point_pa: float,
) -> tuple[float, float]:
    """(G [Pa/m], τ_0 [Pa]): the exact laminar flow of a Bingham fluid in a concentric annulus (Fredrickson & Bird,
    *Ind. Eng. Chem.* 50, 1958), the reference :func:`annular_flow_c` is checked against.

    With a = d_o/2, b = D/2 and the shear stress τ(r) = G r/2 − C/r, the fluid is a plug where |τ| ≤ τ_y, between
    r_a (τ = −τ_y) and r_b (τ = +τ_y), and sheared between the walls and the plug (μ_p du/dr = −(τ ± τ_y)); C makes
    the two sheared layers meet the plug at one velocity. The profile is integrated in closed form, Q(G) rises from 0
    at the gel-breaking gradient G₀ = 2 τ_y (a + b)/(b² − a²) = 4 τ_y/Δ, and G(Q) is found by bisection (scipy).
    τ_0 = −τ(a) is the stress on the pipe. Not compiled: a reference, about a millisecond a call.
    """
    from scipy.optimize import brentq

    q, pv, yp = float(pump_rate_m3_per_s), float(plastic_viscosity_pa_s), float(yield_point_pa)
    a, b = 0.5 * float(pipe_od_m), 0.5 * float(hole_diameter_m)
    if not (0.0 < a < b) or pv <= 0.0 or yp < 0.0:
        raise ValueError("bingham_annulus_exact: needs 0 < pipe_od_m < hole_diameter_m, plastic_viscosity_pa_s > 0, "
                         "yield_point_pa >= 0")  # fmt: skip
    g0 = 2.0 * yp * (a + b) / (b * b - a * a)
    if q <= 0.0:
        return 0.0, 0.0

    def layers(g: float, c: float) -> tuple[float, float, float, float]:
        root = math.sqrt(yp * yp + 2.0 * g * c)
        ra = min(max((root - yp) / g, a), b)
        rb = min(max((root + yp) / g, a), b)
        # u_i(r) = −[g (r² − a²)/4 − c ln(r/a) + τ_y (r − a)]/μ_p ; u_o(r) = [g (b² − r²)/4 − c ln(b/r) − τ_y (b − r)]/μ_p
        ui = -(g * (ra * ra - a * a) / 4.0 - c * math.log(ra / a) + yp * (ra - a)) / pv
        uo = (g * (b * b - rb * rb) / 4.0 - c * math.log(b / rb) - yp * (b - rb)) / pv
        return ra, rb, ui, uo

    def flow(g: float) -> tuple[float, float]:
        c = brentq(lambda cc: layers(g, cc)[2] - layers(g, cc)[3], g * a * a / 2.0, g * b * b / 2.0,
                   xtol=1e-16, rtol=1e-13, maxiter=400)  # fmt: skip
        ra, rb, up, _ = layers(g, c)

        def int_inner(r: float) -> float:  # ∫ u_i r dr from a, times μ_p, negated
            return g * (r**4 / 16.0 - a * a * r * r / 8.0) - c * (r * r / 2.0 * math.log(r / a) - r * r / 4.0) + yp * (
                r**3 / 3.0 - a * r * r / 2.0)  # fmt: skip

        def int_outer(r: float) -> float:  # ∫ u_o r dr, times μ_p
            return g * (b * b * r * r / 8.0 - r**4 / 16.0) - c * (r * r / 2.0 * math.log(b / r) + r * r / 4.0) - yp * (
                b * r * r / 2.0 - r**3 / 3.0)  # fmt: skip

        qi = -(int_inner(ra) - int_inner(a)) / pv
        qo = (int_outer(b) - int_outer(rb)) / pv
        qp = up * (rb * rb - ra * ra) / 2.0
        return 2.0 * math.pi * (qi + qp + qo), c

    hi = max(2.0 * g0, 1.0)
    while flow(hi)[0] < q:
        hi *= 2.0
    g = brentq(
        lambda gg: flow(gg)[0] - q, g0 * (1.0 + 1e-12) if g0 > 0 else 1e-12, hi, xtol=1e-12, rtol=1e-12
    )
    c = flow(g)[1]
    return g, -(g * a / 2.0 - c / a)
