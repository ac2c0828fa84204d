"""Environment contract: checkers, seeding, vector == single, copy/pickle, bad input, rewards, rendering."""

from __future__ import annotations

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import drill_env
from drill_env.envs import OBS_FIELDS, REWARD_TERMS, DrillingEnv, DrillingEnvConfig, DrillingVectorEnv
from drill_env.envs.config import RewardWeights, Scenario
from drill_env.rig.params import RigParams

SHORT = Scenario(name="short", duration_s=40.0)


@pytest.mark.parametrize("env_id", drill_env.ENV_IDS)
def test_gymnasium_and_sb3_checkers_pass(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    sb3_checker = pytest.importorskip(
        "stable_baselines3.common.env_checker", reason="stable-baselines3 not installed"
    )
    sb3_checker.check_env(env.unwrapped, warn=True)
    env.close()


def rollout(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rewards = []
    for a in actions:
        obs, r, te, tr, _info = env.step(a)
        out.append(obs)
        rewards.append(r)
        if te or tr:
            break
    return np.array(out), np.array(rewards)


def test_same_seed_same_trajectory_and_different_seed_differs():
    actions = np.random.default_rng(0).uniform(-1, 1, (30, 2)).astype(np.float32)
    o1, r1 = rollout(DrillingEnv(scenario="random"), 5, actions)
    o2, r2 = rollout(DrillingEnv(scenario="random"), 5, actions)
    o3, _ = rollout(DrillingEnv(scenario="random"), 6, actions)
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(r1, r2)
    assert not np.array_equal(o1[: len(o3)], o3[: len(o1)])


def test_vector_env_equals_single_envs_with_autoreset():
    n, T = 3, 60
    actions = np.random.default_rng(1).uniform(-1, 1, (T, n, 2)).astype(np.float32)
    venv = DrillingVectorEnv(num_envs=n, scenario=SHORT)
    vo, _ = venv.reset(seed=10)
    singles = [DrillingEnv(scenario=SHORT) for _ in range(n)]
    so = [e.reset(seed=10 + i)[0] for i, e in enumerate(singles)]
    np.testing.assert_array_equal(vo, np.array(so))
    done = [False] * n
    n_resets = 0
    for t in range(T):
        vo, vr, vte, vtr, vinfo = venv.step(actions[t])
        for i, e in enumerate(singles):
            if done[i]:  # next-step autoreset: the vector env resets env i now
                o, r, te, tr = e.reset()[0], 0.0, False, False
                n_resets += 1
            else:
                o, r, te, tr, info = e.step(actions[t, i])
                assert vinfo["rop_true_m_per_h"][i] == info["rop_true_m_per_h"]
            done[i] = te or tr
            np.testing.assert_array_equal(vo[i], o)
            assert vr[i] == r and vte[i] == te and vtr[i] == tr
    assert n_resets >= n  # 40 s episodes: every env went through an autoreset


def test_make_vec_entry_point():
    envs = gym.make_vec("drill_env/RopControl-v0", num_envs=4, vectorization_mode="vector_entry_point")
    assert isinstance(envs.unwrapped, DrillingVectorEnv)
    obs, info = envs.reset(seed=0)
    assert obs.shape == (4, len(OBS_FIELDS)) and obs.dtype == np.float32
    obs, r, _te, _tr, info = envs.step(envs.action_space.sample())
    assert r.shape == (4,) and info["_rop_true_m_per_h"].all()
    envs.close()


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_copied_env_continues_identically(how):
    env = DrillingEnv(scenario="random")
    env.reset(seed=3)
    a = np.array([0.3, -0.1], dtype=np.float32)
    for _ in range(5):
        env.step(a)
    clone = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    for _ in range(10):
        o1, r1, *_ = env.step(a)
        o2, r2, *_ = clone.step(a)
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2


@pytest.mark.parametrize(
    "bad", [np.array([np.nan, 0.0]), np.array([0.0, np.inf]), np.zeros(3), np.zeros((1, 2)), "fast", None]
)
def test_bad_actions_raise_and_leave_state_alone(bad):
    env = DrillingEnv()
    env.reset(seed=0)
    t0 = env.sim.time_s.copy()
    with pytest.raises(ValueError, match="action"):
        env.step(bad)
    np.testing.assert_array_equal(env.sim.time_s, t0)
    env.step(np.zeros(2, dtype=np.float32))  # still usable


def test_out_of_range_actions_are_clipped_and_counted():
    env = DrillingEnv()
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([3.0, -7.0]))
    assert info["n_action_clipped"] == 1
    _, _, _, _, info = env.step(np.array([0.5, 0.5]))
    assert info["n_action_clipped"] == 1
    assert env.sim.wob_set[0] <= env.config.rig.wob_range_n[1]


def test_unphysical_config_fails_at_construction_naming_the_field():
    with pytest.raises(ValueError, match="torque_limit_nm"):
        DrillingEnv(rig=RigParams(torque_limit_nm=-1.0))
    with pytest.raises(ValueError, match="dt_phys_s"):
        DrillingEnv(dt_phys_s=0.5)
    with pytest.raises(ValueError, match="observation"):
        DrillingEnv(observation="psychic")
    with pytest.raises(ValueError, match="unknown environment option"):
        DrillingEnv(wob_max=3)
    with pytest.raises(ValueError, match="scenario"):
        DrillingEnv().reset(seed=0, options={"scenario": "moon"})


def test_reward_terms_sum_to_reward_and_info_has_truth():
    env = DrillingEnv(rewards=RewardWeights(vibration=1.0, torque=1.0, bounce=1.0))
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(40):
        _, r, te, tr, info = env.step(rng.uniform(-1, 1, 2))
        assert r == pytest.approx(sum(info[f"reward_{k}"] for k in REWARD_TERMS), abs=1e-12)
        for k in ("rop_true_m_per_h", "bit_depth_true_m", "md_measured_m", "md_corrected_m", "stick_slip_index",
                  "rop_est_error_m_per_h"):  # fmt: skip
            assert np.isfinite(info[k]), k
        if te or tr:
            break


@pytest.mark.parametrize("mode", ["estimated", "measured", "true"])
def test_observation_modes_are_inside_the_space(mode):
    env = DrillingEnv(observation=mode)
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    for _ in range(20):
        obs, *_ = env.step(np.array([0.2, 0.2], dtype=np.float32))
        assert env.observation_space.contains(obs)
    if mode == "true":
        obs, *_, info = env.step(np.array([0.2, 0.2], dtype=np.float32))
        assert obs[0] == pytest.approx(info["rop_true_m_per_h"], rel=1e-5)


def test_estimated_rop_tracks_true_rop_at_steady_setpoint():
    env = DrillingEnv()
    env.reset(seed=0)
    est, true = [], []
    for _ in range(300):
        _, _, _te, _tr, info = env.step(np.array([-0.3, 0.0], dtype=np.float32))
        est.append(info["rop_est_m_per_h"])
        true.append(info["rop_true_m_per_h"])
    est, true = np.array(est[60:]), np.array(true[60:])
    assert est.mean() == pytest.approx(true.mean(), rel=0.1)
    assert abs(info["md_error_corrected_m"]) < 0.1 < abs(info["md_error_uncorrected_m"])


def test_scenario_option_and_connections_go_off_bottom():
    env = DrillingEnv()
    _, info = env.reset(seed=0, options={"scenario": Scenario(name="conn", connection_interval_s=200.0)})
    assert info["scenario"] == "conn"
    phases = set()
    for _ in range(200):
        _, _, _, _, info = env.step(np.zeros(2, dtype=np.float32))
        phases.add(info["phase"])
    assert phases >= {0, 1, 2, 3}


def test_rgb_array_render():
    env = DrillingEnv(render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(10):
        env.step(np.zeros(2, dtype=np.float32))
    img = env.render()
    assert img.ndim == 3 and img.shape[2] == 3 and img.dtype == np.uint8
    assert img.std() > 5  # something was drawn


def test_step_before_reset_raises():
    with pytest.raises(RuntimeError, match="reset"):
        DrillingEnv().step(np.zeros(2))


def test_100k_random_steps_no_nan_inside_space():
    """100,000 random-action env-steps (50 envs x 2000, actions up to 1.2x the box, randomised scenario)."""
    envs = DrillingVectorEnv(num_envs=50, scenario="random")
    envs.action_space.seed(0)
    obs, _ = envs.reset(seed=0)
    space = envs.single_observation_space
    for _ in range(2000):
        obs, r, _te, _tr, info = envs.step(envs.action_space.sample() * 1.2)
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(r))
        assert all(space.contains(o) for o in obs)
        for k, v in info.items():
            if not k.startswith("_") and v.dtype.kind == "f":
                assert np.all(np.isfinite(v)), k


def test_config_dataclass_roundtrip():
    cfg = DrillingEnvConfig().with_(observation="true")
    assert cfg.observation == "true" and DrillingEnv(config=cfg).config.observation == "true"


def test_downhole_sub_extends_observation_and_info():
    from drill_env.sensing import SensorConfig

    env = DrillingEnv(sensors=SensorConfig.paper(include_downhole=True))
    obs, _ = env.reset(seed=0)
    assert obs.shape == (15,) and env.observation_space.shape == (15,)
    check_env(env, skip_render_check=True)
    env.reset(seed=0)
    for _ in range(30):
        obs, _, _, _, info = env.step(np.array([0.0, 0.0], dtype=np.float32))
    assert env.observation_space.contains(obs)
    # the telemetered downhole WOB follows the true WOB (paper sensors: small noise, a few seconds of delay)
    assert info["wob_downhole_kn"] == pytest.approx(info["wob_true_kn"], rel=0.2)
    assert obs[12] == pytest.approx(info["wob_downhole_kn"], rel=1e-5)
    surface_only = DrillingEnv()
    surface_only.reset(seed=0)
    assert "wob_downhole_kn" not in surface_only.step(np.zeros(2, dtype=np.float32))[4]


def test_sensor_suite_with_wrong_channels_is_rejected():
    from drill_env.sensing import SensorConfig

    cfg = SensorConfig.paper()
    swapped = SensorConfig(surface=(cfg.surface[1], cfg.surface[0], *cfg.surface[2:]))
    with pytest.raises(ValueError, match="sensors"):
        DrillingEnv(sensors=swapped)


def test_human_render_opens_a_window_where_a_display_exists():
    import os

    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        pytest.skip("no display here (DISPLAY/WAYLAND_DISPLAY unset): render_mode='human' needs a window")
    env = DrillingEnv(render_mode="human")
    env.reset(seed=0)
    env.step(np.zeros(2, dtype=np.float32))
    assert env._chart._fig is not None
    env.close()


def test_rig_1hz_sensors_run_the_filter_at_1hz_and_track_rop():
    from drill_env.sensing import SensorConfig

    env = DrillingEnv(sensors=SensorConfig.rig_1hz())
    assert env.sim.samples == 1 and env.sim.estimator.Q[0, 0] == pytest.approx(1e-8 * 100)
    env.reset(seed=0)
    est, true = [], []
    for _ in range(400):
        _, _, te, tr, info = env.step(np.array([-0.3, 0.0], dtype=np.float32))
        est.append(info["rop_est_m_per_h"])
        true.append(info["rop_true_m_per_h"])
        assert not (te or tr)
    assert np.mean(est[100:]) == pytest.approx(np.mean(true[100:]), rel=0.15)
