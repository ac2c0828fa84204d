"""Model-free baselines: raw differentiation, moving average, causal Savitzky–Golay, alpha–beta tracker.

All four differentiate a depth signal (:class:`~drill_env.estimation.observers.base.DepthSignal`): the
corrected bit depth Δz_bit ≈ y1 + y2 = MD̃ + ΔL_dyn (eq. 24) by default, or the measured depth y1 alone. Their
state is x = [ROP m/s, depth m]. A missing sample (y1 NaN or y None) is pure prediction: ROP is held and the
depth extrapolated by ROP·Δt. Windows are given in seconds, so that a setting means the same at any rate.
The defaults of the window lengths and of the alpha–beta time constant were tuned on the training seeds of
:mod:`drill_env.observer_bench.tuning` (see :mod:`drill_env.estimation.observers.tuned`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from drill_env.estimation.observers import tuned
from drill_env.estimation.observers.base import DepthSignal, Observer, check_int, check_real

__all__ = ["AlphaBetaTracker", "MovingAverage", "RawDifferentiator", "SavitzkyGolay"]


class _Kinematic(Observer):
    """Shared state [ROP, depth] and depth-signal handling: a subclass writes ``predict()`` (ROP held, depth
    extrapolated) and ``track(z)`` (correct the prediction with a depth sample z).

    Args (shared by every subclass, which takes them as ``**kinematic``):
        dt_s: sample period [s].
        corrected: differentiate y1 + y2 (elongation-corrected) instead of y1 (measured depth).
        track_nis: accepted for the common interface (these observers have no innovation covariance).
    """

    def __init__(self, dt_s: float, *, corrected: bool = True, track_nis: bool = False) -> None:
        super().__init__(dt_s, track_nis=track_nis)
        if not isinstance(corrected, bool):
            raise ValueError(f"{self.owner}.corrected must be a bool, got {corrected!r}")
        self.corrected = corrected
        self._signal = DepthSignal(corrected)

    def start(self) -> None:
        self._signal.reset()

    def update(self, y: np.ndarray, ok: np.ndarray) -> None:
        z = self._signal(y.item(0), y.item(1))  # as Python floats: cheaper arithmetic below
        if z == z:  # no depth sample (y1 missing): the prediction stands
            self.track(z)

    def track(self, z: float) -> None:  # pragma: no cover - every subclass writes it
        raise NotImplementedError(f"{self.owner}.track")


class RawDifferentiator(_Kinematic):
    """ROP = (z_k − z_j)/(t_k − t_j) between the two newest samples (the paper's "raw ROP", Fig. 3).

    Args:
        dt_s: sample period [s].
        **kinematic: ``corrected`` (default True: y1 + y2), ``track_nis``.
    """

    name = "raw_diff_corrected"
    description = "sample-to-sample derivative of corrected depth y1 + y2"
    variants: ClassVar[Mapping[str, str]] = {
        "raw_diff_md": "sample-to-sample derivative of measured depth y1 (static correction only)"
    }
    fixed: ClassVar[Mapping[str, Mapping[str, Any]]] = {
        "raw_diff_md": {"corrected": False},
        "raw_diff_corrected": {"corrected": True},
    }

    def __init__(self, dt_s: float, **kinematic: Any) -> None:
        super().__init__(dt_s, **kinematic)
        self.name = "raw_diff_corrected" if self.corrected else "raw_diff_md"
        self.reset()

    def start(self) -> None:
        super().start()
        self._t = 0.0
        self._t_last = math.nan
        self._z_last = math.nan

    def predict(self) -> None:
        self._t += self.dt_s
        self._x[1] += self._x[0] * self.dt_s

    def track(self, z: float) -> None:
        x = self._x
        if self._t_last == self._t_last:
            x[0] = (z - self._z_last) / (self._t - self._t_last)
        x[1] = z
        self._t_last, self._z_last = self._t, z


class _Window(_Kinematic):
    """Ring buffer of the last ``n`` samples (NaN where missing), readable as one contiguous ordered view."""

    def __init__(self, dt_s: float, window_s: float, n_min: int, **kinematic: Any) -> None:
        super().__init__(dt_s, **kinematic)
        o = self.owner
        self.window_s = check_real(o, "window_s", window_s, 0.0, 3600.0, lo_open=True, unit="s")
        self.n = max(round(self.window_s / self.dt_s) + 1, n_min)
        if self.n > 100_000:
            raise ValueError(f"{o}.window_s / dt_s is too large ({self.n} samples > 100000)")
        # sample times relative to the newest sample, oldest first: τ_i = −(n − 1 − i) Δt
        self._tau = (np.arange(self.n) - (self.n - 1)) * self.dt_s

    def start(self) -> None:
        super().start()
        self._buf = np.full(2 * self.n, np.nan)
        self._i = 0
        self._count = 0

    def predict(self) -> None:
        """A missing sample enters the window; ROP held, depth extrapolated."""
        i = self._i
        self._buf[i] = self._buf[i + self.n] = math.nan
        self._i = (i + 1) % self.n
        self._count += 1
        self._x[1] += self._x[0] * self.dt_s

    def _newest(self, z: float) -> np.ndarray:
        """Write z over the newest (predicted, missing) sample; the ordered window (oldest first) as a view."""
        i = (self._i - 1) % self.n
        self._buf[i] = self._buf[i + self.n] = z
        return self._buf[self._i : self._i + self.n]


class MovingAverage(_Window):
    """Moving average of the raw derivative over ``window_s``: (z_newest − z_oldest)/(t_newest − t_oldest).

    The mean of the sample-to-sample slopes over a window telescopes to the end-point slope, so missing
    samples inside the window change nothing; the estimate is that of the window's mid-point (lag ≈ half the
    window).

    Args:
        dt_s: sample period [s].
        window_s: averaging window [s] (at least two samples).
        **kinematic: ``corrected``, ``track_nis`` (:class:`RawDifferentiator`).
    """

    name = "moving_average"
    description = "moving average of the raw derivative of y1 + y2"

    def __init__(
        self, dt_s: float, *, window_s: float = tuned.MOVING_AVERAGE_WINDOW_S, **kinematic: Any
    ) -> None:
        super().__init__(dt_s, window_s, 2, **kinematic)
        self.reset()

    def track(self, z: float) -> None:
        w = self._newest(z)
        x = self._x
        x[1] = z
        n = self.n
        j = max(0, n - self._count)  # oldest slot written since reset
        if w[j] == w[j]:
            if j < n - 1:
                x[0] = (z - w[j]) / ((n - 1 - j) * self.dt_s)
        else:
            ok = np.flatnonzero(w == w)
            if ok.size >= 2:
                x[0] = (z - w[ok[0]]) / ((n - 1 - ok[0]) * self.dt_s)


class SavitzkyGolay(_Window):
    """Causal Savitzky–Golay differentiator: least-squares polynomial of ``order`` over the last ``window_s``,
    evaluated (value and slope) at the newest sample.

    With a full window the fit is a fixed dot product (precomputed); with missing samples the fit is redone on
    the finite samples with their true times (order reduced when fewer than order + 1 remain).

    Args:
        dt_s: sample period [s].
        window_s: fit window [s] (at least order + 2 samples).
        order: polynomial order, 1–4.
        **kinematic: ``corrected``, ``track_nis`` (:class:`RawDifferentiator`).
    """

    name = "savgol"
    description = "causal Savitzky–Golay slope of y1 + y2"

    def __init__(
        self,
        dt_s: float,
        *,
        window_s: float = tuned.SAVGOL_WINDOW_S,
        order: int = tuned.SAVGOL_ORDER,
        **kinematic: Any,
    ) -> None:
        self.order = check_int(type(self).__name__, "order", order, 1, 4)
        super().__init__(dt_s, window_s, self.order + 2, **kinematic)
        # rows 0 and 1 of pinv(V) with V_ij = τ_i^j give value and slope at τ = 0
        V = np.vander(self._tau, self.order + 1, increasing=True)
        pinv = np.linalg.pinv(V)
        self._c_val = np.ascontiguousarray(pinv[0])
        self._c_der = np.ascontiguousarray(pinv[1])
        self.reset()

    def track(self, z: float) -> None:
        w = self._newest(z)
        x = self._x
        if self._count >= self.n:
            d = float(np.dot(self._c_der, w))
            if d == d:  # full window: the precomputed fit
                x[0] = d
                x[1] = float(np.dot(self._c_val, w))
                return
        ok = w == w
        k = int(ok.sum())
        if k < 2:
            x[1] = z
            return
        deg = min(self.order, k - 1)
        tau = self._tau[ok]
        V = np.vander(tau, deg + 1, increasing=True)
        coef = np.linalg.lstsq(V, w[ok] - z, rcond=None)[0]
        x[0] = float(coef[1])
        x[1] = float(coef[0]) + z


class AlphaBetaTracker(_Kinematic):
    """Alpha–beta tracker on the depth signal: predict z += v Δt; correct z += α r, v += (β/Δt) r.

    By default the gains are the critically damped (fading-memory) pair α = 1 − θ², β = (1 − θ)² with
    θ = exp(−Δt/τ), so the time constant ``tau_s`` means the same at any rate; ``alpha`` and ``beta`` override
    it (stable for 0 < α ≤ 1, 0 < β < 4 − 2α).

    Args:
        dt_s: sample period [s].
        tau_s: memory time constant [s].
        alpha, beta: explicit gains (both or neither).
        **kinematic: ``corrected``, ``track_nis`` (:class:`RawDifferentiator`).
    """

    name = "alpha_beta"
    description = "critically damped alpha–beta tracker on y1 + y2"

    def __init__(
        self,
        dt_s: float,
        *,
        tau_s: float = tuned.ALPHA_BETA_TAU_S,
        alpha: float | None = None,
        beta: float | None = None,
        **kinematic: Any,
    ) -> None:
        super().__init__(dt_s, **kinematic)
        o = self.owner
        self.tau_s = check_real(o, "tau_s", tau_s, 0.0, 3600.0, lo_open=True, unit="s")
        if (alpha is None) != (beta is None):
            raise ValueError(f"{o}.alpha and {o}.beta must be given together (or neither)")
        if alpha is None:
            th = math.exp(-self.dt_s / self.tau_s)
            self.alpha, self.beta = 1.0 - th * th, (1.0 - th) ** 2
        else:
            self.alpha = check_real(o, "alpha", alpha, 0.0, 1.0, lo_open=True)
            self.beta = check_real(o, "beta", beta, 0.0, 4.0 - 2.0 * self.alpha, lo_open=True, hi_open=True)
        self.reset()

    def start(self) -> None:
        super().start()
        self._started = False

    def predict(self) -> None:
        if self._started:
            self._x[1] += self._x[0] * self.dt_s

    def track(self, z: float) -> None:
        x = self._x
        if not self._started:  # the first depth sample starts the track
            x[1] = z
            self._started = True
            return
        r = z - x[1]
        x[1] += self.alpha * r
        x[0] += self.beta / self.dt_s * r
