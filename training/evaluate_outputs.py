"""The evaluation harness's outputs: ``results.csv``, ``results.md``, ``per_episode.csv``, ``summary.json``,
``rop_bars.png`` and ``trajectories.png`` (:func:`write_outputs`, called by :func:`training.evaluate.evaluate`).

Every name here is also importable from :mod:`training.evaluate`.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.atomicio import atomic_open, savefig, write_text
from training.episodes import SSI_THRESHOLD, AgentResult, bootstrap_interval


def _fmt(m: float, h: float, digits: int = 1) -> str:
    if not math.isfinite(m):
        return "—"
    return f"{m:.{digits}f} ± {h:.{digits}f}" if math.isfinite(h) else f"{m:.{digits}f}"


def markdown_table(rows: Sequence[dict[str, Any]]) -> str:
    head = (
        "| agent | true ROP [m/h] | est. ROP [m/h] | estimator regret [m/h] | stick-slip time [%] | "
        "torque-limit steps | metres drilled | torque trips / bit worn out [%] | normalised score |\n"
        "|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = []
    for r in rows:
        ss = _fmt(100 * r["stick_slip_fraction"], 100 * r["stick_slip_fraction_ci95"])
        ended = f"{100 * r['torque_trip']:.0f} / {100 * r['worn_out']:.0f}"
        lines.append(
            f"| {r['agent']} | {_fmt(r['rop_true_m_per_h'], r['rop_true_m_per_h_ci95'])} | "
            f"{_fmt(r['rop_est_m_per_h'], r['rop_est_m_per_h_ci95'])} | "
            f"{_fmt(r['regret_m_per_h'], r['regret_m_per_h_ci95'])} | {ss} | "
            f"{_fmt(r['torque_violation_steps'], r['torque_violation_steps_ci95'], 0)} | "
            f"{_fmt(r['metres_drilled'], r['metres_drilled_ci95'])} | {ended} | "
            f"{_fmt(r['normalised_score'], r['normalised_score_ci95'], 2)} |"
        )
    return head + "\n".join(lines) + "\n"


def write_outputs(
    out: Path,
    rows: Sequence[dict[str, Any]],
    results: Sequence[AgentResult],
    *,
    env_id: str,
    seeds: Sequence[int],
    env_kwargs: dict[str, Any] | None,
    figures: bool = True,
) -> None:
    out.mkdir(parents=True, exist_ok=True)
    keys = list(rows[0])
    with atomic_open(out / "results.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    with atomic_open(out / "per_episode.csv", "w", newline="") as fh:
        cols = ["agent", *results[0].per_episode.keys()]
        w2 = csv.writer(fh)
        w2.writerow(cols)
        for res in results:
            per = res.per_episode
            for i in range(len(per["seed"])):
                w2.writerow([res.label, *(f"{per[k][i]:.6g}" for k in cols[1:])])
    kw_text = json.dumps(env_kwargs or {}, default=repr)
    header = (
        f"Environment `{env_id}` {kw_text}, {len(seeds)} held-out seeds "
        f"{seeds[0]}–{seeds[-1]}, mean ± 95 % t-interval over seeds.\n\n"
    )
    if any(math.isfinite(r["normalised_score"]) for r in rows):
        header += "Normalised score: (agent − random) / (oracle − random) in true ROP, per episode.\n\n"
    write_text(out / "results.md", header + markdown_table(rows))
    summary = {"env_id": env_id, "env_kwargs": env_kwargs or {}, "seeds": list(seeds), "rows": rows}
    text = json.dumps(
        summary, indent=2, default=lambda v: float(v) if isinstance(v, (int, float, np.number)) else repr(v)
    )
    write_text(out / "summary.json", text)
    if figures:
        _figures(out, rows, results)


def _figures(out: Path, rows: Sequence[dict[str, Any]], results: Sequence[AgentResult]) -> None:
    from drill_env.render.figures import plt_close, plt_figure

    labels = [r["agent"] for r in rows]
    x = np.arange(len(rows))
    n = len(results[0].per_episode["seed"]) if results else 0

    def bars(key: str, scale: float = 1.0) -> tuple[list[float], np.ndarray]:
        ci = [bootstrap_interval(scale * res.per_episode[key]) for res in results]
        means = [c[0] for c in ci]
        err = np.array([[c[0] - c[1] for c in ci], [c[2] - c[0] for c in ci]])
        return means, err

    fig, axes = plt_figure(1, 2, figsize=(13, 4.8))
    ax = axes[0, 0]
    for off, key, name in ((-0.2, "rop_true_m_per_h", "true"), (0.2, "rop_est_m_per_h", "estimated")):
        means, err = bars(key)
        ax.bar(x + off, means, 0.4, yerr=err, capsize=3, label=name)
    ax.set(ylabel="footage rate [m/h]", title=f"mean ROP over the episode, n = {n} seeds")
    ax.set_xticks(x, labels, rotation=30, ha="right")
    ax.legend()
    ax = axes[0, 1]
    means, err = bars("stick_slip_fraction", 100.0)
    ax.bar(x, means, yerr=err, capsize=3, color="C3")
    ax.set(
        ylabel="stick-slip time [%]", title=f"steps with stick-slip severity > {SSI_THRESHOLD}, n = {n} seeds"
    )
    ax.set_xticks(x, labels, rotation=30, ha="right")
    fig.text(0.5, 0.005, f"bars: mean over {n} held-out seeds; whiskers: 95 % percentile-bootstrap interval of "
             "the mean (stays in the physical range; the tables give t-intervals)", ha="center", fontsize=8)  # fmt: skip
    fig.tight_layout(rect=(0.0, 0.04, 1.0, 1.0))
    savefig(fig, out / "rop_bars.png", dpi=110)
    plt_close(fig)

    seeds0 = int(results[0].per_episode["seed"][0]) if results else "?"
    fig, axes = plt_figure(3, 1, figsize=(11, 9), sharex=True)
    for res in results:
        tr = res.trajectory
        if not tr or len(tr.get("time_s", [])) == 0:
            continue
        axes[0, 0].plot(tr["time_s"], tr["depth_m"], label=res.label)
        axes[1, 0].plot(tr["time_s"], tr["wob_kn"], lw=0.8)
        axes[2, 0].plot(tr["time_s"], tr["rpm"], lw=0.8)
    axes[0, 0].set(ylabel="metres drilled [m]", title=f"first held-out seed (seed {seeds0}) of every agent")
    axes[0, 0].legend(fontsize=8, ncol=2)
    axes[1, 0].set(ylabel="WOB setpoint [kN]")
    axes[2, 0].set(ylabel="RPM setpoint [rpm]", xlabel="time [s]")
    fig.tight_layout()
    savefig(fig, out / "trajectories.png", dpi=110)
    plt_close(fig)
