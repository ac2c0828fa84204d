"""A versioned task suite: ``drill_env.suite.tasks("v1")`` fixes env ids, options, episode lengths, evaluation and
validation seeds, a cost budget and the reference scores, so normalised scores are comparable across papers.

    from drill_env.suite import tasks
    for task in tasks("v1"):
        env = gym.make(task.env_id, **task.kwargs)          # or task.make()
        ...                                                 # train on any seeds but the two sets below
        score = mean return over task.eval_seeds            # one episode per seed, reset(seed=s)
        task.normalised(score)                              # 0 = random, 1 = oracle

The score of an episode is its **return**; every v1 task runs ``reward_mode="cost_per_metre"``, so the return is
−(the bit run's cost per metre) / 100 USD/m (:class:`~drill_env.envs.config.DrillingEconomics`). A task's
references are the mean score over its evaluation seeds of

* ``random`` — uniform random actions (``agents.RandomAgent(seed=0)``);
* ``constant_best`` — the best constant WOB / RPM of the 11 × 9 grid over the rig's ranges, chosen on the
  *validation* seeds (its setpoint is in :attr:`Task.constant_best_setpoint`);
* ``oracle`` — ``agents.OracleAgent(objective="return", coarse_stride=1, passes=2, replay=True)``: a per-layer
  setpoint schedule planned on a replay of each very episode (its formation, wear and sensor noise), starting
  from the grid's best constant for that episode, so it never scores below that constant on it (an upper
  reference, not a controller).

They are stored beside this module (``v1.json``, written by ``python -m training.suite_references --suite v1``)
and recomputed by ``tests/test_suite.py``. A change of physics, sensing, reward or seeds that moves a reference
makes a new suite version; an old one stays reproducible at its release or is declared retired in
``CHANGELOG.md`` ("Task suite versions").
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

__all__ = ["ESTIMATION_HARD", "VERSIONS", "Task", "task", "tasks"]

VERSIONS = ("v1",)
ESTIMATION_HARD = (
    "rig_1hz",
    "heave",
    "hookload_drift",
    "telemetry",
)  # the scenarios where estimation is hard
REFERENCE_NAMES = ("random", "constant_best", "oracle")
_HERE = Path(__file__).parent

# v1: (name, env id, scenario option or None, cost budget [cost-steps per episode], what it tests)
_V1 = (
    ("default", "drill_env/RopControl-v0", None, 90.0, "the default layered formation, the paper's sensors"),
    ("random", "drill_env/RopControlRandom-v0", None, 90.0, "domain randomisation (DomainRandomization())"),
    ("connections", "drill_env/RopControlConnections-v0", None, 90.0, "a connection every 600 s (off bottom)"),
    ("rig_1hz", "drill_env/RopControl-v0", "rig_1hz", 90.0, "rig sensors logged at 1 Hz (estimation-hard)"),
    ("heave", "drill_env/RopControl-v0", "heave", 90.0, "a floater's heave on the block (estimation-hard)"),
    ("hookload_drift", "drill_env/RopControl-v0", "hookload_drift", 90.0,
     "hook-load drift and hysteresis (estimation-hard)"),
    ("telemetry", "drill_env/RopControl-v0", "telemetry", 90.0, "a mud-pulse downhole sub (estimation-hard)"),
    ("deviated", "drill_env/RopControlDeviated-v0", None, 90.0, "the distributed string in a 4 km J-well"),
)  # fmt: skip
V1_MAX_EPISODE_STEPS = (
    1800  # 1800 s at the 1 s control period (the registered ids' spec: tests/test_suite.py)
)
# disjoint from training (0 …) and validation; 8, the minimum: the oracle plans every episode on its own
# replay (~12 CPU s a lumped episode, several times that on the distributed string)
V1_EVAL_SEEDS = tuple(range(100_000, 100_008))
V1_EVAL_SEEDS_OF: dict[str, tuple[int, ...]] = {}  # per-task overrides (none in v1)
V1_VALIDATION_SEEDS = tuple(range(10_000, 10_008))  # model selection (EvalCallback's default seeds)


@dataclass(frozen=True)
class Task:
    """One task of a suite version (module docstring).

    Attributes:
        name: the task's name (the scenario it runs).
        version: the suite version.
        env_id: the registered id; ``gym.make(env_id, **kwargs)`` makes it.
        kwargs: the env options (``reward_mode``, ``scenario``).
        max_episode_steps: the episode length in steps (the registered spec's too).
        eval_seeds: the held-out seeds scores are reported on (one episode each).
        validation_seeds: seeds for model selection, disjoint from ``eval_seeds``.
        reference: mean score of ``random``, ``constant_best`` and ``oracle`` over ``eval_seeds`` (empty when the
            version's reference file lacks the task).
        constant_best_setpoint: (WOB [kN], RPM) of ``constant_best``.
        cost_budget: the per-episode budget of the constraint channel (Σ ``info["cost"]`` over the episode: steps
            with stick-slip above the limit, torque over the limit or the bit off bottom), for constrained RL.
        estimation_hard: a scenario where estimating ROP is hard.
        description: what the task tests.
    """

    name: str
    version: str
    env_id: str
    kwargs: dict[str, Any]
    max_episode_steps: int
    eval_seeds: tuple[int, ...]
    validation_seeds: tuple[int, ...]
    reference: dict[str, float]
    constant_best_setpoint: tuple[float, float] | None
    cost_budget: float
    estimation_hard: bool = False
    description: str = ""
    per_seed: dict[str, tuple[float, ...]] = field(default_factory=dict, repr=False, compare=False)

    def make(self, **overrides: Any) -> Any:
        """``gym.make(env_id, **kwargs, **overrides)``."""
        import gymnasium as gym

        import drill_env  # noqa: F401  (registers the ids)

        return gym.make(self.env_id, **{**self.kwargs, **overrides})

    def make_vec(self, num_envs: int, **overrides: Any) -> Any:
        """The native vector env of the task (``gym.make_vec(..., vectorization_mode="vector_entry_point")``)."""
        import gymnasium as gym

        import drill_env  # noqa: F401

        return gym.make_vec(self.env_id, num_envs=num_envs, vectorization_mode="vector_entry_point",
                            **{**self.kwargs, **overrides})  # fmt: skip

    def config(self, **overrides: Any) -> Any:
        """The task's :class:`~drill_env.envs.config.DrillingEnvConfig`."""
        from drill_env.envs.spaces import env_config

        return env_config(self.env_id, {**self.kwargs, **overrides})

    def normalised(self, score: Any) -> Any:
        """(score − random) / (oracle − random): 0 is ``random``, 1 the ``oracle`` (D4RL's normalised score)."""
        if not self.reference:
            raise ValueError(f"task {self.name!r} of suite {self.version} has no reference scores yet")
        lo, hi = self.reference["random"], self.reference["oracle"]
        return (score - lo) / (hi - lo)


def _references(version: str) -> dict[str, Any]:
    path = _HERE / f"{version}.json"
    if not path.is_file():
        return {}
    found: dict[str, Any] = json.loads(path.read_text(encoding="utf-8")).get("tasks", {})
    return found


@cache
def tasks(version: str = "v1") -> tuple[Task, ...]:
    """The tasks of suite ``version`` (module docstring), in a fixed order."""
    if version not in VERSIONS:
        raise ValueError(f"suite version must be one of {VERSIONS}, got {version!r}")
    refs = _references(version)
    out = []
    for name, env_id, scenario, budget, what in _V1:
        kw: dict[str, Any] = {"reward_mode": "cost_per_metre"}
        if scenario is not None:
            kw["scenario"] = scenario
        r = refs.get(name, {})
        sp = r.get("constant_best_setpoint")
        out.append(Task(
            name=name, version=version, env_id=env_id, kwargs=kw, max_episode_steps=V1_MAX_EPISODE_STEPS,
            eval_seeds=V1_EVAL_SEEDS_OF.get(name, V1_EVAL_SEEDS), validation_seeds=V1_VALIDATION_SEEDS,
            reference={k: float(r["reference"][k]) for k in REFERENCE_NAMES} if "reference" in r else {},
            constant_best_setpoint=None if sp is None else (float(sp["wob_kn"]), float(sp["rpm"])),
            cost_budget=budget, estimation_hard=name in ESTIMATION_HARD, description=what,
            per_seed={k: tuple(v) for k, v in r.get("per_seed", {}).items()},
        ))  # fmt: skip
    return tuple(out)


def task(name: str, version: str = "v1") -> Task:
    """One task by name."""
    for t in tasks(version):
        if t.name == name:
            return t
    raise ValueError(f"suite {version} has no task {name!r}; its tasks: {[t.name for t in tasks(version)]}")
