"""The deviated env's vector env on the env-innermost loop (drill_env.rig.loop_distributed_soa) steps exactly as on
the scalar loop."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import drill_env  # noqa: F401

ENV_ID = "drill_env/RopControlDeviated-v0"


def _env(soa: bool, b: int):  # type: ignore[no-untyped-def]
    env = gym.make_vec(ENV_ID, num_envs=b, vectorization_mode="vector_entry_point", num_threads=1)
    env.unwrapped.sim.dist.soa = soa
    env.reset(seed=3)
    return env


def test_soa_loop_equals_scalar_loop_bit_for_bit() -> None:
    b = 3  # padded to a block of 8
    scalar, soa = _env(False, b), _env(True, b)
    assert soa.unwrapped.sim.dist._use_soa(False) and not scalar.unwrapped.sim.dist._use_soa(False)
    rng = np.random.default_rng(0)
    rewards = []
    for _ in range(8):
        a = rng.uniform(-1.0, 1.0, (b, 2)).astype(np.float32)
        r0, r1 = scalar.step(a), soa.step(a)
        for x, y in zip(r0[:4], r1[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        for k, v in r0[4].items():
            if isinstance(v, np.ndarray) and v.dtype.kind == "f":
                np.testing.assert_array_equal(v, r1[4][k], err_msg=k)
        rewards.append(r0[1])
    assert np.ptp(np.asarray(rewards)) > 0.0  # the envs and steps differ: the comparison can fail
    s0, s1 = scalar.unwrapped.sim, soa.unwrapped.sim
    assert s0.S.tobytes() == s1.S.tobytes()
    for f in ("u", "v", "phi", "omega", "surf"):
        np.testing.assert_array_equal(getattr(s0.dist.state, f), getattr(s1.dist.state, f), err_msg=f)


def test_the_layout_is_chosen_by_batch_size_by_default() -> None:
    from drill_env.physics.distributed_soa import MIN_BATCH

    for b, expected in ((3, False), (MIN_BATCH, True)):
        env = gym.make_vec(ENV_ID, num_envs=b, vectorization_mode="vector_entry_point", num_threads=1)
        dist = env.unwrapped.sim.dist
        assert dist.soa is None
        assert dist._use_soa(False) is expected, b
        assert not dist._use_soa(True)  # threaded: the scalar loop, one string per thread
        dist.soa = False
        assert not dist._use_soa(False)
        env.close()
