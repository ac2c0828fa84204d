"""Train an SB3 agent on a drilling env: ``python -m training.train --algo ppo --env drill_env/RopControl-v0``.

Hyperparameters come from the zoo-format ``training/hyperparams/<algo>.yml`` (:mod:`training.zoo`), overridable
with ``--hp key=value`` (values read as YAML). A run folder (``--out``, default ``runs/<algo>_<env>_s<seed>``)
holds::

    config.yml            resolved hyperparameters, env id and kwargs, seeds, package versions, resumes
    command.txt           every command line that wrote to this folder
    tb/                   TensorBoard logs (SB3 scalars + drilling/ep_* metrics)
    checkpoints/          model_<steps>.zip, vecnormalize_<steps>.pkl (+ replay_buffer_<steps>.pkl), latest.json
    eval/                 evaluations.npz (EvalCallback), best_model.zip, best_vecnormalize.pkl
    model.zip             the final model, vecnormalize.pkl its observation statistics

Every file a later step reads (model, statistics, replay buffer, ``latest.json``, config.yml, summary.json) is
written through :mod:`drill_env.atomicio` (a temporary file in the same folder, fsynced, then ``os.replace``d), so
a killed run or a full disk never leaves a partial file under a final name; a full disk stops the command with one
line naming the file (rc 2). ``--resume`` continues from the newest checkpoint that loads and validates (losing at
most one checkpoint interval), naming each newer one it skipped and why (stderr and config.yml's ``resumes``), up
to the same total ``--timesteps``; it fails with a message naming every checkpoint only when none loads. The
episodes in progress at the checkpoint are restarted (fresh env seeds ``seed + 7919·k`` for the k-th resume,
recorded in config.yml).

Seeds: training env i gets ``seed + i``, SB3 / torch get ``seed``; evaluation envs get ``eval_seed + j`` and are
re-seeded identically at every evaluation (a fixed held-out set).
"""

from __future__ import annotations

import importlib.util
import os
import platform
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from drill_env.atomicio import write_json, write_text
from training import zoo
from training.run_folder import prepare_folder, previous_config
from training.train_cli import add_arguments, command_line, main, run_from_args  # re-exported

__all__ = [
    "ALGOS", "ON_POLICY_DEFAULT_N_STEPS", "RESUME_SEED_STRIDE", "TrainResult", "add_arguments", "command_line",
    "default_out", "load_resume_checkpoint", "main", "planned_timesteps", "rich_available", "rounding_note",
    "run_from_args", "train",
]  # fmt: skip

ALGOS = tuple(a for a in ("ppo", "sac", "td3", "a2c") if (zoo.HYPERPARAMS_DIR / f"{a}.yml").is_file())
"""Algorithms offered by ``--algo``: those with a shipped hyperparameter file (``training/hyperparams/<algo>.yml``)."""
RESUME_SEED_STRIDE = 7919
ON_POLICY_DEFAULT_N_STEPS = {"ppo": 2048, "a2c": 5}  # SB3's defaults


def planned_timesteps(algo: str, done: int, total: int, n_envs: int, algo_kwargs: dict[str, Any]) -> int:
    """Where SB3 will stop when asked for ``total`` timesteps with ``done`` already run.

    On-policy algorithms (PPO, A2C) collect whole rollouts of ``n_steps × n_envs`` steps before checking the
    total, so the run ends at the next multiple of the rollout; off-policy ones (SAC, TD3) step all envs at once
    and stop at the next multiple of ``n_envs``.
    """
    remaining = max(total - done, 0)
    if algo in ON_POLICY_DEFAULT_N_STEPS:
        chunk = int(algo_kwargs.get("n_steps", ON_POLICY_DEFAULT_N_STEPS[algo])) * n_envs
    else:
        chunk = _train_freq_steps(algo_kwargs) * n_envs
    return done + -(-remaining // chunk) * chunk


def _train_freq_steps(algo_kwargs: dict[str, Any]) -> int:
    """Env steps per collection of an off-policy algorithm (``train_freq`` k or (k, "step"); episodes: 1)."""
    tf = algo_kwargs.get("train_freq", 1)
    if isinstance(tf, (list, tuple)):
        return int(tf[0]) if len(tf) == 2 and str(tf[1]) == "step" else 1
    return int(tf)


def rounding_note(algo: str, asked: int, planned: int, n_envs: int, algo_kwargs: dict[str, Any]) -> str:
    """One line saying how ``asked`` timesteps became ``planned`` (empty when they agree)."""
    if planned == asked:
        return ""
    if algo in ON_POLICY_DEFAULT_N_STEPS:
        k = int(algo_kwargs.get("n_steps", ON_POLICY_DEFAULT_N_STEPS[algo]))
        why = f"{algo.upper()} collects whole rollouts of n_steps {k} x {n_envs} envs = {k * n_envs} steps"
        fix = f"ask for a multiple of {k * n_envs}, or set --hp n_steps=… / --n-envs …"
    else:
        k = _train_freq_steps(algo_kwargs)
        why = f"{algo.upper()} steps all {n_envs} envs at once" + (
            f", {k} steps per collection" if k > 1 else ""
        )
        fix = f"ask for a multiple of {k * n_envs}"
    return f"timesteps: asked for {asked}, will run {planned} ({why}; {fix})"


@dataclass
class TrainResult:
    model: Any
    out: Path
    model_path: Path
    vecnormalize_path: Path | None
    timesteps: int
    seconds: float
    interrupted: str | None


def _parse_kv(items: Sequence[str] | None, what: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items or ():
        if "=" not in item:
            raise ValueError(f"{what} must be key=value, got {item!r}")
        k, v = item.split("=", 1)
        out[k.strip()] = yaml.safe_load(v)
    return out


def default_out(algo: str, env_id: str, seed: int) -> Path:
    name = env_id.split("/")[-1].replace(":", "_")
    return Path("runs") / f"{algo}_{name}_s{seed}"


def rich_available() -> bool:
    return importlib.util.find_spec("rich") is not None and importlib.util.find_spec("tqdm") is not None


def _versions() -> dict[str, str]:
    import gymnasium
    import numpy
    import stable_baselines3
    import torch

    import drill_env

    return {
        "python": platform.python_version(),
        "drill_env": drill_env.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "gymnasium": gymnasium.__version__,
        "numpy": numpy.__version__,
    }


def train(
    algo: str,
    env_id: str = "drill_env/RopControl-v0",
    *,
    seed: int = 0,
    timesteps: int | None = None,
    out: str | Path | None = None,
    hyperparams: str | Path | None = None,
    overrides: dict[str, Any] | None = None,
    n_envs: int | None = None,
    env_kwargs: dict[str, Any] | None = None,
    resume: bool = False,
    checkpoint_freq: int = 100_000,
    keep_checkpoints: int = 3,
    eval_freq: int = 100_000,
    n_eval_episodes: int = 8,
    eval_seed: int = 10_000,
    progress: bool = True,
    device: str = "cpu",
    torch_threads: int | None = 1,
    verbose: int = 0,
    command: str | None = None,
    extra_callbacks: Sequence[Any] = (),
) -> TrainResult:
    """Train (or resume) one run; see the module docstring. Returns the model and where it was saved.

    With ``resume`` the newest checkpoint that loads and validates is used (:func:`load_resume_checkpoint`); the
    damaged ones skipped are named on stderr and in config.yml. Raises
    :class:`~training.callbacks.CheckpointError` when there are checkpoints but none loads, and
    :class:`~drill_env.atomicio.AtomicWriteError` (one line, naming the file) when a write fails (full disk).
    """
    import torch
    from stable_baselines3.common.utils import set_random_seed

    algo = algo.lower()
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    t0 = time.perf_counter()
    out_dir = Path(out) if out is not None else default_out(algo, env_id, seed)
    prev_cfg = previous_config(out_dir, resume)
    hp_path = zoo.hyperparams_file(algo, hyperparams)
    raw = zoo.load_hyperparams(algo, env_id, hp_path)
    raw.update(overrides or {})
    if n_envs is not None:
        raw["n_envs"] = int(n_envs)
    if timesteps is not None:
        raw["n_timesteps"] = int(timesteps)
    res = zoo.resolve(raw)
    if torch_threads is not None:
        torch.set_num_threads(int(torch_threads))
    prepare_folder(out_dir, command, "training.train")
    run = _Run(algo, env_id, out_dir, res, env_kwargs, seed, eval_seed, n_eval_episodes, device, verbose)
    resumes = list(prev_cfg.get("resumes", []))
    set_random_seed(seed)
    model, venv, eval_env, ckpt, skipped = run.build(resume, k=len(resumes) + 1)
    if ckpt is not None:
        resumes.append({"from_timesteps": int(ckpt["timesteps"]), "env_seed": run.env_seed, "time": time.ctime(),
                        **({"skipped": skipped} if skipped else {})})  # fmt: skip
    config = _config(run, raw, hp_path, checkpoint_freq, eval_freq, prev_cfg, resumes)
    write_text(out_dir / "config.yml", yaml.safe_dump(zoo.describe(config), sort_keys=False))
    stop, note = _learn(run, model, eval_env, ckpt is None, checkpoint_freq, keep_checkpoints, eval_freq,
                        progress, extra_callbacks)  # fmt: skip
    model_path, vn_path = _save_final(model, out_dir, keep_checkpoints)
    seconds = time.perf_counter() - t0
    evaluated = _note_if_not_evaluated(out_dir / "eval", eval_freq, model, model_path, vn_path)
    summary = {
        "timesteps": int(model.num_timesteps),
        "target_timesteps": res["n_timesteps"],
        "rounding": note or None,
        "evaluated": evaluated,
        "seconds_this_invocation": round(seconds, 1),
        "interrupted": stop.requested,
        "finished": stop.requested is None and int(model.num_timesteps) >= res["n_timesteps"],
    }
    write_json(out_dir / "summary.json", summary)
    venv.close()
    eval_env.close()
    return TrainResult(model, out_dir, model_path, vn_path, int(model.num_timesteps), seconds, stop.requested)


def _config(
    run: _Run, raw: dict[str, Any], hp_path: Path, checkpoint_freq: int, eval_freq: int, prev_cfg: dict[str, Any],
    resumes: list[Any],
) -> dict[str, Any]:  # fmt: skip
    """config.yml of a run: settings, hyperparameters (as given and resolved), seeds, versions, resumes."""
    import torch

    res, seed = run.res, run.seed
    return {
        "algo": run.algo, "env_id": run.env_id, "env_kwargs": run.env_kwargs or {}, "seed": seed,
        "train_env_seeds": f"{seed}..{seed + res['n_envs'] - 1} (+{RESUME_SEED_STRIDE}*k on the k-th resume)",
        "eval_seeds": run.eval_seeds, "total_timesteps": res["n_timesteps"], "checkpoint_freq": checkpoint_freq,
        "eval_freq": eval_freq, "hyperparams_file": str(hp_path), "hyperparams": raw, "resolved": zoo.describe(res),
        "device": run.device, "torch_threads": torch.get_num_threads(), "cpu_count": os.cpu_count(),
        "versions": _versions(), "created": prev_cfg.get("created", time.ctime()), "resumes": resumes,
    }  # fmt: skip


@dataclass
class _Run:
    """The settings one invocation of :func:`train` builds its envs and model from."""

    algo: str
    env_id: str
    out_dir: Path
    res: dict[str, Any]
    env_kwargs: dict[str, Any] | None
    seed: int
    eval_seed: int
    n_eval_episodes: int
    device: str
    verbose: int
    env_seed: int = 0

    @property
    def eval_seeds(self) -> list[int]:
        return [self.eval_seed + j for j in range(self.n_eval_episodes)]

    @property
    def norm_kw(self) -> dict[str, Any] | None:
        norm = self.res["normalize"]
        return None if norm is None else {"gamma": self.res["algo_kwargs"].get("gamma", 0.99), **norm}

    def build(self, resume: bool, k: int) -> tuple[Any, Any, Any, dict[str, Any] | None, list[str]]:
        """(model, training env, evaluation env, checkpoint entry or None, skipped checkpoints): a new model, or
        with ``resume`` the newest checkpoint that loads (env seeds ``seed + 7919·k`` then)."""
        from stable_baselines3.common.vec_env import VecNormalize

        from agents.sb3_agent import algo_class  # looked up here: training.benchmark_models substitutes it
        from training.vec_env import make_vec_env

        cls = algo_class(self.algo)
        tb = str(self.out_dir / "tb")
        eval_env = make_vec_env(self.env_id, self.n_eval_episodes, seed=self.eval_seed, env_kwargs=self.env_kwargs,
                                fixed_seeds=True)  # fmt: skip
        norm_kw = self.norm_kw
        if norm_kw is not None:
            eval_env = VecNormalize(
                eval_env, training=False, norm_obs=norm_kw.get("norm_obs", True), norm_reward=False
            )
        if resume:
            self.env_seed = self.seed + RESUME_SEED_STRIDE * k
            venv = make_vec_env(
                self.env_id, self.res["n_envs"], seed=self.env_seed, env_kwargs=self.env_kwargs
            )
            loaded, entry, skipped = load_resume_checkpoint(
                self.out_dir / "checkpoints", cls, venv, normalize=norm_kw is not None, device=self.device,
                tensorboard_log=tb,
            )  # fmt: skip
            if loaded is not None and entry is not None:
                model, env = loaded
                model.set_random_seed(self.env_seed)
                return model, env, eval_env, entry, skipped
            print(f"no checkpoint in {self.out_dir / 'checkpoints'}: starting a new run", file=sys.stderr)
            venv.close()
        self.env_seed = self.seed
        venv = make_vec_env(self.env_id, self.res["n_envs"], seed=self.seed, env_kwargs=self.env_kwargs)
        if norm_kw is not None:
            venv = VecNormalize(venv, **norm_kw)
        model = cls(self.res["policy"], venv, seed=self.seed, device=self.device, tensorboard_log=tb,
                    verbose=self.verbose, **self.res["algo_kwargs"])  # fmt: skip
        return model, venv, eval_env, None, []


def load_resume_checkpoint(
    directory: str | Path, cls: Any, venv: Any, *, normalize: bool, device: str = "cpu", **load_kw: Any
) -> tuple[tuple[Any, Any] | None, dict[str, Any] | None, list[str]]:
    """The newest checkpoint of ``directory`` that loads and validates, as ``((model, env), entry, skipped)``.

    A checkpoint is valid when its model zip is whole (every CRC checked), loads with ``cls.load``, holds as
    many timesteps as its name says, and its companions load: ``vecnormalize_<steps>.pkl`` when the run
    normalises (its observation shape that of ``venv``), ``replay_buffer_<steps>.pkl`` for off-policy models.
    ``skipped`` names each newer one that did not, and why; printed to stderr here.

    Raises:
        training.callbacks.CheckpointError: checkpoints exist but none loads (the message names each).
    """
    from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
    from stable_baselines3.common.vec_env import VecNormalize

    from training.callbacks import check_zip, load_newest

    def load(entry: dict[str, Any]) -> tuple[Any, Any]:
        check_zip(entry["model"])
        env = venv
        if normalize:
            if "vecnormalize" not in entry:
                raise ValueError(f"its vecnormalize_{entry['timesteps']}.pkl is missing")
            env = VecNormalize.load(entry["vecnormalize"], venv)
            env.training = True
        model = cls.load(entry["model"], env=env, device=device, **load_kw)
        if int(model.num_timesteps) != int(entry["timesteps"]):
            raise ValueError(
                f"it holds {model.num_timesteps} timesteps, not the {entry['timesteps']} of its name"
            )
        if isinstance(model, OffPolicyAlgorithm):
            if "replay_buffer" not in entry:
                raise ValueError(f"its replay_buffer_{entry['timesteps']}.pkl is missing")
            model.load_replay_buffer(entry["replay_buffer"])
        return model, env

    loaded, entry, skipped = load_newest(directory, load)
    for note in skipped:
        print(f"resume: skipped {note}", file=sys.stderr)
    if entry is not None and skipped:
        print(
            f"resume: continuing from {Path(entry['model']).name} ({entry['timesteps']} timesteps)",
            file=sys.stderr,
        )
    return loaded, entry, skipped


def _learn(
    run: _Run, model: Any, eval_env: Any, fresh: bool, checkpoint_freq: int, keep_checkpoints: int, eval_freq: int,
    progress: bool, extra_callbacks: Sequence[Any],
) -> tuple[Any, str]:  # fmt: skip
    """``model.learn`` up to the total with the run's callbacks; returns the graceful-stop callback and the
    rounding note."""
    from stable_baselines3.common.callbacks import CallbackList, EvalCallback

    from training.callbacks import (
        CheckpointCallback,
        DrillingMetricsCallback,
        GracefulStop,
        SaveBestCallback,
        TqdmProgressCallback,
    )

    total, n, algo_kwargs = run.res["n_timesteps"], run.res["n_envs"], run.res["algo_kwargs"]
    done = int(model.num_timesteps)
    note = rounding_note(
        run.algo, total, planned_timesteps(run.algo, done, total, n, algo_kwargs), n, algo_kwargs
    )
    if note:
        print(note, file=sys.stderr)
    eval_dir = run.out_dir / "eval"
    stop = GracefulStop().install()
    callbacks: list[Any] = [
        CheckpointCallback(checkpoint_freq, run.out_dir / "checkpoints", keep=keep_checkpoints),
        DrillingMetricsCallback(),
        EvalCallback(
            eval_env,
            n_eval_episodes=run.n_eval_episodes,
            eval_freq=max(eval_freq // n, 1),
            log_path=str(eval_dir),
            best_model_save_path=None,
            callback_on_new_best=SaveBestCallback(eval_dir),
            deterministic=True,
            warn=False,
            verbose=run.verbose,
        ),
        stop,
        *extra_callbacks,
    ]
    use_rich = progress and rich_available()
    if progress and not use_rich:
        callbacks.append(TqdmProgressCallback(total))
    try:
        if total > done:
            model.learn(
                total_timesteps=total - done, callback=CallbackList(callbacks), tb_log_name=run.algo.upper(),
                reset_num_timesteps=fresh, progress_bar=use_rich,
            )  # fmt: skip
    finally:
        stop.restore()
    return stop, note


def _save_final(model: Any, out_dir: Path, keep_checkpoints: int) -> tuple[Path, Path | None]:
    from training.callbacks import atomic_save_model, atomic_save_pickle_obj, save_checkpoint

    save_checkpoint(model, out_dir / "checkpoints", keep=keep_checkpoints)
    vn = model.get_vec_normalize_env()
    vn_path = atomic_save_pickle_obj(vn.save, out_dir / "vecnormalize.pkl") if vn is not None else None
    return atomic_save_model(model, out_dir / "model.zip"), vn_path  # the model last: it marks the run done


def _note_if_not_evaluated(
    eval_dir: Path, eval_freq: int, model: Any, model_path: Path, vn_path: Path | None
) -> bool:
    if (eval_dir / "evaluations.npz").is_file():
        return True
    eval_dir.mkdir(parents=True, exist_ok=True)
    msg = (
        f"No evaluation ran: --eval-freq {eval_freq} is more than the {int(model.num_timesteps)} timesteps of "
        f"this run. The final model is {model_path}"
        + (f" (observation statistics {vn_path})" if vn_path is not None else "")
        + "; there is no best_model.zip.\n"
    )
    write_text(eval_dir / "NO_EVALUATION.txt", msg)
    print(msg.strip(), file=sys.stderr)
    return False


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
