"""Robustness on mutilated copies of the shared real logs (issue 13), generated here, never shipped.

Each copy (a channel removed, imperial units, other time-zone forms, irregular sampling with gaps, null markers,
50× ROP spikes) must either replay with finite estimates on the segments it finds, or fail with the clear
message of an empty replay — never write a silent NaN file. Slices of the logs keep the suite fast: the Volve
CSV rows 15500–20000 (about 70 drilling segments) and the first 12000 rows of the SPE sample.
"""

from __future__ import annotations

import csv
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from drill_env.replay import replay
from drill_env.replay.diagnose import EmptyReplayError

VOLVE = "volve_f9a/F-9A_time_30s.csv"
PDC = "pdc_sample1/SampleData1.csv"
PDC_CODES = "pdc_sample1/RigStatesForSampleData1.txt"
FT, LBF, KGF = 0.3048, 4.4482216152605, 9.80665

VOLVE_MAP = {
    "time": {"column": "DateTime parsed", "format": "iso"},
    "nulls": {"values": [-999.25, "NULL"]},
    "channels": {
        "wob": {"column": "Weight on Bit kkgf", "unit": "kkgf"},
        "torque": {"column": "Average Surface Torque kN.m", "unit": "kN.m"},
        "rop": {"column": "Rate of Penetration m/h", "unit": "m/h"},
        "hole_depth": {"column": "Total Depth m", "unit": "m"},
        "bit_depth": {"column": "Bit Depth (MD) m", "unit": "m"},
        "rpm": {"column": "Average Rotary Speed rpm", "unit": "rpm"},
    },
}


def _volve_rows(real_path: Callable[[str], Path]) -> tuple[list[str], list[list[str]]]:
    with open(real_path(VOLVE), newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1 + 15500 : 1 + 20000]


def _write(tmp_path: Path, header: list[str], rows: list[list[str]], name: str = "log.csv") -> Path:
    p = tmp_path / name
    with open(p, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)
    return p


def _check(tmp_path: Path, log: Path, mapping: dict, **kw) -> dict:
    """Replay; a result must have finite estimates on its segments, a failure must be the clear message."""
    try:
        res = replay(log, mapping, tmp_path / "out", figure=False, **kw)
    except EmptyReplayError as exc:
        msg = str(exc)
        assert "no on-bottom segment" in msg or "NaN on all" in msg
        assert "channels missing or without values" in msg
        return {"status": "empty", "message": msg}
    except ValueError as exc:
        msg = str(exc)
        assert "bit_depth or block_position" in msg, msg
        return {"status": "refused", "message": msg}
    with open(res.files["replay_csv"], newline="") as fh:
        rows = list(csv.DictReader(fh))
    ob = np.array([r["on_bottom"] == "1" for r in rows])
    est = np.array([float(r["rop_est_m_per_h"]) if r["rop_est_m_per_h"] else np.nan for r in rows])
    assert res.summary["n_segments"] > 0 and ob.any()
    assert np.isfinite(est[ob]).mean() > 0.95 and np.isnan(est[~ob]).all()
    assert np.all(np.abs(est[ob][np.isfinite(est[ob])]) < 1000.0)
    return res.summary


@pytest.fixture
def volve(real_path):
    return _volve_rows(real_path)


def test_volve_slice_reference(tmp_path: Path, volve) -> None:
    s = _check(tmp_path, _write(tmp_path, *volve), VOLVE_MAP)
    assert s["n_segments"] >= 40 and s["agreement"]["ratio_est_to_progress"] == pytest.approx(1.0, abs=0.1)


@pytest.mark.parametrize("channel", ["wob", "torque", "rop", "hole_depth", "bit_depth", "rpm"])
def test_volve_each_channel_removed(tmp_path: Path, volve, channel: str) -> None:
    m = {**VOLVE_MAP, "channels": {k: v for k, v in VOLVE_MAP["channels"].items() if k != channel}}
    s = _check(tmp_path, _write(tmp_path, *volve), m)
    if channel == "bit_depth":
        assert s["status"] == "refused"
    elif channel == "hole_depth":  # running maximum of bit depth stands in, and says so
        assert s["status"] == "ok" and any("running maximum of bit depth" in n for n in s["notes"])
    else:
        assert s["status"] == "ok" and s["n_segments"] >= 40


def test_volve_imperial_units_give_the_same_segments(tmp_path: Path, volve) -> None:
    header, rows = volve
    j = {name: header.index(spec["column"]) for name, spec in VOLVE_MAP["channels"].items()}
    conv = {
        "hole_depth": 1 / FT,
        "bit_depth": 1 / FT,
        "rop": 1 / FT,
        "wob": KGF / LBF,
        "torque": 1e3 / (FT * LBF),
    }
    out = []
    for r in rows:
        r = list(r)
        for name, k in conv.items():
            if r[j[name]].strip():
                r[j[name]] = repr(float(r[j[name]]) * k)
        out.append(r)
    units = {"hole_depth": "ft", "bit_depth": "ft", "rop": "ft/h", "wob": "klbf", "torque": "ft.lbf"}
    m = {
        **VOLVE_MAP,
        "channels": {k: {**v, "unit": units.get(k, v["unit"])} for k, v in VOLVE_MAP["channels"].items()},
    }
    si = _check(tmp_path / "si", _write(tmp_path, header, rows, "si.csv"), VOLVE_MAP)
    imp = _check(tmp_path / "imp", _write(tmp_path, header, out, "imp.csv"), m)
    assert imp["n_segments"] == si["n_segments"]
    assert imp["agreement"]["rop_est_m_per_h"] == pytest.approx(si["agreement"]["rop_est_m_per_h"], rel=1e-6)


@pytest.mark.parametrize("form", ["naive", "offset+02:00", "Z"])
def test_volve_timestamps_with_and_without_utc_offset(tmp_path: Path, volve, form: str) -> None:
    import datetime as dt

    header, rows = volve
    out = []
    for r in rows:
        d = dt.datetime.fromisoformat(r[0])
        if form == "naive":
            txt = d.replace(tzinfo=None).isoformat(sep=" ")
        elif form == "Z":
            txt = d.strftime("%Y-%m-%dT%H:%M:%SZ")
        else:
            txt = d.astimezone(dt.timezone(dt.timedelta(hours=2))).isoformat()
        out.append([txt, *r[1:]])
    ref = _check(tmp_path / "ref", _write(tmp_path, header, rows, "ref.csv"), VOLVE_MAP)
    s = _check(tmp_path / "x", _write(tmp_path, header, out, "x.csv"), VOLVE_MAP)
    assert s["n_segments"] == ref["n_segments"]
    assert s["agreement"]["rop_est_m_per_h"] == pytest.approx(ref["agreement"]["rop_est_m_per_h"], rel=1e-9)


def test_volve_irregular_sampling_with_gaps(tmp_path: Path, volve) -> None:
    header, rows = volve
    rng = np.random.default_rng(3)
    keep = [r for i, r in enumerate(rows) if rng.uniform() > 0.3 and not 1500 <= i < 1740]  # + a 2 h hole
    s = _check(tmp_path, _write(tmp_path, header, keep), VOLVE_MAP)
    assert s["status"] == "ok"


@pytest.mark.parametrize("marker", ["-999.25", "NULL", ""])
def test_volve_null_markers(tmp_path: Path, volve, marker: str) -> None:
    header, rows = volve
    rng = np.random.default_rng(4)
    out = [[c if j == 0 or rng.uniform() > 0.05 else marker for j, c in enumerate(r)] for r in rows]
    s = _check(tmp_path, _write(tmp_path, header, out), VOLVE_MAP)
    assert s["status"] == "ok" and s["n_segments"] >= 30


def test_volve_rop_spikes_of_50x_the_median(tmp_path: Path, volve) -> None:
    header, rows = volve
    j = header.index(VOLVE_MAP["channels"]["rop"]["column"])
    vals = np.array([float(r[j]) for r in rows if r[j].strip()])
    med = float(np.median(vals[vals > 0]))
    out = [list(r) for r in rows]
    for i in range(7, len(out), 53):
        if out[i][j].strip():
            out[i][j] = repr(50 * med)
    ref = _check(tmp_path / "ref", _write(tmp_path, header, rows, "ref.csv"), VOLVE_MAP)
    s = _check(tmp_path / "x", _write(tmp_path, header, out, "x.csv"), VOLVE_MAP)
    # the log's own ROP channel does not feed the observer: the estimate is unchanged
    assert s["agreement"]["rop_est_m_per_h"] == pytest.approx(ref["agreement"]["rop_est_m_per_h"], rel=1e-12)


PDC_MAP = {
    "csv": {"header": False},
    "time": {"column": 0, "unit": "s"},
    "nulls": {"values": [-999.25]},
    "channels": {
        "block_position": {"column": 1, "unit": "ft"},
        "hookload": {"column": 3, "unit": "klbf"},
        "rpm": {"column": 4, "unit": "rpm"},
        "spp": {"column": 7, "unit": "psi"},
        "torque": {"column": 8, "unit": "ft-lbf"},
    },
    "rig_state": {"codes": "wits", "file": "codes.txt"},
}


@pytest.mark.parametrize("drop", [None, "hookload", "rpm", "spp", "torque", "codes", "block_position"])
def test_pdc_each_channel_removed(tmp_path: Path, real_path, drop: str | None) -> None:
    n = 12000
    lines = real_path(PDC).read_text().splitlines()[:n]
    codes = real_path(PDC_CODES).read_text().splitlines()[:n]
    (tmp_path / "log.csv").write_text("\n".join(lines) + "\n")
    (tmp_path / "codes.txt").write_text("\n".join(codes) + "\n")
    m = {k: v for k, v in PDC_MAP.items() if not (drop == "codes" and k == "rig_state")}
    m["channels"] = {k: v for k, v in PDC_MAP["channels"].items() if k != drop}
    s = _check(tmp_path, tmp_path / "log.csv", m)
    if drop == "block_position":
        assert s["status"] == "refused"
    elif drop in (None, "rpm", "spp", "torque", "hookload"):
        assert s["status"] == "ok" and s["n_segments"] >= 3
