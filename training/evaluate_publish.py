"""``python -m training.evaluate --results FILE.json``: the evaluation table as a published result.

The rows of :func:`training.evaluate.evaluate` (classical baselines are deterministic per seed: a test re-runs one
row) go into ``docs/results/NAME.json`` for :mod:`drill_env.published` to render in docs/rl.md.
"""

from __future__ import annotations

import math
import shlex
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["COLUMNS", "publish"]

#: (column title, row key, scale, format) of the published table; each metric with its 95 % t half-width
COLUMNS: tuple[tuple[str, str, float, str], ...] = (
    ("true ROP [m/h]", "rop_true_m_per_h", 1.0, ".1f"),
    ("± 95 %", "rop_true_m_per_h_ci95", 1.0, ".1f"),
    ("stick-slip time [%]", "stick_slip_fraction", 100.0, ".1f"),
    ("metres drilled", "metres_drilled", 1.0, ".1f"),
    ("torque trips [%]", "torque_trip", 100.0, ".0f"),
    ("bit worn out [%]", "worn_out", 100.0, ".0f"),
    ("estimator regret [m/h]", "regret_m_per_h", 1.0, "+.1f"),
)


def _cell(v: Any, scale: float) -> float | None:
    x = float(v) * scale
    return x if math.isfinite(x) else None


def publish(path: str | Path, rows: Sequence[dict[str, Any]], argv: Sequence[str], *, env_id: str,
            seeds: Sequence[int]) -> Path:  # fmt: skip
    """Write the evaluation ``rows`` to ``path`` (``name`` = the file's stem)."""
    from drill_env.published import record, table

    args = list(argv)
    for i, a in enumerate(args[:-1]):
        if a == "--out":  # the run folder is the user's: DIR in the published command
            args[i + 1] = "DIR"
    body = [[r["agent"], *(_cell(r[key], s) for _, key, s, _ in COLUMNS)] for r in rows]
    values = {f"{r['agent']}_{key}": _cell(r[key], s) for r in rows for _, key, s, _ in COLUMNS}
    return record(
        path,
        name=Path(path).stem,
        command="python -m training.evaluate " + " ".join(shlex.quote(a) for a in args),
        method="deterministic",
        values={k: v for k, v in values.items() if v is not None},
        tables={"agents": table(["agent", *(c for c, *_ in COLUMNS)], body, [None, *(f for *_, f in COLUMNS)])},
        notes=(f"env {env_id}, {len(seeds)} held-out seeds {seeds[0]}–{seeds[-1]}; mean over seeds, ± the 95 % "
               "t half-width of the true ROP; estimator regret: the same agent fed the true state, minus it"),
    )  # fmt: skip
