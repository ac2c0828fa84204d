"""training.benchmark: rliable aggregation against numbers computed by hand, budgets and run plans, and a CLI
smoke run (train → held-out evaluation with the oracle → report) on a one-minute scenario."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("rliable")
pytest.importorskip("stable_baselines3")

from training import benchmark as bm


def test_iqm_of_a_known_table() -> None:
    # 4 runs x 2 tasks = 8 values; IQM drops the lowest and highest 25 % (2 each) and averages the middle 4
    table = np.array([[0.0, 10.0], [1.0, 9.0], [2.0, 100.0], [3.0, -50.0]])
    middle = sorted(table.ravel())[2:6]  # [1, 2, 3, 9]
    assert bm.iqm(table) == pytest.approx(np.mean(middle)) == pytest.approx(3.75)
    est = bm.interval_estimates({"a": table}, reps=500)
    point, lo, hi, mean = est["a"]
    assert point == pytest.approx(3.75) and mean == pytest.approx(table.mean())
    assert lo <= point <= hi and hi - lo > 0


def test_constant_table_has_a_degenerate_interval() -> None:
    est = bm.interval_estimates({"c": np.full((5, 3), 0.4)}, reps=200)["c"]
    assert est[0] == pytest.approx(0.4) and est[1] == pytest.approx(0.4) and est[2] == pytest.approx(0.4)


def test_probability_of_improvement_by_hand() -> None:
    # task 0: X runs {1, 2, 3} against Y {2}: pairs X > Y: 1 (3), ties: 1 (2 = 2, counts 1/2) -> 1.5 / 3 = 0.5
    # task 1: X all above Y: 1.0; the mean over tasks is 0.75
    x = np.array([[1.0, 5.0], [2.0, 6.0], [3.0, 7.0]])
    y = np.array([[2.0, 0.0]])
    p, lo, hi = bm.probability_of_improvement(x, y, reps=300)
    assert p == pytest.approx(0.75)
    assert 0.0 <= lo <= p <= hi <= 1.0


def test_timesteps_and_plan() -> None:
    assert bm.parse_timesteps(["1000"], ["ppo", "sac"]) == {"ppo": 1000, "sac": 1000}
    assert bm.parse_timesteps(["500", "sac=20"], ["ppo", "sac"]) == {"ppo": 500, "sac": 20}
    with pytest.raises(ValueError, match="no budget for 'sac'"):
        bm.parse_timesteps(["ppo=5"], ["ppo", "sac"])
    with pytest.raises(ValueError, match="not one of --algos"):
        bm.parse_timesteps(["td3=5"], ["ppo"])
    runs = bm.plan_runs(["ppo", "sac"], ["default", "random"], 3, {"ppo": 10, "sac": 20})
    assert len(runs) == 12 and len({r.folder for r in runs}) == 12
    assert [r.seed for r in runs[:4]] == [0, 0, 0, 0] and runs[4].seed == bm.SEED_STRIDE
    assert runs[0].label == "ppo@default" and runs[1].label == "ppo@random"
    with pytest.raises(ValueError, match="scenario must be one of"):
        bm.plan_runs(["ppo"], ["nowhere"], 1, {"ppo": 1})
    with pytest.raises(ValueError, match="algo must be one of"):
        bm.plan_runs(["dqn"], ["default"], 1, {"dqn": 1})


def test_every_agent_has_its_own_colour_and_line_style_in_every_figure() -> None:
    """The styles of a full benchmark's agents (5 algorithms x 3 training scenarios, frame stacking, the
    baselines, the oracle) are pairwise distinct in colour and in (colour, line style), and an agent's style
    does not depend on which other agents are drawn (the same in every panel and in both figures)."""
    learned = [f"{a}@{s}" for a in bm.BENCH_ALGOS for s in bm.SCENARIO_ENV_IDS] + ["ppo+fs4@default"]
    names = ["oracle", *learned, *bm.CLASSICAL, "random", "ppo@short"]
    styles = bm.agent_styles(names)
    colours = [styles[n]["color"] for n in names]
    from matplotlib.colors import to_hex

    assert len({to_hex(c) for c in colours}) == len(names)
    assert len({(to_hex(styles[n]["color"]), str(styles[n]["ls"])) for n in names}) == len(names)
    subset = bm.agent_styles(["sac@random", "oracle", "mse_founder"])
    for n, style in subset.items():
        assert style == styles[n]


def test_the_profile_axis_spans_every_score() -> None:
    tables = {"a": np.array([[0.2, 0.5, 1.7]]), "b": np.array([[0.1, 0.9, 1.0], [0.3, 0.4, 0.2]])}
    taus = bm.score_axis(tables, ["a", "b"])
    assert taus[0] < 0.0 and taus[-1] > 1.7  # 0 (random) and the highest score, above the oracle's 1
    taus = bm.score_axis({"c": np.array([[-0.6, 0.5]])}, ["c"])
    assert taus[0] < -0.6 and taus[-1] > 1.0


@pytest.fixture()
def short_env(monkeypatch: pytest.MonkeyPatch) -> str:
    """A registered one-minute version of the default scenario, known to the benchmark as ``short``."""
    from drill_env.envs.config import Scenario

    env_id = "drill_env_test/Short-v0"
    if env_id not in gym.registry:
        gym.register(
            id=env_id, entry_point="drill_env.envs.drilling:DrillingEnv",
            vector_entry_point="drill_env.envs.vector:DrillingVectorEnv",
            kwargs={"scenario": Scenario(name="short", duration_s=60.0)},
        )  # fmt: skip
    monkeypatch.setitem(bm.SCENARIO_ENV_IDS, "short", env_id)
    return env_id


@pytest.mark.slow  # ~35 s of CPU: two tiny PPO runs, the oracle's plan and 10 agents on 3 one-minute episodes
def test_cli_smoke_run(tmp_path: Path, short_env: str) -> None:
    out = tmp_path / "bench"
    hp = tmp_path / "ppo.yml"  # a tiny PPO: 4 envs x 32 steps per rollout
    hp.write_text(
        f"{short_env}:\n  n_envs: 4\n  policy: MlpPolicy\n  n_steps: 32\n  batch_size: 64\n  n_epochs: 1\n"
        "  normalize: \"{'norm_obs': True, 'norm_reward': True}\"\n"
    )
    argv = [
        "--algos", "ppo", "--seeds", "2", "--scenarios", "short", "--timesteps", "256", "--out", str(out),
        "--eval-seeds", "3", "--eval-points", "2", "--val-episodes", "2", "--bootstrap-reps", "200",
        "--hyperparams", str(hp),
        "--results-md", str(tmp_path / "RESULTS.md"),
    ]  # fmt: skip
    assert bm.main(argv) == 0
    for k in (0, bm.SEED_STRIDE):
        assert (out / "runs" / f"ppo_short_s{k}" / "model.zip").is_file()
    per = bm.read_per_episode(out / "eval" / "short" / "per_episode.csv")
    assert {"random", "oracle", "extremum_seeking", "ppo@short#0", f"ppo@short#{bm.SEED_STRIDE}"} <= set(per)
    # the references are 0 and 1 by construction (per_episode.csv keeps 6 significant digits)
    assert np.mean(per["random"]["normalised_score"]) == pytest.approx(0.0, abs=1e-5)
    assert np.mean(per["oracle"]["normalised_score"]) == pytest.approx(1.0, abs=1e-5)
    scores = json.loads((out / "scores.json").read_text())
    assert np.asarray(scores["tables"]["ppo@short"]).shape == (2, 3)
    iqm, lo, hi, _ = scores["per_scenario"]["short"]["ppo@short"]
    assert lo <= iqm <= hi
    p = scores["probability_of_improvement"]["short"]["ppo@short"]
    assert 0.0 <= p[1] <= p[0] <= p[2] <= 1.0
    assert scores["learning_curves"]["ppo@short"]["runs"] == 2
    text = (tmp_path / "RESULTS.md").read_text()
    assert "IQM" in text and "ppo@short" in text and "CPU-hours" in text
    assert (out / "benchmark_performance_profiles.png").is_file() and (
        out / "benchmark_learning_curves.png"
    ).is_file()
    # a second run reuses every trained run and evaluation
    done = sorted((out / "eval" / "short" / "agents").glob("*/cpu.json"))
    assert len(done) == 10  # random, 6 classical, oracle, 2 PPO seeds
    t_eval = [p.stat().st_mtime for p in done]
    assert bm.main(argv) == 0
    assert [p.stat().st_mtime for p in done] == t_eval


@pytest.mark.slow  # ~40 s of CPU: a tiny RecurrentPPO and a frame-stacked PPO, trained and evaluated
def test_recurrent_ppo_and_frame_stack(tmp_path: Path, short_env: str) -> None:
    pytest.importorskip("sb3_contrib")
    hp = tmp_path / "hp"
    hp.mkdir()
    common = "  n_envs: 4\n  n_steps: 32\n  batch_size: 64\n  n_epochs: 1\n"
    (hp / "ppo.yml").write_text(f"{short_env}:\n  policy: MlpPolicy\n{common}")
    (hp / "recurrent_ppo.yml").write_text(
        f'{short_env}:\n  policy: MlpLstmPolicy\n{common}  policy_kwargs: "dict(lstm_hidden_size=8)"\n'
    )
    out = tmp_path / "bench"
    for algos, fs in ((["recurrent_ppo"], "1"), (["ppo"], "3")):
        argv = [
            "--algos", *algos, "--seeds", "1", "--scenarios", "short", "--timesteps", "128", "--out", str(out),
            "--eval-seeds", "2", "--eval-points", "1", "--val-episodes", "1", "--bootstrap-reps", "100",
            "--hyperparams", str(hp), "--frame-stack", fs, "--phase", "train", "eval", "--no-figures",
        ]  # fmt: skip
        assert bm.main(argv) == 0
    per = bm.read_per_episode(out / "eval" / "short" / "per_episode.csv")
    assert "ppo+fs3@short#0" in per  # the second evaluation holds the frame-stacked PPO
    from sb3_contrib import RecurrentPPO
    from stable_baselines3 import PPO

    rppo = RecurrentPPO.load(out / "runs" / "recurrent_ppo_short_s0" / "model.zip")
    assert rppo.num_timesteps >= 128
    fs3 = PPO.load(out / "runs" / "ppo_fs3_short_s0" / "model.zip")
    assert fs3.observation_space.shape == (3 * 12,)
    for r in bm.plan_runs(["ppo"], ["short"], 1, {"ppo": 128}, frame_stack=3):
        spec = bm.agent_specs([r], out)[-1]
        agent = spec.factory(None)
        obs = np.zeros((2, 12), dtype=np.float32)
        a, _ = agent.predict(obs, episode_start=np.ones(2, dtype=bool))
        assert a.shape == (2, 2) and agent.stack.shape == (2, 36)


def _running(pid: int) -> bool:
    """The process exists and is not a zombie (an orphan's exit may be reaped late in a container)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"


def test_run_lock_refuses_a_live_trainer_and_takes_over_a_stale_one(tmp_path: Path) -> None:
    import os
    import socket
    import subprocess
    import sys

    folder = tmp_path / "runs" / "ppo_default_s0"
    lock = bm.acquire_run_lock(folder)
    assert lock.read_text() == f"{os.getpid()} {socket.gethostname()}"
    with pytest.raises(RuntimeError, match=f"being trained by process {os.getpid()}"):
        bm.acquire_run_lock(folder)
    lock.unlink()
    gone = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    (folder / bm.LOCK_NAME).write_text(f"{int(gone.stdout)} {socket.gethostname()}")  # its process has exited
    assert bm.acquire_run_lock(folder).read_text().startswith(f"{os.getpid()} ")


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc (Linux) to see the orphan exit")
def test_a_training_worker_exits_when_its_parent_dies(tmp_path: Path) -> None:
    """A benchmark killed mid-run must not leave workers training into its run folders (they did: an orphaned
    worker finished a run of the old budget after the benchmark was restarted)."""
    import subprocess
    import sys
    import time

    root = Path(bm.__file__).resolve().parents[1]
    ready = tmp_path / "ready"
    child = (
        f"import os, sys, time; sys.path.insert(0, {str(root)!r}); from training.benchmark import watch_parent; "
        f"watch_parent(os.getppid(), 0.1); open({str(ready)!r}, 'w').write(str(os.getpid())); time.sleep(60)"
    )
    parent = (
        f"import subprocess, sys, time, os; subprocess.Popen([sys.executable, '-c', {child!r}]); "
        f"t = time.time()\nwhile not os.path.exists({str(ready)!r}) and time.time() - t < 60: time.sleep(0.05)"
    )
    subprocess.run([sys.executable, "-c", parent], check=True, timeout=90)  # starts the worker, then dies
    pid = int(ready.read_text())
    t0 = time.time()
    while _running(pid) and time.time() - t0 < 10.0:
        time.sleep(0.05)
    assert not _running(pid), "the orphaned worker is still running"


def _without_budget(text: str) -> str:
    """report.md without what is a measurement of this run (the compute budget paragraph)."""
    return "\n".join(ln for ln in text.splitlines() if "CPU-h" not in ln and "CPU time" not in ln)


def test_killed_mid_evaluation_then_rerun_gives_the_same_report(
    tmp_path: Path, short_env: str, monkeypatch
) -> None:
    """A benchmark (1 tiny PPO run, 9 agents on 2 held-out seeds of a one-minute scenario) dies after 4 of its
    9 evaluation cells; the same command again evaluates the other 5 only and writes the report and scores of an
    uninterrupted run (the CPU budget, a measurement, aside)."""
    import shutil

    import training.evaluate as ev

    hp = tmp_path / "ppo.yml"
    hp.write_text(
        f"{short_env}:\n  n_envs: 2\n  policy: MlpPolicy\n  n_steps: 32\n  batch_size: 64\n  n_epochs: 1\n"
    )

    def argv(out: Path) -> list[str]:
        return ["--algos", "ppo", "--seeds", "1", "--scenarios", "short", "--timesteps", "64", "--out", str(out),
                "--eval-seeds", "2", "--eval-points", "1", "--val-episodes", "1", "--bootstrap-reps", "100",
                "--hyperparams", str(hp), "--no-figures"]  # fmt: skip

    ref = tmp_path / "uninterrupted"
    assert bm.main(argv(ref)) == 0
    out = tmp_path / "interrupted"
    out.mkdir()
    shutil.copytree(ref / "runs", out / "runs")  # the same trained model (training resumes on its own)
    shutil.copy(ref / "train_log.jsonl", out / "train_log.jsonl")
    real = ev.evaluate
    calls: list[str] = []

    def dying(specs, *a, **k):  # type: ignore[no-untyped-def]
        if len(calls) == stop_after[0]:
            raise KeyboardInterrupt
        calls.append(specs[0].label)
        return real(specs, *a, **k)

    stop_after = [4]
    monkeypatch.setattr(ev, "evaluate", dying)
    with pytest.raises(KeyboardInterrupt):
        bm.main(argv(out))
    assert not (out / "report.md").exists()
    first = list(calls)
    calls.clear()
    stop_after[0] = -1
    assert bm.main(argv(out)) == 0
    assert len(first) == 4 and len(calls) == 5 and not set(first) & set(calls)
    assert _without_budget((out / "report.md").read_text()).replace(str(out), "") == _without_budget(
        (ref / "report.md").read_text()
    ).replace(str(ref), "")
    a, b = (json.loads((d / "scores.json").read_text()) for d in (out, ref))
    a.pop("budget"), b.pop("budget")
    assert a == b
