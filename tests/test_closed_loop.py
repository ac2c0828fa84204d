"""Closed-loop observer benchmark (drill_env.observer_bench.closed_loop): tables, regret pairing, determinism,
serial == parallel, clear errors. Tiny episodes only (a few tens of control steps)."""

from __future__ import annotations

import csv
import json
import math
import re

import pytest
from scipy import stats

from drill_env.observer_bench import closed_loop as cl
from drill_env.observer_bench.closed_loop_report import LEADERBOARD_COLUMNS

REQUIRED = (
    "scenario",
    "controller",
    "observer",
    "footage_rate_m_per_h",
    "regret_m_per_h",
    "regret_ci_low_m_per_h",
    "regret_ci_high_m_per_h",
    "rop_rmse_m_per_h",
    "stick_slip_time_frac",
    "cost",
)
SEEDS = [300_000, 300_001]


def _strip_timing(row: dict) -> dict:
    return {k: v for k, v in row.items() if k != "env_steps_per_s"}


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> tuple:
    out = tmp_path_factory.mktemp("closed_loop")
    res = cl.benchmark_closed_loop(
        out, scenarios=["default"], controllers=["rop_seeker", "constant_best"],
        observers=["kf_paper", "raw", "alpha_beta"], n_seeds=2, duration_s=40.0, progress=False,
    )  # fmt: skip
    return out, res


def test_tiny_run_writes_the_leaderboard_with_the_named_columns(tiny_run: tuple) -> None:
    out, res = tiny_run
    with (out / "leaderboard.csv").open() as fh:
        reader = csv.DictReader(fh)
        rows = list(reader)
    assert set(REQUIRED) <= set(reader.fieldnames or ())
    assert tuple(reader.fieldnames or ()) == LEADERBOARD_COLUMNS
    # truth is added: 2 controllers x 4 observers
    assert len(rows) == 8
    assert {r["observer"] for r in rows} == {"truth", "kf_paper", "raw", "alpha_beta"}
    for r in rows:
        assert math.isfinite(float(r["footage_rate_m_per_h"])) and float(r["footage_rate_m_per_h"]) > 0
        assert 0.0 <= float(r["stick_slip_time_frac"]) <= 1.0
        assert float(r["cost"]) >= 0.0
    # ranked by footage rate within each (scenario, controller)
    for c in ("rop_seeker", "constant_best"):
        fr = [float(r["footage_rate_m_per_h"]) for r in rows if r["controller"] == c]
        assert fr == sorted(fr, reverse=True)
    with (out / "runs.csv").open() as fh:
        runs = list(csv.DictReader(fh))
    # 8 (controller, observer) pairs and the oracle reference, per seed
    assert len(runs) == 9 * 2 and {int(r["seed"]) for r in runs} == set(SEEDS)
    assert sum(r["controller"] == "oracle" for r in runs) == 2
    md = (out / "leaderboard.md").read_text()
    assert "## `default`" in md and "paired 95 % Student-t" in md
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["seeds"] == SEEDS and cfg["observers"][0] == "truth" and cfg["n_cells"] == 18
    for name in cfg["figures"]:
        assert (out / name).stat().st_size > 10_000
    assert (out / "summary.md").read_text().strip() == res["summary"]


def test_regret_of_the_truth_against_itself_is_exactly_zero(tiny_run: tuple) -> None:
    _, res = tiny_run
    truth = [r for r in res["leaderboard"] if r["observer"] == "truth"]
    assert len(truth) == 2
    vpe = "value_of_perfect_estimation_m_per_h"
    for r in truth:
        assert (r[vpe], r[f"{vpe}_ci_low"], r[f"{vpe}_ci_high"]) == (0.0, 0.0, 0.0)
        assert r["rop_rmse_m_per_h"] == 0.0
    # the reference bounds: the best of the oracle and the truth-fed run, never below any row on any seed
    for r in res["leaderboard"]:
        assert r["reference"] in ("oracle", "truth", "max(oracle, truth)") and r["reference_bounds"] == 1.0
        assert r["regret_m_per_h"] >= 0.0
        assert r["regret_m_per_h"] == pytest.approx(
            r["reference_footage_m_per_h"] - r["footage_rate_m_per_h"]
        )
    # an open-loop controller drills the same whatever the estimator: the estimator never reaches the rig
    cb = [r for r in res["leaderboard"] if r["controller"] == "constant_best"]
    for r in cb:
        assert (
            r[vpe] == 0.0
            and r["regret_vs_kf_paper_m_per_h"] == 0.0
            and r["regret_m_per_h"] == cb[0]["regret_m_per_h"]
        )
    rmse = {
        r["observer"]: r["rop_rmse_m_per_h"] for r in res["leaderboard"] if r["controller"] == "constant_best"
    }
    assert rmse["raw"] > 10 * rmse["kf_paper"]  # 100 Hz differentiation of measured depth is noise-dominated


def test_same_seed_same_result_and_serial_equals_parallel() -> None:
    cells = cl.make_cells(["default"], ["extremum_seeking"], ["kf_paper", "alpha_beta"], SEEDS, 40.0)
    serial = [_strip_timing(r) for r in cl.run_closed_loop(cells)]
    again = [_strip_timing(cl.run_cell(c)) for c in cells]
    parallel = [_strip_timing(r) for r in cl.run_closed_loop(cells, workers=2)]
    assert serial == again == parallel
    by_seed = {(r["observer"], r["seed"]): r["footage_rate_m_per_h"] for r in serial}
    assert by_seed[("kf_paper", SEEDS[0])] != by_seed[("kf_paper", SEEDS[1])]  # the seed matters


def test_aggregate_pairs_by_seed() -> None:
    def row(o: str, seed: int, fr: float) -> dict:
        return {"scenario": "s", "controller": "c", "observer": o, "seed": seed, "footage_rate_m_per_h": fr,
                **{m: 1.0 for m in cl.METRICS if m != "footage_rate_m_per_h"}}  # fmt: skip

    rows = [row("truth", 1, 10.0), row("truth", 2, 20.0), row("truth", 3, 30.0)]
    rows += [row("kf_paper", 1, 9.0), row("kf_paper", 2, 19.0), row("kf_paper", 3, 29.0)]
    rows += [row("raw", 3, 20.0), row("raw", 1, 4.0), row("raw", 2, 12.0)]  # seed order must not matter
    agg = {r["observer"]: r for r in cl.aggregate(rows)}
    assert agg["kf_paper"]["regret_m_per_h"] == pytest.approx(1.0)
    assert agg["kf_paper"]["regret_ci_low_m_per_h"] == agg["kf_paper"]["regret_ci_high_m_per_h"] == 1.0
    d = [6.0, 8.0, 10.0]  # truth − raw per seed
    half = stats.t.ppf(0.975, 2) * 2.0 / math.sqrt(3)
    assert agg["raw"]["regret_m_per_h"] == pytest.approx(8.0)
    assert agg["raw"]["regret_ci_low_m_per_h"] == pytest.approx(8.0 - half)
    assert agg["raw"]["regret_ci_high_m_per_h"] == pytest.approx(8.0 + half)
    assert agg["raw"]["regret_vs_kf_paper_m_per_h"] == pytest.approx(sum(d) / 3 - 1.0)
    assert agg["raw"]["vs_kf_paper"] == "worse" and agg["kf_paper"]["vs_kf_paper"] == "same"
    assert [agg[o]["footage_rank"] for o in ("truth", "kf_paper", "raw")] == [1.0, 2.0, 3.0]
    assert agg["raw"]["reference"] == "truth" and agg["raw"][
        "value_of_perfect_estimation_m_per_h"
    ] == pytest.approx(8.0)
    # with oracle episodes the reference per seed is the best of oracle and truth-fed run
    oracle = [{**row("truth", k, fr), "controller": "oracle"} for k, fr in ((1, 12.0), (2, 15.0), (3, 31.0))]
    agg = {r["observer"]: r for r in cl.aggregate(rows + oracle)}
    assert set(agg) == {"truth", "kf_paper", "raw"}  # the oracle episodes are the reference, not rows
    assert agg["raw"]["reference"] == "max(oracle, truth)"
    assert agg["raw"]["regret_m_per_h"] == pytest.approx(((12 - 4) + (20 - 12) + (31 - 20)) / 3)
    assert agg["raw"]["value_of_perfect_estimation_m_per_h"] == pytest.approx(8.0)  # unchanged
    assert (
        agg["truth"]["regret_m_per_h"] == pytest.approx((2 + 0 + 1) / 3)
        and agg["truth"]["reference_bounds"] == 1
    )
    assert (
        cl.aggregate(rows + oracle, intervals=False)[0]["regret_ci_low_m_per_h"]
        != cl.aggregate(rows + oracle, intervals=False)[0]["regret_ci_low_m_per_h"]
    )  # NaN: quick mode prints no intervals


def test_paired_t_interval() -> None:
    m, lo, hi = cl.paired_t_interval([1.0, 2.0, 3.0])
    half = stats.t.ppf(0.975, 2) / math.sqrt(3)
    assert (m, lo, hi) == pytest.approx((2.0, 2.0 - half, 2.0 + half))
    assert cl.paired_t_interval([4.0, 4.0]) == (4.0, 4.0, 4.0)
    m1, lo1, hi1 = cl.paired_t_interval([5.0])
    assert m1 == 5.0 and math.isnan(lo1) and math.isnan(hi1)


def test_truth_replaces_only_the_estimate_rows() -> None:
    import numpy as np

    from drill_env.envs import DrillingEnvConfig, DrillingVectorEnv

    cfg = DrillingEnvConfig.for_scenario("heave")
    env = DrillingVectorEnv(num_envs=2, config=cfg)
    env.reset(seed=[1, 2])
    for _ in range(3):
        obs, _, _, _, info = env.step(np.zeros((2, 2), dtype=np.float32))
    true = cl.inject_truth(obs, info, cfg.string.length_m)
    assert true.dtype == np.float32 and true.shape == obs.shape
    np.testing.assert_array_equal(true[:, 5:], obs[:, 5:])  # sensed rows untouched
    np.testing.assert_array_equal(true[:, 0], info["rop_true_m_per_h"].astype(np.float32))
    np.testing.assert_array_equal(true[:, [1, 4]], 0.0)
    np.testing.assert_allclose(true[:, 2], info["bit_depth_true_m"] - cfg.string.length_m, rtol=1e-6)
    assert np.all(np.abs(obs[:, 0] - true[:, 0]) > 0)  # the KF's estimate on heave is not the truth


def test_observer_settings() -> None:
    assert cl.observer_setting("truth") == ("kf_paper", "estimated", "rop_true_m_per_h", True)
    assert cl.observer_setting("true_obs").observation == "true"
    assert cl.observer_setting("raw")[0] == "raw_diff_md"
    assert cl.observer_setting("measured")[1] == "measured"
    assert cl.observer_setting("ukf") == ("ukf", "estimated", "rop_est_m_per_h", False)
    assert "rts" not in cl.available_observers()  # offline: not usable in the loop


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (
            {"scenarios": ["no_such_scenario"]},
            r"scenarios: unknown name\(s\) \['no_such_scenario'\]; choose from",
        ),
        ({"controllers": ["ppo"]}, r"controllers: unknown name\(s\) \['ppo'\]; choose from .*rop_seeker"),
        ({"observers": ["kalman"]}, r"observers: unknown name\(s\) \['kalman'\]; choose from .*kf_paper"),
        ({"observers": ["rts"]}, r"observers: unknown name\(s\) \['rts'\]"),
        ({"observers": ["raw", "raw"]}, r"given more than once"),
        ({"n_seeds": 0}, r"n_seeds \(--seeds\) must be an integer in \[1, 1000\]"),
        ({"workers": 0}, r"workers \(--workers\) must be an integer >= 1"),
        ({"duration_s": -5.0}, r"duration_s \(--duration\) must be in \[1, 604800\] s"),
    ],
)
def test_bad_input_gives_clear_errors(tmp_path, kwargs: dict, match: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError, match=match):
        cl.benchmark_closed_loop(tmp_path, progress=False, figures=False, **{"n_seeds": 1, **kwargs})
    assert not (tmp_path / "leaderboard.csv").exists()
    with pytest.raises(ValueError, match=r"observer must be one of \('truth', 'true_obs', 'raw', 'measured'"):
        cl.observer_setting("nope")


def test_cli_parses_and_reports_bad_names(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    import argparse

    from drill_env.observer_bench.closed_loop_cli import add_cli

    p = argparse.ArgumentParser(prog="drill-env")
    add_cli(p.add_subparsers(dest="command", required=True))
    args = p.parse_args(
        ["benchmark-closed-loop", "--out", str(tmp_path), "--quick", "--observers", "kf_paper,x"]
    )
    assert args.quick and args.observers == "kf_paper,x"
    with pytest.raises(ValueError, match=r"observers: unknown name\(s\) \['x'\]"):
        args.func(args)


def _csv_without_timings(path) -> list[dict]:  # type: ignore[no-untyped-def]
    with open(path, newline="") as fh:
        return [{k: v for k, v in r.items() if "steps_per_s" not in k} for r in csv.DictReader(fh)]


def test_killed_mid_grid_then_rerun_recomputes_only_the_missing_episodes(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """``kill -9`` of ``drill-env benchmark-closed-loop`` once 2 of its 6 episodes are stored, then the same
    command again: it reuses the stored episodes, computes the rest, and writes the tables of an uninterrupted run
    (timings aside); a changed setting (the episode length) reuses nothing."""
    import os
    import signal
    import subprocess
    import sys
    import time

    args = ["--scenarios", "heave", "--controllers", "rop_seeker", "--observers", "kf_paper,alpha_beta",
            "--seeds", "2", "--duration", "60", "--workers", "1", "--no-figures", "--no-progress", "--no-oracle"]  # fmt: skip
    cmd = [sys.executable, "-m", "drill_env.cli", "benchmark-closed-loop", *args]
    out = tmp_path / "killed"
    proc = subprocess.Popen([*cmd, "--out", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.monotonic()
    try:
        while time.monotonic() - t0 < 300 and len(list((out / "cells").glob("*.pkl"))) < 2:
            time.sleep(0.05)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    stored = len(list((out / "cells").glob("*.pkl")))
    assert 2 <= stored < 6, "the run was not killed mid-grid"
    assert not (out / "leaderboard.csv").exists()
    r = subprocess.run([*cmd, "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert f"{stored} of 6 cells reused" in r.stderr and f"{6 - stored} computed" in r.stderr
    ref = tmp_path / "uninterrupted"
    cl.benchmark_closed_loop(
        ref, scenarios=["heave"], controllers=["rop_seeker"], observers=["kf_paper", "alpha_beta"], n_seeds=2,
        duration_s=60.0, workers=1, figures=False, progress=False, reference=False,
    )  # fmt: skip
    for name in ("runs.csv", "leaderboard.csv", "overall.csv"):
        assert _csv_without_timings(out / name) == _csv_without_timings(ref / name), name
    assert not [p for p in out.rglob("*.tmp")] and os.path.isfile(out / "config.json")
    store_before = len(list((out / "cells").glob("*.pkl")))
    changed = [a if a != "60" else "61" for a in cmd]
    r = subprocess.run([*changed, "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0 and "cells reused" not in r.stderr  # a changed setting: nothing stale
    assert len(list((out / "cells").glob("*.pkl"))) == store_before + 6


def test_a_full_disk_stops_the_grid_with_one_line_naming_the_file(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """Files limited to 300 bytes (``RLIMIT_FSIZE`` in the child; a stored episode is larger): the command stops
    at the first episode it stores, rc 2, one line naming the file and the cause, and no file is left half
    written under a final name."""
    import resource
    import subprocess
    import sys

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (300, 300))

    out = tmp_path / "full"
    r = subprocess.run(
        [sys.executable, "-m", "drill_env.cli", "benchmark-closed-loop", "--scenarios", "heave", "--controllers",
         "rop_seeker", "--observers", "kf_paper", "--seeds", "1", "--duration", "30", "--workers", "1",
         "--no-figures", "--no-progress", "--no-oracle", "--out", str(out)],
        capture_output=True, text=True, timeout=600, preexec_fn=limit,
    )  # fmt: skip
    assert r.returncode == 2, r.stderr[-2000:]
    lines = r.stderr.strip().splitlines()
    assert "Traceback" not in r.stderr and len([ln for ln in lines if "error:" in ln]) == 1
    err = next(ln for ln in lines if "error:" in ln)
    assert err.startswith("drill-env benchmark-closed-loop: error: cannot write ") and "file too large" in err
    assert str(out / "cells") in err
    assert [p.name for p in out.rglob("*") if p.is_file()] == []  # nothing partial, nothing half-written


def test_quick_output_is_a_smoke_test_without_intervals_or_rank_correlations(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from drill_env.observer_bench.closed_loop_report import summary_paragraph, write_tables

    def row(o: str, c: str, seed: int, fr: float, rmse: float) -> dict:
        return {"scenario": "s", "controller": c, "observer": o, "seed": seed, "footage_rate_m_per_h": fr,
                **{m: 1.0 for m in cl.METRICS if m not in ("footage_rate_m_per_h", "rop_rmse_m_per_h")},
                "rop_rmse_m_per_h": rmse}  # fmt: skip

    rows = [
        row(o, c, k, fr + k + (c == "rop_seeker"), rmse)
        for c in ("rop_seeker", "constant_best")
        for k in (1, 2, 3)
        for o, fr, rmse in (
            ("truth", 30.0, 0.0),
            ("kf_paper", 28.0, 2.0),
            ("raw", 20.0, 50.0),
            ("ukf", 25.0, 3.0),
        )
    ]
    for quick in (True, False):
        agg = cl.aggregate(rows, intervals=not quick)
        ov = cl.overall(agg)
        config = {"quick": quick, "seeds": [1, 2, 3], "scenarios": ["s"], "controllers": ["rop_seeker", "constant_best"],
                  "observers": ["truth", "kf_paper", "raw", "ukf"], "duration_desc": "240 s"}  # fmt: skip
        text = summary_paragraph(agg, ov, config)
        write_tables(tmp_path, rows, agg, ov, config, text)
        md = (tmp_path / "leaderboard.md").read_text()
        if quick:
            assert "not for inference" in text and "not for inference" in md.splitlines()[2]
            assert (
                "Spearman" not in text and "significantly" not in text and not re.search(r"\d \[[-+]?\d", md)
            )
        else:
            assert "Spearman" in text and re.search(r"\d \[[-+]?\d", md) and "not for inference" not in md
