"""The task suite: eight tasks, their specs and seeds, stored references that the code reproduces (a subset by
default, every seed of every task under ``-m slow``), and an objective no degenerate policy wins."""

from __future__ import annotations

import numpy as np
import pytest

from drill_env.suite import ESTIMATION_HARD, VERSIONS, task, tasks

NAMES = ("default", "random", "connections", "rig_1hz", "heave", "hookload_drift", "telemetry", "deviated")


def test_v1_covers_the_eight_tasks_with_their_specs_and_seeds() -> None:
    ts = tasks("v1")
    assert tuple(t.name for t in ts) == NAMES and VERSIONS == ("v1",)
    for t in ts:
        env = t.make()
        assert env.spec.max_episode_steps == t.max_episode_steps == 1800
        assert env.unwrapped.config.reward_mode == "cost_per_metre"
        assert env.unwrapped.config.scenario == t.kwargs.get("scenario", env.unwrapped.config.scenario)
        env.close()
        assert len(t.eval_seeds) >= 8 and len(t.validation_seeds) >= 4
        assert not set(t.eval_seeds) & set(t.validation_seeds)
        assert t.estimation_hard == (t.name in ESTIMATION_HARD)
        assert t.cost_budget > 0
    assert task("rig_1hz").config().sensors.sample_period_s == 1.0  # the preset's rig changes come with it
    with pytest.raises(ValueError, match="suite version must be one of"):
        tasks("v0")
    with pytest.raises(ValueError, match="has no task 'nope'"):
        task("nope")


def _with_references(name: str):  # type: ignore[no-untyped-def]
    t = task(name)
    if not t.reference:
        pytest.skip(f"suite v1 task {name!r} has no stored references yet "
                    f"(python -m training.suite_references --suite v1 --tasks {name})")  # fmt: skip
    return t


@pytest.mark.parametrize("name", NAMES)
def test_references_are_stored_and_ordered_oracle_constant_best_random(name: str) -> None:
    t = _with_references(name)
    r = t.reference
    assert set(r) == {"random", "constant_best", "oracle"}, t.name
    assert r["oracle"] > r["constant_best"] > r["random"], (t.name, r)
    assert t.normalised(r["random"]) == 0.0 and t.normalised(r["oracle"]) == pytest.approx(1.0)
    for k, v in t.per_seed.items():
        assert len(v) == len(t.eval_seeds) and np.mean(v) == pytest.approx(r[k], rel=1e-12)
    assert t.constant_best_setpoint is not None
    # the oracle starts from the grid's best constant for the very episode it replays: never below constant_best
    assert np.all(np.array(t.per_seed["oracle"]) >= np.array(t.per_seed["constant_best"]) - 1e-9)


def test_a_task_without_references_cannot_be_normalised() -> None:
    import dataclasses

    t = dataclasses.replace(task("default"), reference={})
    with pytest.raises(ValueError, match="has no reference scores yet"):
        t.normalised(0.0)


def _recompute(t, names, seeds):  # type: ignore[no-untyped-def]
    from training.suite_references import episode_scores, oracle_scores, reference_agents

    agents = reference_agents(t, t.constant_best_setpoint, None)
    out = {}
    for n in names:
        out[n] = (
            oracle_scores(t, seeds, None) if n == "oracle" else episode_scores(agents[n], t, seeds)["return"]
        )
    return out


def test_references_recomputed_on_a_subset_of_seeds() -> None:
    """random and constant_best on every evaluation seed (random's actions depend on the batch: one stream for
    all envs), the oracle on one, of the default task (the oracle's planning is the expensive part: every task
    and seed under -m slow)."""
    t = task("default")
    idx = {s: j for j, s in enumerate(t.eval_seeds)}
    for names, seeds in ((("random", "constant_best"), t.eval_seeds), (("oracle",), t.eval_seeds[5:6])):
        got = _recompute(t, names, seeds)
        for n in names:
            want = [t.per_seed[n][idx[s]] for s in seeds]
            np.testing.assert_allclose(got[n], want, rtol=1e-9, err_msg=n)


def test_deviated_constant_best_reference_recomputed_on_one_seed() -> None:
    """The deviated task's stored constant_best on one evaluation seed (its oracle and the rest: -m slow)."""
    t = _with_references("deviated")
    got = _recompute(t, ("constant_best",), t.eval_seeds[:1])
    np.testing.assert_allclose(got["constant_best"], t.per_seed["constant_best"][:1], rtol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_references_recomputed_in_full(name: str) -> None:
    """Every reference of every task on every evaluation seed, the constant_best setpoint chosen afresh on the
    validation seeds."""
    from training.suite_references import best_constant

    t = _with_references(name)
    wob_kn, rpm, _ = best_constant(t)
    assert (wob_kn, rpm) == pytest.approx(t.constant_best_setpoint)
    got = _recompute(t, ("random", "constant_best", "oracle"), t.eval_seeds)
    for n, v in got.items():
        np.testing.assert_allclose(v, t.per_seed[n], rtol=1e-9, err_msg=n)


def _constant_returns(t, setpoints):  # type: ignore[no-untyped-def]
    """Returns (setpoint, seed) of constant setpoints on every evaluation seed of ``t``, one batched run."""
    from drill_env.envs.batch import BatchDrillingSim

    cfg = t.config()
    seeds = t.eval_seeds
    n = len(setpoints) * len(seeds)
    sim = BatchDrillingSim(cfg, n)
    sim.reset(np.arange(n), [np.random.default_rng(s) for _ in setpoints for s in seeds], cfg.scenario)
    from drill_env.envs.spaces import applied_setpoints

    wob, rpm = applied_setpoints(
        np.repeat([w * 1e3 for w, _ in setpoints], len(seeds)),
        np.repeat([r for _, r in setpoints], len(seeds)),
        cfg,
    )
    ret, alive = np.zeros(n), np.ones(n, dtype=bool)
    for _ in range(t.max_episode_steps):
        res = sim.step(wob, rpm)
        ret += np.where(alive, res.reward, 0.0)
        alive &= ~(res.terminated | res.truncated)
        if not alive.any():
            break
    return ret.reshape(len(setpoints), len(seeds))


@pytest.mark.parametrize(
    "name", [n if n != "deviated" else pytest.param(n, marks=pytest.mark.slow) for n in NAMES]
)
def test_stalling_and_idling_score_below_the_best_constant_on_every_seed(name: str) -> None:
    """150 kN / 40 rpm (stalls the string), 10 kN / 40 rpm (barely cuts) against the task's constant_best, seed
    by seed; and the oracle's stored score above constant_best's on most seeds (it plans on each episode)."""
    t = _with_references(name)
    r = _constant_returns(t, [(150.0, 40.0), (10.0, 40.0), t.constant_best_setpoint])
    stall, idle, best = r
    assert np.all(stall < best) and np.all(idle < best), (stall - best, idle - best)
    np.testing.assert_allclose(best, t.per_seed["constant_best"], rtol=1e-9)  # the harness's episodes
    assert np.mean(np.array(t.per_seed["oracle"]) > np.array(t.per_seed["constant_best"])) >= 0.75
    assert np.all(stall < t.per_seed["oracle"]) and np.all(idle < t.per_seed["oracle"])


def test_published_reference_table_is_the_packages(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """docs/results/suite_v1.json (docs/rl.md) holds the package's stored references (recomputed above)."""
    import json
    from pathlib import Path

    from training.suite_references import publish

    fresh = json.loads(publish("v1", tmp_path / "s.json").read_text())
    pub = json.loads((Path(__file__).resolve().parents[1] / "docs/results/suite_v1.json").read_text())
    assert pub["tables"] == fresh["tables"] and pub["values"] == fresh["values"]
    assert [r[0] for r in pub["tables"]["references"]["rows"]] == list(NAMES)


def test_eval_and_validation_seeds_are_fixed() -> None:
    for t in tasks("v1"):
        assert t.eval_seeds == tuple(range(100_000, 100_008))
        assert t.validation_seeds == tuple(range(10_000, 10_008))
