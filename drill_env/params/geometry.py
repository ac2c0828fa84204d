"""Drill-string geometry and materials: tubular sections and the string they make.

One geometry describes the string for both the static elongation (docs/physics.md §B.1, the paper's eqs. 10–13)
and the lumped dynamic model (docs/physics.md §A.7, via :func:`drill_env.params.lumped.lumped_from_geometry`),
so that the two parts of the depth correction describe the same string.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from drill_env.params._validate import check_range, non_negative, positive
from drill_env.params.trajectory import Trajectory

GRAVITY_M_PER_S2 = 9.80665  # [m/s²] standard gravity

SECTION_KINDS = ("pipe", "hwdp", "collar")


@dataclass(frozen=True)
class PipeSection:
    """One uniform tubular section (drill pipe, heavy-weight pipe or drill collar).

    Attributes:
        length_m: section length along the hole. # [m]
        od_m: outer diameter. # [m]
        id_m: inner (bore) diameter, ``0 <= id_m < od_m``. # [m]
        youngs_modulus_pa: E. # [Pa]
        shear_modulus_pa: G. # [Pa]
        density_kg_per_m3: steel density ρ_s. # [kg/m³]
        poisson_ratio: ν, used by Lubinski ballooning. # [-]
        thermal_expansion_per_k: linear expansion coefficient β. # [1/K]
        kind: ``"pipe"``, ``"hwdp"`` or ``"collar"``; collars are the rigid BHA in the lumped model.
    """

    length_m: float  # [m]
    od_m: float  # [m]
    id_m: float  # [m]
    youngs_modulus_pa: float = 2.0e11  # [Pa]
    shear_modulus_pa: float = 7.7e10  # [Pa]
    density_kg_per_m3: float = 7850.0  # [kg/m³]
    poisson_ratio: float = 0.3  # [-]
    thermal_expansion_per_k: float = 12e-6  # [1/K]
    kind: str = "pipe"

    def __post_init__(self) -> None:
        o = type(self).__name__
        positive(o, "length_m", self.length_m, "m")
        check_range(o, "od_m", self.od_m, 0.0, 2.0, lo_open=True, unit="m")
        check_range(o, "id_m", self.id_m, 0.0, self.od_m, hi_open=True, unit="m")
        positive(o, "youngs_modulus_pa", self.youngs_modulus_pa, "Pa")
        positive(o, "shear_modulus_pa", self.shear_modulus_pa, "Pa")
        positive(o, "density_kg_per_m3", self.density_kg_per_m3, "kg/m³")
        check_range(o, "poisson_ratio", self.poisson_ratio, 0.0, 0.5, hi_open=True)
        check_range(o, "thermal_expansion_per_k", self.thermal_expansion_per_k, 0.0, 1e-4, unit="1/K")
        if self.kind not in SECTION_KINDS:
            raise ValueError(f"{o}.kind must be one of {SECTION_KINDS}, got {self.kind!r}")

    @property
    def steel_area_m2(self) -> float:
        """A_s = π/4 (OD² − ID²), the area in E·A (docs/physics.md §B.3)."""
        return math.pi / 4.0 * (self.od_m**2 - self.id_m**2)

    @property
    def inner_area_m2(self) -> float:
        """A_i = π/4 ID², the bore."""
        return math.pi / 4.0 * self.id_m**2

    @property
    def outer_area_m2(self) -> float:
        """A_o = π/4 OD²."""
        return math.pi / 4.0 * self.od_m**2

    @property
    def polar_moment_m4(self) -> float:
        """J = π/32 (OD⁴ − ID⁴)."""
        return math.pi / 32.0 * (self.od_m**4 - self.id_m**4)

    @property
    def mass_kg(self) -> float:
        """Steel mass of the section."""
        return self.density_kg_per_m3 * self.steel_area_m2 * self.length_m

    @property
    def axial_stiffness_n_per_m(self) -> float:
        """E A_s / L."""
        return self.youngs_modulus_pa * self.steel_area_m2 / self.length_m

    @property
    def torsional_stiffness_nm_per_rad(self) -> float:
        """G J / L."""
        return self.shear_modulus_pa * self.polar_moment_m4 / self.length_m

    def buoyed_weight_per_m(self, mud_density_kg_per_m3: float) -> float:
        """w_b = (ρ_s A_s + ρ_i A_i − ρ_o A_o) g with the same fluid inside and outside (docs/physics.md §B.1). # [N/m]"""
        return GRAVITY_M_PER_S2 * self.steel_area_m2 * (self.density_kg_per_m3 - mud_density_kg_per_m3)


@dataclass(frozen=True)
class DrillString:
    """A string of sections listed **from the bit upward** (BHA collars first, then pipe), with its mud and well.

    One object feeds the static elongation, the torque & drag model, :func:`~drill_env.params.lumped_from_geometry`
    and the distributed string (:func:`drill_env.physics.distributed_params.build_distributed`). The fields after
    ``sections`` have defaults, so every string built before they existed describes the same string as before.

    Attributes:
        sections: the sections, bit first.
        mud_density_kg_per_m3: mud density ρ_m, inside and outside the string, in [500, 3000]. # [kg/m³]
        trajectory: the well path (a :class:`drill_env.params.trajectory.Trajectory`); ``None`` is a vertical hole
            down to the bit.
        bit_md_m: measured depth of the bit; ``None`` puts the top of the string at the surface (bit MD = length). # [m]
        block_weight_n: travelling-equipment weight included in the hook load, ≥ 0. # [N]
    """

    sections: tuple[PipeSection, ...] = field(default_factory=tuple)
    mud_density_kg_per_m3: float = 1200.0  # [kg/m³]
    trajectory: Any = None  # Trajectory | None
    bit_md_m: float | None = None  # [m]
    block_weight_n: float = 0.0  # [N]

    def __post_init__(self) -> None:
        if not isinstance(self.sections, tuple):
            object.__setattr__(self, "sections", tuple(self.sections))
        if len(self.sections) == 0:
            raise ValueError("DrillString.sections must hold at least one PipeSection, got none")
        for i, s in enumerate(self.sections):
            if not isinstance(s, PipeSection):
                raise ValueError(f"DrillString.sections[{i}] must be a PipeSection, got {type(s).__name__}")
        check_range(
            "DrillString", "mud_density_kg_per_m3", self.mud_density_kg_per_m3, 500.0, 3000.0, unit="kg/m³"
        )
        non_negative("DrillString", "block_weight_n", self.block_weight_n, "N")
        length = sum(s.length_m for s in self.sections)
        if self.trajectory is not None:
            if not isinstance(self.trajectory, Trajectory):
                raise ValueError(
                    f"DrillString.trajectory must be a Trajectory or None, got {type(self.trajectory).__name__}"
                )
        td = math.inf if self.trajectory is None else self.trajectory.td_m
        if self.bit_md_m is not None:
            check_range("DrillString", "bit_md_m", self.bit_md_m, length - 1e-6, td + 1e-6,
                        unit="m (string length to trajectory TD)")  # fmt: skip
        elif length > td + 1e-6:
            raise ValueError(
                f"DrillString.trajectory is shorter than the string: TD {td:g} m < string length {length:g} m"
            )

    @property
    def bit_depth_md_m(self) -> float:
        """MD of the bit: ``bit_md_m`` or the string length. # [m]"""
        return self.length_m if self.bit_md_m is None else float(self.bit_md_m)

    def well_trajectory(self) -> Any:
        """``trajectory``, or a vertical hole to the bit when it is ``None`` (a Trajectory)."""
        if self.trajectory is not None:
            return self.trajectory

        return Trajectory.vertical(self.bit_depth_md_m)

    @property
    def length_m(self) -> float:
        """Total string length."""
        return sum(s.length_m for s in self.sections)

    @property
    def mass_kg(self) -> float:
        """Total steel mass."""
        return sum(s.mass_kg for s in self.sections)

    def buoyed_weight_n(self, mud_density_kg_per_m3: float) -> float:
        """Submerged weight of the whole string hanging vertically, W_s. # [N]"""
        return sum(s.buoyed_weight_per_m(mud_density_kg_per_m3) * s.length_m for s in self.sections)

    def section_at(self, distance_from_bit_m: float) -> PipeSection:
        """Section containing the point at ``distance_from_bit_m`` above the bit."""
        acc = 0.0
        for s in self.sections:
            acc += s.length_m
            if distance_from_bit_m <= acc:
                return s
        return self.sections[-1]


def pipe_5in_4p25in(length_m: float, **kw: float) -> PipeSection:
    """5" × 4.25" drill pipe (OD 0.127 m, ID 0.10795 m): the paper's Table 1 areas (docs/physics.md §B.3)."""
    return PipeSection(length_m=length_m, od_m=0.127, id_m=0.10795, **kw)  # type: ignore[arg-type]


def paper_table1_string() -> DrillString:
    """Table 1 of the paper: a uniform vertical 5000 m string of 5" × 4.25" pipe, E = 2.05e11 Pa.

    Assumptions where the paper gives none (stated in README): steel density 7850 kg/m³, Poisson's ratio 0.3,
    G = 7.7e10 Pa. The steel area is 3.515e-3 m² (the paper's 3.51e-3), the bore 9.152e-3 m² (paper 9.16e-3).
    """
    return DrillString((pipe_5in_4p25in(5000.0, youngs_modulus_pa=2.05e11, thermal_expansion_per_k=12e-6),))


def reference_rgd_string(pipe_length_m: float = 1000.0, bha_length_m: float = 200.0) -> DrillString:
    """RGD-type reference geometry of docs/physics.md §A.7 from which Table 2's M, I, K_a, K_t are reconstructed.

    Pipe r_o = 0.0635, r_i = 0.054 m; collars r_o = 0.0762, r_i = 0.0286 m; E = 200 GPa, G = 77 GPa, ρ = 8000 kg/m³.
    """
    common = {"youngs_modulus_pa": 2.0e11, "shear_modulus_pa": 7.7e10, "density_kg_per_m3": 8000.0}
    bha = PipeSection(length_m=bha_length_m, od_m=2 * 0.0762, id_m=2 * 0.0286, kind="collar", **common)
    pipe = PipeSection(length_m=pipe_length_m, od_m=2 * 0.0635, id_m=2 * 0.054, kind="pipe", **common)
    return DrillString((bha, pipe))


def physics_d5_string(
    pipe_length_m: float = 4800.0, collar_length_m: float = 200.0, **kw: Any
) -> DrillString:
    """docs/physics.md §D.5 example: 4,800 m of 5" × 4.25" pipe over 200 m of 6.5" × 2.8125" collars.

    E = 207 GPa, G = 79.6 GPa, ρ_s = 7,850 kg/m³ (closed-form free-bit frequencies: axial 0.2225 / 0.6836 /
    1.1719 Hz, torsional 0.1344 / 0.4168 / 0.7199 Hz). Extra keywords (``mud_density_kg_per_m3``,
    ``trajectory``, ``bit_md_m``, ``block_weight_n``) go to :class:`DrillString`.
    """
    mat = {"youngs_modulus_pa": 2.07e11, "shear_modulus_pa": 7.96e10, "density_kg_per_m3": 7850.0}
    collar = PipeSection(
        length_m=collar_length_m, od_m=6.5 * 0.0254, id_m=2.8125 * 0.0254, kind="collar", **mat
    )
    pipe = PipeSection(length_m=pipe_length_m, od_m=5.0 * 0.0254, id_m=4.25 * 0.0254, kind="pipe", **mat)
    return DrillString((collar, pipe), **kw)
