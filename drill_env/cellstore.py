"""Finished cells of a grid, stored as they finish, so that a grid killed mid-way recomputes only what is missing.

The grids of ``training.benchmark``, ``drill-env benchmark-closed-loop``, ``drill-env benchmark-observers`` and
``drill-env evaluate`` are lists of independent cells (:func:`drill_env.parallel.run_cells`). With a
:class:`CellStore` each finished cell's result is written at once, atomically (:mod:`drill_env.atomicio`), to
``<folder>/<key>.pkl``; the next run of the same command finds it and skips the cell. The key is a SHA-256 of
*everything that determines the cell*: the function's qualified name, the cell's description (every field of
its dataclasses and configs, NumPy arrays by their bytes, functions by qualified name), the package version and a
grid-specific ``salt``, so a changed setting (a seed, a duration, an env option, a model file's content) is a
different key and never reuses a stale cell. A description that cannot be made canonical (an object whose
``repr`` shows only its address, a closure or lambda) gives no key: such a cell is always recomputed. Code is
identified by the package version: after editing the code itself, start a new output folder or pass ``--fresh``.

Stored results are pickles written by this package into the run's own output folder; like the model files, load
only folders you trust. A stored file that does not load (another version's classes, damage) is recomputed.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import hashlib
import json
import pickle
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.atomicio import remove_stale_temporaries, write_bytes

__all__ = ["CellStore", "Uncacheable", "canonical", "cell_key", "file_digest"]

_MISSING = object()


class Uncacheable(TypeError):
    """A cell description holds something without a stable, complete description (no key: recompute)."""


def canonical(obj: Any) -> Any:
    """A JSON-able, order-stable description of ``obj`` that changes whenever any value in it changes.

    Dataclasses by type and every field, mappings by sorted key, NumPy arrays by dtype, shape and a hash of their
    bytes, floats by ``repr`` (exact; NaN and infinities named), paths as strings, module-level functions and
    classes by qualified name (their code is the package version's); other objects by ``repr`` unless it only
    names an address, and closures and lambdas (state unseen) raise :class:`Uncacheable`.
    """
    if obj is None or isinstance(obj, (bool, int, str)):
        return obj
    if isinstance(obj, float):
        return {"float": repr(obj)}  # exact (repr round-trips), NaN and infinities named
    if isinstance(obj, (np.generic,)):
        return canonical(obj.item())
    if isinstance(obj, np.ndarray):
        a = np.ascontiguousarray(obj)
        return {
            "ndarray": str(a.dtype),
            "shape": list(a.shape),
            "sha256": hashlib.sha256(a.tobytes()).hexdigest(),
        }
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        fields = {f.name: canonical(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
        return {"type": f"{type(obj).__module__}.{type(obj).__qualname__}", "fields": fields}
    if isinstance(obj, enum.Enum):
        return {"enum": f"{type(obj).__qualname__}.{obj.name}"}
    if isinstance(obj, Path):
        return {"path": str(obj)}
    if isinstance(obj, dict):
        items = sorted(((str(k), canonical(v)) for k, v in obj.items()), key=lambda kv: kv[0])
        return {"dict": [[k, v] for k, v in items]}
    if isinstance(obj, (list, tuple)):
        return [canonical(v) for v in obj]
    if isinstance(obj, (set, frozenset)):
        return {"set": sorted(json.dumps(canonical(v), sort_keys=True) for v in obj)}
    if isinstance(obj, functools.partial):
        return {
            "partial": canonical(obj.func),
            "args": canonical(obj.args),
            "kwargs": canonical(obj.keywords),
        }
    if callable(obj):
        name = f"{getattr(obj, '__module__', None)}.{getattr(obj, '__qualname__', None)}"
        if getattr(obj, "__closure__", None) or "<" in name or name.startswith("None."):
            raise Uncacheable(
                f"a closure, lambda or callable object ({obj!r}) has no description of its state"
            )
        return {"code": name}  # a module-level function or class: the code of this package version
    text = repr(obj)
    if " at 0x" in text or text.startswith("<"):
        raise Uncacheable(f"{type(obj).__qualname__} has no descriptive repr ({text[:80]})")
    return {"repr": f"{type(obj).__module__}.{type(obj).__qualname__}", "value": text}


def cell_key(fn: Callable[..., Any], description: Any, salt: str = "") -> str | None:
    """The store key of a cell: SHA-256 of ``fn``'s qualified name, the canonical ``description``, the package
    version and ``salt``; None when the description is :class:`Uncacheable`."""
    import drill_env

    try:
        desc = canonical(description)
    except Uncacheable:
        return None
    payload = {
        "fn": f"{getattr(fn, '__module__', '?')}.{getattr(fn, '__qualname__', repr(fn))}",
        "version": str(getattr(drill_env, "__version__", "?")),
        "salt": salt,
        "cell": desc,
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


class CellStore:
    """Results of finished cells in ``folder`` (created on the first write), one ``<key>.pkl`` each.

    Args:
        folder: where the cells go (e.g. ``<out>/cells``).
        salt: mixed into every key (what the grid's cells depend on beyond their own description).
        reuse: take stored results (False: recompute every cell, still storing the new results).
    """

    def __init__(self, folder: str | Path, salt: str = "", reuse: bool = True) -> None:
        self.folder = Path(folder)
        self.salt = salt
        self.reuse = reuse
        self.reused = 0
        self.computed = 0
        self.unreadable: list[str] = []
        # a killed run's half-written cell (its writer's PID-tagged temporary) is removed, never read
        self.stale_removed = [p.name for p in remove_stale_temporaries(self.folder)]

    def key(self, fn: Callable[..., Any], description: Any) -> str | None:
        return cell_key(fn, description, self.salt)

    def _path(self, key: str) -> Path:
        return self.folder / f"{key}.pkl"

    def get(self, key: str | None) -> Any:
        """The stored result of ``key``, or the module's ``_MISSING`` marker (test with :meth:`has`)."""
        if key is None or not self.reuse:
            return _MISSING
        p = self._path(key)
        if not p.is_file():
            return _MISSING
        try:
            with p.open("rb") as fh:
                return pickle.load(fh)
        except Exception as exc:  # damaged, or another version's classes: recompute it
            self.unreadable.append(f"{p.name}: {type(exc).__name__}")
            return _MISSING

    @staticmethod
    def has(value: Any) -> bool:
        return value is not _MISSING

    def put(self, key: str | None, value: Any) -> None:
        """Store ``value`` under ``key`` atomically (nothing for a None key)."""
        self.computed += 1
        if key is None:
            return
        self.folder.mkdir(parents=True, exist_ok=True)
        write_bytes(self._path(key), pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL))

    def summary(self, total: int) -> str:
        """One line: how many of ``total`` cells were reused and computed."""
        extra = f"; {len(self.unreadable)} stored cells unreadable, recomputed" if self.unreadable else ""
        return f"{self.reused} of {total} cells reused from {self.folder}, {self.computed} computed{extra}"


def file_digest(*paths: str | Path) -> str:
    """SHA-256 over the contents of ``paths`` (files, or folders: every file below, by relative path), an absent
    path counted as absent: the part of a cell key that says *which* model a cell evaluated."""
    h = hashlib.sha256()
    for p in map(Path, paths):
        if p.is_dir():
            files = sorted(f for f in p.rglob("*") if f.is_file())
            h.update(f"dir {p.name} {len(files)}\n".encode())
            for f in files:
                h.update(f"{f.relative_to(p)}\n".encode())
                h.update(hashlib.sha256(f.read_bytes()).digest())
        elif p.is_file():
            h.update(f"file {p.name}\n".encode())
            h.update(hashlib.sha256(p.read_bytes()).digest())
        else:
            h.update(f"absent {p.name}\n".encode())
    return h.hexdigest()
