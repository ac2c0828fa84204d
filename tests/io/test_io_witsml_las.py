"""WITSML 1.4.1.1 and LAS 2.0 readers on small synthetic files: null markers, units, mnemonics, time index."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drill_env.io import RigState, load_las, load_log, load_witsml


def _curve(mn: str, unit: str, null: str | None = None) -> str:
    nv = f"<nullValue>{null}</nullValue>" if null is not None else ""
    return f'<logCurveInfo uid="{mn}"><mnemonic>{mn}</mnemonic><unit>{unit}</unit>{nv}</logCurveInfo>'


def _witsml(curves: list[tuple[str, str, str | None]], rows: list[str], index_type: str = "date time") -> str:
    names = ",".join(c[0] for c in curves)
    units = ",".join(c[1] for c in curves)
    body = "".join(_curve(*c) for c in curves)
    data = "".join(f"<data>{r}</data>" for r in rows)
    return (
        '<?xml version="1.0" encoding="UTF-8"?>'
        '<logs xmlns="http://www.witsml.org/schemas/1series" version="1.4.1.1"><log uid="L1">'
        f"<indexType>{index_type}</indexType><indexCurve>{curves[0][0]}</indexCurve>"
        f"<nullValue>-999.25</nullValue>{body}<logData><mnemonicList>{names}</mnemonicList>"
        f"<unitList>{units}</unitList>{data}</logData></log></logs>"
    )


CURVES = [
    ("Time", "unitless", None),
    ("BITDEP", "m", None),
    ("MDEPTH", "m", None),
    ("HKLD", "kN", None),
    ("SURF_RPM", "c/s", "-1"),
    ("RigActivityCode", "unitless", None),
]


def test_witsml_nulls_units_and_codes(write) -> None:
    rows = [
        "2016-09-29T00:00:00.000Z,100,1000,800,1.5,111",
        "2016-09-29T00:00:05.000Z,-999.25,1000,,-1,111",
        "2016-09-29T00:00:10.000Z,101,1000,805,1.0,14",
        "2016-09-29T00:00:20.000Z,102,1000,-999.25,0.5,bogus",
    ]
    log = load_witsml(write("w.xml", _witsml(CURVES, rows)))
    q = log.quality.channels
    assert (
        q["bit_depth"].n_null_marker == 1 and q["hookload"].n_null_marker == 1 and q["hookload"].n_empty == 1
    )
    assert q["rpm"].n_null_marker == 1  # the curve's own nullValue (-1) wins for that curve
    assert q["rig_state"].n_unparseable == 1
    assert log["rpm"][0] == pytest.approx(1.5 * 2 * math.pi)  # c/s → rad/s
    assert log["hookload"][2] == pytest.approx(805e3)
    np.testing.assert_allclose(log.time_s, [0, 5, 10, 20])
    assert log.start_time is not None and log.start_time.isoformat() == "2016-09-29T00:00:00+00:00"
    assert log["rig_state"][0] == RigState.DRILLING and log["rig_state"][2] == RigState.IN_SLIPS
    assert log.rig_codes == "volve"


def test_witsml_elapsed_time_and_unknown_unit_rejected(write) -> None:
    curves = [("ETIM", "min", None), ("BITDEP", "m", None), ("HKLD", "bananas", None)]
    rows = ["0,100,1", "0.5,100.1,2", "1.0,100.2,3"]
    log = load_witsml(write("e.xml", _witsml(curves, rows, "elapsed time")))
    np.testing.assert_allclose(log.time_s, [0, 30, 60])
    assert "hookload" not in log  # never guessed
    assert "hookload" in log.quality.rejected and "bananas" in log.quality.rejected["hookload"]


def test_witsml_mapping_override_and_missing_mnemonic(write) -> None:
    p = write(
        "o.xml",
        _witsml(CURVES, ["2016-09-29T00:00:00Z,100,1000,800,1,1", "2016-09-29T00:00:05Z,100,1000,800,1,1"]),
    )
    log = load_witsml(p, {"channels": {"bit_depth": {"column": "MDEPTH"}}})
    assert log["bit_depth"][0] == 1000.0
    with pytest.raises(ValueError, match=r"mnemonic 'NOPE' not in .*o.xml"):
        load_witsml(p, {"channels": {"wob": {"column": "NOPE"}}})


LAS = """~Version information
 VERS.   2.0 : CWLS LAS version 2.0
 WRAP.   NO  : one line per depth step
~Well information
 STRT.s   0.0 :
 STOP.s   3.0 :
 STEP.s   1.0 :
 NULL.   -999.25 : null value
 WELL.   TEST :
~Curve information
 TIME.s     : elapsed time
 BDEP.ft    : bit depth
 HKLD.klbf  : hook load
 TQA.ft.lbf : torque
~ASCII
 0.0  1000.0  200.0  5000
 1.0  -999.25 201.0  5100
 2.0  1001.0  -999.25 5200
 3.0  1002.0  203.0  5300
"""


def test_las_reader_nulls_and_units(write) -> None:
    pytest.importorskip("lasio", reason="LAS reading needs lasio (pip install drill_env[logs])")
    log = load_log(write("t.las", LAS))
    assert log.quality.channels["bit_depth"].n_null_marker == 1
    assert log.quality.channels["hookload"].n_null_marker == 1
    assert log["bit_depth"][0] == pytest.approx(304.8)
    assert log["hookload"][0] == pytest.approx(200e3 * 4.4482216152605)
    assert log["torque"][0] == pytest.approx(5000 * 0.3048 * 4.4482216152605)
    np.testing.assert_allclose(log.time_s, [0, 1, 2, 3])


def test_las_depth_indexed_without_time_refused(write) -> None:
    pytest.importorskip("lasio")
    text = LAS.replace("TIME.s     : elapsed time", "DEPT.m     : depth").replace("STRT.s", "STRT.m")
    text = text.replace("STOP.s", "STOP.m").replace("STEP.s", "STEP.m")
    with pytest.raises(ValueError, match="no time curve"):
        load_las(write("d.las", text))


def test_las_garbage(write) -> None:
    pytest.importorskip("lasio")
    with pytest.raises(ValueError, match=r"g\.las"):
        load_las(write("g.las", "~V\nthis is not las\n~A\n1 2 3\nfoo\n"))


def test_las_without_lasio_gives_install_hint(write, monkeypatch) -> None:
    import sys

    monkeypatch.setitem(sys.modules, "lasio", None)  # import lasio → ImportError
    with pytest.raises(ImportError, match=r"pip install -e \"\.\[logs\]\""):
        load_las(write("t.las", LAS))
