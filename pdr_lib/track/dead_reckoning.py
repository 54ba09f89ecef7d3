"""Dead reckoning itself, one step at a time: the textbook loop the tracker vectorises.

Units and frames: lengths in m; headings in degrees clockwise from north (or from a map's y axis);
map x east (right), y north (up). After each step of length L at heading h the position moves by

    x += L · sin h        y += L · cos h

(thesis ch. 1 and appendix P5). :class:`pdr_lib.track.tracker.Tracker` does the same on whole chunks with
cumulative sums; :func:`step_by_step` is the plain loop, for reading and for checking it.

A recording whose truth is on a floor map whose axes are not east/north (``map_frame`` in the
sidecar) needs one rotation between the compass's north and the map's y axis;
:func:`map_rotation_from_first_leg` takes it from the first leg between two surveyed points — the
only use of the truth before the walk is scored.
"""

from __future__ import annotations

import math

import numpy as np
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


def map_rotation_from_first_leg(step_times, headings_deg, checkpoints) -> float:
    """Degrees to add to the headings so that the steps walked between checkpoints 1 and 2 point,
    on average (circular mean), from checkpoint 1 to checkpoint 2 on the map."""
    first, second = checkpoints[0], checkpoints[1]
    times, headings = np.asarray(step_times, float), np.asarray(headings_deg, float)
    inside = (times >= first["t"]) & (times <= second["t"])
    if not inside.any():
        raise ValueError("no step between the first two checkpoints: cannot align the map")
    bearing = math.degrees(math.atan2(second["x"] - first["x"], second["y"] - first["y"]))
    mean = math.degrees(np.angle(np.mean(np.exp(1j * np.radians(headings[inside])))))
    return (bearing - mean + 180.0) % 360.0 - 180.0
