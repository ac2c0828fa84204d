"""The estimator in the loop: which observer turns the rig's measurements into the observation's estimate rows.

``DrillingEnvConfig(estimator=...)`` takes

* ``"kf_paper"`` (default): the paper's Kalman filter (eqs. 30–47) as a compiled batch kernel — the fast path;
* any other causal name of :data:`drill_env.estimation.observers.OBSERVERS` (``kf_tuned``, ``ukf``, ``pf``,
  ``alpha_beta``, ``raw_diff_md``, …), ``module:Class`` or the name of an installed entry point of the group
  ``drill_env.observers`` (:func:`~drill_env.estimation.observers.registry.resolve_observer`): one observer object
  per env, stepped from Python at the sensor rate;
* a user object with the observer interface (:mod:`drill_env.estimation.observers.base`: ``reset()``,
  ``step(y)``, ``rop_m_per_s``, ``dz_bit_m``, ``x``, ``P``, optionally ``state_fields``): it is copied once per env
  (``copy.deepcopy``); or a zero-argument callable (a class) that builds one.

Every observer but the compiled default is bound to the env's sensing before its first sample
(:func:`env_sensor_spec`: the sensor period, the measurement fields of the env's sensors, the bit radius and the
string's compliances; :func:`~drill_env.estimation.observers.base.bind_observer`): one that cannot serve it fails
at ``gym.make`` with an error naming it. Each sample reaches it with the whole measurement
(:class:`EnvMeasurements`: :data:`~drill_env.estimation.spec.MEASUREMENT_TABLE` from the sensed channels, the rig's
corrected and naive WOB, the pump rate), in ``self.measurement`` during ``update``.

Every estimator fills the same five estimate rows per env (:data:`ESTIMATE_FIELDS`): ROP [m/s], its standard
deviation, Δz_bit [m], ΔL_dyn [m] and its standard deviation. Fill values: an observer without a covariance
(``P is None``; or without a ΔL_dyn state, for the ΔL_dyn row) reports the standard deviation :data:`NO_STD`
(−1, "not reported": the observation shows −1, never a 0 that would read as "certain"); an observer without a
ΔL_dyn state (no ``"dl_dyn_m"`` in ``state_fields``) reports the step's mean of the sensed ΔL_dyn (y2, eq. 22) as
its ΔL_dyn. An observer that returns a non-finite estimate fails at that step with a ``ValueError`` naming it.
"""

from __future__ import annotations

import copy
import functools
import math
from typing import Any

import numba as nb
import numpy as np

from drill_env.estimation.rop_kf import default_P0, q_at_rate, rop_kf_run, rop_model
from drill_env.estimation.spec import (
    DERIVED_TABLE,
    DOWNHOLE_FIELDS,
    SURFACE_FIELDS,
    SensorSpec,
    empty_measurements,
)
from drill_env.sensing.channels import CH, DOWNHOLE_TABLE, SURFACE_TABLE
from drill_env.tables import names
from drill_env.units import KN

ESTIMATE_FIELDS = ("rop_m_per_s", "rop_std_m_per_s", "dz_bit_m", "dl_dyn_m", "dl_dyn_std_m")
N_EST = len(ESTIMATE_FIELDS)
DEFAULT_ESTIMATOR = "kf_paper"
NO_STD = -1.0  # the standard-deviation rows of an observer that reports none (in any unit: negative = none)


@functools.lru_cache(maxsize=1)
def causal_observers() -> tuple[str, ...]:
    """Registry names usable in the loop (every observer but the offline RTS smoother)."""
    from drill_env.estimation.observers import OBSERVERS, make_observer

    return tuple(n for n in OBSERVERS if not getattr(make_observer(n, 0.01), "offline", False))


def check_estimator(value: Any, owner: str = "DrillingEnvConfig") -> None:
    """Raise ``ValueError`` unless ``value`` is a causal observer name (registry, ``module:Class``, entry point),
    an observer object or a factory."""
    if isinstance(value, str):
        from drill_env.estimation.observers.registry import resolve_observer

        names = causal_observers()
        try:
            entry = resolve_observer(value)
        except ValueError as exc:
            raise ValueError(
                f"{owner}.estimator must be one of {names}, module:Class, an entry point of drill_env.observers "
                f"or an observer object, got {value!r} ({exc})"
            ) from None
        if entry.offline:
            raise ValueError(
                f"{owner}.estimator must be one of {names} (causal observers), module:Class or an observer "
                f"object, got the offline {value!r}"
            )
        return
    obj = value
    if _is_factory(value):
        return  # a factory: checked when called
    missing = [m for m in ("reset", "step", "rop_m_per_s", "dz_bit_m") if not hasattr(obj, m)]
    if missing:
        raise ValueError(
            f"{owner}.estimator: {type(obj).__name__} lacks {missing} of the observer interface "
            "(reset(), step(y), rop_m_per_s, dz_bit_m; see drill_env.estimation.observers.base)"
        )


def _is_factory(value: Any) -> bool:
    """A class, or a callable that is not itself an observer."""
    return isinstance(value, type) or (callable(value) and not hasattr(value, "step"))


def _maker(factory: Any, dt_s: float) -> Any:
    """A no-argument callable building one observer: ``factory`` itself, or ``factory(dt_s=dt_s)`` when it takes a
    ``dt_s`` without a default (an observer class written the registry's way, ``__init__(self, dt_s, ...)``):
    built at the sensors' period. The signature is read once, not once per env."""
    import functools
    import inspect

    try:
        # a class's __init__ (an Observer's __new__ takes *args and would hide it)
        target: Any = factory
        p = inspect.signature(target.__init__ if isinstance(factory, type) else target).parameters.get("dt_s")
    except (TypeError, ValueError):  # no signature to read (a builtin): call it as it is
        p = None
    if p is not None and p.default is inspect.Parameter.empty and p.kind != inspect.Parameter.POSITIONAL_ONLY:
        return functools.partial(factory, dt_s=dt_s)
    return factory


@nb.njit(cache=True, inline="always")
def _kf_row(e, x, P, i):
    """Estimate row ``e`` of the compiled KF's env ``i``: (ROP, √P₀₀, Δz_bit, ΔL_dyn, √P₂₂)."""
    e[0], e[1], e[2] = x[i, 0], math.sqrt(max(P[i, 0, 0], 0.0)), x[i, 1]
    e[3], e[4] = x[i, 2], math.sqrt(max(P[i, 2, 2], 0.0))


@nb.njit(cache=True)
def kf_estimates(x, P, ids, est):
    """Estimate rows ``est`` (B, 5) of the compiled KF for envs ``ids``."""
    for j in range(ids.shape[0]):
        i = ids[j]
        _kf_row(est[i], x, P, i)


@nb.njit(cache=True, inline="always")
def kf_rows(x, P, state):
    """The compiled KF's estimate rows into the env records' ``est`` (all envs of these views)."""
    for i in range(state.shape[0]):
        _kf_row(state[i].est, x, P, i)


class PaperKF:
    """The paper's Kalman filter for B envs, compiled (the default estimator)."""

    name = DEFAULT_ESTIMATOR

    def __init__(self, n_envs: int, dt_s: float, q: Any = None, r: Any = None) -> None:
        _, _, Q, R = (np.ascontiguousarray(a) for a in rop_model(dt_s, q, r))
        if q is None:  # the paper's Q is per 0.01 s step: keep its per-second intensity at other rates
            Q = q_at_rate(Q, dt_s)
        self.dt_s, self.Q, self.R = (
            float(dt_s),
            Q,
            R,
        )  # A and C are built inside the structured kernel from Δt
        self.P0 = default_P0()
        self.x = np.zeros((n_envs, 4))
        self.P = np.repeat(self.P0[None], n_envs, 0)
        self._all = np.arange(n_envs)

    def bind(self, spec: SensorSpec) -> None:
        """Nothing to rebuild: the compiled filter is built at the sensor period (checked)."""
        if not math.isclose(spec.dt_s, self.dt_s, rel_tol=1e-9):
            raise ValueError(
                f"estimator 'kf_paper' built for {self.dt_s:g} s, sensors sample every {spec.dt_s:g} s"
            )

    def reset(self, ids: np.ndarray, est: np.ndarray) -> None:
        self.x[ids] = 0.0
        self.P[ids] = self.P0
        kf_estimates(self.x, self.P, ids, est)

    def run(self, y: np.ndarray, est: np.ndarray) -> None:
        """Filter every env's samples y (B, S, 2) in place (eqs. 41–47) and write the estimate rows."""
        rop_kf_run(self.x, self.P, self.dt_s, self.Q, self.R, y, np.empty((0, 0, 4)), False)
        kf_estimates(self.x, self.P, self._all, est)


class ObserverBank:
    """One observer object per env, stepped sample by sample (registry names other than the default, and user
    observers)."""

    def __init__(self, n_envs: int, dt_s: float, estimator: Any) -> None:
        if isinstance(estimator, str):
            from drill_env.estimation.observers.registry import resolve_observer

            entry = resolve_observer(estimator)
            self.name = entry.label
            self.observers = [entry.build(dt_s) for _ in range(n_envs)]
        elif _is_factory(estimator):
            make = _maker(estimator, dt_s)
            self.observers = [make() for _ in range(n_envs)]
            check_estimator(self.observers[0])
            self.name = getattr(self.observers[0], "name", type(self.observers[0]).__name__)
        else:
            self.observers = [copy.deepcopy(estimator) for _ in range(n_envs)]
            self.name = getattr(estimator, "name", type(estimator).__name__)
        fields = tuple(getattr(self.observers[0], "state_fields", ()))
        self._dl = fields.index("dl_dyn_m") if "dl_dyn_m" in fields else -1
        self._dl_held = np.zeros(n_envs)
        self.spec: SensorSpec | None = None

    def bind(self, spec: SensorSpec) -> None:
        """Bind every observer to the env's sensing (ValueError naming the observer when it cannot serve it)."""
        from drill_env.estimation.observers.base import bind_observer

        for o in self.observers:
            bind_observer(o, spec, self.name)
        self.spec = spec

    def _read(self, i: int, y_step: np.ndarray | None, est: np.ndarray) -> None:
        o = self.observers[i]
        try:
            rop, dz = float(o.rop_m_per_s), float(o.dz_bit_m)
        except (TypeError, ValueError):
            raise ValueError(
                f"estimator {self.name!r}: rop_m_per_s and dz_bit_m must be floats, got "
                f"{getattr(o, 'rop_m_per_s', None)!r}, {getattr(o, 'dz_bit_m', None)!r}"
            ) from None
        P = getattr(o, "P", None)
        if self._dl >= 0:
            dl = float(np.asarray(o.x, dtype=np.float64).reshape(-1)[self._dl])
        else:
            if y_step is not None:
                v = y_step[:, 1]
                v = v[np.isfinite(v)]
                if v.size:
                    self._dl_held[i] = float(v.mean())
            dl = float(self._dl_held[i])
        if P is None:
            rop_std = dl_std = NO_STD
        else:
            P = np.asarray(P, dtype=np.float64)
            rop_std = math.sqrt(max(float(P[0, 0]), 0.0))
            dl_std = math.sqrt(max(float(P[self._dl, self._dl]), 0.0)) if self._dl >= 0 else NO_STD
        row = (rop, rop_std, dz, dl, dl_std)
        if not all(math.isfinite(v) for v in row):
            raise ValueError(
                f"estimator {self.name!r} returned a non-finite estimate for env {i}: "
                f"{dict(zip(ESTIMATE_FIELDS, row, strict=True))}"
            )
        est[i] = row

    def reset(self, ids: np.ndarray, est: np.ndarray) -> None:
        for i in ids:
            self.observers[i].reset()
            self._dl_held[i] = 0.0
            self._read(int(i), None, est)

    def run(self, y: np.ndarray, est: np.ndarray, rec: np.ndarray | None = None) -> None:
        """Step every env's observer through its samples y (B, S, 2) with the measurement records ``rec`` (B, S)
        (all NaN when None) and write the estimate rows."""
        from drill_env.estimation.observers.base import feed

        missing = np.isnan(y).all(axis=2)
        if rec is None:
            rec = empty_measurements(y.shape[:2])
        for i, o in enumerate(self.observers):
            try:
                for k in range(y.shape[1]):
                    feed(o, None if missing[i, k] else y[i, k], rec[i, k])
            except Exception as exc:
                raise ValueError(f"estimator {self.name!r} failed in step(y) for env {i}: {exc}") from exc
            self._read(i, y[i], est)


_SURFACE = tuple(zip(SURFACE_FIELDS, (getattr(CH, n) for n in names(SURFACE_TABLE)),
                     (f.reading_scale for f in SURFACE_TABLE), strict=True))  # fmt: skip
_DOWNHOLE = tuple(zip(DOWNHOLE_FIELDS, (getattr(CH, n) for n in names(DOWNHOLE_TABLE)),
                      (f.reading_scale for f in DOWNHOLE_TABLE), strict=True))  # fmt: skip


def env_channels(has_downhole: bool) -> tuple[str, ...]:
    """The measurement fields the env fills: the derived ones, the surface readings, the sub's with one."""
    return names(DERIVED_TABLE) + SURFACE_FIELDS + (DOWNHOLE_FIELDS if has_downhole else ())


def env_sensor_spec(sim: Any) -> SensorSpec:
    """The :class:`~drill_env.estimation.spec.SensorSpec` of a :class:`~drill_env.envs.batch.BatchDrillingSim`:
    its sensor period, the fields of its sensors, the bit radius and the (lumped view of the) string's axial and
    torsional compliance 1/K_a, 1/K_t; the downhole sub's frame period."""
    p = sim.S["params"][0]
    has_dh = sim.n_ch > len(SURFACE_FIELDS)
    periods = {}
    if has_dh:
        for ch, f in zip(sim.config.sensors.downhole, DOWNHOLE_FIELDS, strict=True):
            if ch.sample_period_s is not None:
                periods[f] = float(ch.sample_period_s)
    return SensorSpec(
        dt_s=float(sim.bank.sample_period_s), channels=env_channels(has_dh), bit_radius_m=float(p["bit"]["radius"]),
        axial_compliance_m_per_n=1.0 / float(p["ka"]), torsional_compliance_rad_per_nm=1.0 / float(p["kt"]),
        periods=periods, source="env",
    )  # fmt: skip


class EnvMeasurements:
    """The measurement records (B, S) of one control step of the env, filled from its buffers (module docstring).

    Fields (driller's units): time of each sample since reset, the period, the measured depth (y1 + MD_initial −
    ΔL_static, heave compensated like y1), ΔL_dyn = y2, the readings of every sensed channel, the rig's corrected
    WOB (W_s − hook load on the lumped string; on the distributed string the paper's correction of the step,
    ``wob_corrected_n``, shifted by each sample's hook load about the step mean), the weight indicator's naive WOB
    (its tare minus the hook load) and the scenario's pump rate while drilling (0 otherwise).
    """

    def __init__(self, n_envs: int, n_samples: int, n_channels: int) -> None:
        self.rec = empty_measurements((n_envs, n_samples))
        self.n_ch = n_channels
        self.k = np.arange(1, n_samples + 1, dtype=np.float64)

    def fill(self, sim: Any, meas: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The records of this step from the sensed samples ``meas`` (B, S, C) and y (B, S, 2); a view, reused."""
        r, S = self.rec, sim.S
        dt = float(sim.bank.sample_period_s)
        r["t_s"] = S["time_s"][:, None] + self.k[None, :] * dt
        r["dt_s"] = dt
        r["md_m"] = y[:, :, 0] + (sim.hole_depth0_m - sim.dl_static_m)
        r["dl_dyn_m"] = y[:, :, 1]
        for field, ch, scale in _SURFACE + (_DOWNHOLE if self.n_ch > len(_SURFACE) else ()):
            r[field] = meas[:, :, ch] * scale
        hl = meas[:, :, CH.hookload_n]
        r["wob_naive_kn"] = (S["hl_tare_n"][:, None] - hl) / KN
        if sim.distributed:  # the step's corrected WOB, each sample's hook load about the step mean
            ok = np.isfinite(hl)
            n = np.maximum(ok.sum(axis=1), 1)
            mean = np.where(ok.any(axis=1), np.where(ok, hl, 0.0).sum(axis=1) / n, np.nan)
            tare = S["wob_corrected_n"] + mean
        else:  # vertical and drag-free: the correction is W_s − hook load
            tare = S["params"]["ws"]
        r["wob_kn"] = (tare[:, None] - hl) / KN
        from drill_env.envs.state import PHASE_DRILLING  # (state imports this module)

        drilling = S["phase"] == PHASE_DRILLING
        r["pump_m3_per_s"] = np.where(drilling, sim.pump_m3_per_s, 0.0)[:, None]
        return r


def make_estimator(
    spec: Any, n_envs: int, dt_s: float, q: Any = None, r: Any = None
) -> PaperKF | ObserverBank:
    """The estimator of a config: :class:`PaperKF` for ``"kf_paper"``, else an :class:`ObserverBank`."""
    check_estimator(spec)
    if isinstance(spec, str):
        from drill_env.estimation.observers.registry import ALIASES

        if ALIASES.get(spec, spec) == DEFAULT_ESTIMATOR:
            return PaperKF(n_envs, dt_s, q, r)
    return ObserverBank(n_envs, dt_s, spec)
