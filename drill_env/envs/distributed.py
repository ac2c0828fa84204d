"""The distributed string inside the batched env (``DrillingEnvConfig(string_model="distributed")``; no gymnasium).

:class:`DistributedString` holds the batch's discretised string (:func:`~drill_env.physics.distributed_params.\
build_distributed` of ``config.well_string`` with ``config.wellbore``, ``config.rheology`` and
``config.distributed``), its state, the rig's :class:`~drill_env.envs.wob.WobIndicator` and the estimator's
lumped view of the same geometry (:func:`~drill_env.params.lumped_from_geometry`: K_a, K_t, M, I by Rayleigh lumping,
with W_s the string's free-rotating weight in this well), so the env, torque & drag, the static elongation and the
depth correction all describe one string. :class:`~drill_env.envs.batch.BatchDrillingSim` calls
:meth:`reset_string` per env and :meth:`advance` per step (the compiled loop of
:mod:`drill_env.rig.loop_distributed`).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from drill_env.envs.wob import WobIndicator
from drill_env.params import LumpedModel, lumped_from_geometry
from drill_env.params.trajectory import Trajectory
from drill_env.physics import distributed_soa
from drill_env.physics.distributed_check import check_dt
from drill_env.physics.distributed_params import (
    ELEMENT_FIELDS,
    HYD_FIELDS,
    NODE_FIELDS,
    DistributedModel,
    build_distributed,
)
from drill_env.physics.distributed_state import DistGrid, DistributedState, set_steady_state, stack_models
from drill_env.rig import loop_distributed, loop_distributed_soa
from drill_env.units import RPM


class DistributedString:
    """B copies of one distributed string geometry, their state and the rig's WOB indicator (module docstring)."""

    def __init__(self, config: Any, n_envs: int) -> None:
        cfg = config
        string = cfg.well_string
        if abs(string.mud_density_kg_per_m3 - cfg.mud_density_kg_per_m3) > 1e-9:
            string = dataclasses.replace(string, mud_density_kg_per_m3=cfg.mud_density_kg_per_m3)
        self._build = (string, cfg)
        self.model = build_distributed(
            string, cfg.model.bit, wellbore=cfg.wellbore, rheology=cfg.rheology, config=cfg.distributed
        )
        check_dt(cfg.dt_phys_s, self.model, 120e6, 4.0 * cfg.rig.rpm_range[1] * RPM)
        self.n_elements = self.model.n_elements
        self.params, self.grid = stack_models([self.model] * n_envs)
        self.state = DistributedState.for_models([self.model] * n_envs)
        self.indicator = WobIndicator(self.model, cfg.mud_density_kg_per_m3)
        # the free-rotating off-bottom hook load per pump rate (the naive indicator's zero), from the string itself
        self._free_cache: dict[tuple[float, float], float] = {}
        free = self.free_rotating_hookload_n(cfg.initial_rpm * RPM, 0.0)
        lumped = lumped_from_geometry(string, mud_density_kg_per_m3=cfg.mud_density_kg_per_m3)
        self.lumped = LumpedModel(
            string=dataclasses.replace(lumped, submerged_weight_n=free),
            bit=cfg.model.bit,
            axial_mode="spring",
        )
        self.env_models: list[DistributedModel] = [self.model] * n_envs  # each env's geometry (randomisation)
        self.elong_ref = np.zeros(n_envs)  # [m] integrated strain at the reference state (the reset's)
        self.pump_drilling = np.zeros(n_envs)  # [m³/s] each env's scenario pump rate while drilling
        self.pump = np.zeros(n_envs)  # [m³/s] this step's
        # the batch laid out env-innermost (drill_env.rig.loop_distributed_soa: the same results): None where it
        # pays (distributed_soa.MIN_BATCH envs or more), True for every batch of more than one, False never
        self.soa: bool | None = None
        self._blocked_grid: DistGrid | None = None  # self.grid in blocks of envs, rebuilt after set_geometry

    def free_rotating_hookload_n(
        self, rotary_speed_rad_per_s: float, pump_rate_m3_per_s: float, model: DistributedModel | None = None
    ) -> float:
        """Hook load rotating off bottom (no axial motion) at a pump rate: the kernel's exact equilibrium, of the
        nominal string or of ``model`` (an env's randomised geometry). # [N]"""
        m = self.model if model is None else model
        key = (float(rotary_speed_rad_per_s), float(pump_rate_m3_per_s))
        if m is self.model and key in self._free_cache:
            return self._free_cache[key]
        scratch = DistributedState.for_models([m])
        ss = set_steady_state(scratch, 0, m, top_speed_m_per_s=0.0, rotary_speed_rad_per_s=key[0],
                              rock_energy_pa=None, pump_rate_m3_per_s=key[1])  # fmt: skip
        if m is self.model:
            self._free_cache[key] = ss["hookload_n"]
        return float(ss["hookload_n"])

    def set_geometry(self, i: int, friction_factor: float, inclination_factor: float) -> None:
        """String ``i``'s geometry for its next episode: the nominal one, or with its along-string friction
        factors and its survey inclinations scaled (DomainRandomization; same MD, so the same elements)."""
        if friction_factor == 1.0 and inclination_factor == 1.0 and self.env_models[i] is self.model:
            return
        m = self.model
        if inclination_factor != 1.0:
            string, cfg = self._build
            t = string.trajectory
            steeper = Trajectory(
                t.md_m, np.minimum(t.inclination_deg * inclination_factor, 179.0), t.azimuth_deg
            )
            m = build_distributed(dataclasses.replace(string, trajectory=steeper), cfg.model.bit,
                                  wellbore=cfg.wellbore, rheology=cfg.rheology, config=cfg.distributed)  # fmt: skip
            if m.n_elements != self.n_elements:  # pragma: no cover - the MD is unchanged
                raise RuntimeError("DistributedString.set_geometry: the element count changed")
        if friction_factor != 1.0:
            m = dataclasses.replace(m, node={**m.node, "mu": m.node["mu"] * friction_factor})
        self.env_models[i] = m
        self._blocked_grid = None
        n, g = self.n_elements, self.grid
        for f in ELEMENT_FIELDS:
            getattr(g, f)[i, :n] = m.element[f]
        for f in NODE_FIELDS:
            getattr(g, f)[i, : n + 1] = m.node[f]
        nh = m.hyd["h_len"].size
        for f in (*HYD_FIELDS, "h_top", "h_bot"):
            getattr(g, f)[i, :nh] = m.hyd[f]

    def reset_string(
        self,
        i: int,
        param_row: np.ndarray,
        state_rec: np.ndarray,
        *,
        v0: float,
        om0: float,
        eps0: float,
        pump: float,
    ) -> dict[str, float]:
        """Put string ``i`` in steady drilling at (V0, Ω0) on ε0 with the bit friction of ``param_row`` (the lumped
        record refreshed for the layer and the wear), mirror it into the lumped ``state_rec`` and return the steady
        state (``set_steady_state``'s dict)."""
        model = self.env_models[i]
        prow = model.params.copy()
        for f in ("wf", "tf", "body_torque_per_n"):
            prow["bit"][f] = param_row["bit"][f]
        self.params[i] = prow
        m = dataclasses.replace(model, params=prow)
        ss = set_steady_state(self.state, i, m, top_speed_m_per_s=v0, rotary_speed_rad_per_s=om0,
                              rock_energy_pa=eps0, pump_rate_m3_per_s=pump)  # fmt: skip
        n = self.n_elements
        st, r = self.state, self.state.rec[i]
        state_rec["x"], state_rec["v"] = st.u[i, n], st.v[i, n]
        state_rec["phi"], state_rec["omega"] = st.phi[i, n], st.omega[i, n]
        state_rec["u_top"], state_rec["theta_top"] = st.u[i, 0], st.phi[i, 0]
        state_rec["last_old"], state_rec["phi_max"] = r["last_old"], r["phi_max"]
        state_rec["wob"], state_rec["tob"] = r["wob"], r["tob"]
        self.elong_ref[i] = ss["elongation_m"]
        self.pump_drilling[i] = pump
        return ss

    def arrays(self) -> loop_distributed.DistArrays:
        """The strings' :class:`~drill_env.rig.loop_distributed.DistArrays` (views of this object's arrays)."""
        st = self.state
        return loop_distributed.DistArrays(self.params, st.u, st.v, st.phi, st.omega, st.surf, st.rec)

    def true_now(self, state: np.ndarray, ids: np.ndarray, out: np.ndarray) -> None:
        """True channels of strings ``ids`` now (rig loop order), into ``out`` (len(ids), N_TRUE)."""
        loop_distributed.true_now_distributed(self.arrays(), state, ids, out)

    def advance(
        self, loop: np.ndarray, state: np.ndarray, true_buf: np.ndarray, sensors: Any, meas: np.ndarray,
        parallel: bool,
    ) -> None:  # fmt: skip
        """One control period of every string (pumps at the scenario rate while drilling, off at connections)."""
        np.multiply(self.pump_drilling, state["phase"] == 0, out=self.pump)
        state["pump_m3_per_s"] = self.pump
        if self._use_soa(parallel):
            self._advance_soa(loop, state, true_buf, sensors, meas)
            return
        kernel = loop_distributed.CONTROL_STEPS_DISTRIBUTED[bool(parallel)]
        kernel(loop, state, self.arrays(), self.grid, true_buf, meas, sensors)

    def _use_soa(self, parallel: bool) -> bool:
        """The env-innermost loop: serial, one element count, and ``soa`` True with more than one env or None with
        at least ``distributed_soa.MIN_BATCH`` (measured: smaller batches are faster on the scalar loop,
        benchmarks/bench_distributed.py)."""
        b = self.params.size
        wanted = b >= distributed_soa.MIN_BATCH if self.soa is None else (self.soa and b > 1)
        return wanted and not parallel and distributed_soa.soa_flags(self.params) is not None

    def _advance_soa(self, loop: np.ndarray, state: np.ndarray, true_buf: np.ndarray, sensors: Any,
                     meas: np.ndarray) -> None:  # fmt: skip
        """:meth:`advance` on :func:`~drill_env.rig.loop_distributed_soa.control_step_distributed_soa`."""
        bit, lumped_bit = self.params["bit"], state["params"]["bit"]
        for f in ("wf", "tf", "body_torque_per_n"):  # the same bit as the lumped model (pre_step's friction)
            bit[f] = lumped_bit[f]
        b = self.params.size
        bw = distributed_soa.block_width(b)
        if self._blocked_grid is None or self._blocked_grid.ka.shape[2] != bw:
            self._blocked_grid = distributed_soa.transpose_grid(self.grid, bw)
        pp = self.params[distributed_soa.pad_index(b, bw)].reshape(-1, bw)
        loop_distributed_soa.control_step_distributed_soa(
            loop, state, self.arrays(), self.grid, self._blocked_grid, pp, true_buf, meas, sensors
        )
