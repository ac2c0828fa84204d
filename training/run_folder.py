"""The run folder that :mod:`training.train` (SB3) and :mod:`training.rllib` share: its config.yml of a run being
resumed, and its preparation (created, partial writes of a killed run removed, the command line logged)."""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path
from typing import Any, TypedDict

import yaml

from drill_env.cliargs import positive_int


def previous_config(out_dir: Path, resume: bool) -> dict[str, Any]:
    """config.yml of the run being resumed ({} for a new run); refuses to start a new run over an old one."""
    cfg = out_dir / "config.yml"
    if not resume:
        if cfg.exists():
            raise ValueError(
                f"{out_dir} already holds a run; pass --resume to continue it or choose another --out"
            )
        return {}
    return (yaml.safe_load(cfg.read_text()) or {}) if cfg.is_file() else {}


def prepare_folder(out_dir: Path, command: str | None, module: str) -> None:
    """Create ``out_dir``, remove the temporaries a killed run left (never under a final name) and append the
    command line (``command``, or this process's ``python -m <module> …``) to ``command.txt``."""
    from drill_env.atomicio import remove_stale_temporaries
    from drill_env.cli import make_output_dir

    make_output_dir(out_dir)
    for p in remove_stale_temporaries(out_dir, recursive=True):  # left by a killed run: never a final name
        print(f"removed {p}: a partial write of an interrupted run", file=sys.stderr)
    cmd = command if command is not None else shlex.join([sys.executable, "-m", module, *sys.argv[1:]])
    with (out_dir / "command.txt").open("a") as fh:  # a log for people, appended
        fh.write(cmd + "\n")


def add_schedule_arguments(p: argparse.ArgumentParser, unit: str, eval_freq_note: str = "",
                           episodes_note: str = "") -> None:  # fmt: skip
    """The checkpoint and evaluation schedule both trainers take: ``--checkpoint-freq``, ``--keep-checkpoints``,
    ``--eval-freq``, ``--eval-episodes``, ``--eval-seed`` (``unit``: what the frequencies count; the notes end
    their help lines); :func:`schedule_keywords` passes them on."""
    p.add_argument("--checkpoint-freq", type=int, default=100_000, help=f"{unit} between checkpoints")
    p.add_argument(
        "--keep-checkpoints", type=positive_int, default=3, help="newest checkpoints kept (default 3)"
    )
    p.add_argument(
        "--eval-freq", type=int, default=100_000, help=f"{unit} between evaluations{eval_freq_note}"
    )
    p.add_argument(
        "--eval-episodes", type=positive_int, default=8, help=f"held-out evaluation episodes{episodes_note}"
    )
    p.add_argument("--eval-seed", type=int, default=10_000, help="first held-out evaluation seed")


class Schedule(TypedDict):
    """The trainers' keywords of the options of :func:`add_schedule_arguments`."""

    checkpoint_freq: int
    keep_checkpoints: int
    eval_freq: int
    n_eval_episodes: int
    eval_seed: int


def schedule_keywords(args: argparse.Namespace) -> Schedule:
    """The :class:`Schedule` keywords of the parsed options of :func:`add_schedule_arguments`."""
    return {
        "checkpoint_freq": args.checkpoint_freq,
        "keep_checkpoints": args.keep_checkpoints,
        "eval_freq": args.eval_freq,
        "n_eval_episodes": args.eval_episodes,
        "eval_seed": args.eval_seed,
    }
