"""Learning curves of the task-suite benchmark (:mod:`training.suite_benchmark`): what the runs' EvalCallback
measured on the tasks' validation seeds while training, normalised like the scores, and the numbers the report
draws from them (how much a run's validation return moves between evaluations, where its best checkpoint lies).

``curves(out, records, version)`` reads ``runs/<run>/eval/evaluations.npz`` of every run; ``figure(...)`` draws
``suite_<version>_learning_curves.png`` (a panel per task: each algorithm's median over training seeds and the
range of the seeds, against the fraction of the run's budget; ``constant_best`` on the validation seeds dashed).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.atomicio import savefig

_COLOURS = {"ppo": "#1f77b4", "sac": "#d62728"}
Y_FLOOR = -0.3  # the panels' lowest y (a lower score is written in the panel instead)


def curves(
    out: Path, records: Sequence[dict[str, Any]], version: str
) -> dict[str, dict[str, dict[str, Any]]]:
    """Per task and algorithm: ``steps`` (evaluation points), ``runs`` (training seeds × points: the normalised
    mean validation return), the run budget, and the task's ``constant_best`` on its validation seeds, normalised
    by the task's references (which are on the evaluation seeds: an approximation on the validation seeds, as in
    the figure's label). Runs without an evaluation file are left out."""
    from drill_env.suite import _references, task
    from training.suite_benchmark import SEED_STRIDE, SuiteRun

    stored = _references(version)
    res: dict[str, dict[str, dict[str, Any]]] = {}
    for r in records:
        k = int(r.get("frame_stack", 1))
        base = r["algo"].removesuffix(f"_fs{k}") if k > 1 else r["algo"]
        run = SuiteRun(base, r["task"], int(r["seed"]) // SEED_STRIDE, int(r["timesteps"]), k)
        f = out / "runs" / run.folder / "eval" / "evaluations.npz"
        if not f.is_file():
            continue
        t = task(r["task"], version)
        with np.load(f) as d:
            steps, vals = np.asarray(d["timesteps"]), np.asarray(d["results"]).mean(axis=1)
        c = res.setdefault(r["task"], {}).setdefault(
            r["algo"], {"steps": steps, "runs": [], "budget": int(r["timesteps"])}
        )
        if len(steps) != len(c["steps"]):
            continue  # a run with another evaluation schedule (another budget) is not pooled
        c["runs"].append(np.asarray(t.normalised(vals)))
        val_cb = stored.get(r["task"], {}).get("constant_best_setpoint", {}).get("validation_return")
        c["constant_best_validation"] = None if val_cb is None else float(t.normalised(np.asarray(val_cb)))
    for per in res.values():
        for c in per.values():
            c["runs"] = np.asarray(c["runs"])
    return res


def instability(c: dict[str, Any]) -> dict[str, float]:
    """How a run's validation score moves during training: the median over runs of the largest drop between two
    consecutive evaluations, and the fraction of runs whose best evaluation is the last one."""
    runs = np.asarray(c["runs"])
    drops = np.max(np.maximum(runs[:, :-1] - runs[:, 1:], 0.0), axis=1) if runs.shape[1] > 1 else np.zeros(1)
    return {
        "median_largest_drop": float(np.median(drops)),
        "best_is_last": float(np.mean(np.argmax(runs, axis=1) == runs.shape[1] - 1)),
    }


def figure(cv: dict[str, dict[str, dict[str, Any]]], path: Path, version: str) -> Path:
    """The learning-curve figure (module docstring) at ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(cv)
    ncol = min(4, max(len(names), 1))
    nrow = -(-len(names) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.3 * ncol, 2.7 * nrow + 0.7), squeeze=False, sharex=True)
    for ax, n in zip(axes.flat, names):
        cb = None
        for a, c in cv[n].items():
            if not len(c["runs"]):
                continue
            x = np.asarray(c["steps"]) / c["budget"]
            runs = np.asarray(c["runs"])
            colour = _COLOURS.get(a, "#444444")
            ax.fill_between(x, runs.min(axis=0), runs.max(axis=0), color=colour, alpha=0.15, lw=0)
            ax.plot(x, np.median(runs, axis=0), color=colour, lw=1.6, marker="o", ms=3,
                    label=f"{a.upper()} ({c['budget']:,} steps)")  # fmt: skip
            cb = c.get("constant_best_validation", cb)
        if cb is not None:
            ax.axhline(cb, color="#8c564b", ls=(0, (6, 2)), lw=1.2, label="constant_best")
        lows = [float(np.min(c["runs"])) for c in cv[n].values() if len(c["runs"])]
        if lows and min(lows) < Y_FLOOR:  # one seed's bad evaluation would squash the rest: cut, and say so
            ax.set_ylim(bottom=Y_FLOOR, top=1.05)
            ax.text(0.02, 0.03, f"axis cut at {Y_FLOOR}; lowest {min(lows):.2f}", transform=ax.transAxes,
                    fontsize=7, color="#555555")  # fmt: skip
        ax.axhline(1.0, color="black", ls=(0, (1, 1.5)), lw=1.0, label="oracle")
        ax.set_title(f"{n}", fontsize=10)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=8)
    for ax in axes.flat[len(names) :]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("fraction of the run's budget", fontsize=9)
    for ax in axes[:, 0]:
        ax.set_ylabel("normalised validation score", fontsize=9)
    handles: list[Any] = []
    labels: list[str] = []
    for ax in axes.flat[: len(names)]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab.split(" ")[0] not in [x.split(" ")[0] for x in labels]:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=9, frameon=False)
    fig.suptitle(
        f"Task suite {version}: learning curves on the validation seeds (median over training seeds, band = their "
        "range; 0 = random, 1 = oracle, on the evaluation seeds' references)",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.07, 1, 0.95))
    return savefig(fig, path, dpi=130)
