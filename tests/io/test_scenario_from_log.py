"""ε(depth) from a log (drill_env.io.scenario_from_log): recovered on a log drilled by the model's own law, the
held-out check computed from the data (and independent of the held-out samples), the shipped Volve interval."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from drill_env.io import load_log
from drill_env.io.scenario_from_log import calibrate_formation, scenario_from_log, steady_rop
from drill_env.params.lumped import BitParams
from drill_env.physics.bitrock import steady_state, wear_flat_friction

EPS = (150e6, 300e6, 220e6)  # [Pa] per 10 m layer


def _drill(
    lines: list[str], rng: np.random.Generator, t: float, hd: float, end_m: float, eps_at: Any,
    wob_kn: tuple[float, float] = (40.0, 120.0), rpm: tuple[float, float] = (60.0, 140.0), noise: float = 0.02,
    wob_factor: float = 1.0,
) -> float:  # fmt: skip
    """Append 10 s samples drilled by the model's steady law (8.5" bit) from hole depth ``hd`` to ``end_m``, setpoints
    held for 1 min, ε = ``eps_at(depth)``; WOB written ×wob_factor. Returns the time after the last sample."""
    b = BitParams()
    wf, _, _ = wear_flat_friction(b.contact_strength_pa, b.radius_m, b.wear_flat_m, b.friction_mu, b.gamma)
    while hd < end_m - 0.2:
        e = eps_at(hd)
        w = rng.uniform(*wob_kn) * 1e3
        om = rng.uniform(*rpm) * 2 * math.pi / 60
        v = (w - wf) * om / (2 * math.pi * b.zeta * b.radius_m * e) * (1 + rng.normal(0, noise))
        for _ in range(6):  # 1 min at the same setpoints, 10 s samples
            hd += v * 10.0
            lines.append(
                f"{t:.0f},{hd:.4f},{hd:.4f},{w * wob_factor / 1e3:.3f},{om * 60 / (2 * math.pi):.2f},{v * 3600:.4f}"
            )
            t += 10.0
    return t


def model_log(
    tmp_path: Path, eps: tuple[float, ...] = EPS, wob_kn: tuple[float, float] = (40.0, 120.0),
    rpm: tuple[float, float] = (60.0, 140.0), noise: float = 0.02, wob_factor: float = 1.0, seed: int = 0,
) -> Path:  # fmt: skip
    """A 10 s log drilled by the model's steady law (8.5" bit), setpoints held for 1 min; WOB written ×wob_factor
    (a larger bit needs proportionally more WOB for the same ROP)."""
    lines = ["T,HD,BD,WOB,RPM,ROP"]
    _drill(lines, np.random.default_rng(seed), 0.0, 2000.0, 2000.0 + 10.0 * len(eps),
           lambda hd: eps[min(int((hd - 2000.0) // 10.0), len(eps) - 1)], wob_kn, rpm, noise, wob_factor)  # fmt: skip
    p = tmp_path / "model.csv"
    p.write_text("\n".join(lines) + "\n")
    return p


MAPPING = {
    "time": {"column": "T", "unit": "s"},
    "channels": {
        "hole_depth": {"column": "HD", "unit": "m"},
        "bit_depth": {"column": "BD", "unit": "m"},
        "wob": {"column": "WOB", "unit": "kN"},
        "rpm": {"column": "RPM", "unit": "rpm"},
        "rop": {"column": "ROP", "unit": "m/h"},
    },
}


@pytest.mark.parametrize("holdout", ["alternate", "depth_blocks"])
def test_profile_recovered_and_held_out_rop_reproduced(tmp_path: Path, holdout: str) -> None:
    cal = calibrate_formation(load_log(model_log(tmp_path), MAPPING), layer_m=10.0, holdout=holdout,
                              holdout_block_m=2.0)  # fmt: skip
    eps = [ly.rock_energy_pa for ly in cal.formation.layers]
    assert len(eps) in (3, 4)  # the last minute may end just below the third layer
    for got, want in zip(eps, EPS):
        assert got == pytest.approx(want, rel=0.03)
    assert cal.steady.sum() > 200 and set(np.unique(cal.fold)) == {0, 1}
    assert cal.within_10pct_test >= 0.95  # 2 % ROP noise: all but the odd sample within 10 %
    assert cal.summary()["corr_rop_test"] > 0.95


def test_steady_rop_is_the_models_steady_state() -> None:
    """V from (W, Ω, ε) inverts docs/physics.md §A.4 (i): the steady state with that V imposed needs W."""
    b = BitParams()
    wf, tf, _ = wear_flat_friction(b.contact_strength_pa, b.radius_m, b.wear_flat_m, b.friction_mu, b.gamma)
    for w, om, e in ((50e3, 10.0, 60e6), (120e3, 15.0, 250e6)):
        v = float(steady_rop(w, om, e, b, wf))
        ss = steady_state(v, om, e, n_blades=b.n_blades, zeta=b.zeta, radius_m=b.radius_m, wf_n=wf, tf_nm=tf)
        assert ss["wob_n"] == pytest.approx(w, rel=1e-12)
    assert float(steady_rop(0.5 * wf, 10.0, 60e6, b, wf)) == 0.0  # below the friction threshold: no cutting


def test_held_out_prediction_does_not_see_the_held_out_samples(tmp_path: Path) -> None:
    """Changing the log's ROP at the samples of one fold leaves that fold's predictions unchanged (they come from
    the other fold's profile) and changes the other fold's: no leak from the tested samples into their own test."""
    path = model_log(tmp_path, noise=0.1)
    cal = calibrate_formation(load_log(path, MAPPING), layer_m=5.0)
    lines = path.read_text().splitlines()
    t_fold1 = {f"{t:.0f}" for t in cal.time_s[cal.fold == 1]}
    out = [lines[0]]
    for ln in lines[1:]:
        c = ln.split(",")
        if c[0] in t_fold1:
            c[5] = f"{float(c[5]) * 1.7:.4f}"
        out.append(",".join(c))
    p2 = tmp_path / "model2.csv"
    p2.write_text("\n".join(out) + "\n")
    cal2 = calibrate_formation(load_log(p2, MAPPING), layer_m=5.0)
    assert np.array_equal(cal2.fold, cal.fold) and np.array_equal(cal2.time_s, cal.time_s)
    f1 = cal.fold == 1
    np.testing.assert_allclose(cal2.rop_heldout_m_per_s[f1], cal.rop_heldout_m_per_s[f1], rtol=1e-12)
    assert not np.allclose(cal2.rop_heldout_m_per_s[~f1], cal.rop_heldout_m_per_s[~f1], rtol=0.05)
    assert cal2.within_10pct_test < cal.within_10pct_test  # the 1.7x samples are not predicted


def test_log_bit_diameter_maps_wob_per_unit_radius(tmp_path: Path) -> None:
    """A log drilled with a 17" bit carries twice the WOB of the 8.5" model for the same ε and ROP."""
    lg = load_log(model_log(tmp_path, wob_factor=2.0), MAPPING)
    naive = calibrate_formation(lg, layer_m=10.0)
    mapped = calibrate_formation(lg, layer_m=10.0, log_bit_diameter_in=17.0)
    assert mapped.wob_scale == pytest.approx(0.5, rel=1e-3)
    for ly, want in zip(mapped.formation.layers, EPS):
        assert ly.rock_energy_pa == pytest.approx(want, rel=0.03)
    assert naive.formation.layers[0].rock_energy_pa > 1.8 * EPS[0]
    assert any("WOB mapped" in n for n in mapped.notes)


def redrilled_log(tmp_path: Path, eps_again: float = 380e6) -> Path:
    """:func:`model_log`'s 30 m, then the depth steps back to 2015 m (a plug-back) and 2015–2030 m are drilled
    again through other rock (``eps_again``: cement, another hole) at the same law."""
    lines = model_log(tmp_path).read_text().splitlines()
    t = float(lines[-1].split(",")[0]) + 3600.0  # an hour out of the hole
    _drill(lines, np.random.default_rng(7), t, 2015.0, 2030.0, lambda hd: eps_again)
    p = tmp_path / "redrilled.csv"
    p.write_text("\n".join(lines) + "\n")
    return p


def test_depths_drilled_twice_keep_one_pass_per_layer(tmp_path: Path) -> None:
    """The depth steps back 15 m and the interval is drilled again through other rock: ``passes="last"`` (default)
    recovers the second pass's ε there and the first pass's above; ``"first"`` the first pass's throughout;
    ``"all"`` mixes them, and its held-out check is worse."""
    lg = load_log(redrilled_log(tmp_path), MAPPING)
    last = calibrate_formation(lg, layer_m=5.0)
    first = calibrate_formation(lg, layer_m=5.0, passes="first")
    mixed = calibrate_formation(lg, layer_m=5.0, passes="all")
    eps_last = [ly.rock_energy_pa for ly in last.formation.layers]
    eps_first = [ly.rock_energy_pa for ly in first.formation.layers]
    want_first = [EPS[0], EPS[0], EPS[1], EPS[1], EPS[2], EPS[2]]
    for j in range(6):
        if j < 3:  # 2000–2015 m: drilled once
            assert eps_last[j] == pytest.approx(want_first[j], rel=0.05)
        else:  # 2015–2030 m: the second pass
            assert eps_last[j] == pytest.approx(380e6, rel=0.05)
        assert eps_first[j] == pytest.approx(want_first[j], rel=0.05)
    assert last.n_setbacks == first.n_setbacks == mixed.n_setbacks == 1
    assert last.n_redrilled > 50 and first.n_redrilled > 50 and mixed.n_redrilled == 0
    assert any("steps back" in n for n in last.notes) and last.summary()["passes"] == "last"
    assert last.within_10pct_test > 0.9 and mixed.within_10pct_test < last.within_10pct_test - 0.2
    with pytest.raises(ValueError, match="passes must be one of"):
        calibrate_formation(lg, passes="newest")
    with pytest.raises(ValueError, match="setback_m"):
        calibrate_formation(lg, setback_m=0.0)


def test_missing_channels_and_bad_options_are_named(tmp_path: Path) -> None:
    m = {**MAPPING, "channels": {k: v for k, v in MAPPING["channels"].items() if k != "wob"}}
    lg = load_log(model_log(tmp_path), m)
    with pytest.raises(ValueError, match=r"needs \['wob'\]"):
        calibrate_formation(lg)
    lg = load_log(model_log(tmp_path), MAPPING)
    with pytest.raises(ValueError, match="holdout must be one of"):
        calibrate_formation(lg, holdout="tail")
    with pytest.raises(ValueError, match="layer_m"):
        calibrate_formation(lg, layer_m=0.0)
    with pytest.raises(ValueError, match="log_bit_diameter_in"):
        calibrate_formation(lg, log_bit_diameter_in=100.0)


def test_scenario_duration_and_name(tmp_path: Path) -> None:
    sc, cal = scenario_from_log(model_log(tmp_path), MAPPING, layer_m=10.0)
    assert sc.name == "log:model" and sc.formation == cal.formation
    assert sc.duration_s == pytest.approx(cal.steady.size * 10.0)


VOLVE = "volve_f9a/F-9A_time_30s.csv"


@pytest.fixture(scope="module")
def volve_cal(real_path):
    return calibrate_formation(load_log(real_path(VOLVE), "volve_f9a_time_30s"))


def _recompute_alternate(cal) -> float:
    """The held-out share recomputed from the per-sample arrays, independently of the module's code path."""
    k = np.floor((cal.depth_m - cal.depth0_m) / cal.layer_m).astype(int)
    st = cal.steady
    fold = np.zeros(k.size, int)
    for j in set(k[st].tolist()):
        idx = np.flatnonzero(st & (k == j))
        fold[idx[1::2]] = 1
    b = BitParams()
    wf = b.contact_strength_pa * b.radius_m * b.wear_flat_m
    hits = []
    for f in (0, 1):
        train = st & (fold != f)
        layers = sorted(set(k[train].tolist()))
        med = np.array([np.median(cal.eps_wob_pa[train & (k == j)]) for j in layers])
        prof = np.clip(np.interp(np.arange(k.max() + 1), layers, med), 1e6, 400e6)
        test = st & (fold == f)
        v = (
            (cal.wob_n[test] - wf)
            * cal.rpm_rad_per_s[test]
            / (2 * np.pi * b.zeta * b.radius_m * prof[k[test]])
        )
        hits.append(np.abs(v / cal.rop_m_per_s[test] - 1) < 0.1)
    return float(np.mean(np.concatenate(hits)))


def test_volve_csv_held_out_figure_is_computed_from_the_data(volve_cal) -> None:
    cal = volve_cal
    s = cal.summary()
    assert s["n_samples"] > 2000 and s["n_steady"] > 1500 and s["n_layers"] > 600
    assert all(1e6 <= ly.rock_energy_pa <= 400e6 for ly in cal.formation.layers)
    assert cal.within_10pct_test == pytest.approx(_recompute_alternate(cal), abs=1e-12)
    # each steady sample is held out exactly once, so the share is over all of them
    assert np.isfinite(cal.rop_heldout_m_per_s).all() and s["n_above_eps_range"] > 0
    assert 0.0 < cal.within_10pct_test_all <= cal.within_10pct_test < 1.0


def test_volve_csv_keeps_one_pass_of_the_interval_drilled_twice(volve_cal, real_path) -> None:
    """The F-9 A hole depth steps back once (995.7 -> 967.4 m) and those 28 m are drilled again days later at a
    quarter of the WOB: one pass per depth fits the profile better, held out, than mixing the two."""
    cal = volve_cal
    assert cal.n_setbacks == 1 and cal.passes == "last" and 100 < cal.n_redrilled < 400
    mixed = calibrate_formation(load_log(real_path(VOLVE), "volve_f9a_time_30s"), passes="all")
    assert mixed.n_redrilled == 0 and mixed.steady.sum() > cal.steady.sum()
    assert cal.within_10pct_test > mixed.within_10pct_test + 0.03
    assert cal.corr_heldout() > mixed.corr_heldout() + 0.1


SIZES = "12.25,8.5@883"  # Volve 15/9-F-9 A: 12 1/4 in from the window to 883 m MD, 8 1/2 in to TD (shared data README)


@pytest.fixture(scope="module")
def volve_sized(real_path):
    return calibrate_formation(load_log(real_path(VOLVE), "volve_f9a_time_30s"), log_bit_diameter_in=SIZES)


def test_volve_csv_hole_sizes_help_and_the_residual_has_structure(volve_cal, volve_sized) -> None:
    """The true hole sizes map the 12 1/4 in section's WOB onto the model's bit: held out better than reading the whole
    log as 8 1/2 in; what still fails sits in two depth intervals, at high WOB, where eps_W leaves the model's range."""
    sized = volve_sized
    assert sized.within_10pct_test > volve_cal.within_10pct_test + 0.03
    assert sorted({round(float(x), 2) for x in sized.bit_diameter_in}) == [8.5, 12.25]
    by_depth = {
        (r["lo"], r["hi"]): r for r in sized.residual_structure("depth_m", (480, 883, 970, 1160, 1210))
    }
    assert by_depth[(480, 883)]["within_10pct"] > 0.85  # the 12 1/4 in section, mapped
    assert (
        by_depth[(883, 970)]["within_10pct"] < 0.05
    )  # first pass of the 8 1/2 in hole: 190-200 kN at 104 rpm
    assert by_depth[(883, 970)]["eps_median_mpa"] > 600 and by_depth[(1160, 1210)]["eps_median_mpa"] > 450
    by_wob = sized.residual_structure("wob_kn", (0, 100, 250))
    assert by_wob[0]["within_10pct"] > 0.8 > 0.4 > by_wob[1]["within_10pct"]
    assert sized.torque_correction == "tare" and sized.n_torque_below_friction > 500


@pytest.mark.xfail(
    strict=True,
    reason="issue 20 check not met on the Volve CSV with --log-bit-diameter-in 12.25,8.5@883: held out 61.8 % of "
    "2,032 steady samples within 10 % (80 % asked; 57.6 % reading it all as 8.5 in). The misses sit in 883-970 m "
    "(pass 1 of the 8.5 in hole: 190-200 kN at 104 rpm, eps_W 630-940 MPa, bit torque below the bit's own "
    "friction at that WOB: the WOB is not on a rotary-driven bit there, sliding or a motor) and 1160-1206 m "
    "(eps_W 520 MPa, above the model's 400 MPa); docs/real-logs.md has the residual by depth, RPM and WOB",
)
def test_volve_csv_meets_the_issue_target(volve_sized) -> None:
    assert volve_sized.within_10pct_test >= 0.8


def test_published_calibration_is_what_the_code_computes(real_path) -> None:
    """docs/results/calibration_volve_f9a.json (docs/real-logs.md) holds what the calibration computes now."""
    from drill_env.io.calibration_report import calibration_tables
    from drill_env.published import load

    values, tables = calibration_tables(load_log(real_path(VOLVE), "volve_f9a_time_30s"), SIZES)
    pub = load("calibration_volve_f9a")
    for k, v in values.items():
        assert pub["values"][k] == (pytest.approx(v, rel=1e-9) if isinstance(v, float) else v), k
    for k, t in tables.items():
        assert pub["tables"][k]["rows"] == [pytest.approx(r, rel=1e-9) for r in t["rows"]], k
