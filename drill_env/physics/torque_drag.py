"""Soft-string torque and drag along a minimum-curvature trajectory (Johancsik, Friesen & Dawson 1984).

docs/physics.md §B.1 and the paper's eqs. 1–7. The string is a cable lying on the low or high side of the hole; bending
stiffness is ignored. With σ the distance up from the bit, F the effective tension and n the contact (normal)
force per unit length (the paper's F_c, eq. 2, with the friction factor taken out of the root):

    dF/dσ = w_b cos θ + f μ n + (A_o p_q − π d_o τ_0)               (eqs. 1, 4, 5, 7)
    dM/dσ = μ r n          (rotating only)
    n     = √[(F sin θ φ')² + (F θ' − w_b sin θ)²]                   (eq. 2; docs/physics.md §B.1)

with f = +1 pulling out of hole (friction adds to the tension), f = −1 running in or slide drilling (friction
subtracts) and f = 0 when the string rotates (all friction goes into torque, no axial drag). The boundary values at
the bit are F = −WOB and M = TOB; the effective tension at the top of the string plus the travelling-equipment
weight is the hook load, and M at the top is the surface torque.

Assumptions (stated once, valid for every function here):

* Effective tension (Lubinski/Sparks): buoyancy enters through w_b = g(ρ_s A_s + ρ_i A_i − ρ_o A_o), same mud inside
  and outside by default (docs/physics.md §B.1); the effective force at an open-ended bit is −WOB.
* θ' and sin θ φ' are the exact curvature components of the minimum-curvature arc at each element midpoint
  (:meth:`~drill_env.physics.trajectory.Trajectory.elements`); the weight term uses the exact ΔTVD of the element.
* Each element is integrated by Heun's method (trapezoidal predictor–corrector), second order in the element
  length, so a pure bend reproduces the capstan law F₂ = F₁ e^{±μβ} to O((μβ_e)³) per element.
* Contact radius r = OD/2 of the section (tool joints ignored); one friction factor for the whole hole.
* The hydraulic term of eq. 7 uses a uniform flow-induced pressure gradient p_q and annular wall shear τ_0 and is
  added to the tension gradient with the paper's sign: p_q > 0 raises the hook load, τ_0 > 0 (upward shear from
  annular flow) lowers it. Bit-nozzle jet forces are not modelled.
* The string occupies MD from ``bit_md_m − L`` to ``bit_md_m`` (sections bit-first); ``bit_md_m`` defaults to the
  string length, so the top of the string is at the surface. If it is deeper, "surface" values are at the top of
  the modelled string.

Public names: :data:`OPERATIONS`, :class:`TorqueDragModel`, :class:`TorqueDragResult`, :func:`torque_drag`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from drill_env.params._validate import check_range, non_negative, positive
from drill_env.params.geometry import GRAVITY_M_PER_S2, DrillString, PipeSection
from drill_env.physics.trajectory import Trajectory, TrajectoryElements

OPERATIONS = ("trip_out", "trip_in", "rotating_off_bottom", "drilling")
MUD_DENSITY_RANGE_KG_PER_M3 = (500.0, 3000.0)  # [kg/m³] accepted mud densities
FRICTION_FACTOR_RANGE = (0.0, 1.0)  # [-] accepted friction factors

_F = NDArray[np.float64]


class KernelArrays(NamedTuple):
    """Element arrays of the torque & drag march, bit first (contiguous)."""

    ds: _F  # [m] element length
    dz: _F  # [m] its TVD increment
    k_hi: _F  # [1/rad·m] θ'
    k_lat: _F  # [1/m] sin θ φ'
    w_sin: _F  # [N/m] w_b sin θ
    w: _F  # [N/m] buoyed weight per length w_b
    hyd: _F  # [N/m] hydraulic load per length
    radius: _F  # [m] contact radius


class MarchWork(NamedTuple):
    """What :func:`_march` writes: node tensions and torques (length n + 1) and element-mean normal forces (n)."""

    tension: _F
    torque: _F
    normal: _F


@njit(cache=True)
def _normal_force(f: float, k_lat: float, k_hi: float, w_sin: float) -> float:
    """n = √[(F sin θ φ')² + (F θ' − w_b sin θ)²] per unit length (eq. 2). # [N/m]"""
    a = f * k_lat
    b = f * k_hi - w_sin
    return math.sqrt(a * a + b * b)


@njit(cache=True)
def _march(el, f_bit: float, m_bit: float, mu_axial: float, mu_torque: float, work) -> tuple[float, float]:
    """Integrate tension and torque from the bit (index 0) up over the :class:`KernelArrays` ``el``; writes the
    :class:`MarchWork` ``work`` and returns the top values."""
    ds, dz, k_hi, k_lat, w_sin, w, hyd, radius = el
    tension, torque, normal = work
    f = f_bit
    m = m_bit
    tension[0] = f
    torque[0] = m
    for j in range(ds.size):
        base = w[j] * dz[j] + hyd[j] * ds[j]
        n0 = _normal_force(f, k_lat[j], k_hi[j], w_sin[j])
        f_pred = f + base + mu_axial * n0 * ds[j]
        n1 = _normal_force(f_pred, k_lat[j], k_hi[j], w_sin[j])
        n_avg = 0.5 * (n0 + n1)
        f = f + base + mu_axial * n_avg * ds[j]
        m = m + mu_torque * radius[j] * n_avg * ds[j]
        tension[j + 1] = f
        torque[j + 1] = m
        normal[j] = n_avg
    return f, m


def check_mud_density(owner: str, name: str, value: float) -> None:
    """Mud density in [500, 3000] kg/m³."""
    check_range(owner, name, value, *MUD_DENSITY_RANGE_KG_PER_M3, unit="kg/m³")


def check_friction_factor(owner: str, value: float) -> None:
    """Friction factor μ in [0, 1]."""
    check_range(owner, "friction_factor", value, *FRICTION_FACTOR_RANGE)


def axial_friction_sign(owner: str, operation: str, sliding: bool) -> tuple[float, bool]:
    """(f, rotating) for an operation: f = +1 POOH, −1 RIH/sliding, 0 rotating."""
    if operation not in OPERATIONS:
        raise ValueError(f"{owner}.operation must be one of {OPERATIONS}, got {operation!r}")
    if sliding and operation != "drilling":
        raise ValueError(f"{owner}.sliding=True is only valid with operation='drilling', got {operation!r}")
    if operation == "trip_out":
        return 1.0, False
    if operation == "trip_in":
        return -1.0, False
    if operation == "drilling" and sliding:
        return -1.0, False
    return 0.0, True


@dataclass(frozen=True, eq=False)
class TorqueDragResult:
    """Torque and drag along the string, top down (MD increasing); node arrays have one more entry than elements.

    Attributes:
        md_m: node MDs from the top of the string to the bit. # [m]
        tension_n: effective tension at the nodes (negative = compression). # [N]
        torque_nm: torque at the nodes. # [N·m]
        md_mid_m: element midpoints. # [m]
        normal_force_n_per_m: contact force per length n of each element (the paper's F_c). # [N/m]
        hookload_n: tension at the top plus ``block_weight_n``. # [N]
        surface_torque_nm: torque at the top. # [N·m]
        operation: the operation.
        sliding: slide drilling (drilling without rotation).
        wob_n: weight on bit. # [N]
        tob_nm: torque on bit. # [N·m]
        friction_factor: μ. # [-]
        block_weight_n: travelling-equipment weight added to the hook load. # [N]
        f_weight_n: frictionless weight term F_r = ∫ w_b cos θ ds (eq. 5). # [N]
        f_hydraulic_n: ∫ (A_o p_q − π d_o τ_0) ds (eq. 7). # [N]
    """

    md_m: NDArray[np.float64]  # [m]
    tension_n: NDArray[np.float64]  # [N]
    torque_nm: NDArray[np.float64]  # [N·m]
    md_mid_m: NDArray[np.float64]  # [m]
    normal_force_n_per_m: NDArray[np.float64]  # [N/m]
    hookload_n: float  # [N]
    surface_torque_nm: float  # [N·m]
    operation: str
    sliding: bool
    wob_n: float  # [N]
    tob_nm: float  # [N·m]
    friction_factor: float  # [-]
    block_weight_n: float  # [N]
    f_weight_n: float  # [N]
    f_hydraulic_n: float  # [N]

    @property
    def f_friction_n(self) -> float:
        """Axial friction contribution to the top tension, F_friction of eq. 4. # [N]"""
        return float(self.tension_n[0] + self.wob_n - self.f_weight_n - self.f_hydraulic_n)

    @property
    def neutral_point_md_m(self) -> float:
        """MD where the effective tension first changes sign going up from the bit (NaN if it never does).

        A string with zero force at the bit has its neutral point at the bit.
        """
        f = self.tension_n[::-1]
        md = self.md_m[::-1]
        if f[0] == 0.0:
            return float(md[0])
        cross = np.nonzero(np.sign(f[1:]) != np.sign(f[0]))[0]
        if cross.size == 0:
            return math.nan
        j = int(cross[0])
        fa, fb = f[j], f[j + 1]
        return float(md[j] + (md[j + 1] - md[j]) * fa / (fa - fb))


@dataclass(frozen=True, eq=False)
class TorqueDragModel:
    """A string placed in a trajectory and gridded into elements, ready to run any operation quickly.

    Attributes:
        trajectory: the well path.
        string: the drill string, sections bit-first.
        mud_density_kg_per_m3: annulus mud density ρ_o in [500, 3000]. # [kg/m³]
        inner_mud_density_kg_per_m3: bore mud density ρ_i (default: same as the annulus). # [kg/m³]
        bit_md_m: MD of the bit (default: the string length). # [m]
        max_element_length_m: element length limit. # [m]
        pressure_gradient_pa_per_m: p_q of eq. 7. # [Pa/m]
        shear_stress_pa: τ_0 of eq. 7. # [Pa]

    Derived: ``elements`` (top down) and per-element section properties (top down): ``w_b_n_per_m``,
    ``steel_area_m2``, ``inner_area_m2``, ``outer_area_m2``, ``youngs_modulus_pa``, ``poisson_ratio``,
    ``thermal_expansion_per_k``, ``radius_m``, ``hydraulic_n_per_m``.
    """

    trajectory: Trajectory
    string: DrillString
    mud_density_kg_per_m3: float = 1200.0  # [kg/m³]
    inner_mud_density_kg_per_m3: float | None = None  # [kg/m³]
    bit_md_m: float | None = None  # [m]
    max_element_length_m: float = 5.0  # [m]
    pressure_gradient_pa_per_m: float = 0.0  # [Pa/m]
    shear_stress_pa: float = 0.0  # [Pa]
    elements: TrajectoryElements = field(init=False, repr=False)
    w_b_n_per_m: NDArray[np.float64] = field(init=False, repr=False)  # [N/m]
    steel_area_m2: NDArray[np.float64] = field(init=False, repr=False)  # [m²]
    inner_area_m2: NDArray[np.float64] = field(init=False, repr=False)  # [m²]
    outer_area_m2: NDArray[np.float64] = field(init=False, repr=False)  # [m²]
    youngs_modulus_pa: NDArray[np.float64] = field(init=False, repr=False)  # [Pa]
    poisson_ratio: NDArray[np.float64] = field(init=False, repr=False)  # [-]
    thermal_expansion_per_k: NDArray[np.float64] = field(init=False, repr=False)  # [1/K]
    radius_m: NDArray[np.float64] = field(init=False, repr=False)  # [m]
    hydraulic_n_per_m: NDArray[np.float64] = field(init=False, repr=False)  # [N/m]
    _kernel: KernelArrays = field(init=False, repr=False)

    def __post_init__(self) -> None:
        o = type(self).__name__
        if not isinstance(self.trajectory, Trajectory):
            raise ValueError(f"{o}.trajectory must be a Trajectory, got {type(self.trajectory).__name__}")
        if not isinstance(self.string, DrillString):
            raise ValueError(f"{o}.string must be a DrillString, got {type(self.string).__name__}")
        check_mud_density(o, "mud_density_kg_per_m3", self.mud_density_kg_per_m3)
        rho_o = float(self.mud_density_kg_per_m3)
        rho_i = rho_o if self.inner_mud_density_kg_per_m3 is None else self.inner_mud_density_kg_per_m3
        check_mud_density(o, "inner_mud_density_kg_per_m3", rho_i)
        length = self.string.length_m
        td = self.trajectory.td_m
        if length > td + 1e-6:
            raise ValueError(
                f"{o}.trajectory is shorter than the string: TD {td:g} m < string length {length:g} m"
            )
        bit = length if self.bit_md_m is None else self.bit_md_m
        check_range(o, "bit_md_m", bit, length - 1e-6, td + 1e-6, unit="m (string length to trajectory TD)")
        bit = min(max(float(bit), length), td)
        positive(o, "max_element_length_m", self.max_element_length_m, "m")
        check_range(o, "pressure_gradient_pa_per_m", self.pressure_gradient_pa_per_m, -1e6, 1e6, unit="Pa/m")
        check_range(o, "shear_stress_pa", self.shear_stress_pa, -1e5, 1e5, unit="Pa")
        object.__setattr__(self, "bit_md_m", bit)
        object.__setattr__(self, "inner_mud_density_kg_per_m3", float(rho_i))

        secs = self.string.sections
        joints_from_bit = np.cumsum([s.length_m for s in secs])
        top = max(bit - length, 0.0)
        el = self.trajectory.elements(
            top, bit, self.max_element_length_m, breakpoints_m=bit - joints_from_bit[:-1]
        )
        idx = np.searchsorted(joints_from_bit, bit - el.md_mid_m, side="left")
        idx = np.clip(idx, 0, len(secs) - 1)

        def prop(fn: Callable[[PipeSection], float]) -> NDArray[np.float64]:
            a = np.array([fn(s) for s in secs], dtype=float)[idx]
            a.setflags(write=False)
            return a

        a_s = prop(lambda s: s.steel_area_m2)
        a_i = prop(lambda s: s.inner_area_m2)
        a_o = prop(lambda s: s.outer_area_m2)
        rho_s = prop(lambda s: s.density_kg_per_m3)
        od = prop(lambda s: s.od_m)
        w_b = GRAVITY_M_PER_S2 * (rho_s * a_s + rho_i * a_i - rho_o * a_o)
        hyd = a_o * self.pressure_gradient_pa_per_m - math.pi * od * self.shear_stress_pa
        for name, val in (
            ("elements", el),
            ("w_b_n_per_m", w_b),
            ("steel_area_m2", a_s),
            ("inner_area_m2", a_i),
            ("outer_area_m2", a_o),
            ("youngs_modulus_pa", prop(lambda s: s.youngs_modulus_pa)),
            ("poisson_ratio", prop(lambda s: s.poisson_ratio)),
            ("thermal_expansion_per_k", prop(lambda s: s.thermal_expansion_per_k)),
            ("radius_m", 0.5 * od),
            ("hydraulic_n_per_m", hyd),
        ):
            if isinstance(val, np.ndarray):
                val.setflags(write=False)
            object.__setattr__(self, name, val)

        def bit_first(a: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.ascontiguousarray(a[::-1], dtype=np.float64)

        kernel = KernelArrays(
            bit_first(el.ds_m),
            bit_first(el.dtvd_m),
            bit_first(el.k_high_side_per_m),
            bit_first(el.k_lateral_per_m),
            bit_first(w_b * np.sin(el.inclination_mid_rad)),
            bit_first(w_b),
            bit_first(hyd),
            bit_first(0.5 * od),
        )
        object.__setattr__(self, "_kernel", kernel)

    @property
    def f_weight_n(self) -> float:
        """F_r = ∫ w_b cos θ ds over the string (eq. 5), the frictionless weight at the top. # [N]"""
        return float(np.sum(self.w_b_n_per_m * self.elements.dtvd_m))

    @property
    def f_hydraulic_n(self) -> float:
        """F_hydraulic = ∫ (A_o p_q − π d_o τ_0) ds (eq. 7). # [N]"""
        return float(np.sum(self.hydraulic_n_per_m * self.elements.ds_m))

    @property
    def kernel_arrays(self) -> KernelArrays:
        """Bit-first contiguous arrays (ds, dtvd, θ', sin θ φ', w_b sin θ, w_b, hydraulic, r) for the kernel."""
        return self._kernel

    def run(
        self,
        operation: str = "rotating_off_bottom",
        *,
        wob_n: float = 0.0,
        tob_nm: float = 0.0,
        friction_factor: float = 0.25,
        sliding: bool = False,
        block_weight_n: float = 0.0,
    ) -> TorqueDragResult:
        """Run one operation; see the module docstring for the equations.

        Args:
            operation: ``"trip_out"``, ``"trip_in"``, ``"rotating_off_bottom"`` or ``"drilling"``.
            wob_n: weight on bit, the bit boundary force F = −WOB (normally 0 off bottom; negative = pull). # [N]
            tob_nm: torque on bit, ≥ 0. # [N·m]
            friction_factor: μ in [0, 1]. # [-]
            sliding: slide drilling (``operation="drilling"`` only): RIH-like axial drag, no friction torque.
            block_weight_n: travelling-equipment weight added to the hook load, ≥ 0. # [N]
        """
        o = "TorqueDragModel.run"
        f_sign, rotating = axial_friction_sign(o, operation, sliding)
        check_range(o, "wob_n", wob_n, -1e8, 1e8, unit="N")
        check_range(o, "tob_nm", tob_nm, 0.0, 1e6, unit="N·m")
        check_friction_factor(o, friction_factor)
        non_negative(o, "block_weight_n", block_weight_n, "N")
        mu = float(friction_factor)
        n = self.elements.n_elements
        tension = np.empty(n + 1)
        torque = np.empty(n + 1)
        normal = np.empty(n)
        f_top, m_top = _march(
            self._kernel, -float(wob_n), float(tob_nm), f_sign * mu, mu if rotating else 0.0,
            MarchWork(tension, torque, normal),
        )  # fmt: skip
        ro = (tension[::-1].copy(), torque[::-1].copy(), normal[::-1].copy())
        for a in ro:
            a.setflags(write=False)
        return TorqueDragResult(
            md_m=self.elements.md_edges_m,
            tension_n=ro[0],
            torque_nm=ro[1],
            md_mid_m=self.elements.md_mid_m,
            normal_force_n_per_m=ro[2],
            hookload_n=float(f_top) + float(block_weight_n),
            surface_torque_nm=float(m_top),
            operation=operation,
            sliding=bool(sliding),
            wob_n=float(wob_n),
            tob_nm=float(tob_nm),
            friction_factor=mu,
            block_weight_n=float(block_weight_n),
            f_weight_n=self.f_weight_n,
            f_hydraulic_n=self.f_hydraulic_n,
        )


def torque_drag(
    trajectory: Trajectory,
    string: DrillString,
    *,
    operation: str = "rotating_off_bottom",
    wob_n: float = 0.0,
    tob_nm: float = 0.0,
    friction_factor: float = 0.25,
    mud_density_kg_per_m3: float = 1200.0,
    inner_mud_density_kg_per_m3: float | None = None,
    sliding: bool = False,
    bit_md_m: float | None = None,
    pressure_gradient_pa_per_m: float = 0.0,
    shear_stress_pa: float = 0.0,
    block_weight_n: float = 0.0,
    max_element_length_m: float = 5.0,
) -> TorqueDragResult:
    """Soft-string torque and drag for one operation (Johancsik et al. 1984; paper eqs. 1–7; docs/physics.md §B.1).

    Builds a :class:`TorqueDragModel` and runs it; build the model once when running many cases.

    Returns:
        :class:`TorqueDragResult` with tension, torque and normal force along the string, the hook load and the
        surface torque.

    Raises:
        ValueError: naming the parameter, for out-of-range inputs or a trajectory shorter than the string.
    """
    model = TorqueDragModel(
        trajectory,
        string,
        mud_density_kg_per_m3=mud_density_kg_per_m3,
        inner_mud_density_kg_per_m3=inner_mud_density_kg_per_m3,
        bit_md_m=bit_md_m,
        max_element_length_m=max_element_length_m,
        pressure_gradient_pa_per_m=pressure_gradient_pa_per_m,
        shear_stress_pa=shear_stress_pa,
    )
    return model.run(
        operation,
        wob_n=wob_n,
        tob_nm=tob_nm,
        friction_factor=friction_factor,
        sliding=sliding,
        block_weight_n=block_weight_n,
    )
