"""The first hour of a new user: no traceback from the commands they try first (issue 21).

Bad seeds and counts are refused up front naming the option; a missing extra is one line with an install command
that works from a clone; an output path under a file costs no work; Ctrl-C ends quietly with status 130; the
evaluation of classical agents needs no stable-baselines3.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from drill_env import cli
from drill_env.cliargs import install_hint, missing_extra_message

ROOT = Path(__file__).resolve().parents[1]

# runs drill_env.cli.main with the named top-level modules made unimportable (as on a core install)
BLOCKED_MAIN = textwrap.dedent(
    """
    import importlib.abc, sys
    blocked = set(sys.argv[1].split(","))
    class Block(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path, target=None):
            if name.split(".")[0] in blocked:
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
    sys.meta_path.insert(0, Block())
    from drill_env.cli import main
    sys.exit(main(sys.argv[2:]))
    """
)


def _run_blocked(blocked: str, *args: str, timeout: float = 300.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", BLOCKED_MAIN, blocked, *args],
        capture_output=True, text=True, timeout=timeout, cwd=ROOT,
    )  # fmt: skip


@pytest.mark.parametrize(
    "argv, option",
    [
        (["demo", "--seed", "-5"], "--seed"),
        (["reproduce", "deviated", "--seed", "-3", "--out", "x"], "--seed"),
        (["map", "--seeds", "-1", "--out", "x"], "--seeds"),
        (["benchmark-observers", "--seeds", "0", "--out", "x"], "--seeds"),
        (["benchmark-closed-loop", "--seeds", "-2", "--out", "x"], "--seeds"),
        (["evaluate", "--seeds", "0", "--agents", "constant"], "--seeds"),
    ],
)
def test_bad_seeds_and_counts_are_refused_naming_the_option(argv, option, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as e:
        cli.main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert f"argument {option}:" in err and "Traceback" not in err
    assert not (tmp_path / "x").exists()  # refused before any work


def test_missing_extra_messages_install_from_a_clone():
    for module, extra in [
        ("ray", "ray"),
        ("minari", "offline"),
        ("pint", "logs"),
        ("stable_baselines3", "train"),
    ]:
        msg = missing_extra_message(module)
        assert msg is not None and f"`{extra}`" in msg and f'-e ".[{extra}]"' in msg
        assert "pip install drill_env" not in msg  # the package is not on PyPI
    assert "torch" in install_hint("train")
    assert missing_extra_message("numpy") is None


@pytest.mark.parametrize(
    "blocked, argv, extra",
    [
        ("ray", ["map", "--ray", "--n-wob", "2", "--n-rpm", "2", "--out", "OUT"], "ray"),
        ("minari", ["dataset", "--agents", "random", "--episodes", "1", "--out", "OUT"], "offline"),
        ("pint,lasio", ["replay", "LOG", "--mapping", "pdc_sample1", "--out", "OUT"], "logs"),
    ],
)
def test_a_missing_extra_is_one_line(blocked, argv, extra, tmp_path):
    import drill_env.data

    argv = [
        str(tmp_path / "out") if a == "OUT" else str(drill_env.data.path("pdc_sample1")) if a == "LOG" else a
        for a in argv
    ]
    r = _run_blocked(blocked, *argv)
    assert r.returncode == 2, r.stderr[-2000:]
    lines = [ln for ln in r.stderr.splitlines() if "error:" in ln]
    assert len(lines) == 1 and f'-e ".[{extra}]"' in lines[0], r.stderr[-2000:]
    assert "Traceback" not in r.stderr


def test_evaluate_classical_agents_needs_no_sb3(tmp_path):
    r = _run_blocked(
        "stable_baselines3,torch,sb3_contrib,tensorboard",
        "evaluate", "--agents", "constant", "--seeds", "1", "--no-regret", "--no-progress", "--out",
        str(tmp_path / "ev"),
    )  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    assert (tmp_path / "ev" / "results.csv").is_file() or any((tmp_path / "ev").iterdir())


def test_out_under_a_file_is_refused_before_any_work(tmp_path, capsys):
    import drill_env.data

    f = tmp_path / "afile.txt"
    f.write_text("x")
    t0 = time.perf_counter()
    rc = cli.main(
        ["scenario", "from-log", str(drill_env.data.path("pdc_sample1")), "--mapping", "pdc_sample1", "--out",
         str(f / "s.toml")]
    )  # fmt: skip
    assert rc == 2
    assert "is a file" in capsys.readouterr().err
    assert time.perf_counter() - t0 < 5.0  # no calibration ran (it takes tens of seconds)
    assert cli.main(["demo", "--out", str(f / "demo")]) == 2
    assert "a file" in capsys.readouterr().err


def test_ctrl_c_ends_quietly_with_status_130(tmp_path):
    """Ctrl-C in the middle of the full observer benchmark (about half an hour of work on 2 cores): one line,
    status 130, and the pool's workers stopped at once, not waited for. No wall-clock race: the interrupt is sent
    once the first cells are stored, and the bound on the exit is a small fraction of the remaining work."""
    out = tmp_path / "bo"
    p = subprocess.Popen(
        [sys.executable, "-m", "drill_env.cli", "benchmark-observers", "--workers", "2", "--no-progress", "--out",
         str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # fmt: skip
    try:
        t_wait = time.monotonic()
        while not list((out / "cells").glob("*")) and p.poll() is None and time.monotonic() - t_wait < 600:
            time.sleep(0.2)  # the pool is running once cells are being stored
        assert p.poll() is None, p.communicate()[1][-2000:]
        t0 = time.monotonic()
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=300)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130, err[-2000:]
    assert "Traceback" not in err and "interrupted" in err
    assert time.monotonic() - t0 < 120.0  # the workers were stopped, not waited for (the rest takes ~30 min)
    assert not (out / "leaderboard.csv").exists()  # nothing that looks complete


def test_first_run_notice_when_no_kernels_are_cached(monkeypatch, capsys, tmp_path):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))  # an empty cache: a first run
    cli._first_run_notice("demo")
    assert "compiling the numba kernels" in capsys.readouterr().err
    (tmp_path / "x.nbi").write_text("")
    cli._first_run_notice("demo")
    assert capsys.readouterr().err == ""
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    cli._first_run_notice("data")  # commands that compile nothing say nothing
    assert capsys.readouterr().err == ""
