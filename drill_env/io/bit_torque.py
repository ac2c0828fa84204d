"""The bit's torque from a log's surface torque: the string's rotating torque taken out.

A surface torque reading carries the bit's torque and the string's: rotating friction against the wellbore wall
(large in a deviated hole) and the viscous drag of the mud. A calibration that reads the bit's specific energy from
torque (Teale's MSE, the RGD law's ε_T = 2(T − T_f)/(a² d)) needs the bit's share. Two estimates of the string's
share, used alone or together by :func:`drill_env.io.scenario_from_log.calibrate_formation`:

* **The off-bottom rotating tare** (:func:`rotating_tare`), from the log itself: before and after each connection
  the driller rotates off bottom; the torque there, at the same rotary speed, is the string's (friction with no WOB,
  viscous drag) with no bit torque. For each on-bottom sample it is the median torque of the off-bottom rotating
  samples within ``window_s`` of it whose RPM is within ``rpm_tol`` of its RPM (off bottom: not drilling, WOB below
  ``wob_max_n`` (negative values too: the hook load above its tare) and, where both depths are known, the bit at least ``off_bottom_min_m`` above the hole bottom).
  Samples with no such reading get no tare (counted).
* **Torque & drag** (:func:`string_torque_td`) when a survey is given: the project's soft-string model
  (:mod:`drill_env.physics.torque_drag`, paper eqs. 1–7) gives the string's rotating torque with the bit at the
  sample's depth carrying the sample's WOB. Combined with the tare it adds only what the WOB changes
  (T_TD(W) − T_TD(0): the compression near the bit changes the side forces); alone it is all of the string's torque.

A survey is a :class:`~drill_env.physics.trajectory.Trajectory`, a CSV file of stations (:func:`load_survey`) or a
depth log's true vertical depth (:func:`survey_from_tvd`: inclination from dTVD/dMD, the azimuth unknown and held
constant, so turns are missed and the side forces are a lower bound).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.io.inputs import read_small_text

__all__ = [
    "MAX_SURVEY_BYTES",
    "load_survey",
    "rotating_tare",
    "string_torque_td",
    "survey_from_tvd",
]

MAX_SURVEY_BYTES = 10_000_000
_MAX_STATIONS = 100_000


def rotating_tare(
    time_s: np.ndarray,
    drilling: np.ndarray,
    omega_rad_per_s: np.ndarray,
    wob_n: np.ndarray,
    torque_nm: np.ndarray,
    hole_depth_m: np.ndarray | None,
    bit_depth_m: np.ndarray | None,
    at: np.ndarray,
    *,
    window_s: float = 3600.0,
    rpm_tol: float = 0.10,
    wob_max_n: float = 5.0e3,
    off_bottom_min_m: float = 0.5,
    rotation_threshold_rad_per_s: float = 0.5,
) -> tuple[np.ndarray, int]:
    """The off-bottom rotating torque at the same RPM near each sample ``at`` (indices into the log; module
    docstring). Returns ``(tare_nm, n_off_bottom_rotating)``: NaN where no off-bottom reading qualifies. # [N·m]"""
    with np.errstate(invalid="ignore"):
        off = (
            ~drilling
            & np.isfinite(torque_nm)
            & (omega_rad_per_s > rotation_threshold_rad_per_s)
            & np.isfinite(wob_n)
            & (wob_n < wob_max_n)  # negative: hook load above its tare, i.e. off bottom
        )
        if hole_depth_m is not None and bit_depth_m is not None:
            known = np.isfinite(hole_depth_m) & np.isfinite(bit_depth_m)
            off &= ~known | (hole_depth_m - bit_depth_m >= off_bottom_min_m)
    io = np.flatnonzero(off)
    tare = np.full(at.size, np.nan)
    if io.size == 0:
        return tare, 0
    t_off, om_off, tq_off = time_s[io], omega_rad_per_s[io], torque_nm[io]
    lo = np.searchsorted(t_off, time_s[at] - window_s, side="left")
    hi = np.searchsorted(t_off, time_s[at] + window_s, side="right")
    for k, (a, b) in enumerate(zip(lo.tolist(), hi.tolist(), strict=True)):
        if b <= a:
            continue
        om = omega_rad_per_s[at[k]]
        sel = np.abs(om_off[a:b] / om - 1.0) <= rpm_tol
        if sel.any():
            tare[k] = float(np.median(tq_off[a:b][sel]))
    return tare, int(io.size)


def survey_from_tvd(md_m: Any, tvd_m: Any, *, station_m: float = 30.0) -> Any:
    """A :class:`~drill_env.physics.trajectory.Trajectory` from measured and true vertical depth: stations every
    ``station_m`` with the inclination of the chord between them (cos θ = ΔTVD/ΔMD), vertical from the surface to
    the first sample, the azimuth held at 0 (a depth log gives no azimuth).

    Raises:
        ValueError: fewer than 2 valid samples, or ΔTVD > ΔMD beyond 2 % (TVD not of this MD).
    """
    from drill_env.physics.trajectory import Trajectory

    md = np.asarray(md_m, dtype=np.float64)
    tvd = np.asarray(tvd_m, dtype=np.float64)
    ok = np.isfinite(md) & np.isfinite(tvd)
    md, tvd = md[ok], tvd[ok]
    order = np.argsort(md, kind="stable")
    md, tvd = md[order], tvd[order]
    # a TVD held at its last value (sample-and-hold, a gap in the survey) is not a vertical hole: keep the first
    keep = np.r_[True, tvd[1:] != tvd[:-1]] & np.r_[True, md[1:] > md[:-1]]
    md, tvd = md[keep], tvd[keep]
    if md.size < 2 or md[-1] - md[0] < station_m:
        raise ValueError(
            f"survey_from_tvd: needs TVD over at least {station_m:g} m of MD, got {md.size} samples"
        )
    if tvd[0] > md[0] * 1.02 + 1.0:
        raise ValueError(
            f"survey_from_tvd: TVD {tvd[0]:.1f} m exceeds MD {md[0]:.1f} m; not the TVD of this MD"
        )
    pick = [0]
    for j in range(1, md.size):
        if md[j] - md[pick[-1]] >= station_m:
            pick.append(j)
    if pick[-1] != md.size - 1:
        pick.append(md.size - 1)
    st, tv = md[pick], tvd[pick]
    cos = np.diff(tv) / np.diff(st)
    if np.any(cos > 1.02):
        raise ValueError(
            "survey_from_tvd: TVD grows faster than MD (ΔTVD/ΔMD > 1.02); not the TVD of this MD"
        )
    inc = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    inc_st = np.r_[inc[0], 0.5 * (inc[1:] + inc[:-1]), inc[-1]]  # stations: mean of the neighbouring chords
    mds, incs = st, inc_st
    if st[0] > 0.0:
        chord0 = math.degrees(math.acos(min(1.0, max(-1.0, tv[0] / st[0]))))
        # above the first sample: vertical from the surface, or, where the TVD says it is not, a station at half
        # depth with twice the chord's inclination (a constant build from 0 that ends at that chord)
        if chord0 > 1.0:
            mds, incs = np.r_[0.0, 0.5 * st[0], st], np.r_[0.0, min(2.0 * chord0, 90.0), inc_st]
        else:
            mds, incs = np.r_[0.0, st], np.r_[0.0, inc_st]
    return Trajectory(mds, incs, np.zeros_like(mds))


def load_survey(path: str | Path) -> Any:
    """A survey from a CSV file of stations: a header naming measured depth (``md``, ``md_m``, ``MD``, ``depth``),
    inclination (``inc``, ``inclination``, ``inclination_deg``) and, optionally, azimuth (``azi``, ``azimuth``,
    ``azimuth_deg``), in m and degrees; the first station may be below 0 m (a vertical hole is assumed above it).

    Raises:
        ValueError: naming the file and what is wrong (no such columns, a non-number, too large, ...).
    """
    from drill_env.physics.trajectory import Trajectory

    p = Path(path)
    text = read_small_text(p, MAX_SURVEY_BYTES, "survey", regular_file=True)
    rows = [r for r in csv.reader(text.splitlines()) if r and "".join(r).strip()]
    if len(rows) < 3 or len(rows) > _MAX_STATIONS:
        raise ValueError(f"survey {p}: needs a header and 2 to {_MAX_STATIONS} stations, got {len(rows) - 1}")
    head = [h.strip().lower().split(" ")[0].split("[")[0] for h in rows[0]]

    def col(names: tuple[str, ...], need: bool) -> int | None:
        for n in names:
            if n in head:
                return head.index(n)
        if need:
            raise ValueError(f"survey {p}: no column named one of {names}; the header is {rows[0]}")
        return None

    jm = col(("md", "md_m", "depth", "depth_m", "measured_depth"), True)
    ji = col(("inc", "inclination", "inclination_deg", "inc_deg"), True)
    ja = col(("azi", "azimuth", "azimuth_deg", "azi_deg"), False)
    vals = []
    for k, r in enumerate(rows[1:], start=2):
        try:
            vals.append(
                (float(r[jm]), float(r[ji]), float(r[ja]) if ja is not None and ja < len(r) else 0.0)  # type: ignore[index]
            )
        except (ValueError, IndexError):
            raise ValueError(f"survey {p}: line {k} is not md, inclination[, azimuth] numbers: {r}") from None
    a = np.array(vals)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"survey {p}: non-finite values")
    if a[0, 0] > 0.0:
        a = np.vstack([[0.0, 0.0, a[0, 2]], a])
    try:
        return Trajectory(a[:, 0], a[:, 1], a[:, 2])
    except ValueError as exc:
        raise ValueError(f"survey {p}: {exc}") from None


def string_torque_td(
    trajectory: Any,
    depth_m: np.ndarray,
    wob_n: np.ndarray,
    *,
    string: Any = None,
    friction_factor: float = 0.25,
    mud_density_kg_per_m3: float = 1200.0,
    bin_m: float = 10.0,
) -> tuple[np.ndarray, np.ndarray]:
    """The string's rotating torque with the bit at each depth, drilling with the sample's WOB and with none
    (soft-string torque & drag, :mod:`drill_env.physics.torque_drag`). Returns ``(T(W), T(0))``. # [N·m]

    The bit torque does not change the string's torque in the soft-string model (dM/dσ = μ r n with n from the
    tension), so the string's share is T_surface(W, TOB=0). The string is the reference RGD geometry
    (:func:`drill_env.params.geometry.reference_rgd_string`: 200 m of 6" collars under 5" pipe) unless given;
    the model is built once per ``bin_m`` of depth (the bit at the bin's middle).
    """
    from drill_env.params.geometry import DrillString, reference_rgd_string
    from drill_env.physics.torque_drag import TorqueDragModel

    d = np.asarray(depth_m, dtype=np.float64)
    w = np.asarray(wob_n, dtype=np.float64)
    t_w, t_0 = np.full(d.size, np.nan), np.full(d.size, np.nan)
    td = float(trajectory.td_m)
    k = np.floor(d / bin_m).astype(np.int64)
    for j in np.unique(k):
        m = k == j
        bit = float(min(max((j + 0.5) * bin_m, 1.0), td))
        if string is None:
            base = reference_rgd_string(
                pipe_length_m=max(bit - 200.0, 1.0), bha_length_m=min(200.0, bit - 1.0)
            )
            s = DrillString(base.sections, mud_density_kg_per_m3=mud_density_kg_per_m3)
        else:
            s = string
        model = TorqueDragModel(trajectory, s, mud_density_kg_per_m3=mud_density_kg_per_m3, bit_md_m=bit)
        zero = model.run("drilling", wob_n=0.0, friction_factor=friction_factor).surface_torque_nm
        t_0[m] = zero
        for i in np.flatnonzero(m):
            t_w[i] = model.run(
                "drilling", wob_n=float(w[i]), friction_factor=friction_factor
            ).surface_torque_nm
    return t_w, t_0
