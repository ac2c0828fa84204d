"""Entries that come from outside the package: ``module:Class`` import paths and installed entry points.

Everywhere an observer or a controller is named (``--observers``, ``--controllers``, ``--agents``, ``estimator=``,
replay's ``--observer``) three kinds of name work:

* a registry name (``kf_paper``, ``rop_seeker``): the package's own;
* ``module:attr`` — ``attr`` of the importable ``module`` (dots allowed on both sides: ``pkg.mod:Outer.Inner``);
  the current directory is tried after the Python path, so ``mymod.py`` next to you works from ``drill-env`` too;
* the name of an entry point of an installed distribution, in the group :data:`OBSERVER_GROUP`
  (``drill_env.observers``) or :data:`CONTROLLER_GROUP` (``drill_env.controllers``)::

      [project.entry-points."drill_env.observers"]
      my_obs = "mypkg.observers:MyObserver"

A registry name wins over an entry point of the same name. Rows in tables use the entry's name: the entry
point's name, or for ``module:attr`` the object's own ``name`` attribute when its class declares one (an observer
subclass's ``name``), else the attribute's name (``MyObs``). numpy-free; imports nothing of drill_env.
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Mapping
from typing import Any, NamedTuple

__all__ = [
    "CONTROLLER_GROUP",
    "OBSERVER_GROUP",
    "Entry",
    "entry_point_names",
    "is_import_path",
    "load",
]

OBSERVER_GROUP = "drill_env.observers"
CONTROLLER_GROUP = "drill_env.controllers"


class Entry(NamedTuple):
    """A resolved outside entry: the name its rows use, the loaded object, where it came from."""

    label: str
    obj: Any
    origin: str  # "module:attr" as given, or "entry point NAME = VALUE"


def is_import_path(name: str) -> bool:
    """Whether ``name`` has the form ``module:attr``."""
    mod, sep, attr = name.partition(":")
    return (
        bool(sep)
        and bool(mod)
        and bool(attr)
        and all(p.isidentifier() for p in (*mod.split("."), *attr.split(".")))
    )


def _entry_points(group: str) -> Mapping[str, Any]:
    from importlib.metadata import entry_points

    return {ep.name: ep for ep in entry_points(group=group)}


def entry_point_names(group: str) -> tuple[str, ...]:
    """Names of the installed entry points of ``group`` (sorted)."""
    return tuple(sorted(_entry_points(group)))


def _import(mod: str) -> Any:
    try:
        return importlib.import_module(mod)
    except ModuleNotFoundError as exc:
        cwd = os.getcwd()
        if exc.name != mod.split(".")[0] or cwd in sys.path:
            raise
        sys.path.append(cwd)  # the current directory, after the Python path (as `python -m` has it first)
        return importlib.import_module(mod)


def own_name(obj: Any, default: str) -> str:
    """``obj``'s ``name`` when its class (not a drill_env base class) declares one, else ``default``."""
    cls = obj if isinstance(obj, type) else type(obj)
    for klass in cls.__mro__:
        if klass.__module__.startswith(("drill_env.", "agents.")) or klass is object:
            break
        name = klass.__dict__.get("name")
        if isinstance(name, str) and name:
            return name
    inst = None if isinstance(obj, type) else getattr(obj, "__dict__", {}).get("name")
    return inst if isinstance(inst, str) and inst else default


def load(name: str, group: str, kind: str) -> Entry | None:
    """The outside entry ``name`` of ``group`` (``module:attr`` or an entry point), or None when it is neither.

    Raises:
        ValueError: for a ``module:attr`` that does not import or an entry point that does not load, naming
            ``kind`` (``"observer"``, ``"controller"``) and the reason.
    """
    if is_import_path(name):
        mod, _, attr = name.partition(":")
        try:
            obj: Any = _import(mod)
            for part in attr.split("."):
                obj = getattr(obj, part)
        except (ImportError, AttributeError) as exc:
            raise ValueError(f"{kind} {name!r}: cannot import it ({type(exc).__name__}: {exc})") from None
        return Entry(own_name(obj, attr.split(".")[-1]), obj, name)
    eps = _entry_points(group)
    if name in eps:
        ep = eps[name]
        try:
            obj = ep.load()
        except Exception as exc:
            raise ValueError(
                f"{kind} {name!r}: the entry point {ep.name} = {ep.value} (group {group}) does not load "
                f"({type(exc).__name__}: {exc})"
            ) from None
        return Entry(name, obj, f"entry point {ep.name} = {ep.value}")
    return None
