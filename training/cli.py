"""``drill-env train …`` and ``drill-env evaluate …``: the sub-commands :mod:`drill_env.cli` picks up.

Both take the same options as ``python -m training.train`` and ``python -m training.evaluate``. :func:`run_main`
is the ``main`` of every ``python -m training.…`` command: parse, run, and a one-line error for bad input.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from typing import Any

USER_ERRORS: tuple[type[Exception], ...] = (
    ValueError,
    FileNotFoundError,
)  # and AtomicWriteError (a full disk)


def run_main(
    prog: str,
    doc: str | None,
    add_arguments: Callable[[argparse.ArgumentParser], argparse.ArgumentParser],
    run: Callable[[argparse.Namespace], int],
    argv: Sequence[str] | None = None,
    *,
    epilog: str | None = None,
) -> int:
    """Parse ``argv`` with ``add_arguments`` (description: the first line of ``doc``) and return ``run(args)``; a
    ValueError, FileNotFoundError or :class:`~drill_env.atomicio.AtomicWriteError` becomes one line on stderr,
    ``<prog>: error: …``, and exit status 2."""
    from drill_env.atomicio import AtomicWriteError

    p = add_arguments(
        argparse.ArgumentParser(prog=prog, description=(doc or "").split("\n")[0], epilog=epilog)
    )
    args = p.parse_args(argv)
    try:
        return run(args)
    except (ValueError, FileNotFoundError, AtomicWriteError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2


def add_env_kwargs(p: argparse.ArgumentParser, note: str = "") -> None:
    """``--env-kwargs KEY=VALUE …``, the env options of the training commands (read by :func:`parse_env_kwargs`);
    ``note`` ends the help line."""
    p.add_argument(
        "--env-kwargs", nargs="*", default=None, metavar="KEY=VALUE", help=f"env options (YAML values){note}"
    )


def parse_env_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """The env options of ``--env-kwargs`` (:func:`add_env_kwargs`) as a dict (a bad item: ``ValueError``)."""
    from training.train import _parse_kv

    return _parse_kv(args.env_kwargs, "--env-kwargs")


def _train(args: argparse.Namespace) -> int:
    from training.train import command_line, run_from_args

    return run_from_args(args, command=command_line(args, "drill-env train"))


def _evaluate(args: argparse.Namespace) -> int:
    from training.evaluate import run_from_args

    return run_from_args(args)


def add_cli(subparsers: argparse._SubParsersAction) -> None:
    """Add ``train`` and ``evaluate`` to the ``drill-env`` parser (each sets ``func``)."""
    from training import evaluate, train

    t = subparsers.add_parser(
        "train", help="train an SB3 agent (PPO / SAC / TD3) with zoo-format hyperparameters"
    )
    train.add_arguments(t)
    t.set_defaults(func=_train)
    e = subparsers.add_parser(
        "evaluate",
        help="evaluate baselines and trained models on held-out seeds",
        description="Evaluate baselines and trained SB3 models on held-out seeds (table, CSV, figures).",
        epilog=evaluate.TRUST_NOTE,
    )
    evaluate.add_arguments(e)
    e.set_defaults(func=_evaluate)
