"""ε(depth) from a log (drill_env.io.scenario_from_log): recovered on a log drilled by the model's own law."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from drill_env.io import load_log
from drill_env.io.scenario_from_log import calibrate_formation
from drill_env.params.lumped import BitParams
from drill_env.physics.bitrock import wear_flat_friction

EPS = (150e6, 300e6, 220e6)  # [Pa] per 10 m layer


def _model_log(tmp_path: Path) -> Path:
    b = BitParams()
    wf, _, _ = wear_flat_friction(b.contact_strength_pa, b.radius_m, b.wear_flat_m, b.friction_mu, b.gamma)
    rng = np.random.default_rng(0)
    lines = ["T,HD,BD,WOB,RPM,ROP"]
    t, hd = 0.0, 2000.0
    while hd < 2000.0 + 10.0 * len(EPS) - 0.2:
        eps = EPS[min(int((hd - 2000.0) // 10.0), len(EPS) - 1)]
        w = rng.uniform(40e3, 120e3)
        om = rng.uniform(60, 140) * 2 * math.pi / 60
        v = (w - wf) * om / (2 * math.pi * b.zeta * b.radius_m * eps) * (1 + rng.normal(0, 0.02))
        for _ in range(6):  # 1 min at the same setpoints, 10 s samples
            hd += v * 10.0
            lines.append(
                f"{t:.0f},{hd:.4f},{hd:.4f},{w / 1e3:.3f},{om * 60 / (2 * math.pi):.2f},{v * 3600:.4f}"
            )
            t += 10.0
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


def test_profile_recovered_and_held_out_rop_reproduced(tmp_path: Path) -> None:
    cal = calibrate_formation(load_log(_model_log(tmp_path), MAPPING), layer_m=10.0)
    eps = [ly.rock_energy_pa for ly in cal.formation.layers]
    assert len(eps) in (3, 4)  # the last minute may end just below the third layer
    for got, want in zip(eps, EPS):
        assert got == pytest.approx(want, rel=0.05)
    assert cal.within_10pct_test >= 0.8 and (~cal.fit).sum() > 50
    s = cal.summary()
    assert s["corr_rop_test"] > 0.9


def test_missing_channels_are_named(tmp_path: Path) -> None:
    m = {**MAPPING, "channels": {k: v for k, v in MAPPING["channels"].items() if k != "wob"}}
    with pytest.raises(ValueError, match=r"needs \['wob'\]"):
        calibrate_formation(load_log(_model_log(tmp_path), m))


def test_volve_csv_profile_runs_and_reports_the_held_out_error(real_path) -> None:
    cal = calibrate_formation(load_log(real_path("volve_f9a/F-9A_time_30s.csv"), "volve_f9a_time_30s"))
    s = cal.summary()
    assert s["n_samples"] > 2000 and 0.0 <= s["within_10pct_test"] <= 1.0 and np.isfinite(s["corr_rop_test"])
    assert all(1e6 <= ly.rock_energy_pa <= 400e6 for ly in cal.formation.layers)
