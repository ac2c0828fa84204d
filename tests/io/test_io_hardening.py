"""One test per class of the ~320 mutilated inputs of issue 13: tracebacks, hangs, misleading errors, silent errors.

Every input here is small and built in the test; each must give a clear error naming what is wrong, or be read
correctly (with a warning where the result could otherwise be silently wrong).
"""

from __future__ import annotations

import datetime as dt
import json
from pathlib import Path

import numpy as np
import pytest

from drill_env.io import LogFormatError, MappingError, load_csv, load_log, load_mapping, parse_unit
from drill_env.io.units import base_si_affine, channel_factor

FT, LBF = 0.3048, 4.4482216152605


def _map(extra: str = "", channels: str = 'bit_depth = { column = "BD", unit = "m" }\n') -> str:
    return f'[time]\ncolumn = "T"\nunit = "s"\n[channels]\n{channels}{extra}'


def _rows(n: int = 20) -> str:
    return "T,BD\n" + "\n".join(f"{i},{1000 + 0.01 * i}" for i in range(n)) + "\n"


# -- hangs -----------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("unit", ["ft**9**9**9", "10^10^9*m", "m**99", "m" * 80, "ft^(9)", "ft**9.5"])
def test_unit_grammar_refuses_towers_before_pint(unit: str) -> None:
    with pytest.raises(ValueError, match="not a unit expression this reader accepts"):
        parse_unit(unit)


def test_exponent_tower_in_las_and_witsml_does_not_hang(write) -> None:
    pytest.importorskip("lasio", reason="LAS reading needs lasio")
    las = (
        "~Version information\n VERS. 2.0 :\n WRAP. NO :\n~Well information\n NULL. -999.25 :\n"
        "~Curve information\n TIME.s : time\n BDEP.ft**9**9**9 : bit depth\n~ASCII\n 0 1\n 1 2\n"
    )
    log = load_log(write("tower.las", las))
    assert "bit_depth" not in log.channels and "bit_depth" in log.quality.rejected
    xml = (
        '<logs xmlns="http://www.witsml.org/schemas/1series" version="1.4.1.1"><log uid="a">'
        "<indexType>elapsed time</indexType><indexCurve>T</indexCurve><logData><mnemonicList>T,BITDEP"
        "</mnemonicList><unitList>s,10^10^9*m</unitList><data>0,1</data><data>1,2</data></logData></log></logs>"
    )
    log = load_log(write("tower.xml", xml))
    assert "bit_depth" in log.quality.rejected


def test_counts_in_a_mapping_are_bounded(write) -> None:
    with pytest.raises(MappingError, match="skip_rows must be an integer in"):
        load_mapping({"csv": {"skip_rows": 10_000_000_000}})
    with pytest.raises(MappingError, match="hold_min_samples"):
        load_mapping({"quality": {"hold_min_samples": 10**12}})
    # a skip larger than the file stops at its end (no loop over the requested count)
    m = write("m.toml", _map(extra="[csv]\nskip_rows = 999999\n"))
    with pytest.raises(LogFormatError, match="empty file"):
        load_csv(write("d.csv", _rows()), m)


# -- tracebacks ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("doc", "key"),
    [
        ({"quality": {"hold_channels": 5}}, "hold_channels"),
        ({"source": {"match": 5}}, "match"),
        ({"quality": {"unit_check": "no"}}, "unit_check"),
        ({"quality": {"ranges": {"wob": 5}}}, "ranges.wob"),
        ({"time": {"column": -1, "unit": "s"}}, "column"),
        ({"csv": {"encoding": "<unknown>"}}, "encoding"),
        ({"nulls": {"values": list(range(2000))}}, "values"),
    ],
)
def test_mapping_field_types_give_mapping_errors(doc: dict, key: str) -> None:
    with pytest.raises(MappingError, match=key):
        load_mapping(doc)


def test_extra_channel_in_degc_and_degf(write) -> None:
    assert base_si_affine("degC")[:2] == pytest.approx((1.0, 273.15))
    f, off, label = base_si_affine("degF")
    assert label == "K" and 212 * f + off == pytest.approx(373.15)
    m = write("m.toml", _map(extra='[extra]\nmud_temp = { column = "TMP", unit = "degC" }\n'))
    log = load_csv(write("d.csv", "T,BD,TMP\n0,1000,20\n1,1000,25\n"), m)
    np.testing.assert_allclose(log["mud_temp"], [293.15, 298.15])
    assert log.extra_units["mud_temp"] == "K"


def test_epoch_overflow_and_milliseconds(write) -> None:
    m = write(
        "e.toml",
        '[time]\ncolumn = "T"\nformat = "epoch"\n[channels]\nbit_depth = { column = "BD", unit = "m" }\n',
    )
    log = load_csv(write("e.csv", "T,BD\n1700000000,1\n-1e20,2\n1700000001,3\n"), m)
    assert log.n_samples == 2 and log.quality.n_bad_time == 1
    ms = "T,BD\n" + "\n".join(f"{1_700_000_000_000 + 1000 * i},{i}" for i in range(5)) + "\n"
    with pytest.raises(LogFormatError, match=r'unit = "ms"'):
        load_csv(write("ms.csv", ms), m)
    m_ms = write(
        "ms.toml",
        '[time]\ncolumn = "T"\nformat = "epoch"\nunit = "ms"\n[channels]\nbit_depth = { column = "BD", unit = "m" }\n',
    )
    log = load_csv(write("ms.csv", ms), m_ms)
    np.testing.assert_allclose(log.time_s, [0, 1, 2, 3, 4])
    assert log.start_time == dt.datetime.fromtimestamp(1_700_000_000, tz=dt.timezone.utc)


def test_out_at_an_existing_file_is_one_line_error(tmp_path: Path, write) -> None:
    from drill_env.cli import main

    m = write("m.toml", _map())
    d = write("d.csv", _rows())
    f = write("not_a_dir", "x")
    assert main(["replay", str(d), "--mapping", str(m), "--out", str(f), "--no-figure"]) == 2


# -- misleading errors -----------------------------------------------------------------------------------------


def test_bom_toml_is_read(tmp_path: Path) -> None:
    p = tmp_path / "bom.toml"
    p.write_bytes(b"\xef\xbb\xbf" + _map().encode())
    assert load_mapping(p).channels["bit_depth"].unit == "m"


def test_one_malformed_timestamp_is_one_bad_row(write) -> None:
    m = write(
        "i.toml",
        '[time]\ncolumn = "T"\nformat = "iso"\n[channels]\nbit_depth = { column = "BD", unit = "m" }\n',
    )
    rows = ["T,BD", "2020-01-01T00:00:00Z,1", "2020-13-45T99:00:00Z,2", "9999-12-31T23:59:59-14:00,3",
            "2020-01-01T00:00:02Z,4"]  # fmt: skip
    log = load_csv(write("i.csv", "\n".join(rows) + "\n"), m)
    assert log.n_samples == 2 and log.quality.n_bad_time == 2


@pytest.mark.parametrize(
    ("channel", "unit", "factor"),
    [
        ("bit_depth", "F", FT),
        ("hookload", "KLB", 1000 * LBF),
        ("torque", "FT.LB", FT * LBF),
        ("flow_in", "USGAL/MIN", 3.785411784e-3 / 60),
        ("bit_depth", "ftUS", 1200 / 3937),
        ("rop", "usft/h", 1200 / 3937 / 3600),
    ],
)
def test_las_unit_names_read_as_drillers_mean_them(channel: str, unit: str, factor: float) -> None:
    assert channel_factor(channel, unit) == pytest.approx(factor, rel=1e-9)


def test_all_nan_depth_names_the_reason(write, tmp_path: Path) -> None:
    from drill_env.replay import replay

    m = write("m.toml", _map())
    d = write("d.csv", 'T,BD\n0,"1000,5"\n1,"1000,6"\n2,"1000,7"\n')  # decimal commas
    with pytest.raises(ValueError, match="no finite value of 3: not a number 3"):
        replay(d, m, tmp_path / "o", figure=False)


# -- silently wrong --------------------------------------------------------------------------------------------


def test_duplicate_column_names_are_refused(write) -> None:
    m = write(
        "m.toml",
        _map(channels='bit_depth = { column = "BD", unit = "m" }\nwob = { column = "W", unit = "kN" }\n'),
    )
    with pytest.raises(MappingError, match="appears 2 times"):
        load_csv(write("d.csv", "T,BD,W,W\n0,1,2,3\n"), m)


def test_depths_in_different_units_warn(write) -> None:
    m = write(
        "m.toml",
        _map(
            channels='bit_depth = { column = "BD", unit = "m" }\nhole_depth = { column = "HD", unit = "m" }\n'
        ),
    )
    rows = "T,BD,HD\n" + "\n".join(f"{i},{(1000 + i) / FT:.3f},{1000 + i}" for i in range(30)) + "\n"
    log = load_csv(write("d.csv", rows), m)
    assert any("differ by a factor 0.305" in w for w in log.quality.warnings)


def test_far_future_row_with_drop_costs_one_row(write) -> None:
    t0 = 1_600_000_000
    rows = [f"{t0 + 10 * i},{1000 + i}" for i in range(3000)]
    rows[5] = f"{4_070_000_000},{1005}"  # 2098
    mm = write(
        "e.toml",
        '[time]\ncolumn = "T"\nformat = "epoch"\n[channels]\nbit_depth = { column = "BD", unit = "m" }\n[quality]\nnon_monotonic = "drop"\n',
    )
    log = load_csv(write("d.csv", "T,BD\n" + "\n".join(rows) + "\n"), mm)
    assert log.n_samples == 2999 and log.quality.n_out_of_order == 1


def test_dst_fall_back_in_naive_local_time_warns(write) -> None:
    m = write(
        "m.toml",
        '[time]\ncolumn = "T"\nformat = "%Y-%m-%d %H:%M"\n[channels]\nbit_depth = { column = "BD", unit = "m" }\n',
    )
    first = [f"2021-10-31 0{h}:{mi:02d}" for h in (0, 1) for mi in range(0, 60, 10)]
    again = [f"2021-10-31 01:{mi:02d}" for mi in range(0, 60, 10)] + ["2021-10-31 02:00"]  # 01:xx twice
    stamps = first + again
    rows = "T,BD\n" + "\n".join(f"{s},{1000 + i}" for i, s in enumerate(stamps)) + "\n"
    log = load_csv(write("d.csv", rows), m)
    assert any("daylight-saving" in w for w in log.quality.warnings)


def test_witsml_declared_null_differs_from_the_data(write) -> None:
    xml = (
        '<logs xmlns="http://www.witsml.org/schemas/1series" version="1.4.1.1"><log uid="a">'
        "<indexType>elapsed time</indexType><indexCurve>T</indexCurve><nullValue>-9999</nullValue>"
        "<logData><mnemonicList>T,BITDEP</mnemonicList><unitList>s,m</unitList>"
        "<data>0,1000</data><data>1,-999.25</data><data>2,-9999</data><data>3,1001</data></logData></log></logs>"
    )
    log = load_log(write("n.xml", xml))
    assert np.isnan(log["bit_depth"][[1, 2]]).all() and log.quality.channels["bit_depth"].n_null_marker == 2


# -- resources and trust ---------------------------------------------------------------------------------------


def test_rig_state_file_resolved_against_the_mapping_folder(tmp_path: Path) -> None:
    (tmp_path / "maps").mkdir()
    (tmp_path / "data").mkdir()
    d = tmp_path / "data" / "d.csv"
    d.write_text("T,BD\n0,1\n1,2\n")
    (tmp_path / "maps" / "codes.txt").write_text("2\n2\n")
    body = _map(extra='[rig_state]\ncodes = "wits"\nfile = "FILE"\n')
    mp = tmp_path / "maps" / "m.toml"
    mp.write_text(body.replace("FILE", "codes.txt"))
    log = load_csv(d, mp)
    assert any("resolved against the mapping's folder" in n for n in log.quality.notes)
    for bad in ("../data/d.csv", "/etc/passwd"):
        mp.write_text(body.replace("FILE", bad))
        with pytest.raises(MappingError, match="relative path inside"):
            load_csv(d, mp)
    (tmp_path / "maps" / "link.txt").symlink_to(tmp_path / "data" / "d.csv")
    mp.write_text(body.replace("FILE", "link.txt"))
    with pytest.raises(MappingError, match="outside the mapping's folder"):
        load_csv(d, mp)


def test_witsml_entity_expansion_refused(write) -> None:
    bomb = (
        '<?xml version="1.0"?><!DOCTYPE lolz [<!ENTITY lol "lol"><!ENTITY lol2 "&lol;&lol;&lol;&lol;">]>'
        '<logs xmlns="http://www.witsml.org/schemas/1series" version="1.4.1.1"><log uid="a">'
        "<indexType>elapsed time</indexType><logData><mnemonicList>T,X</mnemonicList><data>0,&lol2;</data>"
        "</logData></log></logs>"
    )
    with pytest.raises(LogFormatError, match="refused"):
        load_log(write("bomb.xml", bomb))


def test_quality_json_is_strict_json(write, tmp_path: Path) -> None:
    from drill_env.replay import replay

    m = write(
        "m.toml",
        _map(
            channels='bit_depth = { column = "BD", unit = "m" }\nhole_depth = { column = "BD", unit = "m" }\n'
        ),
    )
    res = replay(write("d.csv", _rows(200)), m, tmp_path / "o", figure=False, allow_empty=True)

    def refuse(name: str) -> None:
        raise AssertionError(f"non-standard JSON constant {name}")

    for k in ("quality_json", "summary_json"):
        data = json.loads(Path(res.files[k]).read_text(), parse_constant=refuse)  # NaN/Infinity would raise
        assert isinstance(data, dict) and data


def test_las_duplicate_mnemonics_are_named(write, tmp_path: Path) -> None:
    pytest.importorskip("lasio", reason="LAS reading needs lasio")
    from drill_env.replay import replay

    las = (
        "~Version information\n VERS. 2.0 :\n WRAP. NO :\n~Well information\n NULL. -999.25 :\n"
        "~Curve information\n TIME.s : time\n BDEP.m : bit depth\n BDEP.ft : bit depth again\n~ASCII\n"
        " 0 1000.0 3280\n 1 1000.1 3281\n 2 1000.2 3282\n"
    )
    p = write("dup.las", las)
    with pytest.raises(ValueError, match=r"'BDEP' appears 2 times .*BDEP:1, BDEP:2"):
        replay(p, None, tmp_path / "o", figure=False)
    log = load_log(p, {"channels": {"bit_depth": {"column": "BDEP:1"}}})
    np.testing.assert_allclose(log["bit_depth"], [1000.0, 1000.1, 1000.2])


def test_decimal_commas_are_read_when_declared(write) -> None:
    rows = 'T;BD\n0;"1000,5"\n1;1000,6\n2;1000,7\n'
    m = write("m.toml", _map(extra='[csv]\ndelimiter = ";"\ndecimal = ","\n'))
    log = load_csv(write("d.csv", rows), m)
    np.testing.assert_allclose(log["bit_depth"], [1000.5, 1000.6, 1000.7])
    with pytest.raises(MappingError, match="decimal and delimiter"):
        load_mapping({"csv": {"decimal": ","}})
