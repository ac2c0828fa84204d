"""Hyperparameter and reward-weight search with Ray Tune: ``python -m training.tune --algo ppo --space
training/search/ppo.yml --num-samples K --out DIR [--address ADDR]``.

Each trial is one :func:`training.train.train` run (SB3) with sampled hyperparameters (``--hp`` overrides of the
zoo file) and sampled reward weights (:class:`~drill_env.envs.config.RewardWeights`, the env's ``rewards``
option). Every ``eval_freq`` timesteps the trial scores its current policy with the evaluation harness
(:func:`training.evaluate.run_episodes`, deterministic, on held-out seeds ``eval_seed …``) and reports to Tune;
an ASHA scheduler stops the trials that trail at its rungs. Trials are compared on a reward-independent metric
(default ``rop_true_m_per_h``, the footage rate: metres drilled per hour of the scenario, zero after a torque trip
or a worn-out bit), since their returns are in different units when the reward weights differ.

The search-space file (YAML, read with ``yaml.safe_load``; ``training/search/ppo.yml``)::

    algo: ppo                      # SB3 algorithm (training/hyperparams/<algo>.yml gives the rest)
    env: drill_env/RopControl-v0
    timesteps: 300000              # per trial (the ASHA budget)
    n_envs: 16
    eval_freq: 50000               # timesteps between reports (ASHA's time unit: reports)
    eval_episodes: 4
    metric: rop_true_m_per_h       # any key of the report; mode max or min
    mode: max
    scheduler: {type: asha, grace_period: 2, reduction_factor: 2}   # or {type: fifo}
    hyperparams:                   # SB3 keyword overrides: a constant or one sampler
      learning_rate: {loguniform: [1.0e-4, 1.0e-3]}
      gamma: {choice: [0.995, 0.999]}
    rewards:                       # RewardWeights fields
      vibration: {uniform: [0.0, 1.0]}

Samplers: ``uniform``, ``loguniform``, ``choice``, ``randint``, ``quniform: [lo, hi, q]``. Output in ``--out``:
``results.csv`` (one row per trial: sampled values, best and last report, stop reason), ``results.md``,
``search.png`` (metric over timesteps per trial, and the metric against each sampled value), ``space.yml`` (the
file used), ``command.txt``, and ``tune/`` (Tune's experiment folder: each trial's training run folder under
``<trial>/run``, with the final model.zip, the best-scoring policy as ``eval/best_model.zip`` and TensorBoard
logs; a trial that ASHA stopped keeps its best policy, not a final model.zip).

Faults: every report carries a Tune checkpoint of the policy (SB3 model, VecNormalize statistics, replay buffer;
the last two kept), so a trial whose process dies (killed, its node lost) is restarted by Tune from its last
report (``--max-failures``, default 2) and loses at most ``eval_freq`` timesteps; ``--resume`` continues a search
whose driver was killed (``Tuner.restore``). Tables and figures are written atomically.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from drill_env.atomicio import atomic_path, write_json, write_text
from drill_env.cliargs import positive_int
from training.tune_report import METRIC_LABELS, REPORT_KEYS, figure, table, write_table  # re-exported

__all__ = [
    "METRIC_LABELS", "REPORT_KEYS", "SAMPLERS", "SPACE_DEFAULTS", "SPACE_KEYS", "TRIAL_STATE", "add_arguments",
    "figure", "load_space", "main", "param_space", "restore_trial_checkpoint", "run_from_args",
    "save_trial_checkpoint", "scheduler", "search", "table", "trial", "write_table",
]  # fmt: skip

SAMPLERS = ("uniform", "loguniform", "choice", "randint", "quniform")
SPACE_KEYS = (
    "algo", "env", "timesteps", "n_envs", "eval_freq", "eval_episodes", "eval_seed", "metric", "mode",
    "scheduler", "hyperparams", "rewards", "env_kwargs", "seed",
)  # fmt: skip
SPACE_DEFAULTS: dict[str, Any] = {
    "env": "drill_env/RopControl-v0",
    "timesteps": 300_000,
    "n_envs": 16,
    "eval_freq": 50_000,
    "eval_episodes": 4,
    "eval_seed": 20_000,  # held out: training uses 0…, EvalCallback 10000…, training.evaluate 100000…
    "metric": "rop_true_m_per_h",
    "mode": "max",
    "scheduler": {"type": "asha", "grace_period": 1, "reduction_factor": 2},
    "hyperparams": {},
    "rewards": {},
    "env_kwargs": {},
    "seed": 0,
}


def load_space(path: str | Path) -> dict[str, Any]:
    """Read and check a search-space file (see the module docstring); returns it with the defaults filled in."""
    from drill_env.envs.config import RewardWeights

    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"no search-space file at {p}")
    raw = yaml.safe_load(p.read_text()) or {}
    if not isinstance(raw, dict):
        raise ValueError(f"{p}: a search space is a mapping of {SPACE_KEYS}, got {type(raw).__name__}")
    bad = sorted(set(raw) - set(SPACE_KEYS))
    if bad:
        raise ValueError(f"{p}: unknown key(s) {bad}; allowed: {list(SPACE_KEYS)}")
    space = {**SPACE_DEFAULTS, **raw}
    reward_fields = set(RewardWeights.__dataclass_fields__)
    bad = sorted(set(space["rewards"]) - reward_fields)
    if bad:
        raise ValueError(
            f"{p}: rewards: unknown RewardWeights field(s) {bad}; allowed: {sorted(reward_fields)}"
        )
    if space["mode"] not in ("max", "min"):
        raise ValueError(f"{p}: mode must be max or min, got {space['mode']!r}")
    for key in ("timesteps", "n_envs", "eval_freq", "eval_episodes"):
        if not isinstance(space[key], int) or space[key] < 1:
            raise ValueError(f"{p}: {key} must be an integer >= 1, got {space[key]!r}")
    for group in ("hyperparams", "rewards"):
        for name, spec in space[group].items():
            _sampler(spec, f"{p}: {group}.{name}")  # checks the sampler
    return space


def _sampler(spec: Any, where: str) -> Any:
    """A Tune sampler from ``{uniform: [lo, hi]}`` etc., or the constant itself."""
    if not isinstance(spec, dict):
        return spec
    if len(spec) != 1 or next(iter(spec)) not in SAMPLERS:
        raise ValueError(f"{where}: a sampler is one of {SAMPLERS} with its arguments, got {spec!r}")
    from ray import tune

    kind, args = next(iter(spec.items()))
    args = list(args) if isinstance(args, (list, tuple)) else [args]
    try:
        if kind == "choice":
            return tune.choice(args)
        return getattr(tune, kind)(*[float(a) if kind != "randint" else int(a) for a in args])
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: bad arguments {args!r} for {kind}: {exc}") from None


def param_space(space: dict[str, Any]) -> dict[str, Any]:
    """Tune's ``param_space``: ``hp.<name>`` and ``rewards.<name>`` keys (flat, so the table has one column each)."""
    out = {f"hp.{k}": _sampler(v, f"hyperparams.{k}") for k, v in space["hyperparams"].items()}
    out.update({f"rewards.{k}": _sampler(v, f"rewards.{k}") for k, v in space["rewards"].items()})
    return out


# ---------------------------------------------------------------------- one trial (runs in a Tune worker)
class _LivePolicy:
    """The training model with its live observation statistics (read only), behind ``predict``."""

    def __init__(self, model: Any) -> None:
        self.model = model
        self.vn = model.get_vec_normalize_env()

    def predict(
        self, obs: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> Any:
        x = self.vn.normalize_obs(obs) if self.vn is not None else obs  # pure: no statistics update
        return self.model.predict(x, state=state, episode_start=episode_start, deterministic=deterministic)


TRIAL_STATE = "trial_state.json"


def save_trial_checkpoint(model: Any, dest: Path, state: dict[str, Any]) -> None:
    """A Tune checkpoint folder of a trial: the SB3 checkpoint files of :func:`training.callbacks.save_checkpoint`
    (model, VecNormalize statistics, replay buffer) and ``trial_state.json`` (the report callback's state)."""
    from training.callbacks import save_checkpoint

    save_checkpoint(model, dest, keep=1)
    write_json(dest / TRIAL_STATE, state)


def restore_trial_checkpoint(src: Path, run_dir: Path) -> dict[str, Any]:
    """Put the SB3 checkpoint files of the Tune checkpoint ``src`` into ``run_dir/checkpoints`` (where
    ``train(resume=True)`` finds them) and return its report state."""
    import shutil

    ckpt_dir = run_dir / "checkpoints"
    ckpt_dir.mkdir(parents=True, exist_ok=True)
    for f in src.iterdir():
        if f.is_file() and f.name != TRIAL_STATE:
            with atomic_path(ckpt_dir / f.name) as tmp:
                shutil.copyfile(f, tmp)
    return json.loads((src / TRIAL_STATE).read_text())


def _report_callback(
    space: dict[str, Any], env_kwargs: dict[str, Any], report: Any, out: Path, state: dict[str, Any]
) -> Any:
    """SB3 callback: every ``eval_freq`` steps, the held-out evaluation reported to Tune with a checkpoint of the
    policy (so Tune can restart the trial from there if its process dies); the policy with the best ``metric``
    so far saved as ``out/eval/best_model.zip`` (+ ``best_vecnormalize.pkl``, as training.train does).
    ``state`` (``best``) comes from the checkpoint a restarted trial resumes from."""
    import tempfile

    from ray import tune
    from stable_baselines3.common.callbacks import BaseCallback

    from training.callbacks import atomic_save_model, atomic_save_pickle_obj
    from training.evaluate import run_episodes

    seeds = [int(space["eval_seed"]) + j for j in range(int(space["eval_episodes"]))]
    kw = dict(env_kwargs)
    observation = str(kw.pop("observation", "estimated"))
    sign = 1.0 if space["mode"] == "max" else -1.0
    every = int(space["eval_freq"])

    class ReportCallback(BaseCallback):
        def __init__(self) -> None:
            super().__init__(0)
            self.next_at = every
            self.best = float(state.get("best", -np.inf))

        def _on_training_start(self) -> None:  # a resumed trial reports at the multiples still ahead
            self.next_at = (int(self.num_timesteps) // every + 1) * every

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next_at:
                self.next_at += every
                res = run_episodes(
                    _LivePolicy(self.model), space["env"], seeds, observation, kw, record=False
                )
                metrics = {k: float(np.mean(res.per_episode[k])) for k in REPORT_KEYS}
                score = sign * metrics.get(space["metric"], np.nan)
                if score > self.best:  # saved before reporting: ASHA may stop the trial at this report
                    self.best = score
                    (out / "eval").mkdir(parents=True, exist_ok=True)
                    atomic_save_model(self.model, out / "eval" / "best_model.zip")
                    vn = self.model.get_vec_normalize_env()
                    if vn is not None:
                        atomic_save_pickle_obj(vn.save, out / "eval" / "best_vecnormalize.pkl")
                with tempfile.TemporaryDirectory(
                    prefix="drill_env_trial_ckpt_"
                ) as d:  # Tune copies it to storage
                    save_trial_checkpoint(self.model, Path(d), {"best": self.best})
                    checkpoint = tune.Checkpoint.from_directory(d)
                    report({"timesteps": int(self.num_timesteps), **metrics}, checkpoint=checkpoint)
            return True

    return ReportCallback()


def trial(config: dict[str, Any], space: dict[str, Any]) -> None:
    """Tune trainable: one SB3 run with the sampled ``hp.*`` / ``rewards.*`` of ``config``. A trial that Tune
    restarts after its process died (``FailureConfig``) resumes from the checkpoint of its last report."""
    from ray import tune

    from drill_env.envs.config import RewardWeights
    from training.train import train

    hp = {k[3:]: v for k, v in config.items() if k.startswith("hp.")}
    weights = {k[8:]: v for k, v in config.items() if k.startswith("rewards.")}
    env_kwargs = dict(space["env_kwargs"])
    if weights:
        env_kwargs["rewards"] = RewardWeights(**weights)
    out = Path(tune.get_context().get_trial_dir()) / "run"
    state: dict[str, Any] = {}
    ckpt = tune.get_checkpoint()
    if ckpt is not None:
        with ckpt.as_directory() as d:
            state = restore_trial_checkpoint(Path(d), out)
    cb = _report_callback(space, env_kwargs, tune.report, out, state)
    train(
        space["algo"], space["env"], seed=int(space["seed"]), timesteps=int(space["timesteps"]), out=out,
        overrides=hp, n_envs=int(space["n_envs"]), env_kwargs=env_kwargs, eval_freq=10**12,
        checkpoint_freq=10**12, progress=False, torch_threads=1, extra_callbacks=[cb],
        resume=ckpt is not None or (out / "config.yml").is_file(),
        command=f"training.tune trial {json.dumps(config, default=float)}",
    )  # fmt: skip


# ---------------------------------------------------------------------- the search
def scheduler(space: dict[str, Any]) -> Any:
    from ray.tune.schedulers import ASHAScheduler, FIFOScheduler

    s = dict(space["scheduler"] or {"type": "fifo"})
    kind = s.pop("type", "asha")
    if kind == "fifo":
        return FIFOScheduler()
    if kind != "asha":
        raise ValueError(f"scheduler.type must be asha or fifo, got {kind!r}")
    max_t = max(1, int(space["timesteps"]) // int(space["eval_freq"]))
    return ASHAScheduler(time_attr="training_iteration", max_t=max_t, **s)


def search(
    space_file: str | Path,
    *,
    num_samples: int = 8,
    out: str | Path = "runs/tune",
    address: str | None = None,
    algo: str | None = None,
    cpus_per_trial: float = 1.0,
    max_concurrent: int | None = None,
    figures: bool = True,
    command: str | None = None,
    max_failures: int = 2,
    resume: bool = False,
) -> list[dict[str, Any]]:
    """Run the search; writes the files of the module docstring and returns the table rows (best first).

    A trial whose process dies is restarted from the checkpoint of its last report, up to ``max_failures``
    times (Tune's ``FailureConfig``). ``resume`` continues an interrupted search in ``out`` (the driver killed):
    ``Tuner.restore`` with the unfinished and errored trials resumed from their checkpoints."""
    from ray import tune

    from drill_env.cli import make_output_dir
    from drill_env.parallel import connect_ray
    from training.train import ALGOS

    space = load_space(space_file)
    if algo is not None:
        space["algo"] = algo.lower()
    if "algo" not in space:
        raise ValueError(f"{space_file}: no algo (set algo: ppo in the file or pass --algo)")
    if space["algo"] not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {space['algo']!r}")
    if num_samples < 1:
        raise ValueError(f"num_samples must be >= 1, got {num_samples}")
    if max_failures < 0:
        raise ValueError(f"max_failures must be >= 0, got {max_failures}")
    out_dir = make_output_dir(out).resolve()
    write_text(out_dir / "space.yml", yaml.safe_dump(space, sort_keys=False))
    with (out_dir / "command.txt").open("a") as fh:
        fh.write((command or shlex.join([sys.executable, "-m", "training.tune", *sys.argv[1:]])) + "\n")
    # one numba thread per reserved CPU in each trial (the batch simulator would otherwise use every core)
    connect_ray(address, env_vars={"NUMBA_NUM_THREADS": str(max(1, int(cpus_per_trial)))})
    t0 = time.perf_counter()
    trainable = tune.with_resources(tune.with_parameters(trial, space=space), {"cpu": cpus_per_trial})
    experiment = out_dir / "tune"
    if resume and tune.Tuner.can_restore(str(experiment)):
        tuner = tune.Tuner.restore(str(experiment), trainable=trainable, resume_unfinished=True,
                                   resume_errored=True)  # fmt: skip
    else:
        if resume:
            print(f"no search to resume in {experiment}: starting a new one", file=sys.stderr)
        tuner = tune.Tuner(
            trainable,
            param_space=param_space(space),
            tune_config=tune.TuneConfig(
                metric=space["metric"], mode=space["mode"], num_samples=num_samples, scheduler=scheduler(space),
                max_concurrent_trials=max_concurrent,
            ),
            run_config=tune.RunConfig(
                storage_path=str(out_dir), name="tune", verbose=1,
                failure_config=tune.FailureConfig(max_failures=max_failures),
                checkpoint_config=tune.CheckpointConfig(num_to_keep=2),
            ),
        )  # fmt: skip
    grid = tuner.fit()
    rows = table(grid, space)
    write_table(out_dir, rows, space, seconds=time.perf_counter() - t0)
    if figures:
        figure(out_dir / "search.png", grid, rows, space)
    return rows


# ---------------------------------------------------------------------- command line
def add_arguments(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.add_argument("--algo", default=None, help="SB3 algorithm (default: the space file's algo)")
    p.add_argument("--space", default="training/search/ppo.yml", help="search-space YAML")
    p.add_argument("--num-samples", type=positive_int, default=8, help="trials (default 8)")
    p.add_argument("--out", default="runs/tune", help="output folder (default runs/tune)")
    p.add_argument(
        "--address", default=None, help="Ray cluster to join (auto, host:6379); default a local Ray"
    )
    p.add_argument(
        "--cpus-per-trial", type=float, default=1.0, help="CPUs Tune reserves per trial (default 1)"
    )
    p.add_argument(
        "--max-concurrent", type=positive_int, default=None, help="trials at once (default: as CPUs allow)"
    )
    p.add_argument("--no-figures", action="store_true", help="tables only")
    p.add_argument(
        "--max-failures", type=int, default=2,
        help="restarts of a trial whose process died, from its last checkpoint (default 2)",
    )  # fmt: skip
    p.add_argument(
        "--resume", action="store_true",
        help="continue the interrupted search in --out (Tuner.restore; unfinished trials from their checkpoints)",
    )  # fmt: skip
    return p


def run_from_args(args: argparse.Namespace) -> int:
    rows = search(
        args.space, num_samples=args.num_samples, out=args.out, address=args.address, algo=args.algo,
        cpus_per_trial=args.cpus_per_trial, max_concurrent=args.max_concurrent, figures=not args.no_figures,
        max_failures=args.max_failures, resume=args.resume,
    )  # fmt: skip
    print((Path(args.out) / "results.md").read_text(), end="")
    print(f"written to {args.out}; best trial {rows[0]['trial']}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    from training.cli import run_main

    return run_main("python -m training.tune", __doc__, add_arguments, run_from_args, argv)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
