"""Tables (CSV, Markdown), the summary paragraph and the figures of a closed-loop observer benchmark run."""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.atomicio import atomic_open, write_text
from drill_env.observer_bench.closed_loop_names import METRICS, ORACLES, RAW, REFERENCE
from drill_env.observer_bench.closed_loop_stats import driven_controllers
from drill_env.observer_bench.figures import save_figure

__all__ = ["LEADERBOARD_COLUMNS", "summary_paragraph", "write_figures", "write_tables"]

LEADERBOARD_COLUMNS = (
    "scenario",
    "controller",
    "observer",
    "footage_rank",
    "footage_rate_m_per_h",
    "reference",
    "reference_footage_m_per_h",
    "reference_bounds",
    "regret_m_per_h",
    "regret_ci_low_m_per_h",
    "regret_ci_high_m_per_h",
    "value_of_perfect_estimation_m_per_h",
    "value_of_perfect_estimation_m_per_h_ci_low",
    "value_of_perfect_estimation_m_per_h_ci_high",
    "regret_vs_kf_paper_m_per_h",
    "regret_vs_kf_paper_m_per_h_ci_low",
    "regret_vs_kf_paper_m_per_h_ci_high",
    "vs_kf_paper",
    "rop_rmse_m_per_h",
    "stick_slip_time_frac",
    "cost",
    "n_seeds",
    "metres_drilled",
    "torque_trip",
    "worn_out",
    "mean_wob_kn",
    "mean_rpm",
    "env_steps_per_s",
)
OVERALL_COLUMNS = (
    "observer",
    "groups",
    "mean_footage_rank",
    "mean_rmse_rank",
    "open_loop_rmse_rank",
    "mean_regret_m_per_h",
    "mean_footage_rate_m_per_h",
    "median_rop_rmse_m_per_h",
    "groups_worse_than_kf_paper",
    "groups_better_than_kf_paper",
    "median_env_steps_per_s",
)


def _write_csv(path: Path, rows: Sequence[dict[str, Any]], keys: Sequence[str], digits: int = 6) -> None:
    with atomic_open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(keys), extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(
                {k: (f"{v:.{digits}g}" if isinstance(v, float) else v) for k, v in r.items() if k in keys}
            )


def _f(v: float, digits: int = 1) -> str:
    if not math.isfinite(v):
        return "–"
    return f"{v:.{digits}f}"


def _ci(m: float, lo: float, hi: float, digits: int = 1) -> str:
    if not math.isfinite(m):
        return "–"
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return _f(m, digits)
    return f"{_f(m, digits)} [{_f(lo, digits)}, {_f(hi, digits)}]"


def _reference_cell(r: dict[str, Any]) -> str:
    """The reference's name, with ``✗ k/n`` where it does not bound on k of the n seeds."""
    b, n = r.get("reference_bounds", math.nan), int(r["n_seeds"])
    if not math.isfinite(b) or b >= 1.0:
        return str(r.get("reference", ""))
    return f"{r.get('reference', '')} ✗ {round((1.0 - b) * n)}/{n}"


def negative_regrets(agg: Sequence[dict[str, Any]]) -> list[str]:
    """The rows whose regret is significantly negative (95 % interval below zero): where the reference fails."""
    return [
        f"`{r['scenario']}`/{r['controller']}/{r['observer']} {r['regret_m_per_h']:+.1f} "
        f"[{r['regret_ci_low_m_per_h']:+.1f}, {r['regret_ci_high_m_per_h']:+.1f}] m/h"
        for r in agg
        if math.isfinite(r["regret_ci_high_m_per_h"]) and r["regret_ci_high_m_per_h"] < 0.0
    ]


def _rmse(v: float) -> str:
    if not math.isfinite(v):
        return "–"
    return f"{v:.0f}" if v >= 100 else f"{v:.2g}" if v < 1 else f"{v:.3g}"


def _intro_md(config: dict[str, Any]) -> list[str]:
    """The title and the paragraph saying what the leaderboard's columns are."""
    n = len(config["seeds"])
    return [
        "# Closed-loop observer benchmark",
        "",
        *([SMOKE_TEST.format(n=n), ""] if config["quick"] else []),
        f"{len(config['scenarios'])} scenarios × {len(config['controllers'])} controllers × "
        f"{len(config['observers'])} observers × {n} seeds ({'quick' if config['quick'] else 'full'} run, "
        f"seeds {config['seeds'][0]}–{config['seeds'][-1]}, episodes of {config['duration_desc']}). "
        "The controller acts on the observer's ROP estimate; the rig acts on its sensed signals. "
        "Footage rate = metres drilled / episode time [m/h]. Regret = the reference's footage rate minus the "
        "controller's acting on the observer, same seed; the reference (column `reference`) is the best of the "
        "oracle (a per-layer setpoint schedule planned on the true formation and bit wear of that episode) and "
        "the same controller acting on the truth (`truth`: the observation's estimate rows replaced by the true "
        "ROP, depth and ΔL_dyn, every sensed row unchanged); `✗ k/n` marks a row where the reference does not "
        "bound on k of n seeds. Value of perfect estimation (VPE) = acting on the truth minus acting on the "
        f"observer (the former regret). Means and paired 95 % Student-t intervals over the {n} seeds (n − 1 "
        "degrees of freedom). "
        "`Δ vs kf_paper` = regret − regret of the paper's KF (= footage of kf_paper − footage of the observer), "
        "paired the same way: `worse` / `better` where its interval excludes zero. ROP RMSE against the true ROP "
        "of each 1 s control step, after the first 30 s. Stick-slip time: steps with severity > 0.5. "
        'Cost: mean of `info["cost"]` per step. Rows ranked by footage rate within each (scenario, '
        "controller); `constant_best` (122 kN, 160 rpm) ignores its observation, so its rows differ only in "
        "RMSE (the observers' open-loop accuracy on that trajectory). `true_obs` is the env's `observation=\"true\"`, "
        "which also shows the true WOB instead of the sensed surface WOB.",
        "",
    ]


def _overall_md(ov: Sequence[dict[str, Any]]) -> list[str]:
    """The ``## Overall`` section (none without rows)."""
    if not ov:
        return []
    md = [
        "## Overall",
        "",
        "Over the (scenario, controller) groups of the observation-driven controllers: mean rank by "
        "closed-loop footage rate and by the ROP RMSE of that closed loop (1 = best; `truth`, `true_obs` not ranked), "
        "mean regret and footage, groups where the regret is significantly larger / smaller than kf_paper's. "
        "Open-loop RMSE rank: mean rank by ROP RMSE under `constant_best`, whose trajectory does not depend on "
        "the observer (the open-loop accuracy ranking on the same scenarios and seeds).",
        "",
        "| observer | footage rank | closed-loop RMSE rank | open-loop RMSE rank | mean regret [m/h] | mean "
        "footage [m/h] | median ROP RMSE [m/h] | worse / better than kf_paper | env-steps/s (in the run) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in ov:
        md.append(
            f"| {r['observer']} | {_f(r['mean_footage_rank'], 2)} | {_f(r['mean_rmse_rank'], 2)} | "
            f"{_f(r['open_loop_rmse_rank'], 2)} | {_f(r['mean_regret_m_per_h'])} | "
            f"{_f(r['mean_footage_rate_m_per_h'])} | {_rmse(r['median_rop_rmse_m_per_h'])} | "
            f"{r['groups_worse_than_kf_paper']} / {r['groups_better_than_kf_paper']} of {r['groups']} | "
            f"{_f(r['median_env_steps_per_s'], 0)} |"
        )
    md.append("")
    return md


def _scenario_md(s: str, rows: Sequence[dict[str, Any]]) -> list[str]:
    """The section of scenario ``s`` (its leaderboard ``rows``)."""
    md = [
        f"## `{s}`",
        "",
        "| controller | rank | observer | footage [m/h] | reference | regret [m/h] (95 % CI) | VPE [m/h] "
        "(95 % CI) | Δ vs kf_paper [m/h] (95 % CI) | ROP RMSE [m/h] | stick-slip [%] | cost |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        d = _ci(
            r["regret_vs_kf_paper_m_per_h"],
            r["regret_vs_kf_paper_m_per_h_ci_low"],
            r["regret_vs_kf_paper_m_per_h_ci_high"],
        )
        tag = f" **{r['vs_kf_paper']}**" if r["vs_kf_paper"] in ("worse", "better") else ""
        vpe = "value_of_perfect_estimation_m_per_h"
        md.append(
            f"| {r['controller']} | {r['footage_rank']:g} | {r['observer']} | "
            f"{_f(r['footage_rate_m_per_h'])} | {_reference_cell(r)} | "
            f"{_ci(r['regret_m_per_h'], r['regret_ci_low_m_per_h'], r['regret_ci_high_m_per_h'])} | "
            f"{_ci(r[vpe], r[vpe + '_ci_low'], r[vpe + '_ci_high'])} | {d}{tag} | {_rmse(r['rop_rmse_m_per_h'])} | {_f(100 * r['stick_slip_time_frac'])} | "
            f"{r['cost']:.3f} |"
        )
    md.append("")
    return md


def write_tables(
    out: Path,
    rows: Sequence[dict[str, Any]],
    agg: Sequence[dict[str, Any]],
    ov: Sequence[dict[str, Any]],
    config: dict[str, Any],
    summary: str = "",
) -> None:
    """``runs.csv`` (one row per cell), ``leaderboard.csv`` / ``leaderboard.md`` and ``overall.csv``."""
    # per cell at full precision (the leaderboard can be rebuilt from it exactly: aggregate(rows))
    _write_csv(out / "runs.csv", rows, ["scenario", "controller", "observer", "seed", *METRICS], digits=17)
    _write_csv(out / "leaderboard.csv", agg, LEADERBOARD_COLUMNS)
    _write_csv(out / "overall.csv", ov, OVERALL_COLUMNS)
    md = _intro_md(config)
    if summary:
        md += ["## Summary", "", summary, ""]
    md += _overall_md(ov)
    for s in dict.fromkeys(r["scenario"] for r in agg):
        md += _scenario_md(s, [r for r in agg if r["scenario"] == s])
    write_text(out / "leaderboard.md", "\n".join(md))


#: the first line of every output of a --quick run
SMOKE_TEST = (
    "**Quick run: a smoke test of the pipeline (n = {n} seeds of short episodes), not for inference.** Means "
    "only: no confidence intervals, significance tags or rank correlations; run without --quick for those."
)


def _find(agg: Sequence[dict[str, Any]], s: str, c: str, o: str) -> dict[str, Any] | None:
    return next((r for r in agg if (r["scenario"], r["controller"], r["observer"]) == (s, c, o)), None)


def _spearman(a: Sequence[float], b: Sequence[float]) -> float:
    if len(a) < 3:
        return math.nan
    from scipy import stats

    return float(stats.spearmanr(a, b).statistic)


def summary_paragraph(
    agg: Sequence[dict[str, Any]], ov: Sequence[dict[str, Any]], config: dict[str, Any]
) -> str:
    """What the run says, from its numbers: where acting on raw ROP costs significantly more than acting on the
    paper's KF, and how the closed-loop ranking compares with the RMSE ranking."""

    quick = bool(config.get("quick"))
    parts = [SMOKE_TEST.format(n=len(config["seeds"]))] if quick else []
    scen = list(dict.fromkeys(r["scenario"] for r in agg))
    ctrl = [c for c, driven in driven_controllers(agg, config).items() if driven]
    if not quick:
        neg = negative_regrets(agg)
        refs = sorted({str(r.get("reference", "")) for r in agg} - {""})
        parts.append(
            f"Reference ({', '.join(refs) or 'none'}): "
            + ("no row has a significantly negative regret." if not neg else
               f"significantly negative regret (the reference does not bound) in {len(neg)} rows: {'; '.join(neg)}.")
        )  # fmt: skip
    if not quick and any(r["observer"] == RAW for r in agg) and any(r["observer"] == REFERENCE for r in agg):
        found: dict[str, list[str]] = {"worse": [], "better": [], "same": []}
        for s in scen:
            for c in ctrl:
                r = _find(agg, s, c, RAW)
                if r is None or r["vs_kf_paper"] not in found:
                    continue
                found[r["vs_kf_paper"]].append(
                    f"`{s}`/{c} {r['regret_vs_kf_paper_m_per_h']:+.1f} m/h "
                    f"[{r['regret_vs_kf_paper_m_per_h_ci_low']:+.1f}, {r['regret_vs_kf_paper_m_per_h_ci_high']:+.1f}]"
                )
        n = len(config["seeds"])
        total = sum(len(v) for v in found.values())
        parts.append(
            f"Regret of acting on raw measured-depth ROP (`raw`) minus acting on the paper's KF, paired over {n} "
            f"seeds: significantly larger (95 % interval above zero) in {len(found['worse'])} of {total} "
            "(scenario, controller) groups" + (f": {'; '.join(found['worse'])}." if found["worse"] else ".")
        )
        if found["better"]:
            parts.append(f"Significantly smaller: {'; '.join(found['better'])}.")
        if found["same"]:
            parts.append(f"Not significant: {'; '.join(found['same'])}.")
    if ov:
        by_fr = [r["observer"] for r in ov]
        by_rmse = [r["observer"] for r in sorted(ov, key=lambda r: r["mean_rmse_rank"])]
        text = (
            f"Ranked by closed-loop footage rate (mean rank over the observation-driven groups): "
            f"{', '.join(by_fr)}; by the ROP RMSE of those closed loops: {', '.join(by_rmse)}"
        )
        rho = (
            math.nan
            if quick
            else _spearman([r["mean_footage_rank"] for r in ov], [r["mean_rmse_rank"] for r in ov])
        )
        if math.isfinite(rho):
            text += f" (Spearman ρ {rho:.2f})"
        ol = [r for r in ov if math.isfinite(r["open_loop_rmse_rank"])]
        if ol:
            by_ol = [r["observer"] for r in sorted(ol, key=lambda r: r["open_loop_rmse_rank"])]
            rho_ol = (
                math.nan if quick
                else _spearman([r["mean_footage_rank"] for r in ol], [r["open_loop_rmse_rank"] for r in ol])
            )  # fmt: skip
            text += f"; by open-loop RMSE (under constant_best): {', '.join(by_ol)}"
            if math.isfinite(rho_ol):
                text += f" (Spearman ρ with the footage ranking {rho_ol:.2f})"
        parts.append(text + ".")
    return " ".join(parts)


OBS_COLOURS = {
    "kf_paper": "C0",
    "kf_tuned": "C1",
    "kf_no_dyn": "C2",
    "ukf": "C4",
    "alpha_beta": "C5",
    "measured": "C7",
    "raw": "C3",
}


def _colour(o: str, k: int) -> str:
    return OBS_COLOURS.get(o, f"C{(k + 8) % 10}")


def write_figures(
    out: Path, agg: Sequence[dict[str, Any]], config: dict[str, Any], prefix: str = ""
) -> list[str]:
    """``<prefix>regret.png`` (regret per observer with its paired 95 % interval, one panel per scenario ×
    observation-driven controller) and ``<prefix>regret_vs_rmse.png``; returns the file names."""
    scen = list(dict.fromkeys(r["scenario"] for r in agg))
    ctrl = [c for c, driven in driven_controllers(agg, config).items() if driven]
    observers = [o for o in config["observers"] if o not in ORACLES]
    written: list[str] = []
    if not ctrl or not observers:
        return written
    fig = _regret_figure(agg, scen, ctrl, observers, config)
    fig.tight_layout(rect=(0.0, 0.03, 1.0, 0.97))
    save_figure(fig, out, f"{prefix}regret.png", written, tight=False)
    fig = _regret_vs_rmse_figure(agg, scen, ctrl, observers, len(config["seeds"]))
    save_figure(fig, out, f"{prefix}regret_vs_rmse.png", written)
    return written


def _regret_figure(
    agg: Sequence[dict[str, Any]],
    scen: Sequence[str],
    ctrl: Sequence[str],
    observers: Sequence[str],
    config: dict[str, Any],
) -> Any:
    """Regret per observer with its paired 95 % interval: a row of panels per controller, a column per scenario."""
    from drill_env.render.figures import plt_figure

    n = len(config["seeds"])
    fig, axes = plt_figure(
        len(ctrl), len(scen), figsize=(3.3 * len(scen) + 1.2, 0.32 * len(observers) * len(ctrl) + 1.6),
        sharey=True, sharex=True,  # one regret scale for every panel: bars compare across scenarios
    )  # fmt: skip
    y = np.arange(len(observers))[::-1]
    for i, c in enumerate(ctrl):
        for j, s in enumerate(scen):
            ax = axes[i, j]
            for k, o in enumerate(observers):
                r = _find(agg, s, c, o)
                if r is None:
                    continue
                m, lo, hi = r["regret_m_per_h"], r["regret_ci_low_m_per_h"], r["regret_ci_high_m_per_h"]
                err = [[m - lo], [hi - m]] if math.isfinite(lo) else None
                worse = r["vs_kf_paper"] == "worse"
                ax.barh(
                    y[k], m, xerr=err, color=_colour(o, k), capsize=2.5, height=0.7,
                    hatch="//" if worse else None, edgecolor="k" if worse else None, linewidth=0.5,
                )  # fmt: skip
            ax.axvline(0.0, color="k", lw=0.8)
            ax.grid(True, axis="x", alpha=0.3)
            if i == 0:
                ax.set_title(s, fontsize=10)
            if j == 0:
                ax.set_ylabel(c, fontsize=10)
                ax.set_yticks(y, observers, fontsize=8)
            if i == len(ctrl) - 1:
                ax.set_xlabel("regret [m/h]", fontsize=9)
            ax.tick_params(axis="x", labelsize=8)
    fig.suptitle(
        f"Regret: footage rate of the reference (best of oracle and truth-fed) − acting on the observer (n = {n} seeds)",
        fontsize=11,
    )
    fig.text(
        0.5, 0.005, "quick run: a smoke test, means only, not for inference" if config["quick"] else
        "whiskers: paired 95 % t-interval over seeds; hatched: regret significantly larger than the "
        "paper's KF (kf_paper) on the same seeds", ha="center", fontsize=8,
    )  # fmt: skip
    return fig


def _regret_vs_rmse_figure(
    agg: Sequence[dict[str, Any]], scen: Sequence[str], ctrl: Sequence[str], observers: Sequence[str], n: int
) -> Any:
    """Regret against ROP RMSE, a panel per controller: does the more accurate observer drill more?"""
    from matplotlib.patches import Patch

    from drill_env.render.figures import plt_figure

    fig, axes = plt_figure(1, len(ctrl), figsize=(5.2 * len(ctrl) + 2.2, 4.4), sharex=True, sharey=True)
    markers = "osD^v<>pPX*hH"
    for i, c in enumerate(ctrl):
        ax = axes[0, i]
        for j, s in enumerate(scen):
            for k, o in enumerate(observers):
                r = _find(agg, s, c, o)
                if r is None or not math.isfinite(r["rop_rmse_m_per_h"]):
                    continue
                ax.scatter(
                    max(r["rop_rmse_m_per_h"], 1e-2), r["regret_m_per_h"], color=_colour(o, k),
                    marker=markers[j % len(markers)], s=40, edgecolors="k", linewidths=0.4, zorder=3,
                )  # fmt: skip
        ax.set(
            xscale="log", xlabel="ROP RMSE of what the controller read [m/h]", ylabel="regret [m/h]", title=c
        )
        ax.axhline(0.0, color="k", lw=0.8)
        ax.grid(True, which="both", alpha=0.3)
    handles = [Patch(color=_colour(o, k), label=o) for k, o in enumerate(observers)] + [
        axes[0, 0].scatter([], [], color="w", edgecolors="k", marker=markers[j % len(markers)], label=s)
        for j, s in enumerate(scen)
    ]
    axes[0, -1].legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
    fig.suptitle(f"Regret against estimation error (mean over {n} seeds per point)", fontsize=11)
    return fig
