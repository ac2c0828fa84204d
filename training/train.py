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

Every model / statistics file is written to a temporary file and ``os.replace``d, so a killed run never leaves a
corrupt one. ``--resume`` continues from the newest checkpoint (losing at most one checkpoint interval) up to the
same total ``--timesteps``; the episodes in progress at the checkpoint are restarted (fresh env seeds
``seed + 7919·k`` for the k-th resume, recorded in config.yml).

Seeds: training env i gets ``seed + i``, SB3 / torch get ``seed``; evaluation envs get ``eval_seed + j`` and are
re-seeded identically at every evaluation (a fixed held-out set).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import shlex
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from drill_env.cliargs import positive_int, seed
from training import zoo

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
    """Train (or resume) one run; see the module docstring. Returns the model and where it was saved."""
    import torch
    from stable_baselines3.common.callbacks import CallbackList, EvalCallback
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.sb3_agent import algo_class
    from drill_env.cli import make_output_dir
    from training.callbacks import (
        CheckpointCallback,
        DrillingMetricsCallback,
        GracefulStop,
        SaveBestCallback,
        TqdmProgressCallback,
        atomic_save_model,
        atomic_save_pickle_obj,
        atomic_write_text,
        latest_checkpoint,
        save_checkpoint,
    )
    from training.vec_env import make_vec_env

    algo = algo.lower()
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    t0 = time.perf_counter()
    out_dir = Path(out) if out is not None else default_out(algo, env_id, seed)
    ckpt_dir, eval_dir, tb_dir = out_dir / "checkpoints", out_dir / "eval", out_dir / "tb"
    ckpt = latest_checkpoint(ckpt_dir) if resume else None
    if not resume and (out_dir / "config.yml").exists():
        raise ValueError(
            f"{out_dir} already holds a run; pass --resume to continue it or choose another --out"
        )
    prev_cfg: dict[str, Any] = {}
    if resume and (out_dir / "config.yml").is_file():
        prev_cfg = yaml.safe_load((out_dir / "config.yml").read_text()) or {}

    hp_path = zoo.hyperparams_file(algo, hyperparams)
    raw = zoo.load_hyperparams(algo, env_id, hp_path)
    raw.update(overrides or {})
    if n_envs is not None:
        raw["n_envs"] = int(n_envs)
    if timesteps is not None:
        raw["n_timesteps"] = int(timesteps)
    res = zoo.resolve(raw)
    total = res["n_timesteps"]
    n = res["n_envs"]
    if torch_threads is not None:
        torch.set_num_threads(int(torch_threads))

    resumes = list(prev_cfg.get("resumes", []))
    k = len(resumes) + 1 if ckpt is not None else 0
    env_seed = seed + RESUME_SEED_STRIDE * k
    eval_seeds = [eval_seed + j for j in range(n_eval_episodes)]
    make_output_dir(out_dir)
    cmd = (
        command
        if command is not None
        else shlex.join([sys.executable, "-m", "training.train", *sys.argv[1:]])
    )
    with (out_dir / "command.txt").open("a") as fh:
        fh.write(cmd + "\n")

    venv = make_vec_env(env_id, n, seed=env_seed, env_kwargs=env_kwargs)
    eval_env = make_vec_env(env_id, n_eval_episodes, seed=eval_seed, env_kwargs=env_kwargs, fixed_seeds=True)
    norm = res["normalize"]
    if norm is not None:
        norm_kw = {"gamma": res["algo_kwargs"].get("gamma", 0.99), **norm}
        if ckpt is not None and "vecnormalize" in ckpt:
            venv = VecNormalize.load(ckpt["vecnormalize"], venv)
            venv.training = True
        else:
            venv = VecNormalize(venv, **norm_kw)
        eval_env = VecNormalize(
            eval_env, training=False, norm_obs=norm_kw.get("norm_obs", True), norm_reward=False
        )

    cls = algo_class(algo)
    set_random_seed(seed)
    if ckpt is not None:
        model = cls.load(ckpt["model"], env=venv, device=device, tensorboard_log=str(tb_dir))
        if "replay_buffer" in ckpt and hasattr(model, "load_replay_buffer"):
            model.load_replay_buffer(ckpt["replay_buffer"])
        model.set_random_seed(env_seed)
        resumes.append({"from_timesteps": int(ckpt["timesteps"]), "env_seed": env_seed, "time": time.ctime()})
    else:
        if resume:
            print(f"no checkpoint in {ckpt_dir}: starting a new run", file=sys.stderr)
        model = cls(
            res["policy"], venv, seed=seed, device=device, tensorboard_log=str(tb_dir), verbose=verbose,
            **res["algo_kwargs"],
        )  # fmt: skip

    config = {
        "algo": algo,
        "env_id": env_id,
        "env_kwargs": env_kwargs or {},
        "seed": seed,
        "train_env_seeds": f"{seed}..{seed + n - 1} (+{RESUME_SEED_STRIDE}*k on the k-th resume)",
        "eval_seeds": eval_seeds,
        "total_timesteps": total,
        "checkpoint_freq": checkpoint_freq,
        "eval_freq": eval_freq,
        "hyperparams_file": str(hp_path),
        "hyperparams": raw,
        "resolved": zoo.describe(res),
        "device": device,
        "torch_threads": torch.get_num_threads(),
        "cpu_count": os.cpu_count(),
        "versions": _versions(),
        "created": prev_cfg.get("created", time.ctime()),
        "resumes": resumes,
    }
    atomic_write_text(out_dir / "config.yml", yaml.safe_dump(zoo.describe(config), sort_keys=False))

    remaining = max(total - int(model.num_timesteps), 0)
    planned = planned_timesteps(algo, int(model.num_timesteps), total, n, res["algo_kwargs"])
    note = rounding_note(algo, total, planned, n, res["algo_kwargs"])
    if note:
        print(note, file=sys.stderr)
    stop = GracefulStop().install()
    callbacks: list[Any] = [
        CheckpointCallback(checkpoint_freq, ckpt_dir, keep=keep_checkpoints),
        DrillingMetricsCallback(),
        EvalCallback(
            eval_env,
            n_eval_episodes=n_eval_episodes,
            eval_freq=max(eval_freq // n, 1),
            log_path=str(eval_dir),
            best_model_save_path=None,
            callback_on_new_best=SaveBestCallback(eval_dir),
            deterministic=True,
            warn=False,
            verbose=verbose,
        ),
        stop,
        *extra_callbacks,
    ]
    use_rich = progress and rich_available()
    if progress and not use_rich:
        callbacks.append(TqdmProgressCallback(total))
    try:
        if remaining > 0:
            model.learn(
                total_timesteps=remaining, callback=CallbackList(callbacks), tb_log_name=algo.upper(),
                reset_num_timesteps=ckpt is None, progress_bar=use_rich,
            )  # fmt: skip
    finally:
        stop.restore()
    save_checkpoint(model, ckpt_dir, keep=keep_checkpoints)
    model_path = atomic_save_model(model, out_dir / "model.zip")
    vn = model.get_vec_normalize_env()
    vn_path = atomic_save_pickle_obj(vn.save, out_dir / "vecnormalize.pkl") if vn is not None else None
    seconds = time.perf_counter() - t0
    evaluated = (eval_dir / "evaluations.npz").is_file()
    if not evaluated:
        eval_dir.mkdir(parents=True, exist_ok=True)
        msg = (
            f"No evaluation ran: --eval-freq {eval_freq} is more than the {int(model.num_timesteps)} timesteps of "
            f"this run. The final model is {model_path}"
            + (f" (observation statistics {vn_path})" if vn_path is not None else "")
            + "; there is no best_model.zip.\n"
        )
        atomic_write_text(eval_dir / "NO_EVALUATION.txt", msg)
        print(msg.strip(), file=sys.stderr)
    summary = {
        "timesteps": int(model.num_timesteps),
        "target_timesteps": total,
        "rounding": note or None,
        "evaluated": evaluated,
        "seconds_this_invocation": round(seconds, 1),
        "interrupted": stop.requested,
        "finished": stop.requested is None and int(model.num_timesteps) >= total,
    }
    atomic_write_text(out_dir / "summary.json", json.dumps(summary, indent=2))
    venv.close()
    eval_env.close()
    return TrainResult(model, out_dir, model_path, vn_path, int(model.num_timesteps), seconds, stop.requested)


# ---------------------------------------------------------------------- command line
def add_arguments(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.add_argument(
        "--algo", required=True, choices=ALGOS, help="algorithm (those with a file in training/hyperparams/)"
    )
    p.add_argument("--env", default="drill_env/RopControl-v0", help="registered env id")
    p.add_argument("--seed", type=seed, default=0, help="SB3 / torch seed; training env i gets seed + i")
    p.add_argument(
        "--timesteps",
        "-n",
        type=int,
        default=None,
        help="total timesteps (default: the YAML's n_timesteps); PPO rounds up to whole rollouts "
        "(n_steps x n_envs) and says so",
    )
    p.add_argument("--out", default=None, help="run folder (default runs/<algo>_<env>_s<seed>)")
    p.add_argument("--resume", action="store_true", help="continue from the newest checkpoint in --out")
    p.add_argument(
        "--hyperparams", default=None, help="zoo-format YAML file or folder (default: the package's)"
    )
    p.add_argument(
        "--hp", nargs="*", default=None, metavar="KEY=VALUE", help="hyperparameter overrides (YAML)"
    )
    p.add_argument(
        "--n-envs",
        type=positive_int,
        default=None,
        help="parallel training envs (default: the YAML's n_envs)",
    )
    p.add_argument(
        "--env-kwargs",
        nargs="*",
        default=None,
        metavar="KEY=VALUE",
        help="env options (YAML values), e.g. observation=measured; unknown options are refused",
    )
    p.add_argument("--checkpoint-freq", type=int, default=100_000, help="timesteps between checkpoints")
    p.add_argument(
        "--keep-checkpoints", type=positive_int, default=3, help="newest checkpoints kept (default 3)"
    )
    p.add_argument("--eval-freq", type=int, default=100_000, help="timesteps between evaluations")
    p.add_argument(
        "--eval-episodes", type=positive_int, default=8, help="held-out evaluation episodes (one env each)"
    )
    p.add_argument("--eval-seed", type=int, default=10_000, help="first held-out evaluation seed")
    p.add_argument("--device", default="cpu", help="torch device: cpu (default), cuda, cuda:1, mps …")
    p.add_argument(
        "--threads",
        type=positive_int,
        default=1,
        help="torch threads (1: more contend on 2 cores, 40x slower)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--verbose", type=int, default=0, help="SB3 verbosity: 0 (default), 1 or 2")
    return p


def command_line(args: argparse.Namespace, prog: str = "python -m training.train") -> str:
    """The canonical command line of parsed ``args`` (options that differ from their defaults), for command.txt."""
    parts = shlex.split(prog)
    for action in add_arguments(argparse.ArgumentParser(add_help=False))._actions:
        val = getattr(args, action.dest, action.default)
        if val == action.default or val is None:
            continue
        opt = max(action.option_strings, key=len)
        if isinstance(action, argparse._StoreTrueAction):
            parts.append(opt)
        elif isinstance(val, list):
            parts += [opt, *map(str, val)]
        else:
            parts += [opt, str(val)]
    return shlex.join(parts)


def run_from_args(args: argparse.Namespace, command: str | None = None) -> int:
    r = train(
        args.algo, args.env, seed=args.seed, timesteps=args.timesteps, out=args.out, hyperparams=args.hyperparams,
        overrides=_parse_kv(args.hp, "--hp"), n_envs=args.n_envs, env_kwargs=_parse_kv(args.env_kwargs, "--env-kwargs"),
        resume=args.resume, checkpoint_freq=args.checkpoint_freq, keep_checkpoints=args.keep_checkpoints,
        eval_freq=args.eval_freq, n_eval_episodes=args.eval_episodes, eval_seed=args.eval_seed,
        progress=not args.no_progress, device=args.device, torch_threads=args.threads, verbose=args.verbose,
        command=command if command is not None else command_line(args),
    )  # fmt: skip
    state = f"interrupted by {r.interrupted}" if r.interrupted else "done"
    print(
        f"{args.algo} on {args.env}: {r.timesteps} timesteps in {r.seconds:.0f} s ({state}); model {r.model_path}"
    )
    return 130 if r.interrupted else 0


def main(argv: Sequence[str] | None = None) -> int:
    p = add_arguments(
        argparse.ArgumentParser(prog="python -m training.train", description=__doc__.split("\n")[0])
    )
    args = p.parse_args(argv)
    try:
        return run_from_args(args)
    except (ValueError, FileNotFoundError) as exc:
        print(f"python -m training.train: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
