"""A backlash band on a channel (deadline-anchor hysteresis of the hook load)."""

from __future__ import annotations

import numpy as np
import pytest

from drill_env.sensing import HOOKLOAD, SensorBank, SensorConfig


def test_backlash_follows_with_half_the_band_of_lag_and_holds_inside_it() -> None:
    h = 20e3  # [N] band
    cfg = SensorConfig.noiseless().with_channel(HOOKLOAD, hysteresis=h)
    bank = SensorBank(cfg, 1)
    c = bank.channel_names.index(HOOKLOAD)
    level = np.zeros(cfg.n_channels)
    level[c] = 400e3
    bank.reset([np.random.default_rng(0)], level)
    up = 400e3 + np.linspace(0.0, 50e3, 51)
    down = up[::-1]
    wiggle = up[-1] + 0.4 * h * np.sin(np.linspace(0, 6 * np.pi, 50))  # inside the band after turning
    series = np.concatenate([up, down, wiggle])
    true = np.tile(level, (series.size, 1))
    true[:, c] = series
    out = bank.sense(true[None])[0, :, c]
    # rising: the element trails by h/2 once it has been dragged (from 10 kN of travel on)
    np.testing.assert_allclose(out[15:51], up[15:] - h / 2)
    # right after turning the element stays put until the value has come back by the full band
    assert np.all(out[51:71] == out[50])
    np.testing.assert_allclose(out[75:102], down[24:51] + h / 2)
    # once dragged to the wiggle's first crest, a wiggle narrower than the band leaves the reading unchanged
    assert np.ptp(out[-35:]) == 0.0 < np.ptp(wiggle[-35:])


def test_hysteresis_must_be_non_negative() -> None:
    with pytest.raises(ValueError, match="hysteresis"):
        SensorConfig.noiseless().with_channel(HOOKLOAD, hysteresis=-1.0)
