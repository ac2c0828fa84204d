"""Train with Ray RLlib (current API stack): ``python -m training.rllib --algo PPO --env drill_env/RopControl-v0``.

``--num-env-runners N`` Ray actors sample in parallel (one CPU each), each stepping the project's native vector env
of ``--num-envs-per-env-runner M`` drilling strings (``gym_env_vectorize_mode="vector_entry_point"``: one batch
simulator per runner, not M Python envs); the learner runs in this process. ``--address ADDR`` joins a running Ray
cluster (``ray start --head`` / ``ray start --address``) instead of starting a local one.

The plain env ids work inside the env runners: :func:`register_envs` registers every ``drill_env/…`` id as an RLlib
env creator (stored in Ray's cluster-wide registry, so every worker finds it; the creator imports ``drill_env``
on the worker). In your own script, either call it before ``PPOConfig().environment("drill_env/RopControl-v0")``,
or start Ray with :func:`drill_env.parallel.connect_ray` (its workers import ``drill_env`` at start, so the plain
id resolves through Gymnasium even without a registered creator).

The run folder (``--out``, default ``runs/rllib_<algo>_<env>_s<seed>``) mirrors :mod:`training.train`::

    config.yml            settings, RLlib hyperparameters, env id and kwargs, seeds, package versions, resumes
    command.txt           every command line that wrote to this folder
    tb/                   TensorBoard scalars (RLlib's results + drilling/ep_* episode metrics)
    checkpoints/          ckpt_<steps>/ (RLlib algorithm checkpoints) and latest.json
    eval/                 evaluations.csv (held-out seeds, training.evaluate's harness), best_checkpoint/
    checkpoint/           the final algorithm checkpoint (``agents.RLlibAgent.load(out)`` reads it)
    summary.json          timesteps, seconds, finished / interrupted

Checkpoints are written to a temporary folder and renamed, so a killed run never leaves a half-written one;
``--resume`` restores the newest and continues to the given total ``--timesteps`` with the settings of
config.yml (RLlib keeps its step counters in the checkpoint; env options that are Python objects are stored by
repr, so pass the same ``env_kwargs`` to :func:`train` to resume such a run). Seeds: RLlib seeds runner w with ``seed + w``; its vector env gets ``(seed + w)·M + j`` for
env j, so no two runners step the same scenario sequence.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import shlex
import shutil
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from drill_env.cliargs import positive_int, seed
from training.rllib_config import (  # re-exported: the public names of this module
    ALGOS,
    DEFAULT_HP,
    build_config,
    make_env,
    on_episode_end,
    register_envs,
    versions,
)

__all__ = [
    "ALGOS",
    "DEFAULT_HP",
    "build_config",
    "main",
    "make_env",
    "on_episode_end",
    "register_envs",
    "train",
    "versions",
]


def init_ray(address: str | None = None, num_cpus: int | None = None) -> None:
    """Connect to ``address`` (a running cluster, ``auto`` or ``ray://host:10001``) or start a local Ray."""
    from drill_env.parallel import LOCAL, connect_ray

    connect_ray(address or LOCAL, num_cpus=num_cpus)  # workers import drill_env at start (setup hook)


# ---------------------------------------------------------------------- checkpoints
def save_checkpoint(algo: Any, directory: Path, steps: int, keep: int = 3) -> Path:
    """``algo.save_to_path`` into ``ckpt_<steps>.tmp``, renamed to ``ckpt_<steps>``; ``latest.json`` points at it;
    older checkpoints beyond ``keep`` are removed."""
    directory.mkdir(parents=True, exist_ok=True)
    final = directory / f"ckpt_{steps:012d}"
    tmp = directory / f"ckpt_{steps:012d}.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    algo.save_to_path(str(tmp.resolve()))
    shutil.rmtree(final, ignore_errors=True)
    os.replace(tmp, final)
    _write(directory / "latest.json", json.dumps({"timesteps": steps, "path": final.name}, indent=2))
    if keep > 0:
        for old in sorted(p for p in directory.glob("ckpt_*") if not p.name.endswith(".tmp"))[:-keep]:
            shutil.rmtree(old, ignore_errors=True)
    return final


def latest_checkpoint(directory: Path) -> Path | None:
    """The newest complete checkpoint folder (``latest.json`` if its folder is there, else the newest)."""
    lj = directory / "latest.json"
    if lj.is_file():
        try:
            p = directory / json.loads(lj.read_text())["path"]
            if (p / "rllib_checkpoint.json").is_file():
                return p
        except (json.JSONDecodeError, KeyError):
            pass
    done = sorted(p for p in directory.glob("ckpt_*") if (p / "rllib_checkpoint.json").is_file())
    return done[-1] if done else None


def _write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _copy_dir(src: Path, dst: Path) -> None:
    tmp = dst.with_name(dst.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    shutil.copytree(src, tmp)
    shutil.rmtree(dst, ignore_errors=True)
    os.replace(tmp, dst)


def scalars(result: dict[str, Any], prefix: str = "") -> dict[str, float]:
    """The numeric leaves of an RLlib result dict as ``a/b/c`` tags (``config`` left out)."""
    out: dict[str, float] = {}
    for k, v in result.items():
        if k == "config":
            continue
        tag = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(scalars(v, tag + "/"))
        elif isinstance(v, (bool, np.bool_)):
            continue
        elif isinstance(v, (int, float, np.number)) and np.isfinite(v):
            out[tag] = float(v)
    return out


def _summary_writer(tb_dir: Path) -> Any:
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:  # tensorboard not installed: tensorboardX comes with ray[tune]
        from tensorboardX import SummaryWriter  # type: ignore[no-redef]
    return SummaryWriter(str(tb_dir))


def evaluate_checkpoint(
    checkpoint: Path, env_id: str, env_kwargs: dict[str, Any] | None, seeds: Sequence[int]
) -> dict[str, float]:
    """Score a checkpoint with :func:`training.evaluate.run_episodes` on held-out seeds (deterministic policy)."""
    from agents.rllib_agent import RLlibAgent
    from training.evaluate import run_episodes

    kw = dict(env_kwargs or {})
    observation = str(kw.pop("observation", "estimated"))
    res = run_episodes(RLlibAgent.load(checkpoint), env_id, seeds, observation, kw, record=False)
    per = res.per_episode
    return {
        "mean_return": float(np.mean(per["return"])),
        "std_return": float(np.std(per["return"])),
        "rop_true_m_per_h": float(np.mean(per["rop_true_m_per_h"])),
        "stick_slip_fraction": float(np.mean(per["stick_slip_fraction"])),
    }


def default_out(algo: str, env_id: str, seed: int) -> Path:
    return Path("runs") / f"rllib_{algo.lower()}_{env_id.split('/')[-1].replace(':', '_')}_s{seed}"


def train(
    algo: str = "PPO",
    env_id: str = "drill_env/RopControl-v0",
    *,
    num_env_runners: int = 2,
    num_envs_per_env_runner: int = 16,
    timesteps: int = 200_000,
    out: str | Path | None = None,
    seed: int = 0,
    env_kwargs: dict[str, Any] | None = None,
    hp: dict[str, Any] | None = None,
    obs_filter: bool = True,
    address: str | None = None,
    resume: bool = False,
    checkpoint_freq: int = 100_000,
    keep_checkpoints: int = 3,
    eval_freq: int = 100_000,
    n_eval_episodes: int = 8,
    eval_seed: int = 10_000,
    command: str | None = None,
    verbose: bool = True,
) -> dict[str, Any]:
    """Train (or resume) one RLlib run; see the module docstring. Returns the summary (also summary.json)."""
    from drill_env.cli import make_output_dir
    from training.callbacks import GracefulStop

    if timesteps < 1:
        raise ValueError(f"timesteps must be >= 1, got {timesteps}")
    t0 = time.perf_counter()
    out_dir = Path(out) if out is not None else default_out(algo, env_id, seed)
    ckpt_dir, eval_dir, tb_dir = out_dir / "checkpoints", out_dir / "eval", out_dir / "tb"
    prev: dict[str, Any] = {}
    if (out_dir / "config.yml").is_file():
        if not resume:
            raise ValueError(
                f"{out_dir} already holds a run; pass --resume to continue it or choose another --out"
            )
        prev = yaml.safe_load((out_dir / "config.yml").read_text()) or {}
    if prev:  # a resumed run keeps its settings (only the total timesteps may grow)
        s = prev["settings"]
        algo, env_id, seed = s["algo"], s["env_id"], int(s["seed"])
        num_env_runners, num_envs_per_env_runner = (
            int(s["num_env_runners"]),
            int(s["num_envs_per_env_runner"]),
        )
        hp, obs_filter = s["hp"], bool(s["obs_filter"])
        env_kwargs = env_kwargs if env_kwargs else s["env_kwargs"]
    ckpt = latest_checkpoint(ckpt_dir) if resume else None
    if resume and ckpt is None:
        print(f"no checkpoint in {ckpt_dir}: starting a new run", file=sys.stderr)
    make_output_dir(out_dir)
    cmd = (
        command
        if command is not None
        else shlex.join([sys.executable, "-m", "training.rllib", *sys.argv[1:]])
    )
    with (out_dir / "command.txt").open("a") as fh:
        fh.write(cmd + "\n")

    init_ray(address)
    cfg = build_config(
        algo, env_id, num_env_runners=num_env_runners, num_envs_per_env_runner=num_envs_per_env_runner,
        seed=seed, env_kwargs=env_kwargs, hp=hp, obs_filter=obs_filter,
    )  # fmt: skip
    algo_obj = cfg.build_algo()
    resumes = list(prev.get("resumes", []))
    if ckpt is not None:
        algo_obj.restore_from_path(str(ckpt.resolve()))
        resumes.append({"from": ckpt.name, "time": time.ctime()})
    eval_seeds = [eval_seed + j for j in range(n_eval_episodes)]
    import ray

    config = {
        "settings": {
            "algo": algo.upper(),
            "env_id": env_id,
            "env_kwargs": dict(env_kwargs or {}),
            "seed": seed,
            "num_env_runners": num_env_runners,
            "num_envs_per_env_runner": num_envs_per_env_runner,
            "hp": dict(hp or {}),
            "obs_filter": obs_filter,
        },
        "total_timesteps": int(timesteps),
        "resolved_hp": {**DEFAULT_HP, **(hp or {})},
        "train_batch_size_per_learner": int(cfg.train_batch_size_per_learner),
        "train_env_seeds": f"runner w (1..N), env j: (seed + w) * M + j (seed {seed})",
        "eval_seeds": eval_seeds,
        "checkpoint_freq": checkpoint_freq,
        "eval_freq": eval_freq,
        "ray_address": address or "local",
        "ray_cluster_cpus": float(ray.cluster_resources().get("CPU", 0)),
        "cpu_count": os.cpu_count(),
        "versions": versions(),
        "created": prev.get("created", time.ctime()),
        "resumes": resumes,
    }
    from training.zoo import describe  # YAML-safe (objects in env_kwargs by repr: such a run resumes only
    # through the Python API with the same env_kwargs)

    _write(out_dir / "config.yml", yaml.safe_dump(describe(config), sort_keys=False))
    writer = _summary_writer(tb_dir)
    stop = GracefulStop().install()
    steps, iters, last_ckpt, last_eval = 0, 0, 0, 0
    best = -np.inf
    if ckpt is not None:
        steps = last_ckpt = last_eval = int(json.loads((ckpt_dir / "latest.json").read_text())["timesteps"])
        best = _best_so_far(eval_dir)
    t_train = time.perf_counter()
    steps_at_start = steps
    try:
        while steps < timesteps and stop.requested is None:
            r = algo_obj.train()
            iters += 1
            steps = int(
                r.get("num_env_steps_sampled_lifetime", r["env_runners"]["num_env_steps_sampled_lifetime"])
            )
            for tag, v in scalars(r).items():
                writer.add_scalar(tag, v, steps)
            if verbose:
                ret = r.get("env_runners", {}).get("episode_return_mean", float("nan"))
                print(
                    f"iter {iters}: {steps}/{timesteps} env steps, episode return mean {ret:.4g}", flush=True
                )
            saved = None
            if steps - last_ckpt >= checkpoint_freq:
                saved = save_checkpoint(algo_obj, ckpt_dir, steps, keep_checkpoints)
                last_ckpt = steps
            if eval_freq > 0 and n_eval_episodes > 0 and steps - last_eval >= eval_freq:
                saved = saved or save_checkpoint(algo_obj, ckpt_dir, steps, keep_checkpoints)
                last_ckpt = last_eval = steps
                ev = evaluate_checkpoint(saved, env_id, env_kwargs, eval_seeds)
                _append_eval(eval_dir, steps, ev)
                for k, v in ev.items():
                    writer.add_scalar(f"eval/{k}", v, steps)
                if ev["mean_return"] > best:
                    best = ev["mean_return"]
                    _copy_dir(saved, eval_dir / "best_checkpoint")
    finally:
        stop.restore()
        writer.close()
    train_s = time.perf_counter() - t_train
    final = save_checkpoint(algo_obj, ckpt_dir, steps, keep_checkpoints)
    _copy_dir(final, out_dir / "checkpoint")
    algo_obj.stop()
    summary = {
        "timesteps": steps,
        "target_timesteps": int(timesteps),
        "iterations_this_invocation": iters,
        "env_steps_per_s_this_invocation": round((steps - steps_at_start) / max(train_s, 1e-9), 1),
        "evaluated": (eval_dir / "evaluations.csv").is_file(),
        "seconds_this_invocation": round(time.perf_counter() - t0, 1),
        "interrupted": stop.requested,
        "finished": stop.requested is None and steps >= timesteps,
        "checkpoint": str(out_dir / "checkpoint"),
    }
    _write(out_dir / "summary.json", json.dumps(summary, indent=2))
    return summary


EVAL_COLUMNS = ("timesteps", "mean_return", "std_return", "rop_true_m_per_h", "stick_slip_fraction")


def _append_eval(eval_dir: Path, steps: int, ev: dict[str, float]) -> None:
    eval_dir.mkdir(parents=True, exist_ok=True)
    path = eval_dir / "evaluations.csv"
    new = not path.is_file()
    with path.open("a", newline="") as fh:
        w = csv.writer(fh)
        if new:
            w.writerow(EVAL_COLUMNS)
        w.writerow([steps, *(f"{ev[k]:.6g}" for k in EVAL_COLUMNS[1:])])


def _best_so_far(eval_dir: Path) -> float:
    path = eval_dir / "evaluations.csv"
    if not path.is_file():
        return -np.inf
    with path.open() as fh:
        vals = [float(r["mean_return"]) for r in csv.DictReader(fh)]
    return max(vals, default=-np.inf)


# ---------------------------------------------------------------------- command line
def add_arguments(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.add_argument("--algo", default="PPO", type=str.upper, choices=ALGOS, help="RLlib algorithm (PPO)")
    p.add_argument(
        "--env", default="drill_env/RopControl-v0", help="registered env id (plain drill_env/... ids work)"
    )
    p.add_argument(
        "--num-env-runners", type=int, default=2, help="sampling actors, one CPU each (0: sample here)"
    )
    p.add_argument(
        "--num-envs-per-env-runner",
        type=positive_int,
        default=16,
        help="drilling strings in each runner's native vector env",
    )
    p.add_argument("--timesteps", "-n", type=int, default=200_000, help="total env steps (whole iterations)")
    p.add_argument("--out", default=None, help="run folder (default runs/rllib_<algo>_<env>_s<seed>)")
    p.add_argument("--address", default=None, help="Ray cluster to join (auto, host:6379, ray://host:10001)")
    p.add_argument("--resume", action="store_true", help="continue from the newest checkpoint in --out")
    p.add_argument(
        "--seed", type=seed, default=0, help="RLlib seed; runner w's env j gets (seed + w) * M + j"
    )
    p.add_argument(
        "--hp", nargs="*", default=None, metavar="KEY=VALUE", help="RLlib training / model settings (YAML)"
    )
    p.add_argument(
        "--env-kwargs", nargs="*", default=None, metavar="KEY=VALUE", help="env options (YAML values)"
    )
    p.add_argument("--no-obs-filter", action="store_true", help="no MeanStdFilter on the observations")
    p.add_argument("--checkpoint-freq", type=int, default=100_000, help="env steps between checkpoints")
    p.add_argument(
        "--keep-checkpoints", type=positive_int, default=3, help="newest checkpoints kept (default 3)"
    )
    p.add_argument("--eval-freq", type=int, default=100_000, help="env steps between evaluations (0: none)")
    p.add_argument("--eval-episodes", type=positive_int, default=8, help="held-out evaluation episodes")
    p.add_argument("--eval-seed", type=int, default=10_000, help="first held-out evaluation seed")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    from training.train import _parse_kv

    p = add_arguments(
        argparse.ArgumentParser(prog="python -m training.rllib", description=__doc__.split("\n")[0])
    )
    args = p.parse_args(argv)
    try:
        s = train(
            args.algo,
            args.env,
            num_env_runners=args.num_env_runners,
            num_envs_per_env_runner=args.num_envs_per_env_runner,
            timesteps=args.timesteps,
            out=args.out,
            seed=args.seed,
            env_kwargs=_parse_kv(args.env_kwargs, "--env-kwargs"),
            hp=_parse_kv(args.hp, "--hp"),
            obs_filter=not args.no_obs_filter,
            address=args.address,
            resume=args.resume,
            checkpoint_freq=args.checkpoint_freq,
            keep_checkpoints=args.keep_checkpoints,
            eval_freq=args.eval_freq,
            n_eval_episodes=args.eval_episodes,
            eval_seed=args.eval_seed,
        )
    except (ValueError, FileNotFoundError) as exc:
        print(f"python -m training.rllib: error: {exc}", file=sys.stderr)
        return 2
    state = f"interrupted by {s['interrupted']}" if s["interrupted"] else "done"
    print(f"{args.algo} on {args.env}: {s['timesteps']} env steps ({state}); checkpoint {s['checkpoint']}")
    return 130 if s["interrupted"] else 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
