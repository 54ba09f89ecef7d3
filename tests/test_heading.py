"""Heading sources (thesis ch. 4.1, 4.4, 6.2): circular smoothing, declination, tilt-compensated
heading from the magnetometer, checked with synthetic rotations (pdr_lib.conventions)."""

import numpy as np
import pytest

from pdr_lib.conventions import (
    STANDARD_GRAVITY,
    heading_from_magnetometer,
    rotation_body_to_map,
    wrap_degrees_signed,
)
from pdr_lib.heading.circular import circular_moving_average
from pdr_lib.heading.sources import CompassHeading, MagnetometerHeading, apply_declination, source_for
from pdr_lib.signal.filters import MovingSum, samples_for

#: A field pointing north and down (mid-latitude, µT), in map axes east, north, up.
FIELD_MAP = np.array([0.0, 20.0, -40.0])


def test_circular_mean_across_north_is_north_not_south():
    smoothed = circular_moving_average([359.0, 1.0, 359.0, 1.0], 4)
    assert abs(wrap_degrees_signed(smoothed[-1])) < 1e-9
    assert np.mean([359.0, 1.0]) == 180.0  # what a plain average would say


def test_circular_mean_of_a_constant_turn_lags_by_half_the_window():
    heading = (np.arange(200) * 3.0) % 360.0
    smoothed = circular_moving_average(heading, 8)
    lag = wrap_degrees_signed(heading[10:] - smoothed[10:])
    assert np.allclose(lag, 3.0 * 3.5)


def test_moving_sum_streaming_is_bitwise_batch():
    values = np.random.default_rng(1).normal(size=(500, 2))
    batch, count = MovingSum(8, 2).update(values)
    streaming = MovingSum(8, 2)
    parts = [streaming.update(values[i:i + k]) for i, k in zip(range(0, 500, 13), [13] * 40, strict=False)]
    assert np.array_equal(np.concatenate([p[0] for p in parts]), batch)
    assert count[:9].tolist() == [1, 2, 3, 4, 5, 6, 7, 8, 8]
    assert np.allclose(batch[10], values[3:11].sum(axis=0))


def test_window_in_seconds():
    assert samples_for(0.4, 20.0) == 8 and samples_for(0.4, 100.0) == 40
    assert samples_for(0.0, 20.0, minimum=0) == 0


def test_declination_is_east_positive_and_wraps():
    assert apply_declination([350.0, 10.0], 15.0).tolist() == pytest.approx([5.0, 25.0])
    assert apply_declination(10.0, -13.1) == pytest.approx(356.9)


@pytest.mark.parametrize("pitch, roll", [(0, 0), (20, 0), (0, -25), (15, 30), (-30, 10)])
def test_magnetometer_heading_is_tilt_compensated(pitch, roll):
    headings = np.arange(0.0, 360.0, 15.0)
    mags, gravities = [], []
    for h in headings:
        R = rotation_body_to_map(h, pitch, roll)
        mags.append(R.T @ FIELD_MAP)
        gravities.append(R.T @ np.array([0.0, 0.0, STANDARD_GRAVITY]))
    estimated = heading_from_magnetometer(np.array(mags), np.array(gravities))
    assert np.allclose(wrap_degrees_signed(estimated - headings), 0.0, atol=1e-9)


def test_uncompensated_heading_would_be_wrong_when_tilted():
    R = rotation_body_to_map(45.0, 30.0, 0.0)
    level_only = heading_from_magnetometer(R.T @ FIELD_MAP, [0.0, 0.0, 1.0])  # pretend level
    assert abs(wrap_degrees_signed(level_only[0] - 45.0)) > 5.0


def _columns(headings, pitch=10.0, roll=-5.0):
    mags = np.array([rotation_body_to_map(h, pitch, roll).T @ FIELD_MAP for h in headings])
    gravity = np.array([rotation_body_to_map(h, pitch, roll).T @ [0, 0, STANDARD_GRAVITY] for h in headings])
    return {"t": np.arange(len(headings)) / 20.0,
            "ax": gravity[:, 0], "ay": gravity[:, 1], "az": gravity[:, 2],
            "mx": mags[:, 0], "my": mags[:, 1], "mz": mags[:, 2], "heading": np.asarray(headings) % 360.0}


def test_magnetometer_source_with_declination_streams_like_batch():
    headings = 350.0 + np.arange(120) * 0.2
    columns = _columns(headings)
    batch = MagnetometerHeading(20.0, declination_deg=5.0).update(columns)
    assert np.allclose(wrap_degrees_signed(batch[40:] - (headings[40:] - 0.7 + 5.0)), 0.0, atol=1e-6)
    source = MagnetometerHeading(20.0, declination_deg=5.0)
    parts = [source.update({k: v[i:i + 17] for k, v in columns.items()}) for i in range(0, 120, 17)]
    assert np.array_equal(np.concatenate(parts), batch)


def test_compass_source_and_reset():
    columns = _columns(np.full(30, 359.5))
    source = CompassHeading(20.0, declination_deg=1.0)
    first = source.update(columns)
    source.reset()
    assert np.array_equal(source.update(columns), first)
    assert np.allclose(first, 0.5)


def test_source_choice():
    assert isinstance(source_for(["t", "heading", "mx", "my", "mz"], 20.0), CompassHeading)
    assert isinstance(source_for(["t", "heading", "mx", "my", "mz"], 20.0, prefer="magnetometer"),
                      MagnetometerHeading)
    assert isinstance(source_for(["t", "mx", "my", "mz"], 20.0), MagnetometerHeading)
    with pytest.raises(ValueError, match="no heading"):
        source_for(["t", "ax"], 20.0)


def test_simulated_compass_formula_agrees_with_the_library_heading():
    """The simulator's HMR3300 levels the field with pitch/roll; pdr_lib.heading.sources with a gravity
    vector. Two formulations of one tilt compensation: on random tilts they must agree."""
    from pdr_lib.conventions import heading_from_magnetometer
    from pdr_lib.simulate.sensors import tilt_compensated_heading, tilt_from_specific_force

    rng = np.random.default_rng(7)
    field_map = np.array([0.0, 26.5, -37.2])  # east, north, up [µT]: a northern-hemisphere field
    for _ in range(50):
        heading, pitch, roll = rng.uniform(0, 360), rng.uniform(-40, 40), rng.uniform(-40, 40)
        rotation = rotation_body_to_map(heading, pitch, roll)
        mag = (rotation.T @ field_map)[None, :]
        gravity = (rotation.T @ np.array([0.0, 0.0, 9.81]))[None, :]
        p, r = tilt_from_specific_force(gravity)
        simulated = tilt_compensated_heading(mag, p, r)[0]
        library = heading_from_magnetometer(mag, gravity)[0]
        assert abs((simulated - library + 180) % 360 - 180) < 1e-9
        assert abs((library - heading + 180) % 360 - 180) < 1e-9
