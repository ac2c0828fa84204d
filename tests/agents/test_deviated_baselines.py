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
    for label, ctrl, guard, params in mod.VARIANTS[:3]:
        seed = 0
        got = mod.episode(ctrl, seed, guard, params)["metres"]
        assert got == pytest.approx(published[(label, seed)], rel=1e-9), label


def test_thresholds_are_read_from_the_config() -> None:
    """The stick-slip threshold, tracking margin, WOB step and ES penalty: the former constants on the lumped
    string (exactly), a share of the wall friction in the deviated well; explicit values win."""
    import agents
    from agents.base import DrillerGuards, guards_for, wall_friction
    from drill_env.envs.config import SCENARIOS, DrillingEnvConfig

    for name in SCENARIOS:
        if name == "deviated":
            continue
        g = guards_for(None, DrillingEnvConfig.for_scenario(name))
        assert (g.stick_slip_std_knm, g.tracking_margin_kn, g.torque_guard_knm) == (1.0, 12.0, 15.0), name
    assert agents.make_baseline("rop_seeker").wob_step_kn == 8.0
    assert agents.make_baseline("extremum_seeking").penalty_threshold == 0.5
    deviated = DrillingEnvConfig.for_scenario("deviated")
    torque_knm, drag_kn = wall_friction(deviated)
    assert torque_knm == pytest.approx(17.9, abs=0.1) and drag_kn == pytest.approx(217.0, abs=1.0)
    seeker = agents.make_baseline("rop_seeker", config=deviated)
    assert seeker.guards.stick_slip_std_knm == pytest.approx(1.0 + torque_knm / 4)
    assert seeker.guards.tracking_margin_kn == pytest.approx(12.0 + drag_kn / 8)
    assert seeker.wob_step_kn == pytest.approx(seeker.guards.tracking_margin_kn * 2 / 3)
    es = agents.make_baseline("extremum_seeking", config=deviated)
    assert es.penalty_threshold == pytest.approx(es.guards.stick_slip_std_knm / 2)
    mine = DrillerGuards(stick_slip_std_knm=2.0, tracking_margin_kn=20.0)
    assert guards_for(mine, deviated).stick_slip_std_knm == 2.0
    assert guards_for(mine, deviated).tracking_margin_kn == 20.0
    assert agents.make_baseline("rop_seeker", config=deviated, guards=mine).wob_step_kn == pytest.approx(
        20 * 2 / 3
    )


@pytest.mark.slow
def test_seekers_drill_nine_tenths_of_constant_best() -> None:
    """Issue 18 item 7, over the benchmark's seeds: each seeker's mean footage ≥ 0.9× constant_best's."""
    mod = _script()
    rows, _ = mod.measure([0, 1, 2])
    by = {r[0]: r for r in rows}
    assert by["rop_seeker"][3] >= 0.9
    assert by["extremum_seeking"][3] >= 0.9
