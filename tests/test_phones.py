"""Phones: the band-peaks detector, the default chosen by measurement, and the phone/body frames.

Synthetic rotations check the conventions: the step count does not depend on the phone's pose, and
a phone held in front maps to the body frame so that the magnetometer heading is the walker's.
"""

import json

import numpy as np
import pytest
from conftest import shipped_recordings

from pdr_lib.cli.main import main
from pdr_lib.conventions import heading_from_magnetometer, rotation_body_to_map
from pdr_lib.evaluation.detectors import choose, group_spread
from pdr_lib.io.placement import PHONE_TO_BODY, phone_to_body, walking_axis_offset
from pdr_lib.io.recording import ensure_uniform, from_arrays, read_recording
from pdr_lib.paths import DATA
from pdr_lib.steps import METHODS, BandPeakDetector
from pdr_lib.steps.band_peaks import BandPeakBoutDetector, BandPeakShortBoutDetector
from pdr_lib.steps.selection import DEFAULTS, group_of, method_for


def synthetic_walk(fs=100.0, seconds=30.0, cadence_hz=1.8, seed=3):
    """Specific force of an upright walker [m/s², body frame]: a vertical bounce at the step
    frequency, a forward surge, a lateral sway at half of it, and sensor noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * fs)) / fs
    w = 2 * np.pi * cadence_hz * t
    acc = np.column_stack([1.0 * np.sin(w + 0.8), 0.6 * np.sin(w / 2), 9.80665 + 2.0 * np.sin(w)])
    return t, acc + rng.normal(0, 0.05, acc.shape)


def random_rotation(rng):
    q = rng.normal(size=4)
    a, b, c, d = q / np.linalg.norm(q)
    return np.array([[a*a + b*b - c*c - d*d, 2*(b*c - a*d), 2*(b*d + a*c)],
                     [2*(b*c + a*d), a*a - b*b + c*c - d*d, 2*(c*d - a*b)],
                     [2*(b*d - a*c), 2*(c*d + a*b), a*a - b*b - c*c + d*d]])


def test_band_peaks_counts_a_synthetic_walk_in_any_pose():
    t, acc = synthetic_walk()
    expected = int(30.0 * 1.8)  # 54 steps
    upright = len(BandPeakDetector().detect(from_arrays(t, acc, {"rate_hz": 100.0})))
    assert abs(upright - expected) <= 1
    rng = np.random.default_rng(11)
    for _ in range(5):  # the same walk with the phone in five random fixed poses
        rotated = acc @ random_rotation(rng).T
        n = len(BandPeakDetector().detect(from_arrays(t, rotated, {"rate_hz": 100.0})))
        assert n == upright


def test_band_peaks_counts_nothing_on_a_still_phone():
    rng = np.random.default_rng(5)
    still = np.array([0.3, 6.9, 6.9]) + rng.normal(0, 0.05, (6000, 3))  # tilted 45°, on a table
    recording = from_arrays(np.arange(6000) / 100.0, still, {"rate_hz": 100.0})
    assert len(BandPeakDetector().detect(recording)) == 0


@pytest.mark.parametrize("detector", [BandPeakDetector(), BandPeakBoutDetector(),
                                      BandPeakShortBoutDetector()],
                         ids=lambda d: d.name)
@pytest.mark.parametrize("path", [DATA / "oxford" / "user1_bag.csv",
                                  DATA / "mobgap" / "HA-001-Test11-Trial1.csv"], ids=lambda p: p.stem)
def test_band_peaks_batch_equals_stream_in_any_chunking(path, detector):
    from pdr_lib.studies.step_length import crop

    whole = ensure_uniform(read_recording(path))
    middle = float(whole.samples["t"].median())
    # one sample at a time on a minute from the middle (the whole file that way took 10-19 s a case)
    stretch = crop(whole, middle - 30.0, middle + 30.0)
    for rec, sizes in ((whole, (100, 4096)), (stretch, (1, 7))):
        batch = detector.detect(rec)
        assert len(batch) > 20  # walking in every stretch tested
        for size in sizes:
            stream = detector.stream(rec.rate_hz, vertical="auto")
            steps = []
            for i in range(0, len(rec.acc), size):
                steps += stream.update(rec.acc[i:i + size])
            steps += stream.flush()
            assert [s.index for s in steps] == batch.index.tolist(), size


def test_the_rule_picks_the_best_method_per_group_on_a_small_table():
    import pandas as pd
    table = pd.DataFrame({
        "group": ["phones", "phones", "waist", "waist", "waist"], "method": ["a", "b", "a", "b", "b"],
        "recording": ["r1", "r1", "r2", "r2", "r3"], "count_error_pct": [0.5, -1.0, 3.0, 1.2, -1.4],
        "f1": [1, 1, 1, 1, 1]})
    assert choose(group_spread(table)) == {"phones": "a", "waist": "b"}


def test_method_for_follows_the_placement():
    assert group_of(read_recording(DATA / "gaitmap" / "left_foot.csv")) == "feet"
    assert group_of(read_recording(DATA / "mobgap" / "HA-001-Test5-Trial1.csv")) == "waist"
    for name in ("user1_bag", "user2_hand", "user1_neckpouch"):
        assert group_of(read_recording(DATA / "oxford" / f"{name}.csv")) == "phones"
    assert group_of(read_recording(DATA / "ms-indoor" / "5dd3a32544333f00067aa5ab.csv")) == "phones"
    assert method_for(read_recording(DATA / "gaitmap" / "left_foot.csv")) == DEFAULTS["feet"]
    assert set(DEFAULTS.values()) <= set(METHODS)


def test_bouts_drop_a_short_burst_and_keep_a_walk():
    """Six steps, a 3 s pause, then a 30 s walk: bouts of 8 drop the six, keep the walk whole."""
    t, acc = synthetic_walk(seconds=30.0)
    fs = 100.0
    burst = acc[: int(6 / 1.8 * fs)]  # about six steps
    still = np.tile([0.0, 0.0, 9.80665], (int(3 * fs), 1))
    signal = np.vstack([still, burst, still, acc, still])
    rec = from_arrays(np.arange(len(signal)) / fs, signal, {"rate_hz": fs})
    plain, bouts = len(BandPeakDetector().detect(rec)), len(BandPeakBoutDetector().detect(rec))
    assert abs(plain - (6 + 54)) <= 2 and abs(bouts - 54) <= 1


def test_short_bouts_keep_short_walks_between_pauses_and_drop_a_pocketing_burst():
    """A hand-held walk that stops at surveyed points: runs of about six steps between 2 s pauses.
    Bouts of 8 count none of them; bouts of 4 (pdr track's phone default, D-5.8) count them all,
    and still drop a burst of two peaks (a phone put away)."""
    t, acc = synthetic_walk(seconds=30.0)
    fs = 100.0
    run = acc[: int(6 / 1.8 * fs)]  # about six steps
    pocket = acc[: int(2 / 1.8 * fs)]  # about two peaks
    pause = np.tile([0.0, 0.0, 9.80665], (int(2 * fs), 1))
    signal = np.vstack([pause, run, pause, run, pause, run, pause, pause, pocket, pause, pause])
    rec = from_arrays(np.arange(len(signal)) / fs, signal, {"rate_hz": fs})
    plain = len(BandPeakDetector().detect(rec))
    eight, four = len(BandPeakBoutDetector().detect(rec)), len(BandPeakShortBoutDetector().detect(rec))
    assert abs(plain - (18 + 2)) <= 3 and eight == 0 and abs(four - 18) <= 2


@pytest.mark.parametrize("path", shipped_recordings(), ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_pdr_steps_default_on_every_shipped_recording(path, capsys):
    assert main(["steps", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["method"] == method_for(read_recording(path)) and out["n_steps"] > 5
    truth = read_recording(path).truth.get("step_times")
    if truth and path.parent.name == "oxford":  # the whole file is counted there
        assert abs(out["n_steps"] - len(truth)) / len(truth) < 0.05


def test_phone_to_body_is_the_documented_proper_rotation():
    assert np.linalg.det(PHONE_TO_BODY) == pytest.approx(1.0)
    top, right, screen = np.eye(3)[1], np.eye(3)[0], np.eye(3)[2]
    assert phone_to_body(top[None])[0] == pytest.approx([1, 0, 0])  # the top edge points forward
    assert phone_to_body(right[None])[0] == pytest.approx([0, -1, 0])  # the right edge points right
    assert phone_to_body(screen[None])[0] == pytest.approx([0, 0, 1])
    v = np.random.default_rng(1).normal(size=(10, 3))
    assert phone_to_body(v) == pytest.approx(v @ PHONE_TO_BODY.T)
    assert np.array_equal(phone_to_body(v, "other"), v)


@pytest.mark.parametrize("heading", [0.0, 37.0, 90.0, 200.0, 315.0])
@pytest.mark.parametrize(("pitch", "roll"), [(0.0, 0.0), (30.0, -10.0), (-20.0, 15.0)])
def test_phone_in_front_gives_the_walkers_heading(heading, pitch, roll):
    """A walker facing ``heading`` holds the phone in front, tilted by pitch/roll; the phone's
    accelerometer and magnetometer (phone frame), mapped to the body frame, give that heading."""
    earth_field = np.array([0.0, 20.0, -44.0])  # µT in (east, north, up): mid-northern latitudes
    up_force = np.array([0.0, 0.0, 9.80665])  # specific force of a still sensor, pointing up
    body_to_map = rotation_body_to_map(heading, pitch, roll)
    body_to_phone = PHONE_TO_BODY.T
    acc_phone = body_to_phone @ body_to_map.T @ up_force
    mag_phone = body_to_phone @ body_to_map.T @ earth_field
    h = heading_from_magnetometer(phone_to_body(mag_phone[None]), phone_to_body(acc_phone[None]))[0]
    assert (h - heading + 180) % 360 - 180 == pytest.approx(0.0, abs=1e-6)


def test_walking_axis_offset_finds_a_known_offset_on_a_synthetic_walk():
    t, acc = synthetic_walk(seconds=40.0)
    yaw = np.radians(35.0)  # the sensor's x axis turned 35° to the left of the walking direction
    turn = np.array([[np.cos(yaw), np.sin(yaw), 0], [-np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    angles = walking_axis_offset(acc @ turn.T, 100.0)
    # 4 s windows of a surge (1 m/s²) and a sway at half its frequency (0.6 m/s²): ±7° per window
    assert len(angles) == 10 and np.all(np.abs(angles + 35.0) < 8.0) and abs(angles.mean() + 35.0) < 2.0
