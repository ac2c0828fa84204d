"""The shared real-data folder for the ROP benchmark tests: ``$DRILL_ENV_DATA`` or ``../shared/data`` beside the
repository (tests.conftest.real_file, shared with tests/io); a test skips with the reason when it is absent."""

from __future__ import annotations

import pytest

pytest.importorskip("pint", reason="drill_env.io needs pint (pip install drill_env[logs])")

from tests.conftest import real_file


@pytest.fixture(scope="session")
def real_path():
    """``real_path(rel)`` → path of a shared real-data file, skipping the test when it is absent."""
    return real_file
