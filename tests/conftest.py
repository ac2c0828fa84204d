"""Suite-wide: test modules that need an optional extra are skipped with a reason when it is not installed.

Modules that import stable-baselines3 / torch / tensorboard (extra ``train``) or lasio / pint (extra ``logs``) at
module level would otherwise fail at collection on a core install. Each such module also says so itself with
``pytest.importorskip``; this hook is the safety net for any that do not, so a missing extra is always a *skip*
with the install command, never a collection error. CI (``.ci/run``) installs every extra and runs everything.
"""

from __future__ import annotations

import os

# Ray workers started from this process run with this interpreter, not through `uv run` (under `uv run pytest`
# Ray >= 2.43 would start them with `uv run` in a copy of the project, built without the extras: see
# drill_env.parallel._no_uv_worker_env). Set before any test imports ray.
os.environ.setdefault("RAY_ENABLE_UV_RUN_RUNTIME_ENV", "0")

import re
from pathlib import Path

import pytest

# Generous Ray timeouts, read by every Ray process the tests start (their raylets and GCS inherit this
# environment): on a loaded machine (load average 5-6 on 2 cores) workers and nodes start slowly, and a test must
# wait for them instead of failing. The start of a node itself is retried (drill_env.parallel.start_with_retries).
for _key, _value in {
    "RAY_worker_register_timeout_seconds": "300",
    "RAY_health_check_timeout_ms": "60000",
    "RAY_health_check_failure_threshold": "20",
    "RAY_gcs_rpc_server_reconnect_timeout_s": "300",
    "DRILL_ENV_RAY_START_ATTEMPTS": "8",  # a node's start-up, retried (Ray gives its agent a fixed 15 s)
    "RAY_worker_niceness": "0",  # Ray's default 15 starves the workers behind any other job (the clusters too)
}.items():
    os.environ.setdefault(_key, _value)

# top-level import name -> extra that provides it
OPTIONAL_MODULES = {
    "stable_baselines3": "train",
    "torch": "train",
    "tensorboard": "train",
    "rich": "train",
    "lasio": "logs",
    "pint": "logs",
    "defusedxml": "logs",
    "minari": "offline",
    "h5py": "offline",
    "jax": "offline",
}
_MISSING = re.compile(r"No module named '([A-Za-z0-9_]+)")


# the public real drilling data: repo_root/../shared/data, or $DRILL_ENV_DATA (tests/io, tests/ropbench)
_DEFAULT_DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"


def data_dir() -> Path | None:
    """The real-data folder, or None when it is absent."""
    env = os.environ.get("DRILL_ENV_DATA")
    p = Path(env).expanduser() if env else _DEFAULT_DATA
    return p.resolve() if p.is_dir() else None


def real_file(rel: str) -> Path:
    """A file of the shared real data, or skip the test with the reason."""
    d = data_dir()
    if d is None:
        env = os.environ.get("DRILL_ENV_DATA")
        where = f"DRILL_ENV_DATA={env}" if env else f"{_DEFAULT_DATA.resolve()} (or set DRILL_ENV_DATA)"
        pytest.skip(f"real drilling data folder not found: {where}")
    p = d / rel
    if not p.is_file():
        pytest.skip(f"real drilling data file {p} absent")
    return p


def skip_reason(module: str) -> str:
    extra = OPTIONAL_MODULES[module]
    return f"needs {module} (extra `{extra}`: pip install -e '.[{extra}]'; for torch see README, Install)"


@pytest.hookimpl(wrapper=True)
def pytest_make_collect_report(collector: pytest.Collector):
    report = yield
    if report.failed and isinstance(collector, pytest.Module):
        m = _MISSING.search(str(report.longrepr))
        if m and m.group(1) in OPTIONAL_MODULES:
            report.outcome = "skipped"
            report.longrepr = (str(collector.path), 0, f"Skipped: {skip_reason(m.group(1))}")
    return report
