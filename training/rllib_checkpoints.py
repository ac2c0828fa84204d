"""The checkpoints of a :mod:`training.rllib` run: ``checkpoints/ckpt_<steps>/`` folders written whole (a
temporary folder renamed when complete), ``latest.json``, and the restore of the newest one that restores.
Every name here is also importable from :mod:`training.rllib`."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

from drill_env.atomicio import atomic_dir, write_json

CKPT_PREFIX = "ckpt_"


def _ckpt_steps(p: Path) -> int | None:
    name = p.name
    if not name.startswith(CKPT_PREFIX) or not name[len(CKPT_PREFIX) :].isdigit():
        return None
    return int(name[len(CKPT_PREFIX) :])


def checkpoint_folders(directory: Path) -> list[Path]:
    """The ``ckpt_<steps>`` folders of ``directory``, oldest first (temporaries of an interrupted save are never
    under that name: :func:`save_checkpoint` writes them whole, then renames)."""
    if not directory.is_dir():
        return []
    found = [p for p in directory.iterdir() if p.is_dir() and _ckpt_steps(p) is not None]
    return sorted(found, key=lambda p: _ckpt_steps(p) or 0)


def save_checkpoint(algo: Any, directory: Path, steps: int, keep: int = 3) -> Path:
    """``algo.save_to_path`` into a temporary folder renamed to ``ckpt_<steps>`` when complete
    (:func:`drill_env.atomicio.atomic_dir`); ``latest.json`` points at it; older checkpoints beyond ``keep`` are
    removed. A checkpoint of the same steps already there is kept (the algorithm has not changed since)."""
    directory.mkdir(parents=True, exist_ok=True)
    final = directory / f"{CKPT_PREFIX}{steps:012d}"
    if not (final / "rllib_checkpoint.json").is_file():
        with atomic_dir(final) as tmp:
            algo.save_to_path(str(tmp.resolve()))
    write_json(directory / "latest.json", {"timesteps": steps, "path": final.name})
    if keep > 0:
        for old in checkpoint_folders(directory)[:-keep]:
            shutil.rmtree(old, ignore_errors=True)
    return final


def latest_checkpoint(directory: Path) -> Path | None:
    """The newest checkpoint folder with its ``rllib_checkpoint.json`` (for loading with validation, see
    :func:`restore_newest`)."""
    done = [p for p in checkpoint_folders(directory) if (p / "rllib_checkpoint.json").is_file()]
    return done[-1] if done else None


def restore_newest(build: Any, directory: Path) -> tuple[Any, Path | None, int, list[str]]:
    """Build an algorithm with ``build()`` and restore the newest checkpoint of ``directory`` that restores:
    returns ``(algo, checkpoint or None, its env steps, skipped)``, ``skipped`` naming each newer checkpoint that
    did not restore and why (an algorithm whose restore failed is stopped and a fresh one built). No checkpoint
    at all: a fresh algorithm, ``(algo, None, 0, [])``.

    Raises:
        training.callbacks.CheckpointError: checkpoints exist but none restores (the message names each).
    """
    from training.callbacks import CheckpointError

    algo = build()
    skipped: list[str] = []
    for ckpt in reversed(checkpoint_folders(directory)):
        try:
            meta = json.loads((ckpt / "rllib_checkpoint.json").read_text())
            if not isinstance(meta, dict):
                raise ValueError("rllib_checkpoint.json is not a mapping")
            algo.restore_from_path(str(ckpt.resolve()))
            return algo, ckpt, int(_ckpt_steps(ckpt) or 0), skipped
        except Exception as exc:  # any failure to restore means: try the previous one on a fresh algorithm
            first = (str(exc).strip().splitlines() or [""])[0]
            skipped.append(f"{ckpt.name}: {type(exc).__name__}: {first}"[:300])
            algo.stop()
            algo = build()
    if skipped:
        algo.stop()
        raise CheckpointError(
            f"none of the {len(skipped)} checkpoints in {directory} restores: " + "; ".join(skipped)
        )
    return algo, None, 0, []


def copy_dir(src: Path, dst: Path) -> None:
    """Copy the folder ``src`` to ``dst`` whole (written beside it, then renamed; the old ``dst`` replaced)."""
    with atomic_dir(dst) as tmp:
        shutil.copytree(src, tmp, dirs_exist_ok=True)
