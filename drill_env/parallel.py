"""Embarrassingly parallel cells, serial, in local processes or as Ray tasks, with results in cell order.

``run_cells(fn, cells)`` returns ``[fn(c) for c in cells]``; ``workers=N`` runs them in N local processes,
``ray_address=...`` as Ray tasks (one CPU each) on a local Ray (``"local"``) or a running cluster (``"auto"``,
``"host:6379"``, ``"ray://host:10001"``). A cell's result depends only on the cell (its seeds are in it), so every
mode returns the same numbers; only the wall time differs. With a :class:`~drill_env.cellstore.CellStore` each
finished cell is stored at once and a later run skips it (a grid killed mid-way recomputes only what is missing).
Used by ``drill-env evaluate --ray``,
``drill-env benchmark-observers --ray`` and ``drill-env map --ray``.

Ray pays when a cell is long against Ray's overhead per task (a few ms, ``benchmarks/bench_ray.py``) and the
first call on a fresh worker pays the numba load from the on-disk cache (``NUMBA_CACHE_DIR``; seconds). Every node
needs this package installed (``uv pip install -e ".[ray]"`` from a clone); results come back to the caller's process.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any, TypeVar

if TYPE_CHECKING:
    from drill_env.cellstore import CellStore

__all__ = [
    "LOCAL",
    "SETUP_HOOK",
    "connect_ray",
    "is_startup_failure",
    "process_pool",
    "run_cells",
    "setup_worker",
    "start_with_retries",
]

T = TypeVar("T")
R = TypeVar("R")
LOCAL = "local"
"""``ray_address`` value that starts (or reuses) a Ray on this machine instead of joining a cluster."""


SETUP_HOOK = "drill_env.parallel.setup_worker"
"""Ray ``worker_process_setup_hook`` that :func:`connect_ray` installs: every worker imports ``drill_env``."""


def setup_worker() -> None:
    """Runs at the start of every Ray worker of a job started by :func:`connect_ray`: importing ``drill_env``
    registers ``drill_env/RopControl-v0`` & co. with Gymnasium there, so plain ids resolve in any task or actor
    (RLlib env runners included: ``PPOConfig().environment("drill_env/RopControl-v0")`` needs nothing else)."""
    import drill_env  # noqa: F401


@contextlib.contextmanager
def process_pool(max_workers: int, **kwargs: Any) -> Iterator[Any]:
    """A ``ProcessPoolExecutor`` that stops at once when the caller fails or is interrupted (Ctrl-C): pending cells
    are cancelled and the worker processes terminated, instead of waiting for the running cells to finish (the
    executor's own ``with`` block waits). ``kwargs`` go to the executor (``mp_context``, ``initializer``, …)."""
    from concurrent.futures import ProcessPoolExecutor

    pool = ProcessPoolExecutor(max_workers=max_workers, **kwargs)
    try:
        yield pool
    except BaseException:
        procs = list(getattr(pool, "_processes", {}).values())
        manager = getattr(pool, "_executor_manager_thread", None)  # shutdown() drops the reference
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            if proc.is_alive():
                proc.terminate()
        for proc in procs:
            proc.join(timeout=5.0)
        # and the executor's management thread, so that it has closed its wake-up pipe before the interpreter
        # exits: otherwise the executor's exit hook may write to that pipe while the thread closes it, and a
        # "Bad file descriptor" traceback follows the one-line message (seen once under a loaded CI run)
        if manager is not None:
            manager.join(timeout=5.0)
        raise
    pool.shutdown(wait=True)


def _no_uv_worker_env() -> None:
    """Workers run with this interpreter, not through ``uv run``: under ``uv run`` Ray ≥ 2.43 otherwise starts each
    worker with ``uv run`` in a copy of the working directory, whose environment uv builds without the project's
    extras, so the workers die on ``import ray`` (seen under ``uv run pytest``). ``RAY_ENABLE_UV_RUN_RUNTIME_ENV=1``
    set by the user keeps Ray's behaviour."""
    if os.environ.get("RAY_ENABLE_UV_RUN_RUNTIME_ENV") is None:
        os.environ["RAY_ENABLE_UV_RUN_RUNTIME_ENV"] = "0"
        mod = sys.modules.get("ray._private.ray_constants")
        if mod is not None:  # ray already imported: its constant was read at import
            mod.RAY_ENABLE_UV_RUN_RUNTIME_ENV = False  # type: ignore[attr-defined]


def connect_ray(
    address: str | None = LOCAL, num_cpus: int | None = None, env_vars: dict[str, str] | None = None
) -> Any:
    """Initialise Ray once: reuse a running session, else join ``address`` or start a local Ray (``"local"``,
    ``""`` or None; ``num_cpus`` caps it), with ``env_vars`` set in every worker of this job and
    :func:`setup_worker` as the workers' setup hook. Returns the ``ray`` module; a clear error if Ray is not
    installed."""
    _no_uv_worker_env()
    try:
        import ray
    except ImportError:  # pragma: no cover - depends on the installation
        from drill_env.cliargs import missing_extra_message

        raise ModuleNotFoundError(missing_extra_message("ray"), name="ray") from None
    if not ray.is_initialized():
        runtime_env: dict[str, Any] = {"worker_process_setup_hook": SETUP_HOOK}
        if env_vars:
            runtime_env["env_vars"] = dict(env_vars)
        if address in (None, "", LOCAL):
            # Ray runs its workers at nice 15 (RAY_worker_niceness): on a shared machine every other job then
            # starves them, and all the work here is in the workers. A local Ray started by this package runs
            # them at the priority of the command that started it (set RAY_worker_niceness to keep Ray's).
            os.environ.setdefault("RAY_worker_niceness", "0")
            start_with_retries(
                lambda: ray.init(
                    num_cpus=num_cpus, include_dashboard=False, log_to_driver=False, runtime_env=runtime_env
                ),
                ray.shutdown,
            )
        else:
            ray.init(address=address, log_to_driver=False, runtime_env=runtime_env)
    return ray


START_ATTEMPTS = 4
"""Tries of a local Ray start-up (:func:`start_with_retries`); ``DRILL_ENV_RAY_START_ATTEMPTS`` overrides it."""
_STARTUP_FAILURES = (
    "timed out during startup",
    "failed to start",
    "failed to connect to gcs",
    "gcs has become",
)


def is_startup_failure(exc: BaseException) -> bool:
    """Whether ``exc`` is Ray failing to *start* (a node's processes not up in time: Ray waits a fixed 30 s for
    a new raylet to register, too little on a loaded machine), as opposed to an error of the work itself."""
    text = str(exc).lower()
    return isinstance(exc, TimeoutError) or any(m in text for m in _STARTUP_FAILURES)


def start_with_retries(
    start: Callable[[], R], cleanup: Callable[[], Any], attempts: int | None = None, wait_s: float = 5.0
) -> R:
    """``start()`` (a Ray start-up), retried up to ``attempts`` times (default ``DRILL_ENV_RAY_START_ATTEMPTS``
    from the environment, else :data:`START_ATTEMPTS`) when it fails to start (:func:`is_startup_failure`), with ``cleanup()`` and a
    growing pause between tries; any other error, and the last one, propagate. Only start-ups are retried, never
    the work that follows."""
    if attempts is None:
        attempts = int(os.environ.get("DRILL_ENV_RAY_START_ATTEMPTS", START_ATTEMPTS))
    for k in range(1, attempts + 1):
        before = _child_pids()
        try:
            return start()
        except Exception as exc:
            if not is_startup_failure(exc):
                raise
            cleanup()
            _end_new_children(
                before
            )  # a failed start leaves Ray's GCS and helpers running: they would load the
            # machine further (and keep this process from exiting)
            if k == attempts:
                raise
            first = (str(exc).strip().splitlines() or [""])[0]
            print(f"Ray start-up failed ({first}); retrying ({k + 1}/{attempts})", file=sys.stderr)
            time.sleep(wait_s * k)
    raise AssertionError("unreachable")  # pragma: no cover


def _child_pids() -> set[int]:
    try:
        import psutil
    except ImportError:  # pragma: no cover - psutil comes with ray
        return set()
    return {p.pid for p in psutil.Process().children(recursive=True)}


def _end_new_children(before: set[int]) -> None:
    """End the Ray processes this process started since ``before`` (the remains of a failed start-up)."""
    try:
        import psutil
    except ImportError:  # pragma: no cover
        return
    new = []
    for p in psutil.Process().children(recursive=True):
        try:
            if p.pid not in before and "ray" in " ".join(p.cmdline()):
                p.kill()
                new.append(p)
        except psutil.Error:
            continue
    psutil.wait_procs(new, timeout=10)


def run_cells(
    fn: Callable[[T], R],
    cells: Sequence[T],
    *,
    ray_address: str | None = None,
    workers: int | None = None,
    on_result: Callable[[int, R], None] | None = None,
    cpus_per_cell: int = 1,
    store: CellStore | None = None,
    describe: Callable[[T], Any] | None = None,
) -> list[R]:
    """``[fn(c) for c in cells]``, serially, in ``workers`` local processes, or as Ray tasks.

    Args:
        fn: a module-level function (pickled to the workers) of one cell.
        cells: the work items; each carries everything its result depends on (seeds included).
        ray_address: None: no Ray; ``"local"``: a Ray on this machine; else the cluster to join.
        workers: local processes when ``ray_address`` is None (None or 1: in this process); with Ray, the CPUs
            of a local Ray started here (default: all).
        on_result: called as ``on_result(index, result)`` when a cell finishes (in completion order), e.g. a
            progress bar; also for the cells taken from ``store``.
        cpus_per_cell: CPUs Ray reserves per task, and the numba threads the batch simulator uses in it
            (``NUMBA_NUM_THREADS`` of the task's worker; without it every task would spread over all cores of
            its node and the tasks would fight for them).
        store: finished cells are taken from it and each new result is written to it as soon as it arrives
            (:class:`drill_env.cellstore.CellStore`), so a run killed mid-grid and started again computes only
            the missing cells.
        describe: the description a cell's store key is made of (default: the cell itself); it must hold
            everything the result depends on.

    Returns:
        The results in cell order.
    """
    cells = list(cells)
    if workers is not None and int(workers) < 1:
        raise ValueError(f"workers must be >= 1, got {workers!r}")
    results: list[Any] = [None] * len(cells)
    keys: list[str | None] = [None] * len(cells)
    todo: list[int] = []
    for i, c in enumerate(cells):
        if store is not None:
            keys[i] = store.key(fn, describe(c) if describe is not None else c)
            value = store.get(keys[i])
            if store.has(value):
                results[i] = value
                store.reused += 1
                if on_result is not None:
                    on_result(i, value)
                continue
        todo.append(i)

    def done(j: int, r: Any) -> None:
        i = todo[j]
        results[i] = r
        if store is not None:
            store.put(keys[i], r)  # at once: a kill after this loses no finished cell
        if on_result is not None:
            on_result(i, r)

    if todo:
        _execute(fn, [cells[i] for i in todo], ray_address, workers, cpus_per_cell, done)
    return results


def _execute(
    fn: Callable[[Any], Any],
    cells: list[Any],
    ray_address: str | None,
    workers: int | None,
    cpus_per_cell: int,
    done: Callable[[int, Any], None],
) -> None:
    """Run ``fn`` on every cell (serially, in processes or as Ray tasks), calling ``done(index, result)`` as each
    finishes."""
    if ray_address is not None:
        ray = connect_ray(ray_address, num_cpus=workers)
        ncpu = int(cpus_per_cell)
        if ncpu < 1:
            raise ValueError(f"cpus_per_cell must be >= 1, got {cpus_per_cell!r}")
        task = ray.remote(num_cpus=ncpu, runtime_env={"env_vars": {"NUMBA_NUM_THREADS": str(ncpu)}})(fn)
        refs = [task.remote(c) for c in cells]
        index = {r: i for i, r in enumerate(refs)}
        pending = list(refs)
        while pending:
            finished, pending = ray.wait(pending, num_returns=1)
            for ref in finished:
                done(index[ref], ray.get(ref))
        return
    n = 1 if workers is None else int(workers)
    if n == 1 or len(cells) <= 1:
        for i, c in enumerate(cells):
            done(i, fn(c))
        return
    from concurrent.futures import as_completed

    with process_pool(min(n, len(cells))) as pool:
        futs = {pool.submit(fn, c): i for i, c in enumerate(cells)}
        for f in as_completed(futs):
            done(futs[f], f.result())
