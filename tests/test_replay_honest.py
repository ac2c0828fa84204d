"""Replay on partial channel sets and its honest failure (issue 13): fallbacks named, empty replays refused."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pint", reason="drill_env.io needs pint (pip install drill_env[logs])")

from drill_env.io import RigStateRules, load_log
from drill_env.io.rigrules import slips_threshold
from drill_env.replay import replay
from drill_env.replay.diagnose import EmptyReplayError

BLOCK_N, STRING_N, WOB_N, ROP_M_PER_H = 150e3, 45e3, 25e3, 30.0


def _surface_hole(tmp_path: Path, seed: int = 0) -> tuple[Path, dict]:
    """1 s surface-hole log: bit depth, block position, hook load, RPM, flow; no hole depth, no WOB.

    A light string (45 kN above a 150 kN block): drilling hangs 170 kN, in slips 150 kN.
    """
    rng = np.random.default_rng(seed)
    rows = []
    t, bit, blk = 0.0, 200.0, 28.0
    for _stand in range(4):
        for phase, dur in (("drill", 1500), ("pickup", 60), ("slips", 300), ("down", 60)):
            for _ in range(dur):
                if phase == "drill":
                    bit += ROP_M_PER_H / 3600
                    blk -= ROP_M_PER_H / 3600
                    hk, rpm, q = BLOCK_N + STRING_N - WOB_N, 120.0, 0.03
                elif phase == "pickup":
                    bit -= 2.0 / 60
                    blk += 2.0 / 60
                    hk, rpm, q = BLOCK_N + STRING_N, 0.0, 0.03
                elif phase == "slips":
                    blk = min(blk + 0.1, 28.0)
                    hk, rpm, q = BLOCK_N, 0.0, 0.0
                else:
                    bit += 2.0 / 60
                    blk -= 2.0 / 60
                    hk, rpm, q = BLOCK_N + STRING_N, 60.0, 0.03
                rows.append(
                    f"{t:.1f},{bit + rng.normal(0, 0.002):.4f},{blk:.4f},{(hk + rng.normal(0, 500)) / 1e3:.3f},"
                    f"{rpm:.1f},{q * 60000:.1f}"
                )
                t += 1.0
    p = tmp_path / "surface.csv"
    p.write_text("T,BITD,BLK,HKLD,RPM,FLOW\n" + "\n".join(rows) + "\n")
    m = {
        "time": {"column": "T", "unit": "s"},
        "channels": {
            "bit_depth": {"column": "BITD", "unit": "m"},
            "block_position": {"column": "BLK", "unit": "m"},
            "hookload": {"column": "HKLD", "unit": "kN"},
            "rpm": {"column": "RPM", "unit": "rpm"},
            "flow_in": {"column": "FLOW", "unit": "l/min"},
        },
    }
    return p, m


def test_light_string_is_not_in_slips_while_drilling(tmp_path: Path) -> None:
    p, m = _surface_hole(tmp_path)
    log = load_log(p, m)
    thr, how = slips_threshold(log, RigStateRules())
    # the fixed 20 kN margin over the block weight would sit at the drilling hook load (170 kN)
    assert BLOCK_N < thr < BLOCK_N + STRING_N - WOB_N - 5e3 and "light string" in how


def test_partial_channels_find_segments_and_name_the_fallbacks(tmp_path: Path) -> None:
    p, m = _surface_hole(tmp_path)
    res = replay(p, m, tmp_path / "out", figure=False)
    s = res.summary
    assert s["status"] == "ok" and s["rig_state_source"] == "rules"
    assert any("hole depth derived as the running maximum of bit depth" in n for n in s["notes"])
    assert any("WOB derived from hook load" in n for n in s["notes"])
    long = [r for r in res.segments if r["duration_s"] > 600]
    assert len(long) == 4
    for r in long:
        assert r["rop_est_mean_m_per_h"] == pytest.approx(ROP_M_PER_H, rel=0.05)
        assert r["rop_hole_depth_m_per_h"] == pytest.approx(ROP_M_PER_H, rel=0.05)


def _flat_log(tmp_path: Path) -> tuple[Path, dict]:
    """Bit 300 m above a hole bottom that never moves: nothing is drilled."""
    t = np.arange(0.0, 3600.0, 5.0)
    lines = ["T,BITD,HOLED,WOB,RPM"] + [f"{x:.0f},1000.0,1300.0,0.0,0.0" for x in t]
    p = tmp_path / "flat.csv"
    p.write_text("\n".join(lines) + "\n")
    m = {
        "time": {"column": "T", "unit": "s"},
        "channels": {
            "bit_depth": {"column": "BITD", "unit": "m"},
            "hole_depth": {"column": "HOLED", "unit": "m"},
            "wob": {"column": "WOB", "unit": "kN"},
            "rpm": {"column": "RPM", "unit": "rpm"},
        },
    }
    return p, m


def test_no_segment_is_a_clear_failure_with_the_failed_rule(tmp_path: Path) -> None:
    p, m = _flat_log(tmp_path)
    with pytest.raises(EmptyReplayError) as err:
        replay(p, m, tmp_path / "out", figure=False)
    msg = str(err.value)
    for part in ("no on-bottom segment", "hookload", "rule 1", "300.00 m to hole depth", "grows by 0.00 m"):
        assert part in msg, part
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["status"] == "empty" and s["notes"][-1] in msg
    res = replay(p, m, tmp_path / "ok", figure=False, allow_empty=True)
    assert res.summary["n_segments"] == 0 and res.summary["status"] == "empty"


def test_all_nan_estimate_is_a_clear_failure(tmp_path: Path) -> None:
    """Codes say drilling where the bit depth is missing: the estimate would be NaN everywhere."""
    n = 400
    lines = ["T,BITD,CODE"]
    for i in range(n):
        bd = f"{1000 + i * 0.01:.3f}" if i < 100 else ""
        lines.append(f"{i * 5},{bd},{2 if i >= 200 else 3}")
    p = tmp_path / "codes.csv"
    p.write_text("\n".join(lines) + "\n")
    m = {
        "time": {"column": "T", "unit": "s"},
        "channels": {"bit_depth": {"column": "BITD", "unit": "m"}, "rig_state": {"column": "CODE"}},
        "rig_state": {"codes": "wits"},
    }
    with pytest.raises(EmptyReplayError, match="NaN on all 200 on-bottom samples"):
        replay(p, m, tmp_path / "out", figure=False)


def test_cli_empty_replay_exit_status_and_stderr(tmp_path: Path, capsys) -> None:
    from drill_env.cli import main
    from drill_env.replay import add_cli

    p, _ = _flat_log(tmp_path)
    mp = tmp_path / "m.toml"
    mp.write_text(
        '[time]\ncolumn = "T"\nunit = "s"\n[channels]\nbit_depth = { column = "BITD", unit = "m" }\n'
        'hole_depth = { column = "HOLED", unit = "m" }\nwob = { column = "WOB", unit = "kN" }\n'
        'rpm = { column = "RPM", unit = "rpm" }\n'
    )
    args = ["replay", str(p), "--mapping", str(mp), "--out", str(tmp_path / "o"), "--no-figure"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "no on-bottom segment" in err and "rule 1" in err
    parser = argparse.ArgumentParser()
    sub = add_cli(parser.add_subparsers())
    ns = parser.parse_args([*args, "--allow-empty"])
    assert ns.func(ns) == 0
    assert "no on-bottom segment" in capsys.readouterr().err
    assert "are empty cells (NaN) by design" in " ".join(sub.format_help().split())
