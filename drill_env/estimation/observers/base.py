"""The observer interface: what every ROP observer offers, and the base class that writes the common part.

The interface (what a consumer — the benchmark, the replay, the env of issue 10 — may rely on)
---------------------------------------------------------------------------------------------
An observer is fed the paper's measurement vector y = [MD̃, ΔL_dyn] (eqs. 35, 22, 38–40) one sample per sample
period Δt:

* y1 = MD̃ [m], the measured-depth change corrected for static elongation, = Δz_bit − ΔL_dyn (eq. 35);
* y2 = ΔL_dyn [m], the dynamic elongation derived from the hook load (eq. 22).

Any object with these members is an observer (:class:`ObserverLike` states them as a typing protocol):

* ``reset()`` — back to the initial state, as after construction;
* ``step(y)`` — advance one sample period. ``y`` is a length-2 sequence/array of floats, ``None`` (no sample
  at all) or has NaN entries (that channel missing); a missing sample means pure prediction. Returns a copy of
  ``x``. ``ValueError`` for anything else (wrong length, infinite values, not numbers);
* ``x`` — the state vector (a 1-d float array; its fields named in ``state_fields``, ROP first);
* ``P`` — the state covariance, an (n, n) array matching ``x``, **or None for an observer without one**;
* ``rop_m_per_s`` — the ROP estimate [m/s] as a float;
* ``dz_bit_m`` — the estimate of the bit-depth change Δz_bit since the start [m] as a float (the corrected
  measured depth, eq. 24).

An observer without a covariance (the model-free baselines here) reports exactly this and nothing else: ``P``
is ``None``, ``rop_depth_cov()`` is ``None``, ``has_covariance`` is False, ``nis`` is NaN and ``nis_dof`` 0.
It never fills in a zero or NaN matrix. A consumer that shows a standard deviation (the env's observation rows)
must test ``P is None`` and use a fill value of its own, documented where it is used.

Binding and the whole measurement
---------------------------------
Before its first sample every observer is bound to the sensing it will see: ``bind(spec)`` with a
:class:`~drill_env.estimation.spec.SensorSpec` (sample period ``dt_s``, the measurement fields present, bit
radius, string compliance). The env (single and vector), the replay and the benchmarks call it (through
:func:`bind_observer`). :meth:`Observer.bind` rebuilds an observer built for another period with the spec's
(its constructor is called again with ``dt_s`` replaced and its other arguments kept), so that after binding
``observer.dt_s`` is the sensor period; it refuses, naming the observer, what it cannot serve: a period the
constructor does not take, or measurement fields in ``requires`` that the source lacks. A subclass may extend
``bind`` (call ``super().bind(spec)``) to read configuration values or to refuse more. An object without a
``bind`` method is accepted only with a ``dt_s`` equal to the spec's.

During ``update(y, ok)`` (and ``predict()``) ``self.measurement`` is the current sample as named fields
(:data:`~drill_env.estimation.spec.MEASUREMENT_TABLE`: ``t_s``, ``dt_s``, ``md_m``, ``dl_dyn_m``, ``wob_kn``,
``wob_naive_kn``, ``pump_m3_per_s``, ``hookload_kn``, ``torque_knm``, ``rpm``, the downhole ``wob_dh_kn``,
``tob_dh_knm``, ``bit_rpm_dh``, …), NaN where the source lacks a channel. A source passes it with
``step(y, measurement)`` (:func:`feed` for any observer object); without one it stays all NaN.

Optional members, which :class:`Observer` provides: ``name`` (registry name), ``description``, ``dt_s``,
``rop_m_per_h``, ``rop_depth_cov()`` (2×2 covariance of (ROP, Δz_bit) for NEES, or None), ``nis`` / ``nis_dof``
(normalised innovation squared eᵀ S⁻¹ e of the last update and its degrees of freedom; NaN / 0 without an
update; model-based observers compute it only when built with ``track_nis=True``), ``offline`` (True for an
observer whose best estimate needs the whole record, the RTS smoother, whose ``smoothed()`` returns it).

Writing an observer with the base class
---------------------------------------
Subclass :class:`Observer`; in the constructor call ``super().__init__(dt_s, track_nis=...)``, set ``_x0``
(default zeros, one per ``state_fields``) and ``_P0`` (default None: no covariance), check your parameters, and
end with ``self.reset()``. Then write

* ``predict()`` — one sample period without a measurement (the time update), on ``self._x`` / ``self._P``;
* ``update(y, ok)`` — correct the predicted state with the sample: ``y`` a float array (2,), NaN where a
  channel is missing, ``ok`` the (2,) bool mask of the channels present (at least one). Both arrays are
  buffers reused at the next step: copy what you keep.

The template :meth:`Observer.step` parses y, calls ``predict()`` alone for a missing sample and
``predict_update(y, ok)`` (= ``predict()`` then ``update(y, ok)``) otherwise, keeps ``nis`` and returns the
copy of ``x``; :meth:`Observer.reset` restores ``x`` and ``P`` from ``_x0`` / ``_P0`` and calls the hook
``start()`` for any other state. Optional hooks: ``predict_update`` (override when prediction and correction
are one compiled call), ``innovation_nis(y, ok)`` (the NIS of the coming update, from the state before the
prediction; or set ``self.nis`` inside ``update``). Parameters are checked with :func:`check_real` and
:func:`check_int` (one implementation, in :mod:`drill_env.params._validate`): the error names
``ClassName.parameter`` and the allowed range.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, ClassVar, Protocol, cast, runtime_checkable

import numpy as np

from drill_env.estimation.spec import SensorSpec, no_measurement
from drill_env.params._validate import check_int, check_real
from drill_env.physics.depth import corrected_md_c
from drill_env.units import M_PER_H

__all__ = [
    "DepthSignal",
    "Observer",
    "ObserverLike",
    "bind_observer",
    "check_int",
    "check_real",
    "check_state",
    "feed",
    "parse_measurement",
]

N_MEAS = 2
NO_SAMPLE = np.zeros(N_MEAS, dtype=np.bool_)  # the ``ok`` mask of a missing sample (never written)

# eq. (24) relative to the start, Δz_bit = MD̃ + ΔL_dyn (MD̃ already holds the static part): the one compiled
# implementation, called as plain Python here (per sample, where a compiled call would cost more than it does)
_corrected_depth = corrected_md_c.py_func


def parse_measurement(owner: str, y: object) -> tuple[float, float]:
    """(y1, y2) as floats with NaN for a missing entry; ``None`` is both missing.

    Raises:
        ValueError: if y is not two real numbers or holds an infinite value.
    """
    if y is None:
        return math.nan, math.nan
    if type(y) is np.ndarray and y.dtype == np.float64 and y.shape == (N_MEAS,):  # the sources' own rows
        y1, y2 = float(y[0]), float(y[1])
    else:
        try:
            arr = np.asarray(y, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"{owner}.step: y must be [MD̃ m, ΔL_dyn m] (two real numbers) or None") from None
        if arr.size != N_MEAS:
            raise ValueError(f"{owner}.step: y must have 2 values [MD̃ m, ΔL_dyn m], got shape {arr.shape}")
        y1, y2 = float(arr.flat[0]), float(arr.flat[1])
    if math.isinf(y1) or math.isinf(y2):
        raise ValueError(f"{owner}.step: y must be finite or NaN (missing), got an infinite value")
    return y1, y2


def check_state(
    owner: str, x0: object, P0: object, n: int, P_default: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Initial state (n,) (default zeros) and covariance (n, n) (default ``P_default``) as checked copies.

    Raises:
        ValueError: naming ``owner.x0`` / ``owner.P0`` for a wrong shape, a non-finite entry or a P0 that is not
            symmetric positive semi-definite.
    """
    x = np.zeros(n) if x0 is None else np.asarray(x0, dtype=np.float64)
    if x.shape != (n,) or not np.all(np.isfinite(x)):
        raise ValueError(f"{owner}.x0 must be {n} finite values, got {x0!r}")
    P = P_default if P0 is None else np.asarray(P0, dtype=np.float64)
    if P.shape != (n, n) or not np.all(np.isfinite(P)):
        raise ValueError(
            f"{owner}.P0 must be a finite ({n}, {n}) matrix, got shape {np.shape(cast(Any, P0))}"
        )
    if not np.allclose(P, P.T) or np.linalg.eigvalsh(0.5 * (P + P.T)).min() < 0:
        raise ValueError(f"{owner}.P0 must be symmetric positive semi-definite")
    return x.copy(), P.copy()


class DepthSignal:
    """The depth signal the kinematic observers differentiate.

    ``corrected=True``: Δz_bit ≈ y1 + y2 = MD̃ + ΔL_dyn (eq. 24, both elongations corrected), with the last
    ΔL_dyn held when only y2 is missing; ``corrected=False``: y1 alone (measured depth with the static
    correction only, the "raw" depth the paper improves on). Returns NaN when y1 is missing.
    """

    __slots__ = ("corrected", "last_dl")

    def __init__(self, corrected: bool) -> None:
        self.corrected = bool(corrected)
        self.last_dl = 0.0

    def reset(self) -> None:
        self.last_dl = 0.0

    def __call__(self, y1: float, y2: float) -> float:
        if not self.corrected:
            return y1
        if y2 == y2:  # finite (parse_measurement excludes inf)
            self.last_dl = y2
        return _corrected_depth(y1, 0.0, self.last_dl)


@runtime_checkable
class ObserverLike(Protocol):
    """The members a consumer may rely on (module docstring); :class:`Observer` subclasses have them all."""

    def reset(self) -> None: ...

    def step(self, y: object | None) -> np.ndarray: ...

    @property
    def x(self) -> np.ndarray: ...

    @property
    def P(self) -> np.ndarray | None: ...

    @property
    def rop_m_per_s(self) -> float: ...

    @property
    def dz_bit_m(self) -> float: ...


class Observer:
    """Base class: one ROP observer fed one sample per ``dt_s``; the template of ``reset`` and ``step``.

    A subclass writes ``predict()`` and ``update(y, ok)`` (module docstring), its parameters and ``_x0`` /
    ``_P0``. Class attributes: ``name`` (the registry name of the default configuration), ``description`` (one
    line for the leaderboard), ``variants`` (descriptions of the registry's other configurations of the class,
    by registry name), ``fixed`` (the keyword arguments each registry name fixes), ``offline``, ``state_fields``.
    The registry (:mod:`drill_env.estimation.observers.registry`) finds every class of this package that sets
    ``name``: a new observer is its module and its test.

    Args:
        dt_s: sample period Δt [s], in (0, 60].
        track_nis: compute :attr:`nis` at every update (model-based observers; costs a little).
    """

    name: str = "observer"
    description: ClassVar[str] = ""
    variants: ClassVar[Mapping[str, str]] = {}
    fixed: ClassVar[
        Mapping[str, Mapping[str, Any]]
    ] = {}  # registry name -> keyword arguments that name fixes
    offline: ClassVar[bool] = False
    state_fields: tuple[str, ...] = ("rop_m_per_s", "dz_bit_m")
    requires: ClassVar[tuple[str, ...]] = ()  # measurement fields the observer cannot work without

    def __new__(cls, *args: Any, **kwargs: Any) -> Observer:
        obj = super().__new__(cls)
        obj._init_args = (args, kwargs)  # what bind() calls the constructor with again at another period
        return obj

    def __init__(self, dt_s: float, *, track_nis: bool = False) -> None:
        cls = type(self)
        self.owner = cls.__name__
        if cls.step is Observer.step and (
            cls.predict is Observer.predict
            or (cls.update is Observer.update and cls.predict_update is Observer.predict_update)
        ):
            raise TypeError(f"{self.owner} must implement predict() and update(y, ok) (or predict_update)")
        self.dt_s = check_real(self.owner, "dt_s", dt_s, 0.0, 60.0, lo_open=True, unit="s")
        if not isinstance(track_nis, bool):
            raise ValueError(f"{self.owner}.track_nis must be a bool, got {track_nis!r}")
        self.track_nis = track_nis
        self.nis = math.nan
        self.nis_dof = 0
        self._yb = np.empty((1, N_MEAS))  # the sample as a batch of one (for the compiled kernels) …
        self._y = self._yb[0]  # … and as a vector (a view)
        self._ok = np.zeros(N_MEAS, dtype=np.bool_)
        self._x0 = np.zeros(len(self.state_fields))
        self._P0: np.ndarray | None = None
        self._x = self._x0.copy()
        self._P: np.ndarray | None = None
        self.measurement: Any = no_measurement()
        self.spec: SensorSpec | None = None

    @classmethod
    def describe(cls, name: str) -> str:
        """Description of the registry configuration ``name`` of this class (KeyError if it is not one)."""
        if name in cls.variants:
            return cls.variants[name]
        if name != cls.name:
            raise KeyError(f"{cls.__name__} has no configuration {name!r} (name or variants)")
        return cls.description

    # -- template -----------------------------------------------------------------------------------------
    def reset(self) -> None:
        """Back to the initial state (as after construction)."""
        self.nis, self.nis_dof = math.nan, 0
        self._x = self._x0.copy()
        self._P = None if self._P0 is None else self._P0.copy()
        self.start()

    def bind(self, spec: SensorSpec) -> None:
        """Bind to the sensing of ``spec`` before the first sample (module docstring): rebuild at its period
        when it differs, check ``requires``, keep ``spec`` and reset.

        Raises:
            ValueError: naming the observer, for a period its constructor does not take or missing fields.
        """
        owner = getattr(self, "owner", type(self).__name__)  # a subclass may skip Observer.__init__
        if not isinstance(spec, SensorSpec):
            raise ValueError(f"{owner}.bind: spec must be a SensorSpec, got {type(spec).__name__}")
        label = getattr(self, "name", owner)
        if not math.isclose(spec.dt_s, self.dt_s, rel_tol=1e-9, abs_tol=0.0):
            self._rebuild(spec.dt_s, label)
        missing = spec.missing(self.requires)
        if missing:
            raise ValueError(
                f"observer {label!r} needs the measurement field(s) {missing}, which this source "
                f"({spec.source or 'unnamed'}) does not provide (it has {list(spec.channels)})"
            )
        self.spec = spec
        self.reset()

    def _rebuild(self, dt_s: float, label: str) -> None:
        """Call the constructor again with ``dt_s`` and the other arguments it was given."""
        import inspect

        init = type(self).__init__
        args, kwargs = getattr(self, "_init_args", ((), {}))
        try:
            sig = inspect.signature(init)
            ba = sig.bind(self, *args, **kwargs)
        except (TypeError, ValueError):
            ba = None
        if ba is None or "dt_s" not in sig.parameters:
            raise ValueError(
                f"observer {label!r} was built for a sample period of {self.dt_s:g} s but the sensors sample "
                f"every {dt_s:g} s, and its constructor takes no dt_s to rebuild it: take dt_s in __init__ "
                "or override bind(spec)"
            )
        ba.arguments["dt_s"] = dt_s
        name = self.__dict__.get("name")
        init(*ba.args, **ba.kwargs)
        self._init_args = (tuple(ba.args[1:]), dict(ba.kwargs))
        if name is not None:
            self.name = name

    def step(self, y: object | None, measurement: Any = None) -> np.ndarray:
        """Advance one sample period with ``y`` = [MD̃, ΔL_dyn] (None / NaN = missing) and, when given, the
        whole sample ``measurement`` (a :data:`~drill_env.estimation.spec.MEASUREMENT_DTYPE` record, kept in
        ``self.measurement``); returns a copy of ``x``."""
        if measurement is not None:
            self.measurement = measurement
        y1, y2 = parse_measurement(self.owner, y)
        has1, has2 = y1 == y1, y2 == y2
        yv, ok = self._y, self._ok
        yv[0], yv[1] = y1, y2
        ok[0], ok[1] = has1, has2
        if has1 or has2:
            if self.track_nis:
                self.nis, self.nis_dof = self.innovation_nis(yv, ok)
            self.predict_update(yv, ok)
        else:
            self.nis, self.nis_dof = math.nan, 0
            self.predict()
        return self.x.copy()

    # -- hooks ------------------------------------------------------------------------------------------------
    def start(self) -> None:
        """Reset the state beyond ``x`` and ``P`` (buffers, generators); called by :meth:`reset`."""

    def predict(self) -> None:
        """One sample period without a measurement (the time update)."""
        raise NotImplementedError(f"{self.owner}.predict")

    def update(self, y: np.ndarray, ok: np.ndarray) -> None:
        """Correct the predicted state with ``y`` (2,) (NaN where ``ok`` (2,) is False; one channel at least)."""
        raise NotImplementedError(f"{self.owner}.update")

    def predict_update(self, y: np.ndarray, ok: np.ndarray) -> None:
        """One sample period with a sample: :meth:`predict`, then :meth:`update`."""
        self.predict()
        self.update(y, ok)

    def innovation_nis(self, y: np.ndarray, ok: np.ndarray) -> tuple[float, int]:
        """(NIS, dof) of the coming update from the state before the prediction; (NaN, 0) if not defined."""
        return math.nan, 0

    # -- state ------------------------------------------------------------------------------------------------
    @property
    def x(self) -> np.ndarray:
        """State vector (fields in ``state_fields``)."""
        return self._x

    @property
    def P(self) -> np.ndarray | None:
        """State covariance, or None for observers without one."""
        return self._P

    @property
    def has_covariance(self) -> bool:
        """Whether :attr:`P` is a covariance (False: P is None, see the module docstring)."""
        return self.P is not None

    @property
    def rop_m_per_s(self) -> float:
        """ROP estimate [m/s]."""
        return float(self.x[0])

    @property
    def rop_m_per_h(self) -> float:
        """ROP estimate [m/h]."""
        return self.rop_m_per_s * M_PER_H

    @property
    def dz_bit_m(self) -> float:
        """Estimate of the bit-depth change Δz_bit [m] (the corrected measured depth, eq. 24)."""
        return float(self.x[1])

    def rop_depth_cov(self) -> np.ndarray | None:
        """Covariance (2, 2) of (ROP, Δz_bit), or None."""
        P = self.P
        return None if P is None else P[:2, :2].copy()

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, dt_s={self.dt_s:g})"


def bind_observer(obs: Any, spec: SensorSpec, label: str | None = None) -> None:
    """Bind any observer object to ``spec``: its ``bind(spec)`` when it has one; otherwise it must have a ``dt_s``
    equal to the spec's period (an object without either cannot be checked and is refused).

    Raises:
        ValueError: naming the observer (``label``, else its ``name`` or class) and the mismatch.
    """
    who = label or getattr(obs, "name", None) or type(obs).__name__
    bind = getattr(obs, "bind", None)
    if callable(bind):
        try:
            bind(spec)
        except ValueError as exc:
            text = str(exc)
            raise ValueError(text if repr(who) in text else f"observer {who!r}: {text}") from None
        return
    dt = getattr(obs, "dt_s", None)
    if dt is None:
        raise ValueError(
            f"observer {who!r} has neither bind(spec) nor dt_s, so its sample period cannot be checked against the "
            f"sensors' {spec.dt_s:g} s: subclass drill_env.estimation.observers.Observer or add bind(spec)"
        )
    if not math.isclose(float(dt), spec.dt_s, rel_tol=1e-9, abs_tol=0.0):
        raise ValueError(
            f"observer {who!r} steps with dt_s = {float(dt):g} s but the sensors sample every {spec.dt_s:g} s: "
            "give it the sensors' period or a bind(spec) method that adopts it"
        )


def feed(obs: Any, y: object | None, measurement: Any) -> None:
    """One sample into any observer: ``step(y, measurement)`` for an :class:`Observer` with the base class's
    ``step``; for another object the record goes into its ``measurement`` attribute (when it can hold one) and
    ``step(y)`` is called."""
    if type(obs).step is Observer.step:
        obs.step(y, measurement)
        return
    try:
        obs.measurement = measurement
    except AttributeError:
        pass
    obs.step(y)
