"""drill_env.atomicio: a file (or folder) is whole under its final name or absent; a failed write names the path
and the cause in one line and leaves nothing behind; stale temporaries of dead writers are found."""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from drill_env.atomicio import (
    AtomicWriteError,
    atomic_dir,
    atomic_open,
    atomic_path,
    remove_stale_temporaries,
    savefig,
    stale_temporaries,
    write_bytes,
    write_json,
    write_text,
)


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


def test_writes_replace_and_keep_the_default_mode(tmp_path: Path) -> None:
    p = tmp_path / "a.json"
    write_json(p, {"x": 1})
    write_json(p, {"x": 2})
    assert json.loads(p.read_text()) == {"x": 2}
    mask = os.umask(0o022)
    os.umask(mask)
    assert p.stat().st_mode & 0o777 == 0o666 & ~mask  # as open() would, not mkstemp's 0600
    write_bytes(tmp_path / "b.bin", b"\x00\x01")
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\x01"
    write_text(tmp_path / "c.txt", "é\n")
    assert (tmp_path / "c.txt").read_text(encoding="utf-8") == "é\n"
    assert _leftovers(tmp_path) == []
    with pytest.raises(ValueError):
        write_json(tmp_path / "nan.json", {"x": float("nan")})
    assert not (tmp_path / "nan.json").exists() and _leftovers(tmp_path) == []


def test_an_error_inside_the_block_keeps_the_old_file(tmp_path: Path) -> None:
    p = tmp_path / "t.csv"
    write_text(p, "old\n")
    with pytest.raises(RuntimeError), atomic_open(p, "w") as f:
        f.write("new, half")
        raise RuntimeError("killed")
    assert p.read_text() == "old\n" and _leftovers(tmp_path) == []
    with pytest.raises(KeyboardInterrupt), atomic_path(p) as tmp:
        tmp.write_text("half")
        raise KeyboardInterrupt
    assert p.read_text() == "old\n" and _leftovers(tmp_path) == []


def test_atomic_path_for_writers_that_take_a_name(tmp_path: Path) -> None:
    p = tmp_path / "model.zip"
    with atomic_path(p) as tmp:
        assert tmp.parent == tmp_path and tmp.name.endswith(".tmp") and not p.exists()
        tmp.write_bytes(b"zip")
    assert p.read_bytes() == b"zip"
    with pytest.raises(AtomicWriteError, match="left no file"), atomic_path(tmp_path / "gone.zip") as tmp:
        tmp.unlink()
    assert not (tmp_path / "gone.zip").exists()


def test_atomic_dir_replaces_a_folder_whole(tmp_path: Path) -> None:
    final = tmp_path / "ckpt"
    with atomic_dir(final) as tmp:
        (tmp / "a").write_text("1")
        (tmp / "sub").mkdir()
        (tmp / "sub" / "b").write_text("2")
        assert not final.exists()
    assert (final / "sub" / "b").read_text() == "2"
    with atomic_dir(final) as tmp:
        (tmp / "c").write_text("3")
    assert sorted(p.name for p in final.iterdir()) == ["c"]  # the old content is gone, not merged
    with pytest.raises(RuntimeError), atomic_dir(final) as tmp:
        (tmp / "d").write_text("half")
        raise RuntimeError
    assert sorted(p.name for p in final.iterdir()) == ["c"] and _leftovers(tmp_path) == []


def test_savefig_writes_a_whole_png(tmp_path: Path) -> None:
    from drill_env.render.figures import plt_close, plt_figure

    fig, ax = plt_figure()
    ax[0, 0].plot([0, 1], [1, 0])
    p = savefig(fig, tmp_path / "f.png", dpi=50)
    plt_close(fig)
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and _leftovers(tmp_path) == []


def test_stale_temporaries_are_those_of_dead_writers(tmp_path: Path) -> None:
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    pid = int(dead.stdout)
    (tmp_path / f".a.csv.{pid}.x1y2.tmp").write_text("half")
    (tmp_path / f".ckpt.{pid}.abc.old.tmp").mkdir()
    live = tmp_path / f".b.csv.{os.getppid()}.q.tmp"  # the parent (pytest's shell or runner) is alive
    live.write_text("in progress")
    (tmp_path / f".c.csv.{os.getpid()}.q.tmp").write_text("mine")
    assert [p.name for p in stale_temporaries(tmp_path)] == [
        f".a.csv.{pid}.x1y2.tmp",
        f".ckpt.{pid}.abc.old.tmp",
    ]
    removed = remove_stale_temporaries(tmp_path)
    assert len(removed) == 2 and live.exists()


@pytest.mark.skipif(not hasattr(resource, "RLIMIT_FSIZE"), reason="needs RLIMIT_FSIZE (POSIX)")
def test_a_full_disk_is_one_line_naming_the_path(tmp_path: Path) -> None:
    """Files limited to 1 kB in a child process: writing 4 kB fails with EFBIG; the error is one line naming the
    path and the cause, the old file stays, no temporary is left."""
    p = tmp_path / "table.csv"
    p.write_text("old\n")
    code = (
        "import resource, sys\n"
        "resource.setrlimit(resource.RLIMIT_FSIZE, (1000, 1000))\n"
        "from drill_env.atomicio import write_text, AtomicWriteError\n"
        "try:\n"
        f"    write_text({str(p)!r}, 'x' * 4000)\n"
        "except AtomicWriteError as e:\n"
        "    print(e.errno, e, sep='|')\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    errno_, msg = r.stdout.strip().split("|")
    assert int(errno_) == 27 and msg == f"cannot write {p}: file too large (the file-size limit was reached)"
    assert p.read_text() == "old\n" and _leftovers(tmp_path) == []


def test_a_missing_folder_is_named(tmp_path: Path) -> None:
    with pytest.raises(AtomicWriteError, match="the folder does not exist") as e:
        write_text(tmp_path / "nowhere" / "x.txt", "x")
    assert str(e.value).startswith(f"cannot write {tmp_path / 'nowhere' / 'x.txt'}")
