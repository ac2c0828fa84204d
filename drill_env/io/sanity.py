"""Cross-checks that catch a log read in the wrong units, a frozen log and untrustworthy rig-state codes.

Each check compares two things the log says about the same quantity, so that a mistake in one of them cannot pass
as a result (issue 20's fuzz classes):

* :func:`rop_progress_check`: the log's ROP channel against its depth progress over the drilling samples; a ratio
  near 0.3048 or 3.28 is a depth (or ROP) in feet read as metres, any other ratio outside [0.5, 2] a channel that
  does not measure what the mapping says.
* :func:`frozen_log`: every channel holding one value (a frozen recorder): nothing was drilled, whatever the rules
  make of it.
* :func:`rig_codes_check`: activity codes that call "drilling" what the depths and hook load show is off bottom,
  in slips or tripping.
* :func:`rpm_unit_hint`: an on-bottom rotary speed so low that the column is probably in rad/s.
"""

from __future__ import annotations

import numpy as np

from drill_env.io.log import DrillingLog
from drill_env.units import M_PER_H

__all__ = ["frozen_log", "rig_codes_check", "rop_progress_check", "rpm_unit_hint"]

_FT = 0.3048


def frozen_log(log: DrillingLog) -> str:
    """A reason when every channel of the log holds at most one distinct value (a frozen log), else ``""``."""
    if log.n_samples < 3 or not log.channels:
        return ""
    for name, v in log.channels.items():
        if name == "rig_state":
            continue
        fin = v[np.isfinite(v)]
        if fin.size >= 2 and np.ptp(fin) > 0.0:
            return ""
    held = ", ".join(
        f"{n} {float(v[np.isfinite(v)][0]):.6g}" for n, v in log.channels.items() if np.any(np.isfinite(v))
    )
    return (
        f"frozen log: every channel holds one value over {log.n_samples} samples ({held}); nothing was drilled "
        "(a recorder that stopped updating?)"
    )


def rop_progress_check(
    time_s: np.ndarray, depth_m: np.ndarray, rop_m_per_s: np.ndarray | None, drilling: np.ndarray
) -> tuple[float, str]:
    """The ratio of the log's mean ROP to its depth progress over the drilling runs, and a warning (``""`` when
    plausible). A drilling run is a stretch of consecutive drilling samples; its progress is the depth gained from
    its first to its last sample."""
    if rop_m_per_s is None:
        return float("nan"), ""
    d = np.asarray(depth_m, dtype=np.float64)
    ok = drilling & np.isfinite(d)
    idx = np.flatnonzero(ok)
    if idx.size < 10:
        return float("nan"), ""
    brk = np.flatnonzero(np.diff(idx) > 1)
    starts = np.r_[idx[0], idx[brk + 1]]
    stops = np.r_[idx[brk], idx[-1]]
    dz = dt = 0.0
    for a, b in zip(starts.tolist(), stops.tolist(), strict=True):
        if b > a:
            dz += float(d[b] - d[a])
            dt += float(time_s[b] - time_s[a])
    r = np.asarray(rop_m_per_s)[ok]
    r = r[np.isfinite(r)]
    if dt <= 0.0 or r.size < 10:
        return float("nan"), ""
    prog = dz / dt
    rop = float(np.mean(r))
    if prog <= 0.0:
        if rop > 0.5 / M_PER_H:
            return float("nan"), (
                f"the log's ROP channel reads {rop * M_PER_H:.3g} m/h on bottom but the depth does not progress "
                f"({dz:.2f} m over {dt / 3600:.2f} h of drilling samples): a frozen depth channel, or not drilling"
            )
        return float("nan"), ""
    ratio = rop / prog
    for k, what in ((_FT, "the depth in ft read as m, or the ROP in m/h read as ft/h"),
                    (1.0 / _FT, "the ROP in ft/h read as m/h, or the depth in m read as ft")):  # fmt: skip
        if abs(ratio / k - 1.0) < 0.05:
            return ratio, (
                f"the log's ROP is {ratio:.3f}x its depth progress on bottom ({rop * M_PER_H:.3g} vs "
                f"{prog * M_PER_H:.3g} m/h): {what}? Check the units in the mapping"
            )
    if not 0.5 <= ratio <= 2.0:
        return ratio, (
            f"the log's ROP is {ratio:.3f}x its depth progress on bottom ({rop * M_PER_H:.3g} vs "
            f"{prog * M_PER_H:.3g} m/h): one of them is not what the mapping says (unit, scale, column)"
        )
    return ratio, ""


def rpm_unit_hint(omega_rad_per_s: np.ndarray, drilling: np.ndarray) -> str:
    """A warning when the on-bottom rotary speed's 95th percentile is below 30 rpm (a column in rad/s mapped as
    rpm reads 9.5x too low: 12 rad/s = 115 rpm becomes 1.26 rad/s), else ``""``."""
    w = np.asarray(omega_rad_per_s)[drilling]
    w = w[np.isfinite(w) & (w > 0.05)]
    if w.size < 20:
        return ""
    p95 = float(np.percentile(w, 95)) * 60.0 / (2.0 * np.pi)
    if p95 >= 30.0:
        return ""
    return (
        f"on-bottom rotary speed: 95th percentile {p95:.3g} rpm, below any rotary drilling; a column in rad/s "
        f"mapped as rpm ({p95:.3g} rad/s = {p95 * 60 / (2 * np.pi):.0f} rpm)? Check the rpm unit in the mapping"
    )


def rig_codes_check(
    code_states: np.ndarray, rule_states: np.ndarray, off_bottom_m: np.ndarray | None = None
) -> tuple[float, str]:
    """The share of samples the codes call drilling that the log's own measurements contradict, and a warning when
    it exceeds 10 % (``""`` otherwise, or when fewer than 20 such samples can be judged). Contradicted: the rules put
    the sample in slips (hook load at the block weight) or tripping (the bit moving at trip speed without rotation),
    or the bit is more than 2 m above the hole bottom (``off_bottom_m`` = hole depth − bit depth, where known). The
    rules' weaker classes (circulating, other) are not counted: they disagree with good codes at every transition."""
    from drill_env.io.rigcodes import RigState

    drill = code_states == RigState.DRILLING
    if drill.sum() < 20:
        return float("nan"), ""
    contra = np.isin(rule_states, [RigState.IN_SLIPS, RigState.TRIP_IN, RigState.TRIP_OUT])
    if off_bottom_m is not None:
        with np.errstate(invalid="ignore"):
            contra |= np.asarray(off_bottom_m) > 2.0
    share = float(np.sum(drill & contra) / drill.sum())
    if share <= 0.1:
        return share, ""
    return share, (
        f"the rig-state codes call {int(drill.sum())} samples drilling, but the hook load, block movement and depths "
        f"put {100 * share:.0f} % of them in slips, tripping or more than 2 m off bottom: the codes are not "
        "trustworthy here"
    )
