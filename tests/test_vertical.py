"""Gravity estimation and projection: tilted sensors give the vertical acceleration of an upright one."""

import numpy as np
import pytest

from pdr_lib.conventions import STANDARD_GRAVITY, rotation_body_to_map
from pdr_lib.steps.vertical import VerticalStream, is_upright, tilt_deg, vertical_acceleration


def walking_specific_force(fs=100.0, seconds=30.0, cadence_hz=1.8, amplitude=2.0):
    """Specific force of an upright sensor bobbing at the step frequency (body frame, z up)."""
    t = np.arange(int(seconds * fs)) / fs
    vertical = amplitude * np.sin(2 * np.pi * cadence_hz * t)
    forward = 0.8 * np.sin(2 * np.pi * cadence_hz * t + 1.0)
    acc = np.column_stack([forward, np.zeros_like(t), STANDARD_GRAVITY + vertical])
    return t, acc, vertical


@pytest.mark.parametrize("pitch, roll", [(0, 0), (30, 0), (0, -50), (70, 40), (150, 20)])
def test_projection_recovers_vertical_in_any_orientation(pitch, roll):
    t, acc, vertical = walking_specific_force()
    # A sensor rotated by R reads R^T times the upright reading.
    rotation = rotation_body_to_map(0.0, pitch, roll)
    tilted = acc @ rotation
    v = vertical_acceleration(tilted, 100.0, "auto")
    settled = t > 10
    assert np.max(np.abs(v[settled] - vertical[settled])) < 0.25
    assert tilt_deg(tilted) == pytest.approx(np.degrees(np.arccos(rotation[2, 2])), abs=1.0)


def test_z_mode_is_wrong_when_tilted_and_right_when_upright():
    t, acc, vertical = walking_specific_force()
    settled = t > 10
    upright = vertical_acceleration(acc, 100.0, "z")
    assert np.max(np.abs(upright[settled] - vertical[settled])) < 0.1
    tilted = acc @ rotation_body_to_map(0.0, 60.0, 0.0)
    wrong = vertical_acceleration(tilted, 100.0, "z")
    assert np.std(wrong[settled]) < 0.7 * np.std(vertical[settled])  # cos 60° shrinks it by half
    assert is_upright(acc) and not is_upright(tilted)


@pytest.mark.parametrize("chunk", [1, 7, 100])
def test_stream_equals_batch(chunk):
    _, acc, _ = walking_specific_force(seconds=10)
    stream = VerticalStream(100.0)
    got = np.concatenate([stream.update(acc[i:i + chunk]) for i in range(0, len(acc), chunk)])
    assert np.allclose(got, vertical_acceleration(acc, 100.0), atol=1e-9)


def test_a_zero_first_row_gives_no_nan():
    _, acc, _ = walking_specific_force(seconds=5)
    acc[0] = 0.0
    assert np.isfinite(vertical_acceleration(acc, 100.0)).all()


def test_bad_mode_and_shape_are_refused():
    with pytest.raises(ValueError, match="vertical mode"):
        VerticalStream(100.0, "x")
    with pytest.raises(ValueError, match="shape"):
        VerticalStream(100.0).update(np.zeros((5, 2)))


def test_gravity_estimate_of_is_what_the_vertical_is_projected_on():
    """The public gravity estimate: the vertical is a · ĝ/|ĝ| − |ĝ| of exactly it; it starts at the
    running mean (a jolted first sample is not carried) and settles on gravity."""
    from pdr_lib.simulate import simulate_walk
    from pdr_lib.steps.vertical import gravity_estimate_of, vertical_acceleration, warm_up_samples

    walk = simulate_walk(seed=3, rate_hz=50.0).recording
    gravity = gravity_estimate_of(walk.acc, walk.rate_hz)
    norm = np.linalg.norm(gravity, axis=1)
    projected = np.einsum("ij,ij->i", walk.acc, gravity) / norm - norm
    np.testing.assert_allclose(projected, vertical_acceleration(walk.acc, walk.rate_hz), atol=1e-12)
    head = warm_up_samples(walk.rate_hz)
    np.testing.assert_allclose(gravity[head - 1], walk.acc[:head].mean(axis=0), rtol=1e-12)
    assert abs(np.median(norm[walk.t > 10]) - 9.80665) < 0.05
