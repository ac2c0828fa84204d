"""Replay on degenerate inputs (issue 13): no tracebacks, one-line errors that say what to do."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pint", reason="drill_env.io needs pint (pip install drill_env[logs])")

from drill_env.replay import ReplayOptions, agreement, replay


def _row(duration: float, est: float, prog: float, log: float = float("nan")) -> dict:
    return {
        "duration_s": duration,
        "rop_est_mean_m_per_h": est,
        "rop_hole_depth_m_per_h": prog,
        "rop_log_mean_m_per_h": log,
    }


def test_agreement_with_zero_depth_progress_has_no_zero_division() -> None:
    """A frozen hole-depth channel (or hook load in lbf for klbf) gives segments without progress."""
    a = agreement([_row(900.0, 12.0, 0.0, 10.0), _row(1200.0, 8.0, 0.0, 0.0)], 600.0)
    assert (
        a["n_segments"] == 2 and np.isnan(a["ratio_est_to_progress"]) and np.isnan(a["ratio_log_to_progress"])
    )
    assert "median_rel_diff" not in a  # no segment progresses faster than 0.5 m/h
    a = agreement([_row(900.0, 12.0, 10.0, 11.0)], 600.0)
    assert a["ratio_est_to_progress"] == pytest.approx(1.2) and a["ratio_log_to_progress"] == pytest.approx(
        1.1
    )


def _slow_log(tmp_path: Path, dt: float) -> tuple[Path, dict]:
    t = np.arange(0.0, 12 * 3600.0, dt)
    bd = 1000.0 + 5.0 / 3600.0 * t
    lines = ["T,BD,HD"] + [f"{a:.0f},{b:.3f},{b:.3f}" for a, b in zip(t, bd)]
    p = tmp_path / "slow.csv"
    p.write_text("\n".join(lines) + "\n")
    m = {
        "time": {"column": "T", "unit": "s"},
        "channels": {
            "bit_depth": {"column": "BD", "unit": "m"},
            "hole_depth": {"column": "HD", "unit": "m"},
        },
        "quality": {"gap_factor": 3.0},
    }
    return p, m


def test_log_slower_than_60_s_says_what_to_do(tmp_path: Path) -> None:
    p, m = _slow_log(tmp_path, 120.0)
    with pytest.raises(ValueError, match=r"sampled every 120 s \(median\).*--dt 60"):
        replay(p, m, tmp_path / "o", figure=False)
    res = replay(p, m, tmp_path / "o60", figure=False, dt_s=60.0)
    assert res.summary["n_segments"] == 1
    assert res.segments[0]["rop_est_mean_m_per_h"] == pytest.approx(5.0, rel=0.05)
    assert res.summary["agreement"]["n_segments"] == 1


def test_options_are_validated_with_names_and_ranges() -> None:
    with pytest.raises(ValueError, match=r"dt_s must be in \(0, 60\] s"):
        ReplayOptions(dt_s=120.0)
    with pytest.raises(ValueError, match="allow_empty must be true or false"):
        ReplayOptions(allow_empty="yes")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="unknown option"):
        ReplayOptions.from_kwargs(gatting="segments")
    with pytest.raises(ValueError, match="either options= or keyword options"):
        replay("x.csv", None, "o", options=ReplayOptions(), gating="continuous")
    o = ReplayOptions(q=[1e-12, 1e-10, 1e-8, 1e-14])
    assert (
        o.q is not None and not o.q.flags.writeable and o.replace(gating="continuous").gating == "continuous"
    )


def _drilling_log(tmp_path: Path, *, frozen_bit: bool = False, spikes: bool = False) -> tuple[Path, dict]:
    """10 s log, 2 h drilling at 20 m/h with WOB; optionally a stuck bit-depth channel or in-range depth spikes."""
    t = np.arange(0.0, 7200.0, 10.0)
    hd = 1500.0 + 20.0 / 3600.0 * t
    bd = np.full(t.size, 1510.0) if frozen_bit else hd - 0.05
    if spikes:
        bd[100::97] += 300.0  # in range (0..15000 m), one sample each
    lines = ["T,BD,HD,WOB"] + [f"{a:.0f},{b:.4f},{h:.4f},80" for a, b, h in zip(t, bd, hd)]
    p = tmp_path / "drill.csv"
    p.write_text("\n".join(lines) + "\n")
    m = {
        "time": {"column": "T", "unit": "s"},
        "channels": {
            "bit_depth": {"column": "BD", "unit": "m"},
            "hole_depth": {"column": "HD", "unit": "m"},
            "wob": {"column": "WOB", "unit": "kN"},
        },
    }
    return p, m


def test_frozen_bit_depth_below_the_bottom_is_not_drilling(tmp_path: Path) -> None:
    from drill_env.replay.diagnose import EmptyReplayError

    p, m = _drilling_log(tmp_path, frozen_bit=True)
    with pytest.raises(EmptyReplayError, match="frozen bit-depth channel"):
        replay(p, m, tmp_path / "o", figure=False)


def test_in_range_depth_spikes_do_not_reach_the_observer(tmp_path: Path) -> None:
    p, m = _drilling_log(tmp_path, spikes=True)
    res = replay(p, m, tmp_path / "o", figure=False)
    assert any("depth spikes" in n for n in res.summary["notes"])
    est = [r["rop_est_mean_m_per_h"] for r in res.segments if r["duration_s"] > 600]
    assert est and all(e == pytest.approx(20.0, rel=0.05) for e in est)


def test_cli_names_the_shipped_mapping_it_picked_by_file_name(tmp_path, capsys) -> None:
    import drill_env.data
    from drill_env.cli import main

    pytest.importorskip("pint", reason="the log readers need pint (extra `logs`)")
    log = drill_env.data.path("pdc_sample1")
    assert main(["replay", str(log), "--out", str(tmp_path / "r"), "--no-figure"]) == 0
    assert "mapping 'pdc_sample1' (shipped, matched by the file name)" in capsys.readouterr().out
