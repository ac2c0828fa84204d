"""Observers bound to the env's sensing and fed the whole measurement (issue 18, items 1, 2 and 8)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import drill_env  # noqa: F401
from drill_env.envs import DrillingEnv, DrillingVectorEnv
from drill_env.envs.config import Scenario
from drill_env.estimation.observers import Observer
from drill_env.estimation.spec import DOWNHOLE_FIELDS, MEASUREMENT_FIELDS

SHORT = Scenario(name="short", duration_s=40.0)


class DepthRate(Observer):
    """A user observer written for 100 Hz: ROP = a first-order low-pass of the corrected-depth difference / dt_s."""

    name = "depth_rate"

    def __init__(self, dt_s: float = 0.01, tau_s: float = 20.0) -> None:
        super().__init__(dt_s)
        self.tau_s = tau_s
        self.reset()

    def start(self) -> None:
        self.last = float("nan")
        self.seen: list[tuple[float, float, float, float]] = []

    def predict(self) -> None:
        pass

    def update(self, y, ok):  # type: ignore[no-untyped-def]
        m = self.measurement
        self.seen.append((float(m["t_s"]), float(m["wob_kn"]), float(m["rpm"]), float(m["dt_s"])))
        if not ok[0]:
            return
        z = y[0] + (y[1] if ok[1] else 0.0)
        if self.last == self.last:
            a = min(1.0, self.dt_s / self.tau_s)
            self._x[0] += a * ((z - self.last) / self.dt_s - self._x[0])
        self.last = z
        self._x[1] = z


def _drive(env, n, action=(0.3, 0.4)):  # type: ignore[no-untyped-def]
    obs, info = env.reset(seed=3)
    rows = []
    for _ in range(n):
        obs, _, _, _, info = env.step(np.array(action, dtype=np.float32))
        rows.append((float(info["rop_est_m_per_h"]), float(info["rop_true_m_per_h"])))
    return obs, info, np.array(rows)


def test_a_100hz_user_observer_is_rebound_to_1hz_and_estimates_rop_within_50_percent() -> None:
    env = gym.make("drill_env/RopControl-v0", scenario="rig_1hz", estimator=DepthRate).unwrapped
    obs_obj = env.sim.estimator.observers[0]
    assert obs_obj.dt_s == 1.0 and obs_obj.spec.dt_s == 1.0 and obs_obj.tau_s == 20.0  # its own argument kept
    _, _, rows = _drive(env, 230)
    est, true = rows[30:, 0], rows[30:, 1]
    assert np.median(np.abs(est / true - 1.0)) < 0.5
    # what binding prevents: the same observer stepping at 100 Hz on 1 Hz samples is off by ~100x
    assert np.median(np.abs(est * 100.0 / true - 1.0)) > 10.0


def test_the_measurement_reaches_update_with_named_fields_in_single_and_vector_env() -> None:
    env = DrillingEnv(estimator=DepthRate, scenario="rig_1hz")
    _, info, _ = _drive(env, 5)
    seen = env.sim.estimator.observers[0].seen
    assert [s[0] for s in seen[-3:]] == [3.0, 4.0, 5.0] and all(s[3] == 1.0 for s in seen)
    # lumped string: the rig's corrected WOB is W_s - hook load; at 1 Hz the step is one sample
    assert seen[-1][1] == pytest.approx(info["wob_corrected_kn"], rel=1e-9)
    assert 60.0 < seen[-1][2] < 200.0  # top-drive rpm
    venv = DrillingVectorEnv(2, estimator=DepthRate, scenario="telemetry")
    venv.reset(seed=0)
    for _ in range(3):
        _, _, _, _, vinfo = venv.step(np.tile([0.3, 0.4], (2, 1)).astype(np.float32))
    rec = venv.sim.measurements.rec
    assert rec.dtype.names == MEASUREMENT_FIELDS and rec.shape == (2, 100)
    assert np.all(np.isfinite(rec["t_s"])) and rec["t_s"][0, -1] == pytest.approx(3.0)
    # 100 Hz: the step mean of the samples' corrected WOB is the step's corrected WOB
    assert np.nanmean(rec["wob_kn"], axis=1) == pytest.approx(vinfo["wob_corrected_kn"], rel=1e-9)
    assert set(DOWNHOLE_FIELDS) <= set(venv.sim.sensor_spec.channels)  # the telemetry sub
    assert venv.sim.sensor_spec.period_of("wob_dh_kn") == 5.0
    assert np.isnan(rec["wob_dh_kn"]).mean() > 0.9  # a frame every 5 s: NaN between frames


def test_observers_that_cannot_serve_the_sensors_are_refused_at_make_naming_them() -> None:
    class Fixed100Hz:  # no bind(): accepted only at its own period
        dt_s = 0.01
        x, P = np.zeros(2), None

        def reset(self) -> None: ...

        def step(self, y):  # type: ignore[no-untyped-def]
            return self.x

        rop_m_per_s = dz_bit_m = 0.0

    DrillingEnv(estimator=Fixed100Hz())  # the default sensors sample at 100 Hz
    with pytest.raises(ValueError, match=r"'Fixed100Hz'.*dt_s = 0.01 s.*every 1 s"):
        gym.make("drill_env/RopControl-v0", scenario="rig_1hz", estimator=Fixed100Hz())

    class NoPeriod(DepthRate):
        def __init__(self) -> None:  # the period is not a parameter: cannot be rebuilt at 1 Hz
            super().__init__(0.01)

    with pytest.raises(ValueError, match=r"'depth_rate'.*0.01 s.*every 1 s.*takes no dt_s"):
        DrillingEnv(estimator=NoPeriod, scenario="rig_1hz")

    class NeedsSub(DepthRate):
        requires = ("wob_dh_kn",)

    with pytest.raises(ValueError, match=r"'depth_rate' needs the measurement field\(s\) \['wob_dh_kn'\]"):
        DrillingEnv(estimator=NeedsSub)
    DrillingEnv(estimator=NeedsSub, scenario="telemetry")  # the sub is there


def test_an_observer_without_covariance_is_flagged_not_certain() -> None:
    env = DrillingEnv(estimator="alpha_beta", scenario=SHORT)
    obs, info, _ = _drive(env, 3)
    assert obs[1] == -1.0 and obs[4] == -1.0 and np.isnan(info["rop_est_std_m_per_h"])
    assert env.observation_space.contains(obs) and np.all(np.isfinite(obs))
    kf = DrillingEnv(scenario=SHORT)
    obs, info, _ = _drive(kf, 3)
    assert obs[1] > 0.0 and obs[4] > 0.0 and info["rop_est_std_m_per_h"] > 0.0
