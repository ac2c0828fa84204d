"""drill_env.parallel.run_cells: results in cell order whatever the mode; serial == processes (== Ray)."""

from __future__ import annotations

import os

import numpy as np
import pytest

from drill_env.parallel import run_cells


def _cell(c: tuple[int, int]) -> tuple[int, int, float]:
    """A cell whose result depends only on the cell (its seed), and which says where it ran."""
    seed, n = c
    return seed, os.getpid(), float(np.random.default_rng(seed).standard_normal(n).sum())


def _fail(c: int) -> int:
    if c == 2:
        raise RuntimeError(f"cell {c} failed")
    return c


def test_serial_keeps_order_and_reports_each_cell():
    cells = [(s, 100) for s in (5, 3, 9, 1)]
    seen: list[int] = []
    res = run_cells(_cell, cells, on_result=lambda i, r: seen.append(i))
    assert [r[0] for r in res] == [5, 3, 9, 1]
    assert seen == [0, 1, 2, 3]
    assert {r[1] for r in res} == {os.getpid()}


def test_processes_equal_serial_in_cell_order():
    cells = [(s, 1000) for s in range(6)]
    serial = run_cells(_cell, cells)
    seen: list[int] = []
    par = run_cells(_cell, cells, workers=2, on_result=lambda i, r: seen.append(i))
    assert [(r[0], r[2]) for r in par] == [(r[0], r[2]) for r in serial]
    assert sorted(seen) == list(range(6))
    assert os.getpid() not in {r[1] for r in par}  # really ran elsewhere


def test_bad_workers_and_failing_cell():
    with pytest.raises(ValueError, match="workers must be >= 1"):
        run_cells(_cell, [(0, 1)], workers=0)
    with pytest.raises(RuntimeError, match="cell 2 failed"):
        run_cells(_fail, [0, 1, 2, 3], workers=2)
    assert run_cells(_cell, []) == []


def test_ray_equals_serial():
    ray = pytest.importorskip("ray", reason="needs ray (extra `ray`: pip install -e '.[ray]')")
    import sys

    from ray import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers cannot import this test module
    cells = [(s, 1000) for s in range(4)]
    serial = run_cells(_cell, cells)
    started = not ray.is_initialized()
    try:
        if started:  # a local Ray of 2 CPUs, its start-up retried under load
            from drill_env.parallel import connect_ray

            connect_ray("local", num_cpus=2)
        par = run_cells(_cell, cells, ray_address="local")
    finally:
        if started:
            ray.shutdown()
    assert [(r[0], r[2]) for r in par] == [(r[0], r[2]) for r in serial]
    assert os.getpid() not in {r[1] for r in par}


def test_start_up_is_retried_and_its_remains_ended(capsys) -> None:
    """A start-up that times out (Ray's raylet misses its agent under load) is retried, and the processes the
    failed try left behind are ended; an error of another kind, and the last failure, propagate at once."""
    import subprocess
    import sys

    pytest.importorskip("ray", reason="needs ray (extra `ray`): it brings psutil")
    import ray  # noqa: F401  (puts Ray's bundled psutil on the path)

    pytest.importorskip("psutil")
    from drill_env.parallel import is_startup_failure, start_with_retries

    left: list[subprocess.Popen] = []
    tries: list[int] = []

    def start() -> str:
        tries.append(1)
        if len(tries) < 3:  # a helper process started, then the start-up fails
            left.append(
                subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)  # fake ray gcs"])
            )
            raise Exception("The current node timed out during startup. This could happen because ...")
        return "up"

    assert start_with_retries(start, lambda: None, attempts=4, wait_s=0.0) == "up"
    assert len(tries) == 3 and all(p.wait(timeout=10) is not None for p in left)  # both remains ended
    assert capsys.readouterr().err.count("Ray start-up failed") == 2
    with pytest.raises(ValueError, match="not a start-up"):
        start_with_retries(
            lambda: (_ for _ in ()).throw(ValueError("not a start-up")), lambda: None, wait_s=0.0
        )

    def never() -> str:
        tries.append(1)
        raise TimeoutError("timed out during startup")

    tries.clear()
    with pytest.raises(TimeoutError):
        start_with_retries(never, lambda: None, attempts=2, wait_s=0.0)
    assert len(tries) == 2
    assert is_startup_failure(TimeoutError()) and not is_startup_failure(ValueError("bad cell"))


def test_an_interrupted_pool_is_stopped_with_its_manager_thread() -> None:
    """Ctrl-C inside ``process_pool``: the workers are terminated and the executor's management thread has ended
    (its wake-up pipe closed) before the interrupt propagates, so the interpreter's exit hook for executors finds
    nothing to wake (writing to that pipe while the thread closed it printed a traceback after the CLI's one-line
    message, tests/test_cli_first_hour.py)."""
    import time

    from drill_env.parallel import process_pool

    seen = {}
    with pytest.raises(KeyboardInterrupt):
        with process_pool(1) as pool:
            pool.submit(time.sleep, 30.0)
            time.sleep(0.5)  # the worker has started
            seen["manager"], seen["wakeup"] = (
                pool._executor_manager_thread,
                pool._executor_manager_thread_wakeup,
            )
            seen["procs"] = list(pool._processes.values())
            raise KeyboardInterrupt
    assert seen["manager"] is not None and not seen["manager"].is_alive()
    assert seen["wakeup"]._closed
    assert seen["procs"] and not any(p.is_alive() for p in seen["procs"])
