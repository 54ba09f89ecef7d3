"""Heading for the tracker (thesis ch. 4.1, 4.4 and 6.2): where the walker faces, per sample.

Units and conventions (:mod:`pdr_lib.conventions`): heading in degrees clockwise from north in
[0, 360); body frame x forward, y left, z up; magnetic field in µT; specific force in m/s².
Declination is east-positive: ``true = magnetic + declination`` (ch. 4.4).

Smoothing is a *circular* moving average — the mean of the unit vectors (sin h, cos h) over the
last ``window_s`` seconds, turned back into an angle — so 359° and 1° average to 0°, with no
special case. The thesis's appendix P3 instead unwraps each value against the window's first by a
±180° test; :mod:`pdr_lib.thesis` keeps that for the faithful port.

A heading source is anything with ``reset()`` and ``update(chunk) -> headings``, where ``chunk``
maps column names (``t``, ``ax``…, ``mx``…, ``heading``) to equal-length arrays and the result is
the true heading [deg] of each sample. Sources are streaming (bounded state) so the tracker can
run live; ``source.update(whole_recording_columns)`` is the batch form and gives the same values.
The chapter-4 corrections (tilt, hard/soft iron) can be added as further sources.

References: M. J. Caruso, "Applications of magnetic sensors for low cost compass systems",
IEEE PLANS 2000 (tilt compensation); NOAA NCEI geomagnetic models for declination.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Protocol

import numpy as np

from .conventions import wrap_degrees
from .filters import MovingSum, samples_for

#: The thesis's smoothing window: 8 samples at 20 Hz (appendix P2), as a duration.
THESIS_WINDOW_S = 0.40


class HeadingSource(Protocol):
    """Maps chunks of samples to the true heading [deg, cw from north] of each sample."""

    def reset(self) -> None: ...

    def update(self, chunk: Mapping[str, np.ndarray]) -> np.ndarray: ...


class _CircularMean:
    """Streaming circular moving average of angles in degrees over ``n`` samples."""

    def __init__(self, n: int):
        self._sum = MovingSum(n, width=2)

    def reset(self) -> None:
        self._sum.reset()

    def update(self, heading_deg) -> np.ndarray:
        radians = np.deg2rad(np.asarray(heading_deg, dtype=float))
        total, _ = self._sum.update(np.column_stack((np.sin(radians), np.cos(radians))))
        return wrap_degrees(np.rad2deg(np.arctan2(total[:, 0], total[:, 1])))


def circular_moving_average(heading_deg, n: int) -> np.ndarray:
    """Batch circular moving average over the last ``n`` samples (fewer at the start)."""
    return _CircularMean(n).update(heading_deg)


def apply_declination(magnetic_deg, declination_deg: float = 0.0) -> np.ndarray:
    """True heading from magnetic heading, declination east-positive (ch. 4.4)."""
    return wrap_degrees(np.asarray(magnetic_deg, dtype=float) + declination_deg)


def heading_from_magnetometer(mag, gravity) -> np.ndarray:
    """Tilt-compensated magnetic heading [deg] of the body's forward (x) axis.

    ``mag`` (N, 3) µT and ``gravity`` (N, 3) — the accelerometer's specific force averaged enough to
    leave only gravity, pointing up — both in the body frame. Horizontal east is ``m × up`` and north
    ``up × east``; the heading is the angle of the forward axis between them.
    """
    mag = np.atleast_2d(np.asarray(mag, dtype=float))
    up = np.atleast_2d(np.asarray(gravity, dtype=float))
    up = up / np.linalg.norm(up, axis=1, keepdims=True)
    east = np.cross(mag, up)
    north = np.cross(up, east)
    return wrap_degrees(np.rad2deg(np.arctan2(east[:, 0], north[:, 0])))


class CompassHeading:
    """The compass's ``heading`` column, circular-averaged over ``window_s``, declination added."""

    def __init__(self, rate_hz: float, window_s: float = THESIS_WINDOW_S, declination_deg: float = 0.0):
        self.declination_deg = float(declination_deg)
        self._mean = _CircularMean(samples_for(window_s, rate_hz))

    def reset(self) -> None:
        self._mean.reset()

    def update(self, chunk: Mapping[str, np.ndarray]) -> np.ndarray:
        return apply_declination(self._mean.update(chunk["heading"]), self.declination_deg)


class MagnetometerHeading:
    """Heading from ``mx, my, mz`` tilt-compensated with gravity from ``ax, ay, az``.

    Gravity is the accelerometer averaged over ``gravity_window_s`` (walking accelerations average
    out over a second or so); the heading is then circular-averaged over ``window_s``.
    """

    def __init__(self, rate_hz: float, window_s: float = THESIS_WINDOW_S, gravity_window_s: float = 1.0,
                 declination_deg: float = 0.0):
        self.declination_deg = float(declination_deg)
        self._gravity = MovingSum(samples_for(gravity_window_s, rate_hz), width=3)
        self._mean = _CircularMean(samples_for(window_s, rate_hz))

    def reset(self) -> None:
        self._gravity.reset()
        self._mean.reset()

    def update(self, chunk: Mapping[str, np.ndarray]) -> np.ndarray:
        acc = np.column_stack((chunk["ax"], chunk["ay"], chunk["az"]))
        mag = np.column_stack((chunk["mx"], chunk["my"], chunk["mz"]))
        gravity, _ = self._gravity.update(acc)  # a sum points the same way as the mean
        magnetic = heading_from_magnetometer(mag, gravity)
        return apply_declination(self._mean.update(magnetic), self.declination_deg)


def source_for(columns, rate_hz: float, declination_deg: float = 0.0, prefer: str = "compass",
               window_s: float = THESIS_WINDOW_S) -> HeadingSource:
    """The default source for a recording's columns: the compass column, else the magnetometer."""
    columns = set(columns)
    has_compass = "heading" in columns
    has_mag = {"mx", "my", "mz"} <= columns
    if prefer not in ("compass", "magnetometer"):
        raise ValueError(f"heading source must be 'compass' or 'magnetometer', got {prefer!r}")
    if has_compass and (prefer == "compass" or not has_mag):
        return CompassHeading(rate_hz, window_s, declination_deg)
    if has_mag:
        return MagnetometerHeading(rate_hz, window_s, declination_deg=declination_deg)
    raise ValueError("no heading: the recording has neither a 'heading' column nor 'mx, my, mz'")
