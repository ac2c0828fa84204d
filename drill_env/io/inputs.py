"""Bounded, non-blocking access to a log file: regular files, FIFOs, pipes and devices alike.

Untrusted input must neither hang a reader nor exhaust memory (issue 20's fuzz classes: a FIFO as the log hung
forever, ``/dev/zero`` ran out of memory, a 2 GB sparse file took 4.3 GB before failing, a pipe lost its first
2,048 bytes to format sniffing). :func:`readable_input` gives every reader a regular file:

* a regular file is used in place, after two checks: its size is at most :data:`MAX_LOG_BYTES` (``$DRILL_ENV_MAX_LOG_BYTES``
  overrides it), and its first 64 KiB hold no NUL byte (a binary or sparse file is not a text log);
* anything else (a FIFO, a pipe such as ``/dev/stdin`` or bash's ``<(zcat log.gz)``, a character device) is read
  once, without blocking, into a temporary file of at most :data:`MAX_LOG_BYTES`: waiting at most
  :data:`WAIT_S` for the first byte and for each further byte, so a FIFO nobody writes to fails after that time
  with the reason, and an endless device fails at the size bound. The readers then see all of it (format sniffing
  included), the source name stays the original path.
"""

from __future__ import annotations

import contextlib
import os
import select
import stat
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from drill_env.io.log import LogFormatError

__all__ = ["MAX_LINE_CHARS", "MAX_LOG_BYTES", "WAIT_S", "max_log_bytes", "readable_input"]

MAX_LOG_BYTES = 1 << 30  # 1 GiB: a million-row CSV is about 100 MB
MAX_LINE_CHARS = 4_000_000  # one line (a header of 5 million columns is not a log)
WAIT_S = 10.0  # [s] for a FIFO or pipe to deliver its first (and each next) byte
_SNIFF = 65536


def max_log_bytes() -> int:
    """:data:`MAX_LOG_BYTES`, or ``$DRILL_ENV_MAX_LOG_BYTES`` when set (a positive integer)."""
    env = os.environ.get("DRILL_ENV_MAX_LOG_BYTES")
    if env:
        try:
            v = int(env)
        except ValueError:
            raise LogFormatError(f"DRILL_ENV_MAX_LOG_BYTES={env!r}: not an integer number of bytes") from None
        if v <= 0:
            raise LogFormatError(f"DRILL_ENV_MAX_LOG_BYTES={env!r}: must be positive")
        return v
    return MAX_LOG_BYTES


def _check_text(p: Path, head: bytes) -> None:
    if b"\x00" in head:
        raise LogFormatError(
            f"{p}: holds NUL bytes in its first {len(head)} bytes: a binary (or sparse, zero-filled) file, "
            "not a text log (compressed? decompress it first)"
        )


def _spool(p: Path, limit: int, wait_s: float) -> Path:
    """Copy a non-regular file (FIFO, pipe, device) into a temporary file, bounded in size and in waiting."""
    try:
        fd = os.open(p, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as exc:
        raise LogFormatError(f"{p}: cannot be read: {exc.strerror or exc}") from None
    out = tempfile.NamedTemporaryFile(prefix="drill_env_log_", suffix=p.suffix, delete=False)
    n = 0
    got_any = False
    try:
        deadline = time.monotonic() + wait_s
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise LogFormatError(
                    f"{p}: {'no data' if not got_any else 'no further data'} within {wait_s:g} s (a FIFO or pipe "
                    "nobody writes to?); give a regular file"
                )
            r, _, _ = select.select([fd], [], [], min(left, 0.5))
            if not r:
                continue
            try:
                chunk = os.read(fd, 1 << 20)
            except BlockingIOError:
                continue
            if not chunk:
                if got_any:
                    break  # end of the stream
                time.sleep(0.05)  # a FIFO without a writer yet reads as end of file: wait for one
                continue
            if not got_any:
                _check_text(p, chunk[:_SNIFF])
            got_any = True
            n += len(chunk)
            if n > limit:
                raise LogFormatError(
                    f"{p}: more than {limit} bytes (DRILL_ENV_MAX_LOG_BYTES); not a drilling log, or split it"
                )
            out.write(chunk)
            deadline = time.monotonic() + wait_s
    except BaseException:
        out.close()
        os.unlink(out.name)
        raise
    finally:
        os.close(fd)
    out.close()
    return Path(out.name)


@contextlib.contextmanager
def readable_input(path: str | os.PathLike[str], *, wait_s: float = WAIT_S) -> Iterator[Path]:
    """A regular, bounded file holding the content of ``path`` (module docstring); a temporary copy is removed on
    exit.

    Raises:
        LogFormatError: missing, a folder, too large, binary, or a stream that stays silent for ``wait_s``.
    """
    p = Path(path)
    try:
        st = os.stat(p)
    except OSError as exc:
        raise LogFormatError(f"{p}: cannot be read: {exc.strerror or exc}") from None
    limit = max_log_bytes()
    if stat.S_ISDIR(st.st_mode):
        raise LogFormatError(f"{p}: is a folder, not a log file")
    if stat.S_ISREG(st.st_mode):
        if st.st_size > limit:
            raise LogFormatError(
                f"{p}: {st.st_size} bytes, more than {limit} (DRILL_ENV_MAX_LOG_BYTES); not a drilling log, or split it"
            )
        try:
            with open(p, "rb") as fh:
                _check_text(p, fh.read(_SNIFF))
        except OSError as exc:
            raise LogFormatError(f"{p}: cannot be read: {exc.strerror or exc}") from None
        yield p
        return
    tmp = _spool(p, limit, wait_s)
    try:
        yield tmp
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()


def read_small_text(path: Path, max_bytes: int, what: str, error: type[ValueError] = ValueError, *,
                    regular_file: bool = False) -> str:  # fmt: skip
    """A small text file read whole (a mapping, a survey): at most ``max_bytes``, UTF-8 (a byte-order mark, as
    Windows editors write, is not part of the text).

    Raises:
        error: ``"{what} {path}: ..."`` naming what is wrong (not a file with ``regular_file``, cannot be read,
            larger than ``max_bytes``, not UTF-8).
    """
    try:
        if regular_file and not path.is_file():
            raise error(f"{what} {path}: not a file")
        with open(path, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except OSError as exc:
        raise error(f"{what} {path}: cannot be read: {exc}") from None
    if len(data) > max_bytes:
        raise error(f"{what} {path}: larger than {max_bytes} bytes; not a {what} file")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(f"{what} {path}: not UTF-8 text: {exc}") from None


def loads_toml(text: str, where: str, noun: str, error: type[ValueError] = ValueError) -> dict[str, Any]:
    """Parse TOML ``text``; a syntax error or a document nested too deeply becomes ``error`` naming ``where``
    (``"mapping PATH"``, ``"scenario file PATH"``) and what it is not (``noun``)."""
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover - Python 3.10
        import tomli as tomllib
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{where}: invalid TOML: {exc}") from None
    except RecursionError:
        raise error(f"{where}: TOML nested too deeply to be a {noun}") from None
