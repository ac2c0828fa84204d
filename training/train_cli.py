"""The command line of :mod:`training.train`: ``python -m training.train …`` and ``drill-env train …`` (the same
options), and the canonical command line a run folder's ``command.txt`` records. Every name here is also
importable from :mod:`training.train`."""

from __future__ import annotations

import argparse
import shlex
from collections.abc import Sequence

from drill_env.cliargs import positive_int, seed
from training.cli import add_env_kwargs, parse_env_kwargs
from training.run_folder import add_schedule_arguments, schedule_keywords


def add_arguments(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    from training.train import ALGOS  # looked up at each call: training.benchmark_models may extend it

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
    add_env_kwargs(p, ", e.g. observation=measured; unknown options are refused")
    add_schedule_arguments(p, "timesteps", episodes_note=" (one env each)")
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
    from training.train import _parse_kv, train

    r = train(
        args.algo, args.env, seed=args.seed, timesteps=args.timesteps, out=args.out, hyperparams=args.hyperparams,
        overrides=_parse_kv(args.hp, "--hp"), n_envs=args.n_envs, env_kwargs=parse_env_kwargs(args),
        resume=args.resume, **schedule_keywords(args), progress=not args.no_progress, device=args.device, torch_threads=args.threads, verbose=args.verbose,
        command=command if command is not None else command_line(args),
    )  # fmt: skip
    state = f"interrupted by {r.interrupted}" if r.interrupted else "done"
    print(
        f"{args.algo} on {args.env}: {r.timesteps} timesteps in {r.seconds:.0f} s ({state}); model {r.model_path}"
    )
    return 130 if r.interrupted else 0


def main(argv: Sequence[str] | None = None) -> int:
    import training.train
    from training.cli import run_main

    return run_main("python -m training.train", training.train.__doc__, add_arguments, run_from_args, argv)
