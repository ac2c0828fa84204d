"""Parameters of the lumped axial–torsional RGD model (paper eqs. 14–21, Table 2; docs/physics.md §A).

Three frozen dataclasses:

* :class:`BitParams` — the bit–rock interface law of docs/physics.md §A.2 (ε comes from the formation).
* :class:`LumpedStringParams` — M, I, K_a, K_t, C_a, C_t and the submerged weight W_s.
* :class:`LumpedModel` — both together; :func:`paper_table2` is the paper preset (with M = 3.4e4 kg, see below)
  and :func:`lumped_from_geometry` derives M, I, K_a, K_t from a :class:`~drill_env.params.geometry.DrillString`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba as nb

from drill_env.params._validate import check_range, non_negative, positive
from drill_env.params.geometry import DrillString, reference_rgd_string

MUD_DENSITY_DEFAULT_KG_PER_M3 = 1200.0  # [kg/m³] the paper's mud density (docs/physics.md §B.3)


@nb.njit(cache=True, inline="always")
def wear_flat_friction(
    contact_strength_pa: float, radius_m: float, wear_flat_m: float, friction_mu: float, gamma: float
) -> tuple[float, float, float]:
    """Friction of the wear flats (paper eq. 19; docs/physics.md §A.2): W_f = σ a l, T_f = ½ μ γ a W_f.

    Returns (W_f [N], T_f [N·m], ½ μ γ a [m]: torque per newton of contact force, also used for blade-body
    contact beyond the cutter exposure). The one implementation: the parameter presets, the env's bit wear and
    every kernel call it (re-exported by :mod:`drill_env.physics.bitrock`).
    """
    wf = contact_strength_pa * radius_m * wear_flat_m
    torque_per_n = 0.5 * friction_mu * gamma * radius_m
    return wf, torque_per_n * wf, torque_per_n


@dataclass(frozen=True)
class BitParams:
    """PDC bit and bit–rock interface law (Detournay & Defourny 1992; paper eqs. 18–19; docs/physics.md §A.2).

    W_c = ζ ε a d, T_c = ½ ε a² d with d = n d_n the depth per revolution;
    W_f = σ a l, T_f = ½ μ γ a W_f (l is the total wear-flat length, docs/physics.md decision).

    Founder point (optional, off in the paper preset): cutters stand out of the blade by ``cutter_exposure_m``
    per blade; once the per-blade depth of cut d_n exceeds it the blade body contacts the rock (Detournay,
    Richard & Shepherd 2008, "phase III"): further WOB is carried by that contact with stiffness
    ``body_contact_stiffness_n_per_m`` and friction μ γ, so ROP stops growing with WOB while torque keeps rising.
    """

    radius_m: float = 0.108  # [m] a, bit radius (8.5" bit)
    n_blades: int = 4  # [-] n
    zeta: float = 0.6  # [-] ζ, cutter-face inclination (vertical/horizontal cutting-force ratio)
    contact_strength_pa: float = 60e6  # [Pa] σ
    wear_flat_m: float = 1.2e-3  # [m] l, total wear-flat length
    friction_mu: float = 0.6  # [-] μ, bit–rock friction at the wear flats
    gamma: float = 1.0  # [-] γ, bit geometry factor
    cutter_exposure_m: float = math.inf  # [m] h_e, per-blade depth of cut at which the blade body touches
    body_contact_stiffness_n_per_m: float = 2e8  # [N/m] k_b, axial stiffness of the blade-body contact

    def __post_init__(self) -> None:
        o = type(self).__name__
        if not (self.cutter_exposure_m > 0.0):  # inf allowed (no founder)
            raise ValueError(
                f"{o}.cutter_exposure_m must be > 0 m (inf: no founder), got {self.cutter_exposure_m!r}"
            )
        check_range(
            o, "body_contact_stiffness_n_per_m", self.body_contact_stiffness_n_per_m, 0.0, 1e10, unit="N/m"
        )
        check_range(o, "radius_m", self.radius_m, 0.0, 1.0, lo_open=True, unit="m")
        if (
            not isinstance(self.n_blades, int)
            or isinstance(self.n_blades, bool)
            or not 1 <= self.n_blades <= 16
        ):
            raise ValueError(f"{o}.n_blades must be an integer in [1, 16], got {self.n_blades!r}")
        check_range(o, "zeta", self.zeta, 0.0, 5.0, lo_open=True)
        non_negative(o, "contact_strength_pa", self.contact_strength_pa, "Pa")
        check_range(o, "wear_flat_m", self.wear_flat_m, 0.0, 0.1, unit="m")
        check_range(o, "friction_mu", self.friction_mu, 0.0, 5.0)
        check_range(o, "gamma", self.gamma, 0.0, 10.0, lo_open=True)

    @property
    def friction_force_n(self) -> float:
        """W_f = σ a l (paper eq. 19 with l the total wear-flat length). # [N]"""
        return self._friction()[0]

    @property
    def friction_torque_nm(self) -> float:
        """T_f = ½ μ γ a W_f. # [N·m]"""
        return self._friction()[1]

    @property
    def body_torque_per_n_m(self) -> float:
        """½ μ γ a: torque per newton of wear-flat or blade-body contact force. # [m]"""
        return self._friction()[2]

    def _friction(self) -> tuple[float, float, float]:
        return wear_flat_friction(
            self.contact_strength_pa, self.radius_m, self.wear_flat_m, self.friction_mu, self.gamma
        )

    @property
    def beta(self) -> float:
        """β = μ γ ζ (docs/physics.md §A.2, E0 = (1 − β) ε)."""
        return self.friction_mu * self.gamma * self.zeta

    @property
    def sector_rad(self) -> float:
        """Angle between blades, 2π/n. # [rad]"""
        return 2.0 * math.pi / self.n_blades


@dataclass(frozen=True)
class LumpedStringParams:
    """Lumped string of paper eqs. (14)–(15) in the spring-driven form of docs/physics.md §A.1.

    M Ẍ + C_a (Ẋ − V_top) + K_a (X − U_top) = W_s − W,   I Φ̈ + C_t (Φ̇ − Ω_top) + K_t (Φ − Θ_top) = −T.
    """

    mass_kg: float = 3.4e4  # [kg] M (the paper's 3.4e3 is a typo: docs/physics.md §A.7)
    inertia_kg_m2: float = 116.0  # [kg·m²] I
    axial_stiffness_n_per_m: float = 7.0e5  # [N/m] K_a
    torsional_stiffness_nm_per_rad: float = 938.0  # [N·m/rad] K_t
    axial_damping_n_s_per_m: float = 1.56e4  # [N·s/m] C_a
    torsional_damping_nm_s_per_rad: float = 32.9  # [N·m·s/rad] C_t
    submerged_weight_n: float = 4.4e5  # [N] W_s, off-bottom hook load of the whole string

    def __post_init__(self) -> None:
        o = type(self).__name__
        positive(o, "mass_kg", self.mass_kg, "kg")
        positive(o, "inertia_kg_m2", self.inertia_kg_m2, "kg·m²")
        positive(o, "axial_stiffness_n_per_m", self.axial_stiffness_n_per_m, "N/m")
        positive(o, "torsional_stiffness_nm_per_rad", self.torsional_stiffness_nm_per_rad, "N·m/rad")
        non_negative(o, "axial_damping_n_s_per_m", self.axial_damping_n_s_per_m, "N·s/m")
        non_negative(o, "torsional_damping_nm_s_per_rad", self.torsional_damping_nm_s_per_rad, "N·m·s/rad")
        non_negative(o, "submerged_weight_n", self.submerged_weight_n, "N")

    @property
    def axial_frequency_rad_per_s(self) -> float:
        """ω_a = sqrt(K_a / M)."""
        return math.sqrt(self.axial_stiffness_n_per_m / self.mass_kg)

    @property
    def torsional_frequency_rad_per_s(self) -> float:
        """ω_t = sqrt(K_t / I)."""
        return math.sqrt(self.torsional_stiffness_nm_per_rad / self.inertia_kg_m2)

    @property
    def eta(self) -> float:
        """η = ω_a / ω_t, the table's ratio of natural frequencies (1.5956 with M = 3.4e4)."""
        return self.axial_frequency_rad_per_s / self.torsional_frequency_rad_per_s

    @property
    def axial_damping_ratio(self) -> float:
        """ζ_a = C_a / (2 sqrt(K_a M))."""
        return self.axial_damping_n_s_per_m / (2.0 * math.sqrt(self.axial_stiffness_n_per_m * self.mass_kg))

    @property
    def torsional_damping_ratio(self) -> float:
        """ζ_t = C_t / (2 sqrt(K_t I))."""
        return self.torsional_damping_nm_s_per_rad / (
            2.0 * math.sqrt(self.torsional_stiffness_nm_per_rad * self.inertia_kg_m2)
        )


AXIAL_MODES = ("spring", "wob")


@dataclass(frozen=True)
class LumpedModel:
    """String + bit, plus the axial boundary condition.

    ``axial_mode="spring"`` is the spring-driven form (A2a) with the block moving the top of the axial spring;
    ``axial_mode="wob"`` is the original WOB-controlled RGD form (A1a), M Ẍ = W_0 − W, with W_0 = W_s − hook load.
    """

    string: LumpedStringParams = field(default_factory=LumpedStringParams)
    bit: BitParams = field(default_factory=BitParams)
    axial_mode: str = "spring"

    def __post_init__(self) -> None:
        if self.axial_mode not in AXIAL_MODES:
            raise ValueError(f"LumpedModel.axial_mode must be one of {AXIAL_MODES}, got {self.axial_mode!r}")
        if not isinstance(self.string, LumpedStringParams):
            raise ValueError("LumpedModel.string must be a LumpedStringParams")
        if not isinstance(self.bit, BitParams):
            raise ValueError("LumpedModel.bit must be a BitParams")


def paper_table2(axial_mode: str = "spring") -> LumpedModel:
    """Table 2 of the paper with **M = 3.4e4 kg** (the printed 3.4e3 is inconsistent with its own η = 1.6 and both
    5 % damping ratios; docs/physics.md §A.7). W_s is the buoyed weight of the §A.7 reference geometry in 1200 kg/m³ mud."""
    ws = reference_rgd_string().buoyed_weight_n(MUD_DENSITY_DEFAULT_KG_PER_M3)
    return LumpedModel(
        string=LumpedStringParams(submerged_weight_n=ws), bit=BitParams(), axial_mode=axial_mode
    )


def lumped_from_geometry(
    string: DrillString,
    *,
    axial_damping_ratio: float = 0.05,
    torsional_damping_ratio: float = 0.05,
    mud_density_kg_per_m3: float = MUD_DENSITY_DEFAULT_KG_PER_M3,
) -> LumpedStringParams:
    """Derive M, I, K_a, K_t from string geometry by Rayleigh lumping (docs/physics.md §A.7).

    Collars are a rigid mass at the bit; the compliant sections (pipe, HWDP) are springs in series whose own mass
    contributes one third (Rayleigh):

        K_a = 1 / Σ L_i/(E A_i),   K_t = 1 / Σ L_i/(G J_i),
        M = Σ_collar ρ A L + ⅓ Σ_pipe ρ A L,   I = Σ_collar ρ J L + ⅓ Σ_pipe ρ J L,
        C = 2 ζ sqrt(K M).

    With :func:`~drill_env.params.geometry.reference_rgd_string` this reproduces Table 2:
    M = 34 426 kg, I = 115.54 kg·m², K_a = 7.0136e5 N/m, K_t = 938.10 N·m/rad.
    """
    check_range("lumped_from_geometry", "axial_damping_ratio", axial_damping_ratio, 0.0, 2.0)
    check_range("lumped_from_geometry", "torsional_damping_ratio", torsional_damping_ratio, 0.0, 2.0)
    compliant = [s for s in string.sections if s.kind != "collar"]
    rigid = [s for s in string.sections if s.kind == "collar"]
    if not compliant:
        raise ValueError("lumped_from_geometry: string must contain at least one pipe or hwdp section")
    flex_a = sum(s.length_m / (s.youngs_modulus_pa * s.steel_area_m2) for s in compliant)
    flex_t = sum(s.length_m / (s.shear_modulus_pa * s.polar_moment_m4) for s in compliant)
    k_a, k_t = 1.0 / flex_a, 1.0 / flex_t
    m = sum(s.mass_kg for s in rigid) + sum(s.mass_kg for s in compliant) / 3.0
    inertia = (
        sum(s.density_kg_per_m3 * s.polar_moment_m4 * s.length_m for s in rigid)
        + sum(s.density_kg_per_m3 * s.polar_moment_m4 * s.length_m for s in compliant) / 3.0
    )
    return LumpedStringParams(
        mass_kg=m,
        inertia_kg_m2=inertia,
        axial_stiffness_n_per_m=k_a,
        torsional_stiffness_nm_per_rad=k_t,
        axial_damping_n_s_per_m=2.0 * axial_damping_ratio * math.sqrt(k_a * m),
        torsional_damping_nm_s_per_rad=2.0 * torsional_damping_ratio * math.sqrt(k_t * inertia),
        submerged_weight_n=string.buoyed_weight_n(mud_density_kg_per_m3),
    )
