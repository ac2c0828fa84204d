"""``drill-env demo`` (the README's main job) smoke run into tmp_path."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from drill_env.cli import main


def test_demo_writes_figure_log_and_summary(tmp_path):
    assert main(["demo", "--out", str(tmp_path), "--no-progress"]) == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["steps"] > 100 and s["metres_drilled"] > 5.0
    assert abs(s["mean_rop_est_m_per_h"] - s["mean_rop_true_m_per_h"]) < 0.1 * s["mean_rop_true_m_per_h"]
    assert s["run_time_s"] < 60.0
    with (tmp_path / "demo_log.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == s["steps"]
    assert {"rop_true_m_per_h", "rop_est_m_per_h", "obs_rop_m_per_h", "action_wob", "reward"} <= set(rows[0])
    assert (tmp_path / "demo_episode.png").stat().st_size > 20_000


def test_bad_out_is_one_line_without_traceback(tmp_path, capsys):
    """``--out`` at an existing file, under a file, or where folders cannot be made: exit 2 and one line."""
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    cases = {
        str(a_file): "a file of that name exists",
        str(a_file / "sub"): "is a file",
    }
    commands = (
        ["demo", "--no-progress"],
        ["reproduce", "case1", "--no-progress"],
        ["map", "--no-progress"],
        ["benchmark-observers", "--quick", "--no-progress"],
    )
    for out, why in cases.items():
        for cmd in commands:
            assert main([*cmd, "--out", out]) == 2, cmd
            err = capsys.readouterr().err.strip().splitlines()
            assert len(err) == 1 and "cannot create the output folder" in err[0] and why in err[0], (cmd, err)
            assert err[0].startswith(f"drill-env {cmd[0]}: error: --out {out}")


def test_data_command_prints_shipped_log(capsys):
    assert main(["data", "pdc_sample1"]) == 0
    p = Path(capsys.readouterr().out.strip())
    assert p.name == "SampleData1.csv" and p.is_file()
    assert (p.parent / "LICENSE").is_file() and "Apache" in (p.parent / "NOTICE").read_text()
    assert main(["data"]) == 0 and "pdc_sample1" in capsys.readouterr().out


def test_every_option_of_every_command_has_help():
    import argparse

    from drill_env.cli import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    missing = [
        f"{name} {'/'.join(a.option_strings) or a.dest}"
        for name, sp in sub.choices.items()
        for a in sp._actions
        if not a.help and not isinstance(a, argparse._HelpAction)
    ]
    assert not missing, missing


def test_published_demo_figures_equal_a_recompute(tmp_path):
    """docs/results/demo.json (the figures docs/quickstart.md quotes) is what the demo computes now."""
    from drill_env.cli import DEMO_VALUES
    from drill_env.demo import run_demo
    from drill_env.published import load

    got = load("demo")["values"]
    s = run_demo(tmp_path, seed=0, progress=False)
    for k in DEMO_VALUES:
        assert got[k] == pytest.approx(s[k], rel=1e-9, abs=1e-12), k
    assert got["end"] == s["episode_end"] and got["controller"] == s["controller"]
