"""``python -m training.benchmark --suite v1`` end to end on a tiny budget (PPO and SAC, two training seeds, two
tasks, three evaluation seeds): training, model selection on the validation seeds, evaluation on the evaluation
seeds, the normalised scores, the hierarchical-bootstrap intervals and the report; a second call reuses the runs.
The numbers of such a run are not results (the budget is a smoke test's)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3", reason="needs stable-baselines3 and torch (extra `train`)")

from drill_env.suite import task
from training import benchmark
from training.bench_stats import iqm

ARGS = ["--suite", "v1", "--algos", "ppo", "sac", "--seeds", "2", "--tasks", "default", "heave",
        "--timesteps", "ppo=2048", "sac=256", "--hp", "ppo:n_steps=32", "ppo:batch_size=256",
        "sac:learning_starts=64", "sac:gradient_steps=1", "--eval-seeds", "3", "--eval-points", "1",
        "--bootstrap-reps", "200"]  # fmt: skip


def test_suite_benchmark_tiny_budget_whole_path(tmp_path: Path) -> None:
    md = tmp_path / "RESULTS.md"
    argv = [*ARGS, "--out", str(tmp_path / "bench"), "--results-md", str(md)]
    assert benchmark.main(argv) == 0
    runs = sorted((tmp_path / "bench" / "runs").glob("*/suite_eval.json"))
    assert [p.parent.name for p in runs] == sorted(
        f"{a}_{t}_s{s}" for a in ("ppo", "sac") for t in ("default", "heave") for s in (0, 1000)
    )
    recs = [json.loads(p.read_text()) for p in runs]
    for r in recs:
        t = task(r["task"])
        assert r["eval_seeds"] == list(t.eval_seeds[:3]) and not set(r["eval_seeds"]) & set(
            t.validation_seeds
        )
        assert r["selected"] == "validation best"  # EvalCallback ran on the validation seeds
        assert r["train_cpu_s"] > 0 and len(r["return"]) == 3
    scores = json.loads((tmp_path / "bench" / "suite_scores.json").read_text())
    for a in ("ppo", "sac"):
        for name in ("default", "heave"):
            t = task(name)
            mat = np.array(
                [t.normalised(np.array(r["return"])) for r in recs if r["algo"] == a and r["task"] == name]
            )
            point, lo, hi = scores["per_task"][a][name]["iqm"]
            assert point == pytest.approx(iqm(mat)) and lo <= point <= hi
            assert scores["per_task"][a][name]["runs"] == 2 and scores["per_task"][a][name]["seeds"] == 3
        assert len(scores["overall"][a]["iqm"]) == 3
    text = md.read_text()
    assert "python -m training.benchmark --suite v1" in text and "CPU-hours in all" in text
    assert "| `default` |" in text and "| `heave` (estimation-hard) |" in text and "## Closing note" in text
    assert scores["budget"]["runs"] == 8 and scores["budget"]["total_cpu_h"] > 0
    before = {p: p.stat().st_mtime_ns for p in runs}
    assert benchmark.main(argv) == 0  # reuses every run
    assert {p: p.stat().st_mtime_ns for p in runs} == before


def test_suite_benchmark_refuses_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert benchmark.main(["--suite", "v9", "--out", str(tmp_path)]) == 2
    assert "--suite must be one of" in capsys.readouterr().err
    assert benchmark.main(["--suite", "v1", "--tasks", "nope", "--out", str(tmp_path)]) == 2
    assert "has no task 'nope'" in capsys.readouterr().err
    assert benchmark.main(["--suite", "v1", "--algos", "td3", "--out", str(tmp_path)]) == 2
    assert "--algos for a suite" in capsys.readouterr().err
    assert benchmark.main(["--out", str(tmp_path)]) == 2
    assert "--timesteps is required" in capsys.readouterr().err
