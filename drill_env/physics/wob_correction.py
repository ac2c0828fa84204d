"""Iterative WOB-from-hook-load correction (the paper's §2.1, Fig. 1, eqs. 3–9).

The algorithm of the paper: start from WOB₀, compute the axial force along the string with the torque-and-drag
model (eqs. 1–7), take the calculated hook load F_h,calc = F at the top, form the error
ΔF_h = F_h,calc − F_h (eq. 8) against the measured hook load and update WOB with a fixed step α until
|ΔF_h| ≤ ε (eq. 9).

Decision on the paper's loose signs (docs/physics.md style): the printed eq. 3, F = WOB + F_t + F_hydraulic, and
eq. 8's update (its operator sign is lost in the text) are not used literally. The physics is

    F_h,calc(WOB) = F_t(WOB) + F_hydraulic − WOB + W_block,       F_t = F_r + F_friction   (eqs. 3–5, 7)

so the hook load **decreases** as WOB increases (dF_h,calc/dWOB = −1 when rotating, where axial drag vanishes).
The update is therefore

    WOB_{n+1} = WOB_n + α ΔF_h,      α > 0,

which increases WOB when the calculated hook load exceeds the measured one, exactly as the paper's text says.
Rotating, α = 1 converges in one update; the fixed point iteration converges for 0 < α < 2/|dF_h,calc/dWOB|.
``iterations`` counts WOB updates (0 when the initial guess already satisfies eq. 9).

Non-convergence is never returned silently: :func:`correct_wob` raises :class:`WobCorrectionError` (with the
iterations and the residual) unless ``strict=False``, which returns ``converged=False`` and ``wob_n = nan`` with
the last iterate in ``last_wob_n``. A negative WOB (measured hook load above the off-bottom weight) is returned
as computed and flagged ``off_bottom=True``: a driller reads that as "bit off bottom" (or an overpull / a wrong
friction factor, block weight or mud density), not as a pull of the bit on the rock; the displayed WOB would be
``max(wob_n, 0)``, available as :attr:`WobCorrectionResult.displayed_wob_n`.

Public names: :class:`WobCorrectionError`, :class:`WobCorrectionResult`, :class:`WobSeriesResult`,
:class:`WobCorrector`, :func:`correct_wob`, :func:`correct_wob_series`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, NamedTuple

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from drill_env.params._validate import check_range, non_negative, positive
from drill_env.params.geometry import DrillString, paper_table1_string
from drill_env.physics.torque_drag import (
    MarchWork,
    TorqueDragModel,
    _march,
    axial_friction_sign,
    check_friction_factor,
)
from drill_env.physics.trajectory import Trajectory


class WobCorrectionError(RuntimeError):
    """The WOB iteration did not meet |ΔF_h| ≤ ε (eq. 9).

    Attributes:
        iterations: WOB updates performed.
        residual_n: ΔF_h at the last iterate. # [N]
        last_wob_n: the last WOB iterate. # [N]
    """

    def __init__(self, message: str, *, iterations: int, residual_n: float, last_wob_n: float) -> None:
        super().__init__(message)
        self.iterations = iterations
        self.residual_n = residual_n
        self.last_wob_n = last_wob_n


class WobIteration(NamedTuple):
    """Settings of the fixed-point iteration of eq. 8: the first WOB, the step, the tolerance ε of eq. 9, the most
    updates, the block weight and the signed axial friction factor of torque & drag."""

    wob0: float  # [N]
    alpha: float  # [-]
    tol: float  # [N]
    max_iter: int
    block: float  # [N]
    mu_axial: float  # [-]


class WobOut(NamedTuple):
    """Per hook load: the corrected WOB [N], the updates made, the last residual [N], converged."""

    wob: NDArray[np.float64]
    iters: NDArray[np.int64]
    res: NDArray[np.float64]
    conv: NDArray[np.bool_]


@njit(cache=True)
def _wob_batch(measured: NDArray[np.float64], it_set, el, out) -> None:
    """Fixed-point iteration of eqs. 6–9 for every measured hook load (NaN input → not converged, NaN out), with
    :class:`WobIteration` ``it_set`` on the torque & drag element arrays ``el`` into the :class:`WobOut` ``out``."""
    n = el.ds.size
    work = MarchWork(np.empty(n + 1), np.empty(n + 1), np.empty(n))
    for i in range(measured.size):
        h = measured[i]
        out.conv[i] = False
        out.iters[i] = 0
        if not np.isfinite(h):
            out.wob[i] = np.nan
            out.res[i] = np.nan
            continue
        wob = it_set.wob0
        it = 0
        res = np.nan
        while True:
            f_top, _ = _march(el, -wob, 0.0, it_set.mu_axial, 0.0, work)
            res = f_top + it_set.block - h  # eq. 8: ΔF_h = F_h,calc − F_h
            if not np.isfinite(res):
                break
            if abs(res) <= it_set.tol:  # eq. 9
                out.conv[i] = True
                break
            if it >= it_set.max_iter:
                break
            wob = wob + it_set.alpha * res  # eq. 8 with the physical sign (module docstring)
            it += 1
        out.wob[i] = wob
        out.iters[i] = it
        out.res[i] = res


@dataclass(frozen=True)
class WobCorrectionResult:
    """Outcome of the WOB correction for one hook-load sample (paper Fig. 1).

    Attributes:
        wob_n: corrected WOB, NaN if not converged. # [N]
        f_tension_n: axial tension F_t = F_r + F_friction at the top (eq. 4), NaN if not converged. # [N]
        f_hydraulic_n: F_hydraulic (eq. 7). # [N]
        iterations: WOB updates performed.
        converged: |ΔF_h| ≤ ε was met (eq. 9).
        residual_n: ΔF_h = F_h,calc − F_h at the last iterate (eq. 8). # [N]
        off_bottom: converged with WOB below −``off_bottom_tolerance_n``: bit probably off bottom.
        last_wob_n: the last iterate (equals ``wob_n`` when converged). # [N]
        measured_hookload_n: the input F_h. # [N]
        hookload_calc_n: F_h,calc at the last iterate. # [N]
        f_weight_n: F_r = ∫ w_b cos θ ds (eq. 5). # [N]
    """

    wob_n: float  # [N]
    f_tension_n: float  # [N]
    f_hydraulic_n: float  # [N]
    iterations: int
    converged: bool
    residual_n: float  # [N]
    off_bottom: bool
    last_wob_n: float  # [N]
    measured_hookload_n: float  # [N]
    hookload_calc_n: float  # [N]
    f_weight_n: float  # [N]

    @property
    def f_friction_n(self) -> float:
        """F_friction = F_t − F_r (eq. 4), NaN if not converged. # [N]"""
        return self.f_tension_n - self.f_weight_n

    @property
    def displayed_wob_n(self) -> float:
        """What a rig display shows: max(WOB, 0) (NaN if not converged). # [N]"""
        return max(self.wob_n, 0.0) if math.isfinite(self.wob_n) else math.nan


@dataclass(frozen=True, eq=False)
class WobSeriesResult:
    """WOB correction over an array of hook-load samples (real-log replay); arrays share the input's shape.

    Attributes:
        wob_n: corrected WOB, NaN where not converged or the input is not finite. # [N]
        last_wob_n: last iterate of every sample. # [N]
        converged: mask of samples meeting eq. 9.
        valid: mask of finite input samples.
        iterations: WOB updates per sample.
        residual_n: ΔF_h at the last iterate. # [N]
        off_bottom: mask of converged samples with negative WOB (beyond the tolerance).
        f_tension_n: F_t (eq. 4), NaN where not converged. # [N]
        f_hydraulic_n: F_hydraulic (eq. 7), the same for all samples. # [N]
        f_weight_n: F_r (eq. 5). # [N]
    """

    wob_n: NDArray[np.float64]  # [N]
    last_wob_n: NDArray[np.float64]  # [N]
    converged: NDArray[np.bool_]
    valid: NDArray[np.bool_]
    iterations: NDArray[np.int64]
    residual_n: NDArray[np.float64]  # [N]
    off_bottom: NDArray[np.bool_]
    f_tension_n: NDArray[np.float64]  # [N]
    f_hydraulic_n: float  # [N]
    f_weight_n: float  # [N]

    @property
    def n_failed(self) -> int:
        """Valid samples that did not converge."""
        return int(np.count_nonzero(self.valid & ~self.converged))


# TorqueDragModel's keywords after the trajectory and the string (WobCorrector.build passes them on)
_MODEL_KEYWORDS = tuple(f.name for f in fields(TorqueDragModel) if f.init)[2:]


@dataclass(frozen=True, eq=False)
class WobCorrector:
    """The WOB correction set up once for a string in a well (thin class over :func:`correct_wob`).

    Attributes:
        model: the gridded string/trajectory/mud/hydraulics (:class:`TorqueDragModel`).
        friction_factor: μ in [0, 1]. # [-]
        sliding: slide drilling (RIH-like axial drag); default rotating (no axial drag).
        block_weight_n: travelling-equipment weight included in the measured hook load, ≥ 0. # [N]
        initial_wob_n: WOB₀. # [N]
        step_size: α > 0 of the update (eq. 8). # [-]
        tolerance_n: ε > 0 of eq. 9. # [N]
        max_iter: maximum number of WOB updates, ≥ 0.
        off_bottom_tolerance_n: WOB below −this is flagged ``off_bottom``, ≥ 0. # [N]
    """

    model: TorqueDragModel
    friction_factor: float = 0.25  # [-]
    sliding: bool = False
    block_weight_n: float = 0.0  # [N]
    initial_wob_n: float = 0.0  # [N]
    step_size: float = 1.0  # [-]
    tolerance_n: float = 1.0  # [N]
    max_iter: int = 100
    off_bottom_tolerance_n: float = 0.0  # [N]

    def __post_init__(self) -> None:
        o = type(self).__name__
        if not isinstance(self.model, TorqueDragModel):
            raise ValueError(f"{o}.model must be a TorqueDragModel, got {type(self.model).__name__}")
        check_friction_factor(o, self.friction_factor)
        axial_friction_sign(o, "drilling", bool(self.sliding))
        non_negative(o, "block_weight_n", self.block_weight_n, "N")
        check_range(o, "initial_wob_n", self.initial_wob_n, -1e8, 1e8, unit="N")
        check_range(o, "step_size", self.step_size, 0.0, 100.0, lo_open=True)
        positive(o, "tolerance_n", self.tolerance_n, "N")
        if (
            isinstance(self.max_iter, bool)
            or not isinstance(self.max_iter, (int, np.integer))
            or not (0 <= self.max_iter <= 1_000_000)
        ):
            raise ValueError(f"{o}.max_iter must be an integer in [0, 1000000], got {self.max_iter!r}")
        non_negative(o, "off_bottom_tolerance_n", self.off_bottom_tolerance_n, "N")

    @classmethod
    def build(
        cls, string: DrillString | None = None, *, trajectory: Trajectory | None = None, **keywords: Any
    ) -> WobCorrector:
        """Grid the string in the well (defaults: Table 1 string, vertical well to ``bit_md_m``) and keep the
        settings. ``keywords``: :class:`TorqueDragModel`'s (``mud_density_kg_per_m3``,
        ``inner_mud_density_kg_per_m3``, ``bit_md_m``, ``max_element_length_m``, ``pressure_gradient_pa_per_m``,
        ``shear_stress_pa``, with its defaults) and the settings of this class (``friction_factor``, …)."""
        string = paper_table1_string() if string is None else string
        if not isinstance(string, DrillString):
            raise ValueError(f"WobCorrector.string must be a DrillString, got {type(string).__name__}")
        model_kw = {k: keywords.pop(k) for k in _MODEL_KEYWORDS if k in keywords}
        if trajectory is None:
            bit_md_m = model_kw.get("bit_md_m")
            trajectory = Trajectory.vertical(string.length_m if bit_md_m is None else float(bit_md_m))
        return cls(TorqueDragModel(trajectory, string, **model_kw), **keywords)

    def off_bottom_hookload_n(self) -> float:
        """Calculated hook load at WOB = 0 for this operation. # [N]"""
        res = self.model.run(
            "drilling",
            wob_n=0.0,
            friction_factor=self.friction_factor,
            sliding=self.sliding,
            block_weight_n=self.block_weight_n,
        )
        return res.hookload_n

    def _iterate(
        self, h: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64], NDArray[np.bool_]]:
        f_sign, _ = axial_friction_sign("WobCorrector", "drilling", bool(self.sliding))
        n = h.size
        wob = np.empty(n)
        iters = np.empty(n, dtype=np.int64)
        res = np.empty(n)
        conv = np.empty(n, dtype=np.bool_)
        it_set = WobIteration(
            float(self.initial_wob_n),
            float(self.step_size),
            float(self.tolerance_n),
            int(self.max_iter),
            float(self.block_weight_n),
            f_sign * float(self.friction_factor),
        )
        _wob_batch(np.ascontiguousarray(h, dtype=np.float64), it_set, self.model.kernel_arrays,
                   WobOut(wob, iters, res, conv))  # fmt: skip
        return wob, iters, res, conv

    def _f_tension(self, hook_calc: NDArray[np.float64], wob: NDArray[np.float64]) -> NDArray[np.float64]:
        # F_h,calc = F_t + F_hydraulic − WOB + W_block  ⇒  F_t = F_h,calc − W_block − F_hydraulic + WOB
        return hook_calc - self.block_weight_n - self.model.f_hydraulic_n + wob

    def correct(self, measured_hookload_n: float, *, strict: bool = True) -> WobCorrectionResult:
        """WOB for one measured hook load (eqs. 3–9).

        Raises:
            ValueError: non-finite hook load (``measured_hookload_n``).
            WobCorrectionError: no convergence within ``max_iter`` (unless ``strict=False``).
        """
        check_range("WobCorrector.correct", "measured_hookload_n", measured_hookload_n, -1e8, 1e8, unit="N")
        h = float(measured_hookload_n)
        wob, iters, res, conv = self._iterate(np.array([h]))
        last, it, r, ok = float(wob[0]), int(iters[0]), float(res[0]), bool(conv[0])
        if not ok and strict:
            raise WobCorrectionError(
                f"WOB correction did not converge: {it} updates, residual ΔF_h = {r:.6g} N "
                f"(tolerance {self.tolerance_n:g} N, step {self.step_size:g}, last WOB {last:.6g} N)",
                iterations=it,
                residual_n=r,
                last_wob_n=last,
            )
        hook_calc = h + r
        f_t = float(self._f_tension(np.array([hook_calc]), np.array([last]))[0]) if ok else math.nan
        return WobCorrectionResult(
            wob_n=last if ok else math.nan,
            f_tension_n=f_t,
            f_hydraulic_n=self.model.f_hydraulic_n,
            iterations=it,
            converged=ok,
            residual_n=r,
            off_bottom=ok and last < -self.off_bottom_tolerance_n,
            last_wob_n=last,
            measured_hookload_n=h,
            hookload_calc_n=hook_calc,
            f_weight_n=self.model.f_weight_n,
        )

    def correct_series(self, measured_hookload_n: ArrayLike) -> WobSeriesResult:
        """WOB for every sample of a hook-load array; never raises for non-convergence (see the masks).

        Non-finite samples (log gaps) give NaN with ``valid = converged = False``.
        """
        h = np.asarray(measured_hookload_n, dtype=float)
        shape = h.shape
        flat = h.reshape(-1)
        wob, iters, res, conv = self._iterate(flat)
        valid = np.isfinite(flat)
        wob_ok = np.where(conv, wob, np.nan)
        f_t = np.where(conv, self._f_tension(flat + res, wob), np.nan)
        off = conv & (wob < -self.off_bottom_tolerance_n)
        return WobSeriesResult(
            wob_n=wob_ok.reshape(shape),
            last_wob_n=wob.reshape(shape),
            converged=conv.reshape(shape),
            valid=valid.reshape(shape),
            iterations=iters.reshape(shape),
            residual_n=res.reshape(shape),
            off_bottom=off.reshape(shape),
            f_tension_n=f_t.reshape(shape),
            f_hydraulic_n=self.model.f_hydraulic_n,
            f_weight_n=self.model.f_weight_n,
        )


def correct_wob(
    measured_hookload_n: float,
    string: DrillString | None = None,
    *,
    trajectory: Trajectory | None = None,
    mud_density_kg_per_m3: float = 1200.0,
    friction_factor: float = 0.25,
    sliding: bool = False,
    pressure_gradient_pa_per_m: float = 0.0,
    shear_stress_pa: float = 0.0,
    block_weight_n: float = 0.0,
    initial_wob_n: float = 0.0,
    step_size: float = 1.0,
    tolerance_n: float = 1.0,
    max_iter: int = 100,
    strict: bool = True,
    inner_mud_density_kg_per_m3: float | None = None,
    bit_md_m: float | None = None,
    max_element_length_m: float = 5.0,
    off_bottom_tolerance_n: float = 0.0,
) -> WobCorrectionResult:
    """Corrected WOB from a measured hook load (paper §2.1, Fig. 1, eqs. 3–9; see the module docstring).

    Args:
        measured_hookload_n: F_h, including ``block_weight_n``. # [N]
        string: the string, bit first (default: Table 1 string).
        trajectory: the well path (default: vertical to the bit).
        mud_density_kg_per_m3: mud density in [500, 3000]. # [kg/m³]
        friction_factor: μ in [0, 1]. # [-]
        sliding: slide drilling (RIH-like axial drag) instead of rotating drilling (no axial drag).
        pressure_gradient_pa_per_m: p_q of eq. 7. # [Pa/m]
        shear_stress_pa: τ_0 of eq. 7. # [Pa]
        block_weight_n: travelling-equipment weight in the hook load. # [N]
        initial_wob_n: WOB₀. # [N]
        step_size: α > 0. # [-]
        tolerance_n: ε > 0. # [N]
        max_iter: maximum WOB updates.
        strict: raise :class:`WobCorrectionError` on non-convergence (default); else return ``converged=False``.
        inner_mud_density_kg_per_m3: bore mud density (default: same as the annulus). # [kg/m³]
        bit_md_m: bit MD (default: string length). # [m]
        max_element_length_m: T&D element length. # [m]
        off_bottom_tolerance_n: negative-WOB margin before ``off_bottom`` is flagged. # [N]
    """
    settings = {k: v for k, v in locals().items() if k not in ("measured_hookload_n", "string", "strict")}
    corrector = WobCorrector.build(string, **settings)  # the keywords are WobCorrector.build's
    return corrector.correct(measured_hookload_n, strict=strict)


def correct_wob_series(
    measured_hookload_n: ArrayLike, string: DrillString | None = None, **settings: Any
) -> WobSeriesResult:
    """Vectorised :func:`correct_wob` over hook-load samples (real-log replay): arrays plus a converged mask.

    ``settings``: the keywords of :func:`correct_wob` but ``strict`` (a sample that does not converge is flagged
    in ``converged``, never raised), with the same defaults and ranges.
    """
    corrector = WobCorrector.build(string, **settings)  # the keywords are WobCorrector.build's
    return corrector.correct_series(measured_hookload_n)
