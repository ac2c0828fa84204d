"""Perturbation-based extremum seeking on the estimated ROP, with a stick-slip or MSE constraint as a penalty.

The classic sinusoidal-dither scheme of Krstić & Wang (2000), run on both inputs at once with two distinct dither
frequencies (multi-parameter ES, Ariyur & Krstić 2003, ch. 2). In normalised action coordinates θ ∈ [-1, 1]²:

    u(t)   = θ(t) + a ⊙ sin(ω t)                       dither (WOB and RPM at different ω_i)
    J(t)   = ROP̂ / rop_scale − w · penalty(t)          the objective, from observations only
    J_hp   = J − J_lp,   J̇_lp = (J − J_lp) / τ_h        high-pass filter (removes the mean and slow drift)
    ĝ̇_i   = ((2/a_i) J_hp sin(ω_i (t − t_lag)) − ĝ_i) / τ_g   demodulation + low-pass = gradient estimate
    θ̇     = k ĝ                                         gradient ascent

``t_lag`` compensates the plant's response lag (autodriller + Kalman filter, ≈ 5–8 s). The penalty is the
stick-slip indicator (surface-torque fluctuation above ``penalty_threshold``) or, with ``constraint="mse"``, the
relative excess of the Teale MSE over its recent floor (efficiency loss, Dupriest & Koederitz 2005). The
:class:`~agents.base.DrillerGuards` back-off acts on θ on top of that.

References: Krstić, M., Wang, H.-H. (2000) "Stability of extremum seeking feedback for general nonlinear dynamic
systems", Automatica 36(4), 595–601; Ariyur, K.B., Krstić, M. (2003) *Real-Time Optimization by Extremum-Seeking
Control*, Wiley; Teale, R. (1965) "The concept of specific energy in rock drilling", Int. J. Rock Mech. Min. Sci.
2, 57–73.
"""

from __future__ import annotations

import math

import numpy as np

from agents.base import I_ROP, I_TQ_STD, BaselineAgent, DrillerGuards, apply_guards, guards_for, mse_from_obs
from drill_env.envs.config import DrillingEnvConfig
from drill_env.envs.spaces import setpoints_to_action

CONSTRAINTS = ("stick_slip", "mse")


class ExtremumSeekingAgent(BaselineAgent):
    """Two-input sinusoidal extremum seeking on estimated ROP (see the module docstring).

    Args:
        start_wob_kn, start_rpm: θ at the start of every episode. # [kN], [rpm]
        dither_amplitude: a, dither amplitudes of (WOB, RPM) in normalised action units (1 = half the range).
        dither_period_s: dither periods of (WOB, RPM). # [s]
        gain: k, gradient-ascent gain per second in normalised units per unit of J-gradient.
        hpf_time_constant_s: τ_h. # [s]
        gradient_time_constant_s: τ_g. # [s]
        lag_s: t_lag, demodulation phase lag. # [s]
        rop_scale_m_per_h: J scale. # [m/h]
        constraint: ``"stick_slip"`` or ``"mse"``.
        penalty_weight: w.
        penalty_threshold: stick-slip: surface-torque std [kN·m] above which the penalty grows (None: half the
            guards' stick-slip threshold, read from the config: 0.5 kN·m on the lumped string, 2.7 kN·m in the
            deviated well); mse: relative MSE excess over its floor (None: 0.5).
        mse_floor_time_constant_s: rate at which the MSE floor forgets (it follows a falling MSE at once). # [s]
        max_rpm: highest RPM θ may reach. # [rpm]
        guards: the driller's reflexes (stick-slip / torque back-off, autodriller tracking; thresholds left None
            read from the config).
        config: env config (setpoint ranges, control period).
    """

    name = "extremum_seeking"
    reference = "sinusoidal extremum seeking, Krstić & Wang (2000); stick-slip / MSE (Teale 1965) penalty"

    def __init__(
        self,
        start_wob_kn: float = 60.0,
        start_rpm: float = 120.0,
        dither_amplitude: tuple[float, float] = (0.08, 0.08),
        dither_period_s: tuple[float, float] = (40.0, 28.0),
        gain: float = 0.01,
        hpf_time_constant_s: float = 30.0,
        gradient_time_constant_s: float = 40.0,
        lag_s: float = 6.0,
        rop_scale_m_per_h: float = 50.0,
        constraint: str = "stick_slip",
        penalty_weight: float = 2.0,
        penalty_threshold: float | None = None,
        mse_floor_time_constant_s: float = 120.0,
        max_rpm: float = 180.0,
        guards: DrillerGuards | None = None,
        config: DrillingEnvConfig | None = None,
    ) -> None:
        super().__init__(config)
        if constraint not in CONSTRAINTS:
            raise ValueError(f"constraint must be one of {CONSTRAINTS}, got {constraint!r}")
        if min(dither_period_s) <= 0 or min(dither_amplitude) <= 0:
            raise ValueError("dither periods and amplitudes must be > 0")
        self.start_wob_kn, self.start_rpm = float(start_wob_kn), float(start_rpm)
        self.a = np.asarray(dither_amplitude, dtype=np.float64)
        self.omega = 2.0 * math.pi / np.asarray(dither_period_s, dtype=np.float64)
        self.gain = float(gain)
        self.tau_h, self.tau_g = float(hpf_time_constant_s), float(gradient_time_constant_s)
        self.lag_s = float(lag_s)
        self.rop_scale = float(rop_scale_m_per_h)
        self.constraint = constraint
        self.guards = guards_for(guards, self.config)  # thresholds left None read from the config
        # None: the guard's threshold / 2 (1.0 / 2 is exactly 0.5, the former default)
        if penalty_threshold is None:
            ss = float(self.guards.stick_slip_std_knm)  # type: ignore[arg-type]
            penalty_threshold = ss / 2.0 if constraint == "stick_slip" else 0.5
        self.penalty_weight, self.penalty_threshold = float(penalty_weight), float(penalty_threshold)
        self.tau_mse = float(mse_floor_time_constant_s)
        self.max_rpm = float(max_rpm)
        self.dt = float(self.config.control_period_s)
        self._theta_max_rpm = float(setpoints_to_action(self.wob_range_n[0], self.max_rpm, self.config)[1])

    def _new_state(self, n: int) -> dict[str, np.ndarray]:
        th0 = setpoints_to_action(self.start_wob_kn * 1e3, self.start_rpm, self.config).astype(np.float64)
        return {
            "theta": np.tile(th0, (n, 1)),
            "t": np.zeros(n),
            "j_lp": np.full(n, np.nan),
            "grad": np.zeros((n, 2)),
            "mse_floor": np.full(n, np.nan),
            "cooldown": np.zeros(n, dtype=np.int64),
        }

    def objective(self, obs: np.ndarray, mse_floor: np.ndarray) -> np.ndarray:
        """J from observations (n, 12); updates ``mse_floor`` in place in ``"mse"`` mode."""
        j = obs[:, I_ROP] / self.rop_scale
        if self.constraint == "stick_slip":
            pen = np.maximum(obs[:, I_TQ_STD] - self.penalty_threshold, 0.0) / self.penalty_threshold
        else:
            mse = mse_from_obs(obs)
            new = ~np.isfinite(mse_floor)
            mse_floor[new] = mse[new]
            rise = self.dt / self.tau_mse
            mse_floor[:] = np.minimum(mse, mse_floor * (1.0 + rise))
            pen = np.maximum(mse / mse_floor - 1.0 - self.penalty_threshold, 0.0)
        return j - self.penalty_weight * np.minimum(pen, 10.0)

    def _setpoints(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = self.state
        dt = self.dt
        t = s["t"]
        j = self.objective(obs, s["mse_floor"])
        first = ~np.isfinite(s["j_lp"])
        s["j_lp"][first] = j[first]
        s["j_lp"] += (dt / self.tau_h) * (j - s["j_lp"])
        j_hp = j - s["j_lp"]
        demod = (
            (2.0 / self.a)[None, :] * j_hp[:, None] * np.sin(self.omega[None, :] * (t[:, None] - self.lag_s))
        )
        s["grad"] += (dt / self.tau_g) * (demod - s["grad"])
        th = s["theta"]
        th += (
            self.gain * dt * s["grad"] * (t[:, None] > self.tau_h)
        )  # start ascending once the filters settled
        th[:, 0] = np.clip(th[:, 0], -1.0, 1.0)
        th[:, 1] = np.clip(th[:, 1], -1.0, self._theta_max_rpm)
        t += dt
        u = th + self.a[None, :] * np.sin(self.omega[None, :] * t[:, None])
        (w_lo, w_hi), (r_lo, r_hi) = self.wob_range_n, self.rpm_range
        wob = w_lo + 0.5 * (np.clip(u[:, 0], -1, 1) + 1.0) * (w_hi - w_lo)
        rpm = r_lo + 0.5 * (np.clip(u[:, 1], -1, 1) + 1.0) * (r_hi - r_lo)
        wob_th = w_lo + 0.5 * (th[:, 0] + 1.0) * (w_hi - w_lo)
        rpm_th = r_lo + 0.5 * (th[:, 1] + 1.0) * (r_hi - r_lo)
        wob_g, rpm_g = wob_th.copy(), rpm_th.copy()
        fired = apply_guards(self.guards, obs, wob_g, rpm_g, s["cooldown"], self.max_rpm)
        # guards move θ itself (back-off and the tracking cap); the dither rides on top
        moved = fired | (wob_g != wob_th) | (rpm_g != rpm_th)
        if moved.any():
            back = setpoints_to_action(wob_g, rpm_g, self.config).astype(np.float64)
            th[moved] = back[moved]
            s["grad"][fired] = 0.0
            wob = np.where(moved, wob + (wob_g - wob_th), wob)
            rpm = np.where(moved, rpm + (rpm_g - rpm_th), rpm)
        return wob, rpm

    def __repr__(self) -> str:
        return (
            f"ExtremumSeekingAgent(constraint={self.constraint!r}, gain={self.gain:g}, a={self.a.tolist()})"
        )
