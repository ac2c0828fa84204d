"""Any observer in the loop (issue 10): registry names, user objects, the compiled default, errors."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import drill_env  # noqa: F401
from drill_env.envs import DrillingEnv, DrillingVectorEnv
from drill_env.envs.config import DrillingEnvConfig, Scenario
from drill_env.envs.estimator import causal_observers
from drill_env.estimation.observers import OBSERVERS, make_observer

SHORT = Scenario(name="short", duration_s=30.0)
ACT = np.array([0.3, 0.4], dtype=np.float32)


def _run(env: DrillingEnv, n: int = 5, seed: int = 0) -> tuple[np.ndarray, list[dict]]:
    obs, info = env.reset(seed=seed)
    rows, infos = [obs], [info]
    for _ in range(n):
        obs, _, _, _, info = env.step(ACT)
        rows.append(obs)
        infos.append(info)
    return np.array(rows), infos


def test_causal_observers_are_the_registry_without_the_smoother() -> None:
    assert set(causal_observers()) == set(OBSERVERS) - {"rts"}


@pytest.mark.parametrize("name", [n for n in OBSERVERS if n != "rts"])
def test_every_causal_observer_runs_in_the_single_and_the_vector_env(name: str) -> None:
    env = DrillingEnv(estimator=name, scenario=SHORT)
    obs, infos = _run(env, 3)
    assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs[-1])
    assert np.isfinite(infos[-1]["rop_est_m_per_h"])
    assert obs[-1, 0] == pytest.approx(np.clip(infos[-1]["rop_est_m_per_h"], -3600, 3600), rel=1e-6, abs=1e-3)
    venv = DrillingVectorEnv(2, estimator=name, scenario=SHORT)
    o, _ = venv.reset(seed=0)
    for _ in range(2):
        o, _, _, _, info = venv.step(np.tile(ACT, (2, 1)))
    assert o.shape == (2, 12) and np.all(np.isfinite(info["rop_est_m_per_h"]))


def test_non_default_observer_passes_the_checker_is_deterministic_and_vector_equals_singles() -> None:
    check_env(gym.make("drill_env/RopControl-v0", estimator="kf_tuned").unwrapped, skip_render_check=True)
    a, _ = _run(DrillingEnv(estimator="alpha_beta"), 4, seed=7)
    b, _ = _run(DrillingEnv(estimator="alpha_beta"), 4, seed=7)
    np.testing.assert_array_equal(a, b)
    venv = DrillingVectorEnv(3, estimator="alpha_beta")
    v, _ = venv.reset(seed=7)
    vs = [v]
    for _ in range(4):
        v, *_ = venv.step(np.tile(ACT, (3, 1)))
        vs.append(v)
    for i in range(3):
        single, _ = _run(DrillingEnv(estimator="alpha_beta"), 4, seed=7 + i)
        np.testing.assert_array_equal(np.array(vs)[:, i], single)


def test_the_registry_kf_object_matches_the_compiled_default() -> None:
    # the same equations through two implementations: the compiled batch kernel and the observer class
    _, fast = _run(DrillingEnv(), 6)
    _, slow = _run(DrillingEnv(estimator=make_observer("kf_paper", 0.01)), 6)
    for f, s in zip(fast[1:], slow[1:], strict=True):
        assert s["rop_est_m_per_h"] == pytest.approx(f["rop_est_m_per_h"], rel=1e-9, abs=1e-9)
        assert s["dl_dyn_est_m"] == pytest.approx(f["dl_dyn_est_m"], rel=1e-9, abs=1e-12)
        assert s["rop_est_std_m_per_h"] == pytest.approx(f["rop_est_std_m_per_h"], rel=1e-9)


class ConstantObserver:
    """A user observer with a known output: ROP 36 m/h, no covariance; counts its steps."""

    state_fields = ("rop_m_per_s", "dz_bit_m")
    dt_s = 0.01  # the sample period it steps with (checked against the sensors': it has no bind method)

    def __init__(self, rop_m_per_s: float = 0.01) -> None:
        self.rop = rop_m_per_s
        self.reset()

    def reset(self) -> None:
        self.n_steps = 0
        self.x = np.array([self.rop, 0.0])
        self.P = None

    def step(self, y):
        self.n_steps += 1
        self.x = np.array([self.rop, self.x[1] + self.rop * 0.01])
        return self.x.copy()

    @property
    def rop_m_per_s(self) -> float:
        return float(self.x[0])

    @property
    def dz_bit_m(self) -> float:
        return float(self.x[1])


def test_a_user_observer_is_called_at_the_sensor_rate_and_fills_the_observation() -> None:
    env = DrillingEnv(estimator=ConstantObserver())
    obs, infos = _run(env, 3)
    assert obs[-1, 0] == pytest.approx(36.0) and infos[-1]["rop_est_m_per_h"] == pytest.approx(36.0)
    # no covariance: the documented sentinel, never a std of 0
    assert obs[-1, 1] == -1.0 and obs[-1, 4] == -1.0
    assert np.isnan(infos[-1]["rop_est_std_m_per_h"])
    assert obs[-1, 2] == pytest.approx(3 * 100 * 0.01 * 0.01)  # Δz_bit after 3 s of 100 Hz steps
    bank = env.sim.estimator
    assert bank.observers[0].n_steps == 3 * env.config.samples_per_step  # once per sensor sample
    # no ΔL_dyn state: the step's mean sensed ΔL_dyn (y2) is reported, finite
    assert np.isfinite(obs[-1, 3]) and obs[-1, 3] != 0.0
    # a factory (the class) works too, one object per env
    venv = DrillingVectorEnv(2, estimator=ConstantObserver)
    o, _ = venv.reset(seed=0)
    o, *_ = venv.step(np.tile(ACT, (2, 1)))
    assert (
        np.allclose(o[:, 0], 36.0) and venv.sim.estimator.observers[0] is not venv.sim.estimator.observers[1]
    )


def test_bad_estimators_fail_clearly() -> None:
    with pytest.raises(ValueError, match=r"estimator must be one of .*kf_tuned"):
        DrillingEnvConfig(estimator="kalman")
    with pytest.raises(ValueError, match="estimator must be one of"):
        DrillingEnvConfig(estimator="rts")  # offline: not usable in the loop
    with pytest.raises(ValueError, match="lacks"):
        DrillingEnvConfig(estimator=object())
    env = DrillingEnv(estimator=ConstantObserver(rop_m_per_s=float("nan")))
    with pytest.raises(ValueError, match=r"ConstantObserver.*non-finite"):
        env.reset(seed=0)

    class Broken(ConstantObserver):
        def step(self, y):
            raise IndexError("wrong shape")

    env = DrillingEnv(estimator=Broken())
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"Broken.*failed in step"):
        env.step(ACT)


def test_sb3_checker_passes_with_a_non_default_observer() -> None:
    sb3_env_checker = pytest.importorskip(
        "stable_baselines3.common.env_checker", reason="needs stable-baselines3"
    )
    sb3_env_checker.check_env(DrillingEnv(estimator="alpha_beta", scenario=SHORT), warn=True)


def test_a_user_observer_class_without_a_default_period_is_built_at_the_sensors() -> None:
    """An Observer subclass whose constructor takes ``dt_s`` without a default (the registry's way) is built at the
    sensor period of the env, single and vector, instead of failing on a missing argument."""
    from drill_env.estimation.observers import Observer

    class NoDefault(Observer):
        def __init__(self, dt_s: float, *, gain: float = 0.5) -> None:
            super().__init__(dt_s)
            self.gain = gain

        def predict(self) -> None:
            pass

        def update(self, y, ok) -> None:
            self._x[0] = self.gain * 1e-3

    env = gym.make("drill_env/RopControl-v0", scenario="rig_1hz", estimator=NoDefault)
    env.reset(seed=0)
    _, _, _, _, info = env.step(ACT)
    assert env.unwrapped.sim.estimator.observers[0].dt_s == 1.0
    assert info["rop_est_m_per_h"] == pytest.approx(0.5e-3 * 3600.0)
    venv = DrillingVectorEnv(2, estimator=NoDefault)
    venv.reset(seed=0)
    assert [o.dt_s for o in venv.sim.estimator.observers] == [venv.sim.sensor_dt] * 2 == [0.01, 0.01]
