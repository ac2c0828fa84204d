"""Discretisation of a :class:`~drill_env.params.DrillString` into the distributed axial–torsional chain (docs/physics.md §D).

The string (pipe and, by default, the BHA collars) is cut into N elements, at most ``element_length_m`` long and
never straddling a section joint; node 0 is the top (moved by the rig), node N the bit. Per element e (nodes e,
e + 1): axial stiffness k_a = E A / Δs, torsional k_t = G J / Δs, its buoyed weight w_b ΔTVD, its curvature on the
minimum-curvature well path (θ', sin θ φ' at the element's ends by finite difference of the unit tangents) and its
annulus. Lumped masses (second-order lumped-mass finite differences of docs/physics.md §D.1):

* element mass ρ A Δs and inertia ρ J Δs split half/half between its nodes, except the top element, whose upper
  node is held by the rig: it gives its lower node one third (Rayleigh's static-shape lumping, docs/physics.md §A.7), so
  a single element with a rigid BHA is exactly the lumped model, M = M_b + m/3, I = I_b + i/3;
* weight and hydraulic loads split half/half (the consistent load of a linear element: the element tension is
  then the exact tension at the element's midpoint, and the top node's half goes straight into the hook load);
* ``bha="rigid"`` lumps the collars into the bit node (mass, inertia, weight, contact, hydraulics), as
  :func:`~drill_env.params.lumped_from_geometry` does; ``bha="elements"`` (default) discretises them like pipe.

Damping: ``damping="mud"`` is mass-proportional damping c = 2 ζ ω₁ × (mass or inertia of the node) with ζ the ratio
wanted at the first (discrete) natural frequency ω₁, acting on each node's velocity **relative to the rig's rigid-body
motion** (v − V_top, ω − Ω_top): it damps the string's vibrations and does no work in a steady state, so the steady
hook load and surface torque are torque & drag's (an earlier release applied it to the absolute velocities, which
put Σ c V on the hook and Σ c Ω on the torque, docs/physics.md §D gives the figures). The annular fluid's own
viscous drag on the moving pipe is not modelled. ``damping="internal"`` is stiffness-proportional element damping
c_e = 2 ζ k_e / ω₁ (the lumped model's relative damping when N = 1).

Contact: the normal force of each element follows the element tension of the current substep
(``normal_force="dynamic"``, default) or is fixed from the quasi-static tension profile of the reference operating
point, rotating with ``reference_wob_n`` on the bit (``"static"``; the rigid BHA's contact always is).

Public names: :class:`DistributedConfig`, :class:`DistributedModel`, :func:`build_distributed`,
:func:`j_well_trajectory`, :data:`DIST_PARAM_DTYPE`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from drill_env.params import BitParams, DrillString
from drill_env.params._validate import check_range, positive
from drill_env.params.trajectory import Trajectory, curvature_components
from drill_env.physics.bitrock import BIT_DTYPE, pack_bit
from drill_env.physics.hydraulics import MudRheology
from drill_env.physics.wellbore_friction import Wellbore

N_CELLS_DEFAULT = 256  # nodes of the rock-surface memory per blade sector (as the lumped model)
BHA_MODES = ("elements", "rigid")
DAMPING_MODES = ("mud", "internal")
NORMAL_FORCE_MODES = ("dynamic", "static")
NF_DYNAMIC, NF_STATIC = 0, 1

_F = NDArray[np.float64]

DIST_PARAM_DTYPE = np.dtype(
    [
        ("n_el", "i8"),  # [-] elements N (nodes 0..N, node 0 at the top)
        ("n_hyd", "i8"),  # [-] hydraulic segments
        ("normal_mode", "i8"),  # NF_DYNAMIC or NF_STATIC
        ("bit", BIT_DTYPE),  # the bit: the lumped string's record (drill_env.physics.bitrock)
        ("static_ratio", "f8"),  # [-] μ_s/μ along the string
        ("v_stribeck", "f8"),  # [m/s] Stribeck velocity (0: plain Coulomb)
        ("rho_mud", "f8"),  # [kg/m³]
        ("rheo_model", "i8"),  # hydraulics.BINGHAM or POWER_LAW
        ("pv", "f8"),  # [Pa·s] μ_p
        ("yp", "f8"),  # [Pa] τ_y
        ("flow_index", "f8"),  # [-] n
        ("consistency", "f8"),  # [Pa·sⁿ] K
        ("block_weight", "f8"),  # [N] added to the hook load
    ],
    align=True,
)

ELEMENT_FIELDS = ("ka", "kt", "ca", "ct", "ds", "k_hi", "k_lat", "w_sin")
NODE_FIELDS = ("m", "j", "cam", "ctm", "grav", "r", "mu", "n_static")
HYD_FIELDS = ("h_len", "h_do", "h_dhole")


@dataclass(frozen=True)
class DistributedConfig:
    """How a string is discretised and damped (module docstring).

    Attributes:
        element_length_m: largest element length, in [1, 5000]; every section gets ⌈L_s/Δs⌉ equal elements. # [m]
        n_elements: total element count instead (spread over the sections by length, ≥ 1 each); ``None``: use
            ``element_length_m``.
        bha: ``"elements"`` or ``"rigid"``.
        damping: ``"mud"`` (mass-proportional, on the motion relative to the rig's) or ``"internal"``
            (stiffness-proportional, element-relative).
        axial_damping_ratio: ζ at the first axial frequency, in [0, 1]. # [-]
        torsional_damping_ratio: ζ at the first torsional frequency, in [0, 1]. # [-]
        normal_force: ``"dynamic"`` (from the current tension) or ``"static"`` (reference profile).
        reference_wob_n: WOB of the reference profile for static contact. # [N]
        n_cells: rock-surface memory nodes per blade sector, in [8, 65536].
        split_at_stations: put element edges at the survey stations inside each section (an element across a
            change of curvature, e.g. the end of a build, errs to first order in its length; the torque & drag
            model cuts there too); the section's elements are shared among the pieces by length.
    """

    element_length_m: float = 30.0  # [m] Simulator4nDOF's spacing
    n_elements: int | None = None
    bha: str = "elements"
    damping: str = "mud"
    axial_damping_ratio: float = 0.05  # [-]
    torsional_damping_ratio: float = 0.05  # [-]
    normal_force: str = "dynamic"
    reference_wob_n: float = 0.0  # [N]
    n_cells: int = N_CELLS_DEFAULT
    split_at_stations: bool = True

    def __post_init__(self) -> None:
        o = type(self).__name__
        check_range(o, "element_length_m", self.element_length_m, 1.0, 5000.0, unit="m")
        if self.n_elements is not None and (
            not isinstance(self.n_elements, int)
            or isinstance(self.n_elements, bool)
            or not 1 <= self.n_elements <= 20000
        ):
            raise ValueError(
                f"{o}.n_elements must be None or an integer in [1, 20000], got {self.n_elements!r}"
            )
        for name, val, allowed in (
            ("bha", self.bha, BHA_MODES),
            ("damping", self.damping, DAMPING_MODES),
            ("normal_force", self.normal_force, NORMAL_FORCE_MODES),
        ):
            if val not in allowed:
                raise ValueError(f"{o}.{name} must be one of {allowed}, got {val!r}")
        check_range(o, "axial_damping_ratio", self.axial_damping_ratio, 0.0, 1.0)
        check_range(o, "torsional_damping_ratio", self.torsional_damping_ratio, 0.0, 1.0)
        check_range(o, "reference_wob_n", self.reference_wob_n, -1e8, 1e8, unit="N")
        if not isinstance(self.split_at_stations, bool):
            raise ValueError(f"{o}.split_at_stations must be True or False, got {self.split_at_stations!r}")
        if not (isinstance(self.n_cells, int) and 8 <= self.n_cells <= 1 << 16):
            raise ValueError(f"{o}.n_cells must be an integer in [8, 65536], got {self.n_cells!r}")


@dataclass(frozen=True, eq=False)
class DistributedModel:
    """One string discretised for the compiled kernels (arrays top-down; see :func:`build_distributed`).

    Attributes:
        string, bit, wellbore, rheology, config: the inputs.
        params: the :data:`DIST_PARAM_DTYPE` record (0-d structured array).
        element: dict of element arrays (length N) named by :data:`ELEMENT_FIELDS`:
            ka [N/m], kt [N·m/rad], ca [N·s/m], ct [N·m·s/rad] (element damping), ds [m], k_hi = θ' [rad/m],
            k_lat = sin θ φ' [rad/m], w_sin = w_b sin θ [N/m].
        node: dict of node arrays (length N + 1) named by :data:`NODE_FIELDS`: m [kg], j [kg·m²], cam [N·s/m],
            ctm [N·m·s/rad] (mud damping), grav [N] (weight load), r [m] (contact radius), mu [-], n_static [N].
        hyd: dict of hydraulic segment arrays (``h_len`` [m], ``h_do`` [m], ``h_dhole`` [m]) and ``h_top``,
            ``h_bot`` (int node indices receiving half of each segment's load).
        md_nodes_m: node MDs. # [m]
        omega1_axial, omega1_torsional: first discrete natural frequencies with a free bit. # [rad/s]
    """

    string: DrillString
    bit: BitParams
    wellbore: Wellbore
    rheology: MudRheology
    config: DistributedConfig
    params: np.ndarray
    element: dict[str, _F]
    node: dict[str, _F]
    hyd: dict[str, NDArray]
    md_nodes_m: _F
    omega1_axial: float  # [rad/s]
    omega1_torsional: float  # [rad/s]
    wave_speed_axial: _F = field(repr=False)  # [m/s] per element
    wave_speed_torsional: _F = field(repr=False)  # [m/s] per element

    @property
    def n_elements(self) -> int:
        return int(self.element["ka"].size)

    @property
    def n_nodes(self) -> int:
        return self.n_elements + 1

    @property
    def length_m(self) -> float:
        return self.string.length_m


def j_well_trajectory(
    td_m: float = 4000.0, kop_m: float = 800.0, build_deg_per_30m: float = 3.0, hold_deg: float = 60.0
) -> Trajectory:
    """A J-well (build-and-hold) of a few thousand metres MD with a high-angle tangent (default 60° from 1,400 m)."""
    return Trajectory.build_and_hold(kop_m, build_deg_per_30m, hold_deg, td_m)


def _elements_per_section(lengths: list[float], cfg: DistributedConfig) -> list[int]:
    if cfg.n_elements is None:
        return [max(1, math.ceil(L / cfg.element_length_m - 1e-9)) for L in lengths]
    n = cfg.n_elements
    if n < len(lengths):
        raise ValueError(
            f"DistributedConfig.n_elements must be >= the number of discretised sections ({len(lengths)}), got {n}"
        )
    total = sum(lengths)
    counts = [max(1, round(n * L / total)) for L in lengths]
    while sum(counts) > n:
        counts[int(np.argmax(counts))] -= 1
    while sum(counts) < n:
        counts[int(np.argmax([L / c for L, c in zip(lengths, counts, strict=True)]))] += 1
    return counts


def _split_at_stations(md0: float, length: float, count: int, stations: _F) -> list[tuple[float, float, int]]:
    """The section [md0, md0 + length] cut at the survey stations inside it, ``count`` elements shared among the
    pieces by length (at least one each): ``(from, to, n_elements)``. A station closer than half an element to the
    section's ends or to a kept station is not cut at (a piece that short would lower the stable time step; the
    curvature change it carries is then misplaced by less than half an element)."""
    md1 = md0 + length
    tol = 0.5 * length / count
    cuts = [md0]
    for st in np.sort(np.asarray(stations, dtype=float)):
        if st > cuts[-1] + tol and st < md1 - tol:
            cuts.append(float(st))
    cuts.append(md1)
    lens = np.diff(cuts)
    if lens.size == 1:
        return [(md0, md1, count)]
    n = max(count, lens.size)
    cnt = np.maximum(1, np.floor(n * lens / length + 1e-9).astype(int))
    while cnt.sum() < n:
        cnt[int(np.argmax(lens / cnt))] += 1
    while cnt.sum() > n:  # take one from the piece with the shortest elements (that has more than one)
        cnt[int(np.argmin(np.where(cnt > 1, lens / cnt, np.inf)))] -= 1
    return [(cuts[k], cuts[k + 1], int(cnt[k])) for k in range(lens.size)]


def _curvature(traj: Trajectory, md_a: _F, md_b: _F) -> tuple[_F, _F, _F, _F]:
    """(ΔTVD, θ at the midpoint, θ', sin θ φ') of elements [md_a, md_b] on the minimum-curvature path."""
    ta, tb = traj.tangent_at(md_a), traj.tangent_at(md_b)
    mid = 0.5 * (md_a + md_b)
    tm = traj.tangent_at(mid)
    ds = md_b - md_a
    dtvd = np.asarray(traj.tvd_at(md_b)) - np.asarray(traj.tvd_at(md_a))
    inc, _, k_hi, k_lat = curvature_components(tm, (tb - ta) / ds[:, None])
    return dtvd, inc, k_hi, k_lat


def _first_frequency(k: _F, m: _F) -> float:
    """Lowest natural frequency of the chain (top node fixed) with stiffnesses k (N) and node masses m (N + 1)."""
    from scipy.linalg import eigvalsh_tridiagonal

    n = k.size
    diag = (k + np.append(k[1:], 0.0)) / m[1:]
    off = -k[1:] / np.sqrt(m[1:-1] * m[2:])
    if n == 1:
        return float(math.sqrt(diag[0]))
    w2 = eigvalsh_tridiagonal(diag, off, select="i", select_range=(0, 0))
    return float(math.sqrt(max(float(w2[0]), 0.0)))


def _check_inputs(
    o: str, string: DrillString, bit: BitParams | None, wellbore: Wellbore | None, rheology: MudRheology | None,
    config: DistributedConfig | None,
) -> tuple[BitParams, Wellbore, MudRheology, DistributedConfig]:  # fmt: skip
    """The inputs with their defaults, checked by type."""
    if not isinstance(string, DrillString):
        raise ValueError(f"{o}.string must be a DrillString, got {type(string).__name__}")
    bit = BitParams() if bit is None else bit
    wb = Wellbore() if wellbore is None else wellbore
    rh = MudRheology() if rheology is None else rheology
    cfg = DistributedConfig() if config is None else config
    for name, val, cls in (("bit", bit, BitParams), ("wellbore", wb, Wellbore), ("rheology", rh, MudRheology),
                           ("config", cfg, DistributedConfig)):  # fmt: skip
        if not isinstance(val, cls):
            raise ValueError(f"{o}.{name} must be a {cls.__name__}, got {type(val).__name__}")
    return bit, wb, rh, cfg


def _chain(o: str, string: DrillString, cfg: DistributedConfig, stations: _F) -> tuple[list, list, _F]:
    """(sections of the element chain top first, the rigid BHA's sections, element edge MDs)."""
    top_md = string.bit_depth_md_m - string.length_m
    rigid = cfg.bha == "rigid"
    secs_top = list(reversed(string.sections))  # top first
    chain = [s for s in secs_top if not (rigid and s.kind == "collar")]
    bha = [s for s in secs_top if rigid and s.kind == "collar"]
    if rigid and (not bha or secs_top[-len(bha) :] != bha):
        raise ValueError(f"{o}: config.bha='rigid' needs the collar sections at the bit end of the string")
    if not chain:
        raise ValueError(f"{o}: the string needs at least one compliant (pipe or hwdp) section")
    counts = _elements_per_section([s.length_m for s in chain], cfg)
    sec_of_el, edges = [], [top_md]
    for s, c in zip(chain, counts, strict=True):
        for lo, hi, cc in _split_at_stations(
            edges[-1], s.length_m, c, stations if cfg.split_at_stations else np.zeros(0)
        ):
            sec_of_el += [s] * cc
            edges += list(lo + (hi - lo) * np.arange(1, cc + 1) / cc)
    md_e = np.array(edges)
    md_e[-1] = top_md + sum(s.length_m for s in chain)
    return sec_of_el, bha, md_e


def _prop(sections: list, fn: Any) -> _F:
    return np.array([fn(s) for s in sections], dtype=float)


def _lump(me: _F, je: _F, we: _F, od: _F, ds: _F) -> dict[str, _F]:
    """Node mass, inertia, weight (Rayleigh lumping of the top element, halves elsewhere) and the length-weighted
    contact radius (OD/2) of each node's share of the string."""
    n_el = ds.size
    m, jn, grav = np.zeros(n_el + 1), np.zeros(n_el + 1), np.zeros(n_el + 1)
    frac_lo = np.full(n_el, 0.5)
    frac_lo[0] = 1.0 / 3.0  # Rayleigh lumping of the element below the rig
    m[:-1] += (1.0 - frac_lo) * me
    m[1:] += frac_lo * me
    jn[:-1] += (1.0 - frac_lo) * je
    jn[1:] += frac_lo * je
    grav[:-1] += 0.5 * we
    grav[1:] += 0.5 * we
    r = np.zeros(n_el + 1)
    r[:-1] += 0.5 * od * ds
    r[1:] += 0.5 * od * ds
    lw = np.zeros(n_el + 1)
    lw[:-1] += ds
    lw[1:] += ds
    return {"m": m, "j": jn, "grav": grav, "r": r / lw, "n_static": np.zeros(n_el + 1)}


def _rigid_bha(bha: list, node: dict[str, _F], hyd: dict[str, list], traj: Trajectory, md0: float,
               bit_md: float, rho_m: float, reference_wob_n: float) -> None:  # fmt: skip
    """Lump the rigid collars into the bit node (mass, inertia, radius, hydraulic segments) with their weight and
    quasi-static contact on a fine grid at the reference WOB."""
    n_el = node["m"].size - 1
    md_top = md0
    for s in bha:
        hyd["h_len"].append(s.length_m)
        hyd["h_do"].append(s.od_m)
        hyd["h_top"].append(n_el)
        hyd["h_bot"].append(n_el)
        hyd["h_mid"].append(md0 + 0.5 * s.length_m)
        md0 += s.length_m
        node["m"][-1] += s.mass_kg
        node["j"][-1] += s.density_kg_per_m3 * s.polar_moment_m4 * s.length_m
    node["r"][-1] = 0.5 * max(s.od_m for s in bha)
    el = traj.elements(md_top, bit_md, 5.0)
    sec_idx = np.searchsorted(np.cumsum([s.length_m for s in bha]), el.md_mid_m - md_top, side="left")
    sec_idx = np.clip(sec_idx, 0, len(bha) - 1)
    wbh = np.array([bha[k].buoyed_weight_per_m(rho_m) for k in sec_idx])
    node["grav"][-1] += float(np.sum(wbh * el.dtvd_m))
    f = -reference_wob_n
    contact = 0.0
    for jj in range(el.n_elements - 1, -1, -1):  # from the bit up
        n_el_f = math.hypot(f * el.k_lateral_per_m[jj], f * el.k_high_side_per_m[jj]
                            - wbh[jj] * math.sin(el.inclination_mid_rad[jj]))  # fmt: skip
        contact += n_el_f * el.ds_m[jj]
        f += wbh[jj] * el.dtvd_m[jj]
    node["n_static"][-1] += contact


def _static_contact(node: dict[str, _F], element: dict[str, _F], reference_wob_n: float) -> None:
    """The quasi-static contact of each element at the reference WOB, half to each of its nodes."""
    n_static, grav = node["n_static"], node["grav"]
    ds, k_lat, k_hi, w_sin_el = element["ds"], element["k_lat"], element["k_hi"], element["w_sin"]
    f = -reference_wob_n + grav[-1]  # tension of the last element when rotating with the reference WOB
    for e in range(ds.size - 1, -1, -1):
        ne = math.hypot(f * k_lat[e], f * k_hi[e] - w_sin_el[e]) * ds[e]
        n_static[e] += 0.5 * ne
        n_static[e + 1] += 0.5 * ne
        f += grav[e] if e > 0 else 0.0


def _damping(cfg: DistributedConfig, element: dict[str, _F], node: dict[str, _F]) -> tuple[float, float]:
    """Element (ca, ct) or node (cam, ctm) damping for the damping ratios at the first frequencies; returns them."""
    ka, kt, m, jn = element["ka"], element["kt"], node["m"], node["j"]
    n_el = ka.size
    w1a = _first_frequency(ka, m)
    w1t = _first_frequency(kt, jn)
    za, zt = cfg.axial_damping_ratio, cfg.torsional_damping_ratio
    if cfg.damping == "mud":
        node["cam"] = 2.0 * za * w1a * m  # ζ at ω₁ for mass-proportional damping (the node's lumped mass)
        node["ctm"] = 2.0 * zt * w1t * jn
        element["ca"], element["ct"] = np.zeros(n_el), np.zeros(n_el)
    else:
        node["cam"], node["ctm"] = np.zeros(n_el + 1), np.zeros(n_el + 1)
        element["ca"], element["ct"] = 2.0 * za / w1a * ka, 2.0 * zt / w1t * kt
    return w1a, w1t


def _pack(string: DrillString, bit: BitParams, wb: Wellbore, rh: MudRheology, cfg: DistributedConfig,
          counts: tuple[int, int]) -> np.ndarray:  # fmt: skip
    """The :data:`DIST_PARAM_DTYPE` record; ``counts`` = (elements, hydraulic segments)."""
    p = np.zeros((), DIST_PARAM_DTYPE)
    p["n_el"], p["n_hyd"] = counts
    p["normal_mode"] = NF_DYNAMIC if cfg.normal_force == "dynamic" else NF_STATIC
    p["bit"] = pack_bit(bit)
    p["static_ratio"], p["rho_mud"] = wb.static_friction_ratio, float(string.mud_density_kg_per_m3)
    p["v_stribeck"] = wb.stribeck_velocity_m_per_s
    p["rheo_model"], p["pv"], p["yp"] = rh.code, rh.plastic_viscosity_pa_s, rh.yield_point_pa
    p["flow_index"], p["consistency"] = rh.flow_index, rh.consistency_pa_sn
    p["block_weight"] = string.block_weight_n
    return p


def build_distributed(
    string: DrillString,
    bit: BitParams | None = None,
    *,
    wellbore: Wellbore | None = None,
    rheology: MudRheology | None = None,
    config: DistributedConfig | None = None,
) -> DistributedModel:
    """Discretise ``string`` (sections, mud density, trajectory, bit MD, block weight) for the distributed kernels.

    Raises:
        ValueError: naming the parameter, for inconsistent inputs (e.g. a hole not larger than the pipe).
    """
    o = "build_distributed"
    bit, wb, rh, cfg = _check_inputs(o, string, bit, wellbore, rheology, config)
    traj = string.well_trajectory()
    rho_m = float(string.mud_density_kg_per_m3)
    sec_of_el, bha, md_e = _chain(o, string, cfg, traj.md_m)
    a, b = md_e[:-1], md_e[1:]
    ds = b - a
    dtvd, inc, k_hi, k_lat = _curvature(traj, a, b)
    ea = _prop(sec_of_el, lambda s: s.youngs_modulus_pa * s.steel_area_m2)
    gj = _prop(sec_of_el, lambda s: s.shear_modulus_pa * s.polar_moment_m4)
    rho_a = _prop(sec_of_el, lambda s: s.density_kg_per_m3 * s.steel_area_m2)
    rho_j = _prop(sec_of_el, lambda s: s.density_kg_per_m3 * s.polar_moment_m4)
    w_b = _prop(sec_of_el, lambda s: s.buoyed_weight_per_m(rho_m))
    od = _prop(sec_of_el, lambda s: s.od_m)
    n_el = ds.size
    element = {
        "ka": ea / ds,
        "kt": gj / ds,
        "ds": ds,
        "k_hi": k_hi,
        "k_lat": k_lat,
        "w_sin": w_b * np.sin(inc),
    }
    node = _lump(rho_a * ds, rho_j * ds, w_b * dtvd, od, ds)
    # hydraulic segments: every chain element, plus the rigid collars (all of their load on the bit node)
    hyd: dict[str, list] = {"h_len": list(ds), "h_do": list(od), "h_top": list(range(n_el)),
                            "h_bot": list(range(1, n_el + 1)), "h_mid": list(0.5 * (a + b))}  # fmt: skip
    if bha:
        _rigid_bha(bha, node, hyd, traj, float(md_e[-1]), string.bit_depth_md_m, rho_m, cfg.reference_wob_n)
    h_dhole = wb.hole_diameter_at(np.array(hyd["h_mid"]))
    h_do = np.array(hyd["h_do"])
    if np.any(h_dhole <= h_do):
        k = int(np.argmax(h_dhole <= h_do))
        raise ValueError(
            f"{o}: hole diameter {h_dhole[k]:g} m at MD {hyd['h_mid'][k]:g} m must exceed the pipe OD {h_do[k]:g} m "
            "(Wellbore.casing_id_m / open_hole_diameter_m)"
        )
    if cfg.normal_force == "static":
        _static_contact(node, element, cfg.reference_wob_n)
    w1a, w1t = _damping(cfg, element, node)
    md_nodes = md_e.copy()
    node["mu"] = wb.friction_at(md_nodes)
    element = {k: element[k] for k in ELEMENT_FIELDS}
    node = {k: node[k] for k in NODE_FIELDS}
    hyd_arr = {"h_len": np.array(hyd["h_len"]), "h_do": h_do, "h_dhole": np.asarray(h_dhole, dtype=float),
               "h_top": np.array(hyd["h_top"], dtype=np.int64), "h_bot": np.array(hyd["h_bot"], dtype=np.int64)}  # fmt: skip
    for d in (element, node, hyd_arr):
        for v in d.values():
            v.setflags(write=False)
    positive(o, "first axial frequency", w1a, "rad/s")
    return DistributedModel(
        string=string, bit=bit, wellbore=wb, rheology=rh, config=cfg,
        params=_pack(string, bit, wb, rh, cfg, (n_el, len(hyd["h_len"]))), element=element, node=node, hyd=hyd_arr,
        md_nodes_m=md_nodes, omega1_axial=w1a, omega1_torsional=w1t, wave_speed_axial=np.sqrt(ea / rho_a),
        wave_speed_torsional=np.sqrt(gj / rho_j),
    )  # fmt: skip
