"""Depth-indexed logs (one row per depth step, no clock), such as the USROP reference dataset.

A mapping with a ``[depth]`` table instead of ``[time]`` reads such a file: the index column is the measured depth
of the hole and of the bit (every row is drilled depth, the bit on bottom). The reader runs the same quality pass
as for a time log with the depth in the place of time (rows sorted by depth, repeated depths dropped, "gaps" are
depth steps longer than ``gap_factor`` × the median step), then :func:`to_depth_indexed` turns the result into a
:class:`~drill_env.io.log.DrillingLog` with ``index="depth"``:

* ``hole_depth`` and ``bit_depth`` are the index (m);
* ``time_s`` is the **drilling time rebuilt from the log's own ROP**, t_k = Σ ΔMD_j / ROP_j (the ROP of a row is
  the rate over the step that ends there; a row without a usable ROP takes the log's median ROP, counted in the
  notes). It gives a scenario its duration and lets code that needs an increasing axis run, but it carries no
  information of its own: comparing depth progress with the ROP over it would return the log's ROP by construction.

So what needs a clock is skipped on a depth-indexed log, and says so: the replay's ROP estimators (the paper's KF,
the observer benchmark; their input is depth against time), rig states from codes or from bit movement (every row is
drilling), the on-bottom settle time of the calibration, gaps in time, the daylight-saving check.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from drill_env.io.log import DrillingLog, LogFormatError
from drill_env.io.report import Gap
from drill_env.units import M_PER_H

__all__ = ["to_depth_indexed"]


def to_depth_indexed(log: DrillingLog, depth0_m: float) -> DrillingLog:
    """The log read with the depth (relative to ``depth0_m``) on its axis turned into a depth-indexed log (module
    docstring). Raises :class:`LogFormatError` when it has no ROP to rebuild the drilling time from."""
    md = log.time_s + depth0_m
    rop = log.get("rop")
    src = log.source or "log"
    if rop is None or not np.any(np.isfinite(rop) & (rop > 0)):
        raise LogFormatError(
            f"{src}: a depth-indexed log needs a rop channel with positive values (its drilling time is rebuilt "
            "from it; there is no clock)"
        )
    good = np.isfinite(rop) & (rop > 0)
    med = float(np.median(rop[good]))
    r = np.where(good, rop, med)
    dmd = np.diff(md)
    dt = dmd / r[1:]
    t = np.r_[0.0, np.cumsum(dt)]
    chans = dict(log.channels)
    units = dict(log.units)
    for name in ("hole_depth", "bit_depth"):
        chans[name] = md
        units[name] = "m"
    n_bad = int(np.sum(~good))
    q = log.quality
    notes = [
        *q.notes,
        f"depth-indexed: {log.n_samples} rows from {md[0]:.2f} to {md[-1]:.2f} m MD, median step "
        f"{q.median_dt_s:.3f} m; the quality report's time steps and gaps are depth steps [m]; time_s is the "
        f"drilling time rebuilt from the log's ROP ({t[-1] / 3600:.1f} h)"
        + (f", {n_bad} rows without a positive ROP at the median {med * M_PER_H:.1f} m/h" if n_bad else ""),
    ]
    gaps = tuple(Gap(g.index, float(t[g.index]), g.duration_s) for g in q.gaps)
    report = dataclasses.replace(q, notes=tuple(notes), gaps=gaps)
    # the clock, the codes and the start time go: the axis is the rebuilt drilling time (source, extras, hole sizes stay)
    return dataclasses.replace(
        log, time_s=t, channels=chans, units=units, quality=report, start_time=None, rig_codes=None,
        raw_rig_codes=None, index="depth",
    )  # fmt: skip
