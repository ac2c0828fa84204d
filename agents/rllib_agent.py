"""A trained RLlib policy (current API stack) behind the baselines' ``predict`` interface.

``RLlibAgent.load("runs/rllib_ppo_RopControl-v0_s0")`` (a run folder of :mod:`training.rllib`: its
``checkpoint/``) or ``RLlibAgent.load(path_to_algorithm_checkpoint)`` restores the RLModule from
``learner_group/learner/rl_module/<module>`` and the observation filter (RLlib's ``MeanStdFilter`` connector, when
the run used one) from ``env_runner/env_to_module_connector``, so ``predict`` takes raw env observations, (12,) or
(N, 12), and returns actions in the env's [-1, 1]² box. No Ray cluster is started: only the module and the
filter statistics are read.

RLlib checkpoints are pickles: loading one can run arbitrary code, so load only files you trust.
"""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from agents.base import Agent

MODULE_PATH = ("learner_group", "learner", "rl_module")


def checkpoint_dir(path: str | Path) -> Path:
    """The RLlib algorithm checkpoint at ``path``: the folder itself, or a run folder's ``checkpoint/``."""
    p = Path(path)
    for cand in (p, p / "checkpoint"):
        if (cand / "rllib_checkpoint.json").is_file():
            return cand
    raise FileNotFoundError(
        f"no RLlib checkpoint at {p} (no rllib_checkpoint.json there or in {p / 'checkpoint'})"
    )


def is_rllib_checkpoint(path: str | Path) -> bool:
    """Whether ``path`` is an RLlib algorithm checkpoint or a run folder holding one (no Ray import)."""
    try:
        checkpoint_dir(path)
    except FileNotFoundError:
        return False
    return True


def _obs_filter(ckpt: Path, observation_space: Any) -> Any:
    """The trained ``MeanStdFilter`` (frozen statistics) from the env-to-module connector state, or None."""
    conn = ckpt / "env_runner" / "env_to_module_connector"
    state = None
    if (conn / "MeanStdFilter" / "state.pkl").is_file():  # saved as its own component (Ray >= 2.40)
        with (conn / "MeanStdFilter" / "state.pkl").open("rb") as fh:
            state = pickle.load(fh)
    elif (conn / "state.pkl").is_file():  # or inside the pipeline's state
        with (conn / "state.pkl").open("rb") as fh:
            state = pickle.load(fh).get("MeanStdFilter")
    if not state:
        return None
    from ray.rllib.connectors.env_to_module import MeanStdFilter

    f = MeanStdFilter()
    f.input_observation_space = observation_space  # (the filtered Box has the raw one's shape)
    f.set_state(state)
    filters = f._filters
    assert filters is not None  # set_state made them
    return filters[None]  # the per-agent running-statistics filter (single agent)


class RLlibAgent(Agent):
    """An RLlib RLModule with its observation filter, exposing ``predict`` like :class:`agents.SB3Agent`.

    Attributes:
        module: the RLModule (torch).
        obs_filter: the frozen observation filter or ``None``.
    """

    name: ClassVar[str] = "rllib"
    reference: ClassVar[str] = "Ray RLlib (Liang et al. 2018, ICML; current API stack)"

    def __init__(self, module: Any, obs_filter: Any = None, label: str | None = None) -> None:
        self.module = module
        self.obs_filter = obs_filter
        self.label = label or "rllib"
        space = module.action_space
        self._low = np.asarray(space.low, dtype=np.float32)
        self._high = np.asarray(space.high, dtype=np.float32)
        self._dist_cls = module.get_inference_action_dist_cls()

    @classmethod
    def load(
        cls, path: str | Path, module_id: str = "default_policy", label: str | None = None
    ) -> RLlibAgent:
        """Load the policy of an RLlib algorithm checkpoint (or of a :mod:`training.rllib` run folder).

        Load only files you trust: the checkpoint's state files are unpickled.
        """
        from ray.rllib.core.rl_module.rl_module import RLModule

        ckpt = checkpoint_dir(path)
        mdir = ckpt.joinpath(*MODULE_PATH, module_id)
        if not mdir.is_dir():
            have = sorted(p.name for p in ckpt.joinpath(*MODULE_PATH).iterdir() if p.is_dir())
            raise FileNotFoundError(f"module {module_id!r} not in {ckpt}; modules there: {have}")
        module: Any = RLModule.from_checkpoint(mdir)
        module.eval()  # a torch module: inference mode
        return cls(module, _obs_filter(ckpt, module.observation_space), label=label or "rllib_ppo")

    def _act(
        self, observation: Any, state: Any, episode_start: Any, deterministic: bool
    ) -> tuple[np.ndarray, Any]:
        """Actions (2,) or (N, 2) in [-1, 1] for raw observations (12,) or (N, 12): the distribution's mode when
        ``deterministic`` (RLlib's greedy inference), else a sample."""
        import torch

        obs = np.asarray(observation, dtype=np.float32)
        single = obs.ndim == 1
        batch = obs[None] if single else obs
        if self.obs_filter is not None:
            batch = self.obs_filter(batch, update=False)
        with torch.no_grad():
            out = self.module.forward_inference({"obs": torch.as_tensor(np.asarray(batch, dtype=np.float32))})
            dist = self._dist_cls.from_logits(out["action_dist_inputs"])
            if deterministic:
                dist = dist.to_deterministic()
            act = dist.sample().cpu().numpy()
        act = np.clip(act.astype(np.float32), self._low, self._high)  # what the env does with an action
        return (act[0] if single else act), state

    def __repr__(self) -> str:
        return f"RLlibAgent({type(self.module).__name__}, filtered={self.obs_filter is not None})"
