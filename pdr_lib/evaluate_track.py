"""Evaluating a dead-reckoning track: checkpoint errors (thesis ch. 6.3) and distance errors.

Units: s, m; map x east, y north. A *track* is an array of rows ``t, x, y``: the start point, then
the position after each step (what :class:`~pdr_lib.tracker.TrackResult` and the faithful port give).
The estimate at a time ``t`` is the last track row at or before ``t`` — the position after the
steps completed so far, with no correction at the checkpoints (as in ch. 6.3).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

#: Thesis Table 6.3.1 (true) and Table 6.3.2 (DR estimate) [m]: point → (x, y).
THESIS_TRUE = {1: (49.09, 21.14), 2: (49.09, 46.51), 3: (71.85, 46.51), 4: (71.85, 17.98), 5: (49.09, 17.98)}
THESIS_DR = {1: (49.09, 21.14), 2: (50.51, 46.05), 3: (71.37, 49.76), 4: (70.01, 20.95), 5: (47.42, 16.92)}
#: Thesis Table 6.3.3: error of the estimate at points 2–5 [m].
THESIS_ERRORS = {2: 1.49, 3: 3.29, 4: 3.49, 5: 1.98}
#: The route's length as the thesis states it (ch. 6.3) [m].
THESIS_ROUTE_M = 99.41


def position_at(track, t) -> np.ndarray:
    """Estimated (x, y) at each time in ``t``: the last track row at or before it."""
    track = np.asarray(track, dtype=float)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    rows = np.searchsorted(track[:, 0], t, side="right") - 1
    return track[np.clip(rows, 0, len(track) - 1), 1:3]


def route_distances(points) -> np.ndarray:
    """Distance walked from the first point to each point along straight legs [m]."""
    points = np.asarray(points, dtype=float)
    legs = np.hypot(*np.diff(points, axis=0).T)
    return np.concatenate(([0.0], np.cumsum(legs)))


def checkpoint_errors(track, checkpoints, walked_m=None) -> pd.DataFrame:
    """One row per checkpoint: truth, estimate, error [m] and error as % of the distance walked.

    ``checkpoints`` is a list of ``{"t", "x", "y"}`` (the sidecar's ``truth.checkpoints``);
    ``walked_m`` the distance walked to each one (default: straight legs between checkpoints).
    """
    table = pd.DataFrame(checkpoints)[["t", "x", "y"]].rename(columns={"x": "true_x", "y": "true_y"})
    estimate = position_at(track, table["t"].to_numpy())
    table["est_x"], table["est_y"] = estimate[:, 0], estimate[:, 1]
    table["error_m"] = np.hypot(table["est_x"] - table["true_x"], table["est_y"] - table["true_y"])
    walked = route_distances(table[["true_x", "true_y"]]) if walked_m is None else np.asarray(walked_m)
    table["walked_m"] = walked
    with np.errstate(divide="ignore", invalid="ignore"):
        table["error_pct"] = np.where(walked > 0, 100.0 * table["error_m"] / walked, np.nan)
    table.insert(0, "point", np.arange(1, len(table) + 1))
    return table


def thesis_tables() -> pd.DataFrame:
    """Tables 6.3.1–6.3.3 of the thesis in one frame, the error recomputed from the coordinates."""
    rows = []
    walked = route_distances([THESIS_TRUE[p] for p in sorted(THESIS_TRUE)])
    for i, p in enumerate(sorted(THESIS_TRUE)):
        (tx, ty), (ex, ey) = THESIS_TRUE[p], THESIS_DR[p]
        rows.append({"point": p, "true_x": tx, "true_y": ty, "est_x": ex, "est_y": ey,
                     "error_m": float(np.hypot(ex - tx, ey - ty)), "walked_m": walked[i],
                     "printed_error_m": THESIS_ERRORS.get(p, 0.0)})
    return pd.DataFrame(rows)


def distance_error(estimated_m: float, true_m: float) -> dict:
    """Distance error in m and as % of the true distance."""
    error = float(estimated_m) - float(true_m)
    return {"estimated_m": float(estimated_m), "true_m": float(true_m), "error_m": error,
            "error_pct": 100.0 * error / float(true_m) if true_m else float("nan")}


def bout_distances(steps: pd.DataFrame, bouts) -> pd.DataFrame:
    """Per walking bout (``{start, end, length_m, step_times}``): steps and distance inside it."""
    rows = []
    times = steps["t"].to_numpy()
    lengths = steps["length_m"].to_numpy()
    for i, bout in enumerate(bouts):
        inside = (times >= bout["start"]) & (times <= bout["end"])
        row = {"bout": i + 1, "start": bout["start"], "end": bout["end"],
               "true_steps": len(bout.get("step_times", [])), "steps": int(inside.sum())}
        row.update(distance_error(lengths[inside].sum(), bout["length_m"]))
        rows.append(row)
    return pd.DataFrame(rows)


def percentile_of(value: float, sample) -> float:
    """Where ``value`` falls in ``sample``: the % of the sample at or below it."""
    sample = np.asarray(sample, dtype=float)
    return float(100.0 * np.mean(sample <= value))
