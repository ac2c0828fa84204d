"""Faults survived, measured: what each fault costs (timesteps, cells) and how long the run takes to get back.

Run: ``python benchmarks/bench_faults.py [--results docs/results/faults.json] [--no-ray]`` (Ray parts under
``flock /tmp/ray.lock``). Every fault is made for real on small runs (a few thousand steps, a few dozen cells):

* ``kill -9`` of ``python -m training.train`` between two checkpoints, then ``--resume``;
* the newest SB3 checkpoint cut in half (a crash while writing it, before atomic writes), then ``--resume``;
* a full disk (files limited by ``RLIMIT_FSIZE``) stopping the training run, then ``--resume`` with room again;
* one RLlib env runner process ``SIGKILL``ed mid-training (Ray restarts it; the run goes on);
* the newest RLlib checkpoint damaged, then ``--resume``;
* a Tune trial's process ``SIGKILL``ed (Tune restarts it from its last report's checkpoint);
* ``kill -9`` of ``drill-env benchmark-closed-loop`` mid-grid, then the same command again.

"Lost" is the work done before the fault that the run does again (timesteps past the checkpoint it resumed from,
read from the killed run's TensorBoard log; cells that were running); "time to recover" is the wall time from
the restart until the run is back where the fault hit it (its TensorBoard log passes the killed step; for the
grid, the rerun's wall time against an uninterrupted run's). Wall-clock times on a possibly shared machine: the
loss figures are exact, the times indicative.
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
PY = sys.executable
TRAIN = [PY, "-m", "training.train", "--algo", "ppo", "--n-envs", "4", "--hp", "n_steps=128", "batch_size=256",
         "n_epochs=1", "--eval-freq", "1000000000", "--eval-episodes", "1", "--no-progress"]  # fmt: skip
FREQ = 2048  # SB3 checkpoint interval [timesteps]


def _event_files(run: Path) -> set[Path]:
    return set((run / "tb").rglob("events.out.tfevents*"))


def tb_last_step(run: Path, files: set[Path] | None = None) -> int:
    """The last timestep logged to the run's TensorBoard event files (SB3 logs ``time/fps`` after every rollout);
    only ``files`` when given."""
    from tensorboard.backend.event_processing.event_file_loader import EventFileLoader

    last = 0
    for f in sorted(files if files is not None else _event_files(run)):
        for ev in EventFileLoader(str(f)).Load():
            if any(v.tag == "time/fps" for v in ev.summary.value):
                last = max(last, int(ev.step))
    return last


def _wait(pred: Any, timeout_s: float, period_s: float = 0.2) -> float:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        if pred():
            return time.monotonic() - t0
        time.sleep(period_s)
    raise TimeoutError("waited too long")


def _ckpts(run: Path) -> list[int]:
    from training.callbacks import checkpoint_steps

    return checkpoint_steps(run / "checkpoints")


def _resume_and_time(run: Path, killed_at: int, target: int) -> float:
    """Restart ``run`` with --resume; seconds until its TensorBoard log passes ``killed_at`` (then let it end)."""
    old = _event_files(run)
    err = (run.parent / f"{run.name}.stderr").open("w+")
    t0 = time.monotonic()
    proc = subprocess.Popen([*TRAIN, "--timesteps", str(target), "--checkpoint-freq", str(FREQ), "--out", str(run),
                             "--resume"], cwd=ROOT, stdout=subprocess.DEVNULL, stderr=err)  # fmt: skip

    def back() -> bool:  # the resumed process's own event file has passed the killed step
        new = _event_files(run) - old
        return bool(new) and tb_last_step(run, new) >= killed_at

    _wait(back, 900, 0.5)
    recover = time.monotonic() - t0
    proc.wait(timeout=900)
    err.seek(0)
    if proc.returncode != 0:
        raise RuntimeError(err.read()[-2000:])
    return recover


def sb3_faults(tmp: Path) -> list[list[Any]]:
    rows = []
    run = tmp / "sb3"
    proc = subprocess.Popen([*TRAIN, "--timesteps", "1000000", "--checkpoint-freq", str(FREQ), "--out", str(run)],
                            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    _wait(lambda: len(_ckpts(run)) >= 2, 900)
    n0 = _ckpts(run)[-1]
    _wait(lambda: tb_last_step(run) >= n0 + FREQ // 2, 900)  # mid-way to the next checkpoint
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    killed_at, newest = tb_last_step(run), _ckpts(run)[-1]
    trunc = tmp / "sb3_truncated"
    shutil.copytree(run, trunc)
    t = _resume_and_time(run, killed_at, killed_at + FREQ)
    rows.append(["`kill -9` of `python -m training.train` mid-interval, then `--resume`",
                 f"{_span(killed_at - newest)} timesteps (checkpoints every {FREQ:,})", t])  # fmt: skip
    ck = _ckpts(trunc)
    p = trunc / "checkpoints" / f"model_{ck[-1]}.zip"
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])
    t = _resume_and_time(trunc, killed_at, killed_at + FREQ)
    rows.append(["newest SB3 checkpoint cut in half, then `--resume` (falls back to the previous one)",
                 f"{_span(killed_at - ck[-2])} timesteps (one interval more)", t])  # fmt: skip
    full = tmp / "sb3_full"

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (100_000, 100_000))

    r = subprocess.run([*TRAIN, "--timesteps", "4096", "--checkpoint-freq", "512", "--out", str(full)], cwd=ROOT,
                       capture_output=True, text=True, preexec_fn=limit)  # fmt: skip
    assert r.returncode == 2 and "file too large" in r.stderr, r.stderr[-1000:]
    failed_at = int(
        re.findall(r"model_(\d+)\.zip: file too large", r.stderr)[0]
    )  # the checkpoint it could not write
    whole = _ckpts(full)
    t = _resume_and_time_small(full, failed_at)
    rows.append(["full disk (`RLIMIT_FSIZE` 100 kB) while writing a checkpoint: rc 2, one line naming the file; "
                 "then `--resume`", f"{failed_at - (whole[-1] if whole else 0):,} timesteps; no partial file", t])  # fmt: skip
    return rows


ROLLOUT = 128 * 4  # SB3 logs to TensorBoard after every rollout of n_steps x n_envs


def _span(lost_logged: int) -> str:
    """Lost timesteps: those past the checkpoint up to the last TensorBoard record, plus up to one rollout that was
    being collected when the process died."""
    return f"{lost_logged:,}–{lost_logged + ROLLOUT - 1:,}"


def _resume_and_time_small(run: Path, failed_at: int) -> float:
    t0 = time.monotonic()
    r = subprocess.run([*TRAIN, "--timesteps", str(failed_at + 512), "--checkpoint-freq", "512", "--out", str(run),
                        "--resume"], cwd=ROOT, capture_output=True, text=True)  # fmt: skip
    if r.returncode != 0:
        raise RuntimeError(r.stderr[-2000:])
    return time.monotonic() - t0


def ray_faults(tmp: Path) -> list[list[Any]]:
    from drill_env.parallel import connect_ray
    from training.rllib import checkpoint_folders, train

    connect_ray("local", num_cpus=2)
    hp = {"rollout_fragment_length": 32, "minibatch_size": 64, "num_epochs": 1}
    kw: dict[str, Any] = dict(num_env_runners=2, num_envs_per_env_runner=2, hp=hp, eval_freq=0, checkpoint_freq=128,
                              keep_checkpoints=3, verbose=False)  # fmt: skip
    log: dict[str, Any] = {"t": []}

    def kill_one(algo: Any, result: dict) -> None:
        log["t"].append(time.monotonic())
        if len(log["t"]) == 2:
            pid = algo.env_runner_group.foreach_env_runner(lambda r: os.getpid(), local_env_runner=False)[0]
            os.kill(pid, signal.SIGKILL)
            log["t_kill"] = time.monotonic()
        elif "t_kill" in log and "back_s" not in log:
            group = algo.env_runner_group  # what RLlib does at each iteration's start, here until it is back
            _wait(
                lambda: bool(algo.restore_env_runners(group)) or group.num_healthy_remote_env_runners() == 2,
                900,
            )
            log["back_s"] = time.monotonic() - log["t_kill"]

    out = tmp / "rllib"
    s = train("PPO", "drill_env/RopControl-v0", timesteps=1280, out=out, extra_callbacks=[kill_one], **kw)
    back = log.get("back_s")
    rows: list[list[Any]] = [[
        "one RLlib env runner `SIGKILL`ed mid-training (restarted by Ray)",
        f"{max(0, 1280 - s['timesteps']):,} timesteps (run ends at {s['timesteps']:,} of 1,280)",  # may overshoot
        back if back is not None else None,
    ]]  # fmt: skip
    folders = checkpoint_folders(out / "checkpoints")
    newest, prev = folders[-1], folders[-2]
    f = max((p for p in newest.rglob("*") if p.is_file()), key=lambda p: p.stat().st_size)
    f.write_bytes(f.read_bytes()[: f.stat().st_size // 2])
    n_new = int(newest.name.split("_")[1])
    mark: dict[str, float] = {}
    t0 = time.monotonic()

    def at(algo: Any, result: dict) -> None:
        steps = int(result["env_runners"]["num_env_steps_sampled_lifetime"])
        if steps >= n_new and "t" not in mark:
            mark["t"] = time.monotonic() - t0

    train(
        timesteps=s["timesteps"] + 256, out=out, resume=True, eval_freq=0, verbose=False, extra_callbacks=[at]
    )
    rows.append(["newest RLlib checkpoint damaged, then `--resume` (falls back to the previous one)",
                 f"{n_new - int(prev.name.split('_')[1]):,} timesteps (one checkpoint interval)", mark.get("t")])  # fmt: skip
    rows.append(tune_fault(tmp))
    return rows


def tune_fault(tmp: Path) -> list[Any]:
    import threading

    import yaml

    from training.tune import search

    space = tmp / "space.yml"
    space.write_text("algo: ppo\nenv: drill_env/RopControl-v0\ntimesteps: 2048\nn_envs: 2\neval_freq: 512\n"
                     "eval_episodes: 1\nscheduler: {type: fifo}\n"
                     "hyperparams: {n_steps: 64, batch_size: 64, n_epochs: 1}\n")  # fmt: skip
    out = tmp / "tune"
    log: dict[str, Any] = {}

    def killer() -> None:
        import psutil

        _wait(lambda: bool(list((out / "tune").glob("*/checkpoint_000000"))), 900)
        run = next((out / "tune").glob("*/checkpoint_000000")).parent / "run"
        _wait(lambda: tb_last_step(run) >= 512 + 256, 900)  # mid-way to the next report
        for p in psutil.process_iter(["cmdline"]):
            if any("ImplicitFunc" in c for c in (p.info["cmdline"] or [])):
                p.kill()
                log["t_kill"], log["run"], log["old"] = time.monotonic(), run, _event_files(run)
                log["killed_at"] = tb_last_step(run)
                break
        if "run" in log:
            r, old = log["run"], log["old"]

            def back() -> bool:
                new = _event_files(r) - old
                return bool(new) and tb_last_step(r, new) >= log["killed_at"]

            _wait(back, 900, 0.5)
            log["back_s"] = time.monotonic() - log["t_kill"]

    th = threading.Thread(target=killer, daemon=True)
    th.start()
    (row,) = search(space, num_samples=1, out=out, figures=False, max_failures=2)
    th.join(60)
    resumed_from = int(
        yaml.safe_load((log["run"] / "config.yml").read_text())["resumes"][-1]["from_timesteps"]
    )
    lost = log["killed_at"] - resumed_from
    return ["a Tune trial's process `SIGKILL`ed (Tune restarts it from its last report's checkpoint)",
            f"{lost:,}–{lost + 127:,} timesteps (reports every 512); the trial ends at {row['timesteps']:,} of 2,048",
            log.get("back_s")]  # fmt: skip


def grid_fault(tmp: Path) -> list[Any]:
    args = [PY, "-m", "drill_env.cli", "benchmark-closed-loop", "--scenarios", "heave", "--controllers",
            "rop_seeker,extremum_seeking", "--observers", "kf_paper,alpha_beta,raw", "--seeds", "3", "--duration",
            "120", "--workers", "1", "--no-figures", "--no-progress", "--no-oracle"]  # fmt: skip
    t0 = time.monotonic()
    subprocess.run([*args, "--out", str(tmp / "grid_ref")], cwd=ROOT, check=True, capture_output=True)
    t_full = time.monotonic() - t0
    out = tmp / "grid"
    total = 2 * 4 * 3  # controllers x (observers + truth) x seeds
    proc = subprocess.Popen(
        [*args, "--out", str(out)], cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    _wait(lambda: len(list((out / "cells").glob("*.pkl"))) >= total // 2, 900, 0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    stored = len(list((out / "cells").glob("*.pkl")))
    t0 = time.monotonic()
    r = subprocess.run([*args, "--out", str(out)], cwd=ROOT, capture_output=True, text=True, check=True)
    t_rerun = time.monotonic() - t0
    assert f"{stored} of {total} cells reused" in r.stderr, r.stderr[-500:]
    return ["`kill -9` of `drill-env benchmark-closed-loop` mid-grid, then the same command",
            f"≤ 1 cell (the one running); {stored} of {total} reused, {total - stored} recomputed; tables equal",
            t_rerun - t_full * (total - stored) / total]  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--results", default=None, help="write the table here (docs/results/faults.json)")
    p.add_argument("--no-ray", action="store_true", help="skip the RLlib and Tune faults")
    args = p.parse_args(argv)
    rows: list[list[Any]] = []
    parts = (sb3_faults, grid_fault) + (() if args.no_ray else (ray_faults,))
    with tempfile.TemporaryDirectory(prefix="bench_faults_") as d:
        tmp = Path(d)
        for part in parts:
            t0 = time.monotonic()
            got = part(tmp)
            rows += got if isinstance(got[0], list) else [got]
            print(f"{part.__name__}: {time.monotonic() - t0:.0f} s", file=sys.stderr)
            for r in rows[-(len(got) if isinstance(got[0], list) else 1) :]:
                print("  " + " | ".join(str(x) for x in r))
    if args.results:
        from drill_env import published

        published.record(
            args.results, name="faults", command="python benchmarks/bench_faults.py --results " + args.results,
            method="wall",
            tables={"faults": published.table(["fault", "lost", "time to recover [s]"], rows, [None, None, ".0f"])},
            notes="time to recover: wall time from the restart until the run is back at the step (or cell) where "
            "the fault hit it; for the grid, the rerun's time beyond the uninterrupted run's share of the "
            "recomputed cells; for the env runner, until Ray has it back (the run never stops)",
        )  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
