"""All cores of one machine (issue 11): the parallel rig + physics loop equals the serial one bit for bit."""

from __future__ import annotations

import gymnasium as gym
import numba
import numpy as np
import pytest

import drill_env  # noqa: F401
from drill_env.envs import DrillingVectorEnv


def _roll(venv: DrillingVectorEnv, n: int = 25) -> tuple[np.ndarray, dict]:
    obs, _ = venv.reset(seed=3)
    rng = np.random.default_rng(0)
    rows = [obs]
    for _ in range(n):
        obs, r, _, _, info = venv.step(rng.uniform(-1, 1, (venv.num_envs, 2)).astype(np.float32))
        rows.append(np.concatenate([obs, r[:, None]], axis=1))
    return np.concatenate(rows[1:]), info


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="numba has a single thread on this machine")
def test_parallel_batch_equals_serial_bit_for_bit() -> None:
    serial = gym.make_vec("drill_env/RopControlRandom-v0", num_envs=8, vectorization_mode="vector_entry_point",
                          num_threads=1)  # fmt: skip
    parallel = gym.make_vec(
        "drill_env/RopControlRandom-v0", num_envs=8, vectorization_mode="vector_entry_point"
    )
    assert serial.unwrapped.sim.num_threads == 1 and parallel.unwrapped.sim.num_threads >= 2
    a, ia = _roll(serial.unwrapped)
    b, ib = _roll(parallel.unwrapped)
    np.testing.assert_array_equal(a, b)
    for k in ia:
        np.testing.assert_array_equal(ia[k], ib[k])


def test_num_threads_is_validated() -> None:
    with pytest.raises(ValueError, match="num_threads must be an integer"):
        DrillingVectorEnv(4, num_threads=0)
    assert DrillingVectorEnv(1).sim.num_threads == 1  # one env never pays for threads


def test_make_vec_honours_max_episode_steps_like_sync_mode() -> None:
    kw = {"num_envs": 2, "max_episode_steps": 5}
    native = gym.make_vec("drill_env/RopControl-v0", vectorization_mode="vector_entry_point", **kw)
    sync = gym.make_vec("drill_env/RopControl-v0", vectorization_mode="sync", **kw)
    for venv in (native, sync):
        venv.reset(seed=0)
        ends = []
        for _ in range(12):
            *_, tr, _ = venv.step(np.zeros((2, 2), dtype=np.float32))
            ends.append(bool(tr[0]))
        # truncated at steps 5 and 11 (step 6 is the autoreset step of NEXT_STEP mode)
        assert [i for i, e in enumerate(ends) if e] == [4, 10]
    with pytest.raises(ValueError, match="max_episode_steps must be an integer"):
        DrillingVectorEnv(2, max_episode_steps=0)


def test_vector_render_is_a_tuple_of_frames_and_reset_info_names_the_scenario() -> None:
    venv = DrillingVectorEnv(2, render_mode="rgb_array", scenario="connections")
    _, info = venv.reset(seed=0)
    assert list(info["scenario"]) == ["connections", "connections"] and info["_scenario"].all()
    for _ in range(3):
        venv.step(np.zeros((2, 2), dtype=np.float32))
    frames = venv.render()
    assert isinstance(frames, tuple) and len(frames) == 2
    assert all(f.ndim == 3 and f.shape[2] == 3 and f.dtype == np.uint8 for f in frames)
    venv.close()
