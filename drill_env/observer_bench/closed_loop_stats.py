"""The leaderboard of the closed-loop observer benchmark (:mod:`drill_env.observer_bench.closed_loop`): means
over seeds, the regret against the reference with paired Student-t intervals (:func:`aggregate`) and the ranking
over (scenario, controller) groups (:func:`overall`)."""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from typing import Any

import numpy as np

from drill_env.observer_bench.closed_loop_names import METRICS, ORACLE, ORACLES, REFERENCE, TRUTH

__all__ = ["aggregate", "driven_controllers", "finite_mean", "overall", "paired_t_interval", "t_interval"]


def finite_mean(x: Sequence[float] | np.ndarray) -> tuple[np.ndarray, float]:
    """The finite values of ``x`` (float64) and their mean (NaN when there are none)."""
    v = np.asarray(x, dtype=np.float64)
    v = v[np.isfinite(v)]
    return v, float(v.mean()) if v.size else math.nan


def t_interval(x: Sequence[float] | np.ndarray, level: float = 0.95) -> tuple[float, float]:
    """Mean and half-width of the Student-t confidence interval of the mean of the finite values of ``x`` (n − 1
    degrees of freedom; NaN half-width for fewer than 2 values; also :func:`training.evaluate.t_interval`)."""
    v, m = finite_mean(x)
    if v.size < 2:
        return m, math.nan
    from scipy import stats

    return m, float(stats.t.ppf(0.5 + level / 2.0, v.size - 1) * v.std(ddof=1) / math.sqrt(v.size))


def paired_t_interval(d: Sequence[float], level: float = 0.95) -> tuple[float, float, float]:
    """(mean, low, high): the Student-t interval (:func:`t_interval`) of the mean of paired differences ``d``.
    One value: (d, NaN, NaN); all equal: a zero-width interval."""
    m, half = t_interval(d, level)
    return m, m - half, m + half


def _reference(
    oracle: dict[int, dict[str, Any]], truth: dict[int, dict[str, Any]], seeds: Sequence[int]
) -> tuple[dict[int, float], str]:
    """The reference footage per seed (the best of the oracle's and the truth-fed run's) and its name."""
    key = "footage_rate_m_per_h"
    ref, which = {}, set()
    for k in seeds:
        o = oracle[k][key] if k in oracle else -math.inf
        t = truth[k][key] if k in truth else -math.inf
        if math.isfinite(max(o, t)):
            ref[k] = max(o, t)
            which.add(ORACLE if o >= t else TRUTH)
    name = "" if not which else which.pop() if len(which) == 1 else f"max({ORACLE}, {TRUTH})"
    return ref, name


def _paired(d: Sequence[float], n: int, intervals: bool) -> tuple[float, float, float]:
    """Mean and paired interval of ``d`` when it has one value per seed (``n``), else NaNs; intervals NaN when
    not ``intervals``."""
    if len(d) != n:
        return (math.nan,) * 3
    m, lo, hi = paired_t_interval(d)
    return (m, lo, hi) if intervals else (m, math.nan, math.nan)


def aggregate(rows: Sequence[dict[str, Any]], intervals: bool = True) -> list[dict[str, Any]]:
    """The leaderboard: one row per (scenario, controller, observer) (the ``oracle`` reference episodes are not
    rows), means over seeds, the regret against the reference, the value of perfect estimation and the regret
    difference against ``kf_paper`` with paired 95 % t-intervals (module docstring), ranked within each
    (scenario, controller) by footage rate (best first; rank 1 = most metres; ties share the mean rank).

    ``intervals`` False (``--quick``, a smoke test): the means only, every interval NaN and no significance tag.
    """
    by: dict[tuple[str, str, str], dict[int, dict[str, Any]]] = defaultdict(dict)
    oracle: dict[str, dict[int, dict[str, Any]]] = defaultdict(dict)
    for r in rows:
        if r["controller"] == ORACLE:
            oracle[r["scenario"]][int(r["seed"])] = r
        else:
            by[(r["scenario"], r["controller"], r["observer"])][int(r["seed"])] = r
    out: list[dict[str, Any]] = []
    groups = list(dict.fromkeys((s, c) for s, c, _ in by))
    fkey, key = "footage_rate_m_per_h", "regret_vs_kf_paper_m_per_h"
    for s, c in groups:
        truth = by.get((s, c, TRUTH), {})
        kf = by.get((s, c, REFERENCE), {})
        group = []
        for (s2, c2, o), per in by.items():
            if (s2, c2) != (s, c):
                continue
            seeds = sorted(per)
            row: dict[str, Any] = {"scenario": s, "controller": c, "observer": o, "n_seeds": len(seeds)}
            for m in METRICS:
                row[m] = float(np.mean([per[k][m] for k in seeds]))
            fr = {k: per[k][fkey] for k in seeds}
            ref, row["reference"] = _reference(oracle.get(s, {}), truth, seeds)
            row["reference_footage_m_per_h"] = float(np.mean(list(ref.values()))) if ref else math.nan
            d = [ref[k] - fr[k] for k in seeds if k in ref]
            row["regret_m_per_h"], row["regret_ci_low_m_per_h"], row["regret_ci_high_m_per_h"] = _paired(
                d, len(seeds), intervals
            )
            row["reference_bounds"] = float(np.mean([v >= 0.0 for v in d])) if d else math.nan
            d_t = [truth[k][fkey] - fr[k] for k in seeds if k in truth]
            vpe = "value_of_perfect_estimation_m_per_h"
            row[vpe], row[f"{vpe}_ci_low"], row[f"{vpe}_ci_high"] = _paired(d_t, len(seeds), intervals)
            d2 = [kf[k][fkey] - fr[k] for k in seeds if k in kf]
            row[key], row[f"{key}_ci_low"], row[f"{key}_ci_high"] = _paired(d2, len(seeds), intervals)
            lo, hi = row[f"{key}_ci_low"], row[f"{key}_ci_high"]
            row["vs_kf_paper"] = (
                "" if not (math.isfinite(lo) and math.isfinite(hi)) else
                "worse" if lo > 0 else "better" if hi < 0 else "same"
            )  # fmt: skip
            group.append(row)
        group.sort(key=lambda r: -r[fkey])
        fr_sorted = [r[fkey] for r in group]
        for r in group:
            ties = [i + 1 for i, v in enumerate(fr_sorted) if v == r[fkey]]
            r["footage_rank"] = float(np.mean(ties))
        out.extend(group)
    return out


def driven_controllers(
    agg: Sequence[dict[str, Any]], config: dict[str, Any] | None = None
) -> dict[str, bool]:
    """Whether each controller label of ``agg`` acts on the observation: from ``config["controller_uses_observation"]``
    when present (outside controllers), else its baseline's ``uses_observation``."""
    import agents

    known = dict((config or {}).get("controller_uses_observation", {}))
    out = {}
    for c in dict.fromkeys(r["controller"] for r in agg):
        out[c] = bool(known[c]) if c in known else bool(agents.make_baseline(c).uses_observation)
    return out


def overall(agg: Sequence[dict[str, Any]], config: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """Per observer (``truth`` not ranked), sorted by mean footage rank:

    * over the (scenario, controller) groups of observation-driven controllers: the mean rank by closed-loop
      footage rate, the mean rank by the ROP RMSE of that closed loop (1 = best), the mean regret and footage,
      and in how many groups the regret is significantly larger / smaller than the paper's KF's;
    * over the groups of open-loop controllers (``constant_best``: the trajectory does not depend on the
      observer), the mean rank by ROP RMSE: the open-loop accuracy ranking on the same scenarios and seeds.
    """
    driven = driven_controllers(agg, config)
    groups: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in agg:
        if r["observer"] not in ORACLES:
            groups[(r["scenario"], r["controller"])].append(r)
    stats: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    for (_, c), est in groups.items():
        by_rmse = sorted(est, key=lambda r: r["rop_rmse_m_per_h"])
        if not driven[c]:
            for r in est:
                stats[r["observer"]]["open_loop_rmse_rank"].append(by_rmse.index(r) + 1)
            continue
        by_fr = sorted(est, key=lambda r: -r["footage_rate_m_per_h"])
        for r in est:
            st = stats[r["observer"]]
            st["fr_rank"].append(by_fr.index(r) + 1)
            st["rmse_rank"].append(by_rmse.index(r) + 1)
            st["regret"].append(r["regret_m_per_h"])
            st["rmse"].append(r["rop_rmse_m_per_h"])
            st["footage"].append(r["footage_rate_m_per_h"])
            st["steps_per_s"].append(r["env_steps_per_s"])
            st["worse"].append(float(r["vs_kf_paper"] == "worse"))
            st["better"].append(float(r["vs_kf_paper"] == "better"))

    def mean(v: list[float]) -> float:
        return float(np.mean(v)) if v else math.nan

    def median(v: list[float]) -> float:
        return float(np.median(v)) if v else math.nan

    out = [
        {
            "observer": o,
            "groups": len(st["fr_rank"]),
            "mean_footage_rank": mean(st["fr_rank"]),
            "mean_rmse_rank": mean(st["rmse_rank"]),
            "open_loop_rmse_rank": mean(st["open_loop_rmse_rank"]),
            "mean_regret_m_per_h": mean(st["regret"]),
            "mean_footage_rate_m_per_h": mean(st["footage"]),
            "median_rop_rmse_m_per_h": median(st["rmse"]),
            "groups_worse_than_kf_paper": int(sum(st["worse"])),
            "groups_better_than_kf_paper": int(sum(st["better"])),
            "median_env_steps_per_s": median(st["steps_per_s"]),
        }
        for o, st in stats.items()
    ]
    out.sort(key=lambda r: (r["mean_footage_rank"], r["mean_regret_m_per_h"]))
    return out
