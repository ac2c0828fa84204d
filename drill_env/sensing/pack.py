"""The sensor kernel's parameter records from a :class:`~drill_env.sensing.config.SensorConfig`: one
:data:`~drill_env.sensing._kernel.CHANNEL_PARAM_DTYPE` record per channel, per reading of that channel."""

from __future__ import annotations

import math

import numpy as np

from drill_env.sensing._kernel import CHANNEL_PARAM_DTYPE
from drill_env.sensing.config import SensorConfig


def start_prob(prob_per_s: float, duration_s: float) -> float:
    """Probability that an event with probability ``prob_per_s`` per second occurs within ``duration_s``."""
    if prob_per_s <= 0.0:
        return 0.0
    if prob_per_s >= 1.0:
        return 1.0
    return -math.expm1(duration_s * math.log1p(-prob_per_s))


def log_continue(mean_s: float, dt_s: float) -> float:
    """log(1 − q), q = Δt/mean: per-sample end probability of a geometric gap of mean length ``mean_s``."""
    if mean_s <= dt_s:
        return 0.0  # one-sample gaps
    return math.log1p(-dt_s / mean_s)


def pack_channel_params(config: SensorConfig) -> np.ndarray:
    """The (C,) :data:`~drill_env.sensing._kernel.CHANNEL_PARAM_DTYPE` records of a configuration."""
    dt = config.sample_period_s
    logger = start_prob(config.logger_gap_prob_per_s, dt) > 0.0
    chp = np.zeros(config.n_channels, CHANNEL_PARAM_DTYPE)
    for c, spec in enumerate(config.channels):
        p = chp[c]
        per = config.period_samples(spec)
        n_knot = config.knot_samples(spec)
        p["noise"], p["bias"] = spec.noise_std, spec.bias
        p["drift"] = spec.drift_std_per_sqrt_s * math.sqrt(n_knot * dt)  # per knot
        p["quantum"], p["p_drop"], p["p_hold"] = spec.quantum, spec.dropout_prob, spec.hold_prob
        p["p_start"] = start_prob(spec.burst_prob_per_s, per * dt)
        p["log_cont"] = log_continue(spec.burst_mean_s, dt)
        p["lower"], p["upper"], p["hyst"] = spec.lower, spec.upper, spec.hysteresis
        p["delay"], p["period"], p["knot"] = config.delay_samples(spec), per, n_knot
        p["hold_between"] = spec.between_updates == "hold"
        p["has_noise"] = spec.noise_std > 0.0
        p["has_drift"] = spec.drift_std_per_sqrt_s > 0.0
        p["has_event"] = p["p_start"] > 0.0 or spec.dropout_prob > 0.0 or spec.hold_prob > 0.0
        p["surface"] = c < config.n_surface
        # white noise, bias, quantisation and clip only: the kernel's fast path (unless the logger gap applies)
        fast = (
            per == 1 and p["delay"] == 0 and spec.hysteresis == 0.0 and not p["has_drift"] and not p["has_event"]
        )  # fmt: skip
        p["general"] = not fast or (p["surface"] and logger)
    return chp
