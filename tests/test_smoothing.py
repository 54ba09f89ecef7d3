"""The lag/noise measurement of the chapter-3 notebook (pdr_lib.studies.smoothing_lag) on signals with known
answers."""

import numpy as np
import pandas as pd
import pytest

from pdr_lib.signal import filters
from pdr_lib.studies import smoothing_lag


def _walk_like(fs=20.0, seconds=120.0, seed=0):
    t = np.arange(int(seconds * fs)) / fs
    rng = np.random.default_rng(seed)
    # Step rhythm 1.8 Hz, stride rhythm 0.9 Hz (the cross-correlation then has one peak within ±0.5 s).
    rhythms = np.sin(2 * np.pi * 1.8 * t) + 0.5 * np.sin(2 * np.pi * 0.9 * t + 1.0)
    return rhythms + 0.1 * rng.normal(size=len(t))


def test_delay_recovers_a_known_fractional_shift():
    fs = 20.0
    t = np.arange(2400) / fs
    x = np.sin(2 * np.pi * 1.3 * t) + 0.5 * np.sin(2 * np.pi * 0.7 * t)
    late = np.sin(2 * np.pi * 1.3 * (t - 0.0625)) + 0.5 * np.sin(2 * np.pi * 0.7 * (t - 0.0625))
    assert smoothing_lag.delay_s(late, x, fs) == pytest.approx(0.0625, abs=0.003)
    assert smoothing_lag.delay_s(x, late, fs) == pytest.approx(-0.0625, abs=0.003)


def test_bands_add_up_and_the_moving_average_scores_its_known_response():
    fs, v = 20.0, _walk_like()
    below, above = smoothing_lag.split_bands(v, fs)
    assert np.allclose(below + above, v)
    measured = smoothing_lag.tradeoff(v, fs, smoothing_lag.make_smoother("moving average", 8, fs))
    assert measured["delay_s"] == pytest.approx(0.175, abs=0.003)  # (n − 1)/2 samples
    gains = filters.moving_average_amplitude(np.array([1.8, 0.9]), 8, fs)
    expected = np.sqrt((gains[0] ** 2 + 0.25 * gains[1] ** 2) / 1.25)  # RMS of the two rhythms through it
    assert measured["below_kept"] == pytest.approx(expected, abs=0.02)
    assert measured["above_left"] < 0.2


def test_matched_puts_each_kalman_filter_at_the_moving_average_smoothness():
    fs, v = 20.0, _walk_like(seconds=60.0)
    table = smoothing_lag.sweep([("synthetic", "none", v)], fs)
    assert set(table.family) == set(smoothing_lag.FAMILIES)
    at = smoothing_lag.matched(table, 8).iloc[0]
    assert at["MA delay_s"] == pytest.approx(0.175, abs=0.003)
    for family in smoothing_lag.FAMILIES[1:]:
        q = at[f"{family} q/r"]
        assert np.isfinite(q)
        # Re-running the Kalman filter at the interpolated q/r lets through about the same share.
        again = smoothing_lag.tradeoff(v, fs, smoothing_lag.make_smoother(family, q, fs))
        assert again["above_left"] == pytest.approx(at["above_left"], rel=0.1)


def test_unknown_family_is_refused():
    with pytest.raises(ValueError, match="smoother family must be one of"):
        smoothing_lag.make_smoother("median", 3, 20.0)
    empty = pd.DataFrame(columns=["recording", "family", "parameter", "placement", "above_left", "delay_s",
                                  "below_kept"])
    assert isinstance(smoothing_lag.matched(empty, 8), pd.DataFrame)
