"""Sensor bank: the error model of each channel, statistically and exactly, batching, reset, state and RNG use.

Statistical checks use tolerances of 5 standard errors derived from the sample size (fixed seeds, so they are
deterministic; a correct implementation fails them with probability ≈ 6e-7 per check over seeds).
"""

from __future__ import annotations

import copy
import inspect
import math
import pickle
from dataclasses import replace

import numpy as np
import pytest
from numba import njit

from drill_env.sensing import (
    ChannelSpec,
    SensorBank,
    SensorConfig,
    _kernel,
    paper_downhole_channels,
    paper_surface_channels,
)
from drill_env.sensing.suite import _STATE_KEYS

SURFACE = ("block_position_m", "hookload_n", "surface_torque_nm", "topdrive_speed_rad_per_s")
DOWNHOLE = ("wob_dh_n", "tob_dh_nm", "bit_speed_dh_rad_per_s")
N_SE = 5.0  # tolerance in standard errors


# ---------------------------------------------------------------- helpers


def gens(n: int, seed: int = 0) -> list[np.random.Generator]:
    return [np.random.default_rng([seed, i]) for i in range(n)]


def make_bank(
    cfg: SensorConfig, n: int = 1, init: float | np.ndarray = 0.0, seed: int = 0, **kw
) -> SensorBank:
    bank = SensorBank(cfg, n)
    bank.reset(gens(n, seed), np.broadcast_to(np.asarray(init, dtype=float), (cfg.n_channels,)), **kw)
    return bank


def single(**spec) -> SensorConfig:
    """Config with one surface channel ``x`` (100 Hz base rate)."""
    return SensorConfig(surface=(ChannelSpec("x", "u", **spec),), downhole=())


def sense_chunks(bank: SensorBank, true: np.ndarray, sizes) -> np.ndarray:
    """Sense ``true`` (B, S, C) in consecutive chunks of the given sizes (cycled) and concatenate."""
    out, s, i = [], 0, 0
    while s < true.shape[1]:
        n = sizes[i % len(sizes)]
        out.append(bank.sense(true[:, s : s + n]))
        s += n
        i += 1
    return np.concatenate(out, axis=1)


def assert_std(x: np.ndarray, sigma: float) -> None:
    """Sample std and mean of i.i.d. N(0, σ²) draws within 5 standard errors."""
    n = x.size
    assert abs(x.std() / sigma - 1.0) < N_SE / math.sqrt(2.0 * n), (x.std(), sigma, n)
    assert abs(x.mean()) < N_SE * sigma / math.sqrt(n), (x.mean(), sigma, n)


def assert_fraction(k: int, n: int, p: float) -> None:
    """Binomial count k of n within 5 standard errors of n·p."""
    assert abs(k / n - p) < N_SE * math.sqrt(p * (1.0 - p) / n), (k, n, p)


def runs(mask: np.ndarray) -> np.ndarray:
    """Lengths of the True runs of a 1-D mask that touch neither end."""
    m = np.concatenate(([False], mask, [False])).astype(np.int8)
    d = np.diff(m)
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    keep = (starts > 0) & (ends < mask.size)
    return (ends - starts)[keep]


# ---------------------------------------------------------------- presets


@pytest.mark.parametrize("downhole", [False, True])
@pytest.mark.parametrize(
    ("preset", "period"), [("paper", 0.01), ("rig", 0.01), ("rig_1hz", 1.0), ("noiseless", 0.01)]
)
def test_presets_channel_order_rate_and_shape(preset, period, downhole):
    cfg = getattr(SensorConfig, preset)(downhole)
    bank = make_bank(cfg, 2, init=100.0)
    names = SURFACE + (DOWNHOLE if downhole else ())
    assert bank.channel_names == names
    assert bank.n_channels == len(names)
    assert bank.sample_period_s == pytest.approx(period)
    out = bank.sense(np.full((2, 7, len(names)), 100.0))
    assert out.shape == (2, 7, len(names))
    assert out.dtype == np.float64


def test_paper_preset_matches_the_papers_R():
    cfg = SensorConfig.paper(True)
    block, hook = cfg.channel("block_position_m"), cfg.channel("hookload_n")
    assert block.noise_std**2 == pytest.approx(1e-4)
    assert (hook.noise_std / 7.0e5) ** 2 == pytest.approx(1e-3)  # ΔL_dyn = W̃ / K_a (eq. 22)
    for spec in cfg.surface:  # white noise only, every base sample, no delay
        assert spec.quantum == spec.drift_std_per_sqrt_s == spec.bias_std == spec.dropout_prob == 0.0
        assert spec.sample_period_s is None and spec.delay_s == 0.0
    assert cfg.sample_rate_hz == 100.0
    assert SensorConfig.noiseless(True).is_identity and not cfg.is_identity


# ---------------------------------------------------------------- exact behaviour


def test_noiseless_returns_truth_exactly():
    cfg = SensorConfig.noiseless(True)
    rng = np.random.default_rng(5)
    true = rng.normal(size=(3, 400, 7)) * np.array([1e3, 1e6, 1e4, 10.0, 1e5, 1e4, 20.0])
    bank = make_bank(cfg, 3)
    out = sense_chunks(bank, true, [1, 7, 250, 100])
    np.testing.assert_array_equal(out, true)


def test_constant_bias_and_zero_noise_scale():
    cfg = single(noise_std=2.0, bias=3.25, bias_std=1.0, drift_std_per_sqrt_s=1.0)
    true = np.linspace(-5.0, 5.0, 300)[None, :, None]
    bank = make_bank(cfg, 1, noise_scale=0.0)  # removes the random terms, keeps the constant bias
    np.testing.assert_allclose(bank.sense(true), true + 3.25, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", SURFACE + DOWNHOLE)
def test_white_noise_std_matches_config(name):
    cfg = SensorConfig(
        surface=paper_surface_channels(),
        downhole=paper_downhole_channels(sample_period_s=0.01, delay_s=0.0),
        include_downhole=True,
    )
    c = cfg.index(name)
    sigma = cfg.channel(name).noise_std
    level = np.array([1e3, 1e7, 1e4, 100.0, 1e6, 1e4, 100.0])  # far from the clips at 0
    true = level + np.zeros((4, 3000, 7))
    err = (make_bank(cfg, 4, init=level).sense(true) - true)[:, :, c]
    assert_std(err, sigma)
    z = err.ravel() / sigma
    assert abs(np.mean(z[1:] * z[:-1])) < N_SE / math.sqrt(z.size)  # white: no lag-1 correlation


def test_noise_scale_config_and_per_env_factor():
    cfg = single(noise_std=1.5).with_noise_scale(2.0)
    true = np.full((3, 20000, 1), 7.0)
    err = make_bank(cfg, 3, init=7.0, noise_scale=[0.0, 0.5, 3.0]).sense(true) - true
    assert np.all(err[0] == 0.0)
    assert_std(err[1], 1.5)
    assert_std(err[2], 9.0)


def test_calibration_offset_constant_per_episode_and_redrawn_at_reset():
    n = 2000
    cfg = single(bias_std=4.0)
    true = np.full((n, 5, 1), 10.0)
    bank = make_bank(cfg, n, init=10.0)
    err = bank.sense(true) - true
    assert np.all(err == err[:, :1])  # constant within the episode
    assert_std(err[:, 0, 0], 4.0)
    bank.reset(gens(n, seed=1), np.full(1, 10.0))
    err2 = bank.sense(true) - true
    assert abs(np.corrcoef(err[:, 0, 0], err2[:, 0, 0])[0, 1]) < N_SE / math.sqrt(n)
    # noise_scale multiplies bias_std
    err3 = make_bank(cfg, n, init=10.0, noise_scale=0.25).sense(true) - true
    assert_std(err3[:, 0, 0], 1.0)


def test_drift_is_a_random_walk_at_knots_linear_in_between():
    sd, knot_s, dt = 2.0, 0.1, 0.01
    cfg = replace(single(drift_std_per_sqrt_s=sd), drift_knot_s=knot_s)
    n_env, n_s, m = 100, 1000, 10  # knots every m = 10 samples
    true = np.full((n_env, n_s, 1), 50.0)
    bank = make_bank(cfg, n_env, init=50.0)
    drift = sense_chunks(bank, true, [333, 1, 66, 100])[:, :, 0] - 50.0  # chunk ends inside knot intervals
    d = np.concatenate([np.zeros((n_env, 1)), drift], axis=1)  # d[:, k] = drift at sample k; 0 at reset
    knots = d[:, ::m]
    for j in range(m):  # linear interpolation between consecutive knots
        w = j / m
        np.testing.assert_allclose(d[:, j:-1:m], (1 - w) * knots[:, :-1] + w * knots[:, 1:], atol=1e-9)
    inc = np.diff(knots, axis=1)
    assert_std(inc, sd * math.sqrt(knot_s))
    z = (inc / inc.std()).ravel()
    assert abs(np.mean(z[1:] * z[:-1])) < N_SE / math.sqrt(z.size)  # independent increments
    # per-sample random walk when the knot spacing is the base period
    cfg1 = replace(cfg, drift_knot_s=dt)
    d1 = make_bank(cfg1, 20, init=50.0).sense(np.full((20, 1000, 1), 50.0))[:, :, 0] - 50.0
    assert_std(np.diff(d1, axis=1), sd * math.sqrt(dt))


def test_quantisation_gives_multiples_of_the_quantum():
    q = 0.25
    rng = np.random.default_rng(3)
    true = rng.normal(scale=10.0, size=(2, 2000, 1))
    out = make_bank(single(quantum=q), 2).sense(true)
    np.testing.assert_array_equal(out, np.floor(true / q + 0.5) * q)
    assert np.all(np.abs(out - true) <= q / 2 + 1e-12)
    out = make_bank(single(quantum=q, noise_std=1.0), 2).sense(true)
    np.testing.assert_allclose(out / q, np.round(out / q), rtol=0, atol=1e-9)


def test_rig_preset_outputs_respect_quanta_and_clips():
    cfg = SensorConfig.rig(True)
    level = np.array([20.0, 1e6, 1e4, 10.0, 1e5, 1e4, 10.0])
    true = level * (1.0 + 0.01 * np.random.default_rng(0).normal(size=(2, 3000, 7)))
    true[:, :200, 1] = 0.0  # hook load and top-drive speed at their lower clip
    true[:, :200, 3] = 0.0
    out = make_bank(cfg, 2, init=level).sense(true)
    for c, spec in enumerate(cfg.channels):
        x = out[:, :, c]
        x = x[np.isfinite(x)]
        assert x.size > 0
        np.testing.assert_allclose(x / spec.quantum, np.round(x / spec.quantum), rtol=0, atol=1e-6)
        assert np.all(x >= spec.lower) and np.all(x <= spec.upper)
    assert np.any(out[:, :200, 1] == 0.0) and np.any(out[:, :200, 3] == 0.0)


def test_clip_bounds():
    true = np.random.default_rng(1).uniform(-2.0, 7.0, size=(1, 5000, 1))
    out = make_bank(single(noise_std=0.5, lower=0.0, upper=5.0), 1).sense(true)
    assert out.min() == 0.0 and out.max() == 5.0
    inside = (true > 2.5) & (true < 2.6)
    assert np.all((out[inside] > 0.0) & (out[inside] < 5.0))


def test_dropout_fraction_and_independence():
    p = 0.1
    cfg = SensorConfig(
        surface=(ChannelSpec("x", "u", noise_std=1.0, dropout_prob=p), ChannelSpec("y", "u", noise_std=1.0)),
        downhole=(),
    )
    out = make_bank(cfg, 4).sense(np.zeros((4, 10000, 2)))
    miss = np.isnan(out[:, :, 0])
    assert_fraction(int(miss.sum()), miss.size, p)
    assert not np.isnan(out[:, :, 1]).any()  # other channels unaffected
    after = miss[:, 1:][miss[:, :-1]]  # P(missing | previous missing) = p for i.i.d. dropouts
    assert_fraction(int(after.sum()), after.size, p)


def test_hold_repeats_last_reported_value():
    p_drop, p_hold = 0.2, 0.3
    cfg = single(noise_std=1.0, dropout_prob=p_drop, hold_prob=p_hold)
    init = 4.0
    out = make_bank(cfg, 4, init=init).sense(np.full((4, 5000, 1), init))[:, :, 0]
    n_nan = n_stale = 0
    fresh = []
    for row in out:
        last = init  # before the first fresh reading the "last reported value" is the reset value
        for v in row:
            if np.isnan(v):
                n_nan += 1
            elif v == last:
                n_stale += 1
            else:
                fresh.append(v - init)
                last = v
    assert_fraction(n_nan, out.size, p_drop)
    assert_fraction(n_stale, out.size, p_hold)
    assert_std(np.array(fresh), 1.0)
    # always stale: the reset value (with bias, quantised) forever
    out = make_bank(single(noise_std=1.0, bias=0.3, quantum=0.5, hold_prob=1.0), 1, init=2.0)
    np.testing.assert_array_equal(out.sense(np.zeros((1, 50, 1))), 2.5)


@pytest.mark.parametrize("between", ["nan", "hold"])
def test_slow_channel_reads_every_period(between):
    per = 5
    cfg = single(sample_period_s=per * 0.01, between_updates=between)
    n_s = 200
    k = np.arange(1, n_s + 1, dtype=float)  # sample k after reset (the reset instant is k = 0)
    out = sense_chunks(make_bank(cfg, 1, init=-1.0), k[None, :, None], [3, 11, 1, 25])[0, :, 0]
    reading = k % per == 0
    np.testing.assert_array_equal(out[reading], k[reading])
    if between == "nan":
        assert np.isnan(out[~reading]).all()
    else:
        last = np.where(reading, k, 0.0)
        last = np.maximum.accumulate(last)
        np.testing.assert_array_equal(out, np.where(last == 0.0, -1.0, last))


def test_delay_shifts_by_whole_samples_across_calls():
    d = 7
    cfg = SensorConfig.noiseless(True).with_channel("hookload_n", delay_s=d * 0.01)
    cfg = cfg.with_channel("tob_dh_nm", delay_s=3 * d * 0.01)
    n_s = 300
    k = np.arange(1, n_s + 1, dtype=float)
    true = np.broadcast_to(k[None, :, None], (2, n_s, 7)).copy()
    out = sense_chunks(make_bank(cfg, 2, init=-1.0), true, [4, 1, 50, 9])
    for c, delay in [(1, d), (5, 3 * d)]:
        expected = np.where(k > delay, k - delay, -1.0)  # pre-history = the reset value
        np.testing.assert_array_equal(out[:, :, c], np.broadcast_to(expected, (2, n_s)))
    undelayed = [0, 2, 3, 4, 6]
    np.testing.assert_array_equal(out[:, :, undelayed], true[:, :, undelayed])


def test_paper_downhole_telemetry_delay_and_1hz_reading():
    """Downhole sub of the paper preset at a 100 Hz base rate: a reading every 100th sample, 5 s (500 samples)
    late, NaN in between."""
    cfg = SensorConfig.paper(True)
    for name in DOWNHOLE:
        cfg = cfg.with_channel(name, noise_std=0.0)
    n_s = 1300
    k = np.arange(1, n_s + 1, dtype=float)
    true = np.broadcast_to(1e4 + k[None, :, None], (1, n_s, 7))
    out = sense_chunks(make_bank(cfg, 1, init=5.0), true, [100])[0]
    reading = k % 100 == 0
    expected = np.where(k > 500, 1e4 + k - 500, 5.0)
    for c in (4, 5, 6):
        np.testing.assert_array_equal(out[reading, c], expected[reading])
        assert np.isnan(out[~reading, c]).all()
    assert np.isfinite(out[:, :4]).all()  # surface channels every sample


def test_rig_1hz_preset_semantics():
    """``rig_1hz`` is the rig preset at a 1 Hz base rate: every channel reads each (1 s) sample, the downhole
    channels 5 samples late; with noise_scale 0 only quantisation, holds and losses remain."""
    cfg = SensorConfig.rig_1hz(True, noise_scale=0.0)
    assert cfg.sample_rate_hz == 1.0 and cfg.sample_period_s == 1.0
    assert [cfg.period_samples(s) for s in cfg.channels] == [1] * 7
    assert [cfg.delay_samples(s) for s in cfg.channels] == [0] * 4 + [5] * 3
    cfg = replace(cfg, logger_gap_prob_per_s=0.0)
    n_s = 3000
    k = np.arange(1, n_s + 1, dtype=float)
    level = np.array([10.0, 1e6, 1e4, 10.0, 1e5, 1e4, 10.0])
    true = level * (1.0 + math.pi * 1e-4 * k[None, :, None])  # no ties at half quanta
    init = level
    out = sense_chunks(make_bank(cfg, 1, init=init), true, [1, 2, 7])[0]
    for c, spec in enumerate(cfg.channels):
        q = spec.quantum
        delay = cfg.delay_samples(spec)
        src = np.concatenate([np.full(delay, init[c]), true[0, :, c]])[:n_s]
        fresh = np.floor(src / q + 0.5) * q
        x = out[:, c]
        ok = np.isfinite(x)
        assert ok.mean() > 0.95
        if spec.hold_prob == 0.0:
            np.testing.assert_array_equal(x[ok], fresh[ok])
        else:  # fresh, or the previous reported value
            prev = np.concatenate([[np.floor(init[c] / q + 0.5) * q], x])
            prev = prev[:-1].copy()
            for i in range(1, n_s):
                if np.isnan(prev[i]):
                    prev[i] = prev[i - 1]
            assert np.all((x[ok] == fresh[ok]) | (x[ok] == prev[ok]))


def _gap_config(kind: str, mean_s: float) -> SensorConfig:
    if kind == "logger":
        return SensorConfig(
            surface=paper_surface_channels(),
            downhole=paper_downhole_channels(sample_period_s=0.01, delay_s=0.01),
            include_downhole=True,
            logger_gap_prob_per_s=0.5,
            logger_gap_mean_s=mean_s,
        )
    return SensorConfig(
        surface=(
            ChannelSpec("x", "u", noise_std=1.0, burst_prob_per_s=0.5, burst_mean_s=mean_s),
            ChannelSpec("y", "u", noise_std=1.0),
        ),
        downhole=(),
    )


def _gap_mask(kind: str, mean_s: float, n_env: int, n_s: int) -> np.ndarray:
    cfg = _gap_config(kind, mean_s)
    level = 1e3 if kind == "burst" else np.array([1e3, 1e7, 1e4, 100.0, 1e6, 1e4, 100.0])
    true = np.broadcast_to(level, (n_env, n_s, cfg.n_channels))
    out = sense_chunks(make_bank(cfg, n_env, init=level), true, [100])
    miss = np.isnan(out)
    if kind == "logger":  # whole surface feed together, downhole untouched
        assert np.all(miss[:, :, :4] == miss[:, :, :1])
        assert not miss[:, :, 4:].any()
    else:  # only the bursting channel
        assert not miss[:, :, 1].any()
    return miss[:, :, 0]


@pytest.mark.parametrize("kind", ["logger", "burst"])
def test_gap_start_probability_per_second(kind):
    """One-sample gaps (mean ≤ Δt): each sample is lost with probability 1 − (1 − p)^Δt."""
    miss = _gap_mask(kind, 0.01, 8, 20000)
    assert_fraction(int(miss.sum()), miss.size, -math.expm1(0.01 * math.log1p(-0.5)))


@pytest.mark.parametrize("kind", ["logger", "burst"])
def test_gap_mean_length(kind):
    """Geometric gaps of mean 10 samples; a new gap right after one merges with it: mean run 10 / (1 − p_s)."""
    p_s = -math.expm1(0.01 * math.log1p(-0.5))
    miss = _gap_mask(kind, 0.1, 8, 20000)
    lengths = np.concatenate([runs(m) for m in miss])
    expected = 10.0 / (1.0 - p_s)
    assert lengths.size > 500
    assert abs(lengths.mean() - expected) < N_SE * lengths.std() / math.sqrt(lengths.size)
    assert_fraction(int(np.sum(lengths == 1)), lengths.size, 0.1 * (1.0 - p_s))  # P(run = 1)


# ---------------------------------------------------------------- batching, reset, state


def _full_config() -> SensorConfig:
    """Every feature on: rig preset + downhole + logger gaps + per-channel bursts + a held slow channel."""
    cfg = SensorConfig.rig(True, logger_gap_prob_per_s=0.3, logger_gap_mean_s=0.2)
    cfg = cfg.with_channel("surface_torque_nm", burst_prob_per_s=0.2, burst_mean_s=0.3)
    cfg = cfg.with_channel("tob_dh_nm", sample_period_s=0.2, delay_s=0.5, between_updates="hold")
    return replace(cfg, drift_knot_s=0.2)


LEVEL = np.array([20.0, 1e6, 1e4, 10.0, 1e5, 1e4, 10.0])
CHUNKS = [1, 100, 37, 250, 100]


def _true(n_env: int, n_s: int = sum(CHUNKS), seed: int = 7) -> np.ndarray:
    return LEVEL * (1.0 + 0.05 * np.random.default_rng(seed).normal(size=(n_env, n_s, 7)))


def test_batch_equals_single_envs_bit_for_bit():
    cfg = _full_config()
    n = 4
    scales = [1.0, 0.5, 2.0, 0.0]
    true = _true(n)
    batched = sense_chunks(make_bank(cfg, n, init=LEVEL, noise_scale=scales), true, CHUNKS)
    for i in range(n):
        bank = SensorBank(cfg, 1)
        bank.reset([np.random.default_rng([0, i])], LEVEL, noise_scale=scales[i])
        parts, s = [], 0
        for m in CHUNKS:
            parts.append(bank.sense_one(true[i, s : s + m]))
            s += m
        np.testing.assert_array_equal(np.concatenate(parts), batched[i])
    assert np.isnan(batched).any() and np.isfinite(batched).any()
    # reset order does not matter
    bank = SensorBank(cfg, n)
    g = gens(n)
    bank.reset(g[::-1], np.tile(LEVEL, (n, 1)), env_ids=[3, 2, 1, 0], noise_scale=scales[::-1])
    np.testing.assert_array_equal(sense_chunks(bank, true, CHUNKS), batched)


def test_partial_reset_leaves_other_envs_untouched():
    cfg = _full_config()
    bank = make_bank(cfg, 3, init=LEVEL)
    bank.sense(_true(3, 150))
    ref = copy.deepcopy(bank)
    before = bank.state_dict(include_rng=False)
    g = np.random.default_rng(99)
    bank.reset([g], LEVEL * 2, env_ids=[1], noise_scale=0.5)
    after = bank.state_dict(include_rng=False)
    for key in before:
        np.testing.assert_array_equal(after[key][[0, 2]], before[key][[0, 2]], err_msg=key)
    assert bank.rngs[1] is g
    true = _true(3, 300, seed=8)
    out, out_ref = bank.sense(true), ref.sense(true)
    np.testing.assert_array_equal(out[[0, 2]], out_ref[[0, 2]])
    fresh = SensorBank(cfg, 1)
    fresh.reset([np.random.default_rng(99)], LEVEL * 2, noise_scale=0.5)
    np.testing.assert_array_equal(out[1], fresh.sense_one(true[1]))


@pytest.mark.parametrize("kind", ["burst", "burst_slow_hold", "logger"])
def test_long_gaps_persist_across_calls_and_reset_clears_them(kind):
    """Gaps of mean 1e5 samples: once one starts it covers every later sample (also between the readings of a
    held slow channel), across calls; reset clears it, so the bank then equals a new one."""
    if kind == "logger":
        cfg = replace(SensorConfig.paper(), logger_gap_prob_per_s=0.9, logger_gap_mean_s=1e3)
    else:
        slow = {"sample_period_s": 0.05, "between_updates": "hold"} if kind == "burst_slow_hold" else {}
        spec = ChannelSpec("x", "u", noise_std=1.0, burst_prob_per_s=0.9, burst_mean_s=1e3, **slow)
        cfg = SensorConfig(surface=(spec,), downhole=())
    c = cfg.n_channels
    bank = make_bank(cfg, 2, seed=1)
    miss = np.isnan(sense_chunks(bank, np.zeros((2, 2000, c)), [1, 3, 50])[:, :, 0])
    for m in miss:
        first = int(np.argmax(m))
        assert m[first] and m[first:].all() and not m[:first].any()
    bank.reset(gens(2, seed=2), np.zeros(c))
    true = np.zeros((2, 50, c))
    expected = make_bank(cfg, 2, seed=2).sense(true)
    assert np.isfinite(expected[:, 0]).all()
    np.testing.assert_array_equal(bank.sense(true), expected)


def test_same_seed_reproduces_episode_and_other_seed_differs():
    cfg = _full_config()
    true = _true(2)
    a = sense_chunks(make_bank(cfg, 2, init=LEVEL, seed=3), true, CHUNKS)
    bank = make_bank(cfg, 2, init=LEVEL, seed=4)
    b = sense_chunks(bank, true, CHUNKS)
    bank.reset(gens(2, seed=3), LEVEL)  # a new episode with the first seed
    c = sense_chunks(bank, true, CHUNKS)
    np.testing.assert_array_equal(a, c)
    assert not np.array_equal(a, b, equal_nan=True)


@pytest.mark.parametrize("how", ["pickle", "deepcopy", "state_dict", "state_dict_fresh_bank"])
def test_copies_continue_identically(how):
    cfg = _full_config()
    bank = make_bank(cfg, 2, init=LEVEL)
    bank.sense(_true(2, 123))
    if how == "pickle":
        other = pickle.loads(pickle.dumps(bank))
    elif how == "deepcopy":
        other = copy.deepcopy(bank)
    elif how == "state_dict_fresh_bank":
        other = SensorBank(cfg, 2)  # never reset: generators are created from the saved states
        other.load_state_dict(bank.state_dict())
    else:
        state = bank.state_dict()
        true = _true(2, 488, seed=9)
        first = sense_chunks(bank, true, CHUNKS[1:])
        assert state["k"].tolist() == [123, 123]  # the dict is a copy
        bank.load_state_dict(state)  # rewind, generators included
        np.testing.assert_array_equal(sense_chunks(bank, true, CHUNKS[1:]), first)
        return
    true = _true(2, 488, seed=9)
    np.testing.assert_array_equal(sense_chunks(other, true, CHUNKS[1:]), sense_chunks(bank, true, CHUNKS[1:]))


def test_state_dict_without_rng_keeps_generators():
    cfg = _full_config()
    bank = make_bank(cfg, 2, init=LEVEL)
    g = bank.rngs
    state = bank.state_dict(include_rng=False)
    assert "rng_states" not in state
    bank.sense(_true(2, 50))
    bank.load_state_dict(state)
    assert bank.rngs[0] is g[0] and bank.rngs[1] is g[1]
    assert bank.state_dict()["k"].tolist() == [0, 0]


def test_load_state_dict_rejects_bad_state():
    bank = make_bank(_full_config(), 2, init=LEVEL)
    state = bank.state_dict()
    with pytest.raises(ValueError, match="lacks 'offset'"):
        bank.load_state_dict({k: v for k, v in state.items() if k != "offset"})
    with pytest.raises(ValueError, match="delay_buffer must have shape"):
        bank.load_state_dict({**state, "delay_buffer": state["delay_buffer"][:1]})
    with pytest.raises(ValueError, match="rng_states must have 2 entries"):
        bank.load_state_dict({**state, "rng_states": state["rng_states"][:1]})
    with pytest.raises(ValueError, match=r"rng_states\[1\] must be None or a numpy bit-generator state"):
        bank.load_state_dict({**state, "rng_states": [state["rng_states"][0], {"bit_generator": "Nope"}]})
    with pytest.raises(ValueError, match=r"envs \[0, 1\] are ready but have no generator state"):
        SensorBank(bank.config, 2).load_state_dict({k: v for k, v in state.items() if k != "rng_states"})
    with pytest.raises(ValueError, match=r"envs \[1\] are ready but have no generator state"):
        bank.load_state_dict({**state, "rng_states": [state["rng_states"][0], None]})
    bank.sense(_true(2, 10))
    moved = bank.state_dict()
    with pytest.raises(ValueError):
        bank.load_state_dict({**state, "rng_states": state["rng_states"][:1]})
    after = bank.state_dict()  # a rejected state changes nothing
    assert after["rng_states"] == moved["rng_states"]
    for key in _STATE_KEYS:
        np.testing.assert_array_equal(after[key], moved[key])


# ---------------------------------------------------------------- randomness


@njit
def _seed_numba_global(seed):
    np.random.seed(seed)  # noqa: NPY002 (numba's global state, on purpose)


def test_kernel_never_uses_global_random_state():
    for fn in (_kernel.sense_sample, _kernel.begin_step, _kernel.count_draws, _kernel._gap_length):
        assert "random" not in inspect.getsource(fn.py_func)
    cfg = _full_config()
    true = _true(2)
    outs = []
    for seed in (1, 2):
        np.random.seed(seed)  # noqa: NPY002 (the legacy global state, on purpose)
        _seed_numba_global(seed)
        before = np.random.get_state()  # noqa: NPY002
        outs.append(sense_chunks(make_bank(cfg, 2, init=LEVEL), true, CHUNKS))
        after = np.random.get_state()  # noqa: NPY002
        assert before[0] == after[0] and np.array_equal(before[1], after[1]) and before[2:] == after[2:]
    np.testing.assert_array_equal(outs[0], outs[1])


def test_generators_advance_only_by_counted_draws():
    """An env's generator advances by exactly its own draws (reset: offsets + first drift knots)."""
    cfg = _full_config()
    n_bias = sum(s.bias_std > 0 for s in cfg.channels)
    n_drift = sum(s.drift_std_per_sqrt_s > 0 for s in cfg.channels)
    g = np.random.default_rng(11)
    ref = np.random.default_rng(11)
    SensorBank(cfg, 1).reset([g], LEVEL)
    ref.standard_normal(n_bias + n_drift)
    assert g.bit_generator.state == ref.bit_generator.state
