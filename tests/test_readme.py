"""The README's Python examples run as written and produce what the README says they do."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)


def _check_results(ns: dict) -> int:
    """Assert on the variables the README examples define; returns how many checks applied."""
    checks = 0
    if "env" in ns and "frame" in ns:  # the first example: gym.make / step / render / make_vec
        assert ns["env"].unwrapped.observation_space.contains(ns["env"].reset(seed=0)[0])
        info = ns["info"]  # the vector env's reset info by the end of the block: arrays of 64
        assert np.all(np.isfinite(info["rop_true_m_per_h"])) and np.all(np.isfinite(info["md_corrected_m"]))
        frame = ns["frame"]
        assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
        assert ns["envs"].reset(seed=0)[0].shape == (64, 12)
        checks += 1
    if (
        "mine" in ns and "DepthRate" in ns
    ):  # the user observer: bound to the 1 Hz rig, reading the whole sample
        env, mine = ns["env"], ns["mine"]
        assert isinstance(mine, ns["DepthRate"]) and mine.dt_s == 1.0
        for _ in range(30):
            *_, info = env.step(np.array([0.3, 0.4], dtype=np.float32))
        assert np.nanmedian(mine.wob_seen_kn) > 10.0  # the rig's WOB [kN] at every sample
        assert np.isfinite(info["rop_est_m_per_h"]) and info["rop_est_m_per_h"] > 0.0
        checks += 1
    return checks


def test_readme_has_python_examples():
    assert len(BLOCKS) >= 1


def test_readme_is_a_front_page():
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 250, f"README.md has {len(lines)} lines (a front page: at most 250)"
    first = "\n".join(lines[:60])
    assert "uv run drill-env demo" in first and "uv run pytest" in first  # the two commands up front
    example = BLOCKS[0].strip().splitlines()
    assert len(example) <= 20, "the first example stays short"


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_python_block_runs(index, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    if "drill_env.io" in BLOCKS[index]:
        pytest.importorskip("pint", reason="the log readers need pint (extra `logs`)")
    ns: dict = {"__name__": "__readme__"}
    exec(compile(BLOCKS[index], f"README.md[python block {index}]", "exec"), ns)
    assert _check_results(ns) >= 1, f"README python block {index} defines none of the checked results"


def test_readme_points_only_at_what_a_user_has():
    text = README.read_text(encoding="utf-8")
    assert "project briefs" not in text and "PHYSICS.md" not in text
    for line in text.splitlines():  # commands run as written: the shared folder is only described as optional
        if line.startswith(("drill-env ", "uv run ", "python ")):
            assert "../shared" not in line, line
    root = README.parent
    for rel in re.findall(
        r"\]\(((?:docs|drill_env)/[^)#]+|LICENSE)\)", text
    ):  # linked files and figures exist
        assert (root / rel).exists(), rel
    assert "3.4e-4" not in text


def test_ci_runs_the_readme_test_command_and_groups_match_extras():
    text = README.read_text(encoding="utf-8")
    block = text.split("## Two commands", 1)[1].split("```bash\n", 1)[1].split("```", 1)[0]
    test_cmd = block.splitlines()[1].split("#")[0].strip()
    assert test_cmd == "uv run pytest"
    ci = (README.parent / ".ci" / "run").read_text().strip().splitlines()
    assert ci[-1].strip() == test_cmd
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        tomllib = pytest.importorskip("tomli")
    meta = tomllib.loads((README.parent / "pyproject.toml").read_text())
    extras = meta["project"]["optional-dependencies"]
    assert sorted(meta["dependency-groups"]["dev"]) == sorted(extras["dev"] + extras["logs"])
    assert not any(d.startswith("torch") for d in meta["dependency-groups"]["dev"])
    assert "data/*/*" in meta["tool"]["setuptools"]["package-data"]["drill_env"]
