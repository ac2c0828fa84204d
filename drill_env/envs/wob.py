"""The rig's WOB indicator on the distributed string: naive and corrected surface WOB from the sensed hook load.

* **Naive** (what a weight indicator shows): WOB = H_tare − H, the hook load the indicator was zeroed on minus the
  sensed hook load. The tare is the free-rotating off-bottom hook load with the pumps at the drilling rate (the
  careful driller's zero, taken with the sensor, so its calibration error cancels); it misses whatever changes
  between that state and drilling — in a deviated well the axial drag the string feels once it slides down at
  the ROP (the combined law of docs/physics.md §D.2: μ N v/√(v² + r²ω²)).
* **Corrected**: the paper's iterative WOB-from-hook-load correction (§2.1, Fig. 1, eqs. 3–9:
  :func:`drill_env.physics.wob_correction._wob_batch`, the fixed-point iteration on torque & drag of the same
  :class:`~drill_env.params.DrillString` in its well), with the axial friction factor of the combined law at the
  rig's block speed and RPM (so torque & drag and the string share one friction split), and the hydraulic force of
  eq. 6 at the current pump rate from the same hydraulics as the string (docs/physics.md §D.4) taken out of the
  measured hook load. The correction compares the model's absolute hook load with the sensor's, so a calibration
  error of the sensor goes into it (as on a rig).

With ``DrillingEnvConfig.wob_correction`` the autodriller's zero ``hookload_ref_n`` for the next step is set to
WOB_corrected + H (the off-bottom hook load the correction implies), so it holds the corrected WOB.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from drill_env.physics.distributed_params import DistributedModel
from drill_env.physics.distributed_state import node_hydraulic_loads
from drill_env.physics.torque_drag import axial_friction_sign
from drill_env.physics.wob_correction import WobCorrector, WobIteration, WobOut, _wob_batch
from drill_env.sensing.stats import mean_or_hold


@nb.njit(cache=True)
def step_mean_hookload(meas, ch, held, out):
    """Mean of channel ``ch`` over each env's samples of the step (held value through a full outage)."""
    for i in range(meas.shape[0]):
        out[i] = mean_or_hold(meas[i], ch, held[i, ch])


@nb.njit(cache=True)
def _correct_batch(h, mu_axial, it_set, el, out):
    """eqs. 3–9 for each env's hook load ``h[i]`` with its own axial friction factor ``mu_axial[i]`` (the rest of the
    :class:`~drill_env.physics.wob_correction.WobIteration` from ``it_set``) into ``out`` (NaN: not converged)."""
    one = WobOut(np.empty(1), np.empty(1, dtype=np.int64), np.empty(1), np.empty(1, dtype=np.bool_))
    for i in range(h.shape[0]):
        s = WobIteration(it_set.wob0, it_set.alpha, it_set.tol, it_set.max_iter, it_set.block, mu_axial[i])
        _wob_batch(h[i : i + 1], s, el, one)
        out[i] = one.wob[0] if one.conv[0] else np.nan


class WobIndicator:
    """Naive and corrected WOB of a batch on one distributed string geometry (module docstring)."""

    def __init__(self, model: DistributedModel, mud_density_kg_per_m3: float) -> None:
        self.model = model
        string = model.string
        mu = model.node["mu"]
        self.friction_factor = float(np.mean(mu))  # torque & drag takes one μ: the string's mean
        self.corrector = WobCorrector.build(
            string,
            trajectory=string.well_trajectory(),
            mud_density_kg_per_m3=mud_density_kg_per_m3,
            bit_md_m=string.bit_depth_md_m,
            max_element_length_m=10.0,
            friction_factor=self.friction_factor,
            block_weight_n=string.block_weight_n,
        )
        self._f_sign, _ = axial_friction_sign("WobIndicator", "drilling", True)  # sliding down: −1
        self.pipe_radius_m = 0.5 * max(s.od_m for s in string.sections if s.kind != "collar")
        self._arrays = self.corrector.model.kernel_arrays
        self._hyd_cache: dict[float, float] = {}

    def hydraulic_force_n(self, pump_rate_m3_per_s: float) -> float:
        """F_hydraulic of eq. 6 on the string at a pump rate (the distributed string's own hydraulics). # [N]"""
        q = float(pump_rate_m3_per_s)
        if q not in self._hyd_cache:
            self._hyd_cache[q] = float(np.sum(node_hydraulic_loads(self.model, q))) if q > 0.0 else 0.0
        return self._hyd_cache[q]

    def axial_friction_factor(
        self, block_speed_m_per_s: np.ndarray, rotary_speed_rad_per_s: np.ndarray
    ) -> np.ndarray:
        """Signed axial share of μ for torque & drag: f · μ v/√(v² + r²ω²) (docs/physics.md §D.2), v ≥ 0 downward."""
        v = np.maximum(np.asarray(block_speed_m_per_s, dtype=float), 0.0)
        rw = self.pipe_radius_m * np.abs(np.asarray(rotary_speed_rad_per_s, dtype=float))
        speed = np.hypot(v, rw)
        share = np.divide(v, speed, out=np.ones_like(v), where=speed > 0.0)
        return self._f_sign * self.friction_factor * share

    def corrected_wob_n(
        self,
        hookload_n: np.ndarray,
        block_speed_m_per_s: np.ndarray,
        rotary_speed_rad_per_s: np.ndarray,
        pump_rate_m3_per_s: np.ndarray,
    ) -> np.ndarray:
        """The paper's corrected WOB per env (NaN where the iteration does not converge or the input is NaN). # [N]"""
        q = np.asarray(pump_rate_m3_per_s, dtype=float)
        h = np.ascontiguousarray(hookload_n, dtype=float) - np.array([self.hydraulic_force_n(x) for x in q])
        mu_a = np.ascontiguousarray(self.axial_friction_factor(block_speed_m_per_s, rotary_speed_rad_per_s))
        out = np.empty(h.size)
        c = self.corrector
        it_set = WobIteration(float(c.initial_wob_n), 1.0, 1.0, int(c.max_iter), float(c.block_weight_n), 0.0)
        _correct_batch(h, mu_a, it_set, self._arrays, out)
        return out

    def __repr__(self) -> str:
        return f"WobIndicator(μ={self.friction_factor:.3g}, pipe r={self.pipe_radius_m:.4g} m)"
