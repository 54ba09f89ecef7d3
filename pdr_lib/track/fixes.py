"""Landmark fixes (thesis ch. 6.4): known positions at known times fused with the dead-reckoned steps.

The thesis's future work is to correct dead reckoning with landmarks (passive RFID tags at known
places). A *fix* is ``{"t": s, "x": m, "y": m}``: the walker was at (x, y) at time t, map frame
x east, y north. Two ways to use fixes, both consuming only step events ``(t, length_m,
heading_deg)`` — what :func:`pdr_lib.track.batch.track` returns in ``TrackResult.steps`` — so they do not
depend on how the steps were found:

* :class:`SnapToFixes`, the naive baseline: at each fix the track is moved onto it; the steps after
  it keep their lengths and headings, so the same heading error drifts the track off again.
* :class:`FixKalmanFilter`, an extended Kalman filter (:class:`pdr_lib.signal.kalman.KalmanFilter`, ch. 3.2)
  over the state ``[x, y, b, s]`` — position [m], heading bias b [rad] added to every step's
  heading, step-length scale s — with the steps as its motion model::

      x ← x + s·L·sin(h + b),   y ← y + s·L·cos(h + b),   b ← b + w_b,   s ← s + w_s

  and each fix as a measurement ``z = (x, y)``. Because the filter carries the covariance between
  position and (b, s), a fix corrects the heading bias and the step scale as well as the position,
  so the steps *after* a fix come out better, not only the point at the fix.

Conventions (:mod:`pdr_lib.conventions`): s, m, heading degrees clockwise from north at the edges,
radians inside the filter; a step of length L at heading h moves the walker (L sin h, L cos h).
The output track has the usual rows ``t, x, y`` (the start, then the position after each step) plus
one row at each fix time, so :func:`pdr_lib.track.positions.position_at` scores it like any track.
Before the first fix the position is unknown; the rows before it are moved with the first fix's
correction (the one place the output uses a later measurement: the track is then one piece in the
map frame).

References: Welch & Bishop, *An Introduction to the Kalman Filter*, TR 95-041 (2006); Foxlin,
"Pedestrian tracking with shoe-mounted inertial sensors", IEEE CG&A 25(6), 2005 (error-state
filter with position updates); Renaudin et al., "Step length estimation using handheld inertial
sensors", Sensors 12(7), 2012 (step-scale state).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from pdr_lib.io.json_files import load_json, located
from pdr_lib.io.validate import MAX_COORDINATE_M, ValidationError
from pdr_lib.signal.kalman import KalmanFilter, rts_smooth_predicted

#: χ² with 2 degrees of freedom at 99.9 %: a fix further than this (squared Mahalanobis) is an outlier.
CHI2_2DOF_999 = 13.82


class FixesError(ValueError):
    """A fixes file that cannot be used; the message names the file, the entry and the field."""


def read_fixes(path) -> list[dict]:
    """Fixes from a JSON file: a list of ``{"t": s, "x": m, "y": m}`` in time order (one line errors)."""
    path = Path(path)
    try:
        data = load_json(path, what="fixes file")
    except ValidationError as error:
        raise FixesError(located(path, error)) from None
    return validate_fixes(data, str(path))


def validate_fixes(data, where: str = "<fixes>") -> list[dict]:
    """Check a list of fixes: objects with finite numbers t, x, y and non-decreasing t."""
    if not isinstance(data, list):
        raise FixesError(f"{where}: expected a JSON list of {{\"t\", \"x\", \"y\"}} objects")
    fixes, last_t = [], -math.inf
    for i, entry in enumerate(data, start=1):
        if not isinstance(entry, dict):
            raise FixesError(f"{where}: fix {i}: expected an object {{\"t\", \"x\", \"y\"}}, got {entry!r}")
        fix = {}
        for key in ("t", "x", "y"):
            value = entry.get(key)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise FixesError(f"{where}: fix {i}: field '{key}' must be a finite number, got {value!r}")
            if key != "t" and abs(value) > MAX_COORDINATE_M:  # 1e308 overflowed the filter
                raise FixesError(f"{where}: fix {i}: field '{key}' must be a coordinate within "
                                 f"±{MAX_COORDINATE_M:g} m, got {value!r}")
            fix[key] = float(value)
        if fix["t"] < last_t:
            raise FixesError(f"{where}: fix {i}: field 't' = {fix['t']} is before the previous fix's"
                             f" {last_t}: fixes must be in time order")
        last_t = fix["t"]
        fixes.append(fix)
    return fixes


def check_fixes_within(fixes: list[dict], t_start: float, t_end: float, where: str,
                       slack_s: float = 1.0) -> None:
    """Every fix must fall within the recording (± ``slack_s``): one outside it cannot be placed."""
    for i, fix in enumerate(fixes, start=1):
        if not (t_start - slack_s <= fix["t"] <= t_end + slack_s):
            raise FixesError(f"{where}: fix {i}: field 't' = {fix['t']} s is outside the recording"
                             f" ({t_start:.2f}–{t_end:.2f} s)")


def step_arrays(steps) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, length_m, heading_deg) of step events: a ``TrackResult.steps`` frame or StepEvent objects."""
    if isinstance(steps, pd.DataFrame):
        return (steps["t"].to_numpy(float), steps["length_m"].to_numpy(float),
                steps["heading_deg"].to_numpy(float))
    steps = list(steps)
    return (np.array([s.t for s in steps], float), np.array([s.length_m for s in steps], float),
            np.array([s.heading_deg for s in steps], float))


@dataclass(frozen=True)
class FixFilterParams:
    """Noise model of :class:`FixKalmanFilter` (SI; angles in degrees here, radians inside).

    Defaults chosen by measurement on every ``data/ms-indoor`` walk, leave one walk out
    (``notebooks/evidence/10_walks_error_budget.ipynb``; the grid, the numbers and why the per-step
    heading noise is large: docs/deviations/ch6.md D-6.18).
    The per-step noise is large because the heading error of a hand-held phone is new on every leg
    between checkpoints, uncorrelated from one leg to the next
    (:func:`pdr_lib.studies.fix_budget.leg_independence`): white noise per step gives a leg that error,
    so between two fixes the correction is spread along the way walked. A heading source whose error
    holds still between fixes wants a smaller ``heading_sigma_deg``.
    """

    fix_sigma_m: float = 0.5  # a fix's position uncertainty (a tag's read range, a surveyed point)
    length_sigma: float = 0.30  # relative error of one step's length, independent step to step
    heading_sigma_deg: float = 60.0  # error of one step's heading, step to step (see below)
    bias_walk_deg: float = 0.1  # heading-bias random walk per step (disturbances drift slowly)
    scale_walk: float = 0.001  # step-scale random walk per step
    bias0_deg: float = 0.0  # prior heading bias, e.g. a known map rotation
    bias0_sigma_deg: float = 30.0  # how unsure the prior heading bias is
    scale0: float = 1.0  # prior step-length scale
    scale0_sigma: float = 0.2  # how unsure the prior scale is
    gate_chi2: float | None = None  # reject fixes beyond this squared Mahalanobis distance (None: keep all)


@dataclass
class FixedTrack:
    """A track corrected by fixes: rows ``t, x, y`` plus the filter's state after each row."""

    track: np.ndarray  # (N, 3) t, x, y — start, each step, each fix
    bias_deg: np.ndarray  # (N,) heading bias after each row
    scale: np.ndarray  # (N,) step-length scale after each row
    position_sigma_m: np.ndarray  # (N,) sqrt of the mean position variance after each row
    used: list[dict] = field(default_factory=list)  # fixes applied
    rejected: list[dict] = field(default_factory=list)  # fixes gated out


class FixKalmanFilter:
    """Streaming EKF over ``[x, y, b, s]``: ``step(L, h)`` predicts one step, ``fix(x, y)`` fuses a fix
    (call them in time order; :func:`apply_fixes` does that for a whole walk)."""

    def __init__(self, params: FixFilterParams = FixFilterParams(), start=(0.0, 0.0),
                 start_sigma_m: float = 1e3):
        self.params = params
        p = params
        x0 = [start[0], start[1], math.radians(p.bias0_deg), p.scale0]
        P0 = np.diag([start_sigma_m ** 2, start_sigma_m ** 2, math.radians(p.bias0_sigma_deg) ** 2,
                      p.scale0_sigma ** 2])
        self.kf = KalmanFilter(x0, P0, H=np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]]),
                               R=np.eye(2) * p.fix_sigma_m ** 2)

    @property
    def position(self) -> tuple[float, float]:
        return float(self.kf.x[0]), float(self.kf.x[1])

    def step(self, length_m: float, heading_deg: float) -> None:
        """One step of length L at measured heading h: the motion model and its Jacobian."""
        p = self.params
        x, y, b, s = self.kf.x
        angle = math.radians(heading_deg) + b
        sin, cos = math.sin(angle), math.cos(angle)
        d = s * length_m
        x_pred = np.array([x + d * sin, y + d * cos, b, s])
        F = np.array([[1.0, 0.0, d * cos, length_m * sin],
                      [0.0, 1.0, -d * sin, length_m * cos],
                      [0.0, 0.0, 1.0, 0.0],
                      [0.0, 0.0, 0.0, 1.0]])
        # Per-step noise: along the step (length) and across it (heading), rotated into the map.
        along, across = (p.length_sigma * d) ** 2, (d * math.radians(p.heading_sigma_deg)) ** 2
        u, v = np.array([sin, cos]), np.array([cos, -sin])
        Q = np.zeros((4, 4))
        Q[:2, :2] = along * np.outer(u, u) + across * np.outer(v, v)
        Q[2, 2] = math.radians(p.bias_walk_deg) ** 2
        Q[3, 3] = p.scale_walk ** 2
        self.last_F = F
        self.kf.predict(F=F, Q=Q, x_pred=x_pred)

    def fix(self, x: float, y: float) -> bool:
        """Fuse a known position; False (and no change) if the gate rejects it."""
        z = np.array([x, y], dtype=float)
        gate = self.params.gate_chi2
        if gate is not None and self.kf.mahalanobis2(z) > gate:
            return False
        self.kf.update(z)
        return True

    def state(self) -> tuple[float, float, float]:
        P = self.kf.P
        return (math.degrees(self.kf.x[2]), float(self.kf.x[3]), math.sqrt(max(0.0, (P[0, 0] + P[1, 1]) / 2)))


def apply_fixes(steps, fixes, params: FixFilterParams = FixFilterParams(), start_t: float | None = None,
                start=(0.0, 0.0), smooth: bool = False) -> FixedTrack:
    """Run :class:`FixKalmanFilter` over step events and fixes in time order (a fix at a step's time
    comes after that step).

    ``smooth=False`` is the causal filter (what a live tracker can do: each fix corrects what comes
    after it). ``smooth=True`` adds the Rauch–Tung–Striebel backward pass, so each fix also corrects
    the steps before it — the best estimate of a finished walk. With no fixes the track is the steps
    added up with the prior bias and scale.
    """
    t_steps, lengths, headings = step_arrays(steps)
    fixes = validate_fixes(list(fixes))
    kf = FixKalmanFilter(params, start, start_sigma_m=1e3 if fixes else 0.0)
    t0 = (t_steps[0] if len(t_steps) else 0.0) if start_t is None else float(start_t)
    if len(t_steps):
        t0 = min(t0, float(t_steps[0]))  # a step can precede the first sample (its lag removed)
    times, F_rows, x_pred, P_pred, x_filt, P_filt = [], [], [], [], [], []
    used, rejected = [], []
    first_shift, n_before_first = None, None

    def record(t, F):
        times.append(t)
        F_rows.append(F)
        x_filt.append(kf.kf.x.copy())
        P_filt.append(kf.kf.P.copy())

    x_pred.append(kf.kf.x.copy())
    P_pred.append(kf.kf.P.copy())
    record(t0, np.eye(4))
    events = [(t, 0, i) for i, t in enumerate(t_steps)] + [(f["t"], 1, j) for j, f in enumerate(fixes)]
    for t, kind, i in sorted(events):
        if kind == 0:
            kf.step(lengths[i], headings[i])
            x_pred.append(kf.kf.x.copy())
            P_pred.append(kf.kf.P.copy())
            record(t, kf.last_F)
            continue
        fix = fixes[i]
        x_pred.append(kf.kf.x.copy())
        P_pred.append(kf.kf.P.copy())
        before = kf.position
        if kf.fix(fix["x"], fix["y"]):
            used.append(fix)
            if first_shift is None:
                after = kf.position
                first_shift = (after[0] - before[0], after[1] - before[1])
                n_before_first = len(times)
        else:
            rejected.append(fix)
        record(t, np.eye(4))
    states, covariances = np.array(x_filt), np.array(P_filt)
    if smooth and used:
        # the extended filter's own predictions, its per-step Jacobians; P⁻ may be singular along
        # directions no noise entered (least squares)
        states, covariances = rts_smooth_predicted(states, covariances, F_rows, np.array(x_pred),
                                                   np.array(P_pred), singular=True)
    track = np.column_stack((times, states[:, 0], states[:, 1]))
    if not smooth and first_shift is not None:
        track[:n_before_first, 1] += first_shift[0]
        track[:n_before_first, 2] += first_shift[1]
    sigma = np.sqrt(np.maximum(0.0, (covariances[:, 0, 0] + covariances[:, 1, 1]) / 2))
    return FixedTrack(track, np.rad2deg(states[:, 2]), states[:, 3], sigma, used, rejected)


class SnapToFixes:
    """The naive baseline: move the track onto each fix as it passes, change nothing else."""

    def apply(self, track, fixes) -> np.ndarray:
        track = np.array(track, dtype=float)
        out = track.copy()
        fixes = validate_fixes(list(fixes))
        if not fixes:
            return out
        rows = [out]
        offset = np.zeros(2)
        times = track[:, 0]
        from pdr_lib.track.positions import position_at

        for k, fix in enumerate(fixes):
            raw = position_at(track, fix["t"])[0]
            offset = np.array([fix["x"], fix["y"]]) - raw
            later = times > fix["t"]
            if k + 1 < len(fixes):
                later &= times <= fixes[k + 1]["t"]
            if k == 0:
                out[times <= fix["t"], 1:3] = track[times <= fix["t"], 1:3] + offset
            out[later, 1:3] = track[later, 1:3] + offset
            rows.append(np.array([[fix["t"], fix["x"], fix["y"]]]))
        merged = np.vstack(rows)
        # Stable sort: at equal times the fix row (added later) comes after the step row.
        return merged[np.argsort(merged[:, 0], kind="stable")]


def snap_to_fixes(track, fixes) -> np.ndarray:
    """:class:`SnapToFixes` as a function."""
    return SnapToFixes().apply(track, fixes)


def every_nth(checkpoints, n: int = 3) -> tuple[list[dict], list[dict]]:
    """Split checkpoints into fixes (the 1st, (n+1)th, …) and the points scored (the others)."""
    if n < 1:
        raise ValueError(f"n must be at least 1, got {n}")
    fixes = [c for i, c in enumerate(checkpoints) if i % n == 0]
    scored = [c for i, c in enumerate(checkpoints) if i % n != 0]
    return fixes, scored
