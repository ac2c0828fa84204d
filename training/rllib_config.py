"""The RLlib side of :mod:`training.rllib`: the env creator the Ray workers run, the plain-id registration, the
drilling metrics callback and the ``AlgorithmConfig`` (PPO on the current API stack, the native vector env in every
env runner).

:func:`register_envs` registers every ``drill_env/…`` id as an RLlib env creator under its plain name (Ray keeps
creators in its cluster-wide registry, so every worker finds them); the creator (:func:`make_env`) imports
``drill_env`` on the worker, builds the native vector env with disjoint seeds per runner and one numba thread per
CPU the runner was given.
"""

from __future__ import annotations

import functools
import platform
from collections.abc import Sequence
from typing import Any

import numpy as np

ALGOS = ("PPO",)
DEFAULT_HP: dict[str, Any] = {
    # close to training/hyperparams/ppo.yml (SB3), in RLlib's names
    "gamma": 0.999,
    "lambda_": 0.98,
    "lr": 3e-4,
    "clip_param": 0.2,
    "num_epochs": 10,
    "minibatch_size": 2048,
    "entropy_coeff": 0.0,
    "vf_loss_coeff": 0.5,
    "grad_clip": 0.5,
    "rollout_fragment_length": 256,  # env runner setting; train batch = N x M x this unless given
    "fcnet_hiddens": [64, 64],  # model settings (DefaultModelConfig)
    "fcnet_activation": "tanh",
    "vf_share_layers": False,
}
ENV_RUNNER_KEYS = ("rollout_fragment_length",)
FAULT_TOLERANCE: dict[str, Any] = {
    # ``AlgorithmConfig.fault_tolerance``: an env runner that dies (its process killed, its node lost) is
    # restarted by Ray as an identical copy (same worker index, so the same seeds) and gets the current weights
    # and observation-filter statistics; the iteration in progress samples its batch from the others meanwhile,
    # so a run still reaches its total of env steps. Generous timeouts: a loaded machine starts actors slowly.
    "restart_failed_env_runners": True,
    "max_num_env_runner_restarts": 100,
    "delay_between_env_runner_restarts_s": 2.0,
    "num_consecutive_env_runner_failures_tolerance": 10,
    "env_runner_health_probe_timeout_s": 60.0,
    "env_runner_restore_timeout_s": 600.0,
}
SAMPLE_TIMEOUT_S = 600.0  # [s] a sample() call that takes longer counts as failed (RLlib's default 60 s)


# ---------------------------------------------------------------------- env creator (runs on the Ray workers)
def make_env(env_id: str, env_config: Any = None) -> Any:
    """RLlib env creator: imports ``drill_env`` (registers the ids on this worker) and builds the env.

    With ``num_envs`` in ``env_config`` (RLlib's vector entry point) it returns the native
    :class:`~drill_env.envs.DrillingVectorEnv`, whose ``reset(seed=s)`` is mapped to the disjoint seeds
    ``s·num_envs + j``, stepping on as many threads as the runner has CPUs (``num_cpus_per_env_runner``, default
    1; ``num_threads`` in the env options overrides); without, one ``gym.make`` env.
    """
    import gymnasium as gym

    import drill_env  # noqa: F401  (registers the ids in this process)

    kw = dict(env_config or {})
    n = kw.pop("num_envs", None)
    if n is None:
        return gym.make(env_id, **kw)
    kw.setdefault("num_threads", _assigned_cpus())
    return StridedSeeds(gym.make_vec(env_id, num_envs=int(n), vectorization_mode="vector_entry_point", **kw))


def _assigned_cpus() -> int | None:
    """The CPUs Ray gave this worker (the batch simulator's threads), None outside a Ray worker (all cores)."""
    try:
        import ray

        if not ray.is_initialized():
            return None
        ctx = ray.get_runtime_context()
        if ctx.worker.mode != ray.WORKER_MODE:
            return None
        cpus = ctx.get_assigned_resources().get("CPU")
    except Exception:  # no Ray, or an API change: the simulator's default
        return None
    return max(1, int(cpus)) if cpus else None


def _strided_seeds_class() -> type:
    import gymnasium as gym

    class _StridedSeeds(gym.vector.VectorWrapper):
        """``reset(seed=s)`` with an int ``s`` seeds env j with ``s·num_envs + j`` (disjoint across runners)."""

        def reset(self, *, seed: Any = None, options: Any = None) -> Any:
            if isinstance(seed, (int, np.integer)):
                seed = [int(seed) * self.num_envs + j for j in range(self.num_envs)]
            return self.env.reset(seed=seed, options=options)

    return _StridedSeeds


def StridedSeeds(env: Any) -> Any:  # a class made on first use (gymnasium imported lazily)
    global _STRIDED
    if _STRIDED is None:
        _STRIDED = _strided_seeds_class()
    return _STRIDED(env)


_STRIDED: type | None = None


def register_envs(env_ids: Sequence[str] | None = None) -> tuple[str, ...]:
    """Register ``env_ids`` (default: every ``drill_env`` id) as RLlib env creators under their plain names."""
    from ray.tune.registry import register_env

    import drill_env

    ids = tuple(env_ids) if env_ids is not None else drill_env.ENV_IDS
    for env_id in ids:
        register_env(env_id, functools.partial(make_env, env_id))
    return ids


def on_episode_end(*, episode: Any, metrics_logger: Any = None, **kwargs: Any) -> None:
    """RLlib callback: the episode's mean true / estimated ROP [m/h] and stick-slip time fraction (SSI > 0.5)."""
    if metrics_logger is None:
        return
    infos = [i for i in episode.get_infos() if isinstance(i, dict) and "rop_true_m_per_h" in i]
    if not infos:
        return
    for key, tag in (("rop_true_m_per_h", "ep_rop_true_m_per_h"), ("rop_est_m_per_h", "ep_rop_est_m_per_h")):
        metrics_logger.log_value(f"drilling/{tag}", float(np.mean([float(i[key]) for i in infos])))
    ssi = np.mean([float(i["stick_slip_index"]) > 0.5 for i in infos])
    metrics_logger.log_value("drilling/ep_stick_slip_fraction", float(ssi))


# ---------------------------------------------------------------------- config
def build_config(
    algo: str,
    env_id: str,
    *,
    num_env_runners: int = 2,
    num_envs_per_env_runner: int = 16,
    seed: int = 0,
    env_kwargs: dict[str, Any] | None = None,
    hp: dict[str, Any] | None = None,
    obs_filter: bool = True,
    fault_tolerance: dict[str, Any] | None = None,
) -> Any:
    """The RLlib ``AlgorithmConfig`` of a run (PPO on the current API stack), with
    :data:`FAULT_TOLERANCE` (updated by ``fault_tolerance``): failed env runners are restarted."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

    if algo.upper() not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    if num_env_runners < 0:
        raise ValueError(f"num_env_runners must be >= 0, got {num_env_runners}")
    if num_envs_per_env_runner < 1:
        raise ValueError(f"num_envs_per_env_runner must be >= 1, got {num_envs_per_env_runner}")
    register_envs([env_id])
    merged = {**DEFAULT_HP, **(hp or {})}
    model_fields = set(DefaultModelConfig.__dataclass_fields__)
    model = {k: v for k, v in merged.items() if k in model_fields}
    runner = {k: v for k, v in merged.items() if k in ENV_RUNNER_KEYS}
    train = {k: v for k, v in merged.items() if k not in model_fields and k not in ENV_RUNNER_KEYS}
    per_iter = max(num_env_runners, 1) * num_envs_per_env_runner * int(runner["rollout_fragment_length"])
    train.setdefault("train_batch_size_per_learner", per_iter)
    train["minibatch_size"] = min(int(train["minibatch_size"]), int(train["train_batch_size_per_learner"]))
    connector = None
    if obs_filter:
        from ray.rllib.connectors.env_to_module import MeanStdFilter

        def connector(env: Any = None, spaces: Any = None, device: Any = None) -> Any:
            return MeanStdFilter()

    cfg = (
        PPOConfig()
        # the action box is already [-1, 1] and the env clips to it (counted in info): RLlib's per-env
        # unsquash / clip connector would only cost time (~10 % of sampling)
        .environment(env_id, env_config=dict(env_kwargs or {}), normalize_actions=False, clip_actions=False)
        .env_runners(
            num_env_runners=num_env_runners,
            num_envs_per_env_runner=num_envs_per_env_runner,
            gym_env_vectorize_mode="vector_entry_point",
            env_to_module_connector=connector,
            sample_timeout_s=SAMPLE_TIMEOUT_S,
            **runner,
        )
        .fault_tolerance(**{**FAULT_TOLERANCE, **(fault_tolerance or {})})
        .training(**train)
        .rl_module(model_config=DefaultModelConfig(**model))
        .callbacks(on_episode_end=on_episode_end)
        .debugging(seed=seed)
    )
    return cfg


def versions() -> dict[str, str]:
    import gymnasium
    import ray
    import torch

    import drill_env

    return {
        "python": platform.python_version(),
        "drill_env": str(drill_env.__version__),
        "ray": str(ray.__version__),
        "torch": str(torch.__version__),
        "gymnasium": str(gymnasium.__version__),
        "numpy": str(np.__version__),
    }
