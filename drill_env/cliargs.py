"""argparse types shared by every ``drill-env`` command and ``python -m training.*``: a bad value is refused up front
with a one-line message naming the option and the allowed range (argparse prints ``error: argument --seed: …``).

    p.add_argument("--seed", type=seed, default=0)
    p.add_argument("--seeds", type=positive_int, default=16)
    p.add_argument("--workers", type=positive_int, default=None)

and :func:`missing_extra_message` is the one line shown when an optional extra is not installed.
"""

from __future__ import annotations

import argparse
from pathlib import Path

SEED_MAX = (
    2**32 - 1
)  # numpy's SeedSequence accepts any non-negative int; gymnasium's reset seeds are < 2**32 here

# top-level module -> the extra that brings it
EXTRA_OF = {
    "stable_baselines3": "train",
    "sb3_contrib": "train",
    "torch": "train",
    "tensorboard": "train",
    "rich": "train",
    "rliable": "train",
    "lasio": "logs",
    "pint": "logs",
    "defusedxml": "logs",
    "ray": "ray",
    "minari": "offline",
    "h5py": "offline",
    "jax": "offline",
    "moviepy": "video",
    "rl_zoo3": "zoo",
    "sklearn": "ml",
    "mkdocs": "docs",
    "starlette": "console",
    "uvicorn": "console",
    "websockets": "console",
}


def _int(text: str, what: str) -> int:
    try:
        return int(text, 10)
    except (TypeError, ValueError):
        raise argparse.ArgumentTypeError(f"{what} must be an integer, got {text!r}") from None


def seed(text: str) -> int:
    """A reset or training seed: an integer in [0, 2**32 − 1]."""
    v = _int(text, "a seed")
    if not 0 <= v <= SEED_MAX:
        raise argparse.ArgumentTypeError(f"a seed must be an integer in [0, {SEED_MAX}], got {v}")
    return v


def positive_int(text: str) -> int:
    """An integer ≥ 1 (a count: seeds, episodes, workers, grid points)."""
    v = _int(text, "a count")
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {v}")
    return v


def non_negative_int(text: str) -> int:
    """An integer ≥ 0."""
    v = _int(text, "a count")
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {v}")
    return v


def positive_float(text: str) -> float:
    """A finite number > 0 (a duration, a rate)."""
    try:
        v = float(text)
    except (TypeError, ValueError):
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not (v > 0.0 and v < float("inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return v


def install_hint(extra: str) -> str:
    """How to install an extra from a clone of the repository (the package is not on PyPI)."""
    torch = (
        " (install PyTorch's CPU build first: uv pip install torch --index-url https://download.pytorch.org/whl/cpu)"
        if extra in ("train", "ray", "zoo")
        else ""
    )
    return f'uv pip install -e ".[{extra}]" (or, with pip in your venv: pip install -e ".[{extra}]"){torch}'


def missing_extra_message(module: str) -> str | None:
    """One line for a ModuleNotFoundError of an optional extra's module, or None for any other module."""
    top = (module or "").split(".")[0]
    extra = EXTRA_OF.get(top)
    if extra is None:
        return None
    return f"needs {top}, part of the `{extra}` extra: {install_hint(extra)}"


class OutputDirError(ValueError):
    """The output folder cannot be created (one line: which folder and why)."""


def comma_list(text: str | None) -> list[str] | None:
    """The names of a comma-separated option (``--observers ukf, kf_tuned``), stripped, empty ones dropped;
    ``None`` (the option not given) stays ``None``."""
    if text is None:
        return None
    return [s for s in (p.strip() for p in text.split(",")) if s]


def make_output_dir(out: str | Path, option: str = "--out") -> Path:
    """Create the output folder ``out`` (and its parents), or raise :class:`OutputDirError` saying why in one line.

    Every command that writes files calls this before any work, so a bad ``--out`` costs nothing and prints
    ``drill-env <cmd>: error: --out x: cannot create the output folder: <reason>`` instead of a traceback.
    """
    p = Path(out).expanduser()
    try:
        p.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise OutputDirError(
            f"{option} {out}: cannot create the output folder: a file of that name exists"
        ) from None
    except NotADirectoryError:
        parent = next((q for q in p.parents if q.exists() and not q.is_dir()), p.parent)
        raise OutputDirError(f"{option} {out}: cannot create the output folder: {parent} is a file") from None
    except PermissionError:
        raise OutputDirError(f"{option} {out}: cannot create the output folder: permission denied") from None
    except OSError as exc:
        why = exc.strerror or str(exc)
        if exc.errno == 2:  # ENOENT on a path that cannot hold folders, e.g. /proc/x
            why = f"{p.parent} does not accept new folders ({why})"
        raise OutputDirError(f"{option} {out}: cannot create the output folder: {why}") from None
    if not p.is_dir():
        raise OutputDirError(
            f"{option} {out}: cannot create the output folder: it exists and is not a folder"
        )
    return p
