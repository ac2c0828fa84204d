"""Per-channel checks of the quality pass: sample-and-hold runs, suspected unit mistakes, depth consistency."""

from __future__ import annotations

import math

import numpy as np

from drill_env.io import units as _units

__all__ = [
    "TYPICAL_P95_SI",
    "check_unit",
    "depth_units_mismatch",
    "find_holds",
    "hole_depth_decreases",
    "longest_nan_s",
]

_UNIT_CHECK_MIN_SAMPLES = 20

#: Typical band of the 95th percentile of |non-zero values| in SI; outside → suspected unit mistake.
TYPICAL_P95_SI: dict[str, tuple[float, float]] = {
    "hole_depth": (1.0, 2.0e4),
    "bit_depth": (1.0, 2.0e4),
    "block_position": (0.5, 80.0),
    "hookload": (1.0e4, 1.0e7),
    "wob": (2.0e3, 1.0e6),
    "rpm": (0.5, 60.0),
    "torque": (100.0, 2.0e5),
    "rop": (3.0e-5, 0.3),
    "flow_in": (1.0e-3, 0.3),
    "spp": (1.0e5, 1.5e8),
    "hole_diameter": (0.05, 1.2),
    "tvd": (1.0, 2.0e4),
}


def find_holds(values: np.ndarray, min_samples: int) -> list[tuple[int, int]]:
    """Runs ``(start, stop)`` of at least ``min_samples`` identical consecutive finite non-zero values."""
    v = np.asarray(values, dtype=np.float64)
    if v.size < min_samples:
        return []
    with np.errstate(invalid="ignore"):
        same = (v[1:] == v[:-1]) & np.isfinite(v[1:]) & (v[1:] != 0.0)
    padded = np.concatenate([[False], same, [False]]).astype(np.int8)
    d = np.diff(padded)
    starts, stops = np.flatnonzero(d == 1), np.flatnonzero(d == -1)  # indices into `same`
    # a run of k True in `same` starting at j covers samples j .. j+k
    return [(int(a), int(b) + 1) for a, b in zip(starts, stops) if (b - a) + 1 >= min_samples]


def hole_depth_decreases(time_s: np.ndarray, hole_depth_m: np.ndarray, min_drop_m: float = 0.5) -> str:
    """A note when hole depth goes down by more than ``min_drop_m`` between valid samples (a sidetrack or a
    depth reset; hole depth should never decrease), else ``""``. The values are kept as they are."""
    ok = np.flatnonzero(np.isfinite(hole_depth_m))
    if ok.size < 2:
        return ""
    d = np.diff(hole_depth_m[ok])
    drops = np.flatnonzero(d < -min_drop_m)
    if drops.size == 0:
        return ""
    k = drops[np.argmin(d[drops])]
    return (
        f"hole_depth decreases {drops.size} times by more than {min_drop_m:g} m (largest {-d[k]:.1f} m at "
        f"t = {time_s[ok[k + 1]]:.0f} s): a sidetrack or a depth reset? Kept as read"
    )


def depth_units_mismatch(hole_depth_m: np.ndarray, bit_depth_m: np.ndarray) -> str:
    """A warning when hole and bit depth differ by about the ft/m factor (one is in the wrong unit), else ``""``.

    Compares the 95th percentiles: the bit reaches the bottom of the hole at some point of a drilling log, so the
    two agree within a few per cent unless one was read in the wrong unit.
    """
    h, b = hole_depth_m[np.isfinite(hole_depth_m)], bit_depth_m[np.isfinite(bit_depth_m)]
    if h.size < 10 or b.size < 10:
        return ""
    ph, pb = float(np.percentile(h, 95)), float(np.percentile(b, 95))
    if ph <= 0.0 or pb <= 0.0:
        return ""
    r = ph / pb
    ft = 1.0 / 0.3048
    for k, what in (
        (ft, "bit depth in ft read as m, or hole depth"),
        (1.0 / ft, "hole depth in ft read as m, or bit depth"),
    ):
        if abs(r / k - 1.0) < 0.05:
            return (
                f"hole depth and bit depth differ by a factor {r:.3f} (95th percentiles {ph:.1f} m and {pb:.1f} m): "
                f"{what} in m read as ft? Check the units in the mapping"
            )
    return ""


def longest_nan_s(t: np.ndarray, v: np.ndarray) -> float:
    nan = ~np.isfinite(v)
    if not nan.any():
        return 0.0
    d = np.diff(np.concatenate([[0], nan.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    return float(np.max(t[stops - 1] - t[starts]))


def check_unit(channel: str, values_si: np.ndarray, source_unit: str) -> tuple[str, ...]:
    """Suspected unit mistake of a channel, as messages (empty when plausible or too few non-zero values)."""
    band = TYPICAL_P95_SI.get(channel)
    if band is None:
        return ()
    a = np.abs(values_si[np.isfinite(values_si)])
    a = a[a > 0]
    if a.size < _UNIT_CHECK_MIN_SAMPLES:
        return ()
    p95 = float(np.percentile(a, 95))
    lo, hi = band
    si = _units.si_label(channel)
    if lo <= p95 <= hi:
        return ()
    if p95 < lo:
        k = 10.0 ** math.ceil(math.log10(lo / p95))
        hint = f"values look about ×{k:g} too small"
    else:
        k = 10.0 ** math.ceil(math.log10(p95 / hi))
        hint = f"values look about ×{k:g} too large"
    return (
        f"95th percentile of |{channel}| is {p95:.4g} {si}, outside the typical {lo:g}..{hi:g} {si}; "
        f"the source unit {source_unit!r} may be wrong ({hint}). Not rescaled: set `scale` in the mapping "
        "if the unit is indeed wrong.",
    )
