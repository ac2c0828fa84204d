"""Faults of SB3 training runs: a damaged newest checkpoint is skipped by ``--resume`` (named, with the reason),
none that loads is a clear error, a ``kill -9`` mid-run resumes from the newest checkpoint, a full disk stops the
command with one line naming the file and leaves no partial file under a final name."""

from __future__ import annotations

import json
import resource
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest
import yaml

pytest.importorskip("stable_baselines3", reason="needs stable-baselines3 and torch (extra `train`)")

from training import train as train_mod
from training.callbacks import CheckpointError, checkpoint_steps, latest_checkpoint

ROOT = Path(__file__).resolve().parents[2]
TINY = ["--hp", "n_steps=64", "batch_size=256", "n_epochs=1", "--n-envs", "4", "--eval-freq", "1000000000",
        "--eval-episodes", "1", "--no-progress"]  # fmt: skip


def _cli(out: Path, *extra: str, timesteps: int) -> list[str]:
    return [sys.executable, "-m", "training.train", "--algo", "ppo", "--timesteps", str(timesteps), *TINY,
            "--out", str(out), *extra]  # fmt: skip


def _run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=600, **kw)


def _truncate(p: Path, keep: float = 0.5) -> None:
    data = p.read_bytes()
    p.write_bytes(data[: int(len(data) * keep)])


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished 1024-step PPO run with checkpoints at 512, 768 and 1024 (every 256 steps, 3 kept)."""
    out = tmp_path_factory.mktemp("resume") / "run"
    r = _run(_cli(out, "--checkpoint-freq", "256", timesteps=1024))
    assert r.returncode == 0, r.stderr[-2000:]
    assert checkpoint_steps(out / "checkpoints") == [512, 768, 1024]
    return out


def _copy(src: Path, dst: Path) -> Path:
    import shutil

    shutil.copytree(src, dst)
    return dst


def test_truncated_newest_checkpoint_resumes_from_the_previous_one(trained: Path, tmp_path: Path) -> None:
    """The issue's case: the newest model zip cut in half (a kill or a full disk while writing it, before atomic
    writes); ``--resume`` skips it with a note naming it and finishes from the previous one (rc 0)."""
    out = _copy(trained, tmp_path / "run")
    _truncate(out / "checkpoints" / "model_1024.zip")
    r = _run(_cli(out, "--checkpoint-freq", "256", "--resume", timesteps=1536))
    assert r.returncode == 0, r.stderr[-2000:]
    assert "skipped model_1024.zip: not a whole zip file" in r.stderr
    assert "continuing from model_768.zip (768 timesteps)" in r.stderr
    cfg = yaml.safe_load((out / "config.yml").read_text())
    last = cfg["resumes"][-1]
    assert last["from_timesteps"] == 768
    assert len(last["skipped"]) == 1 and last["skipped"][0].startswith("model_1024.zip: not a whole zip file")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["finished"] and summary["timesteps"] == 1536
    assert zipfile.is_zipfile(out / "model.zip")


def test_damaged_statistics_skip_their_checkpoint(trained: Path, tmp_path: Path) -> None:
    """A whole model zip whose VecNormalize statistics are cut short is not a loadable checkpoint either."""
    out = _copy(trained, tmp_path / "run")
    _truncate(out / "checkpoints" / "vecnormalize_1024.pkl", 0.3)
    (out / "checkpoints" / "vecnormalize_768.pkl").unlink()
    from stable_baselines3 import PPO

    from training.vec_env import make_vec_env

    venv = make_vec_env("drill_env/RopControl-v0", 4, seed=0)
    (model, env), entry, skipped = train_mod.load_resume_checkpoint(
        out / "checkpoints", PPO, venv, normalize=True
    )
    assert entry["timesteps"] == 512 and model.num_timesteps == 512
    assert [s.split(":")[0] for s in skipped] == ["model_1024.zip", "model_768.zip"]
    assert "UnpicklingError" in skipped[0] or "EOFError" in skipped[0]
    assert skipped[1] == "model_768.zip: its vecnormalize_768.pkl is missing"
    assert env.obs_rms.count > 0  # the statistics of step 512, not fresh ones
    venv.close()


def test_no_loadable_checkpoint_is_a_clear_error(trained: Path, tmp_path: Path) -> None:
    out = _copy(trained, tmp_path / "run")
    for p in (out / "checkpoints").glob("model_*.zip"):
        _truncate(p, 0.2)
    r = _run(_cli(out, "--checkpoint-freq", "256", "--resume", timesteps=1536))
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.splitlines() if "error:" in ln]
    assert len(lines) == 1 and "Traceback" not in r.stderr
    assert "none of the 3 checkpoints in" in lines[0]
    for s in (512, 768, 1024):
        assert f"model_{s}.zip: not a whole zip file" in lines[0]
    with pytest.raises(CheckpointError):
        from stable_baselines3 import PPO

        from training.vec_env import make_vec_env

        train_mod.load_resume_checkpoint(out / "checkpoints", PPO, make_vec_env("drill_env/RopControl-v0", 4),
                                         normalize=True)  # fmt: skip


def test_sigkill_mid_run_then_resume(tmp_path: Path) -> None:
    """A real ``kill -9`` of ``python -m training.train`` after its second checkpoint, then ``--resume``: it
    continues from the newest checkpoint (at most one checkpoint interval lost) and finishes the total."""
    out = tmp_path / "run"
    cmd = _cli(out, "--checkpoint-freq", "256", timesteps=100_000)
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.time()
    try:
        while time.time() - t0 < 300 and len(checkpoint_steps(out / "checkpoints")) < 2:
            time.sleep(0.2)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    ck = latest_checkpoint(out / "checkpoints")
    assert ck is not None and ck["timesteps"] >= 512
    assert not (out / "model.zip").exists()
    target = ck["timesteps"] + 512
    r = _run(_cli(out, "--checkpoint-freq", "256", "--resume", timesteps=target))
    assert r.returncode == 0, r.stderr[-2000:]
    cfg = yaml.safe_load((out / "config.yml").read_text())
    assert (
        cfg["resumes"][-1]["from_timesteps"] >= ck["timesteps"]
    )  # a checkpoint may land between the two reads
    assert json.loads((out / "summary.json").read_text())["timesteps"] == target
    assert not [p for p in out.rglob("*.tmp")]


def _limit_file_size(n_bytes: int):
    def pre() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (n_bytes, n_bytes))

    return pre


@pytest.mark.skipif(not hasattr(resource, "RLIMIT_FSIZE"), reason="needs RLIMIT_FSIZE (POSIX)")
def test_full_disk_stops_with_one_line_and_no_partial_file(tmp_path: Path) -> None:
    """Files limited to 100 kB (``RLIMIT_FSIZE``; Python ignores SIGXFSZ, so a write past it fails with EFBIG):
    the first checkpoint (a ~155 kB zip) cannot be written; the command stops with one line naming the file, rc 2,
    and leaves no file under a final name that is not whole."""
    out = tmp_path / "run"
    r = _run(_cli(out, "--checkpoint-freq", "256", timesteps=1024), preexec_fn=_limit_file_size(100_000))
    assert r.returncode == 2, r.stderr[-2000:]
    err = [ln for ln in r.stderr.splitlines() if "error:" in ln]
    assert len(err) == 1 and "Traceback" not in r.stderr
    assert "cannot write" in err[0] and "file too large" in err[0]
    assert str(out / "checkpoints") in err[0]
    assert not [p for p in out.rglob("*.tmp")]
    for p in (out / "checkpoints").glob("*.zip"):
        assert zipfile.is_zipfile(p), p
    for p in out.rglob("*.json"):
        json.loads(p.read_text())
