"""A model-based ROP observer: the bit's drilling-response law with its parameters identified on line.

In steady cutting the RGD bit law (docs/physics.md §B, (ii): W = ζ ε a d + σ a l, d = 2π V / Ω) gives the ROP from
the weight on bit W and the bit speed Ω:

    V = Ω (W − W_f) / (2π ζ ε a),        W_f = σ a l,

which is linear in two unknown parameters of the formation and the bit (the intrinsic specific energy ε, the
wear-flat force W_f) once written on the regressors u₁ = W Ω / (W_s Ω_s) and u₂ = Ω / Ω_s (scales W_s = 100 kN,
Ω_s = 100 rpm, so that θ is in m/s):

    V = θ₁ u₁ + θ₂ u₂,        θ₁ = W_s Ω_s / (2π ζ ε a),   θ₂ = −θ₁ W_f / W_s.

:class:`ResponseRLS` (registry ``response_rls``) estimates x = [Δz_bit, θ₁, θ₂] with a Kalman filter whose model
is that law: the corrected depth of eq. 24 advances by V Δt and the parameters are random walks,

    Δz_bit(k+1) = Δz_bit(k) + Δt (θ₁ u₁(k) + θ₂ u₂(k)),   θ(k+1) = θ(k) + w,   w ~ N(0, q_θ Δt I),
    y(k) = y₁ + y₂ = MD̃ + ΔL_dyn = Δz_bit(k) + v,         v ~ N(0, r₁ + r₂)  (eqs. 24, 35),

i.e. recursive least squares on (θ₁, θ₂) with a forgetting set by q_θ, driven by the depth the rig measures.
The ROP estimate is the law at the current WOB and RPM, θ₁ u₁ + θ₂ u₂: it follows a setpoint change at once
(no differentiation lag), and the filter corrects the parameters when the formation changes. It reads the rig's
corrected WOB and the top-drive speed from ``self.measurement`` (``wob_kn``, ``rpm``: ``requires``), holding the
last value through a missing reading; bound to a source without them it is refused at bind time. Off bottom (WOB
below ``min_wob_kn``) the law does not hold: the ROP is 0 and the parameters are not updated.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from drill_env.estimation.observers.base import Observer, check_real

__all__ = ["ResponseRLS"]

WOB_SCALE_KN = 100.0  # [kN] W_s
RPM_SCALE = 100.0  # [rpm] Ω_s


class ResponseRLS(Observer):
    """The drilling-response law V = θ₁ W Ω + θ₂ Ω with θ identified by a Kalman filter on the corrected depth.

    Args:
        dt_s: sample period [s].
        q_theta: random-walk intensity of each parameter θ [(m/s)²/s]: how fast the filter forgets.
        theta_std0: initial standard deviation of θ [m/s].
        r_m2: variance of the corrected depth y₁ + y₂ [m²]. The defaults of ``q_theta`` and ``r_m2`` were chosen on
            env seeds 1000–1001 (disjoint from every benchmark's) under ``constant_best`` in ``rig_1hz``,
            ``telemetry`` and ``heave``: r far above the paper's r₁ + r₂ (1.1e-3 m²) trusts the law over the
            depth, which pays under heave and costs in the 1 Hz and telemetry scenarios.
        min_wob_kn: below this WOB the bit is taken off bottom (ROP 0, no parameter update) [kN].
        track_nis: compute the NIS of every update.
    """

    name = "response_rls"
    description = (
        "drilling-response law V = θ₁WΩ + θ₂Ω (RGD bit law), θ by RLS/KF on corrected depth; reads WOB, RPM"
    )
    state_fields = (
        "rop_m_per_s",
        "dz_bit_m",
        "theta1_m_per_s",
        "theta2_m_per_s",
    )  # x (ROP first); _x holds the last 3
    requires: ClassVar[tuple[str, ...]] = ("wob_kn", "rpm")

    def __init__(
        self,
        dt_s: float,
        *,
        q_theta: float = 2e-6,
        theta_std0: float = 0.05,
        r_m2: float = 0.1,
        min_wob_kn: float = 5.0,
        track_nis: bool = False,
    ) -> None:
        super().__init__(dt_s, track_nis=track_nis)
        o = self.owner
        self.q_theta = check_real(o, "q_theta", q_theta, 0.0, 1.0, unit="(m/s)²/s")
        self.theta_std0 = check_real(o, "theta_std0", theta_std0, 0.0, 10.0, lo_open=True, unit="m/s")
        self.r_m2 = check_real(o, "r_m2", r_m2, 0.0, 1.0, lo_open=True, unit="m²")
        self.min_wob_kn = check_real(o, "min_wob_kn", min_wob_kn, 0.0, 1000.0, unit="kN")
        self._x0 = np.zeros(3)
        self._P0 = np.diag([1e-6, self.theta_std0**2, self.theta_std0**2])
        self.reset()

    def start(self) -> None:
        self._u = np.zeros(3)  # [0, u1, u2]: the regressors of the current sample
        self._wob_kn = math.nan
        self._rpm = math.nan
        self._started = False

    # -- the regressors from the measurement ---------------------------------------------------------------
    def _regressors(self) -> None:
        m = self.measurement
        w, n = float(m["wob_kn"]), float(m["rpm"])
        if w == w:
            self._wob_kn = w
        if n == n:
            self._rpm = n
        w, n = self._wob_kn, self._rpm
        on = w == w and n == n and w >= self.min_wob_kn
        self._u[1] = w / WOB_SCALE_KN * n / RPM_SCALE if on else 0.0
        self._u[2] = n / RPM_SCALE if on else 0.0

    def predict(self) -> None:
        self._regressors()
        dt = self.dt_s
        x, P, u = self._x, self._P, self._u
        assert P is not None
        x[0] += dt * (u[1] * x[1] + u[2] * x[2])
        # F = [[1, dt u1, dt u2], [0, 1, 0], [0, 0, 1]]: P <- F P F' + Q
        g = dt * u[1:]
        row = P[0, 1:] + P[1:, 1:] @ g
        P[0, 0] += 2.0 * float(P[0, 1:] @ g) + float(g @ P[1:, 1:] @ g)
        P[0, 1:] = row
        P[1:, 0] = row
        q = self.q_theta * dt
        P[1, 1] += q
        P[2, 2] += q

    def update(self, y: np.ndarray, ok: np.ndarray) -> None:
        if not ok[0]:
            return  # no depth: the prediction stands
        z = float(y[0]) + (float(y[1]) if ok[1] else 0.0)
        x, P = self._x, self._P
        assert P is not None
        if not self._started:  # the first sample sets the depth origin
            x[0] = z
            self._started = True
            return
        s = P[0, 0] + self.r_m2
        e = z - x[0]
        if self.track_nis:
            self.nis, self.nis_dof = e * e / s, 1
        k = P[:, 0] / s
        if self._u[1] == 0.0 and self._u[2] == 0.0:
            k[1:] = 0.0  # off bottom: the depth is corrected, the law's parameters are not
        x += k * e
        P -= np.outer(k, P[0, :])
        P[:] = 0.5 * (P + P.T)

    # -- the interface --------------------------------------------------------------------------------------
    @property
    def rop_m_per_s(self) -> float:
        """The law at the current WOB and RPM: θ₁ u₁ + θ₂ u₂ (0 off bottom) [m/s]."""
        x, u = self._x, self._u
        return max(float(u[1] * x[1] + u[2] * x[2]), 0.0)

    @property
    def dz_bit_m(self) -> float:
        return float(self._x[0])

    @property
    def x(self) -> np.ndarray:
        """[ROP, Δz_bit, θ₁, θ₂]: the ROP first, as every consumer expects."""
        return np.array([self.rop_m_per_s, *self._x])

    @property
    def P(self) -> np.ndarray | None:
        """Covariance of [ROP, Δz_bit, θ₁, θ₂] (the ROP's from the law's linearisation at the current u)."""
        P = self._P
        if P is None:
            return None
        J = np.zeros((4, 3))
        J[0, 1:] = self._u[1:]
        J[1:, :] = np.eye(3)
        return J @ P @ J.T
