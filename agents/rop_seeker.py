"""Drill-off / step-test ROP seeker: perturb WOB or RPM, keep the step if the *estimated* ROP rose (hill climbing).

This is the automated form of the driller's step test ("drill-off test" in the wide sense used on rigs: change one
parameter, wait for the response, keep it if the footage rate improved), a perturb-and-observe hill climber:

1. measure the mean estimated ROP J₀ at the operating point x = (WOB, RPM) over ``measure_steps`` after
   ``settle_steps`` (the autodriller's and the Kalman filter's response time, ≈ 5–10 s here);
2. step one axis (alternating WOB and RPM) by ± its step in that axis's current direction and measure J₁ the same
   way;
3. keep the step if J₁ > (1 + ``rel_tol``) J₀ (and carry on in that direction with J₀ ← J₁), otherwise go back and
   reverse that axis's direction.

:class:`~agents.base.DrillerGuards` sit on top: stick-slip (surface-torque fluctuation) or high torque back WOB
off and raise RPM at once and restart the measurement; WOB is not raised beyond what the autodriller delivers.

References: Dupriest, F.E., Koederitz, W.L. (2005) "Maximizing drill rates with real-time surveillance of
mechanical specific energy", SPE/IADC 92194 (step / drill-off tests to find the founder point); Bourgoyne, A.T. et
al. (1986) *Applied Drilling Engineering*, SPE Textbook Series 2, ch. 5 (drill-off tests).
"""

from __future__ import annotations

import numpy as np

from agents.base import I_ROP, DrillerGuards, StepTestAgent, apply_guards
from drill_env.envs.config import DrillingEnvConfig


class RopSeekerAgent(StepTestAgent):
    """Hill climbing on the estimated ROP by one-parameter step tests (see the module docstring).

    Args:
        start_wob_kn: WOB at the start of every episode. # [kN]
        start_rpm: RPM at the start. # [rpm]
        wob_step_kn: WOB test step; None: 2/3 of the guards' tracking margin, read from the config (8 kN on the
            lumped string, 26 kN in the deviated well). # [kN]
        rpm_step: RPM test step. # [rpm]
        settle_steps: control steps ignored after a change.
        measure_steps: control steps averaged for one ROP value.
        rel_tol: relative ROP gain needed to keep a step. # [-]
        max_rpm: highest RPM the seeker tries (bit wear grows fast with cutter speed). # [rpm]
        guards: the driller's stick-slip / torque / tracking reflexes (thresholds left None read from the config).
        config: env config (setpoint ranges, the torque limits and the string's wall friction of the guards).
    """

    name = "rop_seeker"
    reference = "step (drill-off) tests, hill climbing; Dupriest & Koederitz (2005) SPE 92194"

    def __init__(
        self, start_wob_kn: float = 60.0, start_rpm: float = 120.0, wob_step_kn: float | None = None,
        rpm_step: float = 10.0, settle_steps: int = 8, measure_steps: int = 8, rel_tol: float = 0.01, max_rpm: float = 180.0,
        guards: DrillerGuards | None = None, config: DrillingEnvConfig | None = None,
    ) -> None:  # fmt: skip
        super().__init__(start_wob_kn, start_rpm, wob_step_kn, rpm_step, settle_steps, measure_steps, max_rpm,
                         guards, config)  # fmt: skip
        self.rel_tol = float(rel_tol)

    def _new_state(self, n: int) -> dict[str, np.ndarray]:
        return {
            "x": np.tile([self.start_wob_kn * 1e3, self.start_rpm], (n, 1)),  # operating point [N], [rpm]
            "testing": np.zeros(n, dtype=bool),  # False: measuring J0 at x; True: measuring J1 at x + step
            "k": np.zeros(n, dtype=np.int64),  # steps into the current measurement
            "acc": np.zeros(n),
            "j0": np.zeros(n),
            "axis": np.zeros(n, dtype=np.int64),
            "dir": np.ones((n, 2)),
            "cooldown": np.zeros(n, dtype=np.int64),
        }

    def _setpoints(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = self.state
        n = obs.shape[0]
        x = s["x"]
        rows = np.arange(n)
        step = np.array([self.wob_step_kn * 1e3, self.rpm_step])
        # accumulate this step's ROP into the running measurement (after the settling window)
        done = self._measure(obs, {"acc": lambda o: o[:, I_ROP]})
        if done.any():
            j = s["acc"] / self.measure_steps
            base = done & ~s["testing"]
            s["j0"][base] = j[base]
            test = done & s["testing"]
            keep = test & (j > (1.0 + self.rel_tol) * s["j0"])
            ax = s["axis"]
            x[rows[keep], ax[keep]] += s["dir"][rows[keep], ax[keep]] * step[ax[keep]]
            s["j0"][keep] = j[keep]
            rej = test & ~keep
            s["dir"][rows[rej], ax[rej]] *= -1.0
            ax[test] = 1 - ax[test]
            s["testing"][done] = True
            self._restart_window(done, ("acc",))
        # command: the operating point, plus the test step while testing
        cmd = x.copy()
        t = s["testing"]
        ax = s["axis"]
        cmd[rows[t], ax[t]] += s["dir"][rows[t], ax[t]] * step[ax[t]]
        wob, rpm = self._clip_wob(cmd[:, 0]), self._clip_rpm(cmd[:, 1], self.max_rpm)
        fired = apply_guards(self.guards, obs, wob, rpm, s["cooldown"], self.max_rpm)
        if fired.any():  # back off the operating point itself and measure afresh
            x[fired, 0], x[fired, 1] = wob[fired], rpm[fired]
            s["dir"][fired, 0] = -1.0
            s["dir"][fired, 1] = 1.0
            s["testing"][fired] = False
            self._restart_window(fired, ("acc",))
        # the tracking cap also limits the operating point
        x[:, 0] = np.minimum(x[:, 0], np.where(t & (ax == 0), np.inf, wob))
        x[:, 0] = self._clip_wob(x[:, 0])
        x[:, 1] = self._clip_rpm(x[:, 1], self.max_rpm)
        return wob, rpm

    def __repr__(self) -> str:
        return (
            f"RopSeekerAgent(start=({self.start_wob_kn:g} kN, {self.start_rpm:g} rpm), "
            f"steps=({self.wob_step_kn:g} kN, {self.rpm_step:g} rpm), settle={self.settle_steps}, "
            f"measure={self.measure_steps})"
        )
