"""Shared fixtures of the drill_env.io tests: the real-data folder and small file writers."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("pint", reason="drill_env.io needs pint (pip install drill_env[logs])")

from tests.conftest import data_dir, real_file  # noqa: F401  (shared with tests/ropbench)


@pytest.fixture(scope="session")
def real_path():
    """``real_path(rel)`` → path of a shared real-data file, skipping the test when it is absent."""
    return real_file


@pytest.fixture
def write(tmp_path: Path):
    """``write(name, text)`` → path of a new file in tmp_path."""

    def _w(name: str, text: str) -> Path:
        p = tmp_path / name
        p.write_text(text, encoding="utf-8")
        return p

    return _w
