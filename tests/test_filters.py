"""Moving-average variants of thesis 3.1 / appendix P3 / Fig 3.1.1, the one moving window, filters in Hz."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pdr_lib.signal import filters
from pdr_lib.track.thesis_port import ThesisPort


def _chunks(x, sizes):
    """Split ``x`` into consecutive chunks of the given sizes (cycled), the last one shorter."""
    out, i, k = [], 0, 0
    while i < len(x):
        size = sizes[k % len(sizes)]
        out.append(x[i:i + size])
        i, k = i + size, k + 1
    return out


def test_printed_formula_has_n_plus_one_terms_and_gain_n_plus_one_over_n():
    constant = np.full(50, 2.0)
    assert np.allclose(filters.moving_average_printed(constant, 8), 2.0 * 9 / 8)
    ramp = np.arange(30.0)
    # At t = 20 the printed sum covers a(12) .. a(20), nine terms, divided by 8.
    assert filters.moving_average_printed(ramp, 8)[20] == pytest.approx(ramp[12:21].sum() / 8)


def test_csharp_variant_is_the_mean_of_the_seven_previous_samples():
    x = np.zeros(30)
    x[10] = 7.0
    y = filters.moving_average_csharp(x, 8)
    # The impulse enters at t = 11 (newest excluded) and leaves after 7 outputs (Count−2 … Count−8).
    assert np.flatnonzero(y).tolist() == list(range(11, 18))
    assert np.allclose(y[11:18], 1.0)
    start = filters.moving_average_csharp(np.arange(1.0, 6.0), 8)
    # P3's start: the first sample passes through; then the mean of the samples present before.
    assert start.tolist() == [1.0, 1.0, 1.5, 2.0, 2.5]


def test_csharp_variant_equals_the_faithful_port_before_its_first_step():
    rng = np.random.default_rng(5)
    z = 0.01 * rng.normal(size=150)  # far below min_acc_diff: no step, so the store stays empty
    port = ThesisPort()
    for i, value in enumerate(z):
        port.collect(0.05 * i, value, 0.0, 0.0, 90.0)
    assert not port.b.storage["z"]
    # Equal to rounding: the port adds newest first, the moving window in blocks of 1, 2, 4.
    assert np.allclose(port.b.filtered["z"], filters.moving_average_csharp(z, 8), rtol=0, atol=1e-16)


def test_csharp_window_sum_tops_up_from_the_store_newest_first():
    total, found = filters.csharp_window_sum([1.0, 2.0, 3.0], [10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0], 8)
    # Previous samples 2, 1 (the newest, 3, excluded), then store[0..5] until eight values.
    assert found == 8 and total == 2 + 1 + 10 + 20 + 30 + 40 + 50 + 60
    unwrap = lambda v, first: (v, v if first is None else first)  # noqa: E731
    assert filters.csharp_window_sum([5.0, 6.0], [], 8, unwrap) == (5.0, 1)


def test_causal_and_centred_delays():
    x = np.zeros(41)
    x[20] = 5.0
    causal = filters.moving_average_causal(x, 5)
    centred = filters.moving_average_centred(x, 5)
    assert np.flatnonzero(causal).tolist() == [20, 21, 22, 23, 24]
    assert np.flatnonzero(centred).tolist() == [18, 19, 20, 21, 22]
    assert np.allclose(filters.moving_average_causal(np.full(20, 3.0), 8), 3.0)  # steady-state start


@pytest.mark.parametrize("variant,gain", [("causal", 1.0), ("printed", 9 / 8), ("csharp", 1.0)])
def test_each_variant_delays_a_ramp_by_its_stated_delay(variant, gain):
    fs = 20.0
    ramp = np.arange(200.0)
    y = filters.moving_average(ramp, 8, variant) / gain
    delay_samples = ramp[100:] - y[100:]
    assert np.allclose(delay_samples, filters.moving_average_delay_s(8, fs, variant) * fs)


def test_response_formula_and_measured_gain_at_the_step_rhythm():
    fs, n, f = 20.0, 8, 1.8
    h = filters.moving_average_response(f, n, fs)
    closed = abs(np.sin(np.pi * f * n / fs) / (n * np.sin(np.pi * f / fs)))
    assert abs(h) == pytest.approx(closed, rel=1e-12)
    t = np.arange(2000) / fs
    y = filters.moving_average_causal(np.sin(2 * np.pi * f * t), n)
    measured = np.std(y[100:]) / np.std(np.sin(2 * np.pi * f * t[100:]))
    assert measured == pytest.approx(abs(h), abs=0.01) and abs(h) == pytest.approx(0.345, abs=0.002)
    # Constant group delay (n − 1)/2 samples: the phase is linear in f (below the first zero).
    freqs = np.array([0.3, 0.9, 1.8])
    phase = np.unwrap(np.angle(filters.moving_average_response(freqs, n, fs)))
    assert np.allclose(-phase / (2 * np.pi * freqs) * fs, (n - 1) / 2)


def test_sliding_sums_equal_direct_sums():
    rng = np.random.default_rng(2)
    x = rng.normal(size=(300, 2))
    for n in (1, 2, 3, 7, 8, 13, 40):
        total, count = filters.MovingSum(n, 2).update(x)
        direct = np.array([x[max(0, i - n + 1):i + 1].sum(axis=0) for i in range(len(x))])
        assert np.allclose(total, direct, rtol=0, atol=1e-12), n
        assert count.tolist() == np.minimum(np.arange(1, 301), n).tolist()


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 20), lag=st.integers(0, 3), start=st.sampled_from(filters.STARTS),
       sizes=st.lists(st.integers(1, 40), min_size=1, max_size=6), seed=st.integers(0, 2**16))
def test_moving_sum_is_bitwise_the_same_for_any_chunking(n, lag, start, sizes, seed):
    x = np.random.default_rng(seed).normal(size=(157, 2))
    batch_total, batch_count = filters.MovingSum(n, 2, start, lag).update(x)
    stream = filters.MovingSum(n, 2, start, lag)
    parts = [stream.update(c) for c in _chunks(x, sizes)]
    assert np.array_equal(np.concatenate([p[0] for p in parts]), batch_total)
    assert np.array_equal(np.concatenate([p[1] for p in parts]), batch_count)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 20), variant=st.sampled_from(filters.VARIANTS),
       sizes=st.lists(st.integers(1, 30), min_size=1, max_size=5), seed=st.integers(0, 2**16))
def test_every_variant_streams_bitwise_like_batch(n, variant, sizes, seed):
    x = np.random.default_rng(seed).normal(size=120)
    stream = filters.MovingAverage(n, variant)
    got = np.concatenate([stream.update(c) for c in _chunks(x, sizes)])
    assert np.array_equal(got, filters.moving_average(x, n, variant))


def test_moving_sum_refuses_an_empty_window():
    with pytest.raises(ValueError, match="at least 1 sample"):
        filters.MovingSum(0)
    with pytest.raises(ValueError, match="variant must be one of"):
        filters.MovingAverage(8, "centred")


def test_c_listing_as_printed_stale_j_sums_n_plus_one_terms_without_dividing():
    z = np.arange(1, 21) * 10.0
    run = filters.c_listing_moving_average(z, 8, "stale")
    # From i = 8 on, filtered[i] = z[i−8] + … + z[i]: the n + 1 terms of 3.1, not divided by n.
    expected = np.array([z[max(0, i - 8):i + 1].sum() for i in range(len(z))])
    assert np.array_equal(run.filtered, expected)
    assert run.terms[8:20].tolist() == [9] * 12
    # i <= N: one turn too many reads z[N] (0 in the copy) and writes filtered[N].
    assert run.reads_past_end == 1 and run.past_end_value == z[-8:].sum()


def test_c_listing_as_printed_zero_j_is_a_running_sum_and_ints_truncate():
    z = np.array([1.9, 2.9, -3.9, 4.0, 5.5])
    run = filters.c_listing_moving_average(z, 8, "zero")
    assert run.filtered.tolist() == np.cumsum([1, 2, -3, 4, 5]).tolist()  # int z[]: truncation
    assert run.terms.tolist() == [1, 2, 3, 4, 5, 6]  # the last turn also reads z[N]


def test_c_listing_fixed_is_the_causal_mean_with_a_partial_start():
    x = np.random.default_rng(4).normal(size=60)
    total, count = filters.MovingSum(8).update(x)
    assert np.allclose(filters.c_listing_fixed(x, 8), total[:, 0] / count, atol=1e-12)
    assert np.allclose(filters.c_listing_fixed(x, 8)[7:], filters.moving_average_causal(x, 8)[7:], atol=1e-12)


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
    assert np.array_equal(got, filters.moving_average_causal(x[:, 0], 8))


def test_signed_gain_inverts_the_step_rhythm_beyond_the_first_zero():
    gains = [float(filters.moving_average_amplitude(1.8, n, 20.0)) for n in (4, 8, 16)]
    assert gains == pytest.approx([0.811, 0.345, -0.220], abs=0.001)
    t = np.arange(400) / 20.0
    rhythm = np.sin(2 * np.pi * 1.8 * t)
    y = filters.moving_average_causal(rhythm, 16)
    # Delay removed (7.5 samples), the output is −0.22 × the input.
    expected = -0.220 * np.sin(2 * np.pi * 1.8 * (t - 7.5 / 20.0))
    assert np.allclose(y[40:], expected[40:], atol=0.002)


def _pasted_boxcar(acc, n):
    """The gravity window as placement, the heading budget, the walks' yaw and the importers' heading
    check each computed it before :func:`filters.gravity_estimate`."""
    kernel = np.ones(n) / n
    return np.column_stack([np.convolve(acc[:, i], kernel, mode="same") for i in range(acc.shape[1])])


@pytest.mark.parametrize("n", [1, 2, 3, 8, 20, 21, 100, 499, 500])
def test_moving_mean_same_is_numpys_same_convolution(n):
    rng = np.random.default_rng(n)
    x = rng.normal(0.0, 3.0, (500, 3)) + [0.0, 0.0, 9.81]
    old = _pasted_boxcar(x, n)
    assert np.allclose(filters.moving_mean_same(x, n), old, rtol=1e-12, atol=1e-12)
    assert filters.moving_mean_same(x[:, 0], n).shape == (500,)
    assert np.allclose(filters.moving_mean_same(x[:, 0], n), old[:, 0], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("fs, window_s", [(20.0, 1.0), (100.0, 1.0), (50.5, 0.75), (8.0, 4.0), (1000.0, 0.5)])
def test_gravity_estimate_equals_the_pasted_boxcar(fs, window_s):
    rng = np.random.default_rng(int(fs * 10))
    acc = rng.normal(0.0, 2.0, (4000, 3)) + [1.0, -2.0, 9.5]
    n = max(1, int(round(window_s * fs)))
    new = filters.gravity_estimate(acc, fs, window_s)
    assert np.allclose(new, _pasted_boxcar(acc, n), rtol=1e-12, atol=1e-12)


def test_moving_mean_same_window_and_ends():
    impulse = np.zeros(11)
    impulse[5] = 1.0
    # odd n centred on the sample; even n half a sample early (i − n/2 … i + n/2 − 1), as np.convolve
    assert np.flatnonzero(filters.moving_mean_same(impulse, 5)).tolist() == [3, 4, 5, 6, 7]
    assert np.flatnonzero(filters.moving_mean_same(impulse, 4)).tolist() == [4, 5, 6, 7]
    # beyond the ends count as zeros, still divided by n
    ones = filters.moving_mean_same(np.ones(10), 4)
    assert np.allclose(ones, [0.5, 0.75] + [1.0] * 7 + [0.75])
    # a window longer than the signal is cut to its length (np.convolve would return 10 values)
    assert np.allclose(filters.moving_mean_same(np.ones(3), 10), [2 / 3, 1.0, 2 / 3])
    assert filters.moving_mean_same(np.zeros((0, 3)), 5).shape == (0, 3)


@pytest.mark.parametrize("block", [1, 7, 64])
def test_moving_mean_same_in_blocks_gives_the_same_bits(block, monkeypatch):
    x = np.random.default_rng(block).normal(0.0, 1.0, (300, 2))
    whole = {n: filters.moving_mean_same(x, n) for n in (1, 4, 9, 100)}
    monkeypatch.setattr(filters, "_MEAN_BLOCK", block)  # blocks shorter than half the window too
    for n, expected in whole.items():
        assert np.array_equal(filters.moving_mean_same(x, n), expected)
