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

ARGS = ["--suite", "v1", "--algos", "ppo", "sac", "--seeds", "2", "--tasks", "default", "random",
        "--timesteps", "ppo=2048", "sac=256", "--hp", "ppo:n_steps=32", "ppo:batch_size=256",
        "sac:learning_starts=64", "sac:gradient_steps=1", "--eval-seeds", "3", "--eval-points", "1",
        "--bootstrap-reps", "200"]  # fmt: skip


@pytest.mark.slow  # ~1.5 CPU min (8 runs, each with its validation evaluations); the report alone is tested below
def test_suite_benchmark_tiny_budget_whole_path(tmp_path: Path) -> None:
    md = tmp_path / "RESULTS.md"
    argv = [*ARGS, "--out", str(tmp_path / "bench"), "--results-md", str(md)]
    assert benchmark.main(argv) == 0
    runs = sorted((tmp_path / "bench" / "runs").glob("*/suite_eval.json"))
    assert [p.parent.name for p in runs] == sorted(
        f"{a}_{t}_s{s}" for a in ("ppo", "sac") for t in ("default", "random") for s in (0, 1000)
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
        for name in ("default", "random"):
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
    assert "| `default` |" in text and "| `random` |" in text and "## Closing note" in text
    assert scores["budget"]["runs"] == 8 and scores["budget"]["total_cpu_h"] > 0
    before = {p: p.stat().st_mtime_ns for p in runs}
    assert benchmark.main(argv) == 0  # reuses every run
    assert {p: p.stat().st_mtime_ns for p in runs} == before


def test_suite_benchmark_refuses_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert benchmark.main(["--suite", "v9", "--out", str(tmp_path)]) == 2
    assert "--suite must be one of" in capsys.readouterr().err
    assert benchmark.main(["--suite", "v1", "--tasks", "nope", "--out", str(tmp_path)]) == 2
    assert "has no task 'nope'" in capsys.readouterr().err
    assert (
        benchmark.main(["--suite", "v1", "--algos", "td3", "--tasks", "default", "--out", str(tmp_path)]) == 2
    )
    assert "--algos for a suite" in capsys.readouterr().err
    assert benchmark.main(["--out", str(tmp_path)]) == 2
    assert "--timesteps is required" in capsys.readouterr().err


def test_suite_report_from_records() -> None:
    """summarise + markdown on made-up records of two tasks: the normalised matrices, the intervals, the budget."""
    from training.suite_benchmark import markdown, summarise

    recs = []
    for name in ("default", "random"):
        t = task(name)
        ref = t.reference
        for a, frac in (("ppo", 0.5), ("sac", 0.8)):
            for k in range(3):
                ret = ref["random"] + (frac + 0.05 * k) * (ref["oracle"] - ref["random"]) + np.zeros(8)
                recs.append({"algo": a, "task": name, "seed": 1000 * k, "timesteps": 100, "eval_seeds":
                             list(t.eval_seeds), "return": ret.tolist(), "train_cpu_s": 10.0 + k,
                             "eval_cpu_s": 1.0})  # fmt: skip
    s = summarise(recs, "v1", reps=200)
    for name in ("default", "random"):
        assert s["per_task"]["ppo"][name]["iqm"][0] == pytest.approx(0.55)
        assert s["per_task"]["sac"][name]["iqm"][0] == pytest.approx(0.85)
        lo, hi = s["per_task"]["sac"][name]["iqm"][1:]
        assert 0.8 - 1e-9 <= lo <= 0.85 <= hi <= 0.9 + 1e-9  # only the training seeds differ
        cb = task(name).normalised(np.asarray(task(name).per_seed["constant_best"]))
        assert s["references"][name]["constant_best"] == pytest.approx(np.mean(cb))
    assert s["overall"]["sac"]["iqm"][0] == pytest.approx(0.85)
    assert s["budget"]["train_cpu_s_per_run"] == {"ppo": 11.0, "sac": 11.0}
    assert s["budget"]["total_cpu_h"] == pytest.approx((12 * 11.0 + 12 * 1.0) / 3600)
    text = markdown(s, "v1", "python -m training.benchmark --suite v1 …", 3)
    assert "| `default` | 0.55 [" in text and "CPU-hours in all" in text and "## Closing note" in text


def test_suite_jobs_give_the_sequential_records(tmp_path: Path) -> None:
    """``--jobs 2`` (a spawned pool) trains and scores the same runs as one at a time: the same returns, in the
    plan's order."""
    from training.suite_benchmark import plan, run_all

    runs = plan(["ppo"], ["default"], 2, {"ppo": 1024})
    hp = {"ppo": {"n_steps": 16, "batch_size": 256}}
    seq = run_all(runs, tmp_path / "seq", "v1", jobs=1, eval_points=1, hp=hp, n_eval_seeds=2)
    par = run_all(runs, tmp_path / "par", "v1", jobs=2, eval_points=1, hp=hp, n_eval_seeds=2)
    assert [r["seed"] for r in par] == [0, 1000]
    assert [r["return"] for r in par] == [r["return"] for r in seq]


def test_suite_learning_curves_and_moonshot(tmp_path: Path) -> None:
    """The learning-curve numbers from made-up EvalCallback files: the normalised curves, the largest drop between
    consecutive evaluations, whether the best is the last; the figure is written; the moonshot line says
    reached / not reached from the IQM and P(improvement)."""
    from training import suite_figures
    from training.suite_benchmark import learning_section, markdown, summarise

    t = task("default")
    ref = t.reference
    frac = {
        0: [0.2, 0.6, 0.4, 0.9],
        1000: [0.1, 0.5, 0.7, 0.8],
    }  # seed 0 drops 0.2, ends best; seed 1000 ends best
    recs = []
    for seed, fs in frac.items():
        folder = tmp_path / "runs" / f"ppo_default_s{seed}" / "eval"
        folder.mkdir(parents=True)
        vals = ref["random"] + np.asarray(fs) * (ref["oracle"] - ref["random"])
        np.savez(folder / "evaluations.npz", timesteps=np.array([25, 50, 75, 100]),
                 results=np.repeat(vals[:, None], 8, axis=1), ep_lengths=np.ones((4, 8)))  # fmt: skip
        recs.append({"algo": "ppo", "task": "default", "seed": seed, "timesteps": 100, "eval_seeds":
                     list(t.eval_seeds), "return": (vals[-1] + np.zeros(8)).tolist(), "train_cpu_s": 1.0,
                     "eval_cpu_s": 1.0})  # fmt: skip
    cv = suite_figures.curves(tmp_path, recs, "v1")
    c = cv["default"]["ppo"]
    np.testing.assert_allclose(c["runs"], np.array(list(frac.values())), atol=1e-9)
    st = suite_figures.instability(c)
    assert st["median_largest_drop"] == pytest.approx(np.median([0.2, 0.0]))
    assert st["best_is_last"] == 1.0
    png = suite_figures.figure(cv, tmp_path / "lc.png", "v1")
    assert png.stat().st_size > 10_000
    s = summarise(recs, "v1", reps=100)
    s["learning"] = {"default": {"ppo": st}}
    text = markdown(s, "v1", "cmd", 2, figure="lc.png")
    assert (
        "![learning curves on the validation seeds](lc.png)" in text and "| `default` | 0.10 | 1.00 |" in text
    )
    s["per_task"]["ppo"]["random"] = {"iqm": (0.9, 0.8, 1.0), "poi_vs_constant_best": (0.95, 0.9, 1.0)}
    assert "PPO: IQM 0.90, P(> constant_best) 0.95: reached" in "".join(learning_section(s, None))
    s["per_task"]["ppo"]["random"]["poi_vs_constant_best"] = (0.5, 0.2, 0.8)
    assert "not reached" in "".join(learning_section(s, None))


def test_suite_frame_stack_run_is_its_own_agent(tmp_path: Path) -> None:
    """``--frame-stack 3``: the runs are named ``ppo_fs3`` (their own folders and rows), trained on stacked
    observations and scored by an agent that stacks them too; the learning curves find their folders."""
    from training import suite_figures
    from training.suite_benchmark import plan, run_all

    runs = plan(["ppo"], ["default"], 1, {"ppo": 1024}, frame_stack=3)
    assert [r.folder for r in runs] == ["ppo_fs3_default_s0"] and runs[0].label == "ppo_fs3"
    hp = {"ppo": {"n_steps": 16, "batch_size": 256}}
    (rec,) = run_all(runs, tmp_path, "v1", jobs=1, eval_points=1, hp=hp, n_eval_seeds=2)
    assert rec["algo"] == "ppo_fs3" and rec["frame_stack"] == 3 and len(rec["return"]) == 2
    assert np.all(np.isfinite(rec["return"]))
    from stable_baselines3 import PPO

    model = PPO.load(tmp_path / "runs" / "ppo_fs3_default_s0" / "model.zip", device="cpu")
    env = task("default").make()
    assert model.observation_space.shape[0] == 3 * env.observation_space.shape[0]
    env.close()
    cv = suite_figures.curves(tmp_path, [rec], "v1")
    assert cv["default"]["ppo_fs3"]["runs"].shape == (1, 1)
    with pytest.raises(ValueError, match="--frame-stack must be >= 1"):
        plan(["ppo"], ["default"], 1, {"ppo": 1024}, frame_stack=0)
