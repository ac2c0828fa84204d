"""The task-suite benchmark: ``python -m training.benchmark --suite v1 --out DIR --results-md training/RESULTS.md``.

For every algorithm (``--algos``, default PPO and SAC), every task of the suite (``--tasks``, default all of
:func:`drill_env.suite.tasks`) and every training seed ``1000·k`` (``--seeds``, default 5):

1. **train** with :func:`training.train.train` on the task's env and options (training envs seeded ``seed + i``),
   EvalCallback scoring the policy every ``timesteps / --eval-points`` steps on the task's **validation seeds**
   (``eval_seed`` = the first of them: EvalCallback seeds its env j with ``eval_seed + j``, and the suite's
   validation seeds are consecutive);
2. **model selection** on the validation seeds: the checkpoint with the best validation return
   (``eval/best_model.zip``; the final model when no evaluation ran);
3. **evaluate** the selected model on the task's **evaluation seeds** (disjoint from both) with the evaluation
   harness (:func:`training.evaluate.run_episodes`, one episode per seed): its returns, the suite's score;
4. **report**: per task the score matrix (training seeds × evaluation seeds) normalised by the task's stored
   references (``task.normalised``: 0 = ``random``, 1 = ``oracle``); IQM with the hierarchical-bootstrap 95 %
   interval (:mod:`training.bench_stats`: training seeds, then evaluation seeds) per task and pooled over tasks,
   P(agent > constant_best) and the paired difference against ``constant_best`` on the same seeds; the compute
   budget (CPU seconds of every training and evaluation, ``time.process_time``) and its total in CPU-hours;
5. **learning curves** (:mod:`training.suite_figures`): the validation scores EvalCallback measured while
   training, normalised alike, drawn per task (``suite_<version>_learning_curves.png`` in ``--figure-dir``, else
   the folder; ``--no-figures`` for none), with how much they move between evaluations and where the selected
   checkpoint lies, and the test of issue 19's moonshot (IQM ≥ 0.85 on ``random`` and P(> constant_best) ≥ 0.9).

``--frame-stack K`` trains and scores the agents on the last K observations (VecFrameStack; an agent named
``<algo>_fs<K>``, its own runs and rows). A run folder with a finished ``suite_eval.json`` is reused, so re-running the command only does what is missing;
``--phase report`` rebuilds the report from the folder. ``DIR/suite_report.md`` is the report
(``--results-md PATH`` also writes it there), ``DIR/suite_scores.json`` the numbers.
"""

from __future__ import annotations

import functools
import json
import os
import shlex
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

SUITE_ALGOS = ("ppo", "sac")
SEED_STRIDE = 1000
DEFAULT_TIMESTEPS = {"ppo": 1_015_808, "sac": 200_000}  # PPO: 62 rollouts of 256 × 64; the full run's budget


@dataclass(frozen=True)
class SuiteRun:
    algo: str
    task: str
    seed_index: int
    timesteps: int
    frame_stack: int = 1  # > 1: the policy sees the last k observations (VecFrameStack; ``--frame-stack``)

    @property
    def seed(self) -> int:
        return SEED_STRIDE * self.seed_index

    @property
    def label(self) -> str:
        """The agent's name in the records and the report: the algorithm, ``_fs<k>`` with frame stacking."""
        return self.algo + (f"_fs{self.frame_stack}" if self.frame_stack > 1 else "")

    @property
    def folder(self) -> str:
        return f"{self.label}_{self.task}_s{self.seed}"


def plan(
    algos: Sequence[str], task_names: Sequence[str], n_seeds: int, timesteps: dict[str, int],
    frame_stack: int = 1,
) -> list[SuiteRun]:  # fmt: skip
    """Every (training seed, algorithm, task), seed-major (a run stopped early has every pair on the same seeds)."""
    for a in algos:
        if a not in SUITE_ALGOS:
            raise ValueError(f"--algos for a suite must be among {SUITE_ALGOS}, got {a!r}")
    if n_seeds < 1:
        raise ValueError(f"--seeds must be >= 1, got {n_seeds}")
    if frame_stack < 1:
        raise ValueError(f"--frame-stack must be >= 1, got {frame_stack}")
    return [
        SuiteRun(a, t, k, timesteps[a], frame_stack)
        for k in range(n_seeds)
        for a in algos
        for t in task_names
    ]


def finished_record(run: SuiteRun, out: Path) -> dict[str, Any] | None:
    """The run's ``suite_eval.json`` if it was finished at this budget, else None."""
    done = out / "runs" / run.folder / "suite_eval.json"
    if not done.is_file():
        return None
    rec: dict[str, Any] = json.loads(done.read_text())
    return rec if rec.get("timesteps_asked") == run.timesteps else None


def train_and_evaluate(
    run: SuiteRun, out: Path, version: str, *, eval_points: int = 6, hp: dict[str, Any] | None = None,
    n_eval_seeds: int | None = None, log: Any = print,
) -> dict[str, Any]:  # fmt: skip
    """Steps 1–3 of the module docstring for one run; returns (and writes) ``suite_eval.json``."""
    from agents import SB3Agent
    from drill_env.atomicio import write_json
    from drill_env.suite import task
    from training.benchmark_models import train_variant, variant_spec
    from training.evaluate import run_episodes
    from training.train import train

    t = task(run.task, version)
    folder = out / "runs" / run.folder
    done = folder / "suite_eval.json"
    rec = finished_record(run, out)
    if rec is not None:
        return rec
    seeds = list(t.eval_seeds if n_eval_seeds is None else t.eval_seeds[:n_eval_seeds])
    c0 = time.process_time()
    trainer = train if run.frame_stack == 1 else functools.partial(train_variant, frame_stack=run.frame_stack)
    res = trainer(
        run.algo, t.env_id, seed=run.seed, timesteps=run.timesteps, out=folder, env_kwargs=dict(t.kwargs),
        eval_freq=max(run.timesteps // max(eval_points, 1), 1), n_eval_episodes=len(t.validation_seeds),
        eval_seed=t.validation_seeds[0], checkpoint_freq=max(run.timesteps // 4, 1), keep_checkpoints=1,
        progress=False, resume=(folder / "config.yml").exists(), overrides=dict((hp or {}).get(run.algo, {})),
        command=f"training.benchmark --suite {version}: {run.label} on {run.task}, seed {run.seed}",
    )  # fmt: skip
    c1 = time.process_time()
    best = folder / "eval" / "best_model.zip"
    model = best if best.is_file() else folder / "model.zip"
    agent = (SB3Agent.load(model) if run.frame_stack == 1
             else variant_spec(run.label, model, run.algo, run.frame_stack).factory(None))  # fmt: skip
    per = run_episodes(agent, t.env_id, seeds, env_kwargs=dict(t.kwargs), record=False).per_episode
    c2 = time.process_time()
    rec = {
        "algo": run.label, "task": run.task, "seed": run.seed, "timesteps_asked": run.timesteps,
        **({"frame_stack": run.frame_stack} if run.frame_stack > 1 else {}),
        "timesteps": int(res.timesteps), "selected": "validation best" if model == best else "final",
        "eval_seeds": seeds, "return": [float(x) for x in per["return"]],
        "metres_drilled": [float(x) for x in per["metres_drilled"]],
        "train_cpu_s": c1 - c0, "eval_cpu_s": c2 - c1,
    }  # fmt: skip
    write_json(done, rec, indent=1)
    log(f"  {run.folder}: {res.timesteps} steps, train {c1 - c0:.0f} CPU s, eval {c2 - c1:.0f} CPU s, "
        f"mean return {np.mean(rec['return']):.3f}")  # fmt: skip
    return rec


def _suite_worker(a: tuple[Any, ...]) -> dict[str, Any]:
    run, out, version, eval_points, hp, n_eval_seeds = a
    return train_and_evaluate(
        run, Path(out), version, eval_points=eval_points, hp=hp, n_eval_seeds=n_eval_seeds
    )


def run_all(
    runs: Sequence[SuiteRun], out: Path, version: str, *, jobs: int = 1, eval_points: int = 6,
    hp: dict[str, Any] | None = None, n_eval_seeds: int | None = None,
) -> list[dict[str, Any]]:  # fmt: skip
    """Steps 1–3 for every run, ``jobs`` at once (:func:`training.benchmark_train.pool_map`, one numba and one
    torch thread per run, as ``training.benchmark --jobs``); the records in the plan's order whatever order they
    finish in. Finished runs are read here, not sent to the pool."""
    from training.benchmark_train import pool_map

    done: dict[int, dict[str, Any]] = {}
    for i, r in enumerate(runs):
        rec = finished_record(r, out)
        if rec is not None:
            done[i] = rec
    todo = [i for i in range(len(runs)) if i not in done]
    args = [(runs[i], str(out), version, eval_points, hp, n_eval_seeds) for i in todo]
    if jobs <= 1 or len(args) <= 1:
        done.update({i: _suite_worker(a) for i, a in zip(todo, args)})
    else:
        done.update({todo[k]: rec for k, rec in pool_map(_suite_worker, args, jobs)})
    return [done[i] for i in range(len(runs))]


def _fmt(v: tuple[float, float, float], digits: int = 2) -> str:
    return f"{v[0]:.{digits}f} [{v[1]:.{digits}f}, {v[2]:.{digits}f}]"


def summarise(records: Sequence[dict[str, Any]], version: str, reps: int = 2000) -> dict[str, Any]:
    """Step 4's numbers from the runs' records: per (algorithm, task) the normalised score matrix and its IQM /
    P(improvement) / paired difference with hierarchical-bootstrap intervals, and pooled over tasks."""
    from drill_env.suite import task
    from training import bench_stats as bs

    algos = list(dict.fromkeys(r["algo"] for r in records))
    names = list(dict.fromkeys(r["task"] for r in records))
    mats: dict[str, dict[str, np.ndarray]] = {a: {} for a in algos}
    base: dict[str, np.ndarray] = {}
    refs: dict[str, dict[str, float]] = {}
    for n in names:
        t = task(n, version)
        rows = {a: [r for r in records if r["algo"] == a and r["task"] == n] for a in algos}
        seeds = next(rs for rs in rows.values() if rs)[0]["eval_seeds"]
        idx = [t.eval_seeds.index(s) for s in seeds]
        base[n] = np.asarray(t.normalised(np.asarray(t.per_seed["constant_best"])[idx]))
        refs[n] = {k: float(np.mean(np.asarray(t.normalised(np.asarray(t.per_seed[k])[idx]))))
                   for k in ("random", "constant_best", "oracle")}  # fmt: skip
        for a in algos:
            if rows[a]:
                mats[a][n] = np.asarray([t.normalised(np.asarray(r["return"])) for r in rows[a]])
    out: dict[str, Any] = {"tasks": names, "algos": algos, "per_task": {}, "overall": {}, "references": refs}
    for a in algos:
        out["per_task"][a] = {}
        for n, m in mats[a].items():
            out["per_task"][a][n] = {
                "runs": int(m.shape[0]), "seeds": int(m.shape[1]), "iqm": bs.iqm_interval({n: m}, reps),
                "poi_vs_constant_best": bs.probability_of_improvement({n: m}, {n: base[n]}, reps),
                "diff_vs_constant_best": bs.paired_difference({n: m}, {n: base[n]}, reps),
            }  # fmt: skip
        out["overall"][a] = {
            "iqm": bs.iqm_interval(mats[a], reps),
            "poi_vs_constant_best": bs.probability_of_improvement(mats[a], base, reps),
        }
    cb = {n: base[n][None, :] for n in names}
    out["overall"]["constant_best"] = {"iqm": bs.iqm_interval(cb, reps)}
    out["budget"] = {
        "train_cpu_s": float(sum(r["train_cpu_s"] for r in records)),
        "eval_cpu_s": float(sum(r["eval_cpu_s"] for r in records)),
        "runs": len(records),
        "train_cpu_s_per_run": {
            a: float(np.median([r["train_cpu_s"] for r in records if r["algo"] == a])) for a in algos
        },
        "timesteps": {a: int(records[[r["algo"] for r in records].index(a)]["timesteps"]) for a in algos},
    }
    out["budget"]["total_cpu_h"] = (out["budget"]["train_cpu_s"] + out["budget"]["eval_cpu_s"]) / 3600.0
    return out


MOONSHOT = {
    "task": "random",
    "iqm": 0.85,
    "poi": 0.9,
}  # issue 19 item 6: IQM >= 0.85, P(> constant_best) >= 0.9


def learning_section(s: dict[str, Any], figure: str | None) -> list[str]:
    """The report's section on the learning curves (:mod:`training.suite_figures`) and the moonshot's test."""
    L = ["\n## Learning curves and what limits the learners\n"]
    if figure:
        L.append(f"![learning curves on the validation seeds]({figure})\n")
    learning = s.get("learning", {})
    if learning:
        L.append("How the validation score (normalised) moves while training: the median over training seeds of "
                 "the largest drop between two consecutive evaluations, and the fraction of runs whose best "
                 "evaluation (the selected checkpoint) is the last one.\n")  # fmt: skip
        L.append("| task | " + " | ".join(f"{a.upper()} largest drop | {a.upper()} best is last" for a in s["algos"])
                 + " |")  # fmt: skip
        L.append("|---" * (1 + 2 * len(s["algos"])) + "|")
        for n in s["tasks"]:
            cells = []
            for a in s["algos"]:
                v = learning.get(n, {}).get(a)
                cells += (
                    ["—", "—"]
                    if v is None
                    else [f"{v['median_largest_drop']:.2f}", f"{v['best_is_last']:.2f}"]
                )
            L.append(f"| `{n}` | " + " | ".join(cells) + " |")
    L += _limits(s)
    m = MOONSHOT
    rows = []
    for a in s["algos"]:
        r = s["per_task"][a].get(m["task"])
        if r is None:
            continue
        ok = r["iqm"][0] >= m["iqm"] and r["poi_vs_constant_best"][0] >= m["poi"]
        rows.append(f"{a.upper()}: IQM {r['iqm'][0]:.2f}, P(> constant_best) {r['poi_vs_constant_best'][0]:.2f}: "
                    + ("reached" if ok else "not reached"))  # fmt: skip
    if rows:
        L.append(f"\nThe moonshot (issue 19, item 6: on `{m['task']}`, IQM normalised ≥ {m['iqm']} and P(agent > "
                 f"constant_best) ≥ {m['poi']}): " + "; ".join(rows) + ". (`extremum_seeking_mse` is not a "
                 "reference of the suite, so it is not compared here.)\n")  # fmt: skip
    return L


def _limits(s: dict[str, Any]) -> list[str]:
    """What the numbers say limits the learners: the room constant_best leaves below the oracle, the learning
    curves' instability, and where each algorithm falls short of constant_best."""
    names, algos = s["tasks"], s["algos"]
    room = {n: 1.0 - s["references"][n]["constant_best"] for n in names}
    tight = min(room, key=lambda n: room[n])
    med = float(np.median(list(room.values())))
    L = [f"\nWhat limits the learners, read from these numbers. Headroom: `constant_best` leaves a median "
         f"{med:.2f} of the normalised scale below the oracle (least on `{tight}`, {room[tight]:.2f})"
         + (", so beating it is a matter of a few hundredths on most tasks." if med <= 0.1 else ".")]  # fmt: skip
    learning = s.get("learning", {})
    for a in algos:
        per = s["per_task"][a]
        behind = [n for n in names if n in per and per[n]["poi_vs_constant_best"][0] < 0.5]
        drops = [v[a]["median_largest_drop"] for v in learning.values() if a in v]
        last = [v[a]["best_is_last"] for v in learning.values() if a in v]
        text = f" {a.upper()}: behind `constant_best` (P < 0.5) on {len(behind)} of {len(per)} tasks"
        text += (" (" + ", ".join(f"`{n}`" for n in behind) + ")") if behind else ""
        if drops:
            text += (f"; its validation score falls by a median {float(np.median(drops)):.2f} between two "
                     f"consecutive evaluations and its best checkpoint is the last in {float(np.mean(last)):.0%} "
                     "of runs")  # fmt: skip
        L.append(text + ".")
    return ["".join(L) + "\n"]


def markdown(s: dict[str, Any], version: str, command: str, n_seeds: int, figure: str | None = None) -> str:
    """The report (RESULTS.md) of :func:`summarise`'s numbers; ``figure``: the learning-curve figure's path
    relative to the report."""
    from drill_env.suite import task

    algos, names, b = s["algos"], s["tasks"], s["budget"]
    L = [f"# Results: the task suite {version}\n",
         "Regenerated by one command (it reuses the runs already trained and evaluated in its folder):\n",
         f"```bash\n{command}\n```\n",
         "Definitions: `training/suite_benchmark.py`'s docstring. Score of an episode: its return "
         "(`reward_mode=\"cost_per_metre\"`, −cost per metre / 100 USD/m), normalised per task by the suite's "
         "stored references, (score − random) / (oracle − random): 0 is `random`, 1 the `oracle`. Models are "
         "selected on the task's validation seeds and scored on its evaluation seeds (disjoint). Intervals: 95 % "
         "hierarchical bootstrap (training seeds, then evaluation seeds; `training/bench_stats.py`).\n"]  # fmt: skip
    if s.get("provenance"):
        L.append(s["provenance"] + " Every number below is recomputed from the runs' records (the JSON file of "
                 "this report's name beside it) by `tests/training/test_suite_results.py`.\n")  # fmt: skip
    L.append("## Compute budget\n")
    L.append(
        "Training budgets: "
        + ", ".join(f"{a.upper()} {n:,} env steps per run" for a, n in b["timesteps"].items())
        + f"; {b['runs']} runs ({len(algos)} algorithms × {len(names)} tasks × {n_seeds} training seeds). CPU "
        f"time (`time.process_time`): training {b['train_cpu_s'] / 3600:.2f} CPU-h (median per run: "
        + ", ".join(f"{a.upper()} {v:.0f} s" for a, v in b["train_cpu_s_per_run"].items())
        + f"), evaluation {b['eval_cpu_s'] / 3600:.2f} CPU-h: **{b['total_cpu_h']:.2f} CPU-hours in all**; the "
        "references' computation (`python -m training.suite_references`) is not included.\n"
    )
    L.append("## Normalised IQM per task\n")
    L.append("| task | " + " | ".join(f"{a.upper()} IQM [95 % CI]" for a in algos)
             + " | constant_best | " + " | ".join(f"P({a.upper()} > constant_best)" for a in algos) + " |")  # fmt: skip
    L.append("|---" * (2 + 2 * len(algos)) + "|")
    for n in names:
        cells = [_fmt(s["per_task"][a][n]["iqm"]) if n in s["per_task"][a] else "—" for a in algos]
        poi = [
            _fmt(s["per_task"][a][n]["poi_vs_constant_best"]) if n in s["per_task"][a] else "—" for a in algos
        ]
        hard = " (estimation-hard)" if task(n, version).estimation_hard else ""
        L.append(f"| `{n}`{hard} | " + " | ".join(cells) + f" | {s['references'][n]['constant_best']:.2f} | "
                 + " | ".join(poi) + " |")  # fmt: skip
    L.append("\n## Paired difference against constant_best\n")
    L.append("Mean normalised score minus `constant_best`'s on the same evaluation seeds, with its 95 % hierarchical-"
             "bootstrap interval: unlike the IQM, the mean keeps every training seed, so a seed that learned a poor "
             "policy pulls it down.\n")  # fmt: skip
    L.append("| task | " + " | ".join(f"{a.upper()} − constant_best [95 % CI]" for a in algos) + " |")
    L.append("|---" * (1 + len(algos)) + "|")
    for n in names:
        cells = [_fmt(s["per_task"][a][n]["diff_vs_constant_best"], 3) if n in s["per_task"][a] else "—"
                 for a in algos]  # fmt: skip
        L.append(f"| `{n}` | " + " | ".join(cells) + " |")
    L.append("\n## Aggregated over tasks\n")
    L.append("| agent | IQM normalised [95 % CI] | P(agent > constant_best) [95 % CI] |")
    L.append("|---|---|---|")
    for a in algos:
        o = s["overall"][a]
        L.append(f"| {a.upper()} | {_fmt(o['iqm'])} | {_fmt(o['poi_vs_constant_best'])} |")
    L.append(f"| constant_best | {_fmt(s['overall']['constant_best']['iqm'])} | — |")
    L += learning_section(s, figure)
    L.append("\n## Closing note\n")
    L.append(
        "Per-task normalised IQM: "
        + "; ".join(f"`{n}` " + ", ".join(f"{a.upper()} {s['per_task'][a][n]['iqm'][0]:.2f}" for a in algos
                                          if n in s["per_task"][a]) for n in names)
        + f". Compute: {b['total_cpu_h']:.2f} CPU-hours.\n"
    )  # fmt: skip
    return "\n".join(L) + "\n"


def run_suite(args: Any, argv: Sequence[str] | None = None) -> int:
    """``python -m training.benchmark --suite VERSION`` (module docstring), from :mod:`training.benchmark`'s
    parsed arguments (``--algos --seeds --tasks --timesteps --out --phase --jobs --eval-points --hp
    --frame-stack --bootstrap-reps --results-md --figure-dir --no-figures``, ``--eval-seeds`` to score on the first N evaluation seeds only)."""
    from drill_env.suite import VERSIONS, task, tasks
    from training.benchmark import parse_hp, parse_timesteps

    version = args.suite
    if version not in VERSIONS:
        raise ValueError(f"--suite must be one of {VERSIONS}, got {version!r}")
    for a in args.algos:
        if a not in SUITE_ALGOS:
            raise ValueError(f"--algos for a suite must be among {SUITE_ALGOS}, got {a!r}")
    all_names = [t.name for t in tasks(version)]
    names = args.tasks or all_names
    for n in names:
        if n not in all_names:
            raise ValueError(f"--tasks: suite {version} has no task {n!r}; its tasks: {all_names}")
        if not task(n, version).reference:
            raise ValueError(f"task {n!r} of suite {version} has no stored references yet (python -m "
                             f"training.suite_references --suite {version} --tasks {n}); leave it out with --tasks")  # fmt: skip
    algos = list(args.algos)
    steps = (parse_timesteps(args.timesteps, algos) if args.timesteps
             else {a: DEFAULT_TIMESTEPS[a] for a in algos if a in DEFAULT_TIMESTEPS})  # fmt: skip
    runs = plan(algos, names, args.seeds, steps, frame_stack=getattr(args, "frame_stack", 1))
    n_eval = None if args.eval_seeds is None else int(args.eval_seeds)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cmd = shlex.join(["python", "-m", "training.benchmark", *(sys.argv[1:] if argv is None else argv)])
    with (out / "command.txt").open("a") as fh:
        fh.write(cmd + "\n")
    hp = parse_hp(args.hp)
    if "train" in args.phase or "eval" in args.phase:
        records = run_all(runs, out, version, jobs=getattr(args, "jobs", 1), eval_points=args.eval_points,
                          hp=hp, n_eval_seeds=n_eval)  # fmt: skip
    else:
        paths = [out / "runs" / r.folder / "suite_eval.json" for r in runs]
        records = [json.loads(p.read_text()) for p in paths if p.is_file()]
    if "report" in args.phase:
        write_report(args, out, version, cmd, records)
        print(f"report: {out / 'suite_report.md'}" + (f" and {args.results_md}" if args.results_md else ""))
    return 0


def write_report(args: Any, out: Path, version: str, cmd: str, records: list[dict[str, Any]]) -> None:
    """Step 4 and 5 (module docstring): the scores, the learning curves and the report into ``out`` and
    ``--results-md``, each report with a JSON file of its name beside it (the records, the curves and the scores:
    what ``tests/training/test_suite_results.py`` recomputes the report from)."""
    from drill_env.atomicio import write_json, write_text
    from training.benchmark_report import provenance

    if not records:
        raise ValueError(f"no evaluated runs in {out}/runs: run the train and eval phases first")
    s = summarise(records, version, reps=args.bootstrap_reps)
    fig, curves_json = None, {}
    if not getattr(args, "no_figures", False):
        from training import suite_figures

        cv = suite_figures.curves(out, records, version)
        curves_json = {n: {a: {**c, "steps": np.asarray(c["steps"]).tolist(),
                               "runs": np.asarray(c["runs"]).tolist()} for a, c in per.items()}
                       for n, per in cv.items()}  # fmt: skip
        s["learning"] = {n: {a: suite_figures.instability(c) for a, c in per.items() if len(c["runs"])}
                         for n, per in cv.items()}  # fmt: skip
        if cv:
            fig_dir = Path(getattr(args, "figure_dir", None) or out)
            fig_dir.mkdir(parents=True, exist_ok=True)
            fig = suite_figures.figure({n: cv[n] for n in s["tasks"] if n in cv},
                                       fig_dir / f"suite_{version}_learning_curves.png", version)  # fmt: skip
    s["provenance"] = provenance(out)
    write_json(out / "suite_scores.json", s, indent=1)
    for dest in [out / "suite_report.md", *([Path(args.results_md)] if args.results_md else [])]:
        rel = None if fig is None else os.path.relpath(fig.resolve(), dest.resolve().parent)
        write_text(dest, markdown(s, version, cmd, args.seeds, figure=rel))
        # beside the report: what a test needs to recompute every number of it
        write_json(dest.with_suffix(".json"), {"version": version, "command": cmd, "n_seeds": args.seeds,
                                               "figure": rel, "bootstrap_reps": args.bootstrap_reps,
                                               "records": records, "curves": curves_json, "scores": s}, indent=1)  # fmt: skip
