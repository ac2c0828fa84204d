"""Atomic writes: a file that a later step reads is either complete under its final name or not there at all.

Every artefact is written to a temporary name in the same folder, flushed and fsynced, then moved over the final
name with :func:`os.replace` (atomic on POSIX and Windows within one file system); the folder is fsynced so the
rename survives a power cut. A kill, a full disk (``ENOSPC``) or a file-size limit (``EFBIG``) in the middle of a
write leaves the previous version (or nothing) under the final name and no temporary file behind.

    from drill_env.atomicio import atomic_open, write_json, write_text

    with atomic_open(path, "w") as f:   # text or binary ("wb"); the file appears only when the block ends
        f.write(...)
    write_json(path, payload)            # strict JSON (NaN refused), indent 2, trailing newline

Errors are :class:`AtomicWriteError` (an ``OSError``) with a one-line message naming the path and the cause
(``no space left on device``, ``file too large``, ``permission denied``), so command lines can print it as is.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

__all__ = ["AtomicWriteError", "atomic_open", "stale_temporaries", "write_bytes", "write_json", "write_text"]

_CAUSES = {
    errno.ENOSPC: "no space left on device",
    errno.EFBIG: "file too large (the file-size limit was reached)",
    errno.EDQUOT: "disk quota exceeded",
    errno.EACCES: "permission denied",
    errno.EPERM: "permission denied",
    errno.EROFS: "read-only file system",
    errno.ENOENT: "the folder does not exist",
    errno.ENOTDIR: "a part of the path is a file, not a folder",
}


class AtomicWriteError(OSError):
    """A write that did not complete; nothing was left under the final name. ``str(e)`` is one line."""


def _describe(exc: OSError) -> str:
    return _CAUSES.get(exc.errno or -1, exc.strerror or type(exc).__name__)


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # e.g. Windows: folders cannot be opened; the rename is still atomic
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_open(
    path: str | os.PathLike[str],
    mode: str = "w",
    *,
    encoding: str | None = "utf-8",
    newline: str | None = None,
) -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path``; on a clean exit it replaces ``path``, on an error it is removed.

    ``mode`` is ``"w"`` (text, ``encoding``) or ``"wb"``. The folder must exist. SIGKILL leaves at most a
    ``.<name>.*.tmp`` file in the folder (never a partial file under ``path``); :func:`stale_temporaries` finds
    them.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open: mode must be 'w' or 'wb', got {mode!r}")
    final = Path(path)
    folder = final.parent if str(final.parent) else Path(".")
    try:
        fd, tmp_name = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".tmp", dir=folder)
    except OSError as exc:
        raise AtomicWriteError(exc.errno or 0, f"cannot write {final}: {_describe(exc)}") from None
    tmp = Path(tmp_name)
    try:
        if mode == "wb":
            f: IO[Any] = os.fdopen(fd, "wb")
        else:
            f = os.fdopen(fd, "w", encoding=encoding, newline=newline)
        with f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, final)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        if isinstance(exc, AtomicWriteError):
            raise
        raise AtomicWriteError(exc.errno or 0, f"cannot write {final}: {_describe(exc)}") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(folder)


def write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns the path."""
    with atomic_open(path, "wb") as f:
        f.write(data)
    return Path(path)


def write_text(path: str | os.PathLike[str], text: str, *, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically; returns the path."""
    with atomic_open(path, "w", encoding=encoding, newline="") as f:
        f.write(text)
    return Path(path)


def write_json(
    path: str | os.PathLike[str], obj: Any, *, indent: int | None = 2, sort_keys: bool = False
) -> Path:
    """Strict JSON (``allow_nan=False``: NaN and inf are refused, as no JSON reader agrees on them), atomically."""
    text = json.dumps(obj, indent=indent, sort_keys=sort_keys, allow_nan=False, ensure_ascii=False)
    return write_text(path, text + "\n")


def stale_temporaries(folder: str | os.PathLike[str]) -> list[Path]:
    """Temporary files an interrupted :func:`atomic_open` left in ``folder`` (safe to delete)."""
    return sorted(p for p in Path(folder).glob(".*.tmp") if p.is_file())
