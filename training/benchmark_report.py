"""Phase 3 of :mod:`training.benchmark`: the score tables, ``report.md`` and ``scores.json`` (and the figures of
:mod:`training.benchmark_figures`). Every name here is also importable from :mod:`training.benchmark`."""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.atomicio import write_text
from training.benchmark_figures import make_figures
from training.benchmark_runs import CLASSICAL, REFERENCES, RunSpec, read_per_episode, run_label
from training.benchmark_stats import (
    interval_estimates,
    learning_curves,
    paired_differences,
    probability_of_improvement,
    significant,
)


def score_tables(
    runs: Sequence[RunSpec], eval_scenarios: Sequence[str], out: Path, key: str = "normalised_score"
) -> tuple[dict[str, np.ndarray], list[tuple[str, int]]]:
    """Score matrices (runs × tasks) of every agent: a task is (evaluation scenario, held-out seed); learned
    agents ``<algo>@<train scenario>`` have one row per training seed evaluated, baselines one row."""
    per = {s: read_per_episode(out / "eval" / s / "per_episode.csv") for s in eval_scenarios}
    tasks = [(s, int(seed)) for s in eval_scenarios for seed in next(iter(per[s].values()))["seed"]]
    tables: dict[str, np.ndarray] = {}
    for name in ("random", *CLASSICAL, "oracle"):
        if all(name in per[s] for s in eval_scenarios):
            tables[name] = np.concatenate([per[s][name][key] for s in eval_scenarios])[None, :]
    groups: dict[str, list[np.ndarray]] = {}
    for r in runs:
        lab = run_label(r)
        if all(lab in per[s] for s in eval_scenarios):
            groups.setdefault(r.label, []).append(np.concatenate([per[s][lab][key] for s in eval_scenarios]))
    for g, rows in groups.items():
        tables[g] = np.stack(rows)
    return tables, tasks


def _span(values: Any) -> str:
    v = sorted(values)
    return f"{v[0]}" if v[0] == v[-1] else f"{v[0]}–{v[-1]}"


NEEDS = """What the env would need for a learned agent to close the gap to the oracle on random formations:

* **observations** — the policy sees the estimator's state and the rig's surface channels, not the formation
  or the wear; on a random formation it must infer the layer from ROP and torque after the bit has entered it.
  A look-ahead channel (the driller's offset-well prognosis: the next layer's depth and hardness, with noise),
  the bit's wear estimate (hours on bit, cumulative revolutions or the MSE trend) and a few steps of history
  (`--frame-stack`, or RecurrentPPO) give it what the oracle uses;
* **horizon** — the footage rate is decided by when the bit wears out: the oracle's plans run the bit to
  wear-out before the end in {oracle_worn:.0f} % of the random episodes, {best} in {best_worn:.0f} %; with
  γ = 0.999 (PPO) or 0.995 (SAC) the discount horizon is 1000 or 200 s of an 1800 s episode, so the wear cost
  of an aggressive setpoint arrives mostly beyond it: a longer γ, a wear term in the reward or the
  cost-per-metre reward (`reward_mode="cost_per_metre"`) put it inside;
* **reward** — the reward pays the *estimated* ROP (and penalises stick-slip), while the score is metres drilled
  in the window; a terminal reward on metres drilled (or the cost-per-metre mode) aligns the two;
* **budget** — the runs here are far below the 1.5 M (PPO) / 1 M (SAC) steps of the shipped hyperparameters."""


def _ci(v: tuple[float, ...], digits: int = 2) -> str:
    return f"{v[0]:.{digits}f} [{v[1]:.{digits}f}, {v[2]:.{digits}f}]"


def compute_budget(out: Path, eval_scenarios: Sequence[str]) -> dict[str, float]:
    """CPU seconds: training (``train_log.jsonl``, the last record of each run), the oracle's planning and the
    held-out evaluations (``eval/<scenario>/benchmark_eval.json``) and a separate precomputation of oracle plans
    recorded in ``oracle_cache/precompute.json``, if any."""
    train_cpu: dict[str, float] = {}
    logf = out / "train_log.jsonl"
    if logf.is_file():
        for line in logf.read_text().splitlines():
            r = json.loads(line)
            if "cpu_seconds" in r:
                train_cpu[r["run"]] = train_cpu.get(r["run"], 0.0) + float(r["cpu_seconds"])
    b = {"train_cpu_s": sum(train_cpu.values()), "train_runs_logged": float(len(train_cpu))}
    b["oracle_cpu_s"] = b["eval_cpu_s"] = 0.0
    for s in eval_scenarios:
        m = out / "eval" / s / "benchmark_eval.json"
        if m.is_file():
            d = json.loads(m.read_text())
            b["oracle_cpu_s"] += float(d.get("oracle_plan_cpu_s", 0.0))
            b["eval_cpu_s"] += float(d.get("eval_cpu_s", 0.0))
    pre = out / "oracle_cache" / "precompute.json"
    if pre.is_file():
        b["oracle_cpu_s"] += float(json.loads(pre.read_text()).get("cpu_s", 0.0))
    b["total_cpu_h"] = (b["train_cpu_s"] + b["oracle_cpu_s"] + b["eval_cpu_s"]) / 3600.0
    return b


@dataclass
class Scores:
    """What ``report.md`` and ``scores.json`` are made of (:func:`compute_scores`): the score tables and every
    statistic over them, per evaluation scenario ``s`` and overall."""

    runs: Sequence[RunSpec]
    eval_scenarios: Sequence[str]
    out: Path
    reps: int
    tables: dict[str, np.ndarray]  # agent -> runs x tasks
    tasks: list[tuple[str, int]]
    learned: list[str]
    per_sc: dict[str, dict[str, tuple[float, float, float, float]]]  # s -> agent -> (IQM, lo, hi, mean)
    overall: dict[str, tuple[float, float, float, float]]
    best_classical: dict[str, str]
    poi: dict[str, dict[str, tuple[float, float, float]]]  # P(agent > best classical)
    poi_cb: dict[str, dict[str, tuple[float, float, float]]]  # P(agent > constant_best)
    paired: dict[str, dict[str, dict[str, Any]]]
    paired_cb: dict[str, dict[str, dict[str, Any]]]
    curves: dict[str, dict[str, Any]]
    budget: dict[str, float]
    refs: dict[str, dict[str, float]]  # s -> reference -> mean true ROP [m/h]
    raw: dict[str, dict[str, dict[str, np.ndarray]]]  # s -> per_episode.csv

    @property
    def sc_of(self) -> np.ndarray:
        return np.array([t[0] for t in self.tasks])

    def rop(self, agent_rows: list[str], s: str) -> str:
        """Mean true ROP [m/h] of the rows ``agent_rows`` of scenario ``s``'s per-episode file."""
        v = np.concatenate([self.raw[s][a]["rop_true_m_per_h"] for a in agent_rows])
        return f"{np.mean(v):.1f}"

    def run_rows(self, g: str, s: str) -> list[str]:
        """The per-episode rows (``<algo>@<scenario>#<seed>``) of learned agent ``g`` on scenario ``s``."""
        return [run_label(r) for r in self.runs if r.label == g and run_label(r) in self.raw[s]]


def compute_scores(runs: Sequence[RunSpec], eval_scenarios: Sequence[str], out: Path, reps: int) -> Scores:
    """The score tables of ``out/eval`` and their statistics (module docstring of :mod:`training.benchmark`)."""
    tables, tasks = score_tables(runs, eval_scenarios, out)
    learned = sorted(
        {r.label for r in runs if r.label in tables}, key=lambda g: [x.label for x in runs].index(g)
    )
    if not learned:
        raise ValueError(f"no evaluated models in {out}/eval: run the train and eval phases first")
    sc_of = np.array([t[0] for t in tasks])
    per_sc: dict[str, dict[str, tuple[float, float, float, float]]] = {}
    for s in eval_scenarios:
        per_sc[s] = interval_estimates({k: v[:, sc_of == s] for k, v in tables.items()}, reps)
    overall = interval_estimates(tables, reps)
    feedback = [c for c in CLASSICAL if c != "constant_best" and c in tables]
    best_classical = {s: max(feedback, key=lambda c: per_sc[s][c][3]) for s in eval_scenarios}
    poi: dict[str, dict[str, tuple[float, float, float]]] = {}
    poi_cb: dict[str, dict[str, tuple[float, float, float]]] = {}
    paired: dict[str, dict[str, dict[str, Any]]] = {}
    paired_cb: dict[str, dict[str, dict[str, Any]]] = {}
    for s in eval_scenarios:
        m = sc_of == s
        poi[s] = {g: probability_of_improvement(tables[g][:, m], tables[best_classical[s]][:, m], reps)
                  for g in learned}  # fmt: skip
        if "constant_best" in tables:
            poi_cb[s] = {g: probability_of_improvement(tables[g][:, m], tables["constant_best"][:, m], reps)
                         for g in learned}  # fmt: skip
        paired[s] = paired_differences(runs, s, out, best_classical[s])
        if "constant_best" in tables:
            paired_cb[s] = paired_differences(runs, s, out, "constant_best")
    curves = learning_curves(runs, out, reps=min(reps, 2000))
    budget = compute_budget(out, eval_scenarios)
    refs = {}
    for s in eval_scenarios:
        per = read_per_episode(out / "eval" / s / "per_episode.csv")
        refs[s] = {k: float(np.mean(per[k]["rop_true_m_per_h"])) for k in REFERENCES}
    raw = {s: read_per_episode(out / "eval" / s / "per_episode.csv") for s in eval_scenarios}
    return Scores(runs, eval_scenarios, out, reps, tables, tasks, learned, per_sc, overall, best_classical, poi,
                  poi_cb, paired, paired_cb, curves, budget, refs, raw)  # fmt: skip


def report(
    runs: Sequence[RunSpec], eval_scenarios: Sequence[str], out: Path, *, reps: int = 5000, figures: bool = True,
    command: str = "", figure_dir: Path | None = None, link_base: Path | None = None,
) -> str:  # fmt: skip
    """Phase 3: ``out/report.md`` and ``out/scores.json`` (and the figures); returns the Markdown."""
    sc = compute_scores(runs, eval_scenarios, out, reps)
    L = _introduction(sc, command, provenance(out))
    for s in eval_scenarios:
        L += _scenario_section(sc, s)
    L += _verdict(sc)
    if figures:
        fig_names = make_figures(
            sc.tables, sc.tasks, sc.learned, eval_scenarios, sc.curves, out, figure_dir, reps
        )
        L.append("## Figures\n")
        for k, f in fig_names.items():
            L.append(f"![{k}]({os.path.relpath(f, link_base or out)})\n")
    L += _curves_and_appendix(sc)
    text = "\n".join(L) + "\n"
    write_text(out / "report.md", text)
    write_text(out / "scores.json", json.dumps({
        "tasks": sc.tasks, "tables": {k: v.tolist() for k, v in sc.tables.items()},
        "per_scenario": sc.per_sc, "overall": sc.overall, "best_classical": sc.best_classical,
        "probability_of_improvement": sc.poi, "probability_of_improvement_vs_constant_best": sc.poi_cb,
        "paired": sc.paired, "learning_curves": sc.curves, "budget": sc.budget, "references": sc.refs,
    }, indent=1, default=float))  # fmt: skip
    return text


def provenance(out: Path) -> str:
    """When the runs in ``out`` were trained (their folders' times, UTC dates), and the code and machine writing the
    report: the numbers are not recomputed by the tests, so a reader can tell which code made them."""
    import datetime as dt
    import platform

    from drill_env import __version__
    from drill_env.published import machine_info

    def day(t: float) -> str:
        return dt.datetime.fromtimestamp(t, tz=dt.timezone.utc).strftime("%Y-%m-%d")

    folders = [p for p in (out / "runs").glob("*") if p.is_dir()] if (out / "runs").is_dir() else []
    times = sorted(max((f.stat().st_mtime for f in p.rglob("*") if f.is_file()), default=p.stat().st_mtime)
                   for p in folders)  # fmt: skip
    when = f"{day(times[0])} to {day(times[-1])}" if times else "(no run folders found)"
    libs = []
    for mod in ("torch", "stable_baselines3", "sb3_contrib", "gymnasium"):
        try:
            libs.append(f"{mod} {__import__(mod).__version__}")
        except ImportError:
            pass
    m = machine_info()
    return (f"Runs trained {when}; report written {day(dt.datetime.now(tz=dt.timezone.utc).timestamp())} by "
            f"drill_env {__version__} ({', '.join(libs)}; Python {platform.python_version()}) on {m['cpu']}, "
            f"{m['cores']} cores.")  # fmt: skip


def _introduction(sc: Scores, command: str, prov: str = "") -> list[str]:
    """The report's title, command, definitions, compute budget and references."""
    eval_scenarios, budget, refs = sc.eval_scenarios, sc.budget, sc.refs
    steps = {r.algo: r.timesteps for r in sc.runs}
    seeds_of = {g: int(sc.tables[g].shape[0]) for g in sc.learned}
    n_eval = {s: int((sc.sc_of == s).sum()) for s in eval_scenarios}
    L: list[str] = []
    L.append("# Results: learned agents against the classical baselines and the oracle\n")
    L.append("Regenerated by one command (it reuses the trained runs and evaluations in the folder, so only a "
             "missing part is recomputed):\n")  # fmt: skip
    L.append(f"```bash\n{command}\n```\n")
    if prov:
        L.append(prov + "\n")
    L.append(
        "Every number below comes from `training/benchmark.py` (read its docstring for the definitions). "
        f"Agents `<algo>@<scenario>` were trained on that scenario with {_span(seeds_of.values())} training "
        "seeds each and evaluated on held-out seeds "
        + ", ".join(f"{n_eval[s]} of `{s}`" for s in eval_scenarios)
        + " (seeds 100000…, disjoint from training seeds 0… and validation seeds 10000…)."
        " The score of an episode is its **normalised footage rate** (agent − random) / (oracle − random) in "
        "true ROP, per scenario: 0 is the `random` baseline, 1 the `oracle`.\n"
    )
    L.append("## Compute budget\n")
    L.append(
        "Machine: 2 CPU cores shared with other jobs, no GPU, torch with one thread. Training budgets: "
        + ", ".join(f"{a.upper()} {n:,} env steps per run" for a, n in steps.items())
        + f". CPU time: training {budget['train_cpu_s'] / 3600:.2f} CPU-h "
        f"({int(budget['train_runs_logged'])} runs logged), oracle planning {budget['oracle_cpu_s'] / 3600:.2f} "
        f"CPU-h, held-out evaluation {budget['eval_cpu_s'] / 3600:.2f} CPU-h: **{budget['total_cpu_h']:.2f} "
        "CPU-hours in all** (process CPU time, `time.process_time`).\n"
    )
    L.append("## The oracle and the references\n")
    L.append(
        "`oracle` (`agents/oracle.py`) sees the truth: for each held-out episode it plans one WOB/RPM setpoint "
        "per layer of that episode's formation, for that bit's initial wear, by simulating whole episodes of "
        "the same config on the true formation (the best constant point of the 11 × 9 grid of `drill-env map`, "
        "then local search per layer) and applies it by the true bit depth; on randomised formations the "
        "simulations replay the very episode (formation, wear, sensor-noise level and calibration errors from its "
        "seed). It is an upper reference, not a controller a rig could run. Reference footage rates [m/h] (mean "
        "over the held-out seeds): "
        + "; ".join(
            f"`{s}`: random {refs[s]['random']:.1f}, oracle {refs[s]['oracle']:.1f}" for s in eval_scenarios
        )
        + ".\n"
    )
    return L


def _scenario_section(sc: Scores, s: str) -> list[str]:
    """One evaluation scenario: every agent's IQM and true ROP; the learned agents against the best classical
    baseline and ``constant_best``."""
    learned, tables, per_sc, poi, poi_cb, paired = (
        sc.learned,
        sc.tables,
        sc.per_sc,
        sc.poi,
        sc.poi_cb,
        sc.paired,
    )
    L = [f"## Evaluated on `{s}`\n"]
    L.append(
        "IQM of the normalised score with its 95 % stratified-bootstrap interval (rliable, runs and "
        f"held-out seeds resampled, {sc.reps} replications); mean true ROP [m/h]; runs = training seeds "
        "(a baseline is not trained: one run).\n"
    )
    L.append("| agent | runs | IQM normalised score [95 % CI] | mean score | true ROP [m/h] |")
    L.append("|---|---|---|---|---|")
    order = ["oracle", *learned, *[c for c in CLASSICAL if c in tables], "random"]
    for a in order:
        v = per_sc[s][a]
        rows = [a] if a not in learned else sc.run_rows(a, s)
        L.append(f"| {a} | {tables[a].shape[0]} | {_ci(v)} | {v[3]:.2f} | {sc.rop(rows, s)} |")
    bc = sc.best_classical[s]
    L.append(
        f"\nBest classical (feedback or mid-range constant) baseline on `{s}`: **{bc}** (IQM "
        f"{_ci(per_sc[s][bc])}). `constant_best` is the best constant point of the *default* scenario's rate "
        "map, tuned on its truth, so it is not counted as a classical controller here.\n"
    )
    L.append(f"| learned agent | P(agent > {bc}) [95 % CI] | P(agent > constant_best) [95 % CI] | "
             f"paired Δ true ROP vs {bc} [m/h] (± 95 % t over seeds) | Δ per training seed [m/h] |")  # fmt: skip
    L.append("|---|---|---|---|---|")
    for g in learned:
        pd = paired[s].get(g)
        pdt = f"{pd['mean']:+.1f} ± {pd['ci95']:.1f}" if pd else "—"
        per_run = ", ".join(f"{x:+.0f}" for x in pd["per_run"]) if pd else "—"
        cb = _ci(poi_cb[s][g]) if s in poi_cb else "—"
        L.append(f"| {g} | {_ci(poi[s][g])} | {cb} | {pdt} | {per_run} |")
    L.append("")
    return L


def _verdict(sc: Scores) -> list[str]:
    """The verdict per scenario, what the env would need (with ``random`` among the scenarios) and the overall
    IQM table."""
    learned, per_sc, poi, poi_cb, best_classical = sc.learned, sc.per_sc, sc.poi, sc.poi_cb, sc.best_classical
    paired, paired_cb = sc.paired, sc.paired_cb
    best_g = max(learned, key=lambda g: sc.overall[g][0])
    L = ["## Verdict\n"]
    for s in sc.eval_scenarios:
        bs = max(learned, key=lambda g: per_sc[s][g][0])
        sig = significant(poi[s][bs], paired[s].get(bs))
        pd = paired[s].get(bs)
        L.append(
            f"* `{s}`: the best learned agent, **{bs}** (IQM {_ci(per_sc[s][bs])}), "
            + ("**significantly beats**" if sig else "does **not** significantly beat")
            + f" the best classical baseline **{best_classical[s]}** (IQM {_ci(per_sc[s][best_classical[s]])}): "
            f"P({bs} > {best_classical[s]}) = {_ci(poi[s][bs])}"
            + (f", paired Δ true ROP {pd['mean']:+.1f} ± {pd['ci95']:.1f} m/h" if pd else "")
            + (
                f"; against `constant_best`: P = {_ci(poi_cb[s][bs])}, paired Δ "
                f"{paired_cb[s][bs]['mean']:+.1f} ± {paired_cb[s][bs]['ci95']:.1f} m/h"
                if s in poi_cb and bs in paired_cb.get(s, {})
                else ""
            )
            + ". The oracle is at 1 by construction."
        )
    L.append("")
    if "random" in sc.eval_scenarios:
        bs = max(learned, key=lambda g: per_sc["random"][g][0])
        if bs:  # the gap to the oracle stays, whatever the verdict against the classical baselines
            worn = {k: 100 * float(np.mean(v["worn_out"])) for k, v in sc.raw["random"].items()}
            best_runs = sc.run_rows(bs, "random")
            L.append(NEEDS.format(oracle_worn=worn["oracle"], best=bs,
                                  best_worn=float(np.mean([worn[b] for b in best_runs]))) + "\n")  # fmt: skip
    L.append("## Overall (all evaluation scenarios as tasks)\n")
    L.append("| agent | IQM normalised score [95 % CI] |")
    L.append("|---|---|")
    for a in ["oracle", *learned, *[c for c in CLASSICAL if c in sc.tables], "random"]:
        L.append(f"| {a} | {_ci(sc.overall[a])} |")
    L.append(f"\nBest learned agent by overall IQM: **{best_g}**. " + " ".join(
        f"On `{s}`: P({best_g} > {best_classical[s]}) = {_ci(poi[s][best_g])}." for s in sc.eval_scenarios
    ) + "\n")  # fmt: skip
    return L


def _curves_and_appendix(sc: Scores) -> list[str]:
    """The learning-curve table and the evaluation harness's tables of every scenario."""
    L = ["## Learning curves (validation return on the training scenario)\n"]
    L.append("Seed runs resumed after an interruption restart EvalCallback's record, so early points can hold "
             "fewer seeds (the figure's legend gives the range).\n")  # fmt: skip
    L.append("| agent | timesteps | IQM validation return [95 % CI] at the last evaluation |")
    L.append("|---|---|---|")
    for g, c in sc.curves.items():
        L.append(
            f"| {g} | {c['timesteps'][-1]:,.0f} | {c['iqm'][-1]:.0f} [{c['lo'][-1]:.0f}, {c['hi'][-1]:.0f}] |"
        )
    L.append("\n## Appendix: the evaluation harness's tables\n")
    L.append("Every agent and every training seed (`<algo>@<train scenario>#<seed>`), from `training.evaluate` "
             "(mean ± 95 % t-interval over the held-out seeds; no estimator-regret runs here).\n")  # fmt: skip
    for s in sc.eval_scenarios:
        md = sc.out / "eval" / s / "results.md"
        if md.is_file():
            L.append(f"### Evaluated on `{s}`\n")
            L.append(md.read_text())
    return L
