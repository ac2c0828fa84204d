"""drill-env benchmark-rop (issue 20 item 5): the USROP paper's train-while-drilling protocol (fit on the first N,
predict the next 577, move on by 577) on a log drilled by the env's own law, where the physics row must win, and
the published tables of the two USROP wells recomputed."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from drill_env.cli import main
from drill_env.io import load_log
from drill_env.params.lumped import BitParams
from drill_env.physics.bitrock import wear_flat_friction
from drill_env.ropbench import INCREMENT, prepare, train_while_drilling

HEADER = "MD,WOB,RPM,ROP,DIA"


CHANGE = 1400  # row where the rock changes


def law_log(tmp_path: Path, n: int = 2400, seed: int = 0) -> Path:
    """A depth log drilled by the RGD steady law on a 12 1/4 in bit (WOB x 12.25/8.5), eps 120 then 250 MPa from
    row CHANGE, WOB and RPM changing every 25 rows."""
    rng = np.random.default_rng(seed)
    b = BitParams()
    wf, _, _ = wear_flat_friction(b.contact_strength_pa, b.radius_m, b.wear_flat_m, b.friction_mu, b.gamma)
    k = 12.25 / (2 * b.radius_m / 0.0254)
    rows = [HEADER]
    for i in range(n):
        if i % 25 == 0:
            w, rpm = rng.uniform(40e3, 120e3), rng.uniform(80.0, 180.0)
        e = 120e6 if i < CHANGE else 250e6
        v = (w - wf) * rpm * 2 * math.pi / 60 / (2 * math.pi * b.zeta * b.radius_m * e)
        rows.append(
            f"{1000 + 0.05 * i:.3f},{w * k / 1e3:.4f},{rpm:.2f},{v * 3600 * (1 + rng.normal(0, 0.01)):.4f},311.15"
        )
    p = tmp_path / "law.csv"
    p.write_text("\n".join(rows) + "\n")
    return p


MAPPING = {
    "depth": {"column": "MD", "unit": "m"},
    "channels": {
        "wob": {"column": "WOB", "unit": "kN"},
        "rpm": {"column": "RPM", "unit": "rpm"},
        "rop": {"column": "ROP", "unit": "m/h"},
        "hole_diameter": {"column": "DIA", "unit": "mm"},
    },
}


def test_protocol_windows_and_the_physics_row_on_the_laws_own_log(tmp_path: Path) -> None:
    data = prepare(load_log(law_log(tmp_path), MAPPING))
    res = train_while_drilling(data, models=("physics", "bingham", "persistence"))
    n = data.rop_m_per_h.size
    assert [w["n_train"] for w in res.windows] == list(range(INCREMENT, n, INCREMENT))
    assert sum(w["n_test"] for w in res.windows) == n - INCREMENT
    rows = {r["model"]: r for r in res.rows}
    assert all(r["n_predictions"] == n - INCREMENT for r in rows.values())
    # the law's own log: where the window it is fitted on (the last 577 past rows) and the window it predicts lie in
    # one rock, the physics model is exact up to the 1 % noise; it lags the change of rock by its fitting window
    clean = [
        w for w in res.windows if w["n_train"] + w["n_test"] <= CHANGE or w["n_train"] - INCREMENT >= CHANGE
    ]
    assert len(clean) == 2
    for w in clean:
        lo, hi = w["n_train"], w["n_train"] + w["n_test"]
        assert w["mae_physics"] < 0.02 * np.mean(data.rop_m_per_h[lo:hi])
        assert w["mae_physics"] < 0.3 * w["mae_persistence"]
    # no prediction looks ahead: the physics model's eps in a window comes from earlier rows only
    p = res.predictions["physics"]
    assert np.all(np.isnan(p[:INCREMENT])) and np.all(np.isfinite(p[INCREMENT:]))


def test_cli_writes_the_table_with_exactly_these_columns(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    log = law_log(tmp_path)
    mp = tmp_path / "m.toml"
    mp.write_text(
        '[depth]\ncolumn = "MD"\nunit = "m"\n[channels]\nwob = { column = "WOB", unit = "kN" }\n'
        'rpm = { column = "RPM", unit = "rpm" }\nrop = { column = "ROP", unit = "m/h" }\n'
        'hole_diameter = { column = "DIA", unit = "mm" }\n'
    )
    pytest.importorskip("sklearn", reason="random_forest / gradient_boosting need the ml extra")
    assert (
        main(["benchmark-rop", str(log), "--mapping", str(mp), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    )
    with open(tmp_path / "o" / "rop_models.csv") as fh:
        r = list(csv.reader(fh))
    assert r[0] == ["model", "mae_m_per_h", "mape_pct", "n_predictions"]
    assert {x[0] for x in r[1:]} >= {
        "physics",
        "random_forest",
        "gradient_boosting",
        "bingham",
        "persistence",
    }
    assert (tmp_path / "o" / "rop_models.png").stat().st_size > 5000
    assert "physics / best regressor" in capsys.readouterr().out


def test_bad_options_and_short_logs_are_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = prepare(load_log(law_log(tmp_path), MAPPING))
    with pytest.raises(ValueError, match="unknown model"):
        train_while_drilling(data, models=("physics", "xgboost"))
    with pytest.raises(ValueError, match="increment must be an integer"):
        train_while_drilling(data, increment=5)
    short = tmp_path / "short.csv"
    short.write_text("\n".join(law_log(tmp_path).read_text().splitlines()[:900]) + "\n")
    with pytest.raises(ValueError, match="at least 1154"):
        prepare(load_log(short, MAPPING))
    rc = main(
        ["benchmark-rop", str(short), "--out", str(tmp_path / "x"), "--mapping", str(tmp_path / "no.toml")]
    )
    assert rc == 2 and "error:" in capsys.readouterr().err


def _published_rows(name: str) -> dict[str, list]:
    from drill_env.published import load

    t = load(name)["tables"]["rop_models"]
    return {r[0]: r for r in t["rows"]}


@pytest.mark.parametrize("well", ["usrop_f7", "usrop_f9a"])
def test_published_fast_rows_are_what_the_code_computes(real_path, well: str) -> None:
    """physics, physics_all_past, bingham and persistence of docs/results/rop_models_<well>.json recomputed."""
    data = prepare(load_log(real_path(f"usrop/{well}.csv"), "usrop"), f"{well}.csv")
    res = train_while_drilling(data, models=("physics", "physics_all_past", "bingham", "persistence"))
    pub = _published_rows(f"rop_models_{well}")
    for r in res.rows:
        assert pub[r["model"]][1:] == [pytest.approx(r["mae_m_per_h"], rel=1e-9),
                                       pytest.approx(r["mape_pct"], rel=1e-9), r["n_predictions"]]  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("well", ["usrop_f7", "usrop_f9a"])
def test_published_regressor_rows_are_what_the_code_computes(real_path, well: str) -> None:
    pytest.importorskip("sklearn", reason="the ml extra")
    data = prepare(load_log(real_path(f"usrop/{well}.csv"), "usrop"), f"{well}.csv")
    res = train_while_drilling(data, models=("random_forest", "gradient_boosting"))
    pub = _published_rows(f"rop_models_{well}")
    for r in res.rows:
        assert pub[r["model"]][1] == pytest.approx(r["mae_m_per_h"], rel=1e-6)
