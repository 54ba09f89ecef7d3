"""Tilt compensation (thesis ch. 4.2): the horizontal field and the magnetic heading of the body's
forward axis from a magnetometer and the gravity the accelerometer senses.

Body frame x forward, y left, z up; field in µT; ``gravity``/``up`` the specific force averaged
enough to leave only gravity (it points up). Three equal forms, pinned by ``tests/test_heading.py``:
:func:`tilt_printed` is the thesis's weights ``w = ā/|ā|``, ``Hz = w·m̄``, ``Hy = wy·Z̄ − wz·Ȳ``,
``Hx = X̄ − wx·Hz`` exactly; :func:`pdr_lib.conventions.heading_from_magnetometer` the vector form
(east = m × up; a frame convention, kept in :mod:`pdr_lib.conventions` so the importers below
``heading/`` can use it); :func:`heading_from_pitch_roll` the rotation form (pitch and roll from the
accelerometer, then the field levelled). With ``ā`` the specific force (up, as every accelerometer
reads it) the printed azimuth ``atan2(Hy, Hx)`` is the heading mirrored (−h): the printed weights
are exact at any tilt, the printed azimuth's sign is not; ``atan2(−Hy, Hx)`` is the heading
(docs/deviations/ch4.md D-4.2).

Reference: M. J. Caruso, "Applications of magnetic sensors for low cost compass systems", IEEE
PLANS 2000.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from pdr_lib.conventions import wrap_degrees


def chunk_columns(chunk: Mapping[str, np.ndarray], names) -> np.ndarray:
    """(N, len(names)) array of the named columns of a chunk (a mapping of equal-length arrays)."""
    return np.column_stack([np.asarray(chunk[name], dtype=float) for name in names])


def tilt_printed(mag_mean, acc_mean):
    """Ch. 4.2 exactly as printed: weights ``w = ā/|ā|``, ``Hz = wx·X̄ + wy·Ȳ + wz·Z̄``,
    ``Hy = wy·Z̄ − wz·Ȳ``, ``Hx = X̄ − wx·Hz``. Returns (Hx, Hy, Hz), arrays of µT."""
    m = np.atleast_2d(np.asarray(mag_mean, dtype=float))
    a = np.atleast_2d(np.asarray(acc_mean, dtype=float))
    w = a / np.linalg.norm(a, axis=1, keepdims=True)
    hz = np.sum(w * m, axis=1)
    hy = w[:, 1] * m[:, 2] - w[:, 2] * m[:, 1]
    hx = m[:, 0] - w[:, 0] * hz
    return hx, hy, hz


def azimuth_printed(hx, hy) -> np.ndarray:
    """Ch. 4.3's azimuth ``atan2(Hy, Hx)`` in degrees [0, 360) — with ā pointing up, this is −heading."""
    return wrap_degrees(np.rad2deg(np.arctan2(hy, hx)))


def heading_from_pitch_roll(mag, acc) -> np.ndarray:
    """Rotation form of tilt compensation: pitch θ and roll φ from the accelerometer (FLU, specific
    force up), the field levelled by them, heading = atan2(left, forward) of the level field [deg]."""
    m = np.atleast_2d(np.asarray(mag, dtype=float))
    a = np.atleast_2d(np.asarray(acc, dtype=float))
    pitch = np.arctan2(a[:, 0], np.hypot(a[:, 1], a[:, 2]))  # nose up positive
    roll = np.arctan2(a[:, 1], a[:, 2])  # right side down positive
    left = np.cos(roll) * m[:, 1] - np.sin(roll) * m[:, 2]
    up_r = np.sin(roll) * m[:, 1] + np.cos(roll) * m[:, 2]
    forward = np.cos(pitch) * m[:, 0] - np.sin(pitch) * up_r
    return wrap_degrees(np.rad2deg(np.arctan2(left, forward)))


def horizontal_components(mag, up) -> np.ndarray:
    """(N, 2) horizontal field along the body's forward axis and 90° to its left, ``(Hx, −Hy)`` of
    4.2 with ``w`` = up; the magnetic heading is ``atan2(left, forward)`` (:func:`magcal.heading_of`)."""
    hx, hy, _ = tilt_printed(mag, up)
    return np.column_stack((hx, -hy))


def dip_deg(mag, up) -> np.ndarray:
    """Inclination of the measured field below the horizontal [deg], from the body-frame up vector."""
    m = np.atleast_2d(np.asarray(mag, dtype=float))
    u = np.atleast_2d(np.asarray(up, dtype=float))
    u = u / np.linalg.norm(u, axis=1, keepdims=True)
    return np.rad2deg(np.arcsin(np.clip(-np.sum(m * u, axis=1) / np.linalg.norm(m, axis=1), -1, 1)))
