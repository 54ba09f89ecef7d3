"""Dead reckoning itself, one step at a time: the textbook loop the tracker vectorises.

Units and frames: lengths in m; headings in degrees clockwise from north (or from a map's y axis);
map x east (right), y north (up). After each step of length L at heading h the position moves by

    x += L · sin h        y += L · cos h

(thesis ch. 1 and appendix P5). :class:`pdr_lib.track.tracker.Tracker` does the same on whole chunks with
cumulative sums; :func:`step_by_step` is the plain loop, for reading and for checking it.

A recording whose truth is on a floor map whose axes are not east/north (``map_frame`` in the
sidecar) needs one rotation between the compass's north and the map's y axis, added to every heading
before the loop (``heading_offset_deg``); it is measured against the truth, so it belongs to the
evaluation: :func:`pdr_lib.evaluation.walks.map_rotation` (its docstring states the convention).
"""

from __future__ import annotations

import math

import pandas as pd


def step_by_step(lengths_m, headings_deg, start=(0.0, 0.0)) -> pd.DataFrame:
    """The position after each step, by the loop ``x += L·sin h, y += L·cos h`` (one row per step)."""
    x, y = float(start[0]), float(start[1])
    rows = []
    for length, heading in zip(lengths_m, headings_deg, strict=True):
        h = math.radians(heading)
        x += length * math.sin(h)  # east component of the step
        y += length * math.cos(h)  # north component
        rows.append({"length_m": float(length), "heading_deg": float(heading), "x": x, "y": y})
    return pd.DataFrame(rows, columns=["length_m", "heading_deg", "x", "y"])
