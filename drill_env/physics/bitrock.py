"""Bit–rock interface law and the rock-surface memory that carries the state-dependent delay.

Interface law (Detournay & Defourny 1992; paper eqs. 17–19, 21; docs/physics.md §A.2), per blade depth of cut d_n:

    W_c = n ζ ε a ⟨d_n⟩,   T_c = ½ n ε a² ⟨d_n⟩,   W_f = σ a l g_a,   T_f = ½ μ γ a W_f g_t

Delay (paper eq. 20; docs/physics.md §A.3): d_n(t) = X(t) − X(t − t_n) with Φ(t) − Φ(t − t_n) = 2π/n. It is carried by a
**rock-surface memory**: S(ψ) on a grid of ``n_cells`` nodes over one blade sector ψ ∈ [0, 2π/n) keeps the deepest
blade position reached at that angle, so d_n = X − S(Φ ahead). While the bit rotates forward this equals
X(t) − X(t*) exactly (the blade ahead passed that angle one sector earlier); after a bounce or an off-bottom phase it
keeps the deepest surface, which the naive history form forgets.

Node bookkeeping: node g (global, unbounded) sits at angle g·h, h = (2π/n)/n_cells, in cell g mod n_cells. The
blade writes nodes in (Φ_max, Φ_new] at the end of each step, interpolating X linearly in angle along the step,
S ← max(S, X). The node just behind the bit was overwritten by the current blade, so its previous-pass value is
kept in ``last_old``; reading at the frontier interpolates ``last_old`` and the next cell.

The bit's parameters are one :data:`BIT_DTYPE` record (:func:`pack_bit` of a :class:`~drill_env.params.BitParams`),
nested as ``bit`` in the lumped string's PARAM_DTYPE and in the distributed string's DIST_PARAM_DTYPE and passed whole
to :func:`interface_law` and :func:`steady_state`: a new bit–rock law is this module (and its test); a new bit
parameter also a field of BitParams.

Everything here is numba-compiled and written for one string; the batch kernels in :mod:`.lumped` loop over strings.
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np

from drill_env.params.lumped import BitParams, wear_flat_friction

__all__ = ["BIT_DTYPE", "interface_law", "pack_bit", "steady_state", "wear_flat_friction"]

BIT_DTYPE = np.dtype(
    [
        ("n_blades", "f8"),  # [-] n
        ("zeta", "f8"),  # [-] ζ
        ("radius", "f8"),  # [m] a, bit radius
        (
            "wf",
            "f8",
        ),  # [N] W_f = σ a l, wear-flat friction force (eq. 19; refreshed per step for wear and layer)
        ("tf", "f8"),  # [N·m] T_f = ½ μ γ a W_f
        ("exposure", "f8"),  # [m] h_e, cutter exposure (inf: no founder)
        ("body_k", "f8"),  # [N/m] k_b, blade-body contact stiffness
        ("body_torque_per_n", "f8"),  # [m] ½ μ γ a, torque per newton of contact force
    ],
    align=True,
)


def pack_bit(bit: BitParams) -> np.ndarray:
    """The :data:`BIT_DTYPE` record (a 0-d structured array) of a :class:`~drill_env.params.BitParams`."""
    r = np.zeros((), BIT_DTYPE)
    r["n_blades"], r["zeta"], r["radius"] = bit.n_blades, bit.zeta, bit.radius_m
    r["wf"], r["tf"] = bit.friction_force_n, bit.friction_torque_nm
    r["exposure"] = bit.cutter_exposure_m  # inf: no founder
    r["body_k"] = bit.body_contact_stiffness_n_per_m
    r["body_torque_per_n"] = bit.body_torque_per_n_m
    return r


@nb.njit(cache=True, inline="always")
def wrap_index(g: Any, n_cells: int) -> Any:
    """g mod n_cells (floor semantics); a bit mask when n_cells is a power of two (the default, 256)."""
    if (n_cells & (n_cells - 1)) == 0:
        return g & (n_cells - 1)
    return g % n_cells


@nb.njit(cache=True, inline="always")
def surface_below(surf: np.ndarray, last_old: float, phi: float, phi_max: float, inv_h: float) -> float:
    """Rock surface S that the blade at angle ``phi`` cuts into (docs/physics.md §A.3, rock-surface memory).

    Args:
        surf: surface memory of one string, shape (n_cells,). # [m]
        last_old: previous-pass value of the newest written node. # [m]
        phi: bit angle. # [rad]
        phi_max: largest angle reached so far (the frontier). # [rad]
        inv_h: 1 / node spacing, n_cells / sector. # [1/rad]
    """
    n_cells = surf.shape[0]
    u = phi * inv_h
    gf = math.floor(u)
    g = np.int64(gf)
    frac = u - gf
    g_front = np.int64(math.floor(phi_max * inv_h))
    if g >= g_front:
        s0 = last_old
    else:
        s0 = surf[wrap_index(g, n_cells)]
    s1 = surf[wrap_index(g + 1, n_cells)]
    return (1.0 - frac) * s0 + frac * s1


@nb.njit(cache=True, inline="always")
def write_surface(
    surf: np.ndarray,
    last_old: float,
    phi_max: float,
    phi_old: float,
    x_old: float,
    phi_new: float,
    x_new: float,
    h: float,
    inv_h: float,
) -> tuple[float, float]:
    """Let the blade carve nodes in (phi_max, phi_new]; return the updated (last_old, phi_max).

    X at a node is interpolated linearly in angle between the step ends; S ← max(S, X) keeps the deepest surface.
    """
    if phi_new <= phi_max:
        return last_old, phi_max
    n_cells = surf.shape[0]
    g_lo = np.int64(math.floor(phi_max * inv_h)) + 1
    g_hi = np.int64(math.floor(phi_new * inv_h))
    dphi = phi_new - phi_old
    slope = (x_new - x_old) / dphi if dphi > 0.0 else 0.0
    for g in range(g_lo, g_hi + 1):
        theta = g * h
        x_node = x_old + (theta - phi_old) * slope if dphi > 0.0 else x_new
        c = wrap_index(g, n_cells)
        old = surf[c]
        surf[c] = old if old > x_node else x_node
        last_old = old
    return last_old, phi_new


@nb.njit(cache=True)
def init_surface_steady(
    surf: np.ndarray, x0: float, phi0: float, axial_per_rad: float, h: float
) -> tuple[float, float]:
    """Fill the memory with the steady-state pre-history X(t) = x0 + r (Φ(t) − phi0), r = V0/Ω0 (docs/physics.md §A.9).

    Returns (last_old, phi_max). Nodes behind the bit hold the current blade's pass, the node just behind it also
    keeps the previous blade's value (one sector, i.e. one steady depth of cut d_n0 = r·2π/n, shallower).
    """
    n_cells = surf.shape[0]
    sector = h * n_cells
    g0 = np.int64(math.floor(phi0 / h))
    for k in range(n_cells):
        g = g0 - k  # nodes (g0 - n_cells, g0] were passed by the current blade
        surf[g % n_cells] = x0 - (phi0 - g * h) * axial_per_rad
    last_old = x0 - (phi0 - (g0 * h - sector)) * axial_per_rad
    return last_old, phi0


@nb.njit(cache=True, inline="always")
def interface_law(d_n: float, eps_pa: float, bit: Any) -> tuple[float, float, float, float]:
    """Cutting and maximum friction components (W_c, T_c, W_f, T_f) for a per-blade depth of cut ``d_n`` of the bit
    ``bit`` (a :data:`BIT_DTYPE` record).

    Paper eqs. (17)–(19) with docs/physics.md §A.2 decisions: W_c = n ζ ε a d_n, T_c = ½ n ε a² d_n; W_f = σ a l and
    T_f = ½ μ γ a W_f act only with contact (d_n > 0); bit bounce (d_n ≤ 0) gives W = T = 0.

    Beyond the cutter exposure h_e (``bit.exposure``) the cut stays at h_e and the blade body carries
    k_b (d_n − h_e) with torque ½ μ γ a per newton (``bit.body_torque_per_n``); this contact is lumped into the
    returned cutting components (it acts whenever d_n > h_e, like the cut itself).
    """
    if d_n <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    exposure_m = bit.exposure
    d_cut = d_n if d_n < exposure_m else exposure_m
    wc = bit.n_blades * bit.zeta * eps_pa * bit.radius * d_cut
    tc = 0.5 * bit.n_blades * eps_pa * bit.radius * bit.radius * d_cut
    if d_n > exposure_m:
        w_body = bit.body_k * (d_n - exposure_m)
        wc += w_body
        tc += bit.body_torque_per_n * w_body
    return wc, tc, bit.wf, bit.tf


@nb.njit(cache=True)
def _interface_law_py(d_n: float, eps_pa: float, bit: Any) -> tuple[float, float, float, float]:
    """:func:`interface_law` callable from Python (it is inlined into the kernels)."""
    return interface_law(d_n, eps_pa, bit)


def steady_state(
    top_speed_m_per_s: float,
    rotary_speed_rad_per_s: float,
    rock_energy_pa: float,
    bit: Any = None,
    **keywords: Any,
) -> dict[str, float]:
    """Steady state with V0 and Ω0 imposed (docs/physics.md §A.4 (i)): t_n0, d_n0, d0, W0, T0 of the bit ``bit`` (a
    :data:`BIT_DTYPE` record or a :class:`~drill_env.params.BitParams`).

    With a finite cutter exposure the cutting part follows :func:`interface_law` (blade-body contact beyond h_e).
    The keyword form of before issue 22 (``n_blades=, zeta=, radius_m=, wf_n=, tf_nm=`` and optionally
    ``exposure_m=, body_k_n_per_m=, body_torque_per_n_m=``) still works, deprecated.
    """
    if rotary_speed_rad_per_s <= 0.0:
        raise ValueError(
            f"rotary_speed_rad_per_s must be > 0 for a steady state, got {rotary_speed_rad_per_s}"
        )
    if bit is None:
        bit = _bit_from_keywords(**keywords)
    elif keywords:
        raise ValueError(f"steady_state: give the bit or the keywords, not both (got {sorted(keywords)})")
    elif isinstance(bit, BitParams):
        bit = pack_bit(bit)
    rec = np.array(bit, dtype=BIT_DTYPE).reshape(1)
    n_blades = float(rec["n_blades"][0])
    t_n0 = 2.0 * math.pi / (n_blades * rotary_speed_rad_per_s)
    d_n0 = top_speed_m_per_s * t_n0
    d0 = n_blades * d_n0
    cutting = d_n0 > 0.0
    wc, tc, wf, tf = _interface_law_py(d_n0, float(rock_energy_pa), rec[0])
    w0 = (wc + wf) if cutting else 0.0
    t0 = (tc + tf) if cutting else 0.0
    return {"t_n0_s": t_n0, "d_n0_m": d_n0, "d0_m": d0, "wob_n": w0, "tob_nm": t0}


def _bit_from_keywords(
    *,
    n_blades: int,
    zeta: float,
    radius_m: float,
    wf_n: float,
    tf_nm: float,
    exposure_m: float = math.inf,
    body_k_n_per_m: float = 0.0,
    body_torque_per_n_m: float = 0.0,
) -> np.ndarray:
    """A :data:`BIT_DTYPE` record from the keywords of the pre-issue-22 :func:`steady_state`."""
    r = np.zeros((), BIT_DTYPE)
    r["n_blades"], r["zeta"], r["radius"], r["wf"], r["tf"] = n_blades, zeta, radius_m, wf_n, tf_nm
    r["exposure"], r["body_k"], r["body_torque_per_n"] = exposure_m, body_k_n_per_m, body_torque_per_n_m
    return r


def steady_state_of_row(
    params_row: Any, top_speed_m_per_s: float, rotary_speed_rad_per_s: float, rock_energy_pa: float
) -> dict[str, float]:
    """:func:`steady_state` of the bit of a packed parameter record (the lumped ``PARAM_DTYPE`` row or the
    distributed string's: both nest the bit as field ``bit``)."""
    return steady_state(
        float(top_speed_m_per_s), float(rotary_speed_rad_per_s), float(rock_energy_pa), params_row["bit"]
    )
