"""Static drill-string elongation: tension, drag, ballooning and thermal (the paper's §2.2, eqs. 10–13).

docs/physics.md §B.1/§B.3 fix the paper's loose points (equation numbers follow docs/physics.md: §2.2 is eqs. 10–13, with
the uniform thermal term β L ΔT as eq. 12). With s = MD along the string and A_s the steel area, and every integral
taken section by section over the torque-and-drag element grid, this module computes

    ΔL_tension    = ∫ F_eff,0(s)/(E A_s) ds             frictionless effective tension (not E·A_i, docs/physics.md §B.3)
    ΔL_drag       = ∫ [F_eff(s) − F_eff,0(s)]/(E A_s) ds  extra tension from axial friction
    ΔL_ballooning = −(2ν/E) ∫ (Δp_i A_i − Δp_o A_o)/A_s ds  Lubinski (1962), with Poisson's ratio
    ΔL_thermal    = β ∫ ΔT(s) ds                         = β L ΔT for a uniform ΔT (eq. 12)
    ΔL_static     = ΔL_tension + ΔL_drag + ΔL_ballooning + ΔL_thermal

Sign: positive = the string is longer than its tally, so the bit is deeper than the measured depth (docs/physics.md
decision: true bit depth = measured + elongation).

Assumptions:

* F_eff,0 is the effective tension with friction switched off (μ = 0) and the given WOB at the bit, computed with
  the soft-string model of :mod:`drill_env.physics.torque_drag`; F_eff uses the operation's friction. Rotating
  (``operation="drilling"`` or ``"rotating_off_bottom"``) has no axial drag, so ΔL_drag = 0 there, and ΔL_drag = 0
  in a vertical well for every operation. The torque does not stretch the string (no axial–torsional coupling).
* Δp_i, Δp_o are pressure **changes** relative to the tally condition (docs/physics.md §B.3: the paper's 35/15 MPa cannot
  be hydrostatic bottom-hole values); they are uniform, plus an optional hydrostatic part Δρ g TVD(s) from a change
  of mud density. Net internal over-pressure shortens the string.
* The hydrostatic compression of the steel relative to the in-air tally, (1 − 2ν)/E ∫(p_i A_i − p_o A_o)/A_s ds with
  p = ρ g TVD (the term the buoyed-weight formula omits, docs/physics.md §B.1), is **off** by default to match the
  paper; ``hydrostatic_compression=True`` reports it in the ``hydrostatic`` field and the total.
* Thermal expansion is free expansion added to the length (with the bit on bottom it would change WOB instead).
  The paper's eq. 12, β L ΔT with one ΔT over the whole string, is the default (:class:`ThermalProfile` "uniform");
  for a linear geotherm from 0 at the surface to ΔT at the bit the result is half of it, β L ΔT/2 ("linear").
* The frictionless tension uses the same buoyed weight as the T&D model (same mud inside and outside by default).

Public names: :class:`ThermalProfile`, :class:`StaticElongationResult`, :func:`static_elongation`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np
from numpy.typing import NDArray

from drill_env.params._validate import check_range
from drill_env.params.geometry import GRAVITY_M_PER_S2, DrillString, paper_table1_string
from drill_env.physics.torque_drag import TorqueDragModel, TorqueDragResult, check_friction_factor
from drill_env.physics.trajectory import Trajectory

THERMAL_KINDS = ("uniform", "linear", "geothermal")


@dataclass(frozen=True)
class ThermalProfile:
    """Temperature change ΔT(s) of the string relative to the tally condition.

    Kinds:
        * ``"uniform"``: ΔT everywhere, ΔL = β L ΔT (the paper's eq. 12; the default, ΔT = 200 K).
        * ``"linear"``: 0 at the surface to ``delta_t_k`` at the bit, linear in TVD; vertical: ΔL = β L ΔT/2.
          A real geotherm is close to this, so the paper's uniform ΔT is a factor 2 larger than a linear geotherm.
        * ``"geothermal"``: ΔT = ``surface_delta_t_k`` + ``gradient_k_per_m`` · TVD;
          vertical: ΔL = β [ΔT_s L + G_T L²/2].

    Attributes:
        kind: one of ``"uniform"``, ``"linear"``, ``"geothermal"``.
        delta_t_k: ΔT for "uniform", ΔT at the bit for "linear". # [K]
        surface_delta_t_k: T_surface − T_ref for "geothermal". # [K]
        gradient_k_per_m: geothermal gradient G_T for "geothermal". # [K/m]
    """

    kind: str = "uniform"
    delta_t_k: float = 200.0  # [K]
    surface_delta_t_k: float = 0.0  # [K]
    gradient_k_per_m: float = 0.0  # [K/m]

    def __post_init__(self) -> None:
        o = type(self).__name__
        if self.kind not in THERMAL_KINDS:
            raise ValueError(f"{o}.kind must be one of {THERMAL_KINDS}, got {self.kind!r}")
        check_range(o, "delta_t_k", self.delta_t_k, -300.0, 500.0, unit="K")
        check_range(o, "surface_delta_t_k", self.surface_delta_t_k, -300.0, 500.0, unit="K")
        check_range(o, "gradient_k_per_m", self.gradient_k_per_m, -0.2, 0.2, unit="K/m")

    @classmethod
    def uniform(cls, delta_t_k: float) -> ThermalProfile:
        """ΔT everywhere (the paper's eq. 12)."""
        return cls("uniform", delta_t_k=delta_t_k)

    @classmethod
    def linear(cls, delta_t_bit_k: float) -> ThermalProfile:
        """0 at the surface to ``delta_t_bit_k`` at the bit, linear in TVD."""
        return cls("linear", delta_t_k=delta_t_bit_k)

    @classmethod
    def geothermal(cls, surface_delta_t_k: float, gradient_k_per_m: float) -> ThermalProfile:
        """ΔT = ΔT_s + G_T · TVD."""
        return cls(
            "geothermal",
            delta_t_k=0.0,
            surface_delta_t_k=surface_delta_t_k,
            gradient_k_per_m=gradient_k_per_m,
        )

    @classmethod
    def none(cls) -> ThermalProfile:
        """No temperature change."""
        return cls("uniform", delta_t_k=0.0)

    def delta_t_at(self, tvd_m: NDArray[np.float64], bit_tvd_m: float) -> NDArray[np.float64]:
        """ΔT at the given TVDs; ``bit_tvd_m`` scales the "linear" kind. # [K]"""
        tvd = np.asarray(tvd_m, dtype=float)
        if self.kind == "uniform":
            return np.full_like(tvd, self.delta_t_k)
        if self.kind == "linear":
            if bit_tvd_m <= 0.0:
                raise ValueError("ThermalProfile 'linear' needs a bit TVD > 0")
            return self.delta_t_k * tvd / bit_tvd_m
        return self.surface_delta_t_k + self.gradient_k_per_m * tvd


@dataclass(frozen=True)
class StaticElongationResult:
    """Static elongation components (paper §2.2, eqs. 10–13); positive = string longer than its tally = bit deeper.

    Attributes:
        tension: ΔL from the frictionless effective tension. # [m]
        drag: extra ΔL from axial friction. # [m]
        ballooning: Lubinski ballooning from the pressure changes. # [m]
        thermal: free thermal expansion. # [m]
        hydrostatic: hydrostatic compression of the steel (0 unless requested). # [m]
        total: sum of the above. # [m]
        torque_drag: the T&D result of the operation (for hook load, tension profile, neutral point).
    """

    tension: float  # [m]
    drag: float  # [m]
    ballooning: float  # [m]
    thermal: float  # [m]
    hydrostatic: float = 0.0  # [m]
    total: float = field(init=False)  # [m]
    torque_drag: TorqueDragResult | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("tension", "drag", "ballooning", "thermal", "hydrostatic"):
            v = float(getattr(self, name))
            if not math.isfinite(v):
                raise ValueError(f"StaticElongationResult.{name} must be finite, got {v!r}")
            object.__setattr__(self, name, v)
        object.__setattr__(
            self, "total", self.tension + self.drag + self.ballooning + self.thermal + self.hydrostatic
        )

    def as_dict(self) -> dict[str, float]:
        """The components and the total in metres."""
        d = asdict(self)
        d.pop("torque_drag")
        return {k: float(v) for k, v in d.items()}


def _defaults(
    o: str, string: DrillString | None, trajectory: Trajectory | None, thermal: ThermalProfile | None,
    bit_md_m: float | None,
) -> tuple[DrillString, Trajectory, ThermalProfile]:  # fmt: skip
    """The string (Table 1), trajectory (vertical to the bit) and thermal profile (uniform 200 K) by default."""
    string = paper_table1_string() if string is None else string
    if not isinstance(string, DrillString):
        raise ValueError(f"{o}.string must be a DrillString, got {type(string).__name__}")
    if trajectory is None:
        trajectory = Trajectory.vertical(string.length_m if bit_md_m is None else float(bit_md_m))
    thermal = ThermalProfile() if thermal is None else thermal
    if not isinstance(thermal, ThermalProfile):
        raise ValueError(f"{o}.thermal must be a ThermalProfile or None, got {type(thermal).__name__}")
    return string, trajectory, thermal


def _check_pressure_changes(o: str, dp: tuple[float, float, float, float]) -> None:
    """Δp_i, Δp_o in ±300 MPa and Δρ_i, Δρ_o in ±2500 kg/m³."""
    for name, val in (("delta_p_inner_pa", dp[0]), ("delta_p_outer_pa", dp[1])):
        check_range(o, name, val, -3e8, 3e8, unit="Pa")
    for name, val in (("delta_rho_inner_kg_per_m3", dp[2]), ("delta_rho_outer_kg_per_m3", dp[3])):
        check_range(o, name, val, -2500.0, 2500.0, unit="kg/m³")


def _integral_over_ea(model: TorqueDragModel, f_nodes: NDArray[np.float64]) -> float:
    """∫ F/(E A) ds of node forces ``f_nodes`` over the elements (trapezoidal). # [m]"""
    ea = model.youngs_modulus_pa * model.steel_area_m2
    return float(np.sum(0.5 * (f_nodes[:-1] + f_nodes[1:]) * model.elements.ds_m / ea))


def _thermal(model: TorqueDragModel, thermal: ThermalProfile) -> float:
    """Thermal elongation ∫ β ΔT ds of the temperature profile (eq. 13). # [m]"""
    el = model.elements
    dt_edges = thermal.delta_t_at(el.tvd_edges_m, float(el.tvd_edges_m[-1]))
    return float(np.sum(model.thermal_expansion_per_k * 0.5 * (dt_edges[:-1] + dt_edges[1:]) * el.ds_m))


def _tvd_mid(model: TorqueDragModel) -> NDArray[np.float64]:
    el = model.elements
    return 0.5 * (el.tvd_edges_m[:-1] + el.tvd_edges_m[1:])


def _ballooning(model: TorqueDragModel, dp: tuple[float, float, float, float]) -> float:
    """Lubinski ballooning (eq. 12) of the pressure changes ``dp`` = (Δp_i, Δp_o, Δρ_i, Δρ_o). # [m]"""
    tvd_mid = _tvd_mid(model)
    dp_i = float(dp[0]) + float(dp[2]) * GRAVITY_M_PER_S2 * tvd_mid
    dp_o = float(dp[1]) + float(dp[3]) * GRAVITY_M_PER_S2 * tvd_mid
    nu_e = model.poisson_ratio / model.youngs_modulus_pa
    a_i, a_o, a_s = model.inner_area_m2, model.outer_area_m2, model.steel_area_m2
    return float(-2.0 * np.sum(nu_e * (dp_i * a_i - dp_o * a_o) / a_s * model.elements.ds_m))


def _hydrostatic(model: TorqueDragModel, rho_inner: float, rho_outer: float) -> float:
    """Hydrostatic compression of the steel under the bore and annulus mud columns. # [m]"""
    tvd_mid = _tvd_mid(model)
    p_i = rho_inner * GRAVITY_M_PER_S2 * tvd_mid
    p_o = rho_outer * GRAVITY_M_PER_S2 * tvd_mid
    a_i, a_o, a_s = model.inner_area_m2, model.outer_area_m2, model.steel_area_m2
    coef = (1.0 - 2.0 * model.poisson_ratio) / model.youngs_modulus_pa
    return float(np.sum(coef * (p_i * a_i - p_o * a_o) / a_s * model.elements.ds_m))


def static_elongation(
    string: DrillString | None = None,
    *,
    trajectory: Trajectory | None = None,
    wob_n: float = 0.0,
    mud_density_kg_per_m3: float = 1200.0,
    friction_factor: float = 0.25,
    operation: str = "drilling",
    sliding: bool = False,
    delta_p_inner_pa: float = 35e6,
    delta_p_outer_pa: float = 15e6,
    delta_rho_inner_kg_per_m3: float = 0.0,
    delta_rho_outer_kg_per_m3: float = 0.0,
    thermal: ThermalProfile | None = None,
    inner_mud_density_kg_per_m3: float | None = None,
    bit_md_m: float | None = None,
    pressure_gradient_pa_per_m: float = 0.0,
    shear_stress_pa: float = 0.0,
    hydrostatic_compression: bool = False,
    max_element_length_m: float = 5.0,
) -> StaticElongationResult:
    """Static elongation of a string in a well (paper §2.2, eqs. 10–13; docs/physics.md §B.1, §B.3).

    With no arguments this is the paper's Table 1 case: :func:`~drill_env.params.geometry.paper_table1_string`
    (vertical 5000 m of 5" × 4.25" pipe, E = 2.05e11 Pa, ρ_s = 7850 kg/m³, ν = 0.3, β = 12e-6 1/K), mud 1200 kg/m³,
    Δp_i/Δp_o = 35/15 MPa as uniform pressure changes, uniform ΔT = 200 K, WOB = 0, μ = 0.25 (rotating, so no drag).

    Args:
        string: the string, bit first (default: Table 1).
        trajectory: the well path (default: vertical to the bit).
        wob_n: weight on bit. # [N]
        mud_density_kg_per_m3: annulus mud density in [500, 3000]. # [kg/m³]
        friction_factor: μ in [0, 1] for the drag term. # [-]
        operation: T&D operation (``"trip_out"``, ``"trip_in"``, ``"rotating_off_bottom"``, ``"drilling"``).
        sliding: slide drilling (``operation="drilling"`` only).
        delta_p_inner_pa: uniform bore pressure change Δp_i. # [Pa]
        delta_p_outer_pa: uniform annulus pressure change Δp_o. # [Pa]
        delta_rho_inner_kg_per_m3: bore mud-density change (adds Δρ_i g TVD to Δp_i). # [kg/m³]
        delta_rho_outer_kg_per_m3: annulus mud-density change (adds Δρ_o g TVD to Δp_o). # [kg/m³]
        thermal: temperature profile (default: the paper's uniform 200 K; ``ThermalProfile.none()`` for none).
        inner_mud_density_kg_per_m3: bore mud density (default: same as the annulus). # [kg/m³]
        bit_md_m: MD of the bit (default: string length). # [m]
        pressure_gradient_pa_per_m: p_q of eq. 7 (enters the tension). # [Pa/m]
        shear_stress_pa: τ_0 of eq. 7. # [Pa]
        hydrostatic_compression: also report the hydrostatic compression of the steel.
        max_element_length_m: element length of the integration grid. # [m]

    Returns:
        :class:`StaticElongationResult` in metres.

    Raises:
        ValueError: naming the parameter, for out-of-range inputs.
    """
    o = "static_elongation"
    string, trajectory, thermal = _defaults(o, string, trajectory, thermal, bit_md_m)
    check_friction_factor(o, friction_factor)
    check_range(o, "wob_n", wob_n, -1e8, 1e8, unit="N")
    dp = (delta_p_inner_pa, delta_p_outer_pa, delta_rho_inner_kg_per_m3, delta_rho_outer_kg_per_m3)
    _check_pressure_changes(o, dp)

    model = TorqueDragModel(
        trajectory, string, mud_density_kg_per_m3=mud_density_kg_per_m3,
        inner_mud_density_kg_per_m3=inner_mud_density_kg_per_m3, bit_md_m=bit_md_m,
        max_element_length_m=max_element_length_m, pressure_gradient_pa_per_m=pressure_gradient_pa_per_m,
        shear_stress_pa=shear_stress_pa,
    )  # fmt: skip
    res_op = model.run(operation, wob_n=wob_n, friction_factor=friction_factor, sliding=sliding)
    res_0 = model.run("drilling", wob_n=wob_n, friction_factor=0.0)
    d_tension = _integral_over_ea(model, res_0.tension_n)
    d_drag = _integral_over_ea(model, res_op.tension_n - res_0.tension_n)
    d_balloon = _ballooning(model, dp)
    d_hydro = 0.0
    if hydrostatic_compression:
        rho_i = mud_density_kg_per_m3 if inner_mud_density_kg_per_m3 is None else inner_mud_density_kg_per_m3
        d_hydro = _hydrostatic(model, float(rho_i), float(mud_density_kg_per_m3))
    d_thermal = _thermal(model, thermal)

    return StaticElongationResult(tension=d_tension, drag=d_drag, ballooning=d_balloon, thermal=d_thermal,
                                  hydrostatic=d_hydro, torque_drag=res_op)  # fmt: skip
