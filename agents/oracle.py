"""The oracle: an upper reference that sees the truth and plans on it (not a baseline to beat).

:class:`OracleAgent` is not a controller a rig could run: it reads the simulator behind the env
(``env.unwrapped.sim``), so it knows each env's formation (layer tops, ε and μ), the bit's initial wear and the
true bit depth, and it scores its plans on the true footage rate. For every distinct (formation, initial wear)
it plans a **per-layer constant setpoint schedule**: one WOB / RPM pair per layer, applied while the true bit
depth is inside that layer.

Planning (:func:`plan_schedules`) simulates whole episodes of the same config and formation in one
:class:`~drill_env.envs.batch.BatchDrillingSim` (the same step code as the env), scoring each schedule by its
footage rate (metres drilled / scenario duration, nothing after a worn-out bit or a torque trip — the harness's
``rop_true_m_per_h``):

1. the best constant setpoint of the WOB × RPM grid (``drill-env map``'s 11 × 9 grid spanning the rig's
   ranges; its stage-0 subgrid every ``coarse_stride`` points), i.e. ``constant_best`` for *this* formation;
2. ``passes`` rounds of local search on the full grid: each round tries, for the whole schedule and for each
   layer the bit reached, the 8 neighbouring grid points (one layer changed, the others kept), plus the
   combination of every layer's best move of the previous round, and keeps the best schedule.

Because it plans the whole episode, the schedule trades ROP against bit wear (a worn-out bit ends the episode):
it is the best open-loop per-layer roadmap the search finds, given the truth. On a fixed formation the plan is
made once per (config, formation, wear), each simulated env drawing its own sensor noise. On a domain-randomised
scenario (``Scenario.randomize``) each episode's plan replays that very episode from its seed sequence (the same
formation, wear, sensor-noise level and calibration errors, which decide whether a setpoint near the rig's
limits stalls the string), so the plan is never worse than the grid's best constant on that episode. Plans are
cached in memory and, with ``cache_dir``, on disk as JSON.

The agent needs the env: :func:`training.evaluate.run_episodes` calls :meth:`OracleAgent.attach_env` after each
reset (any env whose ``unwrapped`` has a ``sim``: the single env, the native vector env).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from agents.base import BaselineAgent
from drill_env.atomicio import write_text
from drill_env.envs.config import DrillingEnvConfig, Scenario, get_scenario
from drill_env.envs.spaces import applied_setpoints

OBJECTIVES = ("footage", "return")  # what a plan maximises: the footage rate, or the episode's return
_PLANS: dict[str, np.ndarray] = {}  # in-memory plan cache: key -> (n_layers, 2) WOB [N], RPM [rpm]


def layer_index(tops: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """Layer of each env at its depth below the section start (``tops`` (E, L) padded with +inf)."""
    k = (tops <= depth[:, None]).sum(axis=1) - 1
    return np.clip(k, 0, tops.shape[1] - 1)


def simulate_schedules(
    config: DrillingEnvConfig,
    scenarios: list[Scenario],
    group: np.ndarray,
    schedule: np.ndarray,
    seed: int = 0,
    replicas: list[tuple[Scenario, np.random.SeedSequence] | None] | None = None,
    objective: str = "footage",
) -> tuple[np.ndarray, np.ndarray]:
    """Footage rate [m/h] (``objective="footage"``) or the episode's return (``"return"``: the config's reward,
    e.g. the cost-per-metre objective) of each env e holding ``schedule[e, layer]`` (WOB [N], RPM [rpm]) on
    formation ``scenarios[group[e]]`` for one whole episode; also the true depth reached [m] per env.

    ``replicas[g]`` = (the episode's own scenario, its seed sequence) replays that very episode instead (the
    same draws of formation, wear, sensor noise level and calibration errors); otherwise each env draws its own
    sensor noise."""
    from drill_env.envs.batch import BatchDrillingSim

    n = len(group)
    sim = BatchDrillingSim(config, n)
    for g, sc in enumerate(scenarios):
        ids = np.flatnonzero(group == g)
        if not ids.size:
            continue
        rep = replicas[g] if replicas is not None else None
        if rep is None:
            sim.reset(ids, [np.random.default_rng([seed, g, int(j)]) for j in ids], sc)
        else:
            ss = rep[1]
            fresh = [np.random.SeedSequence(ss.entropy, spawn_key=ss.spawn_key) for _ in ids]
            sim.reset(ids, [np.random.Generator(np.random.PCG64(f)) for f in fresh], rep[0])
    tops = sim.layers[0]
    n_layers = schedule.shape[1]
    # the setpoints as the env applies them when an agent sends them as (float32) actions: a plan's simulated
    # episode is then the episode the agent drives (a replay is exact, also where the dynamics are chaotic)
    wob, rpm = applied_setpoints(schedule[..., 0].ravel(), schedule[..., 1].ravel(), config)
    wob, rpm = wob.reshape(schedule.shape[:2]), rpm.reshape(schedule.shape[:2])
    dt = config.control_period_s
    duration = scenarios[0].duration_s
    alive = np.ones(n, dtype=bool)
    metres = np.zeros(n)
    ret = np.zeros(n)
    rows = np.arange(n)
    for _ in range(int(round(duration / dt))):
        depth = sim.state.x - sim.env["x0_m"]
        k = np.minimum(layer_index(tops, depth), n_layers - 1)
        r = sim.step(wob[rows, k], rpm[rows, k])
        metres += np.where(alive, r.info["rop_true_m_per_h"], 0.0) * dt / 3600.0
        ret += np.where(alive, r.reward, 0.0)
        alive &= ~r.terminated
        if not alive.any():
            break
    if objective == "return":
        return ret, metres
    return metres / (duration / 3600.0), metres


def plan_schedules(
    config: DrillingEnvConfig,
    scenarios: list[Scenario],
    *,
    n_wob: int = 11,
    n_rpm: int = 9,
    coarse_stride: int = 2,
    passes: int = 2,
    seed: int = 0,
    replicas: list[tuple[Scenario, np.random.SeedSequence] | None] | None = None,
    objective: str = "footage",
) -> list[np.ndarray]:
    """One per-layer schedule ((n_layers, 2): WOB [N], RPM [rpm]) per scenario (module docstring); ``replicas``
    and ``objective`` as in :func:`simulate_schedules`."""
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
    if n_wob < 2 or n_rpm < 2:
        raise ValueError(f"n_wob and n_rpm must be >= 2, got {n_wob}, {n_rpm}")
    if coarse_stride < 1 or passes < 0:
        raise ValueError(f"coarse_stride must be >= 1 and passes >= 0, got {coarse_stride}, {passes}")
    grid = _Grid(
        np.linspace(*config.rig.wob_range_n, n_wob),
        np.linspace(*config.rig.rpm_range, n_rpm),
        [len(sc.formation.layers) for sc in scenarios],  # type: ignore[union-attr]
    )

    def simulate(group: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        sched = np.stack([grid.wob[idx[..., 0]], grid.rpm[idx[..., 1]]], axis=-1)
        return simulate_schedules(config, scenarios, group, sched, seed, replicas, objective)

    cur, cur_score, cur_depth = _best_constants(grid, len(scenarios), coarse_stride, simulate)
    proposal = cur.copy()
    for _ in range(passes):
        _local_pass(grid, scenarios, cur, cur_score, cur_depth, proposal, simulate)
    wob, rpm, n_layers = grid.wob, grid.rpm, grid.n_layers
    return [
        np.stack([wob[cur[f, : n_layers[f], 0]], rpm[cur[f, : n_layers[f], 1]]], axis=-1)
        for f in range(len(scenarios))
    ]


@dataclasses.dataclass(frozen=True)
class _Grid:
    """The setpoint grid of :func:`plan_schedules` and the layers of each scenario."""

    wob: np.ndarray  # [N]
    rpm: np.ndarray  # [rpm]
    n_layers: list[int]


def _best_constants(
    grid: _Grid, n_f: int, coarse_stride: int, simulate: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stage 1: the best constant setpoint of the coarse grid per scenario, as a schedule of grid indices
    (n_f, max layers, 2) with its score and depth."""
    n_wob, n_rpm, L = len(grid.wob), len(grid.rpm), max(grid.n_layers)
    wi = np.unique(np.r_[np.arange(0, n_wob, coarse_stride), n_wob - 1])
    ri = np.unique(np.r_[np.arange(0, n_rpm, coarse_stride), n_rpm - 1])
    coarse = [(i, j) for i in wi for j in ri]
    group = np.repeat(np.arange(n_f), len(coarse))
    idx = np.array([coarse] * n_f).reshape(-1, 2)
    score, depth = simulate(group, idx[:, None, :].repeat(L, 1))
    cur = np.zeros((n_f, L, 2), dtype=np.int64)  # grid indices of the current schedule
    cur_score = np.zeros(n_f)
    cur_depth = np.zeros(n_f)
    for f in range(n_f):
        e = np.flatnonzero(group == f)
        b = e[int(np.argmax(score[e]))]
        cur[f] = idx[b]
        cur_score[f], cur_depth[f] = score[b], depth[b]
    return cur, cur_score, cur_depth


_MOVES = [(a, c) for a in (-1, 0, 1) for c in (-1, 0, 1) if (a, c) != (0, 0)]


def _local_pass(
    grid: _Grid, scenarios: list[Scenario], cur: np.ndarray, cur_score: np.ndarray, cur_depth: np.ndarray,
    proposal: np.ndarray, simulate: Any,
) -> None:  # fmt: skip
    """Stage 2, one pass: every one-step move of the whole schedule or of one layer the bit reached, the
    current schedule and last pass's combined proposal, simulated together; the best kept (``cur``, its score
    and depth, in place) and the next combined proposal (every layer's best single move) in ``proposal``."""
    n_wob, n_rpm, n_layers = len(grid.wob), len(grid.rpm), grid.n_layers
    cands: list[np.ndarray] = []
    owner: list[tuple[int, int]] = []  # (formation, target layer or -1: whole schedule, -2: keep/combined)
    for f in range(len(scenarios)):
        tops = scenarios[f].formation.tops_m  # type: ignore[union-attr]
        reached = [k for k in range(n_layers[f]) if tops[k] <= cur_depth[f]]
        cands += [cur[f], proposal[f]]
        owner += [(f, -2), (f, -2)]
        for target in [-1, *reached]:
            for a, c in _MOVES:
                s = cur[f].copy()
                sl = slice(None) if target == -1 else slice(target, target + 1)
                s[sl, 0] = np.clip(s[sl, 0] + a, 0, n_wob - 1)
                s[sl, 1] = np.clip(s[sl, 1] + c, 0, n_rpm - 1)
                if not np.array_equal(s, cur[f]):
                    cands.append(s)
                    owner.append((f, target))
    ci = np.array(cands)
    grp = np.array([o[0] for o in owner])
    score, depth = simulate(grp, ci)
    for f in range(len(scenarios)):
        e = np.flatnonzero(grp == f)
        b = e[int(np.argmax(score[e]))]
        base = cur[f].copy()
        if score[b] > cur_score[f]:
            cur[f], cur_score[f], cur_depth[f] = ci[b], score[b], depth[b]
        # next round's combined proposal: every layer's best single move of this round (on the old base)
        prop = base.copy()
        for k in range(n_layers[f]):
            ek = [j for j in e if owner[j][1] == k]
            if ek:
                j = max(ek, key=lambda j: score[j])
                if score[j] > score[e[0]]:
                    prop[k] = ci[j][k]
        proposal[f] = prop


class OracleAgent(BaselineAgent):
    """Per-layer setpoint schedule planned on the truth (module docstring); an upper reference.

    Args:
        config: the env's config.
        n_wob, n_rpm: the planning grid over the rig's WOB and RPM ranges.
        coarse_stride: stage-0 subgrid stride (1: the whole grid).
        passes: local-search rounds.
        cache_dir: folder for plans on disk (JSON), reused across runs; None: memory only.
        objective: ``"footage"`` (the footage rate) or ``"return"`` (the env's own return, e.g. the cost per
            metre of ``reward_mode="cost_per_metre"``: the task suite's oracle).
        replay: plan on a replay of the very episode (its seed sequence: the same sensor noise, hence the same
            stalls near the rig's limits) also on a fixed formation; None (default): only where resets draw the
            formation (a randomised scenario). The task suite's oracle replays: planned on other noise draws, a
            setpoint that stalls in the agent's episode can win the plan.
    """

    name = "oracle"
    reference = "upper reference: per-layer constant setpoints planned on the true formation and bit wear"
    uses_observation = False

    def __init__(
        self,
        config: DrillingEnvConfig | None = None,
        n_wob: int = 11,
        n_rpm: int = 9,
        coarse_stride: int = 2,
        passes: int = 2,
        cache_dir: str | Path | None = None,
        objective: str = "footage",
        replay: bool | None = None,
    ) -> None:
        super().__init__(config)
        if objective not in OBJECTIVES:
            raise ValueError(f"OracleAgent: objective must be one of {OBJECTIVES}, got {objective!r}")
        self.plan_kw: dict[str, Any] = {"n_wob": int(n_wob), "n_rpm": int(n_rpm),
                                        "coarse_stride": int(coarse_stride), "passes": int(passes)}  # fmt: skip
        if (
            objective != "footage"
        ):  # (absent for the footage rate: the plan caches made before keep their keys)
            self.plan_kw["objective"] = objective
        self.replay = replay
        self.cache_dir = None if cache_dir is None else Path(cache_dir)
        self.sim: Any = None
        self._keys: list[str] = []
        self._plans: list[np.ndarray] = []

    # ------------------------------------------------------------------ the truth
    def attach_env(self, env: Any) -> None:
        """Read the truth from ``env`` (its ``unwrapped.sim``, a BatchDrillingSim) from now on."""
        u = getattr(env, "unwrapped", env)
        sim = getattr(u, "sim", None)
        if sim is None or not hasattr(sim, "formations"):
            raise ValueError(f"OracleAgent.attach_env: {type(u).__name__} has no drilling simulator (.sim)")
        self.sim = sim
        self.env = u
        self._keys = [""] * sim.n
        self._plans = [np.zeros((1, 2))] * sim.n
        self.active = np.ones(sim.n, dtype=bool)

    def set_active(self, mask: np.ndarray) -> None:
        """Plan only for these envs: the harness stops counting an episode when it ends, so the formation an
        autoreset draws next needs no plan (the env keeps its last one)."""
        self.active = np.asarray(mask, dtype=bool).reshape(-1)

    def _seed_sequence(self, i: int) -> np.random.SeedSequence | None:
        """The seed sequence env i was reset with (its generator's), so a plan can replay the very episode."""
        u = self.env
        gens = getattr(u, "np_randoms", None)
        g = gens[i] if gens is not None else getattr(u, "np_random", None)
        ss = getattr(getattr(g, "bit_generator", None), "seed_seq", None)
        return ss if isinstance(ss, np.random.SeedSequence) else None

    def _replays(self, base: Scenario) -> bool:
        """A plan replays its very episode when resets draw (a randomised scenario or a config's randomisation),
        or always with ``replay=True`` (never with ``replay=False``)."""
        if self.replay is not None:
            return self.replay
        return bool(base.randomize or getattr(self.sim.config, "randomization", None) is not None)

    def _scenario_of(self, i: int) -> tuple[str, Scenario]:
        sim = self.sim
        name, cs = sim.scenario_names[i], sim.config.scenario
        base = cs if isinstance(cs, Scenario) and cs.name == name else get_scenario(name or cs)
        form = sim.formations[i]
        wear0 = float(sim.env["wear0_m"][i])
        sc = dataclasses.replace(base, formation=form, randomize=False, initial_wear_flat_m=wear0)
        ss = self._seed_sequence(i) if self._replays(base) else None
        replay = None if ss is None else [repr(ss.entropy), list(ss.spawn_key)]
        text = json.dumps(
            {"cfg": repr(sim.config), "sc": repr(sc), "plan": self.plan_kw, "replay": replay},
            sort_keys=True, default=repr,
        )  # fmt: skip
        return hashlib.sha1(text.encode()).hexdigest()[:16], sc

    def _ensure_plans(self) -> None:
        sim = self.sim
        need: dict[str, tuple[Scenario, list[int]]] = {}
        for i in range(sim.n):
            if self._keys[i] and not self.active[i]:
                continue
            key, sc = self._scenario_of(i)
            if key == self._keys[i]:
                continue
            plan = _PLANS.get(key)
            if plan is None and self.cache_dir is not None and (self.cache_dir / f"{key}.json").is_file():
                plan = np.asarray(json.loads((self.cache_dir / f"{key}.json").read_text())["schedule"])
                _PLANS[key] = plan
            if plan is None:
                need.setdefault(key, (sc, []))[1].append(i)
            else:
                self._keys[i], self._plans[i] = key, plan
        if not need:
            return
        keys = list(need)
        replicas = []
        for k in keys:
            i = need[k][1][0]
            name, cs = sim.scenario_names[i], sim.config.scenario
            base = cs if isinstance(cs, Scenario) and cs.name == name else get_scenario(name or cs)
            ss = self._seed_sequence(i) if self._replays(base) else None
            replicas.append(None if ss is None else (base, ss))
        plans = plan_schedules(sim.config, [need[k][0] for k in keys], replicas=replicas, **self.plan_kw)
        for key, plan in zip(keys, plans):
            _PLANS[key] = plan
            if self.cache_dir is not None:
                self.cache_dir.mkdir(parents=True, exist_ok=True)
                sc = need[key][0]
                write_text(self.cache_dir / f"{key}.json", json.dumps({
                    "scenario": sc.name, "tops_m": sc.formation.tops_m.tolist(),  # type: ignore[union-attr]
                    "initial_wear_flat_m": sc.initial_wear_flat_m,
                    "schedule": plan.tolist(), "columns": ["wob_n", "rpm"],
                }, indent=1))  # fmt: skip
            for i in need[key][1]:
                self._keys[i], self._plans[i] = key, plan

    def _setpoints(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.sim is None:
            raise ValueError(
                "OracleAgent needs the env's truth: call attach_env(env) after reset (training.evaluate does)"
            )
        sim = self.sim
        if obs.shape[0] != sim.n:
            raise ValueError(f"OracleAgent: {obs.shape[0]} observations for an env of {sim.n} rigs")
        self._ensure_plans()
        depth = sim.state.x - sim.env["x0_m"]
        k = layer_index(sim.layers[0], depth)
        wob = np.array([p[min(int(j), len(p) - 1), 0] for p, j in zip(self._plans, k)])
        rpm = np.array([p[min(int(j), len(p) - 1), 1] for p, j in zip(self._plans, k)])
        return wob, rpm

    def schedule(self, i: int = 0) -> np.ndarray:
        """Env i's plan: (n_layers, 2) WOB [N], RPM [rpm] per layer."""
        self._ensure_plans()
        return self._plans[i]

    def __repr__(self) -> str:
        return f"OracleAgent({', '.join(f'{k}={v}' for k, v in self.plan_kw.items())})"


def precompute_plans(
    env_id: str,
    seeds: list[int],
    cache_dir: str | Path,
    env_kwargs: dict[str, Any] | None = None,
    progress: bool = False,
    **plan_kw: Any,
) -> int:
    """Plan the oracle for each seed's episode of ``env_id`` one seed at a time into ``cache_dir`` (so a long
    precomputation keeps what it finished); returns the number of plans computed (cached ones are skipped)."""
    import gymnasium as gym

    import drill_env  # noqa: F401

    env: Any = gym.make_vec(env_id, num_envs=1, vectorization_mode="vector_entry_point", **(env_kwargs or {}))
    done = 0
    try:
        agent = OracleAgent(env.unwrapped.config, cache_dir=cache_dir, **plan_kw)
        for s in seeds:
            env.reset(seed=[int(s)])
            agent.attach_env(env)
            key, _ = agent._scenario_of(0)
            if key not in _PLANS and not (Path(cache_dir) / f"{key}.json").is_file():
                done += 1
            agent.schedule(0)
            if progress:
                print(f"oracle plan for {env_id} seed {s}: {agent.schedule(0).tolist()}", flush=True)
    finally:
        env.close()
    return done
