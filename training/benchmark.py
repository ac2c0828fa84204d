"""Benchmark learned agents the way the field reports: several training seeds, held-out formations, rliable.

``python -m training.benchmark --algos ppo sac --seeds 5 --scenarios default random --timesteps 600000 --out DIR``

Three phases (``--phase``, default all of them; a finished phase's files are reused, so re-running the command
only does what is missing):

1. **train** — every (algorithm, training scenario, seed) with :func:`training.train.train` into
   ``DIR/runs/<algo>_<scenario>_s<seed>/`` (SB3 / torch seed ``1000·k`` for the k-th seed, so the training envs
   ``seed + i`` of different seeds never overlap; EvalCallback's validation seeds 10000… give the learning
   curves). A run with a ``model.zip`` and a finished ``summary.json`` is skipped; an unfinished one resumes.
   ``--jobs N`` trains N runs at once (one numba thread each). ``recurrent_ppo`` (sb3-contrib's RecurrentPPO:
   the observation is the estimator's state, not the formation) and ``--frame-stack K`` go through
   :mod:`training.benchmark_models`.
2. **eval** — for every evaluation scenario one :func:`training.evaluate.evaluate` of all classical baselines,
   the oracle and every trained model on the same held-out seeds ``100000…`` (disjoint from training and
   validation), into ``DIR/eval/<scenario>/`` (``per_episode.csv`` and the harness's tables, with the
   ``normalised_score`` column).
3. **report** — ``DIR/report.md``, ``DIR/scores.json`` and the figures, from the per-episode files:

   * the score of an episode is its normalised footage rate ``(agent − random) / (oracle − random)``, the
     references being the mean true ROP of ``random`` and ``oracle`` on that scenario's held-out seeds (D4RL's
     normalised return): 0 is random, 1 is the oracle;
   * a learned agent (``<algo>@<train scenario>``) has a score matrix (training seeds × tasks), a task being
     one held-out seed of one evaluation scenario, an entry the score of that seed's episode; a baseline has one
     row (it is not trained);
   * IQM (interquartile mean, the 25 % trimmed mean over runs × tasks) and its 95 % stratified-bootstrap
     interval (rliable, Agarwal et al. 2021, resampling runs within tasks and tasks: ``task_bootstrap``, so a
     baseline's interval reflects the finite set of held-out formations), per evaluation scenario and overall;
   * the probability of improvement ``P(X > Y)`` (Mann–Whitney, averaged over tasks) of every learned agent
     over the best classical baseline of each scenario (highest mean score), with its bootstrap interval;
   * performance profiles (fraction of runs × tasks with a score above τ) with bootstrap bands;
   * learning curves: IQM over training seeds of the validation return at each evaluation, with 95 % bootstrap
     intervals;
   * the harness's paired comparison: per held-out seed, learned agent minus the best classical baseline in
     true ROP [m/h], mean ± 95 % t-interval over (training seed, held-out seed) pairs, and per training seed.

``--results-md PATH`` also writes the report there (``training/RESULTS.md``).
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import math
import os
import shlex
import socket
import sys
import textwrap
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.atomicio import AtomicWriteError, atomic_open, savefig, write_json, write_text
from drill_env.cliargs import positive_int

SCENARIO_ENV_IDS = {
    "default": "drill_env/RopControl-v0",
    "random": "drill_env/RopControlRandom-v0",
    "connections": "drill_env/RopControlConnections-v0",
}
BENCH_ALGOS = ("ppo", "sac", "td3", "a2c", "recurrent_ppo")
SEED_STRIDE = 1000
CLASSICAL = (
    "constant",
    "constant_best",
    "rop_seeker",
    "extremum_seeking",
    "extremum_seeking_mse",
    "mse_founder",
)
REFERENCES = ("random", "oracle")
PHASES = ("train", "eval", "report")


@dataclass(frozen=True)
class RunSpec:
    algo: str
    scenario: str  # training scenario
    seed_index: int
    timesteps: int
    frame_stack: int = 1

    @property
    def seed(self) -> int:
        return SEED_STRIDE * self.seed_index

    @property
    def label(self) -> str:
        """The agent's name in the tables: ``<algo>@<train scenario>`` (``+fsK`` with frame stacking)."""
        fs = f"+fs{self.frame_stack}" if self.frame_stack > 1 else ""
        return f"{self.algo}{fs}@{self.scenario}"

    @property
    def folder(self) -> str:
        fs = f"_fs{self.frame_stack}" if self.frame_stack > 1 else ""
        return f"{self.algo}{fs}_{self.scenario}_s{self.seed}"


def env_id_of(scenario: str) -> str:
    if scenario not in SCENARIO_ENV_IDS:
        raise ValueError(f"scenario must be one of {sorted(SCENARIO_ENV_IDS)}, got {scenario!r}")
    return SCENARIO_ENV_IDS[scenario]


def parse_timesteps(items: Sequence[str], algos: Sequence[str]) -> dict[str, int]:
    """``--timesteps 600000`` (every algorithm) or ``--timesteps ppo=600000 sac=80000`` (per algorithm)."""
    out: dict[str, int] = {}
    default: int | None = None
    for item in items:
        key, sep, val = item.partition("=")
        try:
            n = int(float(val if sep else key))
        except ValueError:
            raise ValueError(f"--timesteps: {item!r} is neither N nor algo=N") from None
        if n < 1:
            raise ValueError(f"--timesteps must be >= 1, got {item!r}")
        if sep:
            if key not in algos:
                raise ValueError(f"--timesteps {item!r}: {key!r} is not one of --algos {list(algos)}")
            out[key] = n
        else:
            default = n
    for a in algos:
        if a not in out:
            if default is None:
                raise ValueError(f"--timesteps: no budget for {a!r} (give N or {a}=N)")
            out[a] = default
    return out


def plan_runs(
    algos: Sequence[str],
    train_scenarios: Sequence[str],
    n_seeds: int,
    timesteps: dict[str, int],
    frame_stack: int = 1,
) -> list[RunSpec]:
    for a in algos:
        if a not in BENCH_ALGOS:
            raise ValueError(f"algo must be one of {BENCH_ALGOS}, got {a!r}")
    for s in train_scenarios:
        env_id_of(s)
    if n_seeds < 1:
        raise ValueError(f"--seeds must be >= 1, got {n_seeds}")
    if frame_stack < 1:
        raise ValueError(f"--frame-stack must be >= 1, got {frame_stack}")
    # seed-major order: a benchmark stopped early still has every (algorithm, scenario) with the same seeds
    return [
        RunSpec(a, s, k, timesteps[a], frame_stack if a != "recurrent_ppo" else 1)
        for k in range(n_seeds)
        for a in algos
        for s in train_scenarios
    ]


# ---------------------------------------------------------------------- phase 1: training
def run_done(folder: Path) -> bool:
    p = folder / "summary.json"
    if not (folder / "model.zip").is_file() or not p.is_file():
        return False
    try:
        return bool(json.loads(p.read_text()).get("finished"))
    except (OSError, ValueError):
        return False


LOCK_NAME = ".training.lock"


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, another user's
        return True
    return True


def acquire_run_lock(folder: Path) -> Path:
    """Mark ``folder`` as being trained by this process (``.training.lock`` with its PID and host) and return the
    lock's path (remove it when done). A lock of a live process on this host is refused, naming the PID; a lock
    whose process is gone (an interrupted run) is taken over.

    Raises:
        RuntimeError: another live process is training into ``folder``.
    """
    folder.mkdir(parents=True, exist_ok=True)
    lock = folder / LOCK_NAME
    me = f"{os.getpid()} {socket.gethostname()}"
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            try:
                pid_s, _, host = lock.read_text().partition(" ")
                pid = int(pid_s)
            except (OSError, ValueError):
                pid, host = -1, ""
            if pid > 0 and host == socket.gethostname() and _pid_alive(pid):
                raise RuntimeError(
                    f"{folder}: being trained by process {pid} (a benchmark still running, or a training worker "
                    f"left over from an interrupted one: stop it, or delete {lock} if it is not training)"
                ) from None
            lock.unlink(missing_ok=True)  # stale: its process is gone
            continue
        with os.fdopen(fd, "w") as fh:
            fh.write(me)
        return lock
    raise RuntimeError(f"{folder}: could not take {lock}")


def watch_parent(parent_pid: int, period_s: float = 2.0) -> None:
    """Exit this process (a training worker) as soon as ``parent_pid`` is no longer its parent: a benchmark that is
    interrupted (Ctrl-C, kill) must not leave workers writing into run folders behind it. A daemon thread."""
    import threading

    def loop() -> None:
        while True:
            time.sleep(period_s)
            if os.getppid() != parent_pid:
                os._exit(3)

    threading.Thread(target=loop, name="watch-parent", daemon=True).start()


def train_one(
    spec: RunSpec,
    root: str,
    eval_points: int,
    n_eval_episodes: int,
    hp: dict[str, Any], hyperparams: str | None = None, eval_after: Sequence[str] = (), n_eval_seeds: int = 16,
    checkpoint: str = "final",
) -> dict:  # fmt: skip
    """Train one run (a worker of :func:`train_all`); returns its folder, timesteps and seconds."""
    folder = Path(root) / "runs" / spec.folder
    if run_done(folder):
        return {"folder": str(folder), "skipped": True}
    lock = acquire_run_lock(folder)
    try:
        return _train_locked(spec, root, folder, eval_points, n_eval_episodes, hp, hyperparams, eval_after,
                             n_eval_seeds, checkpoint)  # fmt: skip
    finally:
        lock.unlink(missing_ok=True)


def _train_locked(
    spec: RunSpec, root: str, folder: Path, eval_points: int, n_eval_episodes: int, hp: dict[str, Any],
    hyperparams: str | None, eval_after: Sequence[str], n_eval_seeds: int, checkpoint: str,
) -> dict:  # fmt: skip
    t0 = time.perf_counter()
    c0 = time.process_time()
    eval_freq = max(spec.timesteps // max(eval_points, 1), 1)
    resume = (folder / "config.yml").exists()
    kw: dict[str, Any] = dict(
        seed=spec.seed, timesteps=spec.timesteps, out=folder, eval_freq=eval_freq, n_eval_episodes=n_eval_episodes,
        checkpoint_freq=max(spec.timesteps // 4, 1), keep_checkpoints=2, progress=False, resume=resume,
        overrides=dict(hp.get(spec.algo, {})), hyperparams=hyperparams,
        command=f"training.benchmark run {spec.label} seed {spec.seed} ({spec.timesteps} timesteps)",
    )  # fmt: skip
    if spec.algo == "recurrent_ppo" or spec.frame_stack > 1:
        from training.benchmark_models import train_variant

        res = train_variant(spec.algo, env_id_of(spec.scenario), frame_stack=spec.frame_stack, **kw)
    else:
        from training.train import train

        res = train(spec.algo, env_id_of(spec.scenario), **kw)
    out = {
        "folder": str(folder),
        "skipped": False,
        "timesteps": res.timesteps,
        "seconds": time.perf_counter() - t0,
        "cpu_seconds": time.process_time() - c0,
    }
    for sc in eval_after:  # evaluate the new model at once (pipelined with the other training runs)
        try:
            spec_a = agent_specs([spec], Path(root), checkpoint)[-1]
            eval_one(spec_a, sc, Path(root), n_eval_seeds, log=lambda m: None)
        except Exception as exc:  # the eval phase retries; a failed evaluation must not stop the training
            out["eval_error"] = f"{sc}: {exc!r}"
    return out


def _train_worker(args: tuple) -> dict:
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    return train_one(*args)


def train_all(
    runs: Sequence[RunSpec], out: Path, *, jobs: int = 1, eval_points: int = 6, n_eval_episodes: int = 8,
    hp: dict[str, Any] | None = None, hyperparams: str | None = None, eval_after: Sequence[str] = (),
    n_eval_seeds: int = 16, checkpoint: str = "final", log: Any = print,
) -> list[dict]:  # fmt: skip
    """Phase 1 (module docstring). With ``jobs`` > 1 the runs go to a process pool (spawned, one numba thread
    each); a log line per finished run, and ``out/train_log.jsonl`` records timesteps and CPU seconds."""
    todo = [r for r in runs if not run_done(out / "runs" / r.folder)]
    log(
        f"train: {len(runs) - len(todo)} of {len(runs)} runs already done, {len(todo)} to go ({jobs} at once)"
    )
    args = [(r, str(out), eval_points, n_eval_episodes, hp or {}, hyperparams, tuple(eval_after), n_eval_seeds,
             checkpoint) for r in todo]  # fmt: skip
    results: list[dict] = []
    logf = out / "train_log.jsonl"

    def record(spec: RunSpec, r: dict) -> None:
        r = {"run": spec.folder, "label": spec.label, **r}
        results.append(r)
        old = logf.read_text() if logf.is_file() else ""
        write_text(logf, old + json.dumps(r) + "\n")  # the whole file rewritten: never a torn line
        log(f"  {spec.folder}: {r.get('timesteps', '?')} steps, {r.get('seconds', 0):.0f} s")

    if jobs <= 1 or len(args) <= 1:
        for spec, a in zip(todo, args):
            record(spec, train_one(*a))
        return results
    import multiprocessing as mp
    from concurrent.futures import as_completed

    from drill_env.parallel import process_pool

    old = os.environ.get("NUMBA_NUM_THREADS")
    os.environ["NUMBA_NUM_THREADS"] = "1"  # inherited by the spawned workers
    try:
        with process_pool(
            jobs, mp_context=mp.get_context("spawn"), initializer=watch_parent, initargs=(os.getpid(),)
        ) as pool:
            futs = {pool.submit(_train_worker, a): spec for spec, a in zip(todo, args)}
            for f in as_completed(futs):
                record(futs[f], f.result())
    finally:
        if old is None:
            os.environ.pop("NUMBA_NUM_THREADS", None)
        else:
            os.environ["NUMBA_NUM_THREADS"] = old
    return results


# ---------------------------------------------------------------------- phase 2: held-out evaluation
def run_label(spec: RunSpec) -> str:
    """A trained model's row in the evaluation tables: ``<algo>@<train scenario>#<seed>``."""
    return f"{spec.label}#{spec.seed}"


def model_path(spec: RunSpec, out: Path, checkpoint: str = "final") -> Path:
    folder = out / "runs" / spec.folder
    return folder / "eval" / "best_model.zip" if checkpoint == "best" else folder / "model.zip"


def agent_specs(runs: Sequence[RunSpec], out: Path, checkpoint: str = "final") -> list[Any]:
    """The agents of one evaluation: random, the classical baselines, the oracle (plans cached in
    ``out/oracle_cache``) and every trained model that exists."""
    from agents.oracle import OracleAgent
    from training.evaluate import AgentSpec, parse_agent

    cache = out / "oracle_cache"

    def oracle_factory(cfg: Any) -> Any:
        return OracleAgent(cfg, cache_dir=cache)

    specs: list[Any] = [parse_agent(n) for n in ("random", *CLASSICAL)]
    specs.append(AgentSpec("oracle", oracle_factory, False, "oracle", "reference oracle"))
    for r in runs:
        p = model_path(r, out, checkpoint)
        if not p.is_file():
            continue
        if r.algo == "recurrent_ppo" or r.frame_stack > 1:
            from training.benchmark_models import variant_spec

            specs.append(variant_spec(run_label(r), p, r.algo, r.frame_stack))
        else:
            specs.append(parse_agent(f"{run_label(r)}={p}"))
    return specs


def eval_seeds(n_seeds: int) -> list[int]:
    from training.evaluate import DEFAULT_SEED_BASE

    return list(range(DEFAULT_SEED_BASE, DEFAULT_SEED_BASE + n_seeds))


def eval_one(spec: Any, scenario: str, out: Path, n_seeds: int, log: Any = print) -> Path:
    """One agent on one evaluation scenario's held-out seeds into ``out/eval/<scenario>/agents/<label>/`` (the
    harness's files; kept when it exists for the same seeds). For the oracle its plans are made first, seed by
    seed, into ``out/oracle_cache`` (the slow part on random formations). CPU seconds in ``cpu.json``."""
    from agents.oracle import precompute_plans
    from training.evaluate import evaluate

    dest = out / "eval" / scenario / "agents" / spec.label
    seeds = eval_seeds(n_seeds)
    env_id = env_id_of(scenario)
    key = eval_key(spec, env_id, seeds)
    if key is not None and eval_done(dest, key):
        return dest
    c0 = time.process_time()
    planned = precompute_plans(env_id, seeds, out / "oracle_cache") if spec.name == "oracle" else 0
    c1 = time.process_time()
    evaluate([spec], env_id, n_seeds=n_seeds, out=dest, regret=False, figures=False, progress=False)
    c2 = time.process_time()
    write_json(dest / "cpu.json", {"seeds": seeds, "key": key, "oracle_plan_cpu_s": c1 - c0, "eval_cpu_s": c2 - c1,
                                   "oracle_plans_made": planned})  # fmt: skip  # last: it marks the cell done
    log(f"  eval {scenario} {spec.label}: {c2 - c0:.0f} CPU s")
    return dest


def eval_key(spec: Any, env_id: str, seeds: Sequence[int]) -> str | None:
    """The key of one (agent, evaluation scenario) cell: everything its result depends on (the agent's source:
    baseline name or a digest of its model files; the env id and its registered config; the held-out seeds);
    None for an agent without a source (always recomputed)."""
    from drill_env.cellstore import cell_key
    from training.vec_env import env_config

    if not spec.source:
        return None
    return cell_key(eval_one, (spec.label, spec.name, spec.source, env_id, env_config(env_id), list(seeds)))


def eval_done(dest: Path, key: str) -> bool:
    """Whether ``dest`` holds a finished evaluation of the cell ``key`` (``cpu.json`` is written last)."""
    try:
        meta = json.loads((dest / "cpu.json").read_text())
    except (OSError, ValueError):
        return False
    return (
        meta.get("key") == key and (dest / "per_episode.csv").is_file() and (dest / "summary.json").is_file()
    )


def evaluate_scenario(
    runs: Sequence[RunSpec], scenario: str, out: Path, *, n_seeds: int = 16, checkpoint: str = "final",
    log: Any = print,
) -> Path:  # fmt: skip
    """Phase 2 for one evaluation scenario (module docstring): every agent with :func:`eval_one` (kept when
    done), then the merged ``out/eval/<scenario>/per_episode.csv``, ``results.csv`` / ``results.md`` (the
    harness's table) with the normalised scores against this scenario's random and oracle means."""
    from training.evaluate import METRICS, NORMALISE_REFERENCES, markdown_table, normalised_score, t_interval

    specs = agent_specs(runs, out, checkpoint)
    log(f"eval {scenario}: {len(specs)} agents on {n_seeds} held-out seeds")
    dirs = [eval_one(sp, scenario, out, n_seeds, log) for sp in specs]
    per = {sp.label: read_per_episode(d / "per_episode.csv")[sp.label] for sp, d in zip(specs, dirs)}
    name_of = {sp.name: sp.label for sp in specs if sp.name}
    lo, hi = (float(np.mean(per[name_of[r]]["rop_true_m_per_h"])) for r in NORMALISE_REFERENCES)
    rows = []
    for sp, d in zip(specs, dirs):
        pe = per[sp.label]
        pe["normalised_score"] = normalised_score(pe["rop_true_m_per_h"], lo, hi)
        row = json.loads((d / "summary.json").read_text())["rows"][0]
        row["agent"] = sp.label
        for m in METRICS:
            if m in pe:
                row[m], row[f"{m}_ci95"] = t_interval(pe[m])
        rows.append(row)
    dest = out / "eval" / scenario
    cols = list(next(iter(per.values())))
    with atomic_open(dest / "per_episode.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["agent", *cols])
        for lab, pe in per.items():
            for i in range(len(pe["seed"])):
                w.writerow([lab, *(f"{int(pe[k][i])}" if k == "seed" else f"{pe[k][i]:.9g}" for k in cols)])
    with atomic_open(dest / "results.csv", "w", newline="") as fh:
        w2 = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w2.writeheader()
        for r in rows:
            w2.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    write_text(dest / "results.md", markdown_table(rows))
    cpu = [json.loads((d / "cpu.json").read_text()) for d in dirs]
    write_json(dest / "benchmark_eval.json", {
        "labels": [sp.label for sp in specs], "seeds": eval_seeds(n_seeds), "env_id": env_id_of(scenario),
        "checkpoint": checkpoint, "oracle_plan_cpu_s": sum(c["oracle_plan_cpu_s"] for c in cpu),
        "eval_cpu_s": sum(c["eval_cpu_s"] for c in cpu),
    }, indent=1)  # fmt: skip
    return dest


# ---------------------------------------------------------------------- phase 3: report
def read_per_episode(path: Path) -> dict[str, dict[str, np.ndarray]]:
    """``per_episode.csv`` of an evaluation → {agent: {column: array over seeds}} (seed order kept)."""
    rows: dict[str, dict[str, list[float]]] = {}
    with path.open() as fh:
        for r in csv.DictReader(fh):
            d = rows.setdefault(r["agent"], {})
            for k, v in r.items():
                if k != "agent":
                    d.setdefault(k, []).append(float(v) if v not in ("", "nan") else math.nan)
    return {a: {k: np.asarray(v) for k, v in d.items()} for a, d in rows.items()}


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


def _stratified(*arrays: np.ndarray, task_bootstrap: bool = False, seed: int = 0) -> Any:
    """rliable's stratified bootstrap of ``arrays`` (runs × tasks …): ``StratifiedBootstrap`` for one array,
    ``StratifiedIndependentBootstrap`` (each array resampled on its own) for several.

    rliable 1.2 hands ``random_state=`` to arch's bootstrap, which the arch releases that import under pandas 3
    (arch ≥ 8) call ``seed=``; this builds rliable's classes with the right keyword and otherwise leaves them
    alone. rliable draws its indices from NumPy's global generator: :func:`_conf_int` seeds it for the call.
    """
    from arch import bootstrap as arch_bs
    from rliable import library as rly

    if len(arrays) == 1:
        bs = rly.StratifiedBootstrap.__new__(rly.StratifiedBootstrap)
        _arch_init(arch_bs.IIDBootstrap, bs, arrays, seed)
        bs._args_shape = arrays[0].shape
        bs._num_tasks = arrays[0].shape[1]
        bs._parameters = [bs._num_tasks, task_bootstrap]
        bs._task_bootstrap = task_bootstrap
        bs._strata_indices = bs._get_strata_indices()
        return bs
    ibs = rly.StratifiedIndependentBootstrap.__new__(rly.StratifiedIndependentBootstrap)
    _arch_init(arch_bs.IndependentSamplesBootstrap, ibs, arrays, seed)
    ibs._args_shapes = [a.shape for a in arrays]
    ibs._kwargs_shapes = {}
    ibs._args_strata_indices = [ibs._get_strata_indices(a.shape) for a in arrays]
    ibs._kwargs_strata_indices = {}
    return ibs


def _arch_init(cls: Any, obj: Any, arrays: Sequence[np.ndarray], seed: int) -> None:
    try:
        cls.__init__(obj, *arrays, seed=seed)
    except TypeError:  # arch < 7
        cls.__init__(obj, *arrays, random_state=np.random.RandomState(seed))


def _conf_int(bs: Any, func: Any, reps: int, seed: int = 0) -> np.ndarray:
    """95 % percentile interval (2 × …) of ``func`` under the bootstrap ``bs``, reproducible for ``seed``."""
    state = np.random.get_state()  # noqa: NPY002 (rliable draws from the global generator)
    np.random.seed(seed)  # noqa: NPY002
    try:
        return np.asarray(bs.conf_int(func, reps=reps, size=0.95, method="percentile"))
    finally:
        np.random.set_state(state)  # noqa: NPY002


def iqm(scores: np.ndarray) -> float:
    """Interquartile mean over runs × tasks (rliable's ``aggregate_iqm``: the 25 % trimmed mean)."""
    from rliable import metrics

    return float(metrics.aggregate_iqm(np.asarray(scores)))


def interval_estimates(
    tables: dict[str, np.ndarray], reps: int = 5000, seed: int = 0
) -> dict[str, tuple[float, float, float, float]]:
    """{agent: (IQM, lo, hi, mean)}: rliable's stratified bootstrap 95 % interval of the IQM over runs and
    tasks (``task_bootstrap=True``)."""
    from rliable import metrics

    def f(x: np.ndarray) -> np.ndarray:
        return np.array([metrics.aggregate_iqm(x)])

    out: dict[str, tuple[float, float, float, float]] = {}
    for k, v in tables.items():
        v = np.asarray(v, dtype=np.float64)
        ci = _conf_int(_stratified(v, task_bootstrap=True, seed=seed), f, reps, seed)
        out[k] = (float(f(v)[0]), float(ci[0, 0]), float(ci[1, 0]), float(np.mean(v)))
    return out


def probability_of_improvement(
    x: np.ndarray, y: np.ndarray, reps: int = 5000, seed: int = 0
) -> tuple[float, float, float]:
    """P(X > Y) averaged over tasks (rliable: Mann–Whitney U / (n_x n_y) per task) and its stratified
    bootstrap 95 % interval (runs of X and of Y resampled independently within tasks)."""
    from rliable import metrics

    def f(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.array([metrics.probability_of_improvement(a, b)])

    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    ci = _conf_int(_stratified(x, y, seed=seed), f, reps, seed)
    return float(f(x, y)[0]), float(ci[0, 0]), float(ci[1, 0])


def learning_curves(
    runs: Sequence[RunSpec], out: Path, reps: int = 2000
) -> dict[str, dict[str, list[float]]]:
    """Validation return (EvalCallback's mean over its episodes) at each evaluation, IQM over training seeds
    with a 95 % bootstrap interval, per learned agent."""
    from rliable import metrics

    groups: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    n_episodes = 0
    for r in runs:
        npz = out / "runs" / r.folder / "eval" / "evaluations.npz"
        if npz.is_file():
            d = np.load(npz)
            groups.setdefault(r.label, []).append((d["timesteps"], d["results"].mean(axis=1)))
            n_episodes = int(d["results"].shape[1])
    curves: dict[str, dict[str, Any]] = {}
    for g, items in groups.items():
        # a resumed run's EvalCallback restarts its file: each point holds the runs that evaluated there
        steps = sorted({int(t) for ts, _ in items for t in ts})
        iqm_, lo, hi, n = [], [], [], []
        for t in steps:
            v = np.array([vals[list(ts).index(t)] for ts, vals in items if t in ts])[:, None]  # runs × 1 task
            point = float(metrics.aggregate_iqm(v))
            ci = (
                _conf_int(_stratified(v), lambda x: np.array([metrics.aggregate_iqm(x)]), reps)
                if len(v) > 1
                else None
            )
            iqm_.append(point)
            lo.append(float(ci[0, 0]) if ci is not None else point)
            hi.append(float(ci[1, 0]) if ci is not None else point)
            n.append(len(v))
        curves[g] = {
            "timesteps": steps,
            "iqm": iqm_,
            "lo": lo,
            "hi": hi,
            "runs": len(items),
            "runs_per_point": n,
            "episodes": n_episodes,
        }
    return curves


def paired_differences(
    runs: Sequence[RunSpec], scenario: str, out: Path, baseline: str, key: str = "rop_true_m_per_h"
) -> dict[str, dict[str, Any]]:
    """The harness's paired comparison for one evaluation scenario: per held-out seed, learned agent minus
    ``baseline`` in ``key``; mean over training seeds of each seed's difference, mean ± 95 % t-interval over
    seeds, and each training seed's mean difference."""
    from training.evaluate import t_interval

    per = read_per_episode(out / "eval" / scenario / "per_episode.csv")
    base = per[baseline][key]
    diffs: dict[str, list[np.ndarray]] = {}
    for r in runs:
        lab = run_label(r)
        if lab in per:
            diffs.setdefault(r.label, []).append(per[lab][key] - base)
    res: dict[str, dict[str, Any]] = {}
    for g, ds in diffs.items():
        d = np.stack(ds)
        m, h = t_interval(d.mean(axis=0))
        res[g] = {"mean": m, "ci95": h, "per_run": d.mean(axis=1).tolist(), "n_seeds": d.shape[1]}
    return res


def _span(values: Any) -> str:
    v = sorted(values)
    return f"{v[0]}" if v[0] == v[-1] else f"{v[0]}–{v[-1]}"


def significant(p: tuple[float, float, float], paired: dict[str, Any] | None) -> bool:
    """A learned agent beats a baseline significantly: the 95 % interval of P(agent > baseline) lies above 1/2
    and the paired per-seed difference in true ROP is positive beyond its 95 % t-interval."""
    return p[1] > 0.5 and paired is not None and paired["mean"] - paired["ci95"] > 0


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


def report(
    runs: Sequence[RunSpec], eval_scenarios: Sequence[str], out: Path, *, reps: int = 5000, figures: bool = True,
    command: str = "", figure_dir: Path | None = None, link_base: Path | None = None,
) -> str:  # fmt: skip
    """Phase 3: ``out/report.md`` and ``out/scores.json`` (and the figures); returns the Markdown."""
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
    steps = {r.algo: r.timesteps for r in runs}
    seeds_of = {g: int(tables[g].shape[0]) for g in learned}
    n_eval = {s: int((sc_of == s).sum()) for s in eval_scenarios}
    refs = {}
    for s in eval_scenarios:
        per = read_per_episode(out / "eval" / s / "per_episode.csv")
        refs[s] = {k: float(np.mean(per[k]["rop_true_m_per_h"])) for k in REFERENCES}
    raw = {s: read_per_episode(out / "eval" / s / "per_episode.csv") for s in eval_scenarios}

    def rop(agent_rows: list[str], s: str) -> str:
        v = np.concatenate([raw[s][a]["rop_true_m_per_h"] for a in agent_rows])
        return f"{np.mean(v):.1f}"

    L: list[str] = []
    L.append("# Results: learned agents against the classical baselines and the oracle\n")
    L.append("Regenerated by one command (it reuses the trained runs and evaluations in the folder, so only a "
             "missing part is recomputed):\n")  # fmt: skip
    L.append(f"```bash\n{command}\n```\n")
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
    for s in eval_scenarios:
        L.append(f"## Evaluated on `{s}`\n")
        L.append(
            "IQM of the normalised score with its 95 % stratified-bootstrap interval (rliable, runs and "
            f"held-out seeds resampled, {reps} replications); mean true ROP [m/h]; runs = training seeds "
            "(a baseline is not trained: one run).\n"
        )
        L.append("| agent | runs | IQM normalised score [95 % CI] | mean score | true ROP [m/h] |")
        L.append("|---|---|---|---|---|")
        order = ["oracle", *learned, *[c for c in CLASSICAL if c in tables], "random"]
        for a in order:
            v = per_sc[s][a]
            rows = (
                [a]
                if a not in learned
                else [run_label(r) for r in runs if r.label == a and run_label(r) in raw[s]]
            )
            L.append(f"| {a} | {tables[a].shape[0]} | {_ci(v)} | {v[3]:.2f} | {rop(rows, s)} |")
        bc = best_classical[s]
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
    best_g = max(learned, key=lambda g: overall[g][0])
    L.append("## Verdict\n")
    for s in eval_scenarios:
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
    if "random" in eval_scenarios:
        bs = max(learned, key=lambda g: per_sc["random"][g][0])
        if bs:  # the gap to the oracle stays, whatever the verdict against the classical baselines
            worn = {k: 100 * float(np.mean(v["worn_out"])) for k, v in raw["random"].items()}
            best_runs = [run_label(r) for r in runs if r.label == bs and run_label(r) in raw["random"]]
            L.append(NEEDS.format(oracle_worn=worn["oracle"], best=bs,
                                  best_worn=float(np.mean([worn[b] for b in best_runs]))) + "\n")  # fmt: skip
    L.append("## Overall (all evaluation scenarios as tasks)\n")
    L.append("| agent | IQM normalised score [95 % CI] |")
    L.append("|---|---|")
    for a in ["oracle", *learned, *[c for c in CLASSICAL if c in tables], "random"]:
        L.append(f"| {a} | {_ci(overall[a])} |")
    L.append(f"\nBest learned agent by overall IQM: **{best_g}**. " + " ".join(
        f"On `{s}`: P({best_g} > {best_classical[s]}) = {_ci(poi[s][best_g])}." for s in eval_scenarios
    ) + "\n")  # fmt: skip
    fig_names: dict[str, str] = {}
    if figures:
        fig_names = make_figures(tables, tasks, learned, eval_scenarios, curves, out, figure_dir, reps)
        L.append("## Figures\n")
        for k, f in fig_names.items():
            L.append(f"![{k}]({os.path.relpath(f, link_base or out)})\n")
    L.append("## Learning curves (validation return on the training scenario)\n")
    L.append("Seed runs resumed after an interruption restart EvalCallback's record, so early points can hold "
             "fewer seeds (the figure's legend gives the range).\n")  # fmt: skip
    L.append("| agent | timesteps | IQM validation return [95 % CI] at the last evaluation |")
    L.append("|---|---|---|")
    for g, c in curves.items():
        L.append(
            f"| {g} | {c['timesteps'][-1]:,.0f} | {c['iqm'][-1]:.0f} [{c['lo'][-1]:.0f}, {c['hi'][-1]:.0f}] |"
        )
    L.append("\n## Appendix: the evaluation harness's tables\n")
    L.append("Every agent and every training seed (`<algo>@<train scenario>#<seed>`), from `training.evaluate` "
             "(mean ± 95 % t-interval over the held-out seeds; no estimator-regret runs here).\n")  # fmt: skip
    for s in eval_scenarios:
        md = out / "eval" / s / "results.md"
        if md.is_file():
            L.append(f"### Evaluated on `{s}`\n")
            L.append(md.read_text())
    text = "\n".join(L) + "\n"
    write_text(out / "report.md", text)
    write_text(out / "scores.json", json.dumps({
        "tasks": tasks, "tables": {k: v.tolist() for k, v in tables.items()},
        "per_scenario": per_sc, "overall": overall, "best_classical": best_classical,
        "probability_of_improvement": poi, "probability_of_improvement_vs_constant_best": poi_cb,
        "paired": paired, "learning_curves": curves, "budget": budget, "references": refs,
    }, indent=1, default=float))  # fmt: skip
    return text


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
            prof, ci = profile_with_ci(np.asarray(tables[k][:, sc_of == s], dtype=np.float64))
            lab = f"{k} ({tables[k].shape[0]} runs)" if k in learned else k
            ax.plot(taus, prof, label=lab, **styles[k])
            ax.fill_between(taus, ci[0], ci[1], color=styles[k]["color"], alpha=0.12, lw=0)
        ax.set(xlabel="normalised score τ  (0 = random, 1 = oracle)", ylabel="fraction of runs × seeds with score > τ",
               ylim=(-0.02, 1.1), xlim=(taus[0], taus[-1]))  # fmt: skip
        ax.set_title(
            f"performance profile, evaluated on '{s}' ({int((sc_of == s).sum())} held-out seeds)", pad=14
        )
        ax.grid(alpha=0.3)
    caption = textwrap.wrap(
        "lines: score distributions (rliable); bands: 95 % stratified-bootstrap intervals over training seeds and "
        "held-out seeds. Learned agents: colour = algorithm, shade and line style = training scenario; thin broken "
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


# ---------------------------------------------------------------------- command line
def add_arguments(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.add_argument("--algos", nargs="+", default=["ppo", "sac"], choices=BENCH_ALGOS, help="algorithms")
    p.add_argument(
        "--seeds", type=positive_int, default=5, help="training seeds per (algorithm, scenario) (default 5)"
    )
    p.add_argument(
        "--scenarios", nargs="+", default=None, metavar="SCENARIO",
        help=f"train and evaluate on these ({', '.join(SCENARIO_ENV_IDS)}; default: default random)",
    )  # fmt: skip
    p.add_argument(
        "--train-scenarios", nargs="+", default=None, metavar="SCENARIO", help="override --scenarios"
    )
    p.add_argument(
        "--eval-scenarios", nargs="+", default=None, metavar="SCENARIO", help="override --scenarios"
    )
    p.add_argument(
        "--timesteps", nargs="+", default=None, metavar="N|ALGO=N",
        help="training budget: one N for every algorithm, or algo=N items (required without --suite)",
    )  # fmt: skip
    p.add_argument("--out", required=True, help="benchmark folder")
    p.add_argument("--suite", default=None, metavar="VERSION",
                   help="benchmark a task suite (drill_env.suite, e.g. v1): training/suite_benchmark.py")  # fmt: skip
    p.add_argument("--tasks", nargs="+", default=None, metavar="TASK", help="with --suite: these tasks only")
    p.add_argument(
        "--phase", nargs="+", default=list(PHASES), choices=PHASES, help="phases to run (default all)"
    )
    p.add_argument("--jobs", type=positive_int, default=1, help="training runs at once (default 1)")
    p.add_argument(
        "--eval-seeds", type=positive_int, default=None,
        help="held-out seeds per evaluation scenario (default 16; with --suite: the task's, or its first N)",
    )  # fmt: skip
    p.add_argument(
        "--eval-points", type=positive_int, default=6, help="validation evaluations per run (learning curves)"
    )
    p.add_argument("--val-episodes", type=positive_int, default=8, help="validation episodes per evaluation")
    p.add_argument(
        "--frame-stack", type=positive_int, default=1, help="stack the last K observations (1: none)"
    )
    p.add_argument(
        "--hp", nargs="*", default=None, metavar="ALGO:KEY=VALUE",
        help="hyperparameter overrides of one algorithm, e.g. sac:gradient_steps=1 (YAML values)",
    )  # fmt: skip
    p.add_argument(
        "--hyperparams", default=None, help="zoo-format YAML file or folder (default: the package's)"
    )
    p.add_argument("--checkpoint", choices=("final", "best"), default="final",
                   help="evaluate the final model or EvalCallback's best on the validation seeds")  # fmt: skip
    p.add_argument(
        "--bootstrap-reps", type=positive_int, default=5000, help="bootstrap replications (rliable)"
    )
    p.add_argument("--results-md", default=None, help="also write the report to this file")
    p.add_argument("--no-figures", action="store_true", help="no figures")
    p.add_argument("--figure-dir", default=None, help="write the figures here (default: the --out folder)")
    return p


def parse_hp(items: Sequence[str] | None) -> dict[str, dict[str, Any]]:
    import yaml

    out: dict[str, dict[str, Any]] = {}
    for item in items or ():
        algo, sep, kv = item.partition(":")
        if not sep or "=" not in kv:
            raise ValueError(f"--hp must be algo:key=value, got {item!r}")
        k, v = kv.split("=", 1)
        out.setdefault(algo, {})[k.strip()] = yaml.safe_load(v)
    return out


def run_from_args(args: argparse.Namespace, argv: Sequence[str] | None = None) -> int:
    if args.suite is not None:
        from training.suite_benchmark import run_suite

        return run_suite(args, argv)
    if args.tasks:
        raise ValueError("--tasks needs --suite (without it: --scenarios)")
    if not args.timesteps:
        raise ValueError("--timesteps is required (without --suite)")
    if args.eval_seeds is None:
        args.eval_seeds = 16
    scen = args.scenarios or ["default", "random"]
    train_sc = args.train_scenarios or scen
    eval_sc = args.eval_scenarios or scen
    for s in eval_sc:
        env_id_of(s)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    steps = parse_timesteps(args.timesteps, args.algos)
    runs = plan_runs(args.algos, train_sc, args.seeds, steps, args.frame_stack)
    cmd = shlex.join(["python", "-m", "training.benchmark", *(sys.argv[1:] if argv is None else argv)])
    with (out / "command.txt").open("a") as fh:
        fh.write(cmd + "\n")
    if "train" in args.phase:
        train_all(runs, out, jobs=args.jobs, eval_points=args.eval_points, n_eval_episodes=args.val_episodes,
                  hp=parse_hp(args.hp), hyperparams=args.hyperparams,
                  eval_after=eval_sc if "eval" in args.phase else (), n_eval_seeds=args.eval_seeds,
                  checkpoint=args.checkpoint)  # fmt: skip
    if "eval" in args.phase:
        for s in eval_sc:
            evaluate_scenario(runs, s, out, n_seeds=args.eval_seeds, checkpoint=args.checkpoint)
    if "report" in args.phase:
        text = report(
            runs,
            eval_sc,
            out,
            reps=args.bootstrap_reps,
            figures=not args.no_figures,
            command=cmd,
            figure_dir=Path(args.figure_dir) if args.figure_dir else None,
            link_base=Path(args.results_md).parent if args.results_md else None,
        )
        if args.results_md:
            write_text(args.results_md, text)
        print(f"report: {out / 'report.md'}" + (f" and {args.results_md}" if args.results_md else ""))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    p = add_arguments(
        argparse.ArgumentParser(prog="python -m training.benchmark", description=__doc__.split("\n")[0])
    )
    args = p.parse_args(argv)
    try:
        return run_from_args(args, argv)
    except (ValueError, FileNotFoundError, AtomicWriteError) as exc:
        print(f"python -m training.benchmark: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
