"""Registry of the observers: :data:`OBSERVERS`, :data:`DESCRIPTIONS` and :func:`make_observer`.

Each name is a class with fixed keyword arguments; its description is the class's ``description`` (the
default configuration, ``cls.name``) or one of its ``variants`` (the other configurations), so the text lives
next to the class it describes.
"""

from __future__ import annotations

from types import MappingProxyType

from drill_env.estimation.observers import tuned
from drill_env.estimation.observers.base import Observer
from drill_env.estimation.observers.kinematic import (
    AlphaBetaTracker,
    MovingAverage,
    RawDifferentiator,
    SavitzkyGolay,
)
from drill_env.estimation.observers.linear import AdaptiveKF, NoDynKF, RopKF, RTSSmoother, SteadyStateKF
from drill_env.estimation.observers.particle import ParticleFilter
from drill_env.estimation.observers.ukf import UnscentedKF

__all__ = ["DESCRIPTIONS", "OBSERVERS", "make_observer"]

# name -> (class, keyword arguments fixed for that name)
_REGISTRY: dict[str, tuple[type[Observer], MappingProxyType]] = {
    name: (cls, MappingProxyType(fixed))
    for name, cls, fixed in (
        ("raw_diff_md", RawDifferentiator, {"corrected": False}),
        ("raw_diff_corrected", RawDifferentiator, {"corrected": True}),
        ("moving_average", MovingAverage, {}),
        ("savgol", SavitzkyGolay, {}),
        ("alpha_beta", AlphaBetaTracker, {}),
        ("kf_paper", RopKF, {}),
        ("kf_tuned", RopKF, {"q": tuned.TUNED_Q_DIAG, "r": tuned.TUNED_R_DIAG}),
        ("kf_no_dyn", NoDynKF, {}),
        ("kf_steady", SteadyStateKF, {}),
        ("kf_adaptive", AdaptiveKF, {}),
        ("ukf", UnscentedKF, {}),
        ("pf", ParticleFilter, {}),
        ("rts", RTSSmoother, {}),
    )
}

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
