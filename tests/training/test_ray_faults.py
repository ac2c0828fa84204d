"""Faults of Ray runs: an RLlib env runner killed mid-training is restarted and the run reaches the same total of
env steps; ``--resume`` skips a damaged newest RLlib checkpoint; a Tune trial whose process is killed resumes from
its checkpoint. One local Ray (2 CPUs) for the module. Needs the ``ray`` extra; run under ``flock /tmp/ray.lock``.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest
import yaml

pytest.importorskip("ray.rllib", reason="needs ray[rllib] (extra `ray`: pip install -e '.[ray]')")
pytest.importorskip("stable_baselines3", reason="needs stable-baselines3 (extra `train`)")

HP = {"rollout_fragment_length": 32, "minibatch_size": 64, "num_epochs": 1}
# 2 runners x 2 envs x 32 steps = 128 env steps per iteration: an uninterrupted run of 512 ends at exactly 512
RUN = dict(num_env_runners=2, num_envs_per_env_runner=2, hp=HP, eval_freq=0, checkpoint_freq=128,
           keep_checkpoints=3, env_kwargs={"scenario": "default"}, verbose=False,
           fault_tolerance={"delay_between_env_runner_restarts_s": 0.0})  # fmt: skip


def _runner_pids(algo) -> list[int]:
    return list(algo.env_runner_group.foreach_env_runner(lambda r: os.getpid(), local_env_runner=False))


@pytest.fixture(scope="module")
def killed_run(local_ray, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict, dict]:
    """A 512-step PPO run whose first env runner process is SIGKILLed after the first iteration. After the
    second iteration (sampled by the other runner alone) the test waits until Ray has restarted the killed one,
    so that the last two iterations sample from the restarted runner too."""
    from training.rllib import train

    out = tmp_path_factory.mktemp("rllib_fault") / "run"
    log: dict = {}

    def kill_and_watch(algo, result) -> None:
        if "killed" not in log:
            log["pids_before"] = _runner_pids(algo)
            log["killed"] = log["pids_before"][0]
            os.kill(log["killed"], signal.SIGKILL)
            log["t_kill"] = time.monotonic()
        elif "back_after_s" not in log:
            group = algo.env_runner_group
            log["healthy_after_kill"] = group.num_healthy_remote_env_runners()
            while group.num_healthy_remote_env_runners() < 2 and time.monotonic() - log["t_kill"] < 600:
                algo.restore_env_runners(group)  # what RLlib does at the start of each iteration
                time.sleep(0.5)
            log["back_after_s"] = time.monotonic() - log["t_kill"]
            log["pids_after"] = _runner_pids(algo)

    s = train(
        "PPO", "drill_env/RopControl-v0", timesteps=512, out=out, extra_callbacks=[kill_and_watch], **RUN
    )
    return out, s, log


def test_a_killed_env_runner_is_restarted_and_the_run_reaches_its_total(killed_run) -> None:
    out, s, log = killed_run
    assert log["pids_before"][0] != os.getpid()
    assert log["healthy_after_kill"] == 1  # the second iteration ran on the other runner alone
    assert (
        len(log["pids_after"]) == 2 and log["killed"] not in log["pids_after"]
    )  # a new process took its place
    assert s["finished"] and s["interrupted"] is None
    assert s["timesteps"] == 512  # the same total as an uninterrupted run: no step lost, none extra
    assert s["env_runner_restarts_this_invocation"] >= 1
    cfg = yaml.safe_load((out / "config.yml").read_text())
    assert cfg["fault_tolerance"]["restart_failed_env_runners"] is True
    assert (out / "checkpoint" / "rllib_checkpoint.json").is_file()
    assert not list(out.rglob("*.tmp"))


def _damage(ckpt: Path) -> Path:
    """Cut the largest state file of an RLlib checkpoint folder in half (a disk failure after the rename)."""
    f = max((p for p in ckpt.rglob("*") if p.is_file() and p.suffix in (".pkl", ".pt", ".msgpack")),
            key=lambda p: p.stat().st_size)  # fmt: skip
    data = f.read_bytes()
    f.write_bytes(data[: len(data) // 2])
    return f


def test_resume_skips_a_damaged_newest_rllib_checkpoint(killed_run, tmp_path: Path, capfd) -> None:
    import shutil

    from training.rllib import checkpoint_folders, train

    out = tmp_path / "run"
    shutil.copytree(killed_run[0], out)
    folders = checkpoint_folders(out / "checkpoints")
    assert [f.name for f in folders] == ["ckpt_000000000256", "ckpt_000000000384", "ckpt_000000000512"]
    _damage(folders[-1])
    s = train(timesteps=640, out=out, resume=True, eval_freq=0, verbose=False)
    err = capfd.readouterr().err
    assert "resume: skipped ckpt_000000000512:" in err
    assert "continuing from ckpt_000000000384 (384 env steps)" in err
    assert s["finished"] and s["timesteps"] == 640 and s["iterations_this_invocation"] == 2
    last = yaml.safe_load((out / "config.yml").read_text())["resumes"][-1]
    assert last["from"] == "ckpt_000000000384" and last["skipped"][0].startswith("ckpt_000000000512:")


def _trial_pids() -> list[int]:
    """PIDs of the processes running a Tune function trainable (Ray titles them ``ray::ImplicitFunc...``)."""
    import psutil

    pids = []
    for p in psutil.process_iter(["cmdline"]):
        try:
            if any("ImplicitFunc" in c for c in (p.info["cmdline"] or [])):
                pids.append(p.pid)
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
    return pids


def test_a_killed_tune_trial_resumes_from_its_checkpoint(local_ray, tmp_path: Path) -> None:
    """One trial of 2048 steps reporting (with a checkpoint) every 256; its process is SIGKILLed as soon as the
    first checkpoint is stored and Tune's driver has recorded its report. Tune restarts it (FailureConfig), it
    resumes from that checkpoint and finishes. (The checkpoint's folder appears about 0.2 s before the driver's
    ``result.json``: a kill inside that window restarts the trial from scratch, as Tune has no checkpoint of it
    yet; the kill waits for both.)"""
    import threading

    from training.tune import search

    space = tmp_path / "space.yml"
    space.write_text(
        "algo: ppo\nenv: drill_env/RopControl-v0\ntimesteps: 2048\nn_envs: 2\neval_freq: 256\neval_episodes: 1\n"
        "scheduler: {type: fifo}\nhyperparams: {n_steps: 64, batch_size: 64, n_epochs: 1}\n"
    )
    out = tmp_path / "tune"
    log: dict = {}

    def killer() -> None:
        t0 = time.monotonic()
        while time.monotonic() - t0 < 900:
            found = list((out / "tune").glob("*/checkpoint_000000"))
            reported = [c for c in found if (c.parent / "result.json").is_file()
                        and (c.parent / "result.json").stat().st_size > 0]  # fmt: skip
            if reported:
                pids = _trial_pids()
                if pids:
                    log["pid"] = pids[0]
                    os.kill(pids[0], signal.SIGKILL)
                    log["t_kill"] = time.monotonic()
                return
            time.sleep(0.05)

    th = threading.Thread(target=killer, daemon=True)
    th.start()
    rows = search(space, num_samples=1, out=out, figures=False, max_failures=2)
    th.join(timeout=5)
    assert "pid" in log, "the trial process was not found to kill"
    (row,) = rows
    assert row["error"] == "" and row["timesteps"] == 2048 and not row["stopped_early"]
    run = Path(row["path"]) / "run"
    cfg = yaml.safe_load((run / "config.yml").read_text())
    assert (
        len(cfg["resumes"]) == 1 and cfg["resumes"][0]["from_timesteps"] >= 256
    )  # from a reported checkpoint
    import json

    assert json.loads((run / "summary.json").read_text())["timesteps"] == 2048
    assert (run / "model.zip").is_file()


@pytest.mark.slow  # ~3 min: two search commands, each starting its own Ray
def test_a_search_whose_driver_is_killed_resumes_with_resume(tmp_path: Path) -> None:
    """``kill -9`` of ``python -m training.tune`` after its trial's first checkpoint, then the same command with
    ``--resume``: Tuner.restore continues the trial from that checkpoint and the search finishes."""
    import subprocess
    import sys

    space = tmp_path / "space.yml"
    space.write_text(
        "algo: ppo\nenv: drill_env/RopControl-v0\ntimesteps: 2048\nn_envs: 2\neval_freq: 256\neval_episodes: 1\n"
        "scheduler: {type: fifo}\nhyperparams: {n_steps: 64, batch_size: 64, n_epochs: 1}\n"
    )
    out = tmp_path / "tune"
    cmd = [sys.executable, "-m", "training.tune", "--space", str(space), "--num-samples", "1", "--out", str(out),
           "--no-figures"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    t0 = time.monotonic()
    try:
        while time.monotonic() - t0 < 900 and not list((out / "tune").glob("*/checkpoint_000000")):
            time.sleep(0.2)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the driver and the Ray it started
        proc.wait()
    assert list((out / "tune").glob("*/checkpoint_000000")), "no checkpoint before the kill"
    r = subprocess.run([*cmd, "--resume"], capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stderr[-3000:]
    (run,) = list((out / "tune").glob("*/run"))
    cfg = yaml.safe_load((run / "config.yml").read_text())
    assert cfg["resumes"] and cfg["resumes"][-1]["from_timesteps"] >= 256
    import json

    assert json.loads((run / "summary.json").read_text())["timesteps"] == 2048
