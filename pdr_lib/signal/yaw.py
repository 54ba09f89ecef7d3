"""The gyroscope's yaw: the angular rate about "up" integrated into a heading change.

A gyroscope measures the angular rate [rad/s] about the device's own axes. Projected on the unit
vector ``up`` (gravity's direction in the device frame, one per sample, from the accelerometer
low-passed by the caller) it is the rate of turning about the vertical, whatever the device's tilt.
Integrated, it is the heading change since the first sample, up to the gyroscope's bias drift.

Sign: heading is clockwise from north, and clockwise seen from above is a *negative* rate about up
(right-handed axes), so the heading change is minus the integrated rate.

Two integration rules (the walks' cross-check of the compass uses the first, the step-length
measurements the second):

* ``"trapezoid"`` over the sample times ``t`` (uneven intervals allowed), 0 at the first sample;
* ``"rectangle"`` at a constant rate ``fs``: sample k holds the sum of rates 0..k divided by fs.

Pure numpy: nothing here knows what a recording is. Units: s, rad/s in, degrees out.
"""

from __future__ import annotations

import numpy as np

#: The integration rules of :func:`yaw_about_up_deg`.
YAW_RULES = ("trapezoid", "rectangle")


def yaw_about_up_deg(gyro, up, t=None, rule: str = "trapezoid", fs: float | None = None) -> np.ndarray:
    """Heading change [deg, cumulative, clockwise positive] at every sample from the angular rate
    ``gyro`` (N × 3, rad/s) about ``up`` (N × 3 unit vectors, gravity's direction per sample).

    ``rule="trapezoid"`` integrates over the sample times ``t`` [s] (0 at the first sample);
    ``rule="rectangle"`` sums the rates and divides by the constant rate ``fs`` [Hz] (the first
    sample already holds its own rate / fs).
    """
    if rule not in YAW_RULES:
        raise ValueError(f"rule must be one of {YAW_RULES}, got {rule!r}")
    rate_up = np.sum(np.asarray(gyro, dtype=float) * np.asarray(up, dtype=float), axis=1)  # rad/s about up
    if rule == "trapezoid":
        if t is None:
            raise ValueError("the trapezoid rule needs the sample times t")
        t = np.asarray(t, dtype=float)
        turned = np.concatenate(([0.0], np.cumsum(0.5 * (rate_up[1:] + rate_up[:-1]) * np.diff(t))))
    else:
        if fs is None or not fs > 0:
            raise ValueError(f"the rectangle rule needs a positive sample rate fs, got {fs!r}")
        turned = np.cumsum(rate_up) / fs
    return -np.rad2deg(turned)  # counter-clockwise about up is a heading decrease
