"""Leaderboard tables (CSV, Markdown), the summary paragraph and the figures of an observer benchmark run."""

from __future__ import annotations

import csv
import math
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.atomicio import atomic_open, write_text
from drill_env.estimation.observers import DESCRIPTIONS, make_observer
from drill_env.observer_bench.figures import save_figure
from drill_env.observer_bench.runner import METRICS
from drill_env.observer_bench.scenarios import SCENARIOS
from drill_env.published import fmt_cell

__all__ = ["aggregate", "overall", "summary_paragraph", "write_figures", "write_tables"]

OFFLINE = frozenset(n for n in DESCRIPTIONS if make_observer(n, 0.01).offline)


def aggregate(rows: Sequence[dict]) -> list[dict]:
    """Mean over seeds of every metric, per (scenario, observer), in first-seen order."""
    groups: dict[tuple[str, str], list[dict]] = defaultdict(list)
    for r in rows:
        groups[(r["scenario"], r["observer"])].append(r)
    out = []
    for (s, o), rs in groups.items():
        row = {"scenario": s, "observer": o, "n_seeds": len(rs)}
        for m in METRICS:
            v = np.array([r[m] for r in rs], dtype=float)
            row[m] = (
                float(np.mean(v))
                if np.all(np.isfinite(v))
                else (float(np.nanmean(v)) if np.any(np.isfinite(v)) else math.nan)
            )
        out.append(row)
    return out


def overall(agg: Sequence[dict]) -> list[dict]:
    """Per observer: geometric mean over scenarios of ROP RMSE / the best causal observer's, mean rank among
    the causal observers (the offline smoother is not ranked), median lag and cost; sorted best first."""
    by_s: dict[str, dict[str, dict]] = defaultdict(dict)
    for r in agg:
        by_s[r["scenario"]][r["observer"]] = r
    observers = list(dict.fromkeys(r["observer"] for r in agg))
    ratios: dict[str, list[float]] = defaultdict(list)
    ranks: dict[str, list[float]] = defaultdict(list)
    for rows in by_s.values():
        causal = {o: r["rop_rmse_m_per_h"] for o, r in rows.items() if o not in OFFLINE}
        best = min(causal.values()) if causal else math.nan
        order = sorted(causal, key=causal.__getitem__)
        for o, r in rows.items():
            ratios[o].append(r["rop_rmse_m_per_h"] / best)
            if o in causal:
                ranks[o].append(order.index(o) + 1)
    out = []
    for o in observers:
        rs = [r for rows in by_s.values() for oo, r in rows.items() if oo == o]
        out.append(
            {
                "observer": o,
                "offline": o in OFFLINE,
                "rmse_ratio_geomean": float(np.exp(np.mean(np.log(ratios[o])))),
                "mean_rank": float(np.mean(ranks[o])) if ranks[o] else math.nan,
                "median_rop_rmse_m_per_h": float(np.median([r["rop_rmse_m_per_h"] for r in rs])),
                "median_lag_s": float(np.median([r["lag_s"] for r in rs])),
                "median_depth_rmse_m": float(np.median([r["depth_rmse_m"] for r in rs])),
                "median_nees": float(np.nanmedian([r["nees"] for r in rs]))
                if any(np.isfinite(r["nees"]) for r in rs)
                else math.nan,
                "median_cost_us_per_step": float(np.median([r["cost_us_per_step"] for r in rs])),
                "description": DESCRIPTIONS.get(o, ""),
            }
        )
    out.sort(key=lambda r: (r["offline"], r["rmse_ratio_geomean"]))
    return out


def _fmt(v: object, digits: int = 3) -> str:
    if isinstance(v, bool):
        return "yes" if v else ""
    if isinstance(v, (int, np.integer)):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            return "–"
        a = abs(v)
        if a >= 1000:
            return f"{v:.0f}"
        if a >= 100:
            return f"{v:.1f}"
        return f"{v:.{digits}g}"
    return str(v)


def _write_csv(path: Path, rows: Sequence[dict], keys: Sequence[str]) -> None:
    with atomic_open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(keys), extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k) for k in keys})


def _pivot_md(agg: Sequence[dict], metric: str, observers: Sequence[str], scenarios: Sequence[str]) -> str:
    cell = {(r["observer"], r["scenario"]): r[metric] for r in agg}
    lines = ["| observer | " + " | ".join(scenarios) + " |", "|---" * (len(scenarios) + 1) + "|"]
    for o in observers:
        vals = [cell.get((o, s), math.nan) for s in scenarios]
        causal = [
            min(cell[(oo, s)] for oo in observers if (oo, s) in cell and oo not in OFFLINE) for s in scenarios
        ]
        txt = [
            (f"**{_fmt(v)}**" if (metric == "rop_rmse_m_per_h" and o not in OFFLINE and v == b) else _fmt(v))
            for v, b in zip(vals, causal)
        ]
        lines.append(f"| {o} | " + " | ".join(txt) + " |")
    return "\n".join(lines)


def write_tables(
    out: Path, rows: Sequence[dict], agg: Sequence[dict], ov: Sequence[dict], config: dict
) -> None:
    """``runs.csv`` (per seed), ``leaderboard.csv`` (mean over seeds), ``leaderboard_overall.csv`` and
    ``leaderboard.md``."""
    keys = ["scenario", "seed", "observer", *METRICS]
    _write_csv(out / "runs.csv", rows, keys)
    _write_csv(out / "leaderboard.csv", agg, ["scenario", "observer", "n_seeds", *METRICS])
    okeys = list(ov[0]) if ov else []
    _write_csv(out / "leaderboard_overall.csv", ov, okeys)
    scenarios = list(dict.fromkeys(r["scenario"] for r in agg))
    observers = [r["observer"] for r in ov]
    md = [
        "# Observer benchmark leaderboard",
        "",
        f"{len(observers)} observers × {len(scenarios)} scenarios × {len(config['seeds'])} seed(s) "
        f"({'quick' if config['quick'] else 'full'} run; seeds {config['seeds']}; tuning used seeds "
        f"{config['train_seeds']}). ROP in m/h against the 1 s mean of the true bit velocity, scored after "
        "each scenario's settling time. `ratio` = geometric mean over scenarios of the ROP RMSE divided by "
        "the best causal observer's; `rank` = mean rank among the causal observers (the RTS smoother is "
        "offline, not ranked); lag > 0 means the estimate lags; NEES on (ROP, Δz_bit), 1 = consistent. "
        f"Cost is timed inside the {config.get('workers') or 'CPU-count'} worker process(es) running side by side; "
        "`benchmarks/bench_observers.py` times one process alone.",
        "",
        "## Overall",
        "",
        "| observer | ratio | rank | median RMSE [m/h] | median lag [s] | median depth RMSE [m] "
        "| median NEES | cost [µs/step] | description |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in ov:
        name = f"{r['observer']} (offline)" if r["offline"] else r["observer"]
        md.append(
            f"| {name} | {_fmt(r['rmse_ratio_geomean'])} | {_fmt(r['mean_rank'])} | "
            f"{_fmt(r['median_rop_rmse_m_per_h'])} | {_fmt(r['median_lag_s'])} | "
            f"{_fmt(r['median_depth_rmse_m'])} | "
            f"{_fmt(r['median_nees'])} | {_fmt(r['median_cost_us_per_step'])} | {r['description']} |"
        )
    sections = (
        ("ROP RMSE [m/h] (bold: best causal)", "rop_rmse_m_per_h"),
        ("ROP MAE [m/h]", "rop_mae_m_per_h"),
        ("ROP bias [m/h]", "rop_bias_m_per_h"),
        ("Lag [s] (cross-correlation peak)", "lag_s"),
        ("Depth-error RMSE [m] (Δz_bit)", "depth_rmse_m"),
        ("NEES (ROP, Δz_bit; 1 = consistent)", "nees"),
        ("NIS (1 = consistent)", "nis"),
        ("Cost [µs/step]", "cost_us_per_step"),
    )
    for title, m in sections:
        md += ["", f"## {title}", "", _pivot_md(agg, m, observers, scenarios)]
    md += ["", "## Scenarios", ""]
    md += [f"* `{s}`: {SCENARIOS[s].description}" for s in scenarios]
    write_text(out / "leaderboard.md", "\n".join(md) + "\n")


def _get(agg: Sequence[dict], scenario: str, observer: str, metric: str) -> float:
    for r in agg:
        if r["scenario"] == scenario and r["observer"] == observer:
            return float(r[metric])
    return math.nan


def summary_paragraph(agg: Sequence[dict], ov: Sequence[dict], config: dict) -> str:
    """A short paragraph of what the leaderboard says, written from this run's numbers."""
    if not ov:
        return ""
    causal = [r for r in ov if not r["offline"]]
    if not causal:
        return ""
    names = {r["observer"]: r for r in ov}
    scen = list(dict.fromkeys(r["scenario"] for r in agg))
    best = causal[0]
    run = "quick" if config["quick"] else "full"
    parts = [
        f"Over {len(scen)} scenarios × {len(config['seeds'])} seed(s) ({run} run), the best causal ROP "
        f"observer is **{best['observer']}**: its ROP RMSE is {best['rmse_ratio_geomean']:.2f}× the "
        f"per-scenario best (geometric mean), median lag {best['median_lag_s']:.1f} s, "
        f"{best['median_cost_us_per_step']:.0f} µs/step."
        + (" Quick run: a smoke test (short scenarios), not for inference." if config["quick"] else "")
    ]
    close = [
        r["observer"] for r in causal[1:] if r["rmse_ratio_geomean"] <= 1.05 * best["rmse_ratio_geomean"]
    ]
    if close:
        parts.append(f"Within 5 % of it: {', '.join(f'`{c}`' for c in close)}.")
    if "kf_paper" in names and "kf_tuned" in names:
        p, t = names["kf_paper"], names["kf_tuned"]
        parts.append(
            f"The paper's KF with its own Q/R scores {p['rmse_ratio_geomean']:.2f}× (mean rank "
            f"{p['mean_rank']:.1f}); with Q tuned on separate training seeds, {t['rmse_ratio_geomean']:.2f}× "
            f"(rank {t['mean_rank']:.1f}; median lag {p['median_lag_s']:.1f} s → {t['median_lag_s']:.1f} s)."
        )
    if "raw_diff_md" in names and "raw_diff_corrected" in names:
        s0 = "steady" if "steady" in scen else scen[0]
        a = _get(agg, s0, "raw_diff_md", "rop_rmse_m_per_h")
        b = _get(agg, s0, "raw_diff_corrected", "rop_rmse_m_per_h")
        parts.append(
            f"Sample-to-sample differentiation is unusable at 100 Hz ({a:.0f} m/h RMSE on measured depth in "
            f"`{s0}`, {b:.0f} m/h on the elongation-corrected depth, which adds the ΔL_dyn channel's noise)."
        )
    if "kf_no_dyn" in names and "kf_tuned" in names:
        nd, kt = names["kf_no_dyn"], names["kf_tuned"]

        def cmp(u: float, v: float, lower: str, higher: str) -> str:
            return "about the same as" if abs(u / v - 1.0) < 0.1 else (lower if u < v else higher)

        da, db = 1e3 * nd["median_depth_rmse_m"], 1e3 * kt["median_depth_rmse_m"]
        parts.append(
            f"Without the dynamic-elongation channel (`kf_no_dyn`) the ROP score is "
            f"{cmp(nd['rmse_ratio_geomean'], kt['rmse_ratio_geomean'], 'better than', 'worse than')} the tuned "
            f"4-state KF's ({nd['rmse_ratio_geomean']:.2f}× vs {kt['rmse_ratio_geomean']:.2f}×) and the median "
            f"depth error {cmp(da, db, 'smaller than', 'larger than')} it ({da:.1f} mm vs {db:.1f} mm)."
        )
    extra = []
    for o, label in (("ukf", "UKF"), ("pf", "particle filter"), ("kf_adaptive", "adaptive KF"), ("kf_steady",
                     "steady-state KF")):  # fmt: skip
        if o in names:
            r = names[o]
            extra.append(
                f"{label} {r['rmse_ratio_geomean']:.2f}× at {r['median_cost_us_per_step']:.0f} µs/step"
            )
    if extra:
        parts.append("Others: " + "; ".join(extra) + ".")
    best_in = {s: min(_get(agg, s, o["observer"], "rop_rmse_m_per_h") for o in causal) for s in scen}
    worst = sorted(scen, key=lambda s: -best_in[s])[:2]
    parts.append("Hardest: " + " and ".join(f"`{s}` (best causal {best_in[s]:.1f} m/h)" for s in worst) + ".")
    if "rts" in names:
        r = names["rts"]
        parts.append(
            f"The offline RTS smoother (the same model run forwards and backwards) reaches "
            f"{r['rmse_ratio_geomean']:.2f}× the best causal observer with median lag "
            f"{r['median_lag_s']:.1f} s: "
            "what a causal filter gives up to latency."
        )
    return " ".join(parts)


def plain_log_ticks(ax: Any) -> None:
    """Log axes labelled 1, 2, 5, 10, 20, 50, … in plain numbers (not 2×10¹), minor ticks unlabelled."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:,.10g}"))
        axis.set_minor_formatter(NullFormatter())


def write_figures(out: Path, rows: Sequence[dict], agg: Sequence[dict], ov: Sequence[dict]) -> list[str]:
    """``rop_rmse_heatmap.png``, ``accuracy_vs_cost.png`` and ``traces_<scenario>.png``; returns the names."""
    from drill_env.render.figures import plt_figure

    written: list[str] = []
    scenarios = list(dict.fromkeys(r["scenario"] for r in agg))
    observers = [r["observer"] for r in ov]
    cell = {(r["observer"], r["scenario"]): r["rop_rmse_m_per_h"] for r in agg}
    M = np.array([[cell.get((o, s), np.nan) for s in scenarios] for o in observers])
    fig, axes = plt_figure(1, 1, figsize=(1.2 * len(scenarios) + 3, 0.45 * len(observers) + 1.8))
    ax = axes[0, 0]
    im = ax.imshow(np.log10(M), aspect="auto", cmap="viridis_r")
    for i in range(M.shape[0]):
        for j in range(M.shape[1]):
            dark = np.log10(M[i, j]) > np.nanmean(np.log10(M))
            ax.text(
                j,
                i,
                fmt_cell(float(M[i, j]), "sig3"),
                ha="center",
                va="center",
                fontsize=7,
                color="w" if dark else "k",
            )
    ax.set_xticks(range(len(scenarios)), scenarios, rotation=30, ha="right", fontsize=8)
    ax.set_yticks(range(len(observers)), observers, fontsize=8)
    ax.set_title("ROP RMSE [m/h], three significant digits (colour: log10 of the RMSE)")
    fig.colorbar(im, ax=ax, label="log10 RMSE [m/h]")
    save_figure(fig, out, "rop_rmse_heatmap.png", written)

    # one marker + colour per observer and a legend (best first) instead of annotations, which overlap where
    # observers cluster (the KF variants sit within a few µs and a few per cent of each other)
    fig, axes = plt_figure(1, 1, figsize=(10, 5.5))
    ax = axes[0, 0]
    markers = "osD^v<>pPX*hH"
    for k, r in enumerate(ov):
        ax.scatter(
            r["median_cost_us_per_step"], r["rmse_ratio_geomean"], s=55, marker=markers[k % len(markers)],
            color=f"C{k % 10}", edgecolors="k", linewidths=0.5, zorder=3,
            label=f"{k + 1}. {r['observer']}{' (offline)' if r['observer'].startswith('rts') else ''}: "
            f"{r['rmse_ratio_geomean']:.2f}×, {r['median_cost_us_per_step']:.1f} µs",
        )  # fmt: skip
    ax.set(
        xscale="log", yscale="log", xlabel="cost [µs/step]", ylabel="ROP RMSE / best causal (geometric mean)"
    )
    ax.set_title("Accuracy vs cost (lower left is better)")
    plain_log_ticks(ax)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, title="ranked by accuracy")
    save_figure(fig, out, "accuracy_vs_cost.png", written)

    show = ("savgol", "alpha_beta", "kf_paper", "kf_tuned", "kf_no_dyn", "ukf", "pf", "rts")
    traced: dict[str, dict[str, dict]] = defaultdict(dict)
    for r in rows:
        if "trace_t" in r:
            traced[r["scenario"]][r["observer"]] = r
    for s, by_o in traced.items():
        fig, axes = plt_figure(1, 1, figsize=(12, 4.5))
        ax = axes[0, 0]
        any_r = next(iter(by_o.values()))
        ax.plot(any_r["trace_t"], any_r["trace_true_m_per_h"], "k", lw=1.6, label="true (1 s mean)")
        for o in show:
            if o in by_o:
                ax.plot(by_o[o]["trace_t"], by_o[o]["trace_rop_m_per_h"], lw=0.9, label=o)
        tr = any_r["trace_true_m_per_h"]
        lo, hi = np.nanpercentile(tr, [1, 99])
        pad = 0.3 * (hi - lo) + 5.0
        ax.set(xlabel="time [s]", ylabel="ROP [m/h]", ylim=(lo - pad, hi + pad), title=f"ROP estimates: {s}")
        ax.legend(fontsize=7, ncol=3)
        save_figure(fig, out, f"traces_{s}.png", written)
    return written
