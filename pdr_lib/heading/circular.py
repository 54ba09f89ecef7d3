"""Angles on the circle (degrees, any convention that wraps at 360°): the circular mean, median,
moving average and unwrapping that the heading sources, the tracker and the scoring share.

A *circular* mean is the angle of the summed unit vectors (sin a, cos a), so 359° and 1° average
to 0° with no special case; the thesis's appendix P3 instead shifts each value against the
window's first by a ±180° test (:func:`thesis_angle_average`, kept as the faithful variant).
"""

from __future__ import annotations

import numpy as np

from pdr_lib.conventions import wrap_degrees, wrap_degrees_signed
from pdr_lib.signal.filters import MovingSum


def circular_mean_deg(angles_deg, axis=None):
    """The circular mean [deg, in (−180, 180]] of ``angles_deg`` (along ``axis``: None for all): the
    angle of the summed unit vectors. An empty set gives 0 (numpy's ``atan2(0, 0)``)."""
    radians = np.deg2rad(np.asarray(angles_deg, dtype=float))
    mean = np.rad2deg(np.arctan2(np.sin(radians).sum(axis=axis), np.cos(radians).sum(axis=axis)))
    return float(mean) if axis is None else mean


def circular_median_deg(angles_deg) -> float:
    """The angle minimising the summed absolute circular differences (searched on the data)."""
    a = np.asarray(angles_deg, dtype=float)
    cost = [np.abs(wrap_degrees_signed(a - c)).sum() for c in a]
    return float(a[int(np.argmin(cost))] % 360.0)


def unwrap_deg(angles_deg) -> np.ndarray:
    """``angles_deg`` with every jump of more than 180° between neighbours taken the short way round
    (a continuous angle, e.g. a heading that has turned 720° reads 720)."""
    return np.rad2deg(np.unwrap(np.deg2rad(np.asarray(angles_deg, dtype=float))))


class CircularMean:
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
    return CircularMean(n).update(heading_deg)


def thesis_angle_average(heading_deg, n: int) -> np.ndarray:
    """The appendix's moving average of angles (P3, faithful): each value in the last ``n`` is
    shifted by ±360° when it is over 180° from the window's first, then the plain mean is taken.

    It agrees with the circular mean while the window spans < 180°; when the values straddle the
    window's first ±180° (e.g. 0°, 170°, 350° — a fast turn or noise around south) they differ."""
    h = np.asarray(heading_deg, dtype=float)
    out = np.empty(len(h))
    for k in range(len(h)):
        window = h[max(0, k - n + 1):k + 1]
        first = window[0]
        shifted = window - 360.0 * (window - first > 180) + 360.0 * (window - first < -180)
        out[k] = shifted.mean()
    return wrap_degrees(out)
