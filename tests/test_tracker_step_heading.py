"""Each step's heading averaged over the step or the stride (``TrackerParams.step_heading``):
streaming = batch bit for bit, the mean is over the step's own samples, and a yaw that swings with
every step leaves no bias in the averaged heading while one sample keeps it."""

import numpy as np
import pytest

from pdr_lib.conventions import STANDARD_GRAVITY, wrap_degrees_signed
from pdr_lib.evaluation.heading import circular_mean_deg
from pdr_lib.io.recording import from_arrays
from pdr_lib.steps import METHODS
from pdr_lib.track.batch import columns_of, iter_chunks, make_tracker, track
from pdr_lib.track.events import events_frame
from pdr_lib.track.params import STEP_HEADINGS, TrackerParams
from pdr_lib.track.tracker import Tracker, circular_means_of_segments


def synthetic_walk(rate_hz=50.0, cadence_hz=1.8, walk_s=20.0, standing_s=3.0, heading_deg=30.0, noise=0.05,
                   seed=0):
    """Standing, walking (a sinusoidal vertical acceleration, one trough per step), standing."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(round((walk_s + 2 * standing_s) * rate_hz))) / rate_hz
    walking = (t >= standing_s) & (t < standing_s + walk_s)
    phase = 2 * np.pi * cadence_hz * (t - standing_s)
    az = STANDARD_GRAVITY + walking * 3.0 * np.sin(phase) + rng.normal(0, noise, len(t))
    ax = walking * 2.0 * np.sin(phase + 1.0) + rng.normal(0, noise, len(t))
    ay = walking * 0.6 * np.sin(phase / 2) + rng.normal(0, noise, len(t))
    heading = np.full(len(t), heading_deg % 360.0)
    return from_arrays(t, np.column_stack((ax, ay, az)), meta={"rate_hz": rate_hz}, heading=heading)


def _swaying_walk(rate_hz=50.0, sway_deg=10.0, turn_deg_per_s=0.0, seed=1, cadence_hz=1.8):
    """The synthetic walk with its compass swinging ``sway_deg`` at the step frequency (in phase
    with the steps) around 350° (across north), turning ``turn_deg_per_s``."""
    recording = synthetic_walk(rate_hz=rate_hz, cadence_hz=cadence_hz, noise=0.2, seed=seed)
    t = recording.samples["t"].to_numpy()
    mean = 350.0 + turn_deg_per_s * t
    recording.samples["heading"] = (mean + sway_deg * np.sin(2 * np.pi * cadence_hz * (t - 3.0))) % 360.0
    return recording, mean


def _detector(name):
    return None if name == "chapter6" else METHODS[name]()


@pytest.mark.parametrize("mode", ["step", "stride"])
@pytest.mark.parametrize("detector", ["chapter6", "band-peaks"])
@pytest.mark.parametrize("seed", range(3))
def test_streaming_in_random_chunks_equals_batch_exactly(mode, detector, seed):
    recording, _ = _swaying_walk(turn_deg_per_s=9.0, seed=seed)
    params = TrackerParams(step_heading=mode)
    batch = track(recording, params, detector=_detector(detector)).steps
    rng = np.random.default_rng(seed)
    tracker = make_tracker(recording, params, detector=_detector(detector))
    events = []
    for chunk in iter_chunks(columns_of(recording), rng.integers(1, 60, size=len(recording.samples))):
        events += tracker.update(chunk)
    events += tracker.flush()
    assert len(batch) > 20
    assert events_frame(events).equals(batch)  # bit for bit


@pytest.mark.parametrize("mode", ["step", "stride"])
def test_one_sample_at_a_time_equals_batch(mode):
    recording, _ = _swaying_walk(turn_deg_per_s=-7.0, seed=4)
    params = TrackerParams(step_heading=mode)
    batch = track(recording, params).steps
    tracker = make_tracker(recording, params)
    chunks = iter_chunks(columns_of(recording), [1] * len(recording.samples))
    events = [e for c in chunks for e in tracker.update(c)]
    events += tracker.flush()
    assert events_frame(events).equals(batch)


@pytest.mark.parametrize("detector", ["chapter6", "band-peaks"])
def test_step_heading_is_the_circular_mean_from_the_previous_step_through_this_one(detector):
    recording, _ = _swaying_walk(turn_deg_per_s=5.0)
    source = make_tracker(recording).heading_source  # the compass column, smoothed over 0.4 s
    heading = np.asarray(source.update(columns_of(recording)), dtype=float)
    steps = track(recording, TrackerParams(step_heading="step", heading_offset_deg=2.0),
                  detector=_detector(detector)).steps
    index = steps["index"].to_numpy()
    # every step after the first of the walk follows another within MAX_STEP_S
    for k in range(1, len(index)):
        expected = circular_mean_deg(heading[index[k - 1]:index[k] + 1] + 2.0)
        assert abs(wrap_degrees_signed(steps["heading_deg"].iloc[k] - expected)) < 1e-9
    stride = track(recording, TrackerParams(step_heading="stride"), detector=_detector(detector)).steps
    for k in range(2, len(index)):
        expected = circular_mean_deg(heading[index[k - 2]:index[k] + 1])
        assert abs(wrap_degrees_signed(stride["heading_deg"].iloc[k] - expected)) < 1e-9


def test_a_yaw_swinging_with_every_step_biases_one_sample_not_the_step_mean():
    recording, mean = _swaying_walk(sway_deg=20.0)
    errors = {}
    for mode in STEP_HEADINGS:
        steps = track(recording, TrackerParams(step_heading=mode)).steps
        true = mean[steps["index"].to_numpy()]
        errors[mode] = np.abs(wrap_degrees_signed(steps["heading_deg"].to_numpy() - true))[1:-1]
    # Each step's sample sits at the same phase of the swing: a bias of several degrees (the
    # compass's 0.4 s smoothing leaves a third of the 20° swing at 1.8 Hz).
    assert np.median(errors["sample"]) > 5.0
    # Over a whole step (or two) the swing averages out, to within the samples' discreteness.
    assert errors["step"].max() < 1.0 and errors["stride"].max() < 1.0


def test_on_a_straight_walk_without_sway_every_mode_gives_the_same_track():
    recording = synthetic_walk(heading_deg=30.0, noise=0.0)
    tracks = [track(recording, TrackerParams(step_heading=m)).track for m in STEP_HEADINGS]
    assert np.allclose(tracks[0], tracks[1], atol=1e-9) and np.allclose(tracks[0], tracks[2], atol=1e-9)


def test_circular_means_of_segments_wraps_across_north_and_leaves_empty_ones_nan():
    values = np.array([350.0, 10.0, 20.0, 340.0, 0.0])
    means = circular_means_of_segments(values, np.array([0, 1, 3, 2]), np.array([2, 3, 5, 2]))
    assert wrap_degrees_signed(means[0]) == pytest.approx(0.0, abs=1e-12)
    assert means[1] == pytest.approx(15.0)
    assert wrap_degrees_signed(means[2]) == pytest.approx(-10.0)
    assert np.isnan(means[3])


def test_an_unknown_step_heading_is_refused():
    with pytest.raises(ValueError, match="step_heading"):
        Tracker(TrackerParams(step_heading="centre"))
