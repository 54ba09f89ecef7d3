"""Error budget of landmark fixes on real walks: where the error at the scored checkpoints comes from.

A walk with fixes at some checkpoints (:mod:`pdr_lib.track.fixes`) is scored at the others
(:func:`pdr_lib.evaluation.walks.score_walks`). This module takes that error apart, so that the floor of a
data set is known before an estimator is tuned on it:

* :func:`scored_errors` — each scored point's error split along the walker's way (the true leg
  arriving at the point: step length, step scale, timing) and across it (heading), and whether the
  point comes after the walk's last fix (dead reckoning from it, nothing to interpolate towards);
* :func:`leg_errors` — per leg between consecutive checkpoints, how much the dead-reckoned leg must be
  turned and stretched to match the true one, and :func:`leg_independence` — whether that error holds
  from one leg to the next (which a filter's bias or scale state needs) or is new on every leg;
* oracles that know something about the truth a real estimator does not: :func:`oracle_steps` puts
  each step on its leg's true direction and/or gives each leg its true length (the fixes then run as
  usual), :func:`segment_fit_floor` fits the best rotation, scale and shift of the dead-reckoned track
  between two fixes to *every* checkpoint there, the scored ones included — the best any estimator
  that turns and stretches the track between fixes could do;
* :func:`shifted_checkpoints` — every passing time moved by the same amount (is the truth's tap time
  late or early?).

Units: s, m, degrees; map x east, y north; headings clockwise from north. An error's *along*
component is positive ahead of the true point, *across* positive to the left of the way walked.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pdr_lib.evaluation.walks import TrackedWalk, evaluate_every_nth, steps_track, with_constant_length
from pdr_lib.track.fixes import FixFilterParams, every_nth
from pdr_lib.track.positions import position_at


def _complex(points) -> np.ndarray:
    return np.array([p["x"] + 1j * p["y"] for p in points])


def scored_errors(walks: list[TrackedWalk], fix_every: int = 3, method: str = "smooth",
                  step_length_m: float | None = None, params: FixFilterParams | None = None) -> pd.DataFrame:
    """One row per scored checkpoint: walk, point, error [m], its along/across components [m] and
    ``after_last_fix`` (the point is passed after the walk's last fix)."""
    rows = []
    for walk in walks:
        steps = with_constant_length(walk.steps, step_length_m)
        table = evaluate_every_nth(steps, walk.start_t, walk.checkpoints, fix_every, method,
                                   params=params).table
        truth = table["true_x"].to_numpy() + 1j * table["true_y"].to_numpy()
        error = table["est_x"].to_numpy() + 1j * table["est_y"].to_numpy() - truth
        last_fix = (len(walk.checkpoints) - 1) // fix_every * fix_every  # index of the last fix
        for k in np.flatnonzero(table["role"].to_numpy() == "scored"):
            rows.append(_error_row(walk.name, k, truth, error[k], last_fix))
    return pd.DataFrame(rows, columns=COLUMNS)


COLUMNS = ["walk", "point", "error_m", "along_m", "across_m", "after_last_fix"]


def _error_row(name: str, k: int, truth: np.ndarray, error: complex, last_fix: int) -> dict:
    """Checkpoint k's error split along and across the true leg arriving at it."""
    leg = truth[k] - truth[k - 1]
    way = leg / abs(leg) if abs(leg) > 0 else 1.0
    relative = error * np.conj(way)  # the error in (along, left) of the way walked
    return {"walk": name, "point": int(k) + 1, "error_m": float(abs(error)), "along_m": float(relative.real),
            "across_m": float(relative.imag), "after_last_fix": bool(k > last_fix)}


def budget_row(errors: pd.DataFrame) -> dict:
    """75th percentile over all scored points, between fixes and after the last fix; rms along/across."""
    inside = errors.loc[~errors["after_last_fix"], "error_m"]
    after = errors.loc[errors["after_last_fix"], "error_m"]
    return {"p75_m": float(errors["error_m"].quantile(0.75)),
            "p75_between_fixes_m": float(inside.quantile(0.75)) if len(inside) else float("nan"),
            "p75_after_last_fix_m": float(after.quantile(0.75)) if len(after) else float("nan"),
            "rms_along_m": float(np.sqrt(np.mean(errors["along_m"] ** 2))),
            "rms_across_m": float(np.sqrt(np.mean(errors["across_m"] ** 2)))}


def leg_errors(walks: list[TrackedWalk], step_length_m: float | None = None) -> pd.DataFrame:
    """Per leg between consecutive checkpoints: the true length, the turn [deg, clockwise: true minus
    dead-reckoned direction] and the stretch (true over dead-reckoned length) that map the
    dead-reckoned leg onto the true one, and both relative to the walk's mean (``turn_dev_deg``,
    ``log_stretch_dev``: what no constant heading bias or step scale explains)."""
    rows = []
    for walk in walks:
        steps = with_constant_length(walk.steps, step_length_m)
        raw = steps_track(steps, walk.start_t)
        at = position_at(raw, [c["t"] for c in walk.checkpoints])
        true_legs = np.diff(_complex(walk.checkpoints))
        raw_legs = np.diff(at[:, 0] + 1j * at[:, 1])
        for i, (true, est) in enumerate(zip(true_legs, raw_legs, strict=True)):
            if abs(true) == 0 or abs(est) == 0:
                continue  # a leg with no steps (or no distance) has no direction to compare
            rows.append({"walk": walk.name, "leg": i + 1, "length_m": abs(true),
                         "turn_deg": float(np.degrees(np.angle(est / true))),  # clockwise positive
                         "stretch": abs(true) / abs(est)})
    legs = pd.DataFrame(rows, columns=["walk", "leg", "length_m", "turn_deg", "stretch"])
    turn = np.exp(1j * np.radians(legs["turn_deg"]))
    mean_turn = turn.groupby(legs["walk"]).transform(lambda z: z.mean() / abs(z.mean()))
    legs["turn_dev_deg"] = np.degrees(np.angle(turn / mean_turn))
    log_stretch = np.log(legs["stretch"])
    legs["log_stretch_dev"] = log_stretch - log_stretch.groupby(legs["walk"]).transform("mean")
    return legs


def leg_independence(legs: pd.DataFrame) -> dict:
    """rms of the per-leg deviations and their correlation from each leg to the next of the same walk
    (near 0: a bias or scale learnt on one leg says nothing about the next)."""
    pairs = {"turn": ([], []), "stretch": ([], [])}
    for _, walk in legs.groupby("walk"):
        for key, column in (("turn", "turn_dev_deg"), ("stretch", "log_stretch_dev")):
            values = walk.sort_values("leg")[column].to_numpy()
            pairs[key][0].extend(values[:-1])
            pairs[key][1].extend(values[1:])
    return {"legs": int(len(legs)), "rms_turn_dev_deg": float(np.sqrt(np.mean(legs["turn_dev_deg"] ** 2))),
            "rms_log_stretch_dev": float(np.sqrt(np.mean(legs["log_stretch_dev"] ** 2))),
            "next_leg_corr_turn": float(np.corrcoef(*pairs["turn"])[0, 1]),
            "next_leg_corr_stretch": float(np.corrcoef(*pairs["stretch"])[0, 1])}


def oracle_steps(steps: pd.DataFrame, checkpoints: list[dict], heading: bool = False,
                 length: bool = False) -> pd.DataFrame:
    """The steps with what the truth knows put in: ``heading`` — every step of a leg along the leg's
    true direction; ``length`` — the leg's steps share its true length. Steps outside the checkpoints
    keep their values."""
    out = steps.copy()
    t = out["t"].to_numpy(float)
    for a, b in zip(checkpoints[:-1], checkpoints[1:], strict=True):
        on_leg = (t > a["t"]) & (t <= b["t"])
        dx, dy = b["x"] - a["x"], b["y"] - a["y"]
        if not on_leg.any():
            continue
        if heading and (dx or dy):
            out.loc[on_leg, "heading_deg"] = np.degrees(np.arctan2(dx, dy)) % 360
        if length:
            out.loc[on_leg, "length_m"] = np.hypot(dx, dy) / on_leg.sum()
    return out


def with_oracle(walks: list[TrackedWalk], step_length_m: float | None = None, heading: bool = False,
                length: bool = False) -> list[TrackedWalk]:
    """:func:`oracle_steps` for every walk (constant lengths first, when given)."""
    out = []
    for w in walks:
        steps = oracle_steps(with_constant_length(w.steps, step_length_m), w.checkpoints, heading, length)
        out.append(TrackedWalk(w.name, w.checkpoints, steps, w.start_t))
    return out


def shifted_checkpoints(walks: list[TrackedWalk], shift_s: float) -> list[TrackedWalk]:
    """The walks with every passing time (fixes and scored points) moved by ``shift_s``."""
    return [TrackedWalk(w.name, [dict(c, t=c["t"] + shift_s) for c in w.checkpoints], w.steps, w.start_t)
            for w in walks]


def segment_fit_floor(walks: list[TrackedWalk], fix_every: int = 3,
                      step_length_m: float | None = None) -> pd.DataFrame:
    """The best rotation + scale + shift of the dead-reckoned track per stretch between fixes (and
    after the last one), least squares over every checkpoint of the stretch, the scored ones
    included: rows as :func:`scored_errors` — a floor no estimator that turns and stretches the track
    between fixes can go below (it would need the scored points' truth; a stretch with one scored
    point is fitted exactly)."""
    rows = []
    for walk in walks:
        steps = with_constant_length(walk.steps, step_length_m)
        raw = steps_track(steps, walk.start_t)
        at = position_at(raw, [c["t"] for c in walk.checkpoints])
        est, truth = at[:, 0] + 1j * at[:, 1], _complex(walk.checkpoints)
        fixes, _ = every_nth(list(range(len(truth))), fix_every)
        for start in fixes:
            stretch = np.arange(start, min(start + fix_every + 1, len(truth)))
            if len(stretch) < 2:
                continue
            # truth ≈ a + g·est with complex a (shift) and g (rotation and scale)
            design = np.column_stack((np.ones(len(stretch)), est[stretch]))
            a, g = np.linalg.lstsq(design, truth[stretch], rcond=None)[0]
            for k in stretch[1:]:
                if k % fix_every:
                    rows.append(_error_row(walk.name, k, truth, a + g * est[k] - truth[k], fixes[-1]))
    return pd.DataFrame(rows, columns=COLUMNS)


def leave_one_walk_out(errors_by_candidate: dict) -> tuple[pd.DataFrame, dict]:
    """Choose a setting for each walk from the *other* walks, score the walk with it.

    ``errors_by_candidate``: candidate (any hashable, e.g. a noise value) → a frame of scored errors
    with columns ``walk``, ``error_m`` and ``set`` (e.g. a step-length model and a method: the
    objective is the mean over sets of each set's pooled 75th percentile). Returns the held-out
    errors (the candidate's rows for that walk, with a ``chosen`` column) and walk → chosen candidate.
    """
    candidates = list(errors_by_candidate)
    walks = sorted(set().union(*(set(e["walk"]) for e in errors_by_candidate.values())))

    def objective(errors: pd.DataFrame) -> float:
        return float(errors.groupby("set")["error_m"].quantile(0.75).mean())

    held_out, chosen = [], {}
    for walk in walks:
        scores = [objective(e[e["walk"] != walk]) for e in errors_by_candidate.values()]
        best = candidates[int(np.argmin(scores))]  # ties: the first candidate listed
        chosen[walk] = best
        rows = errors_by_candidate[best]
        held_out.append(rows[rows["walk"] == walk].assign(chosen=[best] * int((rows["walk"] == walk).sum())))
    return pd.concat(held_out, ignore_index=True), chosen
