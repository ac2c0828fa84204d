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
        "drill_env/RopControlRandom-v0",
        num_envs=8,
        vectorization_mode="vector_entry_point",
        num_threads="auto",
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
    assert DrillingVectorEnv(1, num_threads="auto").sim.num_threads == 1  # one env never pays for threads
    assert (
        DrillingVectorEnv(8).sim.num_threads == 1
    )  # the default: one core, never slower on a loaded machine
    with pytest.raises(ValueError, match="'auto' or None"):
        DrillingVectorEnv(4, num_threads="all")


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


@pytest.mark.parametrize("bit_generator", ["PCG64", "MT19937", "Philox", "SFC64"])
def test_compiled_draws_are_numpys_own_numbers(bit_generator: str) -> None:
    """The loop draws each env's noise in compiled code from its numpy generator: the same numbers, bit for bit,
    and the generator is left where numpy's own calls leave it."""
    from drill_env.sensing import SensorBank, SensorConfig
    from drill_env.sensing._kernel import SENSOR_STATE_DTYPE, draw_env

    bank = SensorBank(SensorConfig(), 2)
    mine = [np.random.Generator(getattr(np.random, bit_generator)(s)) for s in (7, 8)]
    ref = [np.random.Generator(getattr(np.random, bit_generator)(s)) for s in (7, 8)]
    bank.reset(mine, np.zeros(bank.n_channels))
    for r in ref:  # reset's own draws (calibration offsets, drift knots) on the reference generators
        r.bit_generator.state = mine[ref.index(r)].bit_generator.state
    nz, nu = np.array([100_000, 3]), np.array([5, 20_000])
    sen = np.zeros(2, SENSOR_STATE_DTYPE)
    sen["nz"], sen["nu"] = nz, nu
    draws = np.full((2, 2, 100_000), np.nan)  # rows: normals, uniforms
    z, u = draws[:, 0], draws[:, 1]
    for b in range(2):
        draw_env(bank.rng_pointers(), b, sen, draws)
        np.testing.assert_array_equal(z[b, : nz[b]], ref[b].standard_normal(nz[b]))
        np.testing.assert_array_equal(u[b, : nu[b]], ref[b].random(nu[b]))
        assert mine[b].random() == ref[b].random()  # the generators advanced alike
    assert np.isnan(z[1, 3:]).all() and np.isnan(u[0, 5:]).all()  # nothing beyond the counts is written


def test_bank_copies_draw_from_their_own_generators() -> None:
    """A copied or unpickled env draws from its copy's generators (the pointer table is rebuilt per object) and
    leaves the original's alone: both continue as the uncopied env would."""
    import copy
    import pickle

    acts = np.tile(np.array([0.2, -0.1], dtype=np.float32), (3, 1))
    venv = DrillingVectorEnv(3, num_threads=1)
    venv.reset(seed=11)
    venv.step(acts)
    twins = [copy.deepcopy(venv), pickle.loads(pickle.dumps(venv))]
    a = [venv.step(acts)[0] for _ in range(3)]
    for twin in twins:
        b = [twin.step(acts)[0] for _ in range(3)]
        np.testing.assert_array_equal(np.array(a), np.array(b))


def test_envs_sharing_a_generator_draw_in_env_order() -> None:
    """Envs of a bank given one shared generator cannot draw inside a parallel loop: the bank draws for them
    up front in env order (``plan.deferred`` False), env 0's normals, then env 1's, ..., as numpy would."""
    from drill_env.sensing import SensorBank, SensorConfig

    shared = np.random.default_rng(5)
    bank = SensorBank(SensorConfig(), 3)
    bank.reset([shared] * 3, np.zeros(bank.n_channels))
    ref = np.random.default_rng()
    ref.bit_generator.state = shared.bit_generator.state
    sa, plan = bank.begin_deferred(10)
    assert not plan.deferred
    for b in range(3):
        nz = sa.sen[b]["nz"]
        np.testing.assert_array_equal(sa.draws[b, 0, :nz], ref.standard_normal(nz))
    assert shared.bit_generator.state == ref.bit_generator.state
    own = SensorBank(SensorConfig(), 3)
    own.reset([np.random.default_rng(s) for s in range(3)], np.zeros(own.n_channels))
    assert own.begin_deferred(10)[1].deferred  # distinct generators: the loop draws


@pytest.mark.parametrize("threads", [1, 2])
def test_a_failing_kf_update_raises_with_threads_too(threads: int) -> None:
    """numba drops an exception raised inside a parallel loop: the threaded post-step must still raise it."""
    if threads > numba.config.NUMBA_NUM_THREADS:
        pytest.skip("numba has a single thread on this machine")
    venv = DrillingVectorEnv(4, num_threads=threads)
    venv.reset(seed=0)
    venv.sim.estimator.R[:] = -np.eye(2)  # S = C P Cᵀ + R cannot be positive definite
    with pytest.raises(ValueError, match="not positive definite"):
        venv.step(np.zeros((4, 2), dtype=np.float32))
