"""Scenarios where estimation is hard (issue 10): rig_1hz, heave, hookload_drift, telemetry."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import drill_env  # noqa: F401
from drill_env.envs import DrillingEnv, DrillingEnvConfig
from drill_env.envs.config import ESTIMATION_PRESETS
from drill_env.rig.heave import HeaveParams

ACT = np.array([0.3, 0.4], dtype=np.float32)


def _episode(env: gym.Env, n: int, seed: int = 0) -> dict[str, np.ndarray]:
    env.reset(seed=seed)
    rows: dict[str, list] = {}
    for _ in range(n):
        *_, info = env.step(ACT)
        for k in ("rop_true_m_per_h", "rop_est_m_per_h", "rop_raw_m_per_h", "md_raw_m", "md_measured_m"):
            rows.setdefault(k, []).append(info[k])
    return {k: np.array(v) for k, v in rows.items()}


@pytest.mark.parametrize("name", sorted(ESTIMATION_PRESETS))
def test_each_scenario_builds_by_name_with_its_rig_changes(name: str) -> None:
    env = gym.make("drill_env/RopControl-v0", scenario=name).unwrapped
    for field, value in ESTIMATION_PRESETS[name].items():
        assert getattr(env.config, field) == value
    assert DrillingEnvConfig.for_scenario(name) == env.config
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    for _ in range(3):
        obs, *_ = env.step(ACT)
    assert np.all(np.isfinite(obs))


def test_switching_to_an_estimation_scenario_at_reset_is_refused() -> None:
    env = DrillingEnv()
    with pytest.raises(ValueError, match=r"scenario 'heave' needs DrillingEnvConfig\.heave"):
        env.reset(options={"scenario": "heave"})


def test_heave_dominates_raw_depth_rop_but_not_the_kf_on_compensated_depth() -> None:
    env = gym.make("drill_env/RopControl-v0", scenario="heave").unwrapped
    check_env(env, skip_render_check=True)
    d = _episode(env, 240)
    sl = slice(30, None)  # after the KF's start-up
    rmse = {
        k: float(np.sqrt(np.mean((d[k][sl] - d["rop_true_m_per_h"][sl]) ** 2)))
        for k in ("rop_raw_m_per_h", "rop_est_m_per_h")
    }
    assert rmse["rop_raw_m_per_h"] > 5.0 * rmse["rop_est_m_per_h"]
    # the heave is in the raw depth (±A) and mostly removed from the compensated one
    hv = HeaveParams()
    swing = np.ptp(d["md_raw_m"][sl] - d["md_measured_m"][sl])
    assert 1.5 * hv.amplitude_m < swing < 2.2 * hv.amplitude_m
    # on a fixed rig raw and compensated depth are the same number
    d0 = _episode(DrillingEnv(), 20)
    np.testing.assert_array_equal(d0["md_raw_m"], d0["md_measured_m"])


def test_telemetry_sub_is_late_sparse_and_in_the_observation() -> None:
    env = gym.make("drill_env/RopControl-v0", scenario="telemetry").unwrapped
    assert env.observation_space.shape == (15,)
    env.reset(seed=0)
    rows = []
    for _ in range(60):
        obs, *_ = env.step(ACT)
        rows.append(obs[12:])
    rows = np.array(rows)
    # frames every 5 s, held between them: the downhole WOB row changes at most on about one step in five
    changes = np.count_nonzero(np.diff(rows[:, 0]))
    assert 0 < changes <= 60 // 5 + 2


def test_rig_1hz_senses_once_per_control_step() -> None:
    env = gym.make("drill_env/RopControl-v0", scenario="rig_1hz").unwrapped
    assert env.config.samples_per_step == 1 and not env.sim.td_sensed and env.sim.ad_sensed


def test_a_long_formation_widens_the_layer_tables() -> None:
    from drill_env.envs.config import Scenario
    from drill_env.physics.formation import Formation, Layer

    layers = tuple(Layer(top_m=2.0 * j, rock_energy_pa=(20 + j % 50) * 1e6) for j in range(40))
    sc = Scenario(name="many_layers", formation=Formation(layers))
    env = DrillingEnv()
    env.reset(seed=0, options={"scenario": sc})
    infos = [env.step(np.array([0.8, 0.4], dtype=np.float32))[-1] for _ in range(60)]
    assert env.sim.layers[0].shape[1] == 40
    assert len({round(i["rock_energy_mpa"]) for i in infos}) > 1  # the bit crossed layers
