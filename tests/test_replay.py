"""drill_env.replay: synthetic logs with a known ROP, the shared real logs end to end, and the CLI."""

from __future__ import annotations

import csv
import json
import os
import sys
import types
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pint", reason="drill_env.io needs pint (pip install drill_env[logs])")

from drill_env.replay import replay

_DEFAULT_DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"

REPLAY_COLS = {"time_s", "on_bottom", "md_measured_m", "md_corrected_m", "rop_est_m_per_h"}
SEGMENT_COLS = {"start_s", "end_s", "rop_est_mean_m_per_h", "rop_hole_depth_m_per_h", "rop_log_mean_m_per_h"}


def _real(rel: str) -> Path:
    env = os.environ.get("DRILL_ENV_DATA")
    p = (Path(env).expanduser() if env else _DEFAULT_DATA) / rel
    if not p.is_file():
        pytest.skip(f"real drilling data {p.resolve()} absent (set DRILL_ENV_DATA)")
    return p


def _read(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    with open(path, newline="") as fh:
        r = csv.DictReader(fh)
        rows = list(r)
        return list(r.fieldnames or []), rows


def _col(rows: list[dict[str, str]], name: str) -> np.ndarray:
    return np.array([float(r[name]) if r[name] != "" else np.nan for r in rows])


# -- synthetic -------------------------------------------------------------------------------------------------

ROPS_M_PER_H = (20.0, 45.0, 12.0)


def _synthetic_csv(tmp_path: Path, seed: int = 0) -> tuple[Path, dict]:
    """5 s jittered log: three 30-min drilling stands at known ROP, each followed by a 10-min connection."""
    rng = np.random.default_rng(seed)
    t, bd, hd, wob, rop = [], [], [], [], []
    now, depth, hole = 0.0, 1500.0, 1500.0
    for r in ROPS_M_PER_H:
        for phase, dur in (("drill", 1800.0), ("conn", 600.0)):
            end = now + dur
            depth = hole if phase == "drill" else depth  # back on bottom
            while now < end:
                if phase == "drill":
                    depth += r / 3600 * 5.0
                    hole = max(hole, depth)
                    w = 8e4
                else:
                    depth = hole - 5.0  # picked up off bottom
                    w = 0.0
                t.append(now + rng.uniform(-0.8, 0.8))
                bd.append(depth + rng.normal(0, 0.005))
                hd.append(hole)
                wob.append(w + rng.normal(0, 2e3))
                rop.append(r if phase == "drill" else 0.0)
                now += 5.0
    lines = ["T,BITD,HOLED,WOB,ROP"]
    for i in range(len(t)):
        cells = [f"{t[i]:.2f}", f"{bd[i]:.4f}", f"{hd[i]:.4f}", f"{wob[i] / 1e3:.3f}", f"{rop[i]:.2f}"]
        if i % 97 == 5:
            cells[1] = "-999.25"  # null markers inside the drilling
        lines.append(",".join(cells))
    p = tmp_path / "synthetic.csv"
    p.write_text("\n".join(lines) + "\n")
    mapping = {
        "time": {"column": "T", "unit": "s"},
        "nulls": {"values": [-999.25]},
        "channels": {
            "bit_depth": {"column": "BITD", "unit": "m"},
            "hole_depth": {"column": "HOLED", "unit": "m"},
            "wob": {"column": "WOB", "unit": "kN"},
            "rop": {"column": "ROP", "unit": "m/h"},
        },
    }
    return p, mapping


def test_replay_synthetic_recovers_known_rop(tmp_path: Path) -> None:
    p, m = _synthetic_csv(tmp_path)
    res = replay(p, m, tmp_path / "out")
    segs = [s for s in res.segments if s["duration_s"] > 600]
    assert len(segs) == 3
    for s, true in zip(segs, ROPS_M_PER_H):
        assert s["rop_hole_depth_m_per_h"] == pytest.approx(true, rel=0.02)
        assert s["rop_log_mean_m_per_h"] == pytest.approx(true, rel=1e-6)
        # the restart transient (prior ROP 0, broad P0) is a few 5-s steps of a 30-min stand: measured < 0.5 %
        assert s["rop_est_mean_m_per_h"] == pytest.approx(true, rel=0.03)
    assert res.summary["dt_s"] == pytest.approx(5.0, abs=0.1)
    assert res.summary["dyn_elongation"] == "wob" and res.summary["rig_state_source"] == "rules"
    names, rows = _read(res.files["replay_csv"])
    assert REPLAY_COLS | {"rop_log_m_per_h", "hole_depth_m"} <= set(names)
    ob = _col(rows, "on_bottom").astype(bool)
    est = _col(rows, "rop_est_m_per_h")
    assert np.isnan(est[~ob]).all() and np.isfinite(est[ob]).mean() > 0.99
    q = json.loads(res.files["quality_json"].read_text())
    assert q["channels"]["bit_depth"]["n_null_marker"] > 0 and q["replay"]["n_filter_steps"] > 0
    assert res.files["figure_png"].stat().st_size > 10_000


def test_replay_block_position_only_with_rig_state_file(tmp_path: Path) -> None:
    """pdc_sample1-like: header-less, block height in ft, hook load in klbf, WITS codes in a side file."""
    rng = np.random.default_rng(1)
    rows, codes = [], []
    blk, t = 90.0, 0.0
    for r_m_per_h, n in ((30.0, 900), (None, 300), (15.0, 900)):
        for _ in range(n):
            if r_m_per_h is None:  # connection: in slips, block goes up a stand
                blk = min(blk + 0.25, 95.0)
                hk, code = 16.0, 3
            else:
                blk -= r_m_per_h / 3600 / 0.3048
                hk, code = 180.0, 2
            t += 1.0 + rng.uniform(-0.3, 0.3)
            rows.append(f"{t:.2f},{blk:.2f},{hk + rng.normal(0, 0.5):.1f}")
            codes.append(str(code))
    (tmp_path / "blk.csv").write_text("\n".join(rows) + "\n")
    (tmp_path / "states.txt").write_text("\n".join(codes) + "\n")
    m = {
        "csv": {"header": False},
        "time": {"column": 0, "unit": "s"},
        "channels": {
            "block_position": {"column": 1, "unit": "ft"},
            "hookload": {"column": 2, "unit": "klbf"},
        },
        "rig_state": {"codes": "wits", "file": "states.txt"},
    }
    res = replay(tmp_path / "blk.csv", m, tmp_path / "out", figure=False)
    s = res.summary
    assert s["md_source"] == "block_position" and not s["md_absolute"] and s["dyn_elongation"] == "zero"
    assert s["rig_state_source"] == "codes" and s["n_segments"] == 2
    for seg, true in zip(res.segments, (30.0, 15.0)):
        assert seg["progress_source"] == "bit_depth"
        assert seg["rop_hole_depth_m_per_h"] == pytest.approx(true, rel=0.03)
        assert seg["rop_est_mean_m_per_h"] == pytest.approx(true, rel=0.08)
    # the rebuilt bit depth does not move while in slips
    _, rows_out = _read(res.files["replay_csv"])
    md = _col(rows_out, "md_measured_m")
    assert np.nanmax(md[905:1195]) - np.nanmin(md[905:1195]) < 0.01


def test_replay_options_and_errors(tmp_path: Path) -> None:
    p, m = _synthetic_csv(tmp_path)
    nan = replay(p, m, tmp_path / "nan", dyn_elongation="nan", figure=False)
    zero = replay(p, m, tmp_path / "zero", dyn_elongation="zero", figure=False)
    cont = replay(p, m, tmp_path / "cont", gating="continuous", figure=False)
    a_zero, a_nan = zero.summary["agreement"], nan.summary["agreement"]
    assert a_zero["ratio_est_to_progress"] == pytest.approx(1.0, abs=0.06)
    # y2 missing: ROP and β_d are not separable and ΔL_dyn (Q33 large) absorbs the depth change: ROP far too low
    assert a_nan["ratio_est_to_progress"] < 0.5
    # continuous: the filter also runs off bottom (estimates everywhere) and carries the bit's off-bottom moves
    # into the next segment, so it only roughly agrees
    _, rows = _read(cont.files["replay_csv"])
    assert np.isfinite(_col(rows, "rop_est_m_per_h")).mean() > 0.95
    assert cont.summary["agreement"]["ratio_est_to_progress"] == pytest.approx(1.0, abs=0.4)
    with pytest.raises(ValueError, match="gating"):
        replay(p, m, tmp_path / "x", gating="sometimes")
    with pytest.raises(ValueError, match="observer 'nonexistent'"):
        replay(p, m, tmp_path / "x", observer="nonexistent")
    with pytest.raises(ValueError, match="hookload"):
        replay(p, m, tmp_path / "x", dyn_elongation="hookload")


def test_replay_uses_observer_registry_when_present(tmp_path: Path, monkeypatch) -> None:
    """An outside observer given as module:Class (pure Python: depth difference over one step) is built at the
    replay's step, bound and stepped slot by slot; its rows carry the class's name."""
    from drill_env.estimation.observers.base import Observer
    from drill_env.replay import available_observers

    class Differ(Observer):
        state_fields = ("rop_m_per_s", "dz_bit_m")

        def __init__(self, dt_s: float) -> None:
            self.dt_s = dt_s
            self.reset()

        def reset(self) -> None:
            self._x = np.zeros(2)
            self._last, self._steps = np.nan, 0

        def step(self, y):
            self._steps += 1
            if y is not None and np.isfinite(y[0]):
                if np.isfinite(self._last):
                    self._x[0] = (y[0] - self._last) / (self._steps * self.dt_s)
                self._last, self._x[1], self._steps = y[0], y[0], 0
            return self._x.copy()

        @property
        def x(self):
            return self._x

        P = None

    calls = []

    class Counting(Differ):
        def __init__(self, dt_s: float) -> None:
            calls.append(dt_s)
            super().__init__(dt_s)

    fake = types.ModuleType("differ_mod")
    fake.Differ = Counting
    monkeypatch.setitem(sys.modules, "differ_mod", fake)
    assert available_observers()[0] == "kf" and "kf_paper" in available_observers()
    p, m = _synthetic_csv(tmp_path)
    res = replay(p, m, tmp_path / "reg", observer="differ_mod:Differ", dyn_elongation="zero", figure=False)
    assert calls and all(c == pytest.approx(5.0, rel=0.01) for c in calls)  # built at the log's median step
    assert res.summary["observer"] == "differ_mod:Differ"
    segs = [s for s in res.segments if s["duration_s"] > 600]
    for s, true in zip(segs, ROPS_M_PER_H):
        assert s["rop_est_mean_m_per_h"] == pytest.approx(true, rel=0.1)  # noisy (5 mm / 5 s) but unbiased
    _, rows = _read(res.files["replay_csv"])
    assert np.isnan(_col(rows, "rop_est_std_m_per_h")).all()  # no covariance → no σ
    with pytest.raises(ValueError, match=r"observer 'other' not available .*available: kf, .*module:Class"):
        replay(p, m, tmp_path / "bad", observer="other")
    with pytest.raises(ValueError, match=r"observer 'differ_mod:Nope' not available .*cannot import it"):
        replay(p, m, tmp_path / "bad", observer="differ_mod:Nope")


def test_replay_with_installed_observer_registry(tmp_path: Path) -> None:
    """When drill_env.estimation.observers is installed, its observers run through the same replay."""
    obs = pytest.importorskip("drill_env.estimation.observers", reason="observer registry not installed")
    from drill_env.replay import available_observers

    names = available_observers()
    assert names[0] == "kf" and set(getattr(obs, "OBSERVERS", ())) <= set(names)
    p, m = _synthetic_csv(tmp_path)
    for name in ("alpha_beta", "savgol"):  # pure-Python ones: no compile time in this test
        if name not in names:
            continue
        res = replay(p, m, tmp_path / name, observer=name, figure=False)
        assert res.summary["agreement"]["ratio_est_to_progress"] == pytest.approx(1.0, abs=0.1), name


# -- real logs -------------------------------------------------------------------------------------------------

# Tolerance for the duration-weighted mean KF ROP over on-bottom segments of at least 10 min against the depth
# progress over the same segments: the KF differentiates the same depth signal, so it can only differ by its
# restart transient at each segment (prior ROP 0), by the bit tagging bottom in the first samples of a coded
# "drilling" segment, and by lag where the ROP changes. Measured with the default (Q scaled by Δt/0.01 s):
# 1.018 (pdc_sample1, 16 segments) and 0.987 (Volve CSV, 42 segments, 30-s data), per-segment median
# differences 0.9 % and 2.7 %; with the paper's Q per log step (a much slower filter) 1.047 and 1.032, 3.3 % and
# 6.8 %. For scale, the Volve log's own ROP channel differs from its hole-depth progress by 9 %. Hence ±10 % on
# the aggregate and a 10 % median per-segment difference.
REAL = [
    ("pdc_sample1/SampleData1.csv", "pdc_sample1", "codes", False),
    ("volve_f9a/F-9A_time_30s.csv", "volve_f9a_time_30s", "rules", True),
]


@pytest.mark.parametrize(("rel", "mapping", "rig_source", "has_rop"), REAL, ids=["pdc_sample1", "volve_csv"])
def test_replay_real_log(tmp_path: Path, rel: str, mapping: str, rig_source: str, has_rop: bool) -> None:
    res = replay(_real(rel), mapping, tmp_path)
    for k in ("replay_csv", "segments_csv", "quality_json", "summary_json", "figure_png"):
        assert res.files[k].is_file() and res.files[k].stat().st_size > 0
    names, rows = _read(res.files["replay_csv"])
    assert REPLAY_COLS <= set(names) and (("rop_log_m_per_h" in names) == has_rop)
    assert len(rows) == res.log.n_samples
    seg_names, seg_rows = _read(res.files["segments_csv"])
    assert SEGMENT_COLS <= set(seg_names) and len(seg_rows) == res.summary["n_segments"] >= 10
    s = res.summary
    assert s["rig_state_source"] == rig_source and 0.03 < s["on_bottom_fraction"] < 0.6
    a = s["agreement"]
    assert a["n_segments"] >= 10
    assert a["ratio_est_to_progress"] == pytest.approx(1.0, abs=0.10)
    assert a["median_rel_diff"] < 0.10
    est = _col(rows, "rop_est_m_per_h")[_col(rows, "on_bottom") == 1]
    assert np.isfinite(est).mean() > 0.95 and 5 < np.nanmedian(est) < 80
    q = json.loads(res.files["quality_json"].read_text())
    assert q["n_rows_read"] > 1000 and "replay" in q and q["channels"]
    # the table of docs/real-logs.md (python -m drill_env.replay.publish) is what this replay gives
    from drill_env.published import load
    from drill_env.replay.publish import LOGS

    (key,) = [r.split("/")[0] for _, r, m in LOGS if r == rel]
    pub = load("replay_logs")["values"]
    got = {
        "n_samples": s["n_samples"],
        "on_bottom_pct": 100.0 * s["on_bottom_fraction"],
        "n_segments_10min": a["n_segments"],
        "ratio_est_to_progress": a["ratio_est_to_progress"],
        "median_rel_diff_pct": 100.0 * a["median_rel_diff"],
    }
    for k, v in got.items():
        assert pub[f"{key}_{k}"] == pytest.approx(v, rel=1e-9), k


def test_replay_witsml_without_drilling(tmp_path: Path) -> None:
    """The Volve P&A log: no drilling code, the bit never within 800 m of the hole bottom → a clear refusal."""
    from drill_env.replay.diagnose import EmptyReplayError

    log = _real("volve_f9a/witsml_GenTime2_00001.xml")
    with pytest.raises(EmptyReplayError, match="no on-bottom segment") as err:
        replay(log, None, tmp_path / "strict", figure=False)
    msg = str(err.value)
    assert "activity codes" in msg and "DRILLING" in msg and "wob" in msg and "allow-empty" in msg
    s = json.loads((tmp_path / "strict" / "summary.json").read_text())
    assert s["status"] == "empty" and any("no on-bottom segment" in n for n in s["notes"])
    res = replay(log, None, tmp_path, figure=False, allow_empty=True)
    assert res.summary["n_segments"] == 0 and res.summary["rig_state_source"] == "codes"
    names, rows = _read(res.files["segments_csv"])
    assert SEGMENT_COLS <= set(names) and rows == []
    names, rows = _read(res.files["replay_csv"])
    assert len(rows) == 10000 and not np.isfinite(_col(rows, "rop_est_m_per_h")).any()


# -- CLI -------------------------------------------------------------------------------------------------------


def test_cli_replay(tmp_path: Path, capsys) -> None:
    from drill_env.cli import main

    p, _ = _synthetic_csv(tmp_path)
    mp = tmp_path / "m.toml"
    mp.write_text(
        '[time]\ncolumn = "T"\nunit = "s"\n[nulls]\nvalues = [-999.25]\n[channels]\n'
        'bit_depth = { column = "BITD", unit = "m" }\nhole_depth = { column = "HOLED", unit = "m" }\n'
        'wob = { column = "WOB", unit = "kN" }\nrop = { column = "ROP", unit = "m/h" }\n'
    )
    out = tmp_path / "cli"
    assert main(["replay", str(p), "--mapping", str(mp), "--out", str(out), "--observer", "kf"]) == 0
    assert (
        (out / "replay.csv").is_file() and (out / "segments.csv").is_file() and (out / "replay.png").is_file()
    )
    assert "on-bottom segments" in capsys.readouterr().out
    assert main(["replay", str(p), "--mapping", str(mp), "--out", str(out), "--observer", "nope"]) == 2
    assert "nope" in capsys.readouterr().err


def test_cli_replay_real_pdc(tmp_path: Path) -> None:
    from drill_env.cli import main

    log = _real("pdc_sample1/SampleData1.csv")
    assert main(["replay", str(log), "--mapping", "pdc_sample1", "--out", str(tmp_path), "--no-figure"]) == 0
    assert json.loads((tmp_path / "summary.json").read_text())["n_segments"] > 10


def test_published_replay_of_the_shipped_excerpt_is_what_the_code_computes() -> None:
    """The shipped-excerpt row of docs/real-logs.md's replay table (python -m drill_env.replay.publish)."""
    import drill_env.data
    from drill_env.published import load
    from drill_env.replay.publish import replay_row

    pub = load("replay_logs")["values"]
    got = replay_row(Path(drill_env.data.path("pdc_sample1")), "pdc_sample1")
    for k, v in got.items():
        if v is not None:
            assert pub[f"shipped_pdc_sample1_{k}"] == pytest.approx(v, rel=1e-9), k
