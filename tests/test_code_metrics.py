"""The maintainability limits of issue 22, read from the source by ``benchmarks/code_metrics.py``: layers import
downward only (no cycle between drill_env's packages), and in the packages done so far (``COVERED``) no compiled
function takes more than 10 arguments, no function is longer than 80 lines and no module longer than 500. Every
package module is covered (``NOT_YET_COVERED`` is empty); each test also shows that its check can fail."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _metrics():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("code_metrics", ROOT / "benchmarks" / "code_metrics.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules["code_metrics"] = mod
    spec.loader.exec_module(mod)
    return mod


cm = _metrics()


@pytest.fixture(scope="module")
def whole():  # type: ignore[no-untyped-def]
    return cm.measure(ROOT, cm.SCANNED, duplicates=False)


@pytest.fixture(scope="module")
def covered():  # type: ignore[no-untyped-def]
    return cm.measure(ROOT, cm.COVERED, duplicates=False)


def test_every_drill_env_unit_has_a_layer() -> None:
    units = {p.stem for p in (ROOT / "drill_env").glob("*.py") if p.stem != "__init__"}
    units |= {p.name for p in (ROOT / "drill_env").iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    missing = sorted(units - set(cm.LAYERS))
    assert not missing, f"give these a layer in benchmarks/code_metrics.py LAYERS: {missing}"


def test_imports_run_downward_and_packages_have_no_cycle(whole) -> None:  # type: ignore[no-untyped-def]
    assert whole.upward_imports == [], "\n".join(f"{w} -> {t}" for w, t in whole.upward_imports)
    assert whole.cycles == []


def test_covered_packages_keep_the_limits(covered) -> None:  # type: ignore[no-untyped-def]
    assert covered.compiled_functions > 50  # the env core's kernels were found
    assert covered.compiled_over_limit == [], covered.compiled_over_limit
    assert covered.functions_over_limit == [], covered.functions_over_limit
    assert covered.modules_over_limit == [], covered.modules_over_limit


def test_every_package_file_is_covered() -> None:
    """Phase two is done: every module the counts scan (drill_env, agents, training) is under the limits' cover."""
    assert cm.NOT_YET_COVERED == ()
    files = [p.relative_to(ROOT).as_posix() for top in cm.SCANNED for p in (ROOT / top).rglob("*.py")]
    outside = [f for f in files if not any(f == c or f.startswith(c.rstrip("/") + "/") for c in cm.COVERED)]
    assert files and outside == [], f"list these in benchmarks/code_metrics.py COVERED: {outside}"


def test_the_checks_can_fail(tmp_path: Path) -> None:
    """A tree with an upward import, a cycle, a long compiled signature, a long function and a long module."""
    pkg = tmp_path / "drill_env"
    for sub in ("params", "physics"):
        (pkg / sub).mkdir(parents=True)
        (pkg / sub / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("")
    (pkg / "params" / "a.py").write_text("from drill_env.physics.b import f\n")  # params -> physics: upward
    args = ", ".join(f"a{i}" for i in range(11))
    body = "\n".join(f"    x{i} = {i}" for i in range(85))
    (pkg / "physics" / "b.py").write_text(
        "import numba\nfrom drill_env.params import a\n\n\n@numba.njit(cache=True)\n"
        f"def f({args}):\n    return a0\n\n\ndef g():\n{body}\n" + "# filler\n" * 420
    )
    m = cm.measure(tmp_path, ("drill_env",), duplicates=False)
    assert [t for _, t in m.upward_imports] == ["drill_env.physics.b"]
    assert m.cycles == [["params", "physics"]]
    assert m.max_compiled_args[1] == 11 and len(m.compiled_over_limit) == 1
    assert m.functions_over_limit and m.functions_over_limit[0][1] == 86
    assert m.modules_over_limit and m.modules_over_limit[0][0] == "drill_env/physics/b.py"
