"""Scoring detected steps against reference steps.

Units: times in s. A detector marks a fixed phase of the gait cycle (the acceleration minimum,
an upward zero crossing, …) while the reference marks another (initial contact), so each detector
is offset from the reference by a roughly constant lag. :func:`estimate_lag` measures it (the
median offset to the nearest reference step), :func:`match_steps` removes it and pairs detected
and reference steps one-to-one within ``tolerance_s``, closest pairs first. Precision, recall and
F1 follow; the step-count error is ``100 · (n_detected − n_reference) / n_reference`` [%].

Reference steps may exist only inside walking bouts (mobgap): :func:`inside_bouts` keeps the
detected steps within the bouts (widened by a margin) so steps outside cannot count as false.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pdr_lib.signal.filters import MovingSum

#: Default matching tolerance [s]: under half of a fast step (≈ 0.5 s), so one detection cannot
#: sit between two reference steps and match either.
TOLERANCE_S = 0.2
#: Largest lag considered when estimating a detector's constant phase lag [s].
MAX_LAG_S = 0.4


@dataclass(frozen=True)
class Match:
    n_detected: int
    n_reference: int
    true_positives: int
    lag_s: float

    @property
    def false_positives(self) -> int:
        return self.n_detected - self.true_positives

    @property
    def false_negatives(self) -> int:
        return self.n_reference - self.true_positives

    @property
    def precision(self) -> float:
        return self.true_positives / self.n_detected if self.n_detected else float("nan")

    @property
    def recall(self) -> float:
        return self.true_positives / self.n_reference if self.n_reference else float("nan")

    @property
    def f1(self) -> float:
        total = self.n_detected + self.n_reference
        return 2 * self.true_positives / total if total else float("nan")

    @property
    def count_error_percent(self) -> float:
        return count_error_percent(self.n_detected, self.n_reference)


def count_error_percent(n_detected: int, n_reference: int) -> float:
    """Signed step-count error [%] (positive: too many steps)."""
    if n_reference == 0:
        return float("nan")
    return 100.0 * (n_detected - n_reference) / n_reference


def estimate_lag(detected, reference, max_lag_s: float = MAX_LAG_S) -> float:
    """Median of (detected − nearest reference) over the detections within ``max_lag_s``; 0 if none."""
    detected, reference = np.sort(np.asarray(detected, float)), np.sort(np.asarray(reference, float))
    if len(detected) == 0 or len(reference) == 0:
        return 0.0
    j = np.clip(np.searchsorted(reference, detected), 1, len(reference) - 1) if len(reference) > 1 else None
    if j is None:
        nearest = np.full(len(detected), reference[0])
    else:
        left, right = reference[j - 1], reference[j]
        nearest = np.where(np.abs(detected - left) <= np.abs(detected - right), left, right)
    offset = detected - nearest
    close = np.abs(offset) <= max_lag_s
    return float(np.median(offset[close])) if close.any() else 0.0


def match_steps(detected, reference, tolerance_s: float = TOLERANCE_S, remove_lag: bool = True,
                max_lag_s: float = MAX_LAG_S) -> Match:
    """One-to-one matching within ``tolerance_s`` after removing the constant lag (closest first)."""
    detected, reference = np.sort(np.asarray(detected, float)), np.sort(np.asarray(reference, float))
    lag = estimate_lag(detected, reference, max_lag_s) if remove_lag else 0.0
    shifted = detected - lag
    pairs = []
    for i, t in enumerate(shifted):
        lo = np.searchsorted(reference, t - tolerance_s, side="left")
        hi = np.searchsorted(reference, t + tolerance_s, side="right")
        pairs.extend((abs(reference[j] - t), i, j) for j in range(lo, hi))
    pairs.sort()
    used_d, used_r, matched = set(), set(), 0
    for _, i, j in pairs:
        if i not in used_d and j not in used_r:
            used_d.add(i)
            used_r.add(j)
            matched += 1
    return Match(len(detected), len(reference), matched, lag)


def inside_bouts(times, bouts, margin_s: float = TOLERANCE_S) -> np.ndarray:
    """The times within any bout ``{"start", "end"}`` widened by ``margin_s`` on both sides."""
    times = np.asarray(times, float)
    keep = np.zeros(len(times), dtype=bool)
    for bout in bouts:
        keep |= (times >= bout["start"] - margin_s) & (times <= bout["end"] + margin_s)
    return times[keep]


def score_in_bouts(detected, bouts, tolerance_s: float = TOLERANCE_S) -> Match:
    """Match within walking bouts: the lag is removed first, then detections outside bouts drop out."""
    reference = np.sort(np.concatenate([np.asarray(b["step_times"], float) for b in bouts])) if bouts \
        else np.empty(0)
    lag = estimate_lag(detected, reference)
    kept = inside_bouts(np.asarray(detected, float) - lag, bouts, tolerance_s)
    match = match_steps(kept, reference, tolerance_s, remove_lag=False)
    return Match(match.n_detected, match.n_reference, match.true_positives, lag)


def reference_scope(recording) -> tuple[str, list[dict]]:
    """Where a recording's reference steps are complete, as bouts ``{"start", "end", "step_times"}``.

    * ``"bouts"``: mobgap — the reference exists only inside its walking bouts;
    * ``"span"``: gaitmap — the reference lists complete strides, from its first to its last step;
    * ``"file"``: Oxford — the foot-switch counted the whole file.
    """
    truth = recording.truth
    steps = list(truth.get("step_times", []))
    if "walking_bouts" in truth:
        return "bouts", truth["walking_bouts"]
    if "other_foot_step_times" in truth and steps:
        return "span", [{"start": min(steps), "end": max(steps), "step_times": steps}]
    return "file", [{"start": -np.inf, "end": np.inf, "step_times": steps}]


def score_recording(times, recording, tolerance_s: float = TOLERANCE_S) -> Match:
    """Score detected step times against a recording's reference, in its :func:`reference_scope`."""
    _, bouts = reference_scope(recording)
    return score_in_bouts(times, bouts, tolerance_s)


def still_segments(acc, fs: float, window_s: float = 1.0, max_std: float = 0.1,
                   min_duration_s: float = 3.0) -> list[tuple[int, int]]:
    """Sample ranges ``(start, stop)`` where the sensor is at rest: the standard deviation of |a| over
    ``window_s`` stays below ``max_std`` [m/s²] for at least ``min_duration_s``."""
    magnitude = np.linalg.norm(np.asarray(acc, float), axis=1)
    n = max(2, int(round(window_s * fs)))
    if len(magnitude) < n:
        return []
    sums, _ = MovingSum(n, width=2).update(np.column_stack((magnitude, magnitude**2)))
    mean = sums[n - 1:, 0] / n  # full windows only: window k covers samples k .. k + n − 1
    std = np.sqrt(np.maximum(sums[n - 1:, 1] / n - mean**2, 0.0))
    quiet = np.concatenate([[False], std < max_std, [False]])
    edges = np.flatnonzero(np.diff(quiet.astype(int)))
    segments = []
    for begin, end in zip(edges[::2], edges[1::2], strict=True):
        stop = end + n - 1  # window k covers samples k .. k + n − 1
        if (stop - begin) / fs >= min_duration_s:
            segments.append((int(begin), int(stop)))
    return segments
