"""DomainRandomization: frozen and validated, passed through gym.make, the ``random`` scenario's default instance
draw for draw, and each field drawing what it says."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import drill_env  # noqa: F401
from drill_env.envs import DomainRandomization, DrillingEnvConfig
from drill_env.envs.batch import BatchDrillingSim


def _reset(cfg: DrillingEnvConfig, n: int = 4, scenario: object = None) -> BatchDrillingSim:
    sim = BatchDrillingSim(cfg, n)
    sim.reset(np.arange(n), [np.random.default_rng(s) for s in range(n)], scenario or cfg.scenario)
    return sim


def test_frozen_and_validated_with_the_field_and_the_allowed_range() -> None:
    dr = DomainRandomization()
    with pytest.raises(dataclasses.FrozenInstanceError):
        dr.rock_energy_pa = (1e6, 2e6)  # type: ignore[misc]
    with pytest.raises(
        ValueError,
        match=r"DomainRandomization\.rock_energy_pa must be a range \(lo, hi\) of "
        r"numbers with 1e\+06 <= lo <= hi <= 5e\+08 Pa, or None; got \(200000000.0, 100000000.0\)",
    ):
        DomainRandomization(rock_energy_pa=(200e6, 100e6))
    with pytest.raises(
        ValueError, match=r"DomainRandomization\.n_layers must be a range \(lo, hi\) of integers"
    ):
        DomainRandomization(n_layers=(2, 4.5))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"DomainRandomization\.hookload_offset_n .* N, or None"):
        DomainRandomization(hookload_offset_n=(0.0, 1e9))
    with pytest.raises(ValueError, match=r"DomainRandomization\.wear_rate_factor"):
        DomainRandomization(wear_rate_factor=3.0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"section_length_m must be in \(0, 10000\] m"):
        DomainRandomization(section_length_m=0.0)
    with pytest.raises(ValueError, match=r"randomization must be a DomainRandomization or None"):
        DrillingEnvConfig(randomization={"n_layers": (2, 3)})
    with pytest.raises(ValueError, match=r"string_friction_factor need string_model='distributed'"):
        DrillingEnvConfig(randomization=DomainRandomization(string_friction_factor=(0.8, 1.2)))


def test_the_random_scenario_is_the_default_instance_draw_for_draw() -> None:
    """gym.make(..., randomization=DomainRandomization()) on the default id equals RopControlRandom-v0."""
    a = gym.make("drill_env/RopControlRandom-v0").unwrapped
    b = gym.make("drill_env/RopControl-v0", randomization=DomainRandomization()).unwrapped
    for seed in (0, 1, 2):
        oa, _ = a.reset(seed=seed)
        ob, _ = b.reset(seed=seed)
        np.testing.assert_array_equal(oa, ob)
        assert a.sim.formations[0] == b.sim.formations[0]
        assert float(a.sim.env["wear0_m"][0]) == float(b.sim.env["wear0_m"][0])
        act = np.array([0.3, 0.4], np.float32)
        for _ in range(20):
            sa, sb = a.step(act), b.step(act)
            np.testing.assert_array_equal(sa[0], sb[0])
            assert sa[1] == sb[1]


def test_a_fixed_scenario_keeps_its_formation_unless_the_instance_draws_one() -> None:
    cfg = DrillingEnvConfig(randomization=DomainRandomization(n_layers=None, sensor_noise_factor=None))
    sim = _reset(cfg)
    base = DrillingEnvConfig().scenario
    assert all(f == sim.formations[0] for f in sim.formations)  # the default formation in every env
    wear = sim.env["wear0_m"]
    assert np.unique(wear).size == 4 and np.all((wear >= 0.8 * 1.2e-3) & (wear <= 2.0 * 1.2e-3))
    assert base == "default"


def test_each_field_draws_in_its_range() -> None:
    dr = DomainRandomization(n_layers=(3, 3), layer_thickness_m=(5.0, 6.0), rock_energy_pa=(50e6, 60e6),
                             friction_mu=(0.5, 0.6), initial_wear_factor=None, wear_rate_factor=(2.0, 3.0),
                             hookload_offset_n=(4e3, 5e3), torque_offset_nm=(-300.0, -200.0),
                             autodriller_gain_factor=(0.5, 0.7))  # fmt: skip
    sim = _reset(DrillingEnvConfig(randomization=dr))
    for f in sim.formations:
        assert f is not None and len(f.layers) == 3
        th = np.diff(f.tops_m)
        assert np.all((th >= 5.0) & (th <= 6.0))
        assert all(50e6 <= ly.rock_energy_pa <= 60e6 and 0.5 <= ly.friction_mu <= 0.6 for ly in f.layers)
    assert np.all(sim.env["wear0_m"] == 1.2e-3)
    rf = sim.env["wear_rate_factor"]
    assert np.all((rf >= 2.0) & (rf <= 3.0))
    from drill_env.rig.params import RigParams

    kp = RigParams().autodriller.kp_m_per_s_per_n
    g = sim.rig["ad_kp"] / kp
    assert np.all((g >= 0.5) & (g <= 0.7)) and np.unique(g).size == 4
    from drill_env.sensing.channels import CH

    err = sim.bank.calibration_error(np.arange(4))
    assert np.all((err[:, CH.surface_torque_nm] >= -300.0) & (err[:, CH.surface_torque_nm] <= -200.0))
    # the weight indicator is tared through the hook-load offset: the WOB the rig reads is not shifted by it
    np.testing.assert_allclose(sim.S["hl_tare_n"] - sim.rig_state["hookload_sensed_n"], 40e3, atol=1e3)
    assert np.all(err[:, CH.hookload_n] >= 4e3)  # while the hook load itself reads 4–5 kN high


def test_the_wear_rate_factor_scales_the_wear() -> None:
    def wear_after(factor: tuple[float, float] | None) -> float:
        cfg = DrillingEnvConfig(randomization=DomainRandomization(n_layers=None, initial_wear_factor=None,
                                                                  sensor_noise_factor=None, wear_rate_factor=factor))  # fmt: skip
        sim = _reset(cfg, 1)
        for _ in range(30):
            sim.step(np.array([120e3]), np.array([160.0]))
        return float(sim.env["wear_flat_m"][0] - sim.env["wear0_m"][0])

    assert wear_after((3.0, 3.0)) == pytest.approx(3.0 * wear_after(None), rel=0.05)


def test_the_autodriller_gains_return_to_nominal_after_a_randomised_episode() -> None:
    sim = _reset(DrillingEnvConfig(randomization=DomainRandomization(autodriller_gain_factor=(2.0, 2.0))), 2)
    assert np.all(sim.rig["ad_kp"] == 2.0 * sim.rig_nominal["ad_kp"])
    sim.config = dataclasses.replace(sim.config, randomization=DomainRandomization())
    sim.reset([0], [np.random.default_rng(9)], "random")
    assert (
        sim.rig["ad_kp"][0] == sim.rig_nominal["ad_kp"]
        and sim.rig["ad_kp"][1] == 2.0 * sim.rig_nominal["ad_kp"]
    )


def test_the_deviated_strings_geometry_and_friction() -> None:
    """The survey inclinations and friction factors of each env's string (the rig's model keeps the planned ones)."""
    base = DrillingEnvConfig.for_scenario("deviated")
    dr = DomainRandomization(n_layers=None, initial_wear_factor=None, sensor_noise_factor=None,
                             string_friction_factor=(1.3, 1.3), inclination_factor=(0.8, 0.8))  # fmt: skip
    sim = _reset(dataclasses.replace(base, randomization=dr), 2)
    nominal = sim.dist.model
    n = sim.dist.n_elements
    np.testing.assert_allclose(sim.dist.grid.mu[:, : n + 1], np.tile(1.3 * nominal.node["mu"], (2, 1)))
    assert np.all(
        sim.dist.grid.grav[:, : n + 1].sum(axis=1) > nominal.node["grav"].sum()
    )  # steeper well: more weight
    plain = _reset(base, 2)
    r1 = sim.step(np.full(2, 80e3), np.full(2, 120.0))
    r0 = plain.step(np.full(2, 80e3), np.full(2, 120.0))
    assert not np.allclose(r1.info["surface_torque_true_knm"], r0.info["surface_torque_true_knm"])
