"""The string's rotating torque taken out of the surface torque in
:func:`drill_env.io.scenario_from_log.calibrate_formation` (``torque_correction``): the off-bottom rotating tare,
torque & drag along a survey, or both (the physics: :mod:`drill_env.io.bit_torque`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from drill_env.io.bit_torque import load_survey, rotating_tare, string_torque_td, survey_from_tvd
from drill_env.io.calibration_steps import CalibrationOptions, LogChannels, Samples
from drill_env.io.log import DrillingLog


@dataclass(frozen=True)
class StringTorque:
    """The parts of the string's torque at the usable samples (NaN: none)."""

    tare_nm: np.ndarray  # off-bottom rotating tare # [N·m]
    n_off_bottom: int  # off-bottom rotating readings the tare came from
    td_wob_nm: np.ndarray | None  # torque & drag at the samples' WOB (None: no survey) # [N·m]
    td_zero_nm: np.ndarray | None  # torque & drag at zero WOB # [N·m]


def survey_arg(survey: Any, log: DrillingLog, notes: list[str]) -> Any:
    """A Trajectory from ``survey`` (a Trajectory, a survey CSV path, ``"log"``: the log's TVD channel), or None."""
    if survey is None:
        return None
    from drill_env.physics.trajectory import Trajectory

    if isinstance(survey, Trajectory):
        return survey
    if isinstance(survey, str) and survey == "log":
        tvd = log.get("tvd")
        md = log.get("hole_depth")
        if tvd is None or md is None or not np.any(np.isfinite(tvd)):
            raise ValueError(
                f"{log.source or 'log'}: survey='log' needs the log's tvd and hole_depth channels"
            )
        tr = survey_from_tvd(md, tvd)
        notes.append(
            f"survey from the log's TVD: {tr.md_m.size} stations, inclination up to "
            f"{float(np.max(tr.inclination_deg)):.1f} deg, azimuth unknown (held at 0: turns missed)"
        )
        return tr
    return load_survey(survey)


def _parts(log: DrillingLog, ch: LogChannels, s: Samples, opts: CalibrationOptions, survey: Any,
           notes: list[str]) -> StringTorque:  # fmt: skip
    """The tare (time-indexed logs, ``"auto"``/``"tare"``) and torque & drag (a survey, ``"auto"``/``"torque_drag"``)."""
    how = opts.torque_correction
    n = s.index.size
    tare = np.full(n, np.nan)
    n_off_bottom = 0
    if how in ("auto", "tare") and log.index == "time":
        full = ch.full
        tare, n_off_bottom = rotating_tare(
            ch.time_s, ch.drilling, ch.omega_rad_per_s, ch.wob_raw_n, np.asarray(ch.torque_nm, dtype=np.float64),
            full.get("hole_depth"), full.get("bit_depth"), s.index, window_s=opts.tare_window_s,
            rotation_threshold_rad_per_s=opts.rules.rotation_threshold_rad_per_s,
        )  # fmt: skip
    elif how == "tare":
        notes.append(
            "torque: no off-bottom rotating tare on a depth-indexed log (it holds drilled depth only)"
        )
    td_w = td_0 = None
    if survey is not None and how in ("auto", "torque_drag"):
        td_w, td_0 = string_torque_td(
            survey, s.depth_m, ch.wob_raw_n[s.index], friction_factor=opts.friction_factor
        )
    return StringTorque(tare, n_off_bottom, td_w, td_0)


def _note(p: StringTorque, out: np.ndarray, how: str, tq_surf: np.ndarray, opts: CalibrationOptions,
          notes: list[str]) -> None:  # fmt: skip
    """Say what was taken out of the surface torque, and how much."""
    n = out.size
    have_tare = np.isfinite(p.tare_nm)
    fin = np.isfinite(out) & np.isfinite(tq_surf)
    if not fin.any():
        notes.append(
            "torque: no off-bottom rotating reading at the samples' RPM and no survey; surface torque kept"
        )
        return
    pct = 100.0 * np.median(out[fin]) / max(float(np.median(tq_surf[fin])), 1e-9)
    parts = []
    if have_tare.any():
        parts.append(
            f"off-bottom rotating tare ({p.n_off_bottom} readings off bottom; same RPM within 10 %, within "
            f"{opts.tare_window_s:g} s) on {int(have_tare.sum())} "
            f"of {n} samples, median {np.median(p.tare_nm[have_tare]) / 1e3:.2f} kN.m"
        )
    if p.td_wob_nm is not None and p.td_zero_nm is not None:
        td_w, td_0 = p.td_wob_nm, p.td_zero_nm
        parts.append(
            f"torque & drag (friction factor {opts.friction_factor:g}): string torque median "
            f"{np.median(td_w) / 1e3:.2f} kN.m at the samples' WOB, {np.median(td_w - td_0) / 1e3:+.2f} kN.m "
            "from the WOB"
        )
    notes.append(
        f"torque: bit torque = surface torque - string torque ({how}): "
        + "; ".join(parts)
        + f"; taken out: median {np.median(out[fin]) / 1e3:.2f} kN.m = {pct:.0f} % of the median surface torque"
        + (
            f"; {int(n - fin.sum())} samples without a tare keep their surface torque"
            if n > fin.sum()
            else ""
        )
    )


def string_torque(log: DrillingLog, ch: LogChannels, s: Samples, opts: CalibrationOptions, survey: Any,
                  notes: list[str]) -> tuple[np.ndarray, np.ndarray, str]:  # fmt: skip
    """The surface torque and the string's rotating torque at the usable samples (NaN: none taken out) [N·m], and
    what was used (``"tare"``, ``"torque_drag"``, ``"tare+torque_drag"``, ``"none"``...)."""
    n = s.index.size
    torque = ch.torque_nm
    tq_surf = np.asarray(torque, dtype=np.float64)[s.index] if torque is not None else np.full(n, np.nan)
    if torque is None or not np.any(np.isfinite(tq_surf)):
        return tq_surf, np.full(n, np.nan), "none (no torque channel)"
    if opts.torque_correction == "none":
        notes.append("torque: the surface torque taken as the bit's (torque_correction='none')")
        return tq_surf, np.full(n, np.nan), "none"
    p = _parts(log, ch, s, opts, survey, notes)
    have_tare = np.isfinite(p.tare_nm)
    if p.td_wob_nm is not None and p.td_zero_nm is not None and opts.torque_correction == "torque_drag":
        out, how = p.td_wob_nm, "torque_drag"
    elif p.td_wob_nm is not None and p.td_zero_nm is not None:
        out = np.where(have_tare, p.tare_nm + (p.td_wob_nm - p.td_zero_nm), p.td_wob_nm)
        how = "tare+torque_drag" if have_tare.any() else "torque_drag"
    else:
        out, how = p.tare_nm, "tare" if have_tare.any() else "none"
    _note(p, out, how, tq_surf, opts, notes)
    return tq_surf, out, how
