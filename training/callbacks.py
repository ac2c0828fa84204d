"""Training callbacks: atomic checkpoints (+ VecNormalize, replay buffer), loading the newest checkpoint that loads
(falling back past damaged ones), best-model saving, drilling metrics in TensorBoard, a tqdm progress bar that
needs no ``rich``, and a graceful stop on SIGINT / SIGTERM."""

from __future__ import annotations

import re
import signal
import threading
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from drill_env.atomicio import atomic_path, write_json, write_text

T = TypeVar("T")

CHECKPOINT_RE = re.compile(r"^model_(\d+)\.zip$")
COMPANION_RE = re.compile(r"^(model|vecnormalize|replay_buffer)_(\d+)\.(zip|pkl)$")


# ---------------------------------------------------------------------- atomic files
def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (:func:`drill_env.atomicio.write_text`)."""
    write_text(path, text)


def atomic_save_model(model: Any, path: str | Path) -> Path:
    """``model.save`` into a temporary file beside ``path``, fsynced, then ``os.replace``
    (:func:`drill_env.atomicio.atomic_path`)."""
    with atomic_path(path) as tmp:
        model.save(tmp)
    return Path(path)


def atomic_save_pickle_obj(save: Any, path: str | Path) -> Path:
    """Call ``save(tmp_path)`` (``VecNormalize.save``, ``model.save_replay_buffer``), then ``os.replace``."""
    with atomic_path(path) as tmp:
        save(tmp)
    return Path(path)


# ---------------------------------------------------------------------- checkpoints
def save_checkpoint(model: Any, directory: str | Path, keep: int = 3) -> dict[str, Any]:
    """Save ``model_<steps>.zip`` (+ ``vecnormalize_<steps>.pkl``, + ``replay_buffer_<steps>.pkl`` for off-policy
    models) atomically, then point ``latest.json`` at them; older checkpoints beyond ``keep`` are removed (only
    after the new one is complete, so a kill at any moment leaves at least one whole checkpoint)."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    steps = int(model.num_timesteps)
    entry: dict[str, Any] = {"timesteps": steps, "model": f"model_{steps}.zip"}
    vn = model.get_vec_normalize_env()
    if vn is not None:
        entry["vecnormalize"] = f"vecnormalize_{steps}.pkl"
        atomic_save_pickle_obj(vn.save, d / entry["vecnormalize"])
    if getattr(model, "replay_buffer", None) is not None:
        entry["replay_buffer"] = f"replay_buffer_{steps}.pkl"
        atomic_save_pickle_obj(model.save_replay_buffer, d / entry["replay_buffer"])
    atomic_save_model(model, d / entry["model"])  # last: a model file means its companions are there
    write_json(d / "latest.json", entry)
    if keep > 0:
        kept = set(sorted(checkpoint_steps(d))[-keep:])
        for p in d.iterdir():  # older checkpoints, and companions a failed save left without their model
            m = COMPANION_RE.match(p.name)
            if m and int(m.group(2)) not in kept:
                p.unlink(missing_ok=True)
    return entry


def checkpoint_steps(directory: str | Path) -> list[int]:
    d = Path(directory)
    if not d.is_dir():
        return []
    return sorted(int(m.group(1)) for p in d.iterdir() if (m := CHECKPOINT_RE.match(p.name)))


class CheckpointError(ValueError):
    """``--resume`` found checkpoints but none of them loads; the message names each and why (one line)."""


def checkpoint_entry(directory: str | Path, steps: int) -> dict[str, Any]:
    """The files of checkpoint ``steps`` that exist (absolute paths; ``timesteps`` an int)."""
    d = Path(directory)
    entry: dict[str, Any] = {"timesteps": steps, "model": str(d / f"model_{steps}.zip")}
    for key, name in (
        ("vecnormalize", f"vecnormalize_{steps}.pkl"),
        ("replay_buffer", f"replay_buffer_{steps}.pkl"),
    ):
        if (d / name).is_file():
            entry[key] = str(d / name)
    return entry


def check_zip(path: str | Path, members: tuple[str, ...] = ("data", "policy.pth")) -> None:
    """Raise ``ValueError`` naming the problem unless ``path`` is a whole SB3 model zip: its central directory
    readable, the ``members`` SB3 writes there (a cut-off file can still parse as a zip: the torch archives
    inside it are zips too, and the reader then finds theirs), every member's CRC right."""
    try:
        with zipfile.ZipFile(path) as zf:
            names = set(zf.namelist())
            missing = [m for m in members if m not in names]
            bad = None if missing else zf.testzip()
    except zipfile.BadZipFile as exc:
        raise ValueError(f"not a whole zip file ({exc}); truncated or damaged") from None
    except OSError as exc:
        raise ValueError(f"cannot read it ({exc.strerror or exc})") from None
    if missing:
        raise ValueError(f"not a whole zip file (no {', '.join(missing)} member); truncated or damaged")
    if bad is not None:
        raise ValueError(f"member {bad} fails its CRC check; damaged")


def _reason(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    first = text[0] if text else ""
    return first if isinstance(exc, ValueError) and first else f"{type(exc).__name__}: {first}"


def load_newest(
    directory: str | Path, load: Callable[[dict[str, Any]], T], *, what: str = "checkpoint"
) -> tuple[T | None, dict[str, Any] | None, list[str]]:
    """Try the checkpoints in ``directory`` newest first with ``load(entry)`` (which loads and validates,
    raising on any problem); returns ``(loaded, entry, skipped)``, ``skipped`` naming each newer checkpoint that
    did not load and why. ``(None, None, [])`` when there is no checkpoint at all.

    Raises:
        CheckpointError: there are checkpoints but none loads.
    """
    d = Path(directory)
    skipped: list[str] = []
    for steps in reversed(checkpoint_steps(d)):
        entry = checkpoint_entry(d, steps)
        try:
            return load(entry), entry, skipped
        except Exception as exc:  # any failure to load means: try the previous one
            skipped.append(f"{Path(entry['model']).name}: {_reason(exc)}")
    if skipped:
        raise CheckpointError(f"none of the {len(skipped)} {what}s in {d} loads: " + "; ".join(skipped))
    return None, None, []


def latest_checkpoint(directory: str | Path) -> dict[str, Any] | None:
    """The newest checkpoint whose model file is a whole zip (paths absolute), None when none is. For loading
    with validation of every file, :func:`load_newest`."""
    d = Path(directory)
    for s in reversed(checkpoint_steps(d)):
        try:
            check_zip(d / f"model_{s}.zip")
        except ValueError:
            continue
        return checkpoint_entry(d, s)
    return None


class CheckpointCallback(BaseCallback):
    """Atomic checkpoint every ``save_freq`` timesteps (counted over all envs), see :func:`save_checkpoint`."""

    def __init__(self, save_freq: int, directory: str | Path, keep: int = 3, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.save_freq = int(save_freq)
        self.directory = Path(directory)
        self.keep = keep
        self._last = 0

    def _on_training_start(self) -> None:
        self._last = self.num_timesteps

    def _on_step(self) -> bool:
        if self.save_freq > 0 and self.num_timesteps - self._last >= self.save_freq:
            save_checkpoint(self.model, self.directory, self.keep)
            self._last = self.num_timesteps
            if self.verbose:
                print(f"checkpoint at {self.num_timesteps} timesteps")
        return True


class SaveBestCallback(BaseCallback):
    """``callback_on_new_best`` of an ``EvalCallback``: ``best_model.zip`` + ``best_vecnormalize.pkl``, atomic."""

    def __init__(self, directory: str | Path) -> None:
        super().__init__(0)
        self.directory = Path(directory)

    def _on_step(self) -> bool:
        self.directory.mkdir(parents=True, exist_ok=True)
        atomic_save_model(self.model, self.directory / "best_model.zip")
        vn = self.model.get_vec_normalize_env()
        if vn is not None:
            atomic_save_pickle_obj(vn.save, self.directory / "best_vecnormalize.pkl")
        return True


# ---------------------------------------------------------------------- metrics and progress
class DrillingMetricsCallback(BaseCallback):
    """Per-episode drilling metrics from ``info`` into the SB3 logger (TensorBoard): mean true and estimated ROP
    over the episode [m/h], stick-slip time fraction (SSI > 0.5) and torque-limit steps."""

    KEYS = ("rop_true_m_per_h", "rop_est_m_per_h")

    def _on_training_start(self) -> None:
        n = self.training_env.num_envs
        self._sum = np.zeros((n, 4))
        self._steps = np.zeros(n)

    def _on_step(self) -> bool:
        infos = self.locals.get("infos")
        dones = self.locals.get("dones")
        if not infos or "rop_true_m_per_h" not in infos[0]:
            return True
        v = np.array(
            [
                [
                    i["rop_true_m_per_h"],
                    i["rop_est_m_per_h"],
                    i["stick_slip_index"] > 0.5,
                    i["torque_over_limit"],
                ]
                for i in infos
            ],
            dtype=np.float64,
        )
        self._sum += v
        self._steps += 1
        if dones is not None and np.any(dones):
            for i in np.flatnonzero(dones):
                n = max(self._steps[i], 1.0)
                self.logger.record_mean("drilling/ep_rop_true_m_per_h", self._sum[i, 0] / n)
                self.logger.record_mean("drilling/ep_rop_est_m_per_h", self._sum[i, 1] / n)
                self.logger.record_mean("drilling/ep_stick_slip_fraction", self._sum[i, 2] / n)
                self.logger.record_mean("drilling/ep_torque_over_limit_steps", self._sum[i, 3])
                self.logger.record_mean("drilling/ep_length_s", n)
                self._sum[i] = 0.0
                self._steps[i] = 0.0
        return True


class TqdmProgressCallback(BaseCallback):
    """A progress bar over the run's timesteps with plain ``tqdm`` (SB3's ``progress_bar=True`` needs ``rich``)."""

    def __init__(self, total_timesteps: int) -> None:
        super().__init__(0)
        self.total = int(total_timesteps)
        self.bar: Any = None

    def _on_training_start(self) -> None:
        from tqdm.auto import tqdm

        self.bar = tqdm(total=self.total, initial=self.num_timesteps, unit="step", dynamic_ncols=True)

    def _on_step(self) -> bool:
        if self.bar is not None:
            self.bar.update(self.num_timesteps - self.bar.n)
        return True

    def _on_training_end(self) -> None:
        if self.bar is not None:
            self.bar.update(self.num_timesteps - self.bar.n)
            self.bar.close()


class GracefulStop(BaseCallback):
    """Stop ``learn`` cleanly at the next step after SIGINT or SIGTERM (a second SIGINT interrupts at once), so
    the caller can save a final checkpoint. Handlers are installed only from the main thread and restored on
    :meth:`restore`."""

    def __init__(self) -> None:
        super().__init__(0)
        self.requested: str | None = None
        self._old: dict[int, Any] = {}

    def install(self) -> GracefulStop:
        if threading.current_thread() is not threading.main_thread():
            return self
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._handler)
        return self

    def _handler(self, signum: int, frame: Any) -> None:
        if self.requested is not None and signum == signal.SIGINT:
            self.restore()
            raise KeyboardInterrupt
        self.requested = signal.Signals(signum).name

    def restore(self) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old.clear()

    def _on_step(self) -> bool:
        return self.requested is None
