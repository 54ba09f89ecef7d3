"""The rate a recording is used at, and the times of the tracker's steps (DEVIATIONS D-6.20).

Timestamps rounded to whole milliseconds from a 50.5 Hz clock (the ms-indoor phones: 20 ms apart in
the median, 19 ms now and then) make 1 / median interval 50 Hz; a regular recording is used as it is
(sample i at t[0] + i / rate), so its rate is the mean, and a step's time is its sample's timestamp."""

import numpy as np
import pytest

from pdr_lib.conventions import STANDARD_GRAVITY
from pdr_lib.io.recording import ensure_uniform, from_arrays
from pdr_lib.steps import METHODS
from pdr_lib.track.batch import columns_of, iter_chunks, make_tracker, track
from pdr_lib.track.events import events_frame


def _walk(t):
    """A walk (1.8 steps/s, sinusoidal vertical acceleration) sampled at times ``t``."""
    rng = np.random.default_rng(2)
    rel = t - t[0]
    walking = (rel > 3.0) & (rel < rel[-1] - 3.0)
    phase = 2 * np.pi * 1.8 * rel
    az = STANDARD_GRAVITY + walking * 3.0 * np.sin(phase) + rng.normal(0, 0.05, len(t))
    ax = walking * 2.0 * np.sin(phase + 1.0) + rng.normal(0, 0.05, len(t))
    ay = walking * 0.6 * np.sin(phase / 2) + rng.normal(0, 0.05, len(t))
    return from_arrays(t, np.column_stack((ax, ay, az)), heading=np.full(len(t), 40.0))


def _millisecond_clock(rate_hz=50.5, seconds=60.0, start=1000.0):
    return start + np.floor(np.arange(int(seconds * rate_hz)) / rate_hz * 1000.0) / 1000.0


def test_a_regular_recording_on_a_rounded_clock_takes_the_mean_rate_not_the_median():
    recording = _walk(_millisecond_clock(50.5))
    timing = recording.timing()
    assert timing["regular"] and timing["measured_rate_hz"] == pytest.approx(50.0)  # the median's
    assert recording.rate_hz == pytest.approx(50.5, rel=2e-4)
    # sample i stands for t[0] + i / rate: within the 1 ms rounding over the whole minute
    i = np.arange(len(recording.t))
    assert np.abs(recording.t[0] + i / recording.rate_hz - recording.t).max() < 1.5e-3
    median_drift = np.abs(recording.t[0] + i / timing["measured_rate_hz"] - recording.t).max()
    assert median_drift > 0.5  # 1 / median interval: 0.6 s by the end


def test_a_stated_rate_and_an_irregular_recording_keep_their_rates():
    t = _millisecond_clock(50.5)
    stated = _walk(t)
    stated.meta["rate_hz"] = 50.0
    assert stated.rate_hz == 50.0
    rng = np.random.default_rng(0)
    irregular = _walk(np.cumsum(rng.choice([0.008, 0.010, 0.013], size=3000)))
    assert not irregular.timing()["regular"]
    assert irregular.rate_hz == irregular.timing()["measured_rate_hz"]
    assert ensure_uniform(irregular).rate_hz == pytest.approx(irregular.rate_hz, abs=1e-6)


@pytest.mark.parametrize("clock_hz", [50.5, 49.6])
def test_a_detectors_steps_are_at_their_samples_timestamps(clock_hz):
    recording = _walk(_millisecond_clock(clock_hz))
    steps = track(recording, detector=METHODS["band-peaks"]()).steps
    assert len(steps) > 80
    t = recording.t[steps["index"].to_numpy()]
    assert np.array_equal(steps["t"].to_numpy(), t)  # the flushed last step too (t starts at 1000 s)


def test_streamed_steps_keep_their_timestamps_whatever_the_chunking():
    recording = _walk(_millisecond_clock(50.5, seconds=30.0))
    batch = track(recording, detector=METHODS["band-peaks"]()).steps
    tracker = make_tracker(recording, detector=METHODS["band-peaks"]())
    sizes = np.random.default_rng(5).integers(1, 80, size=len(recording.t))
    events = [e for c in iter_chunks(columns_of(recording), sizes) for e in tracker.update(c)]
    events += tracker.flush()
    assert events_frame(events).equals(batch)
