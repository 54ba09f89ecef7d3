"""The tracker's defaults: which detector × model, measured over all of ``data/`` (D-5.8).

:func:`detector_grid` runs every detector with the default step-length model on every kind of truth
(mobgap's distances, the Oxford and gaitmap counts, the ms-indoor checkpoints, the simulated route);
:func:`choose_track_detectors` picks each placement group's detector from it
(:data:`GROUP_CRITERIA`). Units: m, s, %.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd

from pdr_lib.length import models as length_models
from pdr_lib.studies.step_length import (
    ALL_FEATURES,
    Walk,
    evaluate,
    model_error_summary,
    tracked_walks,
    walk_length,
)


def tracked_counts(recordings, detector: str) -> pd.DataFrame:
    """The tracker's step count (``detector``) against each recording's reference steps."""
    from pdr_lib.evaluation.accuracy import steps_accuracy
    from pdr_lib.io.recording import ensure_uniform
    from pdr_lib.track.step_config import StepConfig

    rows = []
    for recording in recordings:
        result = StepConfig(length_models.default_model(), detector).track(ensure_uniform(recording))
        score = steps_accuracy(result.steps["t"].to_numpy(), recording)
        rows.append({"recording": recording.name, "placement": recording.meta.get("placement", ""),
                     "reference": score["reference_steps"], "counted": score["detected_in_scope"],
                     "count %": score["count_error_pct"], "f1": score["f1"]})
    return pd.DataFrame(rows)


def stepped_distance(recordings, detector: str, height_m: float | None = None) -> pd.DataFrame:
    """Per walk with surveyed checkpoints: the distance stepped from the first checkpoint to the last
    (default model, ``height_m`` or 1.70 m) against the route through them by straight legs."""
    from pdr_lib.evaluation.walks import track_walks
    from pdr_lib.track.step_config import StepConfig

    config = StepConfig(length_models.default_model(height_m=height_m), detector)
    walks = track_walks(recordings, step_config=config)
    rows = []
    for walk in walks:
        first, last = walk.checkpoints[0]["t"], walk.checkpoints[-1]["t"]
        inside = (walk.steps.t > first) & (walk.steps.t <= last)
        stepped = float(walk.steps.length_m[inside].sum())
        rows.append({"recording": walk.name, "route_m": walk.route_m, "stepped_m": stepped,
                     "steps": int(inside.sum()), "distance %": 100 * (stepped / walk.route_m - 1)})
    return pd.DataFrame(rows)


def simulated_route_runs(walks, detector: str, models=None) -> pd.DataFrame:
    """Simulated walks (``{seed: simulate.Walk}``) tracked as ``pdr track`` does — default heading,
    the walker's height from the sidecar — with ``detector``: per walk the step count against the
    truth, and per model the distance error [%] and, for the default model, the final error as %
    of the distance (the route's end point against the estimate after the last step)."""
    from pdr_lib.heading.setup import setup_heading
    from pdr_lib.track.defaults import height_of
    from pdr_lib.track.step_config import StepConfig, features_of

    rows = []
    for seed, walk in walks.items():
        rec = walk.recording
        checkpoints, distance = rec.truth["checkpoints"], rec.truth["distance_m"]
        end = np.array([checkpoints[-1]["x"], checkpoints[-1]["y"]])
        height = height_of(rec.meta)[0]
        params = replace(ALL_FEATURES, start_x=checkpoints[0]["x"], start_y=checkpoints[0]["y"])
        config = StepConfig(length_models.default_model(height_m=height), detector)
        result = config.track(rec, params, heading_source=setup_heading(rec).source(rec))
        features, turn = features_of(result)
        walk_ = Walk(str(seed), rec.meta.get("user", ""), height, distance, features, turn, False)
        row = {"seed": seed, "true steps": len(rec.truth["step_times"]), "counted": len(result.steps),
               "final %": float(100 * np.hypot(*(result.track[-1, 1:] - end)) / distance)}
        for name in models or length_models.MODELS:
            length = walk_length(length_models.default_model(name, height), walk_, config.turn_half_deg)
            row[f"{name} distance %"] = 100 * (length / distance - 1)
        rows.append(row)
    return pd.DataFrame(rows)


def indoor_positions(recordings, detector: str, heading_sources=None, fix_every: int = 3,
                     min_route_m: float = 50.0) -> dict:
    """The walks with surveyed points (``data/ms-indoor``) tracked as ``pdr track`` does — its heading
    (:func:`pdr_lib.heading.setup.setup_heading`), the default model (1.70 m) — with ``detector``.

    Returns the steps, the legs between surveyed points without a step, the 75th percentile of the
    checkpoint errors [m] with a fix at every ``fix_every``-th point (smoothed, the fix filter's
    defaults; scored at the others) and without fixes on the walks of ≥ ``min_route_m``.
    ``heading_sources``: recording name → heading source (built once for many detectors).
    """
    from pdr_lib.evaluation.walks import error_spread, score_walks, track_walks
    from pdr_lib.heading.setup import setup_heading
    from pdr_lib.track.fixes import FixFilterParams
    from pdr_lib.track.step_config import StepConfig

    sources = heading_sources or {r.name: setup_heading(r).source(r) for r in recordings}
    walks = track_walks(recordings, heading_source_for=lambda r: sources[r.name],
                        step_config=StepConfig(length_models.default_model(), detector))
    empty = 0
    for walk in walks:
        t = walk.steps["t"].to_numpy(float)
        empty += sum(not ((t > a["t"]) & (t <= b["t"])).any()
                     for a, b in zip(walk.checkpoints[:-1], walk.checkpoints[1:], strict=True))
    fixed = score_walks(walks, fix_every=fix_every, method="smooth", params=FixFilterParams())
    return {"steps": int(sum(len(w.steps) for w in walks)), "empty legs": int(empty),
            "fix p75 m": error_spread(fixed)["p75_m"],
            "no-fix long p75 m": error_spread(score_walks(walks), min_route_m)["p75_m"]}


def detector_grid(sets: dict, detectors, calibration: str = "straight",
                  turn_half_deg: float | None = length_models.TURN_HALF_DEG) -> pd.DataFrame:
    """Every detector × the default model on every kind of truth in ``data/`` and the simulator.

    ``sets``: ``mobgap``, ``oxford``, ``gaitmap``, ``ms-indoor`` (lists of recordings) and
    ``simulated`` (``{seed: simulate.Walk}``). One row per detector: mean |error| [%] of the
    distance on mobgap (uncalibrated, calibrated on one walk of the same person), of the count on
    oxford and gaitmap, of the distance stepped between checkpoints on ms-indoor, the ms-indoor
    positions (:func:`indoor_positions`: legs without a step, 75th percentile with a fix at every
    3rd point and without fixes on the long walks), and of the count, the distance and the final
    position (median) on the simulated route.
    """
    from pdr_lib.heading.setup import setup_heading
    from pdr_lib.track.step_config import StepConfig

    sources = {r.name: setup_heading(r).source(r) for r in sets["ms-indoor"]}
    rows = []
    for detector in detectors:
        walks = tracked_walks(sets["mobgap"], lambda r, d=detector: StepConfig(length_models.default_model(),
                                                                                d, turn_half_deg))
        scores = evaluate(walks, [length_models.DEFAULT_MODEL], turn_half_deg, calibration)
        mobgap = model_error_summary(scores).iloc[0]
        counts = {name: tracked_counts(sets[name], detector)["count %"].abs()
                  for name in ("oxford", "gaitmap")}
        indoor = stepped_distance(sets["ms-indoor"], detector)["distance %"].abs()
        positions = indoor_positions(sets["ms-indoor"], detector, sources)
        route = simulated_route_runs(sets["simulated"], detector, [length_models.DEFAULT_MODEL])
        rows.append({"detector": detector,
                     "mobgap steps": sum(w.n_steps for w in walks),
                     "mobgap uncalibrated %": mobgap["uncalibrated mean |err| %"],
                     "mobgap calibrated %": mobgap["calibrated mean |err| %"],
                     "oxford count %": counts["oxford"].mean(), "oxford worst %": counts["oxford"].max(),
                     "gaitmap count %": counts["gaitmap"].mean(),
                     "ms-indoor distance %": indoor.mean(), "ms-indoor worst %": indoor.max(),
                     "ms-indoor steps": positions["steps"], "ms-indoor empty legs": positions["empty legs"],
                     "ms-indoor fix/3 p75 m": positions["fix p75 m"],
                     "ms-indoor no-fix long p75 m": positions["no-fix long p75 m"],
                     "simulated count %": (100 * (route["counted"] / route["true steps"] - 1)).abs().mean(),
                     "simulated distance %": route[f"{length_models.DEFAULT_MODEL} distance %"].abs().mean(),
                     "simulated final % (median)": route["final %"].median()})
    return pd.DataFrame(rows).set_index("detector")


#: by the real walks' distance (mean of uncalibrated and calibrated), the feet by the count (they have
#: no distance truth). Phones: :data:`PHONE_COUNT_TARGET_PCT` first, then the positions.
GROUP_CRITERIA = {"waist": ("mobgap uncalibrated %", "mobgap calibrated %"),
                  "phones": ("oxford count %", "ms-indoor fix/3 p75 m"), "feet": ("gaitmap count %",)}
#: The project's step-count target for phones [%]: a phone's detector must count the Oxford phones
#: within it (mean |error|) before the hand-held walks' positions decide (D-5.8).
PHONE_COUNT_TARGET_PCT = 1.0


def choose_track_detectors(grid: pd.DataFrame) -> dict[str, str]:
    """Per placement group, the detector of ``grid`` (not ``auto``) with the smallest criterion.

    Phones are judged by both of their columns in turn: among the detectors that count the Oxford
    phones within :data:`PHONE_COUNT_TARGET_PCT`, the one with the smallest 75th percentile at the
    ms-indoor checkpoints (a fix at every 3rd point) — a phone's track is judged where it goes, not
    only by how many steps it takes; if none meets the target, the best count.
    """
    named = grid.drop(index=[d for d in grid.index if d == "auto"])
    chosen = {}
    for group, columns in GROUP_CRITERIA.items():
        if group == "phones":
            count, position = columns
            meeting = named[named[count] <= PHONE_COUNT_TARGET_PCT]
            chosen[group] = str(meeting[position].idxmin() if len(meeting) else named[count].idxmin())
        else:
            chosen[group] = str(named[list(columns)].mean(axis=1).idxmin())
    return chosen


def simulated_route_spread(users=("A", "B", "C"), paces=("slow", "normal", "fast"), seeds=range(11, 16),
                           detector: str = "auto") -> pd.DataFrame:
    """:func:`simulated_route_runs` for every simulated user and pace on the thesis route: per
    user × pace the mean |count error|, the median distance error and the median / worst final
    error [%] over ``seeds``."""
    from pdr_lib.simulate import simulate_walk

    rows = []
    for user in users:
        for pace in paces:
            walks = {s: simulate_walk(route="thesis", user=user, pace=pace, rate_hz=20.0, seed=s)
                     for s in seeds}
            runs = simulated_route_runs(walks, detector, [length_models.DEFAULT_MODEL])
            rows.append({"user": user, "pace": pace,
                         "count %": float((100 * (runs["counted"] / runs["true steps"] - 1)).abs().mean()),
                         "distance % (median)":
                             float(runs[f"{length_models.DEFAULT_MODEL} distance %"].median()),
                         "final % (median)": float(runs["final %"].median()),
                         "final % (worst)": float(runs["final %"].max())})
    return pd.DataFrame(rows)


#: Bins of step duration [s] and of stride length [m] for :func:`ratio_by`.
