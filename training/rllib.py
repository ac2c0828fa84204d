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

Checkpoints are written to a temporary folder and renamed when complete (:func:`drill_env.atomicio.atomic_dir`),
``latest.json``, config.yml, summary.json and ``evaluations.csv`` atomically, so a killed run never leaves a
half-written one; ``--resume`` restores the newest checkpoint that restores (naming each newer one it skipped and
why; an error naming them all when none does) and continues to the given total ``--timesteps`` with the settings of
config.yml (RLlib keeps its step counters in the checkpoint; env options that are Python objects are stored by
repr, so pass the same ``env_kwargs`` to :func:`train` to resume such a run). An env runner that dies mid-run
(its process killed, its node lost) is restarted by Ray with the same worker index and the current weights
(:data:`~training.rllib_config.FAULT_TOLERANCE`); the iteration samples from the others meanwhile, so the run
still reaches its total (``env_runner_restarts_this_invocation`` in summary.json). Seeds: RLlib seeds runner w with ``seed + w``; its vector env gets ``(seed + w)·M + j`` for
env j, so no two runners step the same scenario sequence.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from drill_env.atomicio import atomic_open, write_json, write_text
from drill_env.cliargs import positive_int, seed
from training.cli import add_env_kwargs, parse_env_kwargs
from training.rllib_checkpoints import (  # re-exported
    CKPT_PREFIX,
    checkpoint_folders,
    latest_checkpoint,
    restore_newest,
    save_checkpoint,
)
from training.rllib_checkpoints import copy_dir as _copy_dir
from training.rllib_config import (  # re-exported: the public names of this module
    ALGOS,
    DEFAULT_HP,
    FAULT_TOLERANCE,
    build_config,
    make_env,
    on_episode_end,
    register_envs,
    versions,
)
from training.run_folder import add_schedule_arguments, prepare_folder, previous_config, schedule_keywords
from training.zoo import describe as zoo_describe

__all__ = [
    "ALGOS",
    "CKPT_PREFIX",
    "DEFAULT_HP",
    "FAULT_TOLERANCE",
    "build_config",
    "checkpoint_folders",
    "latest_checkpoint",
    "main",
    "make_env",
    "on_episode_end",
    "register_envs",
    "restore_newest",
    "run_from_args",
    "save_checkpoint",
    "train",
    "versions",
]


def init_ray(address: str | None = None, num_cpus: int | None = None) -> None:
    """Connect to ``address`` (a running cluster, ``auto`` or ``ray://host:10001``) or start a local Ray."""
    from drill_env.parallel import LOCAL, connect_ray

    connect_ray(address or LOCAL, num_cpus=num_cpus)  # workers import drill_env at start (setup hook)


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
    fault_tolerance: dict[str, Any] | None = None,
    command: str | None = None,
    verbose: bool = True,
    extra_callbacks: Sequence[Callable[[Any, dict[str, Any]], None]] = (),
) -> dict[str, Any]:
    """Train (or resume) one RLlib run; see the module docstring. Returns the summary (also summary.json).

    ``fault_tolerance`` overrides :data:`~training.rllib_config.FAULT_TOLERANCE` (RLlib's
    ``AlgorithmConfig.fault_tolerance`` settings: failed env runners are restarted by default).
    ``extra_callbacks`` are called as ``f(algo, result)`` after every training iteration.
    """
    if timesteps < 1:
        raise ValueError(f"timesteps must be >= 1, got {timesteps}")
    t0 = time.perf_counter()
    out_dir = Path(out) if out is not None else default_out(algo, env_id, seed)
    prev = previous_config(out_dir, resume)
    s: dict[str, Any] = {
        "algo": algo.upper(), "env_id": env_id, "env_kwargs": dict(env_kwargs or {}), "seed": seed,
        "num_env_runners": num_env_runners, "num_envs_per_env_runner": num_envs_per_env_runner,
        "hp": dict(hp or {}), "obs_filter": obs_filter,
    }  # fmt: skip
    if prev:  # a resumed run keeps its settings (only the total timesteps may grow)
        s = {
            **prev["settings"],
            "env_kwargs": dict(env_kwargs) if env_kwargs else prev["settings"]["env_kwargs"],
        }
    ft = {**FAULT_TOLERANCE, **(prev.get("fault_tolerance") or {}), **(fault_tolerance or {})}
    prepare_folder(out_dir, command, "training.rllib")
    init_ray(address)
    cfg = build_config(
        s["algo"], s["env_id"], num_env_runners=int(s["num_env_runners"]),
        num_envs_per_env_runner=int(s["num_envs_per_env_runner"]), seed=int(s["seed"]), env_kwargs=s["env_kwargs"],
        hp=s["hp"], obs_filter=bool(s["obs_filter"]), fault_tolerance=ft,
    )  # fmt: skip
    ckpt_dir = out_dir / "checkpoints"
    algo_obj, ckpt, start_steps, resumes = _build(cfg, ckpt_dir, resume, list(prev.get("resumes", [])))
    config = _run_config(s, cfg, ft, timesteps, eval_seed, n_eval_episodes, checkpoint_freq, eval_freq, address,
                         prev, resumes)  # fmt: skip
    # YAML-safe: objects in env_kwargs by repr (such a run resumes only through the API with the same env_kwargs)
    write_text(out_dir / "config.yml", yaml.safe_dump(zoo_describe(config), sort_keys=False))
    loop = _Loop(out_dir, s["env_id"], s["env_kwargs"], config["eval_seeds"], timesteps, checkpoint_freq,
                 keep_checkpoints, eval_freq, verbose, extra_callbacks)  # fmt: skip
    steps, iters, stop, train_s = loop.run(algo_obj, start_steps, resumed=ckpt is not None)
    final = save_checkpoint(algo_obj, ckpt_dir, steps, keep_checkpoints)
    _copy_dir(final, out_dir / "checkpoint")
    restarts = _env_runner_restarts(algo_obj)
    algo_obj.stop()
    summary = {
        "timesteps": steps,
        "target_timesteps": int(timesteps),
        "iterations_this_invocation": iters,
        "env_steps_per_s_this_invocation": round((steps - start_steps) / max(train_s, 1e-9), 1),
        "env_runner_restarts_this_invocation": restarts,
        "evaluated": (out_dir / "eval" / "evaluations.csv").is_file(),
        "seconds_this_invocation": round(time.perf_counter() - t0, 1),
        "interrupted": stop,
        "finished": stop is None and steps >= timesteps,
        "checkpoint": str(out_dir / "checkpoint"),
    }
    write_json(out_dir / "summary.json", summary)
    return summary


def _build(
    cfg: Any, ckpt_dir: Path, resume: bool, resumes: list[Any]
) -> tuple[Any, Path | None, int, list[Any]]:
    """The algorithm: new, or with ``resume`` restored from the newest checkpoint that restores (what it skipped
    said on stderr and added to ``resumes``). Returns (algorithm, checkpoint or None, its env steps, resumes)."""
    if resume:
        algo_obj, ckpt, start_steps, skipped = restore_newest(cfg.build_algo, ckpt_dir)
    else:
        algo_obj, ckpt, start_steps, skipped = cfg.build_algo(), None, 0, []
    for note in skipped:
        print(f"resume: skipped {note}", file=sys.stderr)
    if resume and ckpt is None:
        print(f"no checkpoint in {ckpt_dir}: starting a new run", file=sys.stderr)
    elif ckpt is not None and skipped:
        print(f"resume: continuing from {ckpt.name} ({start_steps} env steps)", file=sys.stderr)
    if ckpt is not None:
        resumes.append({"from": ckpt.name, "time": time.ctime(), **({"skipped": skipped} if skipped else {})})
    return algo_obj, ckpt, start_steps, resumes


def _run_config(
    s: dict[str, Any], cfg: Any, ft: dict[str, Any], timesteps: int, eval_seed: int, n_eval_episodes: int,
    checkpoint_freq: int, eval_freq: int, address: str | None, prev: dict[str, Any], resumes: list[Any],
) -> dict[str, Any]:  # fmt: skip
    import ray

    return {
        "settings": s,
        "total_timesteps": int(timesteps),
        "resolved_hp": {**DEFAULT_HP, **(s["hp"] or {})},
        "train_batch_size_per_learner": int(cfg.train_batch_size_per_learner),
        "train_env_seeds": f"runner w (1..N), env j: (seed + w) * M + j (seed {s['seed']})",
        "eval_seeds": [eval_seed + j for j in range(n_eval_episodes)],
        "checkpoint_freq": checkpoint_freq,
        "eval_freq": eval_freq,
        "fault_tolerance": ft,
        "ray_address": address or "local",
        "ray_cluster_cpus": float(ray.cluster_resources().get("CPU", 0)),
        "cpu_count": os.cpu_count(),
        "versions": versions(),
        "created": prev.get("created", time.ctime()),
        "resumes": resumes,
    }


def _env_runner_restarts(algo_obj: Any) -> int:
    """How many times Ray restarted a failed env runner of ``algo_obj`` (0 when RLlib does not say)."""
    group = getattr(algo_obj, "env_runner_group", None)
    try:
        return int(group.num_remote_worker_restarts()) if group is not None else 0
    except Exception:  # an API change: the count is informative only
        return 0


@dataclass
class _Loop:
    """The training loop of one invocation: iterations up to the total, TensorBoard scalars, periodic
    checkpoints and held-out evaluations (the best kept as ``eval/best_checkpoint``)."""

    out_dir: Path
    env_id: str
    env_kwargs: dict[str, Any] | None
    eval_seeds: list[int]
    timesteps: int
    checkpoint_freq: int
    keep: int
    eval_freq: int
    verbose: bool
    callbacks: Sequence[Callable[[Any, dict[str, Any]], None]]

    def run(self, algo_obj: Any, steps: int, resumed: bool) -> tuple[int, int, str | None, float]:
        """Returns (env steps, iterations, the signal that stopped it or None, training seconds)."""
        from training.callbacks import GracefulStop

        ckpt_dir, eval_dir = self.out_dir / "checkpoints", self.out_dir / "eval"
        writer = _summary_writer(self.out_dir / "tb")
        stop = GracefulStop().install()
        iters, last_ckpt, last_eval = 0, steps, steps
        best = _best_so_far(eval_dir) if resumed else -np.inf
        t_train = time.perf_counter()
        try:
            while steps < self.timesteps and stop.requested is None:
                r = algo_obj.train()
                iters += 1
                steps = int(
                    r.get(
                        "num_env_steps_sampled_lifetime", r["env_runners"]["num_env_steps_sampled_lifetime"]
                    )
                )
                for tag, v in scalars(r).items():
                    writer.add_scalar(tag, v, steps)
                if self.verbose:
                    ret = r.get("env_runners", {}).get("episode_return_mean", float("nan"))
                    print(
                        f"iter {iters}: {steps}/{self.timesteps} env steps, episode return mean {ret:.4g}",
                        flush=True,
                    )
                saved = None
                if steps - last_ckpt >= self.checkpoint_freq:
                    saved = save_checkpoint(algo_obj, ckpt_dir, steps, self.keep)
                    last_ckpt = steps
                if self.eval_freq > 0 and self.eval_seeds and steps - last_eval >= self.eval_freq:
                    saved = saved or save_checkpoint(algo_obj, ckpt_dir, steps, self.keep)
                    last_ckpt = last_eval = steps
                    ev = evaluate_checkpoint(saved, self.env_id, self.env_kwargs, self.eval_seeds)
                    _append_eval(eval_dir, steps, ev)
                    for k, v in ev.items():
                        writer.add_scalar(f"eval/{k}", v, steps)
                    if ev["mean_return"] > best:
                        best = ev["mean_return"]
                        _copy_dir(saved, eval_dir / "best_checkpoint")
                for cb in self.callbacks:
                    cb(algo_obj, r)
        finally:
            stop.restore()
            writer.close()
        return steps, iters, stop.requested, time.perf_counter() - t_train


EVAL_COLUMNS = ("timesteps", "mean_return", "std_return", "rop_true_m_per_h", "stick_slip_fraction")


def _append_eval(eval_dir: Path, steps: int, ev: dict[str, float]) -> None:
    """One row more in ``evaluations.csv``, the whole file rewritten atomically (a kill never leaves a torn row)."""
    eval_dir.mkdir(parents=True, exist_ok=True)
    path = eval_dir / "evaluations.csv"
    old = path.read_text() if path.is_file() else ""
    with atomic_open(path, "w", newline="") as fh:
        fh.write(old)
        w = csv.writer(fh)
        if not old:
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
    add_env_kwargs(p)
    p.add_argument("--no-obs-filter", action="store_true", help="no MeanStdFilter on the observations")
    add_schedule_arguments(p, "env steps", eval_freq_note=" (0: none)")
    return p


def run_from_args(args: argparse.Namespace) -> int:
    from training.train import _parse_kv

    s = train(
        args.algo,
        args.env,
        num_env_runners=args.num_env_runners,
        num_envs_per_env_runner=args.num_envs_per_env_runner,
        timesteps=args.timesteps,
        out=args.out,
        seed=args.seed,
        env_kwargs=parse_env_kwargs(args),
        hp=_parse_kv(args.hp, "--hp"),
        obs_filter=not args.no_obs_filter,
        address=args.address,
        resume=args.resume,
        **schedule_keywords(args),
    )
    state = f"interrupted by {s['interrupted']}" if s["interrupted"] else "done"
    print(f"{args.algo} on {args.env}: {s['timesteps']} env steps ({state}); checkpoint {s['checkpoint']}")
    return 130 if s["interrupted"] else 0


def main(argv: Sequence[str] | None = None) -> int:
    from training.cli import run_main

    return run_main("python -m training.rllib", __doc__, add_arguments, run_from_args, argv)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
