"""State of a batch of distributed strings and the packing of their models (named fields, no column indices).

* :class:`DistGrid` — the per-element and per-node arrays of B strings (shape (B, N_max) and (B, N_max + 1),
  padded with zeros beyond each string's own N) as a named tuple, so compiled code reads ``g.ka[i, e]``.
* :func:`stack_models` — a batch's :data:`~drill_env.physics.distributed_params.DIST_PARAM_DTYPE` records and
  its :class:`DistGrid` from a list of :class:`~drill_env.physics.distributed_params.DistributedModel`.
* :class:`DistributedState` — node arrays ``u, v, phi, omega`` (B, N_max + 1; node 0 is the top, driven by the
  rig), the rock-surface memory ``surf`` (B, n_cells) and a record per string (:data:`DIST_STATE_DTYPE`: the bit's
  memory frontier and the outputs of the last substep).
* :func:`set_steady_state` — steady rotation off bottom or steady drilling at imposed top speeds (docs/physics.md §A.4,
  §D.2) with the exact discrete equilibrium of the kernel, so a run started there stays there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from drill_env.physics.bitrock import init_surface_steady, steady_state_of_row
from drill_env.physics.distributed_params import (
    DIST_PARAM_DTYPE,
    ELEMENT_FIELDS,
    HYD_FIELDS,
    NF_DYNAMIC,
    NODE_FIELDS,
    DistributedModel,
)
from drill_env.physics.hydraulics import annular_flow_c, hydraulic_load_c
from drill_env.physics.wellbore_friction import normal_force_c

STATE_FIELDS = ("last_old", "phi_max", "wob", "tob", "hookload", "surface_torque", "elongation")
DIST_STATE_DTYPE = np.dtype([(f, "f8") for f in STATE_FIELDS], align=True)


class DistGrid(NamedTuple):
    """Element (B, E), node (B, E + 1) and hydraulic-segment (B, H) arrays of a batch; units as
    :class:`~drill_env.physics.distributed_params.DistributedModel`."""

    ka: np.ndarray
    kt: np.ndarray
    ca: np.ndarray
    ct: np.ndarray
    ds: np.ndarray
    k_hi: np.ndarray
    k_lat: np.ndarray
    w_sin: np.ndarray
    m: np.ndarray
    j: np.ndarray
    cam: np.ndarray
    ctm: np.ndarray
    grav: np.ndarray
    r: np.ndarray
    mu: np.ndarray
    n_static: np.ndarray
    h_len: np.ndarray
    h_do: np.ndarray
    h_dhole: np.ndarray
    h_top: np.ndarray
    h_bot: np.ndarray


def stack_models(models: list[DistributedModel]) -> tuple[np.ndarray, DistGrid]:
    """(params (B,) of DIST_PARAM_DTYPE, :class:`DistGrid`) for a batch; strings may differ in N."""
    if not models:
        raise ValueError("stack_models needs at least one DistributedModel")
    b = len(models)
    e_max = max(m.n_elements for m in models)
    h_max = max(m.hyd["h_len"].size for m in models)
    params = np.zeros(b, DIST_PARAM_DTYPE)
    arrays: dict[str, np.ndarray] = {}
    for f in ELEMENT_FIELDS:
        arrays[f] = np.zeros((b, e_max))
    for f in NODE_FIELDS:
        arrays[f] = np.ones((b, e_max + 1)) if f in ("m", "j", "r") else np.zeros((b, e_max + 1))
    for f in HYD_FIELDS:
        arrays[f] = np.zeros((b, h_max))
    arrays["h_top"] = np.zeros((b, h_max), dtype=np.int64)
    arrays["h_bot"] = np.zeros((b, h_max), dtype=np.int64)
    for i, m in enumerate(models):
        params[i] = m.params
        n = m.n_elements
        for f in ELEMENT_FIELDS:
            arrays[f][i, :n] = m.element[f]
        for f in NODE_FIELDS:
            arrays[f][i, : n + 1] = m.node[f]
        nh = m.hyd["h_len"].size
        for f in (*HYD_FIELDS, "h_top", "h_bot"):
            arrays[f][i, :nh] = m.hyd[f]
    return params, DistGrid(**arrays)


@dataclass
class DistributedState:
    """Explicit state of B distributed strings.

    Attributes:
        u: node axial displacements (node 0 = top, node N = bit), downward. # [m]
        v: node axial velocities. # [m/s]
        phi: node angles. # [rad]
        omega: node angular velocities. # [rad/s]
        surf: rock-surface memory (B, n_cells). # [m]
        rec: per-string record (B,) of :data:`DIST_STATE_DTYPE`: last_old [m], phi_max [rad] (memory frontier),
            and the last substep's wob [N], tob [N·m], hookload [N], surface_torque [N·m], elongation [m].
    """

    u: np.ndarray
    v: np.ndarray
    phi: np.ndarray
    omega: np.ndarray
    surf: np.ndarray
    rec: np.ndarray

    @classmethod
    def zeros(cls, n_strings: int, n_nodes: int, n_cells: int) -> DistributedState:
        z = np.zeros((n_strings, n_nodes))
        return cls(z.copy(), z.copy(), z.copy(), z.copy(), np.zeros((n_strings, n_cells)),
                   np.zeros(n_strings, DIST_STATE_DTYPE))  # fmt: skip

    @classmethod
    def for_models(cls, models: list[DistributedModel]) -> DistributedState:
        n_cells = models[0].config.n_cells
        if any(m.config.n_cells != n_cells for m in models):
            raise ValueError("all models of a batch must have the same config.n_cells")
        return cls.zeros(len(models), max(m.n_nodes for m in models), n_cells)

    def copy(self) -> DistributedState:
        return DistributedState(*(np.array(getattr(self, k), copy=True) for k in self.__dataclass_fields__))

    @property
    def n(self) -> int:
        return int(self.u.shape[0])


def node_hydraulic_loads(model: DistributedModel, pump_rate_m3_per_s: float) -> np.ndarray:
    """Hydraulic load of each node, half of each adjacent segment's (A_o p_q − π d_o τ_0) Δs (eq. 6). # [N]"""
    p, h = model.params, model.hyd
    out = np.zeros(model.n_nodes)
    for k in range(h["h_len"].size):
        g, tau = annular_flow_c(float(pump_rate_m3_per_s), h["h_dhole"][k], h["h_do"][k], float(p["rho_mud"]),
                                int(p["rheo_model"]), float(p["pv"]), float(p["yp"]), float(p["flow_index"]),
                                float(p["consistency"]))  # fmt: skip
        load = hydraulic_load_c(g, tau, h["h_do"][k]) * h["h_len"][k]
        out[h["h_top"][k]] += 0.5 * load
        out[h["h_bot"][k]] += 0.5 * load
    return out


def _half_contact(model: DistributedModel, e: int, t: float) -> float:
    """Half of element ``e``'s contact force at tension ``t`` (0 with static normal forces). # [N]"""
    el = model.element
    if int(model.params["normal_mode"]) != NF_DYNAMIC:
        return 0.0
    return 0.5 * normal_force_c(t, el["k_lat"][e], el["k_hi"][e], el["w_sin"][e]) * el["ds"][e]


def _node_friction(
    model: DistributedModel, k: int, contact: float, speeds: tuple[float, float]
) -> tuple[float, float]:
    """Along-string friction (f_a, τ_f) of node ``k`` with ``contact`` [N] at the speeds (V0, Ω0)."""
    v0, w0 = speeds
    nd = model.node
    r = nd["r"][k]
    speed = math.hypot(v0, r * w0)
    if speed <= 0.0 or contact <= 0.0:
        return 0.0, 0.0
    cap = nd["mu"][k] * contact
    return -cap * v0 / speed, cap * r * r * w0 / speed


def _march_steady(
    model: DistributedModel, speeds: tuple[float, float], bit_loads: tuple[float, float], hl: np.ndarray,
    n_iter: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """Element tensions and torques from the bit up at the speeds (V0, Ω0) with (WOB, TOB) at the bit, through
    the kernel's node balance (fixed point per node for the dynamic normal force); and the half-element contacts."""
    nd = model.node  # the damping acts on the motion relative to the rig's: it loads no steady state
    n = model.n_elements
    ten, tor, half_n = np.zeros(n), np.zeros(n), np.zeros(n)
    t_below, m_below = -bit_loads[0], bit_loads[1]  # virtual element under the bit
    for k in range(n, 0, -1):  # node k, element k−1 above it
        below = half_n[k] if k < n else 0.0
        t_above = t_below
        for _ in range(n_iter):
            contact = nd["n_static"][k] + below + _half_contact(model, k - 1, t_above)
            fa, tq = _node_friction(model, k, contact, speeds)
            t_above = t_below + nd["grav"][k] + hl[k] + fa
        half_n[k - 1] = _half_contact(model, k - 1, t_above)
        contact = nd["n_static"][k] + below + half_n[k - 1]
        fa, tq = _node_friction(model, k, contact, speeds)
        ten[k - 1] = t_above
        tor[k - 1] = m_below + tq
        t_below, m_below = ten[k - 1], tor[k - 1]
    return ten, tor, half_n


def set_steady_state(
    state: DistributedState,
    i: int,
    model: DistributedModel,
    *,
    top_speed_m_per_s: float,
    rotary_speed_rad_per_s: float,
    rock_energy_pa: float | None,
    pump_rate_m3_per_s: float = 0.0,
    x0_m: float = 0.0,
    clearance_m: float = 0.05,
    n_iter: int = 8,
) -> dict[str, float]:
    """Put string ``i`` at the steady state of the kernel for constant top speeds (every node at V0, Ω0).

    On bottom (``rock_energy_pa`` given): W0, T0 of docs/physics.md §A.4 (i) at the bit and the memory filled with the
    steady pre-history; off bottom (``None``): the rock ``clearance_m`` below the bit, W = T = 0. The tension and
    torque are marched from the bit up through the same node balance the kernel uses (weight, hydraulics; the
    damping acts on the motion relative to the rig's, so none in a steady state; along-string friction f_a = −μ N V0/|V|, τ_f = −μ N r² Ω0/|V| with N from the tension itself in
    ``normal_force="dynamic"``, fixed-point per node). With V0 = Ω0 = 0 the string hangs frictionless.

    Returns:
        dict with wob_n, tob_nm, hookload_n, surface_torque_nm, elongation_m (and the bit law's t_n0_s, d_n0_m
        on bottom).
    """
    p, el, nd = model.params, model.element, model.node
    n = model.n_elements
    v0, w0 = float(top_speed_m_per_s), float(rotary_speed_rad_per_s)
    ss: dict[str, float] = {}
    if rock_energy_pa is not None:
        ss = steady_state_of_row(p, v0, w0, rock_energy_pa)
        wob, tob = ss["wob_n"], ss["tob_nm"]
    else:
        wob, tob = 0.0, 0.0
    hl = node_hydraulic_loads(model, pump_rate_m3_per_s)
    ten, tor, half_n = _march_steady(model, (v0, w0), (wob, tob), hl, n_iter)
    u = np.zeros(n + 1)
    ph = np.zeros(n + 1)
    u[n] = x0_m
    for e in range(n - 1, -1, -1):
        u[e] = u[e + 1] - ten[e] / el["ka"][e]
        ph[e] = ph[e + 1] + tor[e] / el["kt"][e]
    c0 = nd["n_static"][0] + half_n[0]
    fa0, tq0 = _node_friction(model, 0, c0, (v0, w0))
    hook = ten[0] + nd["grav"][0] + hl[0] + fa0 + float(p["block_weight"])
    torque = tor[0] + tq0
    state.u[i] = 0.0
    state.v[i] = 0.0
    state.phi[i] = 0.0
    state.omega[i] = 0.0
    state.u[i, : n + 1] = u
    state.phi[i, : n + 1] = ph
    state.v[i, : n + 1] = v0
    state.omega[i, : n + 1] = w0
    n_cells = state.surf.shape[1]
    h = 2.0 * math.pi / float(p["bit"]["n_blades"]) / n_cells
    r = state.rec[i : i + 1]
    if rock_energy_pa is not None:
        lo, pm = init_surface_steady(state.surf[i], x0_m, 0.0, v0 / w0 if w0 > 0.0 else 0.0, h)
    else:
        state.surf[i] = x0_m + clearance_m
        lo, pm = x0_m + clearance_m, 0.0
    r["last_old"], r["phi_max"], r["wob"], r["tob"] = lo, pm, wob, tob
    r["hookload"], r["surface_torque"], r["elongation"] = hook, torque, u[n] - u[0]
    out = {
        "wob_n": wob,
        "tob_nm": tob,
        "hookload_n": hook,
        "surface_torque_nm": torque,
        "elongation_m": u[n] - u[0],
    }
    out.update({k: v for k, v in ss.items() if k in ("t_n0_s", "d_n0_m")})
    return out
