"""Units, frames and angle conventions — stated once for the whole package.

Units (SI inside the library; degrees only at the edges: CSV ``heading``/``pitch``/``roll``,
command-line options and printed tables):
  time s · specific force m/s² · angular rate rad/s · magnetic field µT · length m.

Body frame (FLU): x forward, y left, z up. A still, upright sensor measures the specific force
``(0, 0, +g)`` — the accelerometer reads the reaction to gravity, pointing up.

Heading: degrees clockwise from north (0 = north, 90 = east), in [0, 360).

Map frame (ENU on the floor): x east, y north, metres. A step of length L at heading h moves the
walker by ``(L sin h, L cos h)`` — the thesis's ``x += L·sin``, ``y += L·cos`` (ch. 6.2).
"""

from __future__ import annotations

import numpy as np

#: Standard gravity [m/s²] (CGPM 1901), used to convert g to m/s².
STANDARD_GRAVITY = 9.80665


def wrap_degrees(angle_deg):
    """Wrap an angle in degrees into [0, 360)."""
    return np.mod(angle_deg, 360.0)


def wrap_degrees_signed(angle_deg):
    """Wrap an angle difference in degrees into [-180, 180)."""
    return (np.asarray(angle_deg) + 180.0) % 360.0 - 180.0


def step_displacement(length_m, heading_deg):
    """East and north displacement [m] of a step of ``length_m`` at ``heading_deg`` (cw from north)."""
    heading_rad = np.deg2rad(heading_deg)
    return length_m * np.sin(heading_rad), length_m * np.cos(heading_rad)


def heading_from_east_north(east, north):
    """Heading [deg, cw from north] of the horizontal vector (east, north)."""
    return wrap_degrees(np.rad2deg(np.arctan2(east, north)))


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


def rotation_body_to_map(heading_deg, pitch_deg=0.0, roll_deg=0.0):
    """Rotation matrix R with ``v_map = R @ v_body`` for map axes (east, north, up).

    The body (x forward, y left, z up) is first rolled about x (right side down positive), then
    pitched about y (nose up positive), then turned to ``heading_deg`` clockwise from north.
    """
    h, p, r = np.deg2rad([heading_deg, pitch_deg, roll_deg])
    # Level body with heading 0 faces north: forward = north, left = west, up = up.
    level = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    # Turning clockwise seen from above is a negative rotation about "up".
    turn = np.array([[np.cos(h), np.sin(h), 0.0], [-np.sin(h), np.cos(h), 0.0], [0.0, 0.0, 1.0]])
    # Nose up: rotation about the body's y (left) axis by -p brings forward toward up.
    pitch = np.array([[np.cos(p), 0.0, -np.sin(p)], [0.0, 1.0, 0.0], [np.sin(p), 0.0, np.cos(p)]])
    # Right side down: the left (y) axis rises toward up, the up axis leans to the right.
    roll = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(r), -np.sin(r)], [0.0, np.sin(r), np.cos(r)]])
    return turn @ level @ pitch @ roll
