"""The shared real-data folder for the ROP benchmark tests: ``$DRILL_ENV_DATA`` or ``../shared/data`` beside the
repository (as in tests/io/conftest.py); a test skips with the reason when it is absent."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

pytest.importorskip("pint", reason="drill_env.io needs pint (pip install drill_env[logs])")

_DEFAULT_DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"


def _real_file(rel: str) -> Path:
    env = os.environ.get("DRILL_ENV_DATA")
    d = Path(env).expanduser() if env else _DEFAULT_DATA
    if not d.is_dir():
        where = f"DRILL_ENV_DATA={env}" if env else f"{_DEFAULT_DATA.resolve()} (or set DRILL_ENV_DATA)"
        pytest.skip(f"real drilling data folder not found: {where}")
    p = d / rel
    if not p.is_file():
        pytest.skip(f"real drilling data file {p} absent")
    return p


@pytest.fixture(scope="session")
def real_path():
    """``real_path(rel)`` → path of a shared real-data file, skipping the test when it is absent."""
    return _real_file
