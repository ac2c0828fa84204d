"""Named parameters and state of the lumped string for the compiled kernels (numba records, no column indices).

* :data:`PARAM_DTYPE` — one record per string: :func:`pack_params` fills it from a
  :class:`~drill_env.params.LumpedModel`; kernels read ``p.ka``, ``p.zeta``, … (units in the table below).
* :data:`STATE_DTYPE` and :class:`LumpedState` — the explicit state of B strings: a record array ``rec`` (B,)
  plus the rock-surface memory ``surf`` (B, n_cells). ``state.x`` etc. are writable views of the fields.
* :class:`StringState` — the same fields as an immutable named tuple of floats: the value a compiled substep takes
  and returns (kept in registers inside the hot loop; loaded from and stored to the record array around it).
* :func:`set_steady_state` — docs/physics.md §A.4 (i).

Adding a string parameter: one field in :data:`PARAM_DTYPE`, one line in :func:`pack_params`, and its use in the
kernel (``p.<name>``); the bit's parameters are the nested :data:`~drill_env.physics.bitrock.BIT_DTYPE` record
``p.bit`` (shared with the distributed string).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numba as nb
import numpy as np

from drill_env.params import LumpedModel
from drill_env.physics.bitrock import BIT_DTYPE, init_surface_steady, pack_bit, steady_state_of_row

N_CELLS_DEFAULT = 256  # nodes of the rock-surface memory per blade sector

AXIAL_SPRING, AXIAL_WOB = 0, 1  # values of PARAM_DTYPE.axial_mode

PARAM_DTYPE = np.dtype(
    [
        ("m", "f8"),  # [kg] M, lumped axial mass (paper eq. 14)
        ("inertia", "f8"),  # [kg·m²] I, lumped inertia (paper eq. 15)
        ("ka", "f8"),  # [N/m] K_a, axial stiffness
        ("kt", "f8"),  # [N·m/rad] K_t, torsional stiffness
        ("ca", "f8"),  # [N·s/m] C_a, axial damping
        ("ct", "f8"),  # [N·m·s/rad] C_t, torsional damping
        ("ws", "f8"),  # [N] W_s, submerged weight carried by the spring
        ("axial_mode", "i8"),  # AXIAL_SPRING (eq. 14) or AXIAL_WOB (RGD form M Ẍ = W_0 − W)
        ("bit", BIT_DTYPE),  # the bit (drill_env.physics.bitrock: shared with the distributed string)
    ],
    align=True,
)

STATE_FIELDS = ("x", "v", "phi", "omega", "u_top", "theta_top", "last_old", "phi_max", "wob", "tob")
STATE_DTYPE = np.dtype([(f, "f8") for f in STATE_FIELDS], align=True)


class StringState(NamedTuple):
    """State of one string as the compiled substep sees it (fields and units as :class:`LumpedState`)."""

    x: float
    v: float
    phi: float
    omega: float
    u_top: float
    theta_top: float
    last_old: float
    phi_max: float
    wob: float
    tob: float


@nb.njit(cache=True, inline="always")
def load_state(r):
    """The record ``r`` (one row of a STATE_DTYPE array) as a :class:`StringState`."""
    return StringState(r.x, r.v, r.phi, r.omega, r.u_top, r.theta_top, r.last_old, r.phi_max, r.wob, r.tob)


@nb.njit(cache=True, inline="always")
def store_state(r, s):
    """Write the :class:`StringState` ``s`` into the record ``r``."""
    r.x, r.v, r.phi, r.omega, r.u_top, r.theta_top = s.x, s.v, s.phi, s.omega, s.u_top, s.theta_top
    r.last_old, r.phi_max, r.wob, r.tob = s.last_old, s.phi_max, s.wob, s.tob


@nb.njit(cache=True, inline="always")
def hookload_n(ka, ca, x, u_top, v, v_top):
    """Hook load of the lumped string K_a (X − U_top) + C_a (Ẋ − V_top) (= W_s − W in steady state). # [N]

    Floats inside the kernels, arrays from Python: the one implementation.
    """
    return ka * (x - u_top) + ca * (v - v_top)


@nb.njit(cache=True, inline="always")
def string_torque_nm(kt, ct, theta_top, phi, om_top, omega):
    """Torque the string applies at the top drive, K_t (Θ_top − Φ) + C_t (Ω_top − Φ̇). # [N·m]"""
    return kt * (theta_top - phi) + ct * (om_top - omega)


def pack_params(model: LumpedModel) -> np.ndarray:
    """The :data:`PARAM_DTYPE` record (a 0-d structured array) of a :class:`~drill_env.params.LumpedModel`."""
    s, b = model.string, model.bit
    row = np.zeros((), PARAM_DTYPE)
    row["m"], row["inertia"] = s.mass_kg, s.inertia_kg_m2
    row["ka"], row["kt"] = s.axial_stiffness_n_per_m, s.torsional_stiffness_nm_per_rad
    row["ca"], row["ct"] = s.axial_damping_n_s_per_m, s.torsional_damping_nm_s_per_rad
    row["ws"] = s.submerged_weight_n
    row["axial_mode"] = AXIAL_SPRING if model.axial_mode == "spring" else AXIAL_WOB
    row["bit"] = pack_bit(b)
    return row


class _Field:
    """A field of :class:`LumpedState`'s record array, as a writable view (``state.x[i] = …`` writes ``rec``)."""

    def __init__(self, name: str) -> None:
        self.name = name

    def __get__(self, obj: LumpedState | None, owner: type) -> np.ndarray:
        if obj is None:
            raise AttributeError(self.name)
        return obj.rec[self.name]


@dataclass
class LumpedState:
    """Explicit state of B strings: ``rec`` (B,) of :data:`STATE_DTYPE` and the rock-surface memory ``surf``.

    Fields (writable views ``state.x`` …, arrays of length B):
        x: bit position, downward. # [m]
        v: bit axial velocity. # [m/s]
        phi: bit angle. # [rad]
        omega: bit angular velocity. # [rad/s]
        u_top: top (block) position of the axial spring. # [m]
        theta_top: top-drive angle. # [rad]
        last_old: previous-pass value of the newest written node. # [m]
        phi_max: largest bit angle reached (frontier of the memory). # [rad]
        wob: bit force of the last substep. # [N]
        tob: torque on bit of the last substep. # [N·m]
        surf: rock-surface memory, shape (B, n_cells). # [m]
    """

    rec: np.ndarray
    surf: np.ndarray
    # writable views of the record fields (class attributes, not dataclass fields)
    x: ClassVar[_Field] = _Field("x")
    v: ClassVar[_Field] = _Field("v")
    phi: ClassVar[_Field] = _Field("phi")
    omega: ClassVar[_Field] = _Field("omega")
    u_top: ClassVar[_Field] = _Field("u_top")
    theta_top: ClassVar[_Field] = _Field("theta_top")
    last_old: ClassVar[_Field] = _Field("last_old")
    phi_max: ClassVar[_Field] = _Field("phi_max")
    wob: ClassVar[_Field] = _Field("wob")
    tob: ClassVar[_Field] = _Field("tob")

    @classmethod
    def zeros(cls, n: int, n_cells: int = N_CELLS_DEFAULT) -> LumpedState:
        return cls(np.zeros(n, STATE_DTYPE), np.zeros((n, n_cells)))

    def copy(self) -> LumpedState:
        return LumpedState(self.rec.copy(), self.surf.copy())

    @property
    def n(self) -> int:
        return int(self.rec.shape[0])

    def hookload_n(self, params: np.ndarray, v_top: np.ndarray) -> np.ndarray:
        """Lumped hook load K_a (X − U_top) + C_a (Ẋ − V_top) (= W_s − W in steady state). # [N]"""
        v_top = np.asarray(v_top, dtype=np.float64)
        return np.asarray(hookload_n(params["ka"], params["ca"], self.x, self.u_top, self.v, v_top))

    def surface_torque_nm(self, params: np.ndarray, om_top: np.ndarray) -> np.ndarray:
        """Torque the top drive applies, K_t (Θ_top − Φ) + C_t (Ω_top − Φ̇). # [N·m]"""
        om_top = np.asarray(om_top, dtype=np.float64)
        return np.asarray(
            string_torque_nm(params["kt"], params["ct"], self.theta_top, self.phi, om_top, self.omega)
        )


def set_steady_state(
    state: LumpedState,
    i: int,
    params_row: np.ndarray,
    *,
    top_speed_m_per_s: float,
    rotary_speed_rad_per_s: float,
    rock_energy_pa: float,
    x0_m: float = 0.0,
    axial_kick_m: float = 0.0,
) -> dict[str, float]:
    """Put string ``i`` at the steady state of docs/physics.md §A.4 (i) for the imposed top speeds, plus an axial kick.

    Relative damping: X − U_top = (W_s − W0)/K_a, Φ − Θ_top = −T0/K_t (the hook load then reads W_s − W0).
    ``params_row`` is a :data:`PARAM_DTYPE` record (:func:`pack_params`, or one row of a batch).
    """
    p = {k: float(params_row[k]) for k in ("ka", "kt", "ws")}
    ss = steady_state_of_row(params_row, top_speed_m_per_s, rotary_speed_rad_per_s, rock_energy_pa)
    w0, t0 = ss["wob_n"], ss["tob_nm"]
    r = state.rec[i]
    r["x"] = x0_m + axial_kick_m
    r["v"] = top_speed_m_per_s
    r["phi"] = 0.0
    r["omega"] = rotary_speed_rad_per_s
    r["u_top"] = x0_m - (p["ws"] - w0) / p["ka"]
    r["theta_top"] = t0 / p["kt"]
    n_cells = state.surf.shape[1]
    h = 2.0 * math.pi / float(params_row["bit"]["n_blades"]) / n_cells
    axial_per_rad = top_speed_m_per_s / rotary_speed_rad_per_s
    r["last_old"], r["phi_max"] = init_surface_steady(state.surf[i], x0_m, 0.0, axial_per_rad, h)
    r["wob"], r["tob"] = w0, t0
    return ss
