"""Annular mud hydraulics: the flow-induced axial force on the string (the paper's eq. 6; docs/physics.md §D.4).

    F_hydraulic = ∫₀ᴸ (A_o p_q − π d_o τ_0) ds

Pump rate Q flows down the bore and up the annulus between the pipe (outer diameter d_o) and the hole (diameter
D). In the annulus the frictional pressure loss per length G = −dp_f/dσ (σ up from the bit) and the shear stress
on the pipe's outer wall τ_0 (upward) both **lift** the string. With the sign convention of
:mod:`drill_env.physics.torque_drag` (σ measured up from the bit, a positive ``pressure_gradient_pa_per_m``
raises the hook load) the paper's p_q is the gradient along σ, p_q = −G, so the load per length added to the
tension gradient is −(A_o G + π d_o τ_0) and F_hydraulic < 0 with the pumps on. Bore flow adds no net effective
force (its pressure loss and its wall shear cancel on the pipe); bit-nozzle jet forces are not modelled.

Correlations (slot approximation of the concentric annulus, Bourgoyne, Millheim, Chenevert & Young, *Applied
Drilling Engineering*, SPE Textbook Series 2, 1986, §4.6; the form of API RP 13D's annular laminar equations),
with Δ = D − d_o and v̄ = Q / (π/4 (D² − d_o²)):

* Bingham plastic (plastic viscosity μ_p, yield point τ_y), laminar:  G = 48 μ_p v̄ / Δ² + 6 τ_y / Δ
  (field units: dp/dL = μ_p v̄ / (1000 Δ²) + τ_y / (200 Δ)); apparent viscosity μ_a = μ_p + τ_y Δ / (8 v̄).
* Power law (flow index n, consistency K), laminar: wall shear rate γ_w = (2n + 1)/n · 4 v̄/Δ, τ_w = K γ_w^n,
  G = 4 τ_w / Δ; apparent viscosity μ_a = τ_w / (12 v̄ / Δ).
* Turbulent (both): Blasius, Fanning f = 0.0791 Re^−0.25 on the equivalent diameter D_e = 0.816 Δ with
  Re = ρ v̄ D_e / μ (μ = μ_p for Bingham, μ_a for power law), G = 2 f ρ v̄² / D_e. The flow is turbulent when
  Re_a = ρ v̄ D_e / μ_a > 2100; there the larger of the laminar and turbulent gradients is used, so G grows
  monotonically with Q across the transition.
* Pipe-wall shear from the force balance on the annular fluid, τ_0 = G Δ / 4 (equal wall stresses, slot limit).

Validity (stated, not enforced beyond the checks below): concentric annulus, d_o/D ≳ 0.3 for the slot
approximation (within a few per cent of the exact annulus solution for Newtonian flow), Bingham τ_y small against
the wall stress (Buckingham slot expansion), power law 0.1 ≤ n ≤ 1, Blasius for 3·10³ ≲ Re ≲ 10⁵, isothermal
incompressible mud, pipe not moving (surge/swab ignored). At Q = 0 there is no flow-induced force; for Q → 0⁺ the
Bingham gradient tends to 6 τ_y / Δ, the gel breaking pressure.

Public names: :class:`MudRheology`, :data:`RHEOLOGY_MODELS`, :func:`annular_flow`, :func:`annular_flow_c`
(compiled, for the string kernels), :func:`hydraulic_load_per_m`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb

from drill_env.params._validate import check_range, non_negative

RHEOLOGY_MODELS = ("bingham", "power_law")
BINGHAM, POWER_LAW = 0, 1  # compiled model codes
RE_CRITICAL = 2100.0  # [-] laminar–turbulent transition on the apparent viscosity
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
        g_lam = 48.0 * pv * v / (gap * gap) + 6.0 * yp / gap
        mu_a = pv + yp * gap / (8.0 * v)
        mu_t = pv
    else:
        gamma_w = (2.0 * n + 1.0) / n * 4.0 * v / gap
        tau_w = k * gamma_w**n
        g_lam = 4.0 * tau_w / gap
        mu_a = tau_w / (12.0 * v / gap)
        mu_t = mu_a
    d_e = SLOT_EQUIVALENT_DIAMETER * gap
    g = g_lam
    if mu_a > 0.0 and rho * v * d_e / mu_a > RE_CRITICAL and mu_t > 0.0:
        re = rho * v * d_e / mu_t
        g_turb = 2.0 * 0.0791 * re**-0.25 * rho * v * v / d_e
        if g_turb > g:
            g = g_turb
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
