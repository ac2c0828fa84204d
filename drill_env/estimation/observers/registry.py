"""Registry of the observers: :data:`OBSERVERS`, :data:`DESCRIPTIONS` and :func:`make_observer`.

The registry finds its observers: every :class:`~drill_env.estimation.observers.base.Observer` subclass defined in
a module of this package that sets ``name`` is registered under that name and under each of its ``variants``,
with the keyword arguments its ``fixed`` gives a name. The description is the class's ``description`` (``name``)
or one of its ``variants``, so the text lives next to the class. Adding an observer is its module (and its test);
:data:`OBSERVERS` keeps the order of :data:`_ORDER` and appends new names alphabetically.

Outside the package, :func:`resolve_observer` also takes ``module:Class`` and the entry points of the group
``drill_env.observers`` (:mod:`drill_env.plugins`); ``kf`` is a deprecated alias of ``kf_paper``.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import warnings
from collections.abc import Callable
from types import MappingProxyType
from typing import Any, NamedTuple

from drill_env.estimation import observers as _pkg
from drill_env.estimation.observers.base import Observer

__all__ = [
    "ALIASES",
    "DESCRIPTIONS",
    "OBSERVERS",
    "ObserverEntry",
    "available_observers",
    "make_observer",
    "resolve_observer",
]

# the leaderboard's order of the names known before the registry found them by itself
_ORDER = (
    "raw_diff_md", "raw_diff_corrected", "moving_average", "savgol", "alpha_beta", "kf_paper", "kf_tuned",
    "kf_no_dyn", "kf_steady", "kf_adaptive", "ukf", "pf", "rts",
)  # fmt: skip


def _subclasses(cls: type[Observer]) -> list[type[Observer]]:
    out: list[type[Observer]] = []
    for sub in cls.__subclasses__():
        out += [sub, *_subclasses(sub)]
    return out


def _discover() -> dict[str, tuple[type[Observer], MappingProxyType]]:
    """name -> (class, keyword arguments fixed for that name) of every observer class of this package."""
    for info in pkgutil.iter_modules(_pkg.__path__):
        if info.name != "registry":
            importlib.import_module(f"{_pkg.__name__}.{info.name}")
    found: dict[str, tuple[type[Observer], MappingProxyType]] = {}
    for cls in _subclasses(Observer):
        if not cls.__module__.startswith(_pkg.__name__ + ".") or not cls.__dict__.get("name"):
            continue
        for name in (cls.name, *cls.variants):
            if name in found and found[name][0] is not cls:
                raise RuntimeError(
                    f"observer name {name!r} is used by {found[name][0].__name__} and {cls.__name__}"
                )
            found[name] = (cls, MappingProxyType(dict(cls.fixed.get(name, {}))))
    order = [n for n in _ORDER if n in found] + sorted(set(found) - set(_ORDER))
    return {n: found[n] for n in order}


_REGISTRY = _discover()

OBSERVERS: tuple[str, ...] = tuple(_REGISTRY)

DESCRIPTIONS: dict[str, str] = {name: cls.describe(name) for name, (cls, _) in _REGISTRY.items()}


def make_observer(name: str, dt_s: float, **kw: object) -> Observer:
    """Build observer ``name`` (one of :data:`OBSERVERS`) for sample period ``dt_s`` [s].

    Keyword arguments go to the observer's class (see its docstring); those the name fixes (``kf_tuned``'s Q/R,
    ``raw_diff_md``'s ``corrected``) cannot be given.

    Raises:
        ValueError: for an unknown name (the message lists the names) or a bad parameter (naming it).
    """
    try:
        cls, fixed = _REGISTRY[name]
    except (KeyError, TypeError):
        raise ValueError(f"make_observer: name must be one of {OBSERVERS}, got {name!r}") from None
    clash = sorted(set(kw) & set(fixed))
    if clash:
        raise ValueError(f"make_observer: parameter(s) {clash} are fixed for observer {name!r}")
    try:
        obs = cls(dt_s, **fixed, **kw)  # type: ignore[arg-type]
    except TypeError as exc:
        raise ValueError(f"make_observer({name!r}): bad parameter: {exc}") from None
    obs.name = name
    return obs


#: deprecated names, each with the name it stands for (a DeprecationWarning says so)
ALIASES: dict[str, str] = {"kf": "kf_paper"}


class ObserverEntry(NamedTuple):
    """An observer named anywhere: the label of its rows, how to build one at a sample period, whether it is
    offline, and where it came from (``"registry"``, ``module:Class`` as given, or the entry point)."""

    label: str
    build: Callable[..., Any]  # build(dt_s, **kwargs) -> an observer (bind it to the sensing before use)
    offline: bool
    origin: str


def _outside_builder(obj: Any, label: str) -> Callable[..., Any]:
    """build(dt_s, **kw) for a class or factory (given dt_s when it takes it) or an observer object (copied)."""
    import copy

    if hasattr(obj, "step") and not isinstance(obj, type):  # an observer object: one copy per use

        def from_object(dt_s: float, **kw: Any) -> Any:
            if kw:
                raise ValueError(f"observer {label!r} is an object: it takes no parameters, got {sorted(kw)}")
            return copy.deepcopy(obj)

        return from_object
    if not callable(obj):
        raise ValueError(
            f"observer {label!r}: {obj!r} is neither an observer class, a factory nor an observer"
        )
    try:
        takes_dt = "dt_s" in inspect.signature(obj).parameters
    except (TypeError, ValueError):
        takes_dt = False

    def from_factory(dt_s: float, **kw: Any) -> Any:
        return obj(dt_s=dt_s, **kw) if takes_dt else obj(**kw)

    return from_factory


def resolve_observer(name: str) -> ObserverEntry:
    """The observer ``name``: a registry name, a deprecated alias (``kf``), ``module:Class`` or an installed entry
    point of the group ``drill_env.observers`` (:mod:`drill_env.plugins`).

    Raises:
        ValueError: for an unknown name (the message lists the registry names and the entry points) or one that
            does not import.
    """
    from drill_env.plugins import OBSERVER_GROUP, entry_point_names, load

    if not isinstance(name, str) or not name:
        raise ValueError(f"observer name must be a non-empty string, got {name!r}")
    if name in ALIASES:
        new = ALIASES[name]
        warnings.warn(
            f"observer name {name!r} is deprecated: it is {new!r} (the same filter); use {new!r}",
            DeprecationWarning,
            stacklevel=2,
        )
        name = new
    if name in _REGISTRY:
        cls = _REGISTRY[name][0]

        def from_registry(dt_s: float, n: str = name, **kw: Any) -> Any:
            return make_observer(n, dt_s, **kw)

        return ObserverEntry(name, from_registry, bool(cls.offline), "registry")
    entry = load(name, OBSERVER_GROUP, "observer")
    if entry is None:
        raise ValueError(
            f"unknown observer {name!r}: give a registry name {OBSERVERS}, module:Class, or an installed entry "
            f"point of the group {OBSERVER_GROUP} {entry_point_names(OBSERVER_GROUP)}"
        )
    offline = bool(getattr(entry.obj, "offline", False))
    return ObserverEntry(entry.label, _outside_builder(entry.obj, entry.label), offline, entry.origin)


def available_observers() -> tuple[str, ...]:
    """The registry names and the installed entry points of ``drill_env.observers`` (module:Class also works)."""
    from drill_env.plugins import OBSERVER_GROUP, entry_point_names

    return OBSERVERS + tuple(n for n in entry_point_names(OBSERVER_GROUP) if n not in _REGISTRY)
