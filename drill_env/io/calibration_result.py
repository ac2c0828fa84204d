"""The result of :func:`drill_env.io.scenario_from_log.calibrate_formation`: a formation profile fitted on a log,
the per-sample arrays it came from and the held-out check (the law and the protocol: that module's docstring)."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from drill_env.physics.formation import EPS_MAX_PA, Formation
from drill_env.units import M_PER_H

__all__ = ["LogCalibration"]


@dataclass(frozen=True)
class LogCalibration:
    """A formation profile from a log and how well the model's steady state reproduces the log with it.

    Attributes:
        formation: layers of ``layer_m`` from the first on-bottom depth (``depth0_m``), fitted on all steady samples.
        depth0_m: depth of the section start (the formation's 0 m). # [m]
        layer_m: layer thickness. # [m]
        time_s, depth_m, wob_n, rpm_rad_per_s, rop_m_per_s: the usable on-bottom samples (the log's own schedule;
            WOB mapped to the model's bit when ``wob_scale`` ≠ 1).
        steady: the samples in a steady state (module docstring).
        eps_wob_pa, eps_torque_pa, mse_teale_pa: per-sample ε_W, ε_T and Teale's MSE (NaN without torque). # [Pa]
        fold: the cross-validation fold of each sample (0 or 1).
        rop_heldout_m_per_s: the model's steady ROP at each sample's WOB and RPM with the profile fitted on the other
            fold (the held-out prediction). # [m/s]
        rop_model_m_per_s: the same with the scenario's profile (fitted on all steady samples; in-sample). # [m/s]
        within_10pct_test: share of steady samples whose held-out prediction is within 10 % of the log's ROP.
        within_10pct_test_all: the same over all usable on-bottom samples (transients included).
        within_10pct_fit: share of steady samples within 10 % with the scenario's profile (in-sample, not a test).
        holdout: ``"alternate"`` or ``"depth_blocks"`` (module docstring); holdout_block_m: block of the latter.
        wob_scale: median of a_model / a_log applied to the log's WOB (1: the log's WOB as is);
            ``wob_scale_per_sample`` and ``bit_diameter_in`` per sample (the log's bit by depth).
        n_above_range: steady samples whose ε_W exceeds the model's 400 MPa.
        passes: which pass of re-drilled depths was kept (module docstring); n_redrilled: on-bottom samples left
            out for it; n_setbacks: setbacks of the depth found.
        envelope: 5th–95th percentiles of WOB [N] and RPM [rad/s] on bottom (WOB on the model's bit).
        notes: what was assumed, derived or dropped.
        torque_surface_nm, torque_string_nm: the log's surface torque and the string's rotating torque taken out
            of it (NaN: none), on the log's bit; ``torque_correction`` says how (``"tare"``, ``"torque_drag"``,
            ``"tare+torque_drag"``, ``"none"``). # [N·m]
        n_torque_below_friction: steady samples whose bit torque is below the bit's friction torque at their WOB
            (2T/(aW) < μγ): WOB not on the bit, or torque not from it (a motor).
        depth_indexed: the log is depth-indexed (no clock; module docstring of :mod:`drill_env.io.log`).
    """

    formation: Formation
    depth0_m: float  # [m]
    layer_m: float  # [m]
    time_s: np.ndarray
    depth_m: np.ndarray
    wob_n: np.ndarray
    rpm_rad_per_s: np.ndarray
    rop_m_per_s: np.ndarray
    steady: np.ndarray
    eps_wob_pa: np.ndarray
    eps_torque_pa: np.ndarray
    mse_teale_pa: np.ndarray
    fold: np.ndarray
    rop_heldout_m_per_s: np.ndarray
    rop_model_m_per_s: np.ndarray
    within_10pct_test: float
    within_10pct_test_all: float
    within_10pct_fit: float
    holdout: str = "alternate"
    holdout_block_m: float = 1.0  # [m]
    wob_scale: float = 1.0
    n_above_range: int = 0
    passes: str = "last"
    n_redrilled: int = 0
    n_setbacks: int = 0
    envelope: dict[str, tuple[float, float]] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    wob_scale_per_sample: np.ndarray | None = None
    bit_diameter_in: np.ndarray | None = None
    torque_surface_nm: np.ndarray | None = None
    torque_string_nm: np.ndarray | None = None
    torque_correction: str = "none"
    depth_indexed: bool = False
    n_torque_below_friction: int = 0

    def corr_heldout(self) -> float:
        """Pearson correlation of the held-out model ROP and the log's ROP over the steady samples."""
        s = self.steady
        a, b = self.rop_heldout_m_per_s[s], self.rop_m_per_s[s]
        if a.size < 3 or np.std(a) == 0.0 or np.std(b) == 0.0:
            return float("nan")
        return float(np.corrcoef(a, b)[0, 1])

    def schedule(self) -> dict[str, np.ndarray]:
        """The log's WOB/RPM schedule and ROP per layer (medians of the steady samples; layers without one left out):
        ``depth_m`` (layer top below the section start), ``wob_n``, ``rpm``, ``rop_m_per_h``."""
        k = self._layer_index()
        rows = []
        for j in np.unique(k[self.steady]):
            m = self.steady & (k == j)
            rows.append(
                (
                    j * self.layer_m,
                    np.median(self.wob_n[m]),
                    np.median(self.rpm_rad_per_s[m]) * 60.0 / (2.0 * math.pi),
                    np.median(self.rop_m_per_s[m]) * M_PER_H,
                )
            )
        a = np.array(rows, dtype=np.float64).reshape(-1, 4)
        return {"depth_m": a[:, 0], "wob_n": a[:, 1], "rpm": a[:, 2], "rop_m_per_h": a[:, 3]}

    def _layer_index(self) -> np.ndarray:
        return ((self.depth_m - self.depth0_m) // self.layer_m).astype(np.int64)

    def _torque_removed(self) -> tuple[float | None, float | None]:
        """Median string torque taken out [kN·m] and its share of the median surface torque [%], steady samples."""
        if self.torque_string_nm is None or self.torque_surface_nm is None:
            return None, None
        m = self.steady & np.isfinite(self.torque_string_nm) & np.isfinite(self.torque_surface_nm)
        if not m.any():
            return None, None
        out = float(np.median(self.torque_string_nm[m]))
        return out / 1e3, 100.0 * out / max(float(np.median(self.torque_surface_nm[m])), 1e-9)

    def residual_structure(self, by: str, edges: Sequence[float]) -> list[dict[str, Any]]:
        """The held-out check per bin of ``by`` (``"depth_m"``, ``"rpm"`` in rev/min, ``"wob_kn"`` on the log's bit):
        steady samples, share within 10 %, median signed error of the held-out ROP [%], median ε_W [MPa], WOB on the
        log's bit [kN], RPM and the log's ROP [m/h]."""
        x_rpm = self.rpm_rad_per_s * 60.0 / (2.0 * math.pi)
        scale = self.wob_scale_per_sample if self.wob_scale_per_sample is not None else 1.0
        x_wob = self.wob_n / scale / 1e3
        x = {"depth_m": self.depth_m, "rpm": x_rpm, "wob_kn": x_wob}.get(by)
        if x is None:
            raise ValueError(f"residual_structure: by must be depth_m, rpm or wob_kn, got {by!r}")
        err = self.rop_heldout_m_per_s / self.rop_m_per_s - 1.0
        rows = []
        for lo, hi in itertools.pairwise(edges):
            m = self.steady & (x >= lo) & (x < hi)
            if not m.any():
                continue
            rows.append(
                {
                    "lo": float(lo),
                    "hi": float(hi),
                    "n_steady": int(m.sum()),
                    "within_10pct": float(np.mean(np.abs(err[m]) < 0.1)),
                    "median_error_pct": float(100.0 * np.median(err[m])),
                    "eps_median_mpa": float(np.median(self.eps_wob_pa[m]) / 1e6),
                    "n_above_eps_range": int(np.sum(self.eps_wob_pa[m] > EPS_MAX_PA)),
                    "wob_median_kn": float(np.median(x_wob[m])),
                    "rpm_median": float(np.median(x_rpm[m])),
                    "rop_median_m_per_h": float(np.median(self.rop_m_per_s[m]) * M_PER_H),
                }
            )
        return rows

    def summary(self) -> dict[str, Any]:
        """Plain numbers for a report."""
        s = self.steady
        return {
            "n_samples": int(s.size),
            "n_steady": int(s.sum()),
            "n_layers": len(self.formation.layers),
            "layer_m": self.layer_m,
            "depth0_m": self.depth0_m,
            "interval_m": float(self.depth_m.max() - self.depth0_m),
            "holdout": self.holdout,
            "holdout_block_m": self.holdout_block_m if self.holdout == "depth_blocks" else None,
            "wob_scale": self.wob_scale,
            "bit_diameter_in": sorted({round(float(x), 3) for x in self.bit_diameter_in[self.steady]})
            if self.bit_diameter_in is not None
            else [],
            "torque_correction": self.torque_correction,
            "torque_removed_median_knm": self._torque_removed()[0],
            "torque_removed_pct": self._torque_removed()[1],
            "eps_torque_median_mpa": float(np.nanmedian(self.eps_torque_pa[s]) / 1e6)
            if np.any(np.isfinite(self.eps_torque_pa[s]))
            else None,
            "depth_indexed": self.depth_indexed,
            "n_torque_below_friction": self.n_torque_below_friction,
            "eps_median_mpa": float(np.median(self.eps_wob_pa[s]) / 1e6),
            "n_above_eps_range": self.n_above_range,
            "passes": self.passes,
            "n_setbacks": self.n_setbacks,
            "n_redrilled_left_out": self.n_redrilled,
            "within_10pct_test": self.within_10pct_test,
            "within_10pct_test_all": self.within_10pct_test_all,
            "within_10pct_fit": self.within_10pct_fit,
            "corr_rop_test": self.corr_heldout(),
            "envelope": {k: list(v) for k, v in self.envelope.items()},
            "notes": list(self.notes),
        }
