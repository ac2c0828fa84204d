"""Atomic writes: a file that a later step reads is either complete under its final name or not there at all.

Every artefact is written to a temporary name in the same folder, flushed and fsynced, then moved over the final
name with :func:`os.replace` (atomic on POSIX and Windows within one file system); the folder is fsynced so the
rename survives a power cut. A kill, a full disk (``ENOSPC``) or a file-size limit (``EFBIG``) in the middle of a
write leaves the previous version (or nothing) under the final name and no temporary file behind.

    from drill_env.atomicio import atomic_open, write_json, write_text

    with atomic_open(path, "w") as f:   # text or binary ("wb"); the file appears only when the block ends
        f.write(...)
    write_json(path, payload)            # strict JSON (NaN refused), indent 2, trailing newline
    with atomic_path(path) as tmp:       # for writers that want a path (SB3's model.save, torch.save, pickle)
        model.save(tmp)
    with atomic_dir(folder) as tmp:      # a whole folder (an RLlib checkpoint): renamed into place when complete
        algo.save_to_path(tmp)
    savefig(fig, "figure.png", dpi=110)  # matplotlib into atomic_open (the format from the suffix)

Errors are :class:`AtomicWriteError` (an ``OSError``) with a one-line message naming the path and the cause
(``no space left on device``, ``file too large``, ``permission denied``), so command lines can print it as is.

Temporary names carry the writer's PID (``.<name>.<pid>.<random>.tmp``): :func:`stale_temporaries` lists only those
whose process is gone (a kill or a power cut in the middle of a write), which are safe to delete.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

__all__ = [
    "AtomicWriteError",
    "atomic_dir",
    "atomic_open",
    "atomic_path",
    "remove_stale_temporaries",
    "savefig",
    "stale_temporaries",
    "write_bytes",
    "write_json",
    "write_text",
]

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
    """A write that did not complete; nothing was left under the final name. ``str(e)`` is one line
    (``cannot write <path>: <cause>``); ``e.errno`` is the cause's errno (0 when there is none)."""

    def __str__(self) -> str:
        return str(self.strerror)


def _describe(exc: OSError) -> str:
    return _CAUSES.get(exc.errno or -1, exc.strerror or type(exc).__name__)


def _error(final: Path, exc: OSError) -> AtomicWriteError:
    return AtomicWriteError(exc.errno or 0, f"cannot write {final}: {_describe(exc)}")


def _umask() -> int:
    """The process umask, read without changing it where the OS tells (Linux), else by setting it back at once."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _chmod_default(path: Path, folder: bool = False) -> None:
    """Give a temporary file (mkstemp: 0600) or folder (mkdtemp: 0700) the mode a plain ``open`` would."""
    os.chmod(path, (0o777 if folder else 0o666) & ~_umask())


def _prefix(final: Path) -> str:
    return f".{final.name}.{os.getpid()}."


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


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
def _removed_on_error(final: Path, remove: Callable[[], None]) -> Iterator[None]:
    """Run the block that writes a temporary and moves it over ``final``; on any error ``remove()`` the temporary
    and raise, an ``OSError`` as :class:`AtomicWriteError` naming ``final`` and the cause."""
    try:
        yield
    except OSError as exc:
        remove()
        if isinstance(exc, AtomicWriteError):
            raise
        raise _error(final, exc) from None
    except BaseException:
        remove()
        raise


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
        fd, tmp_name = tempfile.mkstemp(prefix=_prefix(final), suffix=".tmp", dir=folder)
        _chmod_default(Path(tmp_name))
    except OSError as exc:
        raise _error(final, exc) from None
    tmp = Path(tmp_name)
    with _removed_on_error(final, lambda: tmp.unlink(missing_ok=True)):
        if mode == "wb":
            f: IO[Any] = os.fdopen(fd, "wb")
        else:
            f = os.fdopen(fd, "w", encoding=encoding, newline=newline)
        with f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, final)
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


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """A temporary path beside ``path`` for a writer that takes a file name (SB3's ``model.save``,
    ``VecNormalize.save``, ``torch.save``); when the block ends without an error the file is fsynced and replaces
    ``path``, otherwise it is removed. The temporary name ends in ``.tmp`` (so SB3 adds no ``.zip``).

    Raises:
        AtomicWriteError: the writer failed with an ``OSError`` (full disk, size limit, …) or removed the file.
    """
    final = Path(path)
    folder = final.parent if str(final.parent) else Path(".")
    try:
        fd, tmp_name = tempfile.mkstemp(prefix=_prefix(final), suffix=".tmp", dir=folder)
        os.close(fd)
        _chmod_default(Path(tmp_name))
    except OSError as exc:
        raise _error(final, exc) from None
    tmp = Path(tmp_name)
    with _removed_on_error(final, lambda: tmp.unlink(missing_ok=True)):
        yield tmp
        if not tmp.is_file():
            raise AtomicWriteError(0, f"cannot write {final}: the writer left no file at {tmp.name}")
        _fsync_file(tmp)
        os.replace(tmp, final)
    _fsync_dir(folder)


def _fsync_tree(root: Path) -> None:
    for dirpath, _, files in os.walk(root):
        for name in files:
            _fsync_file(Path(dirpath) / name)
        _fsync_dir(Path(dirpath))


@contextlib.contextmanager
def atomic_dir(path: str | os.PathLike[str]) -> Iterator[Path]:
    """A temporary folder beside ``path``; when the block ends without an error its files are fsynced and it is
    renamed to ``path`` (an existing ``path`` is moved aside first and removed after), otherwise it is removed.

    A reader sees the old folder, the new one, or (for the instant between the two renames of a replacement)
    none, never a half-written one. A kill in that instant leaves the previous version as
    ``.<name>.<pid>.<random>.old.tmp``.

    Raises:
        AtomicWriteError: an ``OSError`` while writing or renaming (full disk, size limit, …).
    """
    final = Path(path)
    parent = final.parent if str(final.parent) else Path(".")
    try:
        tmp = Path(tempfile.mkdtemp(prefix=_prefix(final), suffix=".tmp", dir=parent))
        _chmod_default(tmp, folder=True)
    except OSError as exc:
        raise _error(final, exc) from None
    with _removed_on_error(final, lambda: shutil.rmtree(tmp, ignore_errors=True)):
        yield tmp
        _fsync_tree(tmp)
        if final.exists():
            old = Path(tempfile.mkdtemp(prefix=_prefix(final), suffix=".old.tmp", dir=parent))
            os.rmdir(old)
            os.rename(final, old)
            os.rename(tmp, final)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.rename(tmp, final)
    _fsync_dir(parent)


def savefig(fig: Any, path: str | os.PathLike[str], **kwargs: Any) -> Path:
    """``fig.savefig`` (matplotlib) into :func:`atomic_open`, the format taken from the suffix of ``path``."""
    p = Path(path)
    kwargs.setdefault("format", p.suffix.lstrip(".") or "png")
    with atomic_open(p, "wb") as f:
        fig.savefig(f, **kwargs)
    return p


def _writer_pid(name: str) -> int | None:
    """The PID in ``.<name>.<pid>.<random>.tmp`` (``.old.tmp`` too); None for a name of another form."""
    parts = name[: -len(".tmp")].removesuffix(".old").split(".")
    try:
        return int(parts[-2])
    except (IndexError, ValueError):
        return None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def stale_temporaries(folder: str | os.PathLike[str], *, recursive: bool = False) -> list[Path]:
    """Temporary files and folders an interrupted write left in ``folder`` (``recursive``: and below): those of
    :func:`atomic_open`, :func:`atomic_path` and :func:`atomic_dir` whose writer process is gone (so safe to
    delete; a live writer's are left alone)."""
    root = Path(folder)
    if not root.is_dir():
        return []
    found = root.rglob(".*.tmp") if recursive else root.glob(".*.tmp")
    out = []
    for p in found:
        pid = _writer_pid(p.name)
        if pid == os.getpid():
            continue  # this process's own write in progress
        if pid is None or not _alive(pid):
            out.append(p)
    return sorted(out)


def remove_stale_temporaries(folder: str | os.PathLike[str], *, recursive: bool = False) -> list[Path]:
    """Delete :func:`stale_temporaries` of ``folder``; returns what was removed."""
    gone = stale_temporaries(folder, recursive=recursive)
    for p in gone:
        if p.is_dir():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)
    return gone
