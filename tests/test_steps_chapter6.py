"""The chapter-6 step rules as a detector (pdr_lib.steps.chapter6): the tracker's steps, unchanged.

The pinned numbers are the step indices the tracker's built-in rules gave before they became a
detector (computed on that code, commit 29a2a9b, with ``track(recording)``): count, first three
indices and the sum of all, per shipped recording and per simulated walk.
"""

import numpy as np
import pytest

from pdr_lib.io.recording import ensure_uniform, from_arrays, read_recording
from pdr_lib.paths import DATA
from pdr_lib.simulate import simulate_walk
from pdr_lib.steps import ORIGINS, Chapter6Detector, StepEvents
from pdr_lib.track.batch import columns_of, iter_chunks, make_tracker, track
from pdr_lib.track.events import STEP_COLUMNS, steps_frame
from pdr_lib.track.params import TrackerParams

#: recording → (steps, first three indices, sum of the indices), from the rules inside the tracker.
BEFORE = {
    "gaitmap/left_foot.csv": (77, [398, 529, 620], 295832),
    "gaitmap/right_foot.csv": (90, [266, 327, 410], 337267),
    "mobgap/HA-001-Test11-Trial1.csv": (93, [498, 634, 692], 697797),
    "mobgap/HA-001-Test5-Trial1.csv": (12, [70, 495, 561], 8862),
    "mobgap/HA-001-Test5-Trial2.csv": (12, [282, 383, 446], 7803),
    "mobgap/HA-002-Test11-Trial1.csv": (63, [367, 484, 540], 419429),
    "mobgap/MS-001-Test11-Trial1.csv": (121, [972, 1062, 1122], 1420581),
    "mobgap/MS-001-Test5-Trial1.csv": (11, [676, 734, 797], 10579),
    "mobgap/MS-001-Test5-Trial2.csv": (10, [475, 532, 582], 7229),
    "ms-indoor/5dd3a32544333f00067aa5ab.csv": (105, [37, 65, 94], 164148),
    "ms-indoor/5dd3a34c44333f00067aa5c0.csv": (35, [27, 50, 73], 16440),
    "ms-indoor/5dd3ac0427889b0006b76db6.csv": (130, [8, 42, 69], 232173),
    "ms-indoor/5dd3ac5f44333f00067aa66a.csv": (69, [47, 72, 101], 69880),
    "ms-indoor/5dd3b10f44333f00067aa751.csv": (69, [29, 51, 74], 65115),
    "ms-indoor/5dd3bbc027889b0006b76fb5.csv": (48, [28, 46, 76], 32304),
    "ms-indoor/5dd3bbcc44333f00067aa7fc.csv": (18, [39, 64, 89], 4559),
    "ms-indoor/5dd3bbd344333f00067aa804.csv": (87, [28, 48, 70], 116995),
    "ms-indoor/5dd5205350e04e0006f5645c.csv": (14, [39, 66, 94], 2935),
    "ms-indoor/5dd5205dd48f840006f149d3.csv": (31, [39, 60, 82], 12515),
    "ms-indoor/5dd5206950e04e0006f56464.csv": (27, [36, 64, 135], 11362),
    "ms-indoor/5dd525f4d48f840006f14a47.csv": (41, [46, 73, 100], 24685),
    "ms-indoor/5dd5260750e04e0006f564f1.csv": (69, [23, 50, 77], 67151),
    "oxford/user1_armband.csv": (172, [141, 255, 381], 1638566),
    "oxford/user1_backpocket.csv": (349, [236, 327, 451], 3641777),
    "oxford/user1_bag.csv": (382, [160, 216, 252], 3950326),
    "oxford/user1_frontpocket.csv": (286, [105, 222, 319], 2731899),
    "oxford/user1_hand.csv": (327, [67, 151, 215], 3177990),
    "oxford/user1_neckpouch.csv": (348, [104, 177, 252], 3451520),
    "oxford/user2_armband.csv": (294, [56, 216, 263], 2918108),
    "oxford/user2_backpocket.csv": (442, [130, 160, 242], 4182419),
    "oxford/user2_bag.csv": (361, [181, 270, 475], 4389270),
    "oxford/user2_frontpocket.csv": (426, [23, 223, 262], 4422929),
    "oxford/user2_hand.csv": (342, [115, 199, 264], 3440909),
    "oxford/user2_neckpouch.csv": (360, [90, 169, 225], 3653469),
}
#: (user, pace, seed, rate) of a simulated thesis route → the same, from the rules inside the tracker.
SIMULATED_BEFORE = {
    ("A", "slow", 1, 20.0): (196, [54, 66, 78], 235502),
    # The walker stops after the last heel strike now (D-S.10), and chapter6 counts one more step
    # ~0.5 s after it (144 true steps): 144 → 145, index sum 120969 → 122613.
    ("B", "normal", 2, 20.0): (145, [51, 64, 75], 122613),
    # The same stop (121 true steps; 122 counted before too, the extra now at the end): sum 200853 → 200800.
    ("C", "fast", 3, 50.0): (122, [128, 155, 183], 200800),
    # 144 true steps; D-S.10's stop: 144 → 145 counted, sum 605883 → 614099.
    ("B", "normal", 4, 100.0): (145, [255, 321, 373], 614099),
}


def summary(index) -> tuple:
    index = np.asarray(index)
    return len(index), index[:3].tolist(), int(index.sum())


def test_every_recording_with_accelerations_is_pinned():
    readable = sorted(str(p.relative_to(DATA)) for p in DATA.glob("*/*.csv") if "magcal" not in p.parts)
    assert readable == sorted(BEFORE)


@pytest.mark.parametrize("relative", sorted(BEFORE))
def test_the_detector_and_the_tracker_give_the_steps_of_before_on_every_shipped_recording(relative):
    recording = read_recording(DATA / relative)
    events = Chapter6Detector().detect(recording)
    steps = track(recording, heading="none").steps
    assert summary(events.index) == BEFORE[relative] == summary(steps["index"])
    # the detector's step times are the tracker's, bit for bit (the minimum's, the smoothing lag removed)
    np.testing.assert_array_equal(events.times, steps["t"].to_numpy())
    np.testing.assert_array_equal(events.a_max - events.a_min, steps["vertical_range"].to_numpy())


@pytest.mark.parametrize("walk", sorted(SIMULATED_BEFORE))
def test_the_steps_of_before_on_simulated_walks(walk):
    user, pace, seed, rate = walk
    recording = simulate_walk(route="thesis", user=user, pace=pace, rate_hz=rate, seed=seed).recording
    steps = track(recording, TrackerParams(step_features="all")).steps
    assert summary(steps["index"]) == SIMULATED_BEFORE[walk]
    assert summary(Chapter6Detector().detect(recording).index) == SIMULATED_BEFORE[walk]


@pytest.mark.parametrize("chunk", [1, 7, 100, 4096])
def test_batch_and_stream_give_the_same_steps(chunk):
    recording = ensure_uniform(read_recording(DATA / "mobgap" / "HA-001-Test11-Trial1.csv"))
    detector = Chapter6Detector()
    batch = detector.detect(recording)
    stream = detector.stream(recording.rate_hz)
    acc = recording.acc
    steps = []
    for i in range(0, len(acc), chunk):
        steps += stream.update(acc[i:i + chunk])
    streamed = StepEvents.from_steps(steps + stream.flush())
    assert len(batch) == 93
    for name in ("index", "a_max", "a_min", "duration"):
        np.testing.assert_array_equal(getattr(streamed, name), getattr(batch, name))
    # the stream's own clock: start + (index + 1) / rate less the lag; the batch reads the timestamps
    after, delay = detector.step_timing(recording.rate_hz)
    np.testing.assert_allclose(streamed.times, (batch.index + after) / recording.rate_hz - delay, atol=1e-9)


def test_the_tracker_built_from_its_settings_is_the_detector_given_explicitly():
    recording = read_recording(DATA / "ms-indoor" / "5dd3a32544333f00067aa5ab.csv")
    params = TrackerParams(min_swing=0.2, min_horizontal_range=0.1)
    assert params.chapter6_detector() == Chapter6Detector(min_swing=0.2, min_horizontal_range=0.1)
    implicit = track(recording, params, heading="magnetometer").steps
    explicit = track(recording, params, heading="magnetometer", detector=params.chapter6_detector()).steps
    default = track(recording, heading="magnetometer").steps
    assert implicit.equals(explicit) and len(implicit) > len(default) == 105
    assert "chapter6" in ORIGINS


def walk_with_a_pause(fs=20.0, walk_s=10.0, pause_s=30.0):
    """Steps, then standing still at the level of the last step's minimum (so that minimum waits for
    its rise the whole pause), then steps again; the compass turns 1° a sample all along."""
    t = np.arange(int((2 * walk_s + pause_s) * fs)) / fs
    walking = (t < walk_s) | (t >= walk_s + pause_s)
    phase = 2 * np.pi * 1.8 * np.where(t < walk_s, t, t - pause_s)
    az = np.where(walking, 9.81 + 2.0 * np.sin(phase), 0.0)
    last_minimum = az[t < walk_s][-int(fs):].min()
    az = np.where(walking, az, last_minimum)
    ax = np.where(walking, 1.0 * np.cos(phase), 0.0)
    acc = np.column_stack((ax, 0.0 * ax, az))
    return from_arrays(t, acc, meta={"rate_hz": fs}, heading=np.mod(t * fs, 360.0))


@pytest.mark.parametrize("chunk", [1, 5, 64])
def test_a_step_waiting_through_a_pause_keeps_its_time_and_heading_whatever_the_chunks(chunk):
    recording = walk_with_a_pause()
    whole = track(recording, heading="compass").steps
    tracker = make_tracker(recording, heading="compass")
    chunks = iter_chunks(columns_of(recording), [chunk] * 10 ** 5)
    chunked = steps_frame([*map(tracker.update_columns, chunks), tracker.flush_columns()])
    gaps = np.diff(whole["t"].to_numpy())
    assert gaps.max() > 25.0  # one step waited through the pause
    waited = int(np.argmax(gaps))
    assert whole["t"].iloc[waited] < 11.0 < 40.0 < whole["t"].iloc[waited + 1]  # the first walk's last step
    for name in STEP_COLUMNS:
        np.testing.assert_array_equal(chunked[name].to_numpy(), whole[name].to_numpy())
