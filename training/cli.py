"""``drill-env train …`` and ``drill-env evaluate …``: the sub-commands :mod:`drill_env.cli` picks up.

Both take the same options as ``python -m training.train`` and ``python -m training.evaluate``.
"""

from __future__ import annotations

import argparse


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
