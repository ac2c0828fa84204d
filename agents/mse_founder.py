"""MSE surveillance and founder-point control (Dupriest & Koederitz 2005).

The mechanical specific energy (Teale 1965) is the energy spent per volume of rock removed. While the bit is
efficient, ROP grows in proportion to WOB and MSE stays flat (close to the rock strength); past the *founder point*
extra WOB is no longer turned into cutting (vibration, bit balling, bottom-hole balling, or here: stick-slip, bounce
and the wear flat) and MSE rises. The driller's practice this controller automates, one step every
``settle_steps + measure_steps`` control steps:

1. step WOB up by ``wob_step_kn`` while the window-mean MSE stays within ``(1 + mse_tol)`` of the value before the
   step (efficient: keep pushing toward the founder point);
2. when MSE rose by more than that after a WOB step, the founder point was passed: step back and raise RPM by
   ``rpm_step`` (a higher RPM moves the founder point up and cures torsional dysfunction), hold there for
   ``hold_windows`` windows, then resume;
3. when MSE rose without a WOB step (a harder layer, or a dysfunction, which the guards react to), the MSE
   reference is re-measured; backing WOB off there would raise MSE further (below the threshold WOB, MSE grows
   as WOB falls) and spiral down.

MSE is computed from surface data and the *estimated* ROP (:func:`~agents.base.mse_from_obs`), as on a rig. The
:class:`~agents.base.DrillerGuards` reflexes (stick-slip, torque, autodriller tracking) act on top.

References: Dupriest, F.E., Koederitz, W.L. (2005) "Maximizing drill rates with real-time surveillance of
mechanical specific energy", SPE/IADC 92194; Teale, R. (1965) Int. J. Rock Mech. Min. Sci. 2, 57–73.
"""

from __future__ import annotations

import numpy as np

from agents.base import I_ROP, DrillerGuards, StepTestAgent, apply_guards, mse_from_obs
from drill_env.envs.config import DrillingEnvConfig


class MseFounderAgent(StepTestAgent):
    """WOB stepping to the founder point detected by a rise of MSE (see the module docstring).

    Args:
        start_wob_kn, start_rpm: setpoints at the start of every episode. # [kN], [rpm]
        wob_step_kn: WOB step. # [kN]
        rpm_step: RPM raise at a founder. # [rpm]
        settle_steps, measure_steps: steps ignored after a change, steps averaged.
        mse_tol: relative MSE rise that marks the founder point. # [-]
        hold_windows: measurement windows spent just below a founder point before stepping WOB up again.
        max_rpm: highest RPM used. # [rpm]
        bit_radius_m: for the bit area in MSE (None: the config's bit radius). # [m]
        guards: the driller's reflexes.
        config: env config (setpoint ranges).
    """

    name = "mse_founder"
    reference = "MSE surveillance / founder point, Dupriest & Koederitz (2005) SPE 92194; MSE of Teale (1965)"

    def __init__(
        self, start_wob_kn: float = 60.0, start_rpm: float = 120.0, wob_step_kn: float = 8.0, rpm_step: float = 10.0,
        settle_steps: int = 8, measure_steps: int = 8, mse_tol: float = 0.08, hold_windows: int = 3,
        max_rpm: float = 180.0, bit_radius_m: float | None = None, guards: DrillerGuards | None = None,
        config: DrillingEnvConfig | None = None,
    ) -> None:  # fmt: skip
        super().__init__(start_wob_kn, start_rpm, wob_step_kn, rpm_step, settle_steps, measure_steps, max_rpm,
                         guards, config)  # fmt: skip
        self.mse_tol = float(mse_tol)
        self.hold_windows = int(hold_windows)
        self.bit_radius_m = float(self.config.model.bit.radius_m if bit_radius_m is None else bit_radius_m)

    def _new_state(self, n: int) -> dict[str, np.ndarray]:
        return {
            "wob": np.full(n, self.start_wob_kn * 1e3),
            "rpm": np.full(n, self.start_rpm),
            "k": np.zeros(n, dtype=np.int64),
            "acc_mse": np.zeros(n),
            "acc_rop": np.zeros(n),
            "mse_ref": np.full(n, np.nan),  # window MSE before the last change
            "stepped": np.zeros(n, dtype=bool),  # the last change was a WOB step up
            "hold": np.zeros(n, dtype=np.int64),  # windows left to hold below a founder point
            "cooldown": np.zeros(n, dtype=np.int64),
        }

    def _setpoints(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = self.state
        # log-mean of MSE over the window (robust to the huge values of a momentarily stalled bit)
        done = self._measure(obs, {
            "acc_mse": lambda o: np.log(mse_from_obs(o, self.bit_radius_m)), "acc_rop": lambda o: o[:, I_ROP],
        })  # fmt: skip
        if done.any():
            mse = np.exp(s["acc_mse"] / self.measure_steps)
            ref = s["mse_ref"]
            have = done & np.isfinite(ref)
            rose = have & (mse > (1.0 + self.mse_tol) * ref)
            founder = rose & s["stepped"]
            step_wob, step_rpm = self.wob_step_kn * 1e3, self.rpm_step
            # founder point passed: back off one WOB step, raise RPM, hold there for a few windows
            s["wob"][founder] -= step_wob
            s["rpm"][founder] += step_rpm
            # MSE rose without a WOB step: harder rock (or a dysfunction, which the guards handle): re-reference
            s["hold"][founder] = self.hold_windows
            # efficient: push toward the founder point
            push = done & ~rose
            up = push & (s["hold"] == 0)
            s["hold"][push] = np.maximum(s["hold"][push] - 1, 0)
            s["wob"][up] += step_wob
            s["stepped"][done] = up[done]
            s["mse_ref"][done] = mse[done]
            self._restart_window(done, ("acc_mse", "acc_rop"))
        wob, rpm = self._clip_wob(s["wob"]), self._clip_rpm(s["rpm"], self.max_rpm)
        fired = apply_guards(self.guards, obs, wob, rpm, s["cooldown"], self.max_rpm)
        if fired.any():
            s["mse_ref"][fired] = np.nan
            s["stepped"][fired] = False
            self._restart_window(fired, ("acc_mse", "acc_rop"))
        s["wob"][:] = self._clip_wob(wob)
        s["rpm"][:] = self._clip_rpm(rpm, self.max_rpm)
        return wob, rpm

    def __repr__(self) -> str:
        return (
            f"MseFounderAgent(start=({self.start_wob_kn:g} kN, {self.start_rpm:g} rpm), "
            f"steps=({self.wob_step_kn:g} kN, {self.rpm_step:g} rpm), mse_tol={self.mse_tol:g})"
        )
