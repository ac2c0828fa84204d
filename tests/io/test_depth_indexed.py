"""Depth-indexed logs (issue 20 item 4): the shipped ``usrop`` mapping reads a USROP-format file by depth, the
drilling time is rebuilt from its ROP, the replay skips the estimator and says why, the calibration and
``Scenario.from_log(path, mapping="usrop")`` work on it, and the scenario drills in the env."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from drill_env.io import load_log
from drill_env.io.scenario_from_log import calibrate_formation
from drill_env.params.lumped import BitParams
from drill_env.physics.bitrock import wear_flat_friction

HEADER = (
    ",Measured Depth m,Weight on Bit kkgf,Average Standpipe Pressure kPa,Average Surface Torque kN.m,"
    "Rate of Penetration m/h,Average Rotary Speed rpm,Mud Flow In L/min,Mud Density In g/cm3,Diameter mm,"
    "Average Hookload kkgf,Hole Depth (TVD) m,USROP Gamma gAPI"
)
EPS = (80e6, 200e6)  # [Pa] above / below 520 m
KGF = 9.80665


def usrop_like(tmp_path: Path, n: int = 1200, seed: int = 0) -> Path:
    """A USROP-format file drilled by the model's steady law: 500-530 m, 12 1/4 in to 515 m then 8 1/2 in (WOB x
    12.25/8.5 above), a sample every 0.025 m; setpoints change every 40 rows."""
    rng = np.random.default_rng(seed)
    b = BitParams()
    wf, _, _ = wear_flat_friction(b.contact_strength_pa, b.radius_m, b.wear_flat_m, b.friction_mu, b.gamma)
    rows = [HEADER]
    w = rpm = 0.0
    for i in range(n):
        md = 500.0 + 0.025 * i
        if i % 40 == 0:
            w, rpm = rng.uniform(40e3, 120e3), rng.uniform(80.0, 180.0)
        dia_in = 12.25 if md < 515.0 else 8.5
        e = EPS[0] if md < 520.0 else EPS[1]
        om = rpm * 2 * math.pi / 60
        v = (w - wf) * om / (2 * math.pi * b.zeta * b.radius_m * e) * (1 + rng.normal(0, 0.01))
        k = dia_in / (2 * b.radius_m / 0.0254)
        rows.append(
            f"{i},{md:.3f},{w * k / 1e3 / KGF:.5f},12000,5.0,{v * 3600:.4f},{rpm:.2f},3000,1.2,{dia_in * 25.4:.2f},"
            f"90,{md * 0.95:.3f},100"
        )
    p = tmp_path / "usrop_test.csv"
    p.write_text("\n".join(rows) + "\n")
    return p


def test_usrop_mapping_reads_by_depth_and_rebuilds_the_drilling_time(tmp_path: Path) -> None:
    lg = load_log(usrop_like(tmp_path), "usrop")
    assert lg.index == "depth" and lg.start_time is None
    md = lg["hole_depth"]
    np.testing.assert_allclose(md, 500.0 + 0.025 * np.arange(lg.n_samples), atol=1e-9)
    np.testing.assert_array_equal(lg["bit_depth"], md)
    # time_s = cumulative depth step / ROP
    t = np.r_[0.0, np.cumsum(np.diff(md) / lg["rop"][1:])]
    np.testing.assert_allclose(lg.time_s, t, rtol=1e-12)
    assert set(np.round(lg["hole_diameter"] / 0.0254, 2)) == {12.25, 8.5}
    assert any("depth-indexed" in n and "rebuilt from the log's ROP" in n for n in lg.quality.notes)
    # a shipped mapping matches the USROP file names
    from drill_env.io.csv_reader import find_shipped_mapping

    assert Path(find_shipped_mapping("usrop_f9a.csv").path).stem == "usrop"  # type: ignore[union-attr]


def test_depth_log_calibration_uses_the_diameter_channel(tmp_path: Path) -> None:
    cal = calibrate_formation(load_log(usrop_like(tmp_path), "usrop"), layer_m=5.0)
    assert cal.depth_indexed
    prof = [ly.rock_energy_pa for ly in cal.formation.layers]
    assert np.median(prof[:3]) == pytest.approx(EPS[0], rel=0.05)
    assert np.median(prof[4:6]) == pytest.approx(EPS[1], rel=0.05)
    assert cal.within_10pct_test > 0.9
    assert any("no clock" in n and "settle time" in n for n in cal.notes)
    assert any("hole_diameter channel" in n for n in cal.notes)


def test_depth_log_replay_skips_the_estimator_and_says_why(tmp_path: Path) -> None:
    from drill_env.replay import replay

    res = replay(usrop_like(tmp_path), "usrop", tmp_path / "out", figure=True)
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["index"] == "depth" and s["estimator"] == "skipped" and s["status"] == "ok"
    assert any("no clock" in n and "by construction" in n for n in s["notes"])
    head = (tmp_path / "out" / "replay.csv").read_text().splitlines()[0].split(",")
    assert head[:4] == ["md_m", "drilling_time_s", "on_bottom", "rop_log_m_per_h"]
    assert "rop_est_m_per_h" not in head
    assert res.segments and res.segments[0]["drilled_m"] == pytest.approx(29.975, abs=1e-6)
    assert (tmp_path / "out" / "replay.png").stat().st_size > 1000


def test_depth_log_scenario_drills_in_the_env(tmp_path: Path) -> None:
    import gymnasium as gym

    import drill_env  # noqa: F401  (registers the envs)
    from drill_env.envs.config import Scenario

    sc = Scenario.from_log(usrop_like(tmp_path), mapping="usrop", layer_m=5.0)
    assert sc.name == "log:usrop_test" and 60.0 <= sc.duration_s < 86400.0
    env = gym.make("drill_env/RopControl-v0", scenario=sc)
    env.reset(seed=0)
    env.action_space.seed(0)
    d0 = None
    for _ in range(60):
        _, _, term, _, info = env.step(env.action_space.sample())
        d0 = info["bit_depth_true_m"] if d0 is None else d0
        assert not term
    assert info["bit_depth_true_m"] > d0 + 0.5  # it drilled
    env.close()


def test_depth_mapping_errors_are_named(tmp_path: Path) -> None:
    from drill_env.io.log import LogFormatError, MappingError

    base = {"depth": {"column": "MD", "unit": "m"}, "channels": {"rop": {"column": "ROP", "unit": "m/h"}}}
    p = tmp_path / "d.csv"
    p.write_text("MD,ROP\n1,5\n2,0\n3,\n")
    lg = load_log(p, base)
    assert lg.index == "depth" and any("without a positive ROP" in n for n in lg.quality.notes)
    p.write_text("MD,ROP\n1,0\n2,0\n")
    with pytest.raises(LogFormatError, match="needs a rop channel with positive values"):
        load_log(p, base)
    for bad, what in (
        ({**base, "time": {"column": "T", "unit": "s"}}, "not both"),
        ({"depth": {"column": "MD"}, "channels": base["channels"]}, "unit is required"),
        ({"depth": {"column": "MD", "unit": "s"}, "channels": base["channels"]}, "length"),
        (
            {
                "depth": {"column": "MD", "unit": "m"},
                "channels": {"hole_depth": {"column": "MD", "unit": "m"}},
            },
            "do not map",
        ),
    ):
        with pytest.raises(MappingError, match=what):
            load_log(p, bad)


@pytest.mark.parametrize("well", ["usrop_f9a.csv", "usrop_f7.csv"])
def test_real_usrop_wells_calibrate_and_drill(real_path, well: str, tmp_path: Path) -> None:
    import gymnasium as gym

    import drill_env  # noqa: F401
    from drill_env.envs.config import Scenario

    path = real_path(f"usrop/{well}")
    lg = load_log(path, "usrop")
    assert lg.index == "depth" and lg.n_samples > 6000
    cal = calibrate_formation(lg)
    assert cal.within_10pct_test > 0.7 and cal.depth_indexed
    sc = Scenario.from_log(path, mapping="usrop")
    env = gym.make("drill_env/RopControl-v0", scenario=sc)
    env.reset(seed=1)
    env.action_space.seed(1)
    d0 = None
    for _ in range(30):
        _, _, term, _, info = env.step(env.action_space.sample())
        d0 = info["bit_depth_true_m"] if d0 is None else d0
        assert not term
    assert info["bit_depth_true_m"] > d0
    env.close()


def test_observer_benchmark_refuses_a_depth_log_by_name(tmp_path: Path) -> None:
    from drill_env.observer_bench.real import benchmark_real

    with pytest.raises(ValueError, match=r"depth-indexed log .* benchmark-rop"):
        benchmark_real([(usrop_like(tmp_path), "usrop")], tmp_path / "ob", figure=False)
