"""The results of a :mod:`training.tune` search: ``results.csv`` / ``results.md`` (:func:`table`,
:func:`write_table`) and ``search.png`` (:func:`figure`). Every name here is also importable from
:mod:`training.tune`."""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.atomicio import atomic_open, savefig, write_text

REPORT_KEYS = ("rop_true_m_per_h", "stick_slip_fraction", "torque_trip", "worn_out", "return")
METRIC_LABELS = {
    "rop_true_m_per_h": "held-out footage rate [m/h]",
    "stick_slip_fraction": "held-out stick-slip time fraction [-]",
    "return": "held-out return (trial's own reward weights)",
}


def table(grid: Any, space: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per trial: sampled values, best and last report, reports made, error; best first."""
    metric, sign = space["metric"], (1.0 if space["mode"] == "max" else -1.0)
    rows = []
    for res in grid:
        df = res.metrics_dataframe
        hist = df[metric].to_numpy(dtype=float) if df is not None and metric in df else np.array([])
        row: dict[str, Any] = {"trial": str((res.metrics or {}).get("trial_id", Path(res.path or "?").name))}
        row.update({k: v for k, v in res.config.items()})
        row["reports"] = int(hist.size)
        row["timesteps"] = int(df["timesteps"].iloc[-1]) if hist.size else 0
        row[f"best_{metric}"] = float(hist[np.argmax(sign * hist)]) if hist.size else float("nan")
        row[f"last_{metric}"] = float(hist[-1]) if hist.size else float("nan")
        for k in REPORT_KEYS:
            if k != metric and df is not None and k in df and hist.size:
                row[f"last_{k}"] = float(df[k].iloc[-1])
        row["stopped_early"] = bool(
            hist.size and row["timesteps"] < int(space["timesteps"]) and res.error is None
        )
        row["error"] = "" if res.error is None else type(res.error).__name__
        row["path"] = res.path
        best_model = Path(res.path or ".") / "run" / "eval" / "best_model.zip"
        row["best_model"] = str(best_model) if best_model.is_file() else ""
        rows.append(row)
    key = f"best_{metric}"
    rows.sort(key=lambda r: -sign * r[key] if np.isfinite(r[key]) else np.inf)
    return rows


def write_table(out: Path, rows: Sequence[dict[str, Any]], space: dict[str, Any], seconds: float) -> None:
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with atomic_open(out / "results.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    shown = [k for k in keys if k not in ("path", "best_model")]
    lines = [
        f"Search `{space['algo']}` on `{space['env']}`: {len(rows)} trials, metric {space['metric']} "
        f"({space['mode']}), {space['timesteps']} timesteps per trial at most, {seconds:.0f} s.\n",
        "| " + " | ".join(shown) + " |",
        "|" + "---|" * len(shown),
    ]
    for r in rows:
        lines.append("| " + " | ".join(f"{r.get(k, ''):.4g}" if isinstance(r.get(k), float) else str(r.get(k, ""))
                                       for k in shown) + " |")  # fmt: skip
    write_text(out / "results.md", "\n".join(lines) + "\n")


def figure(path: Path, grid: Any, rows: Sequence[dict[str, Any]], space: dict[str, Any]) -> None:
    """Left: the metric at every report per trial (ASHA's stops visible); right: best metric against each
    sampled value (one small panel per sampled parameter)."""
    from drill_env.render.figures import plt_close, plt_figure

    metric = space["metric"]
    sampled = [k for k in rows[0] if k.startswith(("hp.", "rewards.")) and len({str(r[k]) for r in rows}) > 1]
    n_right = max(len(sampled), 1)
    ncols = min(n_right, 4)
    nrows = -(-n_right // ncols)
    fig, grid_axes = plt_figure(nrows, 2 + ncols, figsize=(6.0 + 3.0 * ncols, 1.0 + 3.2 * nrows))
    gs = grid_axes[0, 0].get_gridspec()
    for a in grid_axes[:, :2].ravel():
        a.remove()
    ax = fig.add_subplot(gs[:, :2])  # the learning curves, over the full height
    right = list(grid_axes[:, 2:].ravel())
    for a in right[n_right:]:
        a.set_axis_off()
    stopped = {r["trial"]: r["stopped_early"] for r in rows}
    label = METRIC_LABELS.get(metric, metric)
    for res in grid:
        df = res.metrics_dataframe
        if df is not None and metric in df:
            tid = str((res.metrics or {}).get("trial_id", "?"))
            (line,) = ax.plot(df["timesteps"], df[metric], marker="o", ms=3, lw=1, label=tid)
            if stopped.get(tid):
                ax.plot(
                    df["timesteps"].iloc[-1], df[metric].iloc[-1], "x", color=line.get_color(), ms=9, mew=2
                )
    ax.set(xlabel="timesteps", ylabel=label, title=f"{len(rows)} trials, held-out evaluation at each report")
    if len(rows) <= 12:
        ax.legend(fontsize=7, title="trial (x: stopped early)", title_fontsize=7)
    best = f"best_{metric}"
    for j, k in enumerate(sampled or [None]):
        a = right[j]
        if k is None:
            a.set_axis_off()
            continue
        vals = [r[k] for r in rows]
        numeric = all(isinstance(v, (int, float)) for v in vals)
        x = np.asarray(vals, dtype=float) if numeric else np.arange(len(vals))
        a.scatter(x, [r[best] for r in rows], c=["C3" if r["stopped_early"] else "C0" for r in rows], s=24)
        spec = space["hyperparams" if k.startswith("hp.") else "rewards"].get(k.split(".", 1)[1])
        if isinstance(spec, dict) and "loguniform" in spec:
            from matplotlib.ticker import NullFormatter

            a.set_xscale("log")
            a.xaxis.set_minor_formatter(NullFormatter())
        if not numeric:
            a.set_xticks(x, [str(v) for v in vals], rotation=30, ha="right")
        a.set(xlabel=k, ylabel=f"best {label}" if j % ncols == 0 else "")
    fig.text(0.5, 0.005, "right panels: best report per trial; red = stopped early by the scheduler",
             ha="center", fontsize=8)  # fmt: skip
    fig.tight_layout(rect=(0.0, 0.04, 1.0, 1.0))
    savefig(fig, path, dpi=110)
    plt_close(fig)
