"""Hole size by depth and the bit's torque from the surface torque (issue 20 items 1–2): the sizes by depth given as
``12.25,8.5@883``, by the mapping or by a diameter channel map each section's WOB onto the model's bit; the string's
rotating torque is taken out by the log's off-bottom tare or by torque & drag, and the notes say which and how much."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from drill_env.io import load_log
from drill_env.io.bit_torque import load_survey, string_torque_td, survey_from_tvd
from drill_env.io.holesize import parse_hole_sizes
from drill_env.io.scenario_from_log import calibrate_formation
from drill_env.params.lumped import BitParams
from drill_env.physics.bitrock import wear_flat_friction
from drill_env.physics.trajectory import Trajectory

EPS = (150e6, 300e6, 220e6)  # [Pa] per 10 m layer from 2000 m
B = BitParams()
WF, TF, _ = wear_flat_friction(B.contact_strength_pa, B.radius_m, B.wear_flat_m, B.friction_mu, B.gamma)


def _string_torque(rpm: float) -> float:
    """The string's rotating torque of the synthetic well: friction plus viscous drag. # [N·m]"""
    return 3000.0 + 15.0 * rpm


def two_size_log(tmp_path: Path, *, torque: bool = False, diameter_col: bool = False, seed: int = 0) -> Path:
    """A 10 s log drilled by the model's steady law: 2000–2010 m with a 17" bit (twice the WOB and 4x the torque of
    the 8.5" model for the same ε and ROP), then 8.5"; setpoints held 1 min; every 3 min the bit is picked up 1 m and
    rotated off bottom at the same RPM for 40 s (a connection's off-bottom rotation). Surface torque = the bit's
    + :func:`_string_torque`."""
    rng = np.random.default_rng(seed)
    lines = ["T,HD,BD,WOB,RPM,ROP,TQ,DIA"]
    t, hd = 0.0, 2000.0
    n_set = 0
    while hd < 2029.8:
        e = EPS[min(int((hd - 2000.0) // 10.0), 2)]
        k = 2.0 if hd < 2010.0 else 1.0  # bit radius ratio to the model's
        w = rng.uniform(40.0, 120.0) * 1e3
        rpm = rng.uniform(60.0, 140.0)
        om = rpm * 2 * math.pi / 60
        v = (w - WF) * om / (2 * math.pi * B.zeta * B.radius_m * e) * (1 + rng.normal(0, 0.02))
        d = 2 * math.pi * v / om
        t_bit = 0.5 * e * B.radius_m**2 * d + TF
        for _ in range(6):
            hd += v * 10.0
            tq = (t_bit * k**2 + _string_torque(rpm)) / 1e3
            dia = 2 * B.radius_m * k * 1000.0
            lines.append(
                f"{t:.0f},{hd:.4f},{hd:.4f},{w * k / 1e3:.3f},{rpm:.2f},{v * 3600:.4f},{tq:.4f},{dia:.2f}"
            )
            t += 10.0
        n_set += 1
        if n_set % 3 == 0:  # off bottom, rotating at the same RPM, no WOB
            for _ in range(4):
                tq = _string_torque(rpm) / 1e3
                lines.append(f"{t:.0f},{hd:.4f},{hd - 1.0:.4f},0.0,{rpm:.2f},,{tq:.4f},{dia:.2f}")
                t += 10.0
    p = tmp_path / "two_sizes.csv"
    p.write_text("\n".join(lines) + "\n")
    return p


def mapping(torque: bool = False, diameter: bool = False, well: str | None = None) -> dict:
    ch = {
        "hole_depth": {"column": "HD", "unit": "m"},
        "bit_depth": {"column": "BD", "unit": "m"},
        "wob": {"column": "WOB", "unit": "kN"},
        "rpm": {"column": "RPM", "unit": "rpm"},
        "rop": {"column": "ROP", "unit": "m/h"},
    }
    if torque:
        ch["torque"] = {"column": "TQ", "unit": "kN.m"}
    if diameter:
        ch["hole_diameter"] = {"column": "DIA", "unit": "mm"}
    m: dict = {"time": {"column": "T", "unit": "s"}, "channels": ch}
    if well is not None:
        m["well"] = {"bit_diameter_in": well}
    return m


def _layers_mpa(cal) -> list[float]:
    return [ly.rock_energy_pa / 1e6 for ly in cal.formation.layers]


def test_hole_sizes_parse_every_form_and_name_bad_input() -> None:
    hs = parse_hole_sizes("12.25,8.5@883")
    assert hs.sections == ((-math.inf, 12.25), (883.0, 8.5))
    assert hs.describe() == "12.25 in from the start, 8.5 in from 883 m" and hs.spec() == "12.25,8.5@883"
    assert list(hs.diameter_in_at([500.0, 882.9, 883.0, 1200.0])) == [12.25, 12.25, 8.5, 8.5]
    assert parse_hole_sizes([12.25, [8.5, 883.0]]) == hs
    assert parse_hole_sizes(8.5).sections == ((-math.inf, 8.5),)
    assert parse_hole_sizes("17.5@0,12.25@500").diameter_in_at([100.0])[0] == 17.5
    for bad, what in (
        ("12.25,8.5", "needs the depth"),
        ("12.25,8.5@883,6@800", "must increase"),
        ("311", r"outside \[2, 40\] in"),
        ("12.25,x@883", "must be a number"),
        ("", "empty"),
        ("nan", "finite"),
        ("12.25,8.5@-5", "outside"),
        (",".join(["8.5@1"] * 200), "at most 100"),
    ):
        with pytest.raises(ValueError, match=what):
            parse_hole_sizes(bad)


@pytest.mark.parametrize("how", ["option", "mapping", "channel"])
def test_sizes_by_depth_map_each_sections_wob(tmp_path: Path, how: str) -> None:
    """17" over the first 10 m, 8.5" below: the profile is recovered with the sizes given by depth (option or
    mapping) or read from a diameter channel; one size for the whole log gets one section wrong by 2x."""
    path = two_size_log(tmp_path)
    if how == "option":
        cal = calibrate_formation(load_log(path, mapping()), layer_m=10.0, log_bit_diameter_in="17,8.5@2010")
    elif how == "mapping":
        cal = calibrate_formation(load_log(path, mapping(well="17,8.5@2010")), layer_m=10.0)
    else:
        cal = calibrate_formation(load_log(path, mapping(diameter=True)), layer_m=10.0)
    for got, want in zip(_layers_mpa(cal), EPS):  # a 4th layer holds the last few cm
        assert got == pytest.approx(want / 1e6, rel=0.04)
    assert sorted(set(np.round(cal.bit_diameter_in, 1))) == [8.5, 17.0]
    assert cal.within_10pct_test > 0.9
    note = next(n for n in cal.notes if "the log's bit from" in n)
    assert "(x0.500)" in note and "(x1.000)" in note
    assert ("hole_diameter channel" in note) == (how == "channel")
    one = calibrate_formation(load_log(path, mapping()), layer_m=10.0, log_bit_diameter_in=8.5)
    assert _layers_mpa(one)[0] > 1.8 * EPS[0] / 1e6 and _layers_mpa(one)[2] == pytest.approx(
        EPS[2] / 1e6, rel=0.04
    )


def test_off_bottom_rotating_tare_gives_the_bits_torque(tmp_path: Path) -> None:
    """Surface torque = bit torque + the string's rotating torque; the tare from the off-bottom rotation at the same
    RPM takes the string's share out, so ε_T from the bit torque equals the drilling law's ε; without it ε_T is
    inflated. The notes say what was used and how much it took out."""
    lg = load_log(two_size_log(tmp_path, torque=True), mapping(torque=True))
    cal = calibrate_formation(lg, layer_m=10.0, log_bit_diameter_in="17,8.5@2010")
    raw = calibrate_formation(lg, layer_m=10.0, log_bit_diameter_in="17,8.5@2010", torque_correction="none")
    assert cal.torque_correction == "tare" and raw.torque_correction == "none"
    st = cal.steady & np.isfinite(cal.torque_string_nm)
    assert st.sum() > 0.5 * cal.steady.sum()
    k = ((cal.depth_m - cal.depth0_m) // 10.0).astype(int)
    for j, want in enumerate(EPS):
        m = st & (k == j)
        assert np.median(cal.eps_torque_pa[m]) == pytest.approx(want, rel=0.03)
        assert np.median(raw.eps_torque_pa[raw.steady & (k == j)]) > 1.1 * want
    rpm = cal.rpm_rad_per_s[st] * 60 / (2 * math.pi)
    np.testing.assert_allclose(
        cal.torque_string_nm[st], _string_torque(rpm), rtol=0.04
    )  # RPM matched within 10 %
    note = next(n for n in cal.notes if n.startswith("torque:"))
    assert "off-bottom rotating tare" in note and "taken out: median" in note
    s = cal.summary()
    assert s["torque_removed_median_knm"] == pytest.approx(np.median(cal.torque_string_nm[cal.steady & np.isfinite(
        cal.torque_string_nm)]) / 1e3)  # fmt: skip
    assert 0 < s["torque_removed_pct"] < 100
    # the profile (from WOB) does not depend on the torque
    assert _layers_mpa(cal) == _layers_mpa(raw)


def test_survey_from_tvd_and_csv(tmp_path: Path) -> None:
    """A J-well (vertical to 500 m, 3°/30 m build to 45°, then tangent): the inclination comes back from TVD(MD),
    the same stations from a CSV."""
    tr = Trajectory([0.0, 500.0, 950.0, 2000.0], [0.0, 0.0, 45.0, 45.0], [0.0, 0.0, 0.0, 0.0])
    md = np.arange(0.0, 2000.0, 0.5)
    tvd = np.interp(md, *_tvd_table(tr))
    got = survey_from_tvd(md[400:], tvd[400:], station_m=30.0)
    inc = np.interp([300.0, 725.0, 1500.0], got.md_m, got.inclination_deg)
    assert inc == pytest.approx([0.0, 22.5, 45.0], abs=1.5)
    csv = tmp_path / "survey.csv"
    csv.write_text("MD m,Inc deg,Azi deg\n0,0,0\n500,0,0\n950,45,10\n2000,45,10\n")
    s = load_survey(csv)
    assert s.td_m == 2000.0 and float(s.inclination_deg[2]) == 45.0
    for text, what in (("MD,foo\n0,1\n5,2\n", "no column"), ("md,inc\n0,0\n10,x\n", "line 3")):
        csv.write_text(text)
        with pytest.raises(ValueError, match=what):
            load_survey(csv)
    with pytest.raises(ValueError, match="faster than MD"):
        survey_from_tvd([0.0, 100.0, 200.0], [0.0, 150.0, 300.0])


def _tvd_table(tr: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    el = tr.elements(0.0, tr.td_m, 1.0)
    md = np.r_[0.0, np.cumsum(el.ds_m)]
    return md, np.r_[0.0, np.cumsum(el.dtvd_m)]


def test_torque_and_drag_takes_the_strings_torque_out(tmp_path: Path) -> None:
    """A log whose surface torque is the bit's plus the project's torque & drag string torque (deviated well, at the
    sample's WOB): torque_correction='torque_drag' with that survey gives back the bit's torque."""
    tr = Trajectory([0.0, 500.0, 950.0, 2100.0], [0.0, 0.0, 45.0, 45.0], [0.0, 0.0, 0.0, 0.0])
    path = two_size_log(tmp_path, torque=True)
    lg = load_log(path, mapping(torque=True))
    rows = path.read_text().splitlines()
    hd = np.array([float(r.split(",")[1]) for r in rows[1:]])
    w = np.array([float(r.split(",")[3]) for r in rows[1:]]) * 1e3
    t_w, t_0 = string_torque_td(tr, hd, w, friction_factor=0.25)
    # WOB puts the string near the bit in compression, lowering the tension and so the side forces in the build
    assert np.all(t_w > 1000.0) and np.all(t_w <= t_0 + 1e-6) and np.max(t_0 - t_w) > 500.0
    # rewrite the torque column: bit torque + torque & drag (instead of the synthetic string torque)
    out = [rows[0]]
    for r, sw in zip(rows[1:], t_w, strict=True):
        f = r.split(",")
        rpm = float(f[4])
        f[6] = f"{float(f[6]) - _string_torque(rpm) / 1e3 + sw / 1e3:.5f}"
        out.append(",".join(f))
    path.write_text("\n".join(out) + "\n")
    lg = load_log(path, mapping(torque=True))
    cal = calibrate_formation(
        lg, layer_m=10.0, log_bit_diameter_in="17,8.5@2010", survey=tr, torque_correction="torque_drag"
    )
    assert cal.torque_correction == "torque_drag"
    k = ((cal.depth_m - cal.depth0_m) // 10.0).astype(int)
    for j, want in enumerate(EPS):
        assert np.median(cal.eps_torque_pa[cal.steady & (k == j)]) == pytest.approx(want, rel=0.03)
    assert any("torque & drag (friction factor 0.25)" in n for n in cal.notes)
    with pytest.raises(ValueError, match="needs a survey"):
        calibrate_formation(lg, torque_correction="torque_drag")
