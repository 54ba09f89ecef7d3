"""The gyroscope's yaw (pdr_lib.signal.yaw): the rate about up, integrated by either rule."""

import numpy as np
import pytest

from pdr_lib.signal.yaw import yaw_about_up_deg


def tilted_turn(n=501, fs=50.0, rate=0.2):
    """A device tilted 30° about x turning at ``rate`` rad/s counter-clockwise about the vertical."""
    tilt = np.deg2rad(30.0)
    up = np.tile([0.0, np.sin(tilt), np.cos(tilt)], (n, 1))
    return np.arange(n) / fs, up * rate, up, fs


def test_both_rules_turn_clockwise_for_a_negative_rate_about_up():
    t, gyro, up, fs = tilted_turn()
    trapezoid = yaw_about_up_deg(gyro, up, t, rule="trapezoid")
    rectangle = yaw_about_up_deg(gyro, up, rule="rectangle", fs=fs)
    assert trapezoid[0] == 0.0 and trapezoid[-1] == pytest.approx(-np.rad2deg(0.2 * 10.0))
    # The rectangle rule's sample k holds k + 1 rates: one sample of turning ahead of the trapezoid.
    np.testing.assert_allclose(rectangle - trapezoid, -np.rad2deg(0.2 / fs), atol=1e-9)


def test_a_rate_about_a_horizontal_axis_is_no_turn():
    t, _, up, fs = tilted_turn()
    sideways = np.tile([1.0, 0.0, 0.0], (len(t), 1))  # about x, perpendicular to up
    assert np.abs(yaw_about_up_deg(sideways, up, t)).max() == 0.0


def test_a_rule_without_its_time_base_is_refused():
    t, gyro, up, _ = tilted_turn()
    with pytest.raises(ValueError, match="sample times"):
        yaw_about_up_deg(gyro, up)
    with pytest.raises(ValueError, match="sample rate"):
        yaw_about_up_deg(gyro, up, t, rule="rectangle")
    with pytest.raises(ValueError, match="rule must be one of"):
        yaw_about_up_deg(gyro, up, t, rule="simpson")
