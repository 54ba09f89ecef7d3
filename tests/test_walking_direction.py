"""The signed walking direction from the acceleration (placement.walking_direction_offset): a
simulated straight walk with the sensor turned by known angles about the vertical."""

import numpy as np
import pytest

from pdr_lib.io.placement import walking_direction_offset
from pdr_lib.simulate import simulate_walk


def _turned(acc, left_deg):
    """The specific force seen by a sensor whose x axis is turned ``left_deg`` counter-clockwise
    (seen from above) from the body's forward axis: v_sensor = R_zᵀ v_body."""
    yaw = np.radians(left_deg)
    rz = np.array([[np.cos(yaw), -np.sin(yaw), 0.0], [np.sin(yaw), np.cos(yaw), 0.0], [0.0, 0.0, 1.0]])
    return acc @ rz


@pytest.mark.parametrize("seed", [1, 2])
@pytest.mark.parametrize("left_deg", [0.0, 30.0, -30.0, 120.0, 180.0])
def test_a_sensor_turned_off_the_walking_direction_is_measured_with_its_sign(seed, left_deg):
    walk = simulate_walk(route="straight", length_m=30.0, rate_hz=50.0, seed=seed)
    recording = walk.recording
    t = recording.t
    walking = (t > recording.truth["walk_start"] + 1.0) & (t < recording.truth["walk_end"] - 1.0)
    offset = walking_direction_offset(_turned(recording.acc[walking], left_deg), recording.rate_hz)
    # The walking direction is left_deg to the sensor's right: the offset is −left_deg (±180° folded).
    assert abs((offset + left_deg + 180.0) % 360.0 - 180.0) < 3.0


def test_too_short_a_stretch_is_nan():
    walk = simulate_walk(route="straight", length_m=10.0, rate_hz=50.0, seed=1)
    assert np.isnan(walking_direction_offset(walk.recording.acc[:60], 50.0))
