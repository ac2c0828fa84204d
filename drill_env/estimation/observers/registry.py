"""Registry of the observers: :data:`OBSERVERS`, :data:`DESCRIPTIONS` and :func:`make_observer`.

The registry finds its observers: every :class:`~drill_env.estimation.observers.base.Observer` subclass defined in
a module of this package that sets ``name`` is registered under that name and under each of its ``variants``,
with the keyword arguments its ``fixed`` gives a name. The description is the class's ``description`` (``name``)
or one of its ``variants``, so the text lives next to the class. Adding an observer is its module (and its test);
:data:`OBSERVERS` keeps the order of :data:`_ORDER` and appends new names alphabetically.
"""

from __future__ import annotations

import importlib
import pkgutil
from types import MappingProxyType

from drill_env.estimation import observers as _pkg
from drill_env.estimation.observers.base import Observer

__all__ = ["DESCRIPTIONS", "OBSERVERS", "make_observer"]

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
