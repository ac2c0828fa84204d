"""What a :mod:`training.benchmark` is made of: its scenarios, algorithms and agents, the runs it plans (one per
algorithm, training scenario and seed), their names and folders, and the per-episode file its evaluations write.
Every name here is also importable from :mod:`training.benchmark`."""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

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


def run_label(spec: RunSpec) -> str:
    """A trained model's row in the evaluation tables: ``<algo>@<train scenario>#<seed>``."""
    return f"{spec.label}#{spec.seed}"


def model_path(spec: RunSpec, out: Path, checkpoint: str = "final") -> Path:
    folder = out / "runs" / spec.folder
    return folder / "eval" / "best_model.zip" if checkpoint == "best" else folder / "model.zip"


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
