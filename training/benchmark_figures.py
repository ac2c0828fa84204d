"""The figures of :mod:`training.benchmark`: ``benchmark_performance_profiles.png`` (a panel per evaluation
scenario) and ``benchmark_learning_curves.png`` (a panel per training scenario), every agent in one colour and
line style across both. Every name here is also importable from :mod:`training.benchmark`."""

from __future__ import annotations

import itertools
import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.atomicio import savefig
from training.benchmark_runs import SCENARIO_ENV_IDS
from training.benchmark_stats import _conf_int, _stratified

# colour families: one per algorithm (the shade and the line style then say the training scenario), one colour and
# one dash pattern per classical baseline; the oracle black and dotted. A style is a function of the agent's name
# alone, so it is the same in every panel, in both figures and from run to run.
_ALGO_COLOURS = {
    "ppo": "#1f77b4",
    "sac": "#d62728",
    "td3": "#2ca02c",
    "a2c": "#9467bd",
    "recurrent_ppo": "#ff7f0e",
}
_BASELINE_STYLES: dict[str, tuple[str, Any]] = {
    "oracle": ("#000000", (0, (1, 1.5))),
    "constant_best": ("#8c564b", (0, (6, 2))),
    "rop_seeker": ("#e377c2", (0, (3, 1.5))),
    "extremum_seeking": ("#bcbd22", (0, (6, 2, 1, 2))),
    "extremum_seeking_mse": ("#17becf", (0, (6, 2, 1, 2, 1, 2))),
    "mse_founder": ("#7f7f7f", (0, (2, 1.2))),
    "constant": ("#637939", (0, (9, 2, 2, 2))),
    "random": ("#b0b0b0", (0, (4, 1, 1, 1, 1, 1))),
}
_EXTRA_COLOURS = ("#393b79", "#8c6d31", "#843c39", "#7b4173", "#3182bd", "#31a354", "#e6550d", "#636363")
_SCENARIO_LINES: tuple[Any, ...] = (
    "-",
    (0, (7, 1.5, 1.5, 1.5)),
    (0, (4, 1.2)),
    (0, (7, 1.5, 1.5, 1.5, 1.5, 1.5)),
)
_SCENARIO_SHADES = (0.0, 0.45, -0.35, 0.7)  # > 0: mixed with white, < 0: with black


def _shade(colour: str, amount: float) -> tuple[float, float, float]:
    from matplotlib.colors import to_rgb

    rgb = np.asarray(to_rgb(colour))
    mixed = rgb + (1.0 - rgb) * amount if amount >= 0 else rgb * (1.0 + amount)
    return (float(mixed[0]), float(mixed[1]), float(mixed[2]))


def agent_styles(names: Sequence[str]) -> dict[str, dict[str, Any]]:
    """matplotlib line keywords (``color``, ``ls``, ``lw``) of every agent of ``names``, each pair distinct.

    A learned agent ``<algo>@<scenario>`` takes its algorithm's colour, shaded and dashed by its training
    scenario (solid for the first of :data:`SCENARIO_ENV_IDS`); a baseline its own colour and dash pattern;
    a name of neither kind the next unused colour. Line styles keep the curves apart in grey print too.
    """
    learned = [n for n in names if "@" in n and n not in _BASELINE_STYLES]
    scenarios = list(SCENARIO_ENV_IDS) + sorted({n.split("@", 1)[1] for n in learned} - set(SCENARIO_ENV_IDS))
    families = [a for a in sorted({n.split("@", 1)[0] for n in learned}) if a not in _ALGO_COLOURS]
    others = sorted({n for n in names if n not in learned and n not in _BASELINE_STYLES})
    extra = dict(zip([*families, *others], itertools.cycle(_EXTRA_COLOURS), strict=False))
    styles: dict[str, dict[str, Any]] = {}
    for n in names:
        if n in _BASELINE_STYLES:
            colour, ls = _BASELINE_STYLES[n]
            styles[n] = {"color": colour, "ls": ls, "lw": 1.8 if n == "oracle" else 1.4}
        elif n in learned:
            algo, scenario = n.split("@", 1)
            i = scenarios.index(scenario)
            base = _ALGO_COLOURS.get(algo) or extra[algo]
            styles[n] = {
                "color": _shade(base, _SCENARIO_SHADES[i % len(_SCENARIO_SHADES)]),
                "ls": _SCENARIO_LINES[i % len(_SCENARIO_LINES)],
                "lw": 2.0,
            }
        else:
            styles[n] = {"color": extra[n], "ls": (0, (5, 1, 1, 1)), "lw": 1.4}
    return styles


def score_axis(tables: dict[str, np.ndarray], names: Sequence[str], n: int = 161) -> np.ndarray:
    """The thresholds τ of the performance profiles: from min(0, lowest score) to max(1, highest score) of
    ``names`` (with a 3 % margin), so the axis spans every score, those above the oracle's 1 included."""
    v = np.concatenate([np.asarray(tables[k], dtype=np.float64).ravel() for k in names])
    v = v[np.isfinite(v)]
    lo = min(0.0, float(v.min())) if v.size else 0.0
    hi = max(1.0, float(v.max())) if v.size else 1.0
    pad = 0.03 * (hi - lo)
    return np.linspace(lo - pad, hi + pad, n)


def _legend_outside(fig: Any, axes: Any, width_in: float, legend_in: float, bottom: float = 0.0) -> None:
    """One legend for all panels, right of them (the styles are the same in every panel): never over data."""
    seen: dict[str, Any] = {}
    for ax in axes.ravel():
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(lab, h)
    frac = width_in / (width_in + legend_in)
    fig.tight_layout(rect=(0.0, bottom, frac, 1.0))
    fig.legend(list(seen.values()), list(seen), loc="center left", bbox_to_anchor=(frac, 0.55), fontsize=8,
               frameon=False)  # fmt: skip


def make_figures(
    tables: dict[str, np.ndarray], tasks: list[tuple[str, int]], learned: list[str], eval_scenarios: Sequence[str],
    curves: dict[str, dict[str, Any]], out: Path, figure_dir: Path | None, reps: int,
) -> dict[str, str]:  # fmt: skip
    """``benchmark_performance_profiles.png`` (a panel per evaluation scenario), ``benchmark_learning_curves.png``.

    Every agent keeps one colour and line style (:func:`agent_styles`) across the panels and the two figures; the
    τ axis spans the scores (:func:`score_axis`) and is shared by the panels; one legend right of the panels.
    """
    dest = figure_dir or out
    dest.mkdir(parents=True, exist_ok=True)
    show = ["oracle", *learned, *[c for c in ("extremum_seeking", "extremum_seeking_mse", "mse_founder",
                                               "rop_seeker", "constant_best") if c in tables]]  # fmt: skip
    styles = agent_styles([*show, *[g for g in curves if g not in show]])
    names = {"performance profiles": str(dest / "benchmark_performance_profiles.png")}
    _profiles_figure(
        tables, tasks, learned, eval_scenarios, show, styles, reps, names["performance profiles"]
    )
    if curves:
        names["learning curves"] = str(dest / "benchmark_learning_curves.png")
        _curves_figure(curves, styles, names["learning curves"])
    return names


def _profiles_figure(
    tables: dict[str, np.ndarray], tasks: list[tuple[str, int]], learned: list[str], eval_scenarios: Sequence[str],
    show: list[str], styles: dict[str, dict[str, Any]], reps: int, path: str,
) -> None:  # fmt: skip
    from rliable import library as rly

    from drill_env.render.figures import plt_close, plt_figure

    taus = score_axis(tables, show)

    def profile_with_ci(scores: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """rliable's score distribution (fraction of runs × tasks above each τ) and its bootstrap band."""

        def f(x: np.ndarray) -> np.ndarray:
            return np.asarray(rly.score_distributions(x, taus))

        return f(scores), _conf_int(_stratified(scores, task_bootstrap=True), f, min(reps, 500))

    sc_of = np.array([t[0] for t in tasks])
    width = 6.4 * len(eval_scenarios)
    fig, axes = plt_figure(1, len(eval_scenarios), figsize=(width + 2.6, 4.8), sharex=True)
    for j, s in enumerate(eval_scenarios):
        ax = axes[0, j]
        for ref, txt in ((0.0, "random = 0"), (1.0, "oracle = 1")):
            ax.axvline(ref, color="0.35", lw=0.8, zorder=0)
            ax.text(ref, 1.035, txt, ha="center", va="bottom", fontsize=7, color="0.25")
        for k in show:
            scores = np.asarray(tables[k][:, sc_of == s], dtype=np.float64)
            if k in learned:  # a band for the learned agents only: the baselines' (held-out seeds) hid them
                prof, ci = profile_with_ci(scores)
                ax.fill_between(taus, ci[0], ci[1], color=styles[k]["color"], alpha=0.12, lw=0)
            else:
                prof = np.asarray(rly.score_distributions(scores, taus))
            lab = f"{k} ({tables[k].shape[0]} runs)" if k in learned else k
            ax.plot(taus, prof, label=lab, **styles[k])
        ax.set(xlabel="normalised score τ  (0 = random, 1 = oracle)", ylabel="fraction of runs × seeds with score > τ",
               ylim=(-0.02, 1.1), xlim=(taus[0], taus[-1]))  # fmt: skip
        ax.set_title(
            f"performance profile, evaluated on '{s}' ({int((sc_of == s).sum())} held-out seeds)", pad=14
        )
        ax.grid(alpha=0.3)
    caption = textwrap.wrap(
        "lines: score distributions (rliable); bands (learned agents): 95 % stratified-bootstrap intervals over "
        "training seeds and held-out seeds. Learned agents: colour = algorithm, shade and line style = training scenario; thin broken "
        "lines: classical baselines; dotted black: the oracle.",
        width=int(14 * (width + 2.6)),
    )
    fig.text(0.5, 0.005, "\n".join(caption), ha="center", va="bottom", fontsize=8)
    _legend_outside(fig, axes, width, 2.6, bottom=(0.1 + 0.14 * len(caption)) / 4.8)
    savefig(fig, path, dpi=110)
    plt_close(fig)


def _curves_figure(curves: dict[str, dict[str, Any]], styles: dict[str, dict[str, Any]], path: str) -> None:
    from drill_env.render.figures import plt_close, plt_figure

    trains = sorted({g.split("@")[1] for g in curves})
    width = 6.4 * len(trains)
    fig, axes = plt_figure(1, len(trains), figsize=(width + 3.2, 4.4))
    for j, ts in enumerate(trains):
        ax = axes[0, j]
        for g, c in curves.items():
            if g.split("@")[1] != ts:
                continue
            x = np.asarray(c["timesteps"]) / 1e3
            fewest = min(c["runs_per_point"])
            lab = (
                f"{g} ({c['runs']} seeds)"
                if fewest == c["runs"]
                else f"{g} ({fewest}–{c['runs']} seeds per point)"
            )
            ax.plot(x, c["iqm"], marker="o", ms=3, label=lab, **styles[g])
            ax.fill_between(x, c["lo"], c["hi"], color=styles[g]["color"], alpha=0.15, lw=0)
        ax.set(xscale="log", xlabel="training env steps [thousands, log scale]",
               ylabel=f"validation return (mean of {c['episodes']} episodes)",
               title=f"trained on '{ts}': IQM over training seeds, 95 % bootstrap CI")  # fmt: skip
        ax.grid(alpha=0.3)
    _legend_outside(fig, axes, width, 3.2)
    savefig(fig, path, dpi=110)
    plt_close(fig)
