"""SafetyGymnasiumWrapper: the safety-gymnasium step, cost == info["cost"], the episode's cost and its budget."""

from __future__ import annotations

import numpy as np
import pytest

from drill_env.suite import task
from drill_env.wrappers import SafetyGymnasiumWrapper


def test_six_tuple_with_the_cost_channel_and_the_episode_cost() -> None:
    t = task("default")
    env = SafetyGymnasiumWrapper(t.make(), cost_budget=t.cost_budget)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs) and env.cost_budget == t.cost_budget
    total, seen = 0.0, False
    a = np.array([-0.6, -0.9], np.float32)  # low RPM: stick-slip, so the cost channel fires
    for _ in range(200):
        out = env.step(a)
        assert len(out) == 6
        _, reward, cost, term, trunc, info = out
        assert cost == info["cost"] and isinstance(cost, float)
        assert isinstance(reward, float)
        total += cost
        seen |= cost > 0
        if term or trunc:
            break
    assert seen and env.episode_cost == pytest.approx(total)
    assert env.over_budget == (total > t.cost_budget)
    env.reset(seed=1)
    assert env.episode_cost == 0.0
    env.close()


def test_vector_env_keeps_one_episode_cost_per_env_and_restarts_it() -> None:
    from drill_env.envs import Scenario

    t = task("default")
    env = SafetyGymnasiumWrapper(t.make_vec(2, scenario=Scenario(name="short", duration_s=5.0)))
    env.reset(seed=0)
    a = np.array([[-0.6, -0.9], [0.5, 0.5]], np.float32)
    costs = []
    for _ in range(5):
        _, _, cost, _, trunc, info = env.step(a)
        np.testing.assert_array_equal(cost, info["cost"])
        costs.append(cost)
    assert np.all(trunc)
    np.testing.assert_allclose(env.episode_cost, np.sum(costs, axis=0))
    env.step(a)  # the autoreset step: a new episode, its cost restarts
    np.testing.assert_array_equal(env.episode_cost, 0.0)


def test_bad_budget_is_refused() -> None:
    with pytest.raises(ValueError, match="cost_budget must be a number >= 0 or None"):
        SafetyGymnasiumWrapper(object(), cost_budget=-1.0)
