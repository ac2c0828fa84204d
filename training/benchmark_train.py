"""Phase 1 of :mod:`training.benchmark`: every planned run trained (:func:`train_all`), each into its own folder
under a lock (``.training.lock``), in a process pool with ``--jobs``; a finished run is skipped, an unfinished
one resumes. Every name here is also importable from :mod:`training.benchmark`."""

from __future__ import annotations

import json
import os
import socket
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from drill_env.atomicio import write_text
from training.benchmark_eval import agent_specs, eval_one
from training.benchmark_runs import RunSpec, env_id_of


def run_done(folder: Path) -> bool:
    p = folder / "summary.json"
    if not (folder / "model.zip").is_file() or not p.is_file():
        return False
    try:
        return bool(json.loads(p.read_text()).get("finished"))
    except (OSError, ValueError):
        return False


LOCK_NAME = ".training.lock"


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, another user's
        return True
    return True


def acquire_run_lock(folder: Path) -> Path:
    """Mark ``folder`` as being trained by this process (``.training.lock`` with its PID and host) and return the
    lock's path (remove it when done). A lock of a live process on this host is refused, naming the PID; a lock
    whose process is gone (an interrupted run) is taken over.

    Raises:
        RuntimeError: another live process is training into ``folder``.
    """
    folder.mkdir(parents=True, exist_ok=True)
    lock = folder / LOCK_NAME
    me = f"{os.getpid()} {socket.gethostname()}"
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            try:
                pid_s, _, host = lock.read_text().partition(" ")
                pid = int(pid_s)
            except (OSError, ValueError):
                pid, host = -1, ""
            if pid > 0 and host == socket.gethostname() and _pid_alive(pid):
                raise RuntimeError(
                    f"{folder}: being trained by process {pid} (a benchmark still running, or a training worker "
                    f"left over from an interrupted one: stop it, or delete {lock} if it is not training)"
                ) from None
            lock.unlink(missing_ok=True)  # stale: its process is gone
            continue
        with os.fdopen(fd, "w") as fh:
            fh.write(me)
        return lock
    raise RuntimeError(f"{folder}: could not take {lock}")


def watch_parent(parent_pid: int, period_s: float = 2.0) -> None:
    """Exit this process (a training worker) as soon as ``parent_pid`` is no longer its parent: a benchmark that is
    interrupted (Ctrl-C, kill) must not leave workers writing into run folders behind it. A daemon thread."""
    import threading

    def loop() -> None:
        while True:
            time.sleep(period_s)
            if os.getppid() != parent_pid:
                os._exit(3)

    threading.Thread(target=loop, name="watch-parent", daemon=True).start()


def train_one(
    spec: RunSpec,
    root: str,
    eval_points: int,
    n_eval_episodes: int,
    hp: dict[str, Any], hyperparams: str | None = None, eval_after: Sequence[str] = (), n_eval_seeds: int = 16,
    checkpoint: str = "final",
) -> dict:  # fmt: skip
    """Train one run (a worker of :func:`train_all`); returns its folder, timesteps and seconds."""
    folder = Path(root) / "runs" / spec.folder
    if run_done(folder):
        return {"folder": str(folder), "skipped": True}
    lock = acquire_run_lock(folder)
    try:
        return _train_locked(spec, root, folder, eval_points, n_eval_episodes, hp, hyperparams, eval_after,
                             n_eval_seeds, checkpoint)  # fmt: skip
    finally:
        lock.unlink(missing_ok=True)


def _train_locked(
    spec: RunSpec, root: str, folder: Path, eval_points: int, n_eval_episodes: int, hp: dict[str, Any],
    hyperparams: str | None, eval_after: Sequence[str], n_eval_seeds: int, checkpoint: str,
) -> dict:  # fmt: skip
    t0 = time.perf_counter()
    c0 = time.process_time()
    eval_freq = max(spec.timesteps // max(eval_points, 1), 1)
    resume = (folder / "config.yml").exists()
    kw: dict[str, Any] = dict(
        seed=spec.seed, timesteps=spec.timesteps, out=folder, eval_freq=eval_freq, n_eval_episodes=n_eval_episodes,
        checkpoint_freq=max(spec.timesteps // 4, 1), keep_checkpoints=2, progress=False, resume=resume,
        overrides=dict(hp.get(spec.algo, {})), hyperparams=hyperparams,
        command=f"training.benchmark run {spec.label} seed {spec.seed} ({spec.timesteps} timesteps)",
    )  # fmt: skip
    if spec.algo == "recurrent_ppo" or spec.frame_stack > 1:
        from training.benchmark_models import train_variant

        res = train_variant(spec.algo, env_id_of(spec.scenario), frame_stack=spec.frame_stack, **kw)
    else:
        from training.train import train

        res = train(spec.algo, env_id_of(spec.scenario), **kw)
    out = {
        "folder": str(folder),
        "skipped": False,
        "timesteps": res.timesteps,
        "seconds": time.perf_counter() - t0,
        "cpu_seconds": time.process_time() - c0,
    }
    for sc in eval_after:  # evaluate the new model at once (pipelined with the other training runs)
        try:
            spec_a = agent_specs([spec], Path(root), checkpoint)[-1]
            eval_one(spec_a, sc, Path(root), n_eval_seeds, log=lambda m: None)
        except Exception as exc:  # the eval phase retries; a failed evaluation must not stop the training
            out["eval_error"] = f"{sc}: {exc!r}"
    return out


def _train_worker(args: tuple) -> dict:
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    return train_one(*args)


def train_all(
    runs: Sequence[RunSpec], out: Path, *, jobs: int = 1, eval_points: int = 6, n_eval_episodes: int = 8,
    hp: dict[str, Any] | None = None, hyperparams: str | None = None, eval_after: Sequence[str] = (),
    n_eval_seeds: int = 16, checkpoint: str = "final", log: Any = print,
) -> list[dict]:  # fmt: skip
    """Phase 1 (module docstring). With ``jobs`` > 1 the runs go to a process pool (spawned, one numba thread
    each); a log line per finished run, and ``out/train_log.jsonl`` records timesteps and CPU seconds."""
    todo = [r for r in runs if not run_done(out / "runs" / r.folder)]
    log(
        f"train: {len(runs) - len(todo)} of {len(runs)} runs already done, {len(todo)} to go ({jobs} at once)"
    )
    args = [(r, str(out), eval_points, n_eval_episodes, hp or {}, hyperparams, tuple(eval_after), n_eval_seeds,
             checkpoint) for r in todo]  # fmt: skip
    results: list[dict] = []
    logf = out / "train_log.jsonl"

    def record(spec: RunSpec, r: dict) -> None:
        r = {"run": spec.folder, "label": spec.label, **r}
        results.append(r)
        old = logf.read_text() if logf.is_file() else ""
        write_text(logf, old + json.dumps(r) + "\n")  # the whole file rewritten: never a torn line
        log(f"  {spec.folder}: {r.get('timesteps', '?')} steps, {r.get('seconds', 0):.0f} s")

    if jobs <= 1 or len(args) <= 1:
        for spec, a in zip(todo, args):
            record(spec, train_one(*a))
        return results
    for i, r in pool_map(_train_worker, args, jobs):
        record(todo[i], r)
    return results


def pool_map(fn: Any, args: Sequence[Any], jobs: int) -> Iterator[tuple[int, Any]]:
    """``(i, fn(args[i]))`` as the calls finish, ``jobs`` at once in a spawned process pool whose workers run one
    numba thread each and exit when this process goes (:func:`watch_parent`); ``fn`` must be importable."""
    import multiprocessing as mp
    from concurrent.futures import as_completed

    from drill_env.parallel import process_pool

    old = os.environ.get("NUMBA_NUM_THREADS")
    os.environ["NUMBA_NUM_THREADS"] = "1"  # inherited by the spawned workers
    try:
        with process_pool(
            jobs, mp_context=mp.get_context("spawn"), initializer=watch_parent, initargs=(os.getpid(),)
        ) as pool:
            futs = {pool.submit(fn, a): i for i, a in enumerate(args)}
            for f in as_completed(futs):
                yield futs[f], f.result()
    finally:
        if old is None:
            os.environ.pop("NUMBA_NUM_THREADS", None)
        else:
            os.environ["NUMBA_NUM_THREADS"] = old
