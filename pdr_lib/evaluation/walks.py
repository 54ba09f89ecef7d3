"""Whole walks scored at checkpoints (thesis ch. 6.3 for any recording), with or without fixes (ch. 6.4).

The pipeline: a recording → :func:`pdr_lib.track.batch.track` (steps, lengths, headings from any
:class:`~pdr_lib.heading.sources.HeadingSource`) → a track in the checkpoints' map frame → the checkpoint
tables. Without fixes the track starts at the first checkpoint (its position at its time), the
thesis's set-up (D-6.9); the map frame's rotation from true north is the heading offset. With fixes
(:mod:`pdr_lib.track.fixes`) the fixes place and turn the track; only the checkpoints that are not fixes
are scored.

Tables, as in ch. 6.3: 6.3.1 the true points (name, time, x, y), 6.3.2 the estimates, 6.3.3 the
errors [m] and as % of the distance walked (straight legs between checkpoints). The estimate at a
checkpoint is the position after the last step completed when it was passed (D-6.10).

Units: s, m, degrees (headings cw from north, offsets east-positive); map x east, y north.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from pdr_lib.evaluation.track import checkpoint_errors
from pdr_lib.signal.filters import gravity_estimate
from pdr_lib.signal.yaw import yaw_about_up_deg
from pdr_lib.track.fixes import FixFilterParams, apply_fixes, every_nth, snap_to_fixes
from pdr_lib.track.positions import position_at

#: How fixes are used: the causal filter, the filter plus backward smoothing, the naive snap.
FIX_METHODS = ("filter", "smooth", "snap")


def steps_track(steps: pd.DataFrame, start_t: float, start=(0.0, 0.0), heading_offset_deg: float = 0.0,
                step_length_m: float | None = None) -> np.ndarray:
    """Rows ``t, x, y``: the start, then the position after each step (``length_m``, ``heading_deg``).

    ``heading_offset_deg`` turns every step (the map's rotation); ``step_length_m`` replaces every
    length with a constant (ch. 5.1).
    """
    if step_length_m is None:
        lengths = steps["length_m"].to_numpy(float)
    else:
        lengths = np.full(len(steps), float(step_length_m))
    heading = np.deg2rad(steps["heading_deg"].to_numpy(float) + heading_offset_deg)
    if len(steps):
        start_t = min(float(start_t), float(steps["t"].iloc[0]))  # rows stay in time order (lag removed)
    x = start[0] + np.cumsum(lengths * np.sin(heading))
    y = start[1] + np.cumsum(lengths * np.cos(heading))
    return np.vstack(([[start_t, start[0], start[1]]], np.column_stack((steps["t"].to_numpy(float), x, y))))


def with_constant_length(steps: pd.DataFrame, step_length_m: float | None) -> pd.DataFrame:
    """The same steps with every length set to ``step_length_m`` (None: unchanged)."""
    if step_length_m is None:
        return steps
    out = steps.copy()
    out["length_m"] = float(step_length_m)
    return out


def anchor(track: np.ndarray, point: dict) -> np.ndarray:
    """The track moved so that its estimate at ``point['t']`` is ``(point['x'], point['y'])``."""
    track = np.array(track, dtype=float)
    track[:, 1:3] += np.array([point["x"], point["y"]]) - position_at(track, point["t"])[0]
    return track


def from_the_truth_start(track: np.ndarray, checkpoints: list[dict]) -> tuple[np.ndarray, float]:
    """The track as every accuracy report scores it (``pdr evaluate``, ``pdr track``, ``--plot``):
    moved so that its estimate at the first checkpoint's *time* is that checkpoint, since the walker
    is known to be there then and nowhere before (a GetSensorData walker reaches the first surveyed
    point a minute into the log). Returns the moved track and how far it moved [m]."""
    moved = anchor(track, checkpoints[0])
    return moved, float(np.hypot(*(moved[0, 1:3] - np.asarray(track, float)[0, 1:3])))


def walk_table(track: np.ndarray, checkpoints: list[dict], fixes: list[dict] = ()) -> pd.DataFrame:
    """Tables 6.3.1–6.3.3 in one frame: a row per checkpoint with its role (start, fix or scored)."""
    table = checkpoint_errors(track, checkpoints)
    table.insert(1, "name", [c.get("name", f"P{i + 1}") for i, c in enumerate(checkpoints)])
    fix_keys = {(f["t"], f["x"], f["y"]) for f in fixes}
    roles = []
    for i, c in enumerate(checkpoints):
        if (c["t"], c["x"], c["y"]) in fix_keys:
            roles.append("fix")
        else:
            roles.append("start" if i == 0 and not fixes else "scored")
    table["role"] = roles
    return table


def checkpoint_summary(table: pd.DataFrame) -> dict:
    """Scored checkpoints: how many, median, 75th percentile and largest error [m], distance walked."""
    errors = table.loc[table["role"] == "scored", "error_m"].to_numpy(float)
    if not len(errors):
        return {"n_scored": 0, "median_m": float("nan"), "p75_m": float("nan"), "max_m": float("nan"),
                "walked_m": float(table["walked_m"].iloc[-1])}
    return {"n_scored": int(len(errors)), "median_m": float(np.median(errors)),
            "p75_m": float(np.percentile(errors, 75)), "max_m": float(errors.max()),
            "walked_m": float(table["walked_m"].iloc[-1])}


@dataclass
class WalkEvaluation:
    """One walk scored: the track in the map frame, the checkpoint table and its
    :func:`checkpoint_summary`."""

    method: str  # "dead reckoning", or one of FIX_METHODS
    track: np.ndarray
    table: pd.DataFrame
    fixes: list

    @property
    def checkpoint_summary(self) -> dict:
        return checkpoint_summary(self.table)


def evaluate_walk(steps: pd.DataFrame, start_t: float, checkpoints: list[dict],
                  fixes: list[dict] | None = None, method: str = "filter", heading_offset_deg: float = 0.0,
                  params: FixFilterParams | None = None) -> WalkEvaluation:
    """Score a walk's steps at its checkpoints.

    No ``fixes``: dead reckoning from the first checkpoint, every later one scored. With ``fixes``
    (a list of ``{t, x, y}``, e.g. some of the checkpoints): ``method`` says how they are used
    (:data:`FIX_METHODS`) and the checkpoints that are not fixes are scored.
    """
    if not fixes:
        track, _ = from_the_truth_start(steps_track(steps, start_t, heading_offset_deg=heading_offset_deg),
                                        checkpoints)
        return WalkEvaluation("dead reckoning", track, walk_table(track, checkpoints), [])
    if method not in FIX_METHODS:
        raise ValueError(f"method must be one of {FIX_METHODS}, got {method!r}")
    if method == "snap":
        track = snap_to_fixes(steps_track(steps, start_t, heading_offset_deg=heading_offset_deg), fixes)
    else:
        params = params or FixFilterParams()
        prior = FixFilterParams(**{**params.__dict__, "bias0_deg": params.bias0_deg + heading_offset_deg})
        track = apply_fixes(steps, fixes, prior, start_t=start_t, smooth=method == "smooth").track
    return WalkEvaluation(method, track, walk_table(track, checkpoints, fixes), list(fixes))


def evaluate_every_nth(steps, start_t, checkpoints, n: int = 3, method: str = "filter",
                       heading_offset_deg: float = 0.0, params: FixFilterParams | None = None):
    """Fixes at the 1st, (n+1)th, … checkpoint, scored at the others."""
    fixes, _ = every_nth(checkpoints, n)
    return evaluate_walk(steps, start_t, checkpoints, fixes, method, heading_offset_deg, params)


def leg_heading_offsets(steps: pd.DataFrame, checkpoints: list[dict]) -> pd.DataFrame:
    """Per leg between checkpoints: its true direction, the steps' mean measured heading, their
    difference (true − measured, deg, signed) and the leg's length — the map's rotation seen by one
    leg (the convention of :func:`map_rotation`). A leg's steps are those completed after its first
    checkpoint was passed, up to and including its second (``a.t < t ≤ b.t``); a leg without a step,
    or of zero length, has no row."""
    t = steps["t"].to_numpy(float)
    heading = np.deg2rad(steps["heading_deg"].to_numpy(float))
    rows = []
    for a, b in zip(checkpoints[:-1], checkpoints[1:], strict=True):
        inside = (t > a["t"]) & (t <= b["t"])
        dx, dy = b["x"] - a["x"], b["y"] - a["y"]
        if not inside.any() or np.hypot(dx, dy) == 0:
            continue
        true_deg = np.rad2deg(np.arctan2(dx, dy))
        measured = np.rad2deg(np.angle(np.mean(np.exp(1j * heading[inside]))))
        rows.append({"true_deg": true_deg % 360, "measured_deg": measured % 360,
                     "offset_deg": (true_deg - measured + 180) % 360 - 180,
                     "length_m": float(np.hypot(dx, dy))})
    return pd.DataFrame(rows, columns=["true_deg", "measured_deg", "offset_deg", "length_m"])


def map_rotation(walks) -> float:
    """The map's rotation [deg]: the angle to add to measured headings so that the steps point along
    a floor map's legs — from walks on that floor.

    The convention, for every map rotation in the library: the map's x axis is east (or the floor
    plan's x), y north (or the plan's y); a leg from checkpoint a to b has the bearing
    ``atan2(x_b − x_a, y_b − y_a)``, degrees clockwise from the map's y axis; the rotation is that
    bearing minus the measured heading, in (−180°, 180°]. Added to every heading
    (``heading_offset_deg`` of :func:`steps_track` and of the tracker, ``pdr track --heading-offset``)
    it turns the track onto the map: a positive rotation turns it clockwise.

    ``walks``: pairs (steps, checkpoints); the legs are those of :func:`leg_heading_offsets`, and the
    rotation is the length-weighted circular mean of their offsets — what a student would measure once
    per building by walking a few known legs. Pass ``(steps, checkpoints[:2])`` for the first leg
    alone (the one use of the truth before a walk is scored, D-6.12). Raises ``ValueError`` when no
    leg has a step. (A heading source's constant bearing error on a floor, the circular median of its
    segment errors, is the same angle with the opposite sign:
    :func:`pdr_lib.evaluation.heading.floor_bearing_error`.)
    """
    legs = pd.concat([leg_heading_offsets(s, c) for s, c in walks], ignore_index=True)
    if legs.empty:
        raise ValueError("no legs with steps: cannot estimate the map's rotation")
    vector = np.sum(legs["length_m"] * np.exp(1j * np.deg2rad(legs["offset_deg"])))
    return float(np.rad2deg(np.angle(vector)))


# --- many walks: the real data/ms-indoor paths -----------------------------------------------------


def load_walks(folder) -> list:
    """Every recording in ``folder`` that has at least two checkpoints in its sidecar, by name."""
    from pathlib import Path

    from pdr_lib.io.checkpoints import from_sidecar
    from pdr_lib.io.recording import read_recording

    walks = []
    for path in sorted(Path(folder).glob("*.csv")):
        recording = read_recording(path)
        if len(from_sidecar(recording.truth)) >= 2:
            walks.append(recording)
    return walks


@dataclass
class TrackedWalk:
    """A recording's name, its checkpoints, and the tracker's steps for it."""

    name: str
    checkpoints: list
    steps: pd.DataFrame
    start_t: float

    @property
    def route_m(self) -> float:
        """Length of the checkpoints joined by straight legs [m]."""
        points = np.array([[c["x"], c["y"]] for c in self.checkpoints])
        return float(np.hypot(*np.diff(points, axis=0).T).sum())


def track_walks(recordings, params=None, heading_source_for=None, heading: str = "compass",
                step_config=None) -> list[TrackedWalk]:
    """Run the corrected tracker on each recording. ``heading_source_for(recording)`` may give a
    :class:`~pdr_lib.heading.sources.HeadingSource` per walk (default: the tracker's choice for its columns);
    ``step_config`` (a :class:`pdr_lib.track.step_config.StepConfig`) a step-length model and detector
    (default: the tracker's own, Weinberg with ``params.K``)."""
    from pdr_lib.io.checkpoints import from_sidecar
    from pdr_lib.track.batch import track

    walks = []
    for recording in recordings:
        source = heading_source_for(recording) if heading_source_for else None
        run = step_config.track if step_config is not None else track
        result = run(recording, params, heading_source=source, heading=heading)
        walks.append(TrackedWalk(recording.name, from_sidecar(recording.truth), result.steps,
                                 result.start_t))
    return walks


def score_walks(walks: list[TrackedWalk], fix_every: int | None = None, method: str = "filter",
                step_length_m: float | None = None, heading_offsets=None,
                params: FixFilterParams | None = None) -> pd.DataFrame:
    """One row per scored checkpoint of every walk: walk, route length, point, error [m], method.

    ``fix_every=None``: dead reckoning from the first checkpoint. ``heading_offsets``: walk name →
    degrees (e.g. :func:`leave_one_out_rotation`), default 0.
    """
    rows = []
    for walk in walks:
        steps = with_constant_length(walk.steps, step_length_m)
        offset = (heading_offsets or {}).get(walk.name, 0.0)
        if fix_every:
            evaluation = evaluate_every_nth(steps, walk.start_t, walk.checkpoints, fix_every, method,
                                            offset, params)
        else:
            evaluation = evaluate_walk(steps, walk.start_t, walk.checkpoints, heading_offset_deg=offset)
        scored = evaluation.table[evaluation.table["role"] == "scored"]
        for row in scored.itertuples():
            rows.append({"walk": walk.name, "route_m": walk.route_m, "point": row.point,
                         "error_m": row.error_m, "method": evaluation.method})
    return pd.DataFrame(rows, columns=["walk", "route_m", "point", "error_m", "method"])


def leave_one_out_rotation(walks: list[TrackedWalk]) -> dict:
    """Each walk's map rotation estimated from the *other* walks on the floor (:func:`map_rotation`)."""
    return {w.name: map_rotation([(o.steps, o.checkpoints) for o in walks if o.name != w.name])
            for w in walks}


def error_spread(errors: pd.DataFrame, min_route_m: float = 0.0) -> dict:
    """75th percentile over all checkpoints (pooled) and over each walk (min, median, max) [m]."""
    errors = errors[errors["route_m"] >= min_route_m]
    per_walk = errors.groupby("walk")["error_m"].quantile(0.75)
    return {"walks": int(per_walk.size), "checkpoints": int(len(errors)),
            "p75_m": float(errors["error_m"].quantile(0.75)) if len(errors) else float("nan"),
            "median_m": float(errors["error_m"].median()) if len(errors) else float("nan"),
            "walk_p75_min_m": float(per_walk.min()), "walk_p75_median_m": float(per_walk.median()),
            "walk_p75_max_m": float(per_walk.max())}


def relative_yaw_deg(recording, at_t, gravity_window_s: float = 1.0) -> np.ndarray:
    """The device's turn since the start [deg, clockwise] at times ``at_t``: the angular rate about
    gravity (accelerometer averaged over ``gravity_window_s``) integrated by the trapezoid rule
(:func:`pdr_lib.signal.yaw.yaw_about_up_deg`) — a heading up to a constant.

    A cross-check of the compass, independent of the magnetic field; not a heading source (chapter 4's
    fusion belongs in :mod:`pdr_lib.heading.sources`). Clockwise seen from above is a negative rate about up.
    """
    from pdr_lib.io.recording import ensure_uniform

    recording = ensure_uniform(recording)
    samples = recording.samples
    t = samples["t"].to_numpy(float)
    acc = samples[["ax", "ay", "az"]].to_numpy(float)
    up = gravity_estimate(acc, recording.rate_hz, gravity_window_s)
    up /= np.linalg.norm(up, axis=1, keepdims=True)
    yaw = yaw_about_up_deg(samples[["gx", "gy", "gz"]].to_numpy(float), up, t, rule="trapezoid")
    return np.interp(np.asarray(at_t, dtype=float), t, yaw)


def leg_deviations(walks: list[TrackedWalk], recordings) -> pd.DataFrame:
    """Per leg of every walk: the compass's and the gyroscope's deviation from the walk's mean offset
    [deg] — if the two agree, the deviation is in how the device pointed (or in the truth), not in the
    magnetic field."""
    rows = []
    for walk, recording in zip(walks, recordings, strict=True):
        gyro_steps = walk.steps.assign(heading_deg=relative_yaw_deg(recording, walk.steps["t"]) % 360)
        compass = leg_heading_offsets(walk.steps, walk.checkpoints)
        gyro = leg_heading_offsets(gyro_steps, walk.checkpoints)
        if len(compass) < 2:
            continue  # one leg: nothing to deviate from
        weights = compass["length_m"].to_numpy()
        for legs in (compass, gyro):
            offset = np.deg2rad(legs["offset_deg"].to_numpy())
            mean = np.angle(np.sum(weights * np.exp(1j * offset)))
            legs["deviation_deg"] = np.rad2deg(np.angle(np.exp(1j * (offset - mean))))
        for i in range(len(compass)):
            rows.append({"walk": walk.name, "leg": i + 1, "length_m": weights[i],
                         "compass_deg": compass["deviation_deg"].iloc[i],
                         "gyro_deg": gyro["deviation_deg"].iloc[i]})
    return pd.DataFrame(rows, columns=["walk", "leg", "length_m", "compass_deg", "gyro_deg"])
