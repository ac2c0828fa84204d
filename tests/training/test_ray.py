"""Ray: RLlib on the plain env id in Ray workers, checkpoint -> RLlibAgent -> evaluation harness, a 2-trial Tune
search, and Ray-parallel evaluation / observer benchmark / rate map equal to the serial runs.

One local Ray with 2 CPUs for the module (the ``local_ray`` fixture of conftest.py: start-up retried under load,
shut down after). Needs the ``ray`` extra.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("ray", reason="needs ray (extra `ray`: pip install -e '.[ray]')")
pytest.importorskip("ray.rllib", reason="needs ray[rllib] (extra `ray`: pip install -e '.[ray]')")
pytest.importorskip("stable_baselines3", reason="needs stable-baselines3 (extra `train`)")

import ray

from drill_env.envs.config import SCENARIOS

SHORT = dataclasses.replace(SCENARIOS["default"], name="short", duration_s=120.0)  # 120 steps per episode


def test_workers_know_the_plain_ids_without_a_creator(local_ray):
    """connect_ray's setup hook: a fresh worker has drill_env imported, so Gymnasium (and RLlib's own
    gym.make_vec path, when no creator is registered) resolves the plain id."""

    @ray.remote
    def make(env_id: str) -> tuple[bool, str]:
        import sys

        imported = "drill_env" in sys.modules  # before this task imports anything of ours
        import gymnasium as gym

        env = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
        return imported, type(env.unwrapped).__name__

    assert ray.get(make.remote("drill_env/RopControlRandom-v0")) == (True, "DrillingVectorEnv")


def _rows_equal(a: list[dict], b: list[dict], skip: tuple[str, ...] = ("seconds",)) -> list[str]:
    """The keys whose values differ (NaN equals NaN; exact float comparison)."""
    bad = []
    for ra, rb in zip(a, b, strict=True):
        for k in ra:
            if k in skip:
                continue
            x, y = ra[k], rb[k]
            if isinstance(x, float) and math.isnan(x) and math.isnan(y):
                continue
            if x != y:
                bad.append(f"{ra.get('agent', ra.get('observer'))}.{k}: {x!r} != {y!r}")
    return bad


def test_plain_env_id_builds_in_a_ray_worker(local_ray):
    """The researcher's case: only the plain id, resolved by the registered creator inside a Ray worker."""
    from drill_env.envs import DrillingVectorEnv
    from training.rllib import register_envs

    register_envs()

    @ray.remote
    def build(env_id: str) -> tuple[str, np.ndarray, np.ndarray, int]:
        from ray.tune.registry import ENV_CREATOR, _global_registry

        creator = _global_registry.get(ENV_CREATOR, env_id)
        venv = creator({"num_envs": 2})  # RLlib's vector entry point
        obs, _ = venv.reset(seed=3)
        single = creator({})
        obs1, _ = single.reset(seed=5)
        return type(venv.unwrapped).__name__, obs, obs1, venv.unwrapped.sim.num_threads

    name, obs, obs1, threads = ray.get(build.remote("drill_env/RopControl-v0"))
    assert name == "DrillingVectorEnv"
    assert threads == 1  # the task's one CPU, not every core of the node
    ref = DrillingVectorEnv(num_envs=2)
    want, _ = ref.reset(seed=[6, 7])  # runner seed 3, 2 envs: seeds 3*2 + j (disjoint across runners)
    np.testing.assert_array_equal(obs, want)
    assert obs1.shape == (12,)


def test_rllib_ppo_checkpoint_resume_agent_evaluate(local_ray, tmp_path):
    """One PPO iteration with 2 env runners on the plain id; run folder; resume; the checkpoint scored by the
    evaluation harness beside a baseline."""
    from agents import RLlibAgent
    from training.evaluate import evaluate
    from training.rllib import train

    out = tmp_path / "rllib"
    hp = {"rollout_fragment_length": 32, "minibatch_size": 64, "num_epochs": 1}
    s = train(
        "PPO", "drill_env/RopControl-v0", num_env_runners=2, num_envs_per_env_runner=2, timesteps=128, out=out,
        hp=hp, eval_freq=128, n_eval_episodes=2, env_kwargs={"scenario": "default"}, verbose=False,
    )  # fmt: skip
    assert s["finished"] and s["timesteps"] >= 128 and s["iterations_this_invocation"] == 1
    for name in ("config.yml", "command.txt", "summary.json", "checkpoint/rllib_checkpoint.json"):
        assert (out / name).is_file(), name
    assert list((out / "tb").glob("events.out.tfevents*"))
    assert (out / "eval" / "best_checkpoint" / "rllib_checkpoint.json").is_file()
    with (out / "eval" / "evaluations.csv").open() as fh:
        ev = list(csv.DictReader(fh))
    assert len(ev) == 1 and np.isfinite(float(ev[0]["rop_true_m_per_h"]))
    cfg = (out / "config.yml").read_text()
    assert f"ray: {ray.__version__}" in cfg and "num_env_runners: 2" in cfg

    s2 = train(timesteps=256, out=out, resume=True, eval_freq=0, verbose=False)
    assert s2["timesteps"] >= 256 and s2["timesteps"] > s["timesteps"]
    assert "from: ckpt_" in (out / "config.yml").read_text()

    agent = RLlibAgent.load(out)
    assert agent.obs_filter is not None  # MeanStdFilter statistics restored
    obs = np.zeros((3, 12), dtype=np.float32)
    a1, _ = agent.predict(obs)
    a2, _ = agent.predict(obs)
    assert a1.shape == (3, 2) and np.all(np.abs(a1) <= 1.0)
    np.testing.assert_array_equal(a1, a2)  # deterministic = the distribution's mode
    rows = evaluate(
        [f"rllib_ppo={out}", "constant"], env_kwargs={"scenario": SHORT}, n_seeds=2, regret=False,
        figures=False, progress=False,
    )  # fmt: skip
    assert [r["agent"] for r in rows] == ["rllib_ppo", "constant"]
    assert np.isfinite(rows[0]["rop_true_m_per_h"]) and rows[0]["episode_s"] > 0


def test_tune_two_trials(local_ray, tmp_path):
    from training.tune import search

    space = tmp_path / "space.yml"
    space.write_text(
        "algo: ppo\nenv: drill_env/RopControl-v0\ntimesteps: 256\nn_envs: 2\neval_freq: 128\neval_episodes: 1\n"
        "env_kwargs: {observation: estimated}\n"
        "scheduler: {type: asha, grace_period: 1, reduction_factor: 2}\n"
        "hyperparams: {learning_rate: {loguniform: [1.0e-4, 1.0e-3]}, n_steps: 64, batch_size: 64, n_epochs: 1}\n"
        "rewards: {vibration: {uniform: [0.0, 1.0]}}\n"
    )
    rows = search(space, num_samples=2, out=tmp_path / "tune")
    assert len(rows) == 2
    assert all(r["error"] == "" and r["reports"] >= 1 for r in rows)
    assert rows[0]["hp.learning_rate"] != rows[1]["hp.learning_rate"]
    assert rows[0]["rewards.vibration"] != rows[1]["rewards.vibration"]
    assert all(np.isfinite(r["best_rop_true_m_per_h"]) for r in rows)
    with (tmp_path / "tune" / "results.csv").open() as fh:
        assert len(list(csv.DictReader(fh))) == 2
    assert (tmp_path / "tune" / "search.png").stat().st_size > 10_000
    # each trial trained with its own reward weights; its best-scoring policy is kept and loads as an agent
    from agents import SB3Agent

    for r in rows:
        agent = SB3Agent.load(r["best_model"])
        assert agent.vecnormalize is not None  # the statistics saved beside it
        cfg = (Path(r["path"]) / "run" / "config.yml").read_text()
        assert f"vibration={r['rewards.vibration']!r}" in cfg or f"vibration={r['rewards.vibration']}" in cfg


def test_ray_evaluation_equals_serial(local_ray, tmp_path):
    from training.evaluate import evaluate

    kw = dict(env_kwargs={"scenario": SHORT}, n_seeds=3, figures=False, progress=False)
    serial = evaluate(["constant", "rop_seeker", "random"], out=tmp_path / "serial", **kw)
    par = evaluate(["constant", "rop_seeker", "random"], out=tmp_path / "ray", ray="local", **kw)
    assert _rows_equal(serial, par) == []
    assert (tmp_path / "serial" / "per_episode.csv").read_text() == (
        tmp_path / "ray" / "per_episode.csv"
    ).read_text()


def test_ray_observer_benchmark_equals_serial(local_ray):
    from drill_env.observer_bench.runner import run_matrix

    kw = dict(scenarios=["formation_changes"], observers=["kf_paper", "alpha_beta", "ukf"], seeds=[0, 1],
              quick=True, progress=False, traces=None)  # fmt: skip
    serial = run_matrix(workers=1, **kw)
    par = run_matrix(ray="local", **kw)
    assert [(r["scenario"], r["seed"], r["observer"]) for r in par] == [
        (r["scenario"], r["seed"], r["observer"]) for r in serial
    ]
    assert _rows_equal(serial, par, skip=("cost_us_per_step",)) == []  # cost is a timing


def test_ray_rate_map_equals_serial(local_ray, tmp_path):
    from drill_env.envs.ratemap import compute_map, write_map

    kw = dict(n_wob=3, n_rpm=2, seeds=(0, 1), scenario=SHORT, progress=False)
    a = compute_map(**kw)
    b = compute_map(ray="local", **kw)
    for f in dataclasses.fields(a):
        va, vb = getattr(a, f.name), getattr(b, f.name)
        if isinstance(va, np.ndarray):
            np.testing.assert_array_equal(va, vb, err_msg=f.name)
    sa, sb = write_map(a, tmp_path / "a"), write_map(b, tmp_path / "b")
    assert json.dumps(sa) == json.dumps(sb)


def test_cluster_launcher_yaml_is_valid():
    """training/cluster.yaml passes Ray's own cluster-config schema (``ray up`` itself needs the machines)."""
    import yaml
    from ray.autoscaler._private.util import prepare_config, validate_config

    path = Path(__file__).resolve().parents[2] / "training" / "cluster.yaml"
    cfg = prepare_config(yaml.safe_load(path.read_text()))
    validate_config(cfg)
    assert cfg["provider"]["type"] == "local"
    assert any("drill_env[ray]" in c for c in cfg["setup_commands"])


def test_commands_on_a_two_node_cluster(two_node_cluster, tmp_path):
    """The README's cluster path: two Ray nodes (one CPU each, so the two env runners land on different nodes);
    ``python -m training.rllib --address`` and ``drill-env evaluate --ray ADDR`` as a user runs them."""
    import subprocess
    import sys

    cluster = two_node_cluster  # waits for (and retries) each node's start-up under load
    out = tmp_path / "rllib"
    r = subprocess.run(
        [sys.executable, "-m", "training.rllib", "--num-env-runners", "2", "--num-envs-per-env-runner", "2",
         "--timesteps", "128", "--hp", "rollout_fragment_length=32", "minibatch_size=64", "num_epochs=1",
         "--eval-freq", "0", "--out", str(out), "--address", cluster.address],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    assert (out / "checkpoint" / "rllib_checkpoint.json").is_file()
    assert "ray_cluster_cpus: 2.0" in (out / "config.yml").read_text()
    r = subprocess.run(
        [sys.executable, "-m", "drill_env.cli", "evaluate", "--agents", "constant", f"rllib={out}", "--seeds",
         "2", "--no-regret", "--no-figures", "--no-progress", "--out", str(tmp_path / "eval"), "--ray",
         cluster.address],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    assert "| rllib |" in r.stdout and (tmp_path / "eval" / "results.csv").is_file()
