"""The benchmark's two model options that :func:`training.train.train` does not offer itself.

* ``recurrent_ppo`` — sb3-contrib's RecurrentPPO (an LSTM policy: the observation is the estimator's state, not
  the formation, so memory can help), hyperparameters in ``training/hyperparams/recurrent_ppo.yml``;
* frame stacking — SB3's ``VecFrameStack`` of the last K observations under the VecNormalize statistics.

:func:`train_variant` runs :func:`training.train.train` unchanged (run folder, checkpoints, EvalCallback,
resume) with two substitutions for the duration of the call: the algorithm class (RecurrentPPO for
``recurrent_ppo``) and the vector env factory (wrapped in ``VecFrameStack``). :func:`variant_spec` loads such a
model for :func:`training.evaluate.evaluate`: the LSTM state goes through the harness's ``state`` /
``episode_start`` and :class:`FrameStackAgent` stacks raw observations the way ``VecFrameStack`` did.
"""

from __future__ import annotations

import contextlib
import pickle
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from agents.sb3_agent import SB3Agent, stats_path_for
from agents.sb3_agent import algo_class as sb3_algo_class
from drill_env.cliargs import missing_extra_message


def variant_class(algo: str) -> Any:
    if algo == "recurrent_ppo":
        try:
            from sb3_contrib import RecurrentPPO
        except ImportError as exc:  # pragma: no cover - sb3-contrib is in the train extra
            raise ValueError(f"recurrent_ppo {missing_extra_message('sb3_contrib')}") from exc
        return RecurrentPPO
    return sb3_algo_class(algo)


@contextlib.contextmanager
def _substitutions(algo: str, frame_stack: int) -> Iterator[None]:
    """``training.train`` sees ``algo`` as a known algorithm, builds it with :func:`variant_class` and gets
    frame-stacked vector envs, inside the ``with`` block only."""
    import agents.sb3_agent as sb3_agent
    import training.train as train_mod
    import training.vec_env as vec_env

    saved = (train_mod.ALGOS, sb3_agent.algo_class, vec_env.make_vec_env)
    base_make = vec_env.make_vec_env

    def make_stacked(*args: Any, **kwargs: Any) -> Any:
        from stable_baselines3.common.vec_env import VecFrameStack

        venv = base_make(*args, **kwargs)
        return VecFrameStack(venv, frame_stack) if frame_stack > 1 else venv

    try:
        if algo not in train_mod.ALGOS:
            train_mod.ALGOS = (*train_mod.ALGOS, algo)
        sb3_agent.algo_class = variant_class
        vec_env.make_vec_env = make_stacked
        yield
    finally:
        train_mod.ALGOS, sb3_agent.algo_class, vec_env.make_vec_env = saved


def train_variant(algo: str, env_id: str, *, frame_stack: int = 1, **kwargs: Any) -> Any:
    """:func:`training.train.train` for ``recurrent_ppo`` and/or ``frame_stack`` > 1 (module docstring)."""
    from training.train import train

    if frame_stack < 1:
        raise ValueError(f"frame_stack must be >= 1, got {frame_stack}")
    with _substitutions(algo, frame_stack):
        return train(algo, env_id, **kwargs)


class FrameStackAgent(SB3Agent):
    """An SB3 model trained on ``VecFrameStack(k)`` observations: keeps the last k raw observations per env
    (zeros before the first, as VecFrameStack does, and cleared where ``episode_start`` is True)."""

    def __init__(self, model: Any, vecnormalize: Any, k: int, label: str | None = None) -> None:
        super().__init__(model, vecnormalize, label)
        self.k = int(k)
        self.stack: np.ndarray | None = None

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, Any]:
        obs = np.asarray(observation, dtype=np.float32)
        single = obs.ndim == 1
        o = obs.reshape(-1, obs.shape[-1])
        n, d = o.shape
        if self.stack is None or self.stack.shape[0] != n:
            self.stack = np.zeros((n, self.k * d), dtype=np.float32)
        elif episode_start is not None:
            self.stack[np.broadcast_to(np.asarray(episode_start, dtype=bool).reshape(-1), (n,))] = 0.0
        self.stack = np.roll(self.stack, -d, axis=1)
        self.stack[:, -d:] = o
        action, state = super().predict(self.stack.copy(), state, episode_start, deterministic)
        return (action[0] if single else action), state


def variant_spec(label: str, path: str | Path, algo: str, frame_stack: int = 1) -> Any:
    """An :class:`training.evaluate.AgentSpec` for a model trained by :func:`train_variant`."""
    from training.evaluate import AgentSpec

    p = Path(path)

    def factory(cfg: Any) -> Any:
        model = variant_class(algo).load(p, device="cpu")
        vn = None
        sp = stats_path_for(p)
        if sp.is_file():
            with sp.open("rb") as fh:
                vn = pickle.load(fh)
        if frame_stack > 1:
            return FrameStackAgent(model, vn, frame_stack, label=label)
        return SB3Agent(model, vn, label=label)

    from training.evaluate import sb3_source

    return AgentSpec(label, factory, True, "", f"{algo} frame_stack={frame_stack} {sb3_source(p)}")
