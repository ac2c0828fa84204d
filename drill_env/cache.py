"""The numba cache of drill_env's compiled kernels: where it lives, a one-line way to clear it, and the guard that
clears it by itself when the source of a compiled module changed.

numba (``cache=True``) keys a cached kernel on its own function's source file only (timestamp and size): after an
edit of a compiled *callee* in another module — say ``drill_env/sensing/_kernel.py``, called from
``drill_env/rig/loop.py`` — the caller's cached machine code is still loaded, with the old callee inlined in it.
Two remedies:

* ``drill-env cache clear`` (or ``python -m drill_env.cache clear``) deletes every ``*.nbi`` / ``*.nbc`` file of this
  package (beside the sources, and under ``NUMBA_CACHE_DIR`` or numba's user-wide cache when the sources are not
  writable); ``drill-env cache info`` lists where they are and how many.
* :func:`guard`, run when ``drill_env`` is imported: a SHA-256 digest of the sources of every module that compiles
  with numba (the files that mention ``njit``/``numba``) is kept in ``drill_env/__pycache__/numba_sources.sha256``;
  when it differs from the current sources (or is missing), the whole cache is cleared before any kernel loads
  (the next run compiles afresh, a few minutes). Cost: reading those files once per process, about a millisecond. Set
  ``DRILL_ENV_CACHE_GUARD=0`` to turn it off (e.g. on a read-only install, where it does nothing anyway).

Clearing everything on any change is deliberate: a kernel may inline code from any compiled module, and numba
does not record which, so a per-file index would miss exactly the case it is for.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import sys
from collections.abc import Sequence
from pathlib import Path

__all__ = [
    "add_cli",
    "cache_dirs",
    "cache_files",
    "clear",
    "compiled_sources",
    "guard",
    "main",
    "source_digest",
]

PACKAGE_ROOT = Path(__file__).resolve().parent
STAMP_NAME = "numba_sources.sha256"
GUARD_ENV = "DRILL_ENV_CACHE_GUARD"
_SUFFIXES = (".nbi", ".nbc")


def cache_dirs(root: Path = PACKAGE_ROOT) -> list[Path]:
    """Where numba may keep this package's cache: beside the sources, and the mirror of the package's path under
    ``NUMBA_CACHE_DIR`` and under numba's user-wide cache folder (used when the sources are not writable)."""
    out = [root]
    mirror = Path(*root.resolve().parts[1:])  # numba mirrors the absolute source path below its cache folder
    env = os.environ.get("NUMBA_CACHE_DIR")
    if env:
        out.append(Path(env) / mirror)
    try:
        from numba.misc.appdirs import AppDirs

        out.append(Path(AppDirs(appname="numba", appauthor=False).user_cache_dir) / mirror)
    except Exception:  # pragma: no cover - numba moved it: the other places still count
        pass
    return [d for d in out if d.is_dir()]


def cache_files(root: Path = PACKAGE_ROOT) -> list[Path]:
    """Every numba index (``.nbi``) and data (``.nbc``) file of the package."""
    files: set[Path] = set()
    for d in cache_dirs(root):
        for suffix in _SUFFIXES:
            files.update(d.rglob(f"*{suffix}"))
    return sorted(files)


def clear(root: Path = PACKAGE_ROOT) -> int:
    """Delete the package's numba cache files; returns how many were deleted (files that vanish meanwhile, or that
    cannot be deleted, are skipped)."""
    n = 0
    for f in cache_files(root):
        try:
            f.unlink()
            n += 1
        except OSError:
            continue
    return n


def compiled_sources(root: Path = PACKAGE_ROOT) -> list[Path]:
    """The package's modules that compile with numba (their text mentions ``njit`` or ``numba``), sorted."""
    out = []
    for f in sorted(root.rglob("*.py")):
        if "__pycache__" in f.parts:
            continue
        try:
            text = f.read_text(encoding="utf-8")
        except OSError:
            continue
        if "njit" in text or "numba" in text:
            out.append(f)
    return out


def source_digest(root: Path = PACKAGE_ROOT) -> str:
    """SHA-256 over the relative path and the bytes of every compiled module (:func:`compiled_sources`)."""
    h = hashlib.sha256()
    for f in compiled_sources(root):
        h.update(f.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(f.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def guard(root: Path = PACKAGE_ROOT) -> bool:
    """Clear the cache when the compiled modules' sources changed since the last run (module docstring); returns
    True if it cleared. Does nothing when ``DRILL_ENV_CACHE_GUARD=0`` or the stamp cannot be written."""
    if os.environ.get(GUARD_ENV, "1") == "0":
        return False
    stamp = root / "__pycache__" / STAMP_NAME
    try:
        digest = source_digest(root)
        old = stamp.read_text(encoding="utf-8").strip() if stamp.exists() else None
        if old == digest:
            return False
        cleared = clear(root) > 0  # also without a stamp: caches of unknown provenance
        stamp.parent.mkdir(exist_ok=True)
        tmp = stamp.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(digest + "\n", encoding="utf-8")
        tmp.replace(stamp)
        return cleared
    except OSError:  # a read-only install: numba uses its own cache folder there, nothing to guard
        return False


def _add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument(
        "action", choices=("clear", "info"), help="clear: delete the cache files; info: where they are"
    )
    ap.add_argument(
        "--root", type=Path, default=PACKAGE_ROOT, help="the package folder (default: this install)"
    )


def _run(args: argparse.Namespace) -> int:
    root = Path(args.root).resolve()
    if not root.is_dir():
        print(f"drill-env cache: error: --root {args.root}: not a folder", file=sys.stderr)
        return 2
    if args.action == "clear":
        n = clear(root)
        print(f"deleted {n} numba cache file(s) of {root}")
        return 0
    files = cache_files(root)
    print(
        f"{len(files)} numba cache file(s) of {root}, {sum(f.stat().st_size for f in files) / 1e6:.1f} MB in:"
    )
    for d in cache_dirs(root):
        print(f"  {d}")
    return 0


def add_cli(sub: argparse._SubParsersAction) -> None:
    """``drill-env cache {clear,info}``."""
    p = sub.add_parser(
        "cache", help="clear or list drill_env's numba cache (stale kernels after editing a compiled callee)"
    )
    _add_arguments(p)
    p.set_defaults(func=_run)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m drill_env.cache {clear,info}``."""
    ap = argparse.ArgumentParser(prog="python -m drill_env.cache", description="drill_env's numba cache")
    _add_arguments(ap)
    return _run(ap.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
