"""Evaluating a heading source against surveyed positions or simulated truth (thesis ch. 4.5).

Units: s, m, degrees (headings clockwise from north); map x east, y north. A *segment* is the
straight line between two consecutive surveyed checkpoints; its true bearing is the direction from
the first to the second, its estimated bearing the circular mean of the source's heading over the
samples walked between them. Segments shorter than ``min_length_m`` are left out (a few steps say
more about sway than about heading).

When the map's axes are not east/north (``data/ms-indoor``: the floor plan's own axes), one
rotation per floor is unknown. :func:`floor_bearing_error` estimates it, as the constant bearing
error it causes, from the circular median of the errors of *other* recordings (leave-one-out), so a
recording is never scored with an angle learned from itself.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pdr_lib.conventions import heading_from_east_north, wrap_degrees_signed
from pdr_lib.heading.circular import circular_mean_deg, circular_median_deg


def segment_bearings(t, heading_deg, checkpoints, min_length_m: float = 4.0) -> pd.DataFrame:
    """One row per checkpoint segment ≥ ``min_length_m``: times, length, true and estimated bearing."""
    t = np.asarray(t, dtype=float)
    heading_deg = np.asarray(heading_deg, dtype=float)
    rows = []
    for a, b in zip(checkpoints[:-1], checkpoints[1:], strict=True):
        length = float(np.hypot(b["x"] - a["x"], b["y"] - a["y"]))
        inside = (t >= a["t"]) & (t <= b["t"])
        if length < min_length_m or inside.sum() < 2:
            continue
        rows.append({"t0": a["t"], "t1": b["t"], "length_m": length,
                     "true_deg": float(heading_from_east_north(b["x"] - a["x"], b["y"] - a["y"])),
                     "estimated_deg": circular_mean_deg(heading_deg[inside]) % 360.0})
    table = pd.DataFrame(rows, columns=["t0", "t1", "length_m", "true_deg", "estimated_deg"])
    table["error_deg"] = wrap_degrees_signed(table["estimated_deg"] - table["true_deg"])
    return table


def floor_bearing_error(tables: dict[str, pd.DataFrame], leave_out: str | None = None) -> float:
    """A heading source's constant bearing error on a floor [deg, estimated − true, in [0, 360)]: the
    circular median of the segment errors of every recording but ``leave_out``.

    It is the floor map's rotation with the opposite sign (the convention is
    :func:`pdr_lib.evaluation.walks.map_rotation`'s, which turns a track onto the map with a
    length-weighted mean over legs); here a median over segments, because it scores a heading source
    and one bad segment must not move the angle every other segment is judged with.
    """
    errors = np.concatenate([tab["error_deg"].to_numpy() for name, tab in tables.items()
                             if name != leave_out])
    return circular_median_deg(errors)


def bearing_errors(tables: dict[str, pd.DataFrame], map_rotation: bool = True) -> pd.DataFrame:
    """All segments of all recordings, ``abs_error_deg`` after removing the floor's constant bearing
    error estimated without the recording itself (:func:`floor_bearing_error`, in ``rotation_deg``;
    ``map_rotation`` False when the map is east/north)."""
    frames = []
    for name, table in tables.items():
        rotation = floor_bearing_error(tables, leave_out=name) if map_rotation else 0.0
        frame = table.copy()
        frame.insert(0, "recording", name)
        frame["rotation_deg"] = rotation
        frame["abs_error_deg"] = np.abs(wrap_degrees_signed(frame["error_deg"] - rotation))
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)


def sample_errors(t, heading_deg, truth_t, truth_heading_deg, between=None) -> np.ndarray:
    """|heading − true heading| [deg] per sample (simulated truth, interpolated on the unwrapped angle);
    ``between`` (t0, t1) keeps only those times."""
    t = np.asarray(t, dtype=float)
    unwrapped = np.rad2deg(np.unwrap(np.deg2rad(np.asarray(truth_heading_deg, dtype=float))))
    error = np.abs(wrap_degrees_signed(np.asarray(heading_deg) - np.interp(t, truth_t, unwrapped)))
    if between is not None:
        error = error[(t >= between[0]) & (t <= between[1])]
    return error


def within_walk_errors(segments: pd.DataFrame) -> np.ndarray:
    """|error| [deg] of each segment after removing its *own* walk's circular-median error — an
    oracle that knows every walk's constant offset; what is left varies from segment to segment.
    Walks with a single segment are left out (their oracle error is 0 by construction)."""
    out = []
    for _, walk in segments.groupby("recording"):
        if len(walk) > 1:
            offset = circular_median_deg(walk["error_deg"])
            out.append(np.abs(wrap_degrees_signed(walk["error_deg"].to_numpy() - offset)))
    return np.concatenate(out) if out else np.empty(0)
