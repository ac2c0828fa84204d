"""Observer measurements from a drilling log: the paper's y = [MD̃, ΔL_dyn] (eqs. 22, 35) for replay.

* :func:`measured_depth`: the measured bit depth, from the bit-depth channel or, when the log has only block
  position, rebuilt from block travel while the string is out of the slips (hook load above block weight +
  margin, else the activity codes), relative to the first sample.
* :func:`dynamic_elongation`: y2 = ΔL_dyn = −(W − W_ref)·L/(E·A) (eq. 22 with the fluctuating bit force only,
  :func:`drill_env.physics.depth.dynamic_elongation_c`, the compiled eq. 22 also behind
  ``dynamic_elongation_from_force``, here with a per-sample compliance) on the on-bottom segments, with W
  the WOB channel (or −hook load), W_ref its causal running mean over a window within the segment, L the bit
  depth and E·A of 5" drill pipe by default; 0 elsewhere. ``mode="zero"`` is the pseudo-measurement "no
  dynamic elongation", ``"nan"`` leaves y2 missing (the paper's model is then not observable: y1 alone sees
  ROP + β_d).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from drill_env.io.log import DrillingLog
from drill_env.io.rigstate import RigState, RigStateRules, Segment, slips_threshold
from drill_env.physics.depth import dynamic_elongation_c

__all__ = ["DYN_MODES", "depth_spikes", "dynamic_elongation", "measured_depth", "pipe_ea_n"]

DYN_MODES = ("auto", "wob", "hookload", "zero", "nan")


def pipe_ea_n() -> float:
    """E·A_s of 5" × 4.25" drill pipe (paper Table 1 areas, E = 2.0e11 Pa). # [N]"""
    from drill_env.params.geometry import pipe_5in_4p25in

    p = pipe_5in_4p25in(1.0)
    return float(p.youngs_modulus_pa * p.steel_area_m2)


def _slips_mask(log: DrillingLog, states: np.ndarray, rules: RigStateRules) -> tuple[np.ndarray, str]:
    thr, _ = slips_threshold(log, rules)
    if np.isfinite(thr):
        with np.errstate(invalid="ignore"):
            return log["hookload"] < thr, f"hook load < {thr:.0f} N"
    return states == RigState.IN_SLIPS, "rig state IN_SLIPS"


def _why_unusable(log: DrillingLog, name: str) -> str:
    """``"absent"`` or what the reader found in a channel that has no finite value (from its quality report)."""
    if log.get(name) is None:
        why = log.quality.rejected.get(name)
        return f"{name} absent" + (f" ({why})" if why else "")
    q = log.quality.channels.get(name)
    if q is None:
        return f"{name} has no finite value"
    parts = [
        f"{k} {v}"
        for k, v in (
            ("null markers", q.n_null_marker),
            ("empty", q.n_empty),
            ("not a number", q.n_unparseable),
            ("non-finite", q.n_nonfinite),
            ("out of range", q.n_out_of_range),
        )
        if v
    ]
    return f"{name} (column {q.source!r}, unit {q.source_unit!r}) has no finite value of {q.n_total}" + (
        f": {', '.join(parts)}" if parts else ""
    )


def measured_depth(
    log: DrillingLog, states: np.ndarray, rules: RigStateRules
) -> tuple[np.ndarray, str, bool, list[str]]:
    """Measured bit depth per sample: ``(md_m, source, absolute, notes)``; NaN where not measured.

    Bit depth when the log has it; else the bit depth rebuilt from block position (the bit moves by −Δblock
    between two samples both out of the slips), relative to the first sample (``absolute`` False).

    Raises:
        ValueError: the log has neither bit depth nor block position.
    """
    bd = log.get("bit_depth")
    if bd is not None and np.any(np.isfinite(bd)):
        return np.asarray(bd, dtype=np.float64), "bit_depth", True, []
    blk = log.get("block_position")
    if blk is None or not np.any(np.isfinite(blk)):
        raise ValueError(
            f"{log.source or 'log'}: replay needs bit_depth or block_position with values: "
            f"{_why_unusable(log, 'bit_depth')}; {_why_unusable(log, 'block_position')} "
            "(check the column, its unit, the null markers and, for decimal commas, [csv] decimal in the mapping)"
        )
    slips, how = _slips_mask(log, states, rules)
    idx = np.flatnonzero(np.isfinite(blk))
    step = -np.diff(blk[idx])
    free = ~slips[idx[1:]] & ~slips[idx[:-1]]
    md = np.full(log.n_samples, np.nan)
    md[idx] = np.concatenate([[0.0], np.cumsum(np.where(free, step, 0.0))])
    note = (
        f"bit depth rebuilt from block position (−Δblock while out of slips: {how}), relative to the first "
        "sample: the log has no absolute depth"
    )
    return md, "block_position", False, [note]


def depth_spikes(md_m: np.ndarray, dt_s: float, max_speed_m_per_s: float, half_width: int = 2) -> np.ndarray:
    """True at depth samples farther than 1 m + 2·v_max·Δt from the median of their 2·half_width + 1 finite
    neighbours (a Hampel test on the finite samples): an in-range spike the observer would turn into ±1e6 m/h."""
    from numpy.lib.stride_tricks import sliding_window_view

    out = np.zeros(md_m.size, bool)
    idx = np.flatnonzero(np.isfinite(md_m))
    if idx.size < 2 * half_width + 1:
        return out
    v = md_m[idx]
    med = np.median(sliding_window_view(np.pad(v, half_width, mode="edge"), 2 * half_width + 1), axis=1)
    out[idx] = np.abs(v - med) > 1.0 + 2.0 * max_speed_m_per_s * dt_s
    return out


def _running_mean(t: np.ndarray, v: np.ndarray, window_s: float) -> np.ndarray:
    """Causal mean of the finite values of ``v`` over ``[t − window_s, t]``."""
    ok = np.isfinite(v)
    cs = np.concatenate([[0.0], np.cumsum(np.where(ok, v, 0.0))])
    cn = np.concatenate([[0], np.cumsum(ok)])
    j = np.searchsorted(t, t - window_s, side="left")
    i = np.arange(t.size) + 1
    n = cn[i] - cn[j]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, (cs[i] - cs[j]) / np.maximum(n, 1), np.nan)


def dynamic_elongation(
    log: DrillingLog,
    md_abs: np.ndarray | None,
    segments: Sequence[Segment],
    mode: str,
    window_s: float,
    ea_n: float,
) -> tuple[np.ndarray, str, int]:
    """y2 = ΔL_dyn per sample (module docstring): eq. 22 on the segments, 0 elsewhere.

    Returns:
        ``(y2, mode_used, n_zero_filled)``: the last counts samples with a depth but no force value, set to 0.
    """
    n = log.n_samples
    wob, hk = log.get("wob"), log.get("hookload")
    has = {
        "wob": wob is not None and np.any(np.isfinite(wob)),
        "hookload": hk is not None and np.any(np.isfinite(hk)),
    }
    if mode not in DYN_MODES:
        raise ValueError(f"dynamic_elongation: mode must be one of {DYN_MODES}, got {mode!r}")
    if mode == "auto":
        mode = next((m for m in ("wob", "hookload") if has[m] and md_abs is not None), "zero")
    if mode == "nan":
        return np.full(n, np.nan), mode, 0
    y2 = np.zeros(n)
    if mode == "zero":
        return y2, mode, 0
    if not has[mode]:
        raise ValueError(f"dyn_elongation={mode!r}: the log has no usable {mode} channel")
    if md_abs is None:
        raise ValueError(
            f"dyn_elongation={mode!r} needs the string length: the log has no absolute bit depth"
        )
    force = np.asarray(wob if mode == "wob" else -np.asarray(hk), dtype=np.float64)  # W ≈ −hook load + const
    for s in segments:
        sl = slice(s.start_index, s.stop_index)
        w = force[sl]
        w_ref = _running_mean(log.time_s[sl], w, window_s)
        # eq. 22, fluctuating part, compliance L/(E·A) per sample (the one implementation, physics.depth)
        y2[sl] = dynamic_elongation_c(w, w_ref, md_abs[sl] / ea_n)
    n_fill = int(np.sum(~np.isfinite(y2) & np.isfinite(md_abs)))
    # a missing force sample (or depth) means "no known fluctuation": W = W_ref, y2 = 0 (counted in the report);
    # leaving y2 missing would make ROP unobservable for that step (module docstring)
    y2[~np.isfinite(y2)] = 0.0
    return y2, mode, n_fill
