"""Statistics of the sensed samples over one control step (NaN = missing sample), compiled for the env step."""

from __future__ import annotations

import math

import numba as nb


@nb.njit(cache=True, inline="always")
def mean_or_hold(samples, ch, held):
    """Mean of channel ``ch`` of ``samples`` (S, C) over its valid samples; ``held`` when every sample is missing
    (the value shown through a full outage)."""
    total, n = 0.0, 0
    for k in range(samples.shape[0]):
        v = samples[k, ch]
        if v == v:
            total += v
            n += 1
    return total / n if n > 0 else held


@nb.njit(cache=True, inline="always")
def std_about(samples, ch, mean):
    """Standard deviation of the valid samples of channel ``ch`` about ``mean`` (0 with none)."""
    sq, n = 0.0, 0
    for k in range(samples.shape[0]):
        v = samples[k, ch]
        if v == v:
            sq += (v - mean) ** 2
            n += 1
    return math.sqrt(sq / max(n, 1))
