"""Frames and angles, checked with synthetic rotations (the conventions of pdr_lib.conventions)."""

import numpy as np
import pytest

from pdr_lib.conventions import (
    heading_from_east_north,
    rotation_body_to_map,
    step_displacement,
    wrap_degrees,
    wrap_degrees_signed,
)

EAST, NORTH, UP = np.eye(3)
FORWARD, LEFT, BODY_UP = np.eye(3)


@pytest.mark.parametrize("heading, forward_on_map", [
    (0, NORTH), (90, EAST), (180, -NORTH), (270, -EAST)])
def test_heading_is_clockwise_from_north(heading, forward_on_map):
    rotation = rotation_body_to_map(heading)
    assert np.allclose(rotation @ FORWARD, forward_on_map, atol=1e-12)
    assert np.allclose(rotation @ BODY_UP, UP, atol=1e-12)
    # left of a walker facing north is west
    if heading == 0:
        assert np.allclose(rotation @ LEFT, -EAST, atol=1e-12)


def test_still_upright_sensor_reads_plus_g_on_z():
    # specific force = R^T (a - g_vec); standing still: a = 0, g_vec = (0, 0, -9.81) on the map
    for heading in (0, 37, 200):
        rotation = rotation_body_to_map(heading)
        specific_force = rotation.T @ np.array([0, 0, 9.81])
        assert np.allclose(specific_force, [0, 0, 9.81])


def test_pitch_nose_up_and_roll_right_side_down():
    pitched = rotation_body_to_map(0, pitch_deg=30)
    assert (pitched @ FORWARD)[2] == pytest.approx(np.sin(np.deg2rad(30)))
    rolled = rotation_body_to_map(0, roll_deg=20)
    assert (rolled @ LEFT)[2] == pytest.approx(np.sin(np.deg2rad(20)))  # left side rises
    # a still sensor pitched nose-up sees gravity's reaction partly along -x
    specific_force = pitched.T @ np.array([0, 0, 9.81])
    assert specific_force[0] == pytest.approx(9.81 * np.sin(np.deg2rad(30)))
    for rotation in (pitched, rolled, rotation_body_to_map(123, 10, -7)):
        assert np.allclose(rotation @ rotation.T, np.eye(3)) and np.linalg.det(rotation) == pytest.approx(1)


def test_step_displacement_matches_thesis_x_sin_y_cos():
    east, north = step_displacement(0.7, 90.0)
    assert east == pytest.approx(0.7) and north == pytest.approx(0.0, abs=1e-12)
    east, north = step_displacement(1.0, 225.0)
    assert east == pytest.approx(-np.sqrt(0.5)) and north == pytest.approx(-np.sqrt(0.5))
    assert heading_from_east_north(east, north) == pytest.approx(225.0)


def test_wrapping():
    assert wrap_degrees(-10) == pytest.approx(350)
    assert wrap_degrees_signed(350) == pytest.approx(-10)
    assert wrap_degrees_signed(180) == pytest.approx(-180)
