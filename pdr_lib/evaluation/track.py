"""Evaluating a dead-reckoning track: checkpoint errors (thesis ch. 6.3) and distance errors.

Units: s, m; map x east, y north. A *track* is an array of rows ``t, x, y``: the start point, then
the position after each step (what :class:`~pdr_lib.track.events.TrackResult` and the faithful port give).
The estimate at a time ``t`` is the last track row at or before ``t`` — the position after the
steps completed so far, with no correction at the checkpoints (as in ch. 6.3).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pdr_lib.track.positions import position_at

#: Thesis Table 6.3.1 (true) and Table 6.3.2 (DR estimate) [m]: point → (x, y).
THESIS_TRUE = {1: (49.09, 21.14), 2: (49.09, 46.51), 3: (71.85, 46.51), 4: (71.85, 17.98), 5: (49.09, 17.98)}
THESIS_DR = {1: (49.09, 21.14), 2: (50.51, 46.05), 3: (71.37, 49.76), 4: (70.01, 20.95), 5: (47.42, 16.92)}
#: Thesis Table 6.3.3: error of the estimate at points 2–5 [m].
THESIS_ERRORS = {2: 1.49, 3: 3.29, 4: 3.49, 5: 1.98}
#: The route's length as the thesis states it (ch. 6.3) [m].
THESIS_ROUTE_M = 99.41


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


# --- the thesis route, simulated (ch. 6.3) and its Monte Carlo ------------------------------------

#: The implementations compared on the simulated route: label → (which, K source).
IMPLEMENTATIONS = ("faithful port, K 0.95", "tracker, K 0.95", "tracker, K calibrated")


def calibrate_users(users=("A", "B", "C"), pace="normal", seed=10_000, rate_hz=20.0) -> dict:
    """K (for ΔA in g) per user from one straight 75 m walk, the calibration walk of ch. 5.2/5.4."""
    from pdr_lib.simulate import simulate_walk
    from pdr_lib.track.batch import calibrate_K

    result = {}
    for i, user in enumerate(users):
        walk = simulate_walk(route="straight", user=user, pace=pace, rate_hz=rate_hz, seed=seed + i)
        result[user] = calibrate_K(walk.recording, walk.recording.truth["distance_m"])
    return result


def route_run(user="B", pace="normal", seed=1, K_by_user=None, rate_hz=20.0, walk=None) -> dict:
    """One simulated thesis-route walk tracked by each implementation: tracks and checkpoint tables."""
    from pdr_lib.simulate import simulate_walk
    from pdr_lib.track.batch import track
    from pdr_lib.track.params import TrackerParams
    from pdr_lib.track.thesis_port import ThesisOptions, run_port

    walk = walk or simulate_walk(route="thesis", user=user, pace=pace, rate_hz=rate_hz, seed=seed)
    recording = walk.recording
    start = recording.meta.get("start", {"x": 0.0, "y": 0.0})
    declination = float(recording.meta.get("declination_deg", 0.0))
    x0, y0 = float(start["x"]), float(start["y"])
    K_cal = (K_by_user or {}).get(user)
    results = {
        IMPLEMENTATIONS[0]: run_port(recording, ThesisOptions(start_x=x0, start_y=y0,
                                                              heading_offset_deg=declination)),
        # The thesis's system on its own compass, as the port (the library's default heading is
        # pdr track's choice, D-4.9): the comparison of implementations keeps one heading.
        IMPLEMENTATIONS[1]: track(recording, TrackerParams(start_x=x0, start_y=y0), heading="compass"),
    }
    if K_cal is not None:
        results[IMPLEMENTATIONS[2]] = track(recording, TrackerParams(K=K_cal, start_x=x0, start_y=y0),
                                            heading="compass")
    checkpoints = recording.truth["checkpoints"]
    tables = {name: checkpoint_errors(r.track, checkpoints) for name, r in results.items()}
    return {"walk": walk, "results": results, "tables": tables}


def monte_carlo(seeds, users=("A", "B", "C"), paces=("slow", "normal", "fast"), K_by_user=None,
                rate_hz=20.0) -> pd.DataFrame:
    """Checkpoint errors of every implementation over simulated walks (seeds × users × paces).

    One row per walk, implementation and checkpoint 2–5: ``error_m``, ``error_pct``, plus the
    number of steps detected and simulated.
    """
    from pdr_lib.progress import bar

    rows = []
    walks = [(int(seed), user, pace) for seed in seeds for user in users for pace in paces]
    with bar(total=len(walks), desc="simulated walks", unit="walk") as progress:
        for seed, user, pace in walks:
            run = route_run(user, pace, seed, K_by_user, rate_hz)
            progress.update(1)
            n_true = len(run["walk"].recording.truth["step_times"])
            for name, table in run["tables"].items():
                n_steps = len(run["results"][name].steps)
                for row in table.itertuples():
                    if row.point == 1:
                        continue
                    rows.append({"seed": int(seed), "user": user, "pace": pace, "implementation": name,
                                 "point": row.point, "error_m": row.error_m, "error_pct": row.error_pct,
                                 "n_steps": n_steps, "n_true_steps": n_true})
    return pd.DataFrame(rows)


def monte_carlo_summary(errors: pd.DataFrame) -> pd.DataFrame:
    """Median and 95th percentile of each checkpoint's error (m and % walked), and where the thesis's
    single run falls (its percentile in our distribution)."""
    rows = []
    for (name, point), group in errors.groupby(["implementation", "point"], sort=False):
        thesis = THESIS_ERRORS[point]
        rows.append({"implementation": name, "point": point, "walks": len(group),
                     "median_m": group["error_m"].median(), "p95_m": group["error_m"].quantile(0.95),
                     "median_pct": group["error_pct"].median(), "p95_pct": group["error_pct"].quantile(0.95),
                     "thesis_m": thesis, "thesis_percentile": percentile_of(thesis, group["error_m"])})
    return pd.DataFrame(rows)
