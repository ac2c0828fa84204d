"""Issue 20's classes of bad input, one test per class: no traceback, no hang, no silent wrong number; a one-line
error naming what to fix, or a warning where the output is still honest."""

from __future__ import annotations

import csv
import datetime as dt
import os
import random
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from drill_env.cli import main
from drill_env.io import load_log
from drill_env.io.inputs import readable_input
from drill_env.io.log import LogFormatError
from drill_env.io.scenario_from_log import calibrate_formation
from drill_env.replay import replay
from drill_env.replay.diagnose import EmptyReplayError

MAPPING = {
    "time": {"column": "T", "unit": "s"},
    "channels": {
        "hole_depth": {"column": "HD", "unit": "m"},
        "bit_depth": {"column": "BD", "unit": "m"},
        "wob": {"column": "WOB", "unit": "kN"},
        "rpm": {"column": "RPM", "unit": "rpm"},
        "rop": {"column": "ROP", "unit": "m/h"},
        "hookload": {"column": "HKLD", "unit": "kN"},
        "block_position": {"column": "BLK", "unit": "m"},
    },
}
HEADER = ["T", "HD", "BD", "WOB", "RPM", "ROP", "HKLD", "BLK"]


def rows(n: int = 2000, seed: int = 0) -> list[list[str]]:
    """10 s samples: 170 drilling at 30 m/h, 80 kN, 120 rpm, then 30 in slips 5 m off bottom (a connection)."""
    rng = np.random.default_rng(seed)
    out, t, hd = [], 0, 1000.0
    for k in range(n):
        ph = k % 200
        if ph < 170:
            hd += 30 / 3600 * 10
            r = [t, hd, hd, 80 + rng.normal(0, 2), 120, 30, 900, 20 - ph * 0.083]
        else:
            r = [t, hd, hd - 5, 0, 0, 0, 300, 10]
        out.append([f"{x:.4f}" if isinstance(x, float) else str(x) for x in r])
        t += 10
    return out


def write(path: Path, body: list[list[str]], header: list[str] = HEADER, delimiter: str = ",") -> Path:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh, delimiter=delimiter)
        w.writerow(header)
        w.writerows(body)
    return path


def notes_of(res) -> str:
    return " | ".join(res.summary["notes"])


# 1 ------------------------------------------------------------------------------------------------- units
def test_unit_mistakes_ft_as_m_and_rad_s_as_rpm_are_named(tmp_path: Path) -> None:
    body = rows()
    ft = [[r[0], f"{float(r[1]) / 0.3048:.3f}", f"{float(r[2]) / 0.3048:.3f}", *r[3:]] for r in body]
    res = replay(write(tmp_path / "ft.csv", ft), MAPPING, tmp_path / "o1", figure=False)
    assert "0.305x its depth progress" in notes_of(res) and "ft read as m" in notes_of(res)
    cal = calibrate_formation(load_log(tmp_path / "ft.csv", MAPPING))
    assert any("ft read as m" in n for n in cal.notes)
    rad = [[*r[:4], f"{float(r[4]) * 2 * np.pi / 60:.4f}", *r[5:]] for r in body]
    res = replay(write(tmp_path / "rad.csv", rad), MAPPING, tmp_path / "o2", figure=False)
    assert "rad/s mapped as rpm" in notes_of(res)
    cal = calibrate_formation(load_log(tmp_path / "rad.csv", MAPPING))
    assert any("rad/s mapped as rpm" in n for n in cal.notes)
    # a right log raises neither
    ok = replay(write(tmp_path / "ok.csv", body), MAPPING, tmp_path / "o3", figure=False)
    assert "its depth progress" not in notes_of(ok) and "rad/s" not in notes_of(ok)


# 2 ------------------------------------------------------------------------------------------ FIFO, pipe
def test_fifo_without_writer_fails_in_bounded_time_and_pipes_lose_nothing(tmp_path: Path) -> None:
    fifo = tmp_path / "log.csv"
    os.mkfifo(fifo)
    t0 = time.monotonic()
    with pytest.raises(LogFormatError, match=r"no data within 0\.3 s"), readable_input(fifo, wait_s=0.3):
        pass
    assert time.monotonic() - t0 < 5.0
    src = write(tmp_path / "plain.csv", rows())
    data = src.read_bytes()

    def feed() -> None:
        with open(fifo, "wb") as fh:  # blocks until the reader opens it
            for i in range(0, len(data), 1000):
                fh.write(data[i : i + 1000])

    th = threading.Thread(target=feed, daemon=True)
    th.start()
    piped = load_log(fifo, MAPPING)
    th.join(5)
    plain = load_log(src, MAPPING)
    assert piped.n_samples == plain.n_samples == 2000 and piped.source == str(fifo)  # first 2,048 bytes kept
    np.testing.assert_array_equal(piped["hole_depth"], plain["hole_depth"])
    r, w = os.pipe()
    threading.Thread(target=lambda: (os.write(w, data), os.close(w)), daemon=True).start()
    via_pipe = load_log(f"/dev/fd/{r}", {**MAPPING, "source": {"format": "csv"}})
    os.close(r)
    assert via_pipe.n_samples == 2000


# 3 --------------------------------------------------------------------------------------- bounded reads
def test_unbounded_inputs_are_refused_early(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(LogFormatError, match="NUL bytes"):
        load_log("/dev/zero", MAPPING)
    sparse = tmp_path / "sparse.csv"
    with open(sparse, "wb") as fh:
        fh.truncate(3 << 20)  # a sparse file of zeros
    with pytest.raises(LogFormatError, match="NUL bytes"):
        load_log(sparse, MAPPING)
    monkeypatch.setenv("DRILL_ENV_MAX_LOG_BYTES", "1000")
    with pytest.raises(LogFormatError, match="more than 1000"):
        load_log(write(tmp_path / "big.csv", rows(200)), MAPPING)
    monkeypatch.delenv("DRILL_ENV_MAX_LOG_BYTES")
    monkeypatch.setattr("drill_env.io.inputs.MAX_LINE_CHARS", 5000)
    wide = tmp_path / "wide.csv"
    wide.write_text(",".join(f"c{i}" for i in range(2000)) + "\n1,2\n")
    with pytest.raises(LogFormatError, match="longer than 5000 characters"):
        load_log(wide, MAPPING)
    monkeypatch.setattr("drill_env.io.csv_reader.MAX_COLUMNS", 100)
    wide.write_text(",".join(["T", *(f"c{i}" for i in range(150))]) + "\n1\n")
    with pytest.raises(LogFormatError, match="151 columns, more than 100"):
        load_log(wide, MAPPING)


# 4 --------------------------------------------------------------------------------- uncaught exceptions
def test_exceptions_that_reached_the_user_are_one_line_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import tomllib

    src = write(tmp_path / "ok.csv", rows())
    mp = tmp_path / "m.toml"
    mp.write_text(
        '[time]\ncolumn = "T"\nunit = "s"\n[channels]\n'
        + "".join(
            f'{k} = {{ column = "{v["column"]}", unit = "{v["unit"]}" }}\n'
            for k, v in MAPPING["channels"].items()
        )
    )
    assert tomllib.loads(mp.read_text())
    cases = []
    if Path("/sys").is_dir() and not os.access("/sys/x.toml", os.F_OK):
        cases.append(
            (["scenario", "from-log", str(src), "--mapping", str(mp), "--out", "/sys/x.toml"], "cannot be")
        )
    big = tmp_path / "big.toml"
    big.write_text(mp.read_text().replace('unit = "kN" }', 'unit = "kN", scale = 1' + "0" * 400 + " }", 1))
    cases.append((["replay", str(src), "--mapping", str(big), "--out", str(tmp_path / "o")], "scale must be"))
    deep = tmp_path / "deep.toml"
    deep.write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    cases.append(
        (["replay", str(src), "--mapping", str(deep), "--out", str(tmp_path / "o")], "nested too deeply")
    )
    cases.append((["scenario", "replay", str(deep), "--out", str(tmp_path / "o")], "nested too deeply"))
    enc = tmp_path / "enc.xml"
    enc.write_text('<?xml version="1.0" encoding="foo-bar"?>\n<logs></logs>\n')
    cases.append((["replay", str(enc), "--out", str(tmp_path / "o")], "encoding Python does not know"))
    bad_enc = tmp_path / "e.toml"
    bad_enc.write_text('[csv]\nencoding = "klingon"\n' + mp.read_text())
    cases.append((["replay", str(src), "--mapping", str(bad_enc), "--out", str(tmp_path / "o")], "encoding"))
    for argv, what in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip()
        assert what in err and "Traceback" not in err and len(err.splitlines()) == 1, (argv, err)


# 5 ------------------------------------------------------------------------ frozen logs, negative progress
def test_frozen_logs_are_not_drilling_and_negative_progress_is_not_agreement(tmp_path: Path) -> None:
    body = rows()
    frozen = write(tmp_path / "frozen.csv", [[r[0], *body[50][1:]] for r in body])
    with pytest.raises(EmptyReplayError, match="frozen log: every channel holds one value"):
        replay(frozen, MAPPING, tmp_path / "o1", figure=False)
    with pytest.raises(ValueError, match="frozen log"):
        calibrate_formation(load_log(frozen, MAPPING))
    from drill_env.observer_bench.real import benchmark_real

    board = benchmark_real([(frozen, MAPPING)], tmp_path / "ob", observers=["kf"], figure=False)[
        "leaderboard"
    ]
    assert board[0]["rank"] is None and board[0]["reason"]
    neg = [list(r) for r in body]
    for i in range(400, 570):  # a segment whose hole depth goes back (a depth reset)
        neg[i][1] = neg[i][2] = f"{float(body[400][1]) - (i - 400) * 0.08:.3f}"
    res = replay(write(tmp_path / "neg.csv", neg), MAPPING, tmp_path / "o2", figure=False)
    assert res.summary["agreement"]["n_negative_progress_left_out"] == 1
    assert "negative progress" in notes_of(res)


# 6 ------------------------------------------------------------------ decimal commas, channels 0 % valid
def test_decimal_commas_and_dead_channels_are_named(tmp_path: Path) -> None:
    body = rows()
    comma = [[r[0]] + [c.replace(".", ",") if i % 14 else c for c in r[1:]] for i, r in enumerate(body)]
    p = write(tmp_path / "comma.csv", comma, delimiter=";")
    with pytest.raises(LogFormatError, match=r'decimal commas: set \[csv\] decimal = ","'):
        load_log(p, {**MAPPING, "csv": {"delimiter": ";"}})
    assert load_log(p, {**MAPPING, "csv": {"delimiter": ";", "decimal": ","}}).n_samples == 2000
    huge = [[*r[:3], str(float(r[3]) * 1e6), *r[4:]] for r in body]  # WOB in N mapped as kN: all out of range
    with pytest.raises(ValueError, match=r"out of its plausible range .*the unit\?"):
        calibrate_formation(load_log(write(tmp_path / "w.csv", huge), MAPPING))
    no_flow = {**MAPPING, "channels": {**MAPPING["channels"], "flow_in": {"column": "F", "unit": "m3/s"},
                                        "spp": {"column": "P", "unit": "bar"}}}  # fmt: skip
    dead = write(tmp_path / "d.csv", [[*r, "x", "200"] for r in body], [*HEADER, "F", "P"])
    with pytest.raises(LogFormatError, match="not numbers"):
        load_log(dead, no_flow)
    nulls = write(tmp_path / "n.csv", [[*r, "-999.25", "200"] for r in body], [*HEADER, "F", "P"])
    res = replay(nulls, {**no_flow, "nulls": {"values": [-999.25]}}, tmp_path / "o", figure=False)
    note = next(n for n in res.summary["notes"] if "pumping from stand-pipe" in n)
    assert "flow_in (column 'F'" in note and "null markers 2000" in note  # not "the log has no flow in"


# 7 -------------------------------------------------------------------------------- rig-state codes
def test_rig_state_codes_are_cross_checked(tmp_path: Path) -> None:
    body = [[*r, "2"] for r in rows()]  # every code WITS "drilling", connections included
    p = write(tmp_path / "codes.csv", body, [*HEADER, "RS"])
    m = {**MAPPING, "channels": {**MAPPING["channels"], "rig_state": {"column": "RS", "unit": "1"}},
         "rig_state": {"codes": "wits"}}  # fmt: skip
    res = replay(p, m, tmp_path / "o1", figure=False)
    assert res.summary["rig_state_source"] == "rules" and "codes are not trustworthy" in notes_of(res)
    assert res.summary["on_bottom_fraction"] < 0.9
    forced = replay(p, m, tmp_path / "o2", figure=False, rig_source="codes")
    assert forced.summary["rig_state_source"] == "codes" and "given: kept" in notes_of(forced)
    cal = calibrate_formation(load_log(p, m))
    assert any("codes are not trustworthy" in n for n in cal.notes)
    import drill_env.data

    shipped = replay(drill_env.data.path("pdc_sample1"), "pdc_sample1", tmp_path / "o3", figure=False)
    assert shipped.summary["rig_state_source"] == "codes" and "trustworthy" not in notes_of(shipped)


# 8 -------------------------------------------------------------------------------- light-string log
def test_light_string_log_short_segments_and_wob_below_friction(tmp_path: Path) -> None:
    """A light geothermal string: 4 s on bottom at 1.3 kN, 20 s off; a connection (in slips at the block weight)
    every 500 s."""
    body = []
    t, hd = 0, 500.0
    for k in range(3000):  # 1 Hz
        ph, conn = k % 25, k % 500 >= 470
        if conn:
            body.append([str(t), f"{hd:.3f}", f"{hd - 3:.3f}", "0", "0", "0", "40", "5"])
        elif ph < 4:
            hd += 0.01
            body.append([str(t), f"{hd:.3f}", f"{hd:.3f}", "1.3", "60", "20", "148.7", "10"])
        else:
            body.append([str(t), f"{hd:.3f}", f"{hd - 1:.3f}", "0", "60", "0", "150", "12"])
        t += 1
    p = write(tmp_path / "geo.csv", body)
    from drill_env.observer_bench.real import benchmark_real

    for ms in (
        60.0,
        120.0,
        600.0,
    ):  # 120 s crashed ("operands could not be broadcast"); the default ranked NaN
        board = benchmark_real([(p, MAPPING)], tmp_path / f"ob{ms:g}", observers=["kf", "alpha_beta"],
                               min_segment_s=ms, figure=False)["leaderboard"]  # fmt: skip
        assert all(r["rank"] is None and "no on-bottom segment" in r["reason"] for r in board)
    res = replay(p, MAPPING, tmp_path / "o", figure=False, allow_empty=True)
    short = [r for r in res.segments if r["duration_s"] < 30]
    assert short and all(not np.isfinite(r["rop_hole_depth_m_per_h"]) for r in short)  # no ±80 m/h from 1 cm
    drill = [[r[0], r[1], r[2], r[3], r[4], r[5], "148.7" if r[3] == "1.3" else r[6], r[7]] for r in body]
    for i in range(
        len(drill)
    ):  # longer on-bottom runs, still at 1.3 kN: the bit never cuts on the model's law
        if drill[i][3] == "0" and drill[i][6] == "150":
            drill[i] = [drill[i][0], drill[i][1], drill[i][1], "1.3", "60", "20", "148.7", "10"]
    p2 = write(tmp_path / "geo2.csv", drill)
    with pytest.raises(ValueError, match=r"never exceeds the bit's wear-flat friction .*median 1\.30 kN"):
        calibrate_formation(load_log(p2, MAPPING))


# 9 ---------------------------------------------------------- units, versions, duplicates, dates, DST
def _witsml(names: str, units: str, rows_: list[str], root: str = "logs") -> str:
    data = "".join(f"<data>{r}</data>" for r in rows_)
    return (
        '<?xml version="1.0" encoding="UTF-8"?><logs xmlns="http://www.witsml.org/schemas/1series" '
        'version="1.4.1.1"><log uid="L"><indexType>date time</indexType><indexCurve>Time</indexCurve>'
        f"<logData><mnemonicList>{names}</mnemonicList><unitList>{units}</unitList>{data}</logData></log></logs>"
    )


def test_units_versions_duplicates_dates_and_dst(tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    from drill_env.io import units

    assert units.channel_factor("flow_in", "GAL/MIN") == pytest.approx(6.309e-5, rel=1e-3)
    assert units.channel_factor("torque", "FT*LBF") == pytest.approx(1.35582, rel=1e-4)
    ts = [f"2020-01-01T00:00:{i:02d}Z" for i in range(20)]
    dup = tmp_path / "dup.xml"
    dup.write_text(
        _witsml("Time,HKLD,HKLD", "s,kN,kN", [f"{t},{100 + i},{900 + i}" for i, t in enumerate(ts)])
    )
    lg = load_log(dup)
    assert any("'HKLD' appears 2 times" in w for w in lg.quality.warnings)
    assert lg["hookload"][0] == pytest.approx(100e3)
    w2 = tmp_path / "w2.xml"
    w2.write_text('<?xml version="1.0"?><Log xmlns="http://www.energistics.org/energyml/data/witsmlv2" '
                  'schemaVersion="2.0"/>')  # fmt: skip
    with pytest.raises(LogFormatError, match=r"WITSML 2\.x .* not supported"):
        load_log(w2)
    pytest.importorskip("lasio", reason="LAS reading needs lasio")
    las3 = tmp_path / "v3.las"
    las3.write_text("~VERSION INFORMATION\n VERS. 3.0 : CWLS LAS 3.0\n WRAP. NO :\n~ASCII\n0 1\n")
    with pytest.raises(LogFormatError, match=r"LAS version 3\.0 is not supported"):
        load_log(las3)
    las2 = tmp_path / "v2.las"
    las2.write_text(
        "~Version\n VERS. 2.0 :\n WRAP. NO :\n~Well\n STRT.s 0 :\n STOP.s 2 :\n STEP.s 1 :\n NULL. -999.25 :\n"
        "~Curve\n TIME.s : t\n BDEP.m : bit depth\n~ASCII\n0 100\n1 101\n2 102\n"
    )
    capfd.readouterr()
    assert load_log(las2).n_samples == 3
    assert capfd.readouterr().err == ""  # lasio's lines become notes, not stderr output
    base = dt.datetime(1899, 12, 30)
    body = rows(300)
    m_abs = {**MAPPING, "time": {"column": "T", "format": "%Y-%m-%d %H:%M:%S"}}
    old = [[(base + dt.timedelta(seconds=float(r[0]))).strftime("%Y-%m-%d %H:%M:%S"), *r[1:]] for r in body]
    with pytest.raises(LogFormatError, match=r"before 1900 .*1899-12-30"):
        load_log(write(tmp_path / "d1899.csv", old), m_abs)
    base = dt.datetime(2020, 11, 1)
    shuf = [[(base + dt.timedelta(seconds=float(r[0]))).strftime("%Y-%m-%d %H:%M:%S"), *r[1:]] for r in body]
    random.Random(1).shuffle(shuf)
    lg = load_log(write(tmp_path / "shuf.csv", shuf), m_abs)
    assert lg.quality.n_out_of_order > 0 and not any("daylight" in w for w in lg.quality.warnings)
