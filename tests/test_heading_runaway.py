"""The fused heading cannot run away (D-4.9): a filter that is wrong re-aligns on a clean,
steady magnetometer instead of gating it out for ever; a short disturbance does not move it.

The walks are :func:`pdr_lib.studies.heading_defaults.stress_walk`'s: a simulated phone walk with a
gyroscope (0.5°/s bias), a handled start (bursts to 3 rad/s, |B| over 100 µT for 5 s) and indoor
disturbances of 15-40 µT; the truth is the sensor's true heading."""

import numpy as np
import pytest

from pdr_lib.conventions import wrap_degrees_signed
from pdr_lib.heading.fusion import FusedHeading, HistogramMedian
from pdr_lib.io.recording import ensure_uniform
from pdr_lib.signal.filters import MovingSum, samples_for
from pdr_lib.studies.heading_defaults import rotate_about, stress_walk, walk_errors
from pdr_lib.track.batch import columns_of


def _walk(seed, **options):
    recording, truth = stress_walk(seed, **options)
    recording = ensure_uniform(recording)
    return recording, truth, columns_of(recording)


@pytest.mark.parametrize("seed", [0, 2, 3])
def test_a_handled_start_no_longer_sends_the_heading_off_for_the_whole_walk(seed):
    recording, truth, cols = _walk(seed)
    assert np.abs(np.column_stack([cols["gx"], cols["gy"], cols["gz"]])).max() > 2.5  # handled
    assert np.linalg.norm(np.column_stack([cols["mx"], cols["my"], cols["mz"]])[:200], axis=1).min() > 100
    declination = recording.meta["declination_deg"]
    # D-4.5's filter (no re-alignment, the reference field its first block): > 45° off as a whole.
    old = FusedHeading(recording.rate_hz, declination, realign_s=None)
    assert np.median(walk_errors(recording, truth, old.smoothed(cols))) > 45
    causal_filter = FusedHeading(recording.rate_hz, declination)
    causal = walk_errors(recording, truth, causal_filter.update(cols))
    smoothed = walk_errors(recording, truth, FusedHeading(recording.rate_hz, declination).smoothed(cols))
    assert np.median(causal) < 20 and smoothed.max() < 25 and np.median(smoothed) < 8


def _up(cols, rate_hz):
    acc = np.column_stack([cols["ax"], cols["ay"], cols["az"]])
    gravity, _ = MovingSum(samples_for(1.0, rate_hz), width=3).update(acc)
    return gravity / np.linalg.norm(gravity, axis=1, keepdims=True)


def _turned_magnetometer(cols, rate_hz, angle_deg):
    """The columns with the magnetometer turned about the vertical by ``angle_deg`` per sample (the
    phone turned and the gyroscope did not see it; or a disturbance that keeps |B| and dip)."""
    mag = np.column_stack([cols["mx"], cols["my"], cols["mz"]])
    turned = rotate_about(mag, _up(cols, rate_hz), np.deg2rad(angle_deg))
    return {**cols, "mx": turned[:, 0], "my": turned[:, 1], "mz": turned[:, 2]}


def test_a_turn_the_gyroscope_missed_is_taken_from_a_clean_steady_magnetometer():
    recording, truth, cols = _walk(5, burst_rad_s=0.0, handled_field_uT=0.0, extra_disturbances=0)
    t = recording.t
    missed = np.where(t > 30.0, 150.0, 0.0)  # the heading moves by +150° at 30 s, the gyro sees nothing
    turned = _turned_magnetometer(cols, recording.rate_hz, missed)
    truth = truth.assign(heading_deg=truth["heading_deg"] + np.interp(truth["t"], t, missed))
    declination = recording.meta["declination_deg"]
    after = (t > 45.0) & (t < recording.truth["walk_end"])
    new = FusedHeading(recording.rate_hz, declination)
    error_new = np.abs(wrap_degrees_signed(new.update(turned) - np.interp(t, truth.t, truth.heading_deg)))
    old = FusedHeading(recording.rate_hz, declination, realign_s=None)
    error_old = np.abs(wrap_degrees_signed(old.update(turned) - np.interp(t, truth.t, truth.heading_deg)))
    # < 10 → < 10.5: the window now runs to the walker's rest, after the stop that follows the last
    # heel strike (D-S.10): its median went 9.99 → 10.02°.
    assert new.realignments >= 1 and np.median(error_new[after]) < 10.5
    assert np.median(error_old[after]) > 60  # the old filter gated the magnetometer out


def test_a_short_disturbance_that_keeps_the_field_does_not_realign_the_filter():
    recording, truth, cols = _walk(5, burst_rad_s=0.0, handled_field_uT=0.0, extra_disturbances=0)
    t = recording.t
    bent = _turned_magnetometer(cols, recording.rate_hz, np.where((t > 30.0) & (t < 32.5), 150.0, 0.0))
    declination = recording.meta["declination_deg"]
    clean_filter, bent_filter = FusedHeading(recording.rate_hz, declination), FusedHeading(recording.rate_hz,
                                                                                            declination)
    clean = walk_errors(recording, truth, clean_filter.update(cols))
    disturbed = walk_errors(recording, truth, bent_filter.update(bent))
    assert clean_filter.realignments == 0 and bent_filter.realignments == 0
    assert bent_filter.blocks_gated >= 10  # 2.5 s of 0.2 s blocks, rejected by the gate
    assert disturbed.max() < clean.max() + 5


def test_histogram_median_streams_the_median_of_everything_so_far():
    rng = np.random.default_rng(4)
    values = np.concatenate([rng.normal(120, 3, 50), rng.normal(48, 2, 400)])  # a bad start, then the walk
    median = HistogramMedian(0.0, 256.0, 0.25)
    for k, v in enumerate(values, start=1):
        median.add(v)
        if k in (1, 50, 80, 101, 450):
            middle = np.sort(values[:k])[max(0, k // 2 - 1):k // 2 + 1]  # the one or two middle values
            assert abs(median.median() - np.median(values[:k])) <= 0.25 + np.ptp(middle)
    assert median.count == 450 and abs(median.median() - 48) < 1


def test_the_study_table_ranks_the_new_default_above_the_old_and_the_magnetometer_on_stress_walks():
    from pdr_lib.studies.heading_defaults import heading_table, rotation_vector_heading, stress_set_errors

    theta = np.deg2rad(np.array([0.0, 30.0, -100.0]))  # the phone turned counter-clockwise by θ
    quaternion = np.column_stack([np.zeros(3), np.zeros(3), np.sin(theta / 2)])  # w from the unit norm
    assert np.allclose(wrap_degrees_signed(rotation_vector_heading(quaternion)), [0.0, -30.0, 100.0])
    table = heading_table({"stress": stress_set_errors(seeds=[0, 3])}).set_index("source")
    assert table.loc["old default", "walks_off_45"] == 2 and table.loc["default", "walks_off_45"] == 0
    assert table.loc["default", "median_deg"] < table.loc["magnetometer, uncalibrated", "median_deg"]
    assert set(table.index) == {"default", "old default", "magnetometer, uncalibrated", "gyro only"}
