"""A trained Stable-Baselines3 model behind the baselines' ``predict`` interface, with its VecNormalize statistics.

``SB3Agent.load("runs/ppo/model.zip")`` finds the algorithm (``algo=`` or the run folder's ``config.yml`` or the
policy class stored in the zip) and the observation-normalisation statistics saved beside the model by
``training.train`` (``model.zip`` ↔ ``vecnormalize.pkl``, ``model_<steps>.zip`` ↔ ``vecnormalize_<steps>.pkl``,
``best_model.zip`` ↔ ``best_vecnormalize.pkl``), so ``predict`` takes raw env observations.

The statistics file is a pickle (as SB3 writes it), and SB3's zip holds pickled objects too: loading either can
run arbitrary code, so load only files you trust. ``SB3Agent.load(path, vecnormalize=False)`` skips the
statistics file (the policy then gets raw observations, right only for a model trained without normalisation).
"""

from __future__ import annotations

import json
import pickle
import zipfile
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from agents.base import Agent

ALGOS = ("ppo", "sac", "td3", "a2c", "ddpg")


def algo_class(algo: str) -> Any:
    """The SB3 class for an algorithm name (``ppo``, ``sac``, ``td3``, ``a2c``, ``ddpg``)."""
    import stable_baselines3 as sb3

    key = algo.lower()
    if key not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    return getattr(sb3, key.upper())


def stats_path_for(model_path: str | Path) -> Path:
    """The VecNormalize statistics file that ``training.train`` writes next to ``model_path``."""
    p = Path(model_path)
    stem = p.name[:-4] if p.name.endswith(".zip") else p.name
    return p.with_name(stem.replace("model", "vecnormalize") + ".pkl")


def infer_algo(model_path: str | Path) -> str:
    """The algorithm of a saved model: from the run folder's ``config.yml`` (key ``algo``) if there is one, else
    from the module of the policy class stored in the zip (``stable_baselines3.<algo>.policies``; the shared
    actor-critic policy is taken as PPO)."""
    p = Path(model_path)
    for cfg in (p.parent / "config.yml", p.parent.parent / "config.yml"):
        if cfg.is_file():
            import yaml

            data = yaml.safe_load(cfg.read_text())
            if isinstance(data, dict) and str(data.get("algo", "")).lower() in ALGOS:
                return str(data["algo"]).lower()
    with zipfile.ZipFile(p) as zf:
        data = json.loads(zf.read("data"))
    module = str(data.get("policy_class", {}).get("__module__", ""))
    for algo in ALGOS:
        if f".{algo}." in module:
            return algo
    return "ppo"


class SB3Agent(Agent):
    """A trained SB3 policy with observation normalisation, exposing ``predict`` like the baselines.

    Attributes:
        model: the SB3 model.
        obs_rms: the saved VecNormalize object (statistics only, not stepping an env) or ``None``.
    """

    name: ClassVar[str] = "sb3"
    reference: ClassVar[str] = "Stable-Baselines3 (Raffin et al. 2021, JMLR 22(268))"

    def __init__(self, model: Any, vecnormalize: Any = None, label: str | None = None) -> None:
        self.model = model
        self.vecnormalize = vecnormalize
        if vecnormalize is not None:
            vecnormalize.training = False
        self.label = label or type(model).__name__.lower()

    @classmethod
    def load(
        cls,
        path: str | Path,
        algo: str | None = None,
        vecnormalize: str | Path | bool | None = None,
        device: str = "cpu",
        label: str | None = None,
    ) -> SB3Agent:
        """Load a model zip (or a run folder: its ``model.zip``).

        Load only files you trust: the statistics file is unpickled, and SB3 unpickles parts of the zip, so a
        crafted file can run arbitrary code. Pass ``vecnormalize=False`` to skip the statistics file.

        Args:
            path: ``.zip`` file or run folder.
            algo: ``ppo`` / ``sac`` / ``td3`` …; inferred when None (:func:`infer_algo`).
            vecnormalize: statistics file; None / True: the one beside the model if present
                (:func:`stats_path_for`); False: none (raw observations to the policy).
            device: torch device.
            label: display name (default: the algorithm).
        """
        p = Path(path)
        if p.is_dir():
            p = p / "model.zip"
        if not p.is_file():
            raise FileNotFoundError(f"no SB3 model at {p}")
        algo = algo or infer_algo(p)
        model = algo_class(algo).load(p, device=device)
        vn = None
        if vecnormalize is not False:
            sp = stats_path_for(p) if vecnormalize is None or vecnormalize is True else Path(vecnormalize)
            if sp.is_file():
                with sp.open("rb") as fh:
                    vn = pickle.load(fh)
            elif vecnormalize not in (None, True):
                raise FileNotFoundError(f"no VecNormalize statistics at {sp}")
        return cls(model, vn, label=label or algo)

    def normalize(self, observation: np.ndarray) -> np.ndarray:
        """Raw env observations → what the policy was trained on."""
        obs = np.asarray(observation, dtype=np.float32)
        if self.vecnormalize is None:
            return obs
        return self.vecnormalize.normalize_obs(obs).astype(np.float32)

    def _act(
        self, observation: Any, state: Any, episode_start: Any, deterministic: bool
    ) -> tuple[np.ndarray, Any]:
        """SB3's ``predict`` on normalised observations (12,) or (N, 12)."""
        return self.model.predict(
            self.normalize(observation), state=state, episode_start=episode_start, deterministic=deterministic
        )

    def __repr__(self) -> str:
        return f"SB3Agent({type(self.model).__name__}, normalized={self.vecnormalize is not None})"
