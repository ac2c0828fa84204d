"""drill_env.cache: the numba cache of the package is cleared on demand and by the guard when a compiled module's
source changed (a stale callee can no longer be loaded)."""

from __future__ import annotations

from pathlib import Path

import pytest

from drill_env import cache


def _package(tmp_path: Path) -> Path:
    root = tmp_path / "pkg"
    (root / "sub" / "__pycache__").mkdir(parents=True)
    (root / "sub" / "kernel.py").write_text(
        "import numba\n\n@numba.njit(cache=True)\ndef f(x):\n    return x\n"
    )
    (root / "plain.py").write_text("X = 1\n")
    for name in ("kernel.f-3.py311.nbi", "kernel.f-3.py311.1.nbc"):
        (root / "sub" / "__pycache__" / name).write_text("")
    return root


def test_clear_deletes_the_cache_files_only(tmp_path: Path) -> None:
    root = _package(tmp_path)
    assert [f.name for f in cache.cache_files(root)] == ["kernel.f-3.py311.1.nbc", "kernel.f-3.py311.nbi"]
    assert cache.clear(root) == 2
    assert cache.cache_files(root) == [] and (root / "sub" / "kernel.py").exists()


def test_the_guard_clears_when_a_compiled_source_changes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv(cache.GUARD_ENV, raising=False)
    root = _package(tmp_path)
    assert cache.compiled_sources(root) == [root / "sub" / "kernel.py"]  # plain.py compiles nothing
    assert cache.guard(root) is True  # no stamp yet: caches of unknown provenance are cleared
    (root / "sub" / "__pycache__" / "kernel.f-3.py311.nbi").write_text("")
    assert cache.guard(root) is False and len(cache.cache_files(root)) == 1  # same sources: kept
    (root / "plain.py").write_text("X = 2\n")
    assert cache.guard(root) is False  # a module that compiles nothing does not count
    (root / "sub" / "kernel.py").write_text("import numba\n# an edited callee\n")
    assert cache.guard(root) is True and cache.cache_files(root) == []
    monkeypatch.setenv(cache.GUARD_ENV, "0")
    (root / "sub" / "__pycache__" / "x.nbi").write_text("")
    (root / "sub" / "kernel.py").write_text("import numba\n# edited again\n")
    assert cache.guard(root) is False and len(cache.cache_files(root)) == 1  # turned off


def test_the_command_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from drill_env.cli import build_parser

    root = _package(tmp_path)
    assert cache.main(["info", "--root", str(root)]) == 0
    assert "2 numba cache file(s)" in capsys.readouterr().out
    args = build_parser().parse_args(["cache", "clear", "--root", str(root)])
    assert args.func(args) == 0
    assert "deleted 2 numba cache file(s)" in capsys.readouterr().out
    assert cache.main(["clear", "--root", str(tmp_path / "absent")]) == 2
