"""Outside observers and controllers (drill_env.plugins): ``module:Class`` and entry points of a throw-away
distribution installed in a temporary site directory, entering the env, the open-loop, closed-loop and real-log
benchmarks and the evaluation harness under their own names."""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from drill_env import plugins

PLUGIN = textwrap.dedent(
    '''
    import math

    import numpy as np

    from drill_env.estimation.observers.base import Observer


    class SlowObs(Observer):
        """Depth differenced over the sensor period and smoothed; a 100 Hz default, rebound by bind()."""

        name = "slow_obs"

        def __init__(self, dt_s: float = 0.01, *, alpha: float = 0.02) -> None:
            super().__init__(dt_s)
            self.alpha = alpha
            self.reset()

        def start(self) -> None:
            self.last = math.nan
            self.wob_seen = []

        def predict(self) -> None:
            self._x[1] += self._x[0] * self.dt_s

        def update(self, y, ok) -> None:
            self.wob_seen.append(float(self.measurement["wob_kn"]))
            if ok[0]:
                z = y[0] + (y[1] if ok[1] else 0.0)
                if self.last == self.last:
                    self._x[0] += self.alpha * ((z - self.last) / self.dt_s - self._x[0])
                self.last = z
                self._x[1] = z


    class HoldCtl:
        """Holds the middle of the action range; ignores the observation."""

        uses_observation = False

        def __init__(self, config=None):
            self.config = config

        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            n = np.asarray(obs).shape[0] if np.ndim(obs) > 1 else 1
            return np.zeros((n, 2), dtype=np.float32), None


    class NotAnObserver:
        pass
    '''
)
ENTRY_POINTS = textwrap.dedent(
    """
    [drill_env.observers]
    ep_obs = throwaway_plugin:SlowObs
    broken_obs = throwaway_plugin:DoesNotExist

    [drill_env.controllers]
    ep_ctl = throwaway_plugin:HoldCtl
    """
)


@pytest.fixture
def site(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A site directory holding the module and the dist-info of the distribution ``throwaway-plugin``."""
    d = tmp_path / "site"
    (d / "throwaway_plugin-0.1.dist-info").mkdir(parents=True)
    (d / "throwaway_plugin.py").write_text(PLUGIN)
    info = d / "throwaway_plugin-0.1.dist-info"
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: throwaway-plugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(ENTRY_POINTS)
    monkeypatch.syspath_prepend(str(d))
    yield d
    sys.modules.pop("throwaway_plugin", None)


def test_names_resolve_to_entries_with_their_labels(site: Path) -> None:
    from drill_env.estimation.observers.registry import available_observers, resolve_observer

    assert plugins.is_import_path("a.b:C.D") and not plugins.is_import_path("kf_paper")
    assert not plugins.is_import_path("a:") and not plugins.is_import_path("a b:C")
    assert "ep_obs" in plugins.entry_point_names(plugins.OBSERVER_GROUP)
    assert "ep_obs" in available_observers() and "ep_ctl" not in available_observers()
    by_path = resolve_observer("throwaway_plugin:SlowObs")
    assert (
        by_path.label == "slow_obs" and by_path.origin == "throwaway_plugin:SlowObs" and not by_path.offline
    )
    by_ep = resolve_observer("ep_obs")
    assert by_ep.label == "ep_obs" and "entry point" in by_ep.origin
    assert by_ep.build(0.5).dt_s == 0.5  # built at the period it is given
    assert resolve_observer("kf_paper").origin == "registry"
    with pytest.raises(ValueError, match=r"unknown observer 'nope'.*drill_env.observers"):
        resolve_observer("nope")
    with pytest.raises(
        ValueError, match=r"observer 'throwaway_plugin:Nope': cannot import it \(AttributeError"
    ):
        resolve_observer("throwaway_plugin:Nope")
    with pytest.raises(ValueError, match=r"'broken_obs': the entry point broken_obs .* does not load"):
        resolve_observer("broken_obs")
    with pytest.raises(ValueError, match="neither an observer class, a factory nor an observer"):
        resolve_observer("throwaway_plugin:math")  # a module: neither callable nor with step()


def test_controllers_by_import_path_and_entry_point(site: Path) -> None:
    import agents

    assert agents.is_controller_name("ep_ctl") and agents.is_controller_name("throwaway_plugin:HoldCtl")
    assert not agents.is_controller_name("nope")
    assert agents.controller_label("ep_ctl") == "ep_ctl"
    assert agents.controller_label("throwaway_plugin:HoldCtl") == "HoldCtl"
    a = agents.make_baseline("ep_ctl")
    assert a.label == "ep_ctl" and a.uses_observation is False
    with pytest.raises(ValueError, match=r"unknown baseline 'nope'.*ep_ctl"):
        agents.make_baseline("nope")
    with pytest.raises(ValueError, match="has no predict"):
        agents.make_baseline("throwaway_plugin:NotAnObserver")
    from training.evaluate import parse_agent

    spec = parse_agent("throwaway_plugin:HoldCtl")
    assert spec.label == "HoldCtl" and spec.uses_observation is False


def test_env_estimator_by_entry_point_is_bound_and_sees_the_wob(site: Path) -> None:
    import gymnasium as gym

    env = gym.make("drill_env/RopControl-v0", scenario="rig_1hz", estimator="ep_obs")
    env.reset(seed=0)
    for _ in range(5):
        env.step(np.zeros(2, dtype=np.float32))
    bank = env.unwrapped.sim.estimator
    obs = bank.observers[0]
    assert bank.name == "ep_obs" and obs.dt_s == 1.0  # rebound from its 100 Hz default
    assert obs.wob_seen and np.all(np.isfinite(obs.wob_seen)) and np.median(obs.wob_seen) > 1.0  # [kN]
    env.close()
    with pytest.raises(ValueError, match="estimator must be one of"):
        gym.make("drill_env/RopControl-v0", estimator="throwaway_plugin:Nope")


def test_open_loop_benchmark_rows_use_the_entry_names(site: Path) -> None:
    from drill_env.observer_bench.runner import run_matrix

    rows = run_matrix(
        scenarios=["rig_1hz"], observers=["kf_paper", "throwaway_plugin:SlowObs", "ep_obs"], seeds=[0],
        quick=True, workers=1, progress=False,
    )  # fmt: skip
    assert [r["observer"] for r in rows] == ["kf_paper", "slow_obs", "ep_obs"]
    assert all(np.isfinite(r["rop_rmse_m_per_h"]) for r in rows)
    with pytest.raises(ValueError, match="more than once"):  # two names, one label
        run_matrix(scenarios=["rig_1hz"], observers=["throwaway_plugin:SlowObs", "throwaway_plugin:SlowObs"])


def test_closed_loop_cells_take_outside_observers_and_controllers(site: Path) -> None:
    from drill_env.observer_bench.closed_loop import aggregate, make_cells, overall, run_cell

    cells = make_cells(
        ["default"],
        ["ep_ctl"],
        ["kf_paper", "throwaway_plugin:SlowObs"],
        [1],
        duration_s=20.0,
        reference=False,
    )
    assert {c.observer for c in cells} == {"truth", "kf_paper", "throwaway_plugin:SlowObs"}
    rows = [run_cell(c) for c in cells]
    assert {r["observer"] for r in rows} == {"truth", "kf_paper", "slow_obs"}
    assert {r["controller"] for r in rows} == {"ep_ctl"}
    agg = aggregate(rows)
    ov = overall(agg, {"controller_uses_observation": {"ep_ctl": False}})
    assert {r["observer"] for r in ov} == {"kf_paper", "slow_obs"}
    with pytest.raises(ValueError, match=r"controllers: unknown name\(s\) \['nope'\]"):
        make_cells(["default"], ["nope"], ["kf_paper"], [1])


def test_real_log_benchmark_binds_outside_observers(site: Path, tmp_path: Path) -> None:
    pytest.importorskip("pint", reason="drill_env.io needs pint (pip install drill_env[logs])")
    from drill_env.observer_bench.real import benchmark_real

    lines, now, hole = ["T,BITD,HOLED,WOB"], 0.0, 1500.0
    for _ in range(2):
        for phase, dur in (("drill", 1800.0), ("conn", 600.0)):
            end = now + dur
            while now < end:
                hole += 20.0 / 3600 * 5.0 if phase == "drill" else 0.0
                bit, w = (hole, 80.0) if phase == "drill" else (hole - 5.0, 0.0)
                lines.append(f"{now:.1f},{bit:.4f},{hole:.4f},{w:.2f}")
                now += 5.0
    p = tmp_path / "log.csv"
    p.write_text("\n".join(lines) + "\n")
    m = {
        "time": {"column": "T", "unit": "s"},
        "channels": {
            "bit_depth": {"column": "BITD", "unit": "m"},
            "hole_depth": {"column": "HOLED", "unit": "m"},
            "wob": {"column": "WOB", "unit": "kN"},
        },
    }
    res = benchmark_real(
        [(p, m)], tmp_path / "out", observers=["kf", "throwaway_plugin:SlowObs"], figure=False
    )
    by = {r["observer"]: r for r in res["leaderboard"]}
    assert set(by) == {"kf", "slow_obs"}
    # bound to the log's 5 s period (a 0.01 s filter would read 500x the ROP): within 30 % of 20 m/h
    assert by["slow_obs"]["mae_m_per_h"] < 6.0
