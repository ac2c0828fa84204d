"""Wellbore contact along the string: hole sections, friction factors and the combined Coulomb law with stick.

Soft-string contact (Johancsik, Friesen & Dawson 1984; docs/physics.md §D.2): the normal force per length is

    n = √[(F sin θ φ')² + (F θ' − w_b sin θ)²]

(the one implementation is :func:`drill_env.physics.torque_drag._normal_force`, imported here), and the friction
force on a contact point opposes its velocity, whose axial part is v = ∂u/∂t and tangential part r_o ω:

    f_a = −μ N v / |V|,   τ_f = −μ N r_o · r_o ω / |V|,   |V| = √(v² + r_o² ω²)

so rotation takes friction out of the axial direction (rotating the string reduces axial drag).

Stick, without chatter (a velocity-level Karnopp treatment, the same pattern as the bit in
:mod:`drill_env.physics.lumped`): at each substep the node's trial velocities (v*, ω*) from all other forces are
computed first. If the contact force needed to stop the node within the step, |(m v*/dt, J ω*/(r dt))|, is at most
μ_s N (μ_s = static ratio × μ when the node was at rest, μ otherwise), the node sticks (v = ω = 0 exactly).
Otherwise it slides with kinetic friction μ N along the slip direction of its current velocity (v, r ω) (of the
trial velocity when it breaks away from rest), so a steady sliding state is an exact equilibrium of the scheme, and a
velocity component that the friction impulse would reverse is set to zero instead. A node at rest therefore stays at rest under a sub-threshold
load and never oscillates around zero velocity.

Optional Stribeck decay (velocity weakening, as drillsim's friction model): while sliding,
μ(V) = μ + (μ_s − μ) exp(−|V|/v_S), continuous with the break-away value μ_s at V = 0.

Friction factors per hole section: μ_cased above the casing shoe, μ_open below it (one factor for the axial and the
torsional direction, as the combined law requires).

Public names: :class:`Wellbore`, :func:`contact_friction_c` (compiled), :func:`node_friction`, :func:`normal_force_c`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numba as nb
import numpy as np
from numpy.typing import NDArray

from drill_env.params._validate import check_range, non_negative
from drill_env.physics.torque_drag import _normal_force

FRICTION_RANGE = (0.0, 1.0)  # [-] accepted friction factors (as torque_drag)


@dataclass(frozen=True)
class Wellbore:
    """Hole sections and their friction: casing down to the shoe, open hole below.

    Attributes:
        casing_shoe_md_m: MD of the casing shoe, ≥ 0 (0: open hole everywhere). # [m]
        casing_id_m: casing inner diameter (the hole diameter above the shoe). # [m]
        open_hole_diameter_m: open-hole diameter below the shoe (≈ bit diameter). # [m]
        friction_cased: μ in casing, in [0, 1]. # [-]
        friction_open: μ in open hole, in [0, 1]. # [-]
        static_friction_ratio: μ_s / μ, in [1, 3]: the break-away factor of a node at rest. # [-]
        stribeck_velocity_m_per_s: v_S ≥ 0 of the Stribeck decay μ(V) = μ + (μ_s − μ) exp(−|V|/v_S) while
            sliding (0: plain Coulomb, μ_s only at break-away; drillsim uses 0.03 m/s). # [m/s]
    """

    casing_shoe_md_m: float = 0.0  # [m]
    casing_id_m: float = 0.2245  # [m] 9 5/8" 47 lb/ft casing
    open_hole_diameter_m: float = 0.2159  # [m] 8.5" hole (the paper's a = 108 mm bit)
    friction_cased: float = 0.2  # [-]
    friction_open: float = 0.25  # [-]
    static_friction_ratio: float = 1.0  # [-]
    stribeck_velocity_m_per_s: float = 0.0  # [m/s]

    def __post_init__(self) -> None:
        o = type(self).__name__
        non_negative(o, "casing_shoe_md_m", self.casing_shoe_md_m, "m")
        check_range(o, "casing_id_m", self.casing_id_m, 0.0, 3.0, lo_open=True, unit="m")
        check_range(o, "open_hole_diameter_m", self.open_hole_diameter_m, 0.0, 3.0, lo_open=True, unit="m")
        check_range(o, "friction_cased", self.friction_cased, *FRICTION_RANGE)
        check_range(o, "friction_open", self.friction_open, *FRICTION_RANGE)
        check_range(o, "static_friction_ratio", self.static_friction_ratio, 1.0, 3.0)
        check_range(o, "stribeck_velocity_m_per_s", self.stribeck_velocity_m_per_s, 0.0, 10.0, unit="m/s")

    @classmethod
    def frictionless(cls) -> Wellbore:
        """μ = 0 everywhere (the drag-free reference)."""
        return cls(friction_cased=0.0, friction_open=0.0)

    def friction_at(self, md_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """μ at the given MDs (cased above the shoe, open below). # [-]"""
        md = np.asarray(md_m, dtype=float)
        return np.where(md < self.casing_shoe_md_m, self.friction_cased, self.friction_open)

    def hole_diameter_at(self, md_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """Hole diameter at the given MDs (casing ID above the shoe, open hole below). # [m]"""
        md = np.asarray(md_m, dtype=float)
        return np.where(md < self.casing_shoe_md_m, self.casing_id_m, self.open_hole_diameter_m)


@nb.njit(cache=True, inline="always")
def normal_force_c(tension: float, k_lat: float, k_hi: float, w_sin: float) -> float:
    """Soft-string contact force per length n (docs/physics.md §D.2; torque_drag's eq. 2). # [N/m]"""
    return _normal_force(tension, k_lat, k_hi, w_sin)


class NodeMotion(NamedTuple):
    """A node's axial and angular velocity. # [m/s], [rad/s]"""

    v: float
    om: float


class NodeInertia(NamedTuple):
    """dt/m and dt/J of a node and their inverses m/dt and J/(dt r_o) (precomputed, so the hot loop has no division
    but one). # [s/kg], [s/(kg·m²)], [kg/s], [kg·m/s]"""

    dt_m: float
    dt_i: float
    m_dt: float
    j_dtr: float


class WallContact(NamedTuple):
    """The contact's friction law: μ_s/μ, the Stribeck velocity v_S (0: none) and the contact radius r_o."""

    static_ratio: float  # [-]
    v_stribeck: float  # [m/s]
    radius: float  # [m]


@nb.njit(cache=True, inline="always")
def contact_friction_c(now, trial, cap, wall, node):
    """Apply combined axial–torsional Coulomb friction with stick to one node (module docstring).

    Args:
        now: :class:`NodeMotion` at the start of the step (to tell a node at rest).
        trial: :class:`NodeMotion` of the trial velocities from all other forces.
        cap: kinetic friction capacity μ N of the node (N = ∫ n ds over its share of the string). # [N]
        wall: :class:`WallContact` (sliding friction μ + (μ_s − μ) exp(−|V|/v_S) with a Stribeck velocity).
        node: :class:`NodeInertia`.

    Returns:
        (v_new, om_new, f_axial, torque): new velocities and the friction force and torque applied (both as
        loads on the node, f_axial positive downward, torque positive in the drilling direction).
    """
    v, om, v_try, om_try = now.v, now.om, trial.v, trial.om
    static_ratio, v_stribeck, radius = wall.static_ratio, wall.v_stribeck, wall.radius
    dt_m, dt_i, m_dt, j_dtr = node.dt_m, node.dt_i, node.m_dt, node.j_dtr
    if cap <= 0.0:
        return v_try, om_try, 0.0, 0.0
    at_rest = v == 0.0 and om == 0.0
    cap_s = cap * static_ratio if at_rest else cap
    fa_req = m_dt * v_try  # force that stops the node this step
    ft_req = j_dtr * om_try  # tangential contact force that stops its rotation
    if fa_req * fa_req + ft_req * ft_req <= cap_s * cap_s:
        return 0.0, 0.0, -fa_req, -ft_req * radius
    # slip direction: the current contact-point velocity (explicit, exact in steady sliding), or the trial one
    # for a node breaking away from rest
    da, dtg = (v_try, radius * om_try) if at_rest else (v, radius * om)
    speed2 = da * da + dtg * dtg
    if speed2 <= 0.0:
        return 0.0, 0.0, -fa_req, -ft_req * radius
    speed = math.sqrt(speed2)
    if v_stribeck > 0.0:
        cap = cap * (1.0 + (static_ratio - 1.0) * math.exp(-speed / v_stribeck))
    c = cap / speed
    fa = -c * da
    tq = -c * radius * dtg
    v_new = v_try + dt_m * fa
    om_new = om_try + dt_i * tq
    if v_new * v_try < 0.0:  # the impulse would reverse the axial motion: it stops instead
        v_new = 0.0
        fa = -fa_req
    if om_new * om_try < 0.0:
        om_new = 0.0
        tq = -ft_req * radius
    return v_new, om_new, fa, tq


def node_friction(
    v: float,
    om: float,
    v_try: float,
    om_try: float,
    contact_n: float,
    mu: float,
    static_ratio: float,
    radius: float,
    mass: float,
    inertia: float,
    dt: float,
    v_stribeck: float = 0.0,
) -> tuple[float, float, float, float]:
    """:func:`contact_friction_c` from plain node properties (mass, inertia, dt) — for tests and Python callers."""
    node = NodeInertia(dt / mass, dt / inertia, mass / dt, inertia / (dt * radius))
    return _contact_friction_py(NodeMotion(v, om), NodeMotion(v_try, om_try), mu * contact_n,
                                WallContact(static_ratio, v_stribeck, radius), node)  # fmt: skip


@nb.njit(cache=True)
def _contact_friction_py(now, trial, cap, wall, node):
    return contact_friction_c(now, trial, cap, wall, node)
