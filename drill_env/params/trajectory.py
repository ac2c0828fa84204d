"""Well trajectory from survey stations by the minimum-curvature method.

The trajectory feeds the soft-string torque-and-drag model (docs/physics.md §B.1; the paper's eqs. 1–2 and Fig. 1 take
the inclination θ, the azimuth φ and their MD derivatives θ', φ' as inputs). Between two survey stations the
minimum-curvature method puts the well on a circular arc. The unit tangent is interpolated by spherical linear
interpolation, and positions use the ratio factor RF = tan(β/2)/(β/2) of the dogleg β:

    Δ(N, E, TVD) = Δs/2 · (t₁ + t₂) · RF(β),      t = (sin θ cos φ, sin θ sin φ, cos θ)

Coordinates are (north, east, TVD), TVD positive down, MD ``s`` from the surface.

Public names: :class:`Trajectory` (stations, ``vertical``, ``build_and_hold``, ``tangent_at``, ``position_at``,
``tvd_at``, ``inclination_at``, ``azimuth_at``, ``elements``) and :class:`TrajectoryElements` (the element grid
used by :mod:`drill_env.physics.torque_drag`).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from drill_env.params._validate import check_range, non_negative, positive

_MD_TOL_M = 1e-9  # [m] MDs closer than this are taken as equal
_SMALL_ANGLE_RAD = 1e-7  # [rad] below this, series expansions replace sin(β)/β-type ratios


def _readonly(a: NDArray[np.float64]) -> NDArray[np.float64]:
    a.setflags(write=False)
    return a


def _unit_tangent(inc_rad: NDArray[np.float64], azi_rad: NDArray[np.float64]) -> NDArray[np.float64]:
    """t = (sin θ cos φ, sin θ sin φ, cos θ) in (N, E, TVD); shape (..., 3)."""
    si = np.sin(inc_rad)
    return np.stack([si * np.cos(azi_rad), si * np.sin(azi_rad), np.cos(inc_rad)], axis=-1)


def _angle_between(t1: NDArray[np.float64], t2: NDArray[np.float64]) -> NDArray[np.float64]:
    """Dogleg β between unit vectors, β = 2 asin(|t₂ − t₁|/2): accurate for small angles too."""
    chord = np.linalg.norm(t2 - t1, axis=-1)
    return 2.0 * np.arcsin(np.clip(0.5 * chord, 0.0, 1.0))


def _ratio_factor(beta: NDArray[np.float64]) -> NDArray[np.float64]:
    """RF = tan(β/2)/(β/2), → 1 + β²/12 as β → 0."""
    beta = np.asarray(beta, dtype=float)
    small = beta < _SMALL_ANGLE_RAD
    safe = np.where(small, 1.0, beta)
    return np.where(small, 1.0 + beta**2 / 12.0, np.tan(0.5 * safe) / (0.5 * safe))


def _slerp(
    t1: NDArray[np.float64], t2: NDArray[np.float64], beta: NDArray[np.float64], u: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Tangent at fraction ``u`` ∈ [0, 1] of the arc from t₁ to t₂ (dogleg β); vectorised over the leading axis."""
    small = (beta < _SMALL_ANGLE_RAD)[..., None]
    sb = np.where(small[..., 0], 1.0, np.sin(beta))
    a = np.sin((1.0 - u) * beta) / sb
    b = np.sin(u * beta) / sb
    arc = a[..., None] * t1 + b[..., None] * t2
    lin = (1.0 - u)[..., None] * t1 + u[..., None] * t2
    out = np.where(small, lin, arc)
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def curvature_components(
    tm: NDArray[np.float64], kvec: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(θ, φ, θ', sin θ φ') of elements from their midpoint tangents ``tm`` (E, 3) and curvature vectors ``kvec``
    (E, 3): the curvature's components along the high-side h = ∂t/∂θ and the lateral l = ∂t/∂φ / sin θ (for
    θ = 0 they still span the normal plane)."""
    inc = np.arccos(np.clip(tm[:, 2], -1.0, 1.0))
    horiz = np.hypot(tm[:, 0], tm[:, 1])
    azi = np.where(horiz > 1e-12, np.arctan2(tm[:, 1], tm[:, 0]), 0.0)
    ci, si, ca, sa = np.cos(inc), np.sin(inc), np.cos(azi), np.sin(azi)
    h = np.stack([ci * ca, ci * sa, -si], axis=-1)
    lat = np.stack([-sa, ca, np.zeros_like(sa)], axis=-1)
    return inc, azi, np.einsum("ij,ij->i", kvec, h), np.einsum("ij,ij->i", kvec, lat)


@dataclass(frozen=True, eq=False)
class TrajectoryElements:
    """Elements of a trajectory between two MDs, listed from the top down (md increasing).

    Every element lies inside one survey interval, i.e. on one circular arc, so the values below are exact for
    the minimum-curvature well path. ``k_high_side`` and ``k_lateral`` are the components of the curvature vector
    dt/ds at the element midpoint on the high-side and the lateral (right-hand) unit vectors; they are
    dθ/ds and sin θ · dφ/ds, and k_high_side² + k_lateral² = (β/Δs)², the dogleg severity squared.

    Attributes:
        md_edges_m: element boundaries, length n + 1. # [m]
        tvd_edges_m: TVD at the boundaries. # [m]
        md_mid_m: element midpoints. # [m]
        ds_m: element lengths. # [m]
        dtvd_m: exact TVD change over each element, ∫cos θ ds. # [m]
        inclination_mid_rad: θ at the midpoints. # [rad]
        azimuth_mid_rad: φ at the midpoints (0 where θ = 0). # [rad]
        dogleg_rad: dogleg β over each element. # [rad]
        k_high_side_per_m: dθ/ds at the midpoints. # [rad/m]
        k_lateral_per_m: sin θ · dφ/ds at the midpoints. # [rad/m]
    """

    md_edges_m: NDArray[np.float64]  # [m]
    tvd_edges_m: NDArray[np.float64]  # [m]
    md_mid_m: NDArray[np.float64]  # [m]
    ds_m: NDArray[np.float64]  # [m]
    dtvd_m: NDArray[np.float64]  # [m]
    inclination_mid_rad: NDArray[np.float64]  # [rad]
    azimuth_mid_rad: NDArray[np.float64]  # [rad]
    dogleg_rad: NDArray[np.float64]  # [rad]
    k_high_side_per_m: NDArray[np.float64]  # [rad/m]
    k_lateral_per_m: NDArray[np.float64]  # [rad/m]

    @property
    def n_elements(self) -> int:
        """Number of elements."""
        return int(self.ds_m.size)

    @property
    def dinc_ds_rad_per_m(self) -> NDArray[np.float64]:
        """θ' = dθ/ds at the midpoints (the paper's eq. 2 θ'). # [rad/m]"""
        return self.k_high_side_per_m

    @property
    def dazi_ds_rad_per_m(self) -> NDArray[np.float64]:
        """φ' = dφ/ds at the midpoints; 0 where the hole is vertical (φ undefined). # [rad/m]"""
        s = np.sin(self.inclination_mid_rad)
        ok = s > 1e-12
        return np.where(ok, self.k_lateral_per_m / np.where(ok, s, 1.0), 0.0)

    @property
    def dogleg_severity_rad_per_m(self) -> NDArray[np.float64]:
        """κ = β/Δs per element. # [rad/m]"""
        return self.dogleg_rad / self.ds_m


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Survey stations and the minimum-curvature well path through them.

    Attributes:
        md_m: station measured depths, strictly increasing, starting at 0. # [m]
        inclination_deg: station inclinations θ in [0, 180]. # [deg]
        azimuth_deg: station azimuths φ from north, clockwise. # [deg]

    Derived (read-only arrays): ``north_m``, ``east_m``, ``tvd_m`` at the stations and ``dogleg_rad`` of each
    survey interval. Two stations with antiparallel tangents (β = 180°) have no minimum-curvature arc and are
    rejected.
    """

    md_m: NDArray[np.float64]  # [m]
    inclination_deg: NDArray[np.float64]  # [deg]
    azimuth_deg: NDArray[np.float64]  # [deg]
    north_m: NDArray[np.float64] = field(init=False, repr=False)  # [m]
    east_m: NDArray[np.float64] = field(init=False, repr=False)  # [m]
    tvd_m: NDArray[np.float64] = field(init=False, repr=False)  # [m]
    dogleg_rad: NDArray[np.float64] = field(init=False, repr=False)  # [rad] per survey interval
    _tangents: NDArray[np.float64] = field(init=False, repr=False)  # (n, 3) unit tangents at the stations

    def __post_init__(self) -> None:
        o = type(self).__name__
        arrs = {}
        for name in ("md_m", "inclination_deg", "azimuth_deg"):
            try:
                a = np.array(getattr(self, name), dtype=float).reshape(-1)
            except (TypeError, ValueError):
                raise ValueError(f"{o}.{name} must be a 1-D array of real numbers") from None
            if not np.all(np.isfinite(a)):
                raise ValueError(f"{o}.{name} must be finite, got non-finite values")
            arrs[name] = a
        md, inc, azi = arrs["md_m"], arrs["inclination_deg"], arrs["azimuth_deg"]
        if not (md.size == inc.size == azi.size):
            raise ValueError(
                f"{o}.md_m, inclination_deg and azimuth_deg must have the same length, "
                f"got {md.size}, {inc.size}, {azi.size}"
            )
        if md.size < 2:
            raise ValueError(f"{o}.md_m must hold at least 2 stations, got {md.size}")
        if md[0] != 0.0:
            raise ValueError(f"{o}.md_m must start at 0 m (the surface), got {md[0]!r}")
        if np.any(np.diff(md) <= 0.0):
            raise ValueError(f"{o}.md_m must be strictly increasing")
        if np.any(inc < 0.0) or np.any(inc > 180.0):
            raise ValueError(
                f"{o}.inclination_deg must be in [0, 180] deg, got values in [{inc.min()}, {inc.max()}]"
            )
        t = _unit_tangent(np.radians(inc), np.radians(azi))
        beta = _angle_between(t[:-1], t[1:])
        if np.any(beta > math.pi - 1e-6):
            k = int(np.argmax(beta))
            raise ValueError(f"{o}: stations {k} and {k + 1} have antiparallel tangents (dogleg 180 deg)")
        step = 0.5 * np.diff(md)[:, None] * (t[:-1] + t[1:]) * _ratio_factor(beta)[:, None]
        pos = np.vstack([np.zeros((1, 3)), np.cumsum(step, axis=0)])
        for name, val in (
            ("md_m", md),
            ("inclination_deg", inc),
            ("azimuth_deg", azi),
            ("north_m", pos[:, 0].copy()),
            ("east_m", pos[:, 1].copy()),
            ("tvd_m", pos[:, 2].copy()),
            ("dogleg_rad", beta),
            ("_tangents", t),
        ):
            object.__setattr__(self, name, _readonly(val))

    # ------------------------------------------------------------------ constructors
    @classmethod
    def vertical(cls, depth_m: float) -> Trajectory:
        """A vertical well from the surface to ``depth_m``."""
        positive("Trajectory.vertical", "depth_m", depth_m, "m")
        return cls(np.array([0.0, float(depth_m)]), np.zeros(2), np.zeros(2))

    @classmethod
    def build_and_hold(
        cls,
        kop_m: float,
        build_rate_deg_per_30m: float,
        hold_inclination_deg: float,
        td_m: float,
        azimuth_deg: float = 0.0,
    ) -> Trajectory:
        """Vertical to the kick-off point, a constant build to ``hold_inclination_deg``, then a straight hold.

        Args:
            kop_m: kick-off point MD, ≥ 0. # [m]
            build_rate_deg_per_30m: build rate, > 0. # [deg/30 m]
            hold_inclination_deg: inclination of the hold section, in [0, 180). # [deg]
            td_m: total depth MD, not above the end of the build. # [m]
            azimuth_deg: azimuth of the build and hold. # [deg]

        Raises:
            ValueError: bad ranges, or ``td_m`` before the end of the build.
        """
        o = "Trajectory.build_and_hold"
        non_negative(o, "kop_m", kop_m, "m")
        check_range(
            o, "build_rate_deg_per_30m", build_rate_deg_per_30m, 0.0, 90.0, lo_open=True, unit="deg/30 m"
        )
        check_range(o, "hold_inclination_deg", hold_inclination_deg, 0.0, 180.0, hi_open=True, unit="deg")
        check_range(o, "azimuth_deg", azimuth_deg, -360.0, 720.0, unit="deg")
        positive(o, "td_m", td_m, "m")
        eob = float(kop_m) + 30.0 * float(hold_inclination_deg) / float(build_rate_deg_per_30m)
        if td_m < eob - _MD_TOL_M:
            raise ValueError(f"{o}: td_m must be at or below the end of the build ({eob:g} m), got {td_m!r}")
        md_list, inc_list = [0.0], [0.0]
        for m, i in (
            (float(kop_m), 0.0),
            (eob, float(hold_inclination_deg)),
            (float(td_m), float(hold_inclination_deg)),
        ):
            if m - md_list[-1] > _MD_TOL_M:
                md_list.append(m)
                inc_list.append(i)
        md_a, inc_a = np.array(md_list), np.array(inc_list)
        return cls(md_a, inc_a, np.full(md_a.size, float(azimuth_deg)))

    # ------------------------------------------------------------------ queries
    @property
    def td_m(self) -> float:
        """Total (deepest) MD. # [m]"""
        return float(self.md_m[-1])

    def _locate(self, md: ArrayLike, name: str = "md") -> tuple[NDArray[np.float64], NDArray[np.intp]]:
        s = np.asarray(md, dtype=float)
        if not np.all(np.isfinite(s)) or np.any(s < -_MD_TOL_M) or np.any(s > self.td_m + 1e-6):
            raise ValueError(f"Trajectory.{name} must be finite and in [0, {self.td_m:g}] m")
        s = np.clip(s, 0.0, self.td_m)
        k = np.clip(np.searchsorted(self.md_m, s, side="right") - 1, 0, self.md_m.size - 2)
        return s, k

    def tangent_at(self, md: ArrayLike) -> NDArray[np.float64]:
        """Unit tangent (N, E, TVD components) at ``md``; shape ``md.shape + (3,)``."""
        s, k = self._locate(md)
        u = (s - self.md_m[k]) / (self.md_m[k + 1] - self.md_m[k])
        return _slerp(self._tangents[k], self._tangents[k + 1], self.dogleg_rad[k], u)

    def position_at(self, md: ArrayLike) -> NDArray[np.float64]:
        """(north, east, TVD) at ``md`` on the minimum-curvature path; shape ``md.shape + (3,)``. # [m]"""
        s, k = self._locate(md)
        t = self.tangent_at(s)
        t0 = self._tangents[k]
        ds = s - self.md_m[k]
        beta = _angle_between(t0, t)
        base = np.stack([self.north_m[k], self.east_m[k], self.tvd_m[k]], axis=-1)
        return base + 0.5 * ds[..., None] * (t0 + t) * _ratio_factor(beta)[..., None]

    def tvd_at(self, md: ArrayLike) -> NDArray[np.float64] | float:
        """True vertical depth at ``md`` (scalar in, float out). # [m]"""
        out = self.position_at(md)[..., 2]
        return float(out) if np.ndim(out) == 0 else out

    def inclination_at(self, md: ArrayLike) -> NDArray[np.float64]:
        """Inclination θ at ``md``. # [deg]"""
        t = self.tangent_at(md)
        return np.degrees(np.arccos(np.clip(t[..., 2], -1.0, 1.0)))

    def azimuth_at(self, md: ArrayLike) -> NDArray[np.float64]:
        """Azimuth φ at ``md`` in [0, 360); 0 where the hole is vertical. # [deg]"""
        t = self.tangent_at(md)
        return np.mod(np.degrees(np.arctan2(t[..., 1], t[..., 0])), 360.0)

    def elements(
        self,
        md_top_m: float,
        md_bottom_m: float,
        max_element_length_m: float = 5.0,
        breakpoints_m: ArrayLike = (),
    ) -> TrajectoryElements:
        """Split [md_top_m, md_bottom_m] into elements no longer than ``max_element_length_m``.

        Element boundaries include every survey station and every ``breakpoints_m`` value inside the range
        (e.g. string-section joints), so that each element lies on one arc and in one string section.

        Raises:
            ValueError: range outside [0, TD], empty range or non-positive element length.
        """
        o = "Trajectory.elements"
        check_range(o, "md_top_m", md_top_m, 0.0, self.td_m, unit="m")
        check_range(o, "md_bottom_m", md_bottom_m, float(md_top_m), self.td_m + 1e-6, lo_open=True, unit="m")
        positive(o, "max_element_length_m", max_element_length_m, "m")
        top, bot = float(md_top_m), min(float(md_bottom_m), self.td_m)
        bp = np.asarray(breakpoints_m, dtype=float).reshape(-1)
        cuts = np.concatenate([[top, bot], self.md_m, bp])
        cuts = np.unique(cuts[(cuts >= top) & (cuts <= bot)])
        cuts = cuts[np.concatenate([[True], np.diff(cuts) > _MD_TOL_M])]
        cuts[-1] = bot
        edges = [cuts[:1]]
        for a, b in itertools.pairwise(cuts):
            n = max(1, math.ceil((b - a) / float(max_element_length_m) - 1e-12))
            edges.append(np.linspace(a, b, n + 1)[1:])
        md_e = np.concatenate(edges)
        mid = 0.5 * (md_e[:-1] + md_e[1:])
        ds = np.diff(md_e)
        # each element lies inside the survey interval of its midpoint
        _, k = self._locate(mid)
        L = self.md_m[k + 1] - self.md_m[k]
        t1, t2, bk = self._tangents[k], self._tangents[k + 1], self.dogleg_rad[k]
        ta = _slerp(t1, t2, bk, (md_e[:-1] - self.md_m[k]) / L)
        tb = _slerp(t1, t2, bk, (md_e[1:] - self.md_m[k]) / L)
        tm = _slerp(t1, t2, bk, (mid - self.md_m[k]) / L)
        beta_e = _angle_between(ta, tb)
        dtvd = 0.5 * ds * (ta[:, 2] + tb[:, 2]) * _ratio_factor(beta_e)
        # curvature vector at the midpoint: (t_b − t_a)/Δs scaled from chord to arc, (β/2)/sin(β/2)
        small = beta_e < _SMALL_ANGLE_RAD
        scale = np.where(
            small, 1.0 + beta_e**2 / 24.0, (0.5 * beta_e) / np.sin(np.where(small, 1.0, 0.5 * beta_e))
        )
        kvec = (tb - ta) / ds[:, None] * scale[:, None]
        inc, azi, k_hi, k_lat = curvature_components(tm, kvec)
        tvd_edges = self.position_at(md_e)[:, 2]
        return TrajectoryElements(
            md_edges_m=_readonly(md_e),
            tvd_edges_m=_readonly(tvd_edges),
            md_mid_m=_readonly(mid),
            ds_m=_readonly(ds),
            dtvd_m=_readonly(dtvd),
            inclination_mid_rad=_readonly(inc),
            azimuth_mid_rad=_readonly(azi),
            dogleg_rad=_readonly(beta_e),
            k_high_side_per_m=_readonly(k_hi),
            k_lateral_per_m=_readonly(k_lat),
        )
