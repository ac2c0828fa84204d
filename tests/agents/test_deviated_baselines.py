"""The published deviated-well baseline footages (benchmarks/deviated_baselines.py) are what the code computes now,
and the torque guard comes from the config."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "docs" / "results" / "deviated_baselines.json"


def _script():
    spec = importlib.util.spec_from_file_location(
        "deviated_baselines", ROOT / "benchmarks" / "deviated_baselines.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_torque_guard_is_read_from_the_config() -> None:
    import agents
    from agents.base import DrillerGuards, apply_guards
    from drill_env.envs.config import DrillingEnvConfig

    assert agents.make_baseline("rop_seeker").guards.torque_guard_knm == 15.0  # 5/6 of the reference 18 kN·m
    deviated = DrillingEnvConfig.for_scenario("deviated")
    assert agents.make_baseline("extremum_seeking", config=deviated).guards.torque_guard_knm == pytest.approx(
        25.0
    )
    assert (
        agents.make_baseline(
            "rop_seeker", config=deviated, guards=DrillerGuards(torque_guard_knm=15.0)
        ).guards.torque_guard_knm
        == 15.0
    )
    with pytest.raises(ValueError, match="guards_for"):
        import numpy as np

        apply_guards(
            DrillerGuards(), np.zeros((1, 12)), np.zeros(1), np.zeros(1), np.zeros(1, dtype=np.int64)
        )


def test_published_footages_are_what_the_code_computes() -> None:
    runs = json.loads(RESULTS.read_text())["tables"]["runs"]["rows"]
    published = {(r[0], r[1]): r[2] for r in runs}
    mod = _script()
    for label, ctrl, guard in mod.VARIANTS[:3]:
        seed = 0
        got = mod.episode(ctrl, seed, guard)["metres"]
        assert got == pytest.approx(published[(label, seed)], rel=1e-9), label
