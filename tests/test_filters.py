"""Moving-average variants of thesis 3.1 / appendix P3, filters in Hz, and their streaming forms."""

import numpy as np
import pytest

from pdr_lib import filters


def test_printed_formula_has_n_plus_one_terms_and_gain_n_plus_one_over_n():
    constant = np.full(50, 2.0)
    assert np.allclose(filters.moving_average_printed(constant, 8), 2.0 * 9 / 8)
    ramp = np.arange(30.0)
    # At t = 20 the printed sum covers a(12) .. a(20), nine terms, divided by 8.
    assert filters.moving_average_printed(ramp, 8)[20] == pytest.approx(ramp[12:21].sum() / 8)


def test_appendix_variant_excludes_the_newest_sample():
    x = np.zeros(30)
    x[10] = 8.0
    y = filters.moving_average_appendix(x, 8)
    assert y[10] == 0.0 and y[11] == pytest.approx(1.0) and y[18] == pytest.approx(1.0) and y[19] == 0.0


def test_causal_and_centred_delays():
    x = np.zeros(41)
    x[20] = 5.0
    causal = filters.moving_average_causal(x, 5)
    centred = filters.moving_average_centred(x, 5)
    assert np.flatnonzero(causal).tolist() == [20, 21, 22, 23, 24]
    assert np.flatnonzero(centred).tolist() == [18, 19, 20, 21, 22]
    assert np.allclose(filters.moving_average_causal(np.full(20, 3.0), 8), 3.0)  # steady-state start


def test_lowpass_in_hz_is_rate_independent():
    for fs in (20.0, 100.0, 200.0):
        t = np.arange(int(60 * fs)) / fs
        slow, fast = np.sin(2 * np.pi * 0.5 * t), np.sin(2 * np.pi * 8.0 * t)
        y = filters.lowpass(slow + fast, fs, 3.0, zero_phase=True)
        steady = slice(int(5 * fs), int(-5 * fs))
        assert np.std(y[steady] - slow[steady]) < 0.05, fs


def test_cutoff_above_nyquist_is_refused_with_the_numbers():
    with pytest.raises(ValueError, match="20 Hz .* Nyquist frequency 10 Hz"):
        filters.lowpass(np.zeros(100), 20.0, 20.0)


@pytest.mark.parametrize("chunk", [1, 7, 100])
def test_streams_equal_batch(chunk):
    rng = np.random.default_rng(3)
    x = rng.normal(size=(1000, 3))
    sos = filters.butter_sos(100.0, 3.0)
    stream = filters.SosStream(sos)
    got = np.concatenate([stream.update(x[i:i + chunk]) for i in range(0, len(x), chunk)])
    assert np.allclose(got, filters.SosStream(sos).update(x), atol=1e-12)
    average = filters.MovingAverageStream(8)
    got = np.concatenate([average.update(x[i:i + chunk, 0]) for i in range(0, len(x), chunk)])
    assert np.allclose(got, filters.moving_average_causal(x[:, 0], 8), atol=1e-12)
