"""A scenario from a log as TOML and back (``Scenario.from_toml``), in the env, ``drill-env scenario from-log`` /
``replay``, and the env replaying the log's own WOB/RPM schedule (drill_env.envs.log_schedule)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from test_scenario_from_log import MAPPING, model_log

import drill_env  # noqa: F401  (registers the env ids)
from drill_env.cli import main
from drill_env.envs.config import Scenario
from drill_env.envs.log_schedule import replay_schedule
from drill_env.io.scenario_from_log import scenario_from_log
from drill_env.io.scenario_toml import load_schedule_toml, write_scenario_toml

MODERATE = {"eps": (60e6, 110e6, 30e6), "wob_kn": (30.0, 70.0), "rpm": (80.0, 140.0)}


def _mapping_file(tmp_path: Path) -> Path:
    ch = "\n".join(
        f'{k} = {{ column = "{v["column"]}", unit = "{v["unit"]}" }}' for k, v in MAPPING["channels"].items()
    )
    p = tmp_path / "model.toml"
    p.write_text(f'[time]\ncolumn = "T"\nunit = "s"\n\n[channels]\n{ch}\n')
    return p


def test_toml_round_trip_and_the_env_uses_it(tmp_path: Path) -> None:
    sc, cal = scenario_from_log(model_log(tmp_path), MAPPING, layer_m=10.0)
    p = write_scenario_toml(tmp_path / "s.toml", sc, source={"log": "model.csv"}, schedule=cal.schedule())
    back = Scenario.from_toml(p)
    assert back == sc
    sch = load_schedule_toml(p)
    np.testing.assert_allclose(sch["wob_n"], cal.schedule()["wob_n"])
    eps0 = sc.formation.layers[0].rock_energy_pa / 1e6
    env = gym.make("drill_env/RopControl-v0", scenario=back)
    _, info = env.reset(seed=0)
    assert info["scenario"] == sc.name and info["rock_energy_mpa"] == pytest.approx(eps0)
    env2 = gym.make("drill_env/RopControl-v0")
    _, info2 = env2.reset(seed=0, options={"scenario": back})
    assert info2["scenario"] == sc.name and info2["rock_energy_mpa"] == pytest.approx(eps0)


def test_toml_errors_name_the_problem(tmp_path: Path) -> None:
    p = tmp_path / "bad.toml"
    p.write_text('[scenario]\nname = "x"\nspeed = 3\n[[layers]]\ntop_m = 0.0\nrock_energy_pa = 5e7\n')
    with pytest.raises(ValueError, match=r"unknown \[scenario\] keys \['speed'\]"):
        Scenario.from_toml(p)
    p.write_text('[scenario]\nname = "x"\n')
    with pytest.raises(ValueError, match=r"at least one \[\[layers\]\]"):
        Scenario.from_toml(p)
    p.write_text('[scenario]\nname = "x"\n[[layers]]\ntop_m = 0.0\nrock_energy_pa = 5e9\n')
    with pytest.raises(ValueError, match=r"layers\[0\].*rock_energy_pa"):
        Scenario.from_toml(p)
    p.write_bytes(b'\xef\xbb\xbf[scenario]\nname = "bom"\n[[layers]]\ntop_m = 0.0\nrock_energy_pa = 5e7\n')
    assert Scenario.from_toml(p).name == "bom"  # a UTF-8 BOM is accepted
    with pytest.raises(FileNotFoundError, match="not found"):
        Scenario.from_toml(tmp_path / "absent.toml")
    with pytest.raises(ValueError, match=r"no \[schedule\]"):
        load_schedule_toml(p)


def test_cli_from_log_and_replay(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = model_log(tmp_path, **MODERATE)
    out = tmp_path / "s.toml"
    rc = main(["scenario", "from-log", str(log), "--mapping", str(_mapping_file(tmp_path)), "--out", str(out),
               "--layer-m", "2"])  # fmt: skip
    text = capsys.readouterr().out
    assert rc == 0 and out.is_file() and "held-out (alternate)" in text
    s = json.loads(next(ln for ln in text.splitlines() if ln.startswith("{")))
    assert s["within_10pct_test"] >= 0.95 and s["n_layers"] == len(Scenario.from_toml(out).formation.layers)
    rc = main(["scenario", "replay", str(out), "--out", str(tmp_path / "rep"), "--no-figure"])
    assert rc == 0
    summary = json.loads((tmp_path / "rep" / "schedule_replay.json").read_text())
    rows = (tmp_path / "rep" / "schedule_replay.csv").read_text().splitlines()
    assert rows[0] == "depth_m,rop_log_m_per_h,rop_model_m_per_h,rop_steady_m_per_h"
    assert len(rows) - 1 == summary["n_layers_compared"] > 10


def test_cli_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = model_log(tmp_path)
    m = str(_mapping_file(tmp_path))
    assert main(["scenario", "from-log", str(log), "--mapping", m, "--out", str(tmp_path / "s.txt")]) == 2
    assert "must end in .toml" in capsys.readouterr().err
    assert (
        main(["scenario", "from-log", str(log), "--mapping", m, "--out", str(tmp_path / "no" / "s.toml")])
        == 2
    )
    assert "does not exist" in capsys.readouterr().err
    assert main(["scenario", "from-log", str(log), "--mapping", m, "--out", str(tmp_path / "s.toml"),
                 "--layer-m", "0"]) == 2  # fmt: skip
    assert "layer_m" in capsys.readouterr().err
    assert main(["scenario", "replay", str(tmp_path / "absent.toml"), "--out", str(tmp_path / "r")]) == 2
    assert "not found" in capsys.readouterr().err


def test_env_replaying_a_model_law_log_reproduces_its_rop(tmp_path: Path) -> None:
    """A log drilled by the model's own steady law: the env driven by its WOB/RPM schedule by depth follows the
    log's ROP over depth (the env's dynamics, not only the steady state)."""
    sc, cal = scenario_from_log(model_log(tmp_path, **MODERATE), MAPPING, layer_m=2.0)
    rep = replay_schedule(sc, cal.schedule())
    assert rep.depth_m[-1] >= 28.0 and rep.layer_depth_m.size >= 14
    assert rep.corr > 0.9 and rep.corr_steady > 0.99
    assert np.mean(rep.rop_model_m_per_h) == pytest.approx(np.mean(rep.rop_log_m_per_h), rel=0.15)
    assert math.isfinite(rep.within_10pct) and not rep.notes


def test_replay_frees_a_stalled_bit_by_picking_up_off_bottom() -> None:
    """Hard rock at high WOB and low RPM: the paper's string sticks again and again. Each stall is freed by picking up
    off bottom (WOB setpoint 0: the bit leaves bottom, depth goes back) and the replay drills the whole interval
    instead of sticking until the episode's time runs out."""
    from drill_env.envs import Scenario
    from drill_env.physics.formation import Formation

    sc = Scenario(name="hard", formation=Formation.uniform(400e6, 0.6))
    sch = {"depth_m": np.array([0.0, 1.0, 2.0]), "wob_n": np.full(3, 180e3), "rpm": np.full(3, 60.0),
           "rop_m_per_h": np.full(3, 5.0)}  # fmt: skip
    rep = replay_schedule(sc, sch, max_depth_m=3.0)
    assert rep.depth_m[-1] >= 3.0 and not any("stopped" in n for n in rep.notes)
    assert any("stalls" in n and "picked up off bottom" in n for n in rep.notes)
    lifted = rep.wob_setpoint_kn == 0.0
    # the bit goes up while picked up
    assert lifted.any() and np.any(np.diff(rep.depth_m)[lifted[1:]] < -1e-3)


def test_replay_refuses_a_bad_schedule(tmp_path: Path) -> None:
    sc, cal = scenario_from_log(model_log(tmp_path), MAPPING, layer_m=10.0)
    sch = cal.schedule()
    with pytest.raises(ValueError, match="strictly increasing"):
        replay_schedule(sc, {**sch, "depth_m": sch["depth_m"][::-1]})
    with pytest.raises(ValueError, match="one length"):
        replay_schedule(sc, {**sch, "wob_n": sch["wob_n"][:1]})
    with pytest.raises(ValueError, match="stall_s"):
        replay_schedule(sc, sch, stall_s=0.0)
    with pytest.raises(ValueError, match="control_period_s"):
        replay_schedule(sc, sch, control_period_s=0.015)


def test_schedule_replay_figure_breaks_its_lines_at_depth_gaps() -> None:
    """A depth interval without layers is a gap in the ROP lines, not a straight segment across it."""
    import numpy as np

    from drill_env.envs.log_schedule import _break_at_gaps

    z = np.array([0.0, 1.0, 2.0, 3.0, 30.0, 31.0, 32.0])
    zz, (y,) = _break_at_gaps(z, z * 2.0)
    assert zz.size == z.size + 1 and np.isnan(zz[4]) and np.isnan(y[4])
    assert np.array_equal(zz[np.isfinite(zz)], z) and np.array_equal(y[np.isfinite(y)], 2.0 * z)
    zz, _ = _break_at_gaps(np.arange(6.0), np.arange(6.0))
    assert np.isfinite(zz).all()  # evenly spaced: nothing inserted
