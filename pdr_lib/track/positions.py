"""Where a track is at a time: the position after the steps completed so far.

A *track* is an array of rows ``t, x, y`` [s, m; map x east, y north]: the start point, then the
position after each step (what the tracker, the faithful port and the fix filter give).
"""

from __future__ import annotations

import numpy as np


def position_at(track, t) -> np.ndarray:
    """Estimated (x, y) at each time in ``t``: the last track row at or before it."""
    track = np.asarray(track, dtype=float)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    rows = np.searchsorted(track[:, 0], t, side="right") - 1
    return track[np.clip(rows, 0, len(track) - 1), 1:3]
