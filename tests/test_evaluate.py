"""Step matching: lag removal, one-to-one pairing, precision/recall/F1, count error, bouts, stillness."""

import numpy as np
import pytest

from pdr_lib.evaluation.steps import (
    count_error_percent,
    estimate_lag,
    inside_bouts,
    match_steps,
    reference_scope,
    score_in_bouts,
    still_segments,
)
from pdr_lib.io.recording import from_arrays


def test_constant_lag_is_removed_before_matching():
    reference = np.arange(0.0, 20.0, 0.5)
    detected = reference + 0.17
    assert estimate_lag(detected, reference) == pytest.approx(0.17)
    assert match_steps(detected, reference, tolerance_s=0.1).f1 == 1.0
    assert match_steps(detected, reference, tolerance_s=0.1, remove_lag=False).f1 == 0.0


def test_matching_is_one_to_one():
    reference = np.array([1.0, 2.0, 3.0])
    detected = np.array([1.0, 1.05, 2.0, 3.0, 3.02])  # two doubles
    match = match_steps(detected, reference, tolerance_s=0.2, remove_lag=False)
    assert (match.true_positives, match.false_positives, match.false_negatives) == (3, 2, 0)
    assert match.precision == pytest.approx(0.6) and match.recall == 1.0
    assert match.f1 == pytest.approx(2 * 3 / 8)
    assert match.count_error_percent == pytest.approx(100 * 2 / 3)


def test_count_error_sign_and_empty_reference():
    assert count_error_percent(98, 100) == pytest.approx(-2.0)
    assert np.isnan(count_error_percent(3, 0))
    assert np.isnan(match_steps([1.0], []).recall)


def test_bouts_exclude_steps_outside_and_keep_the_lag():
    bouts = [{"start": 10.0, "end": 12.0, "step_times": [10.0, 10.5, 11.0, 11.5, 12.0]}]
    detected = np.array([2.0, 3.0, 10.1, 10.6, 11.1, 11.6, 12.1, 30.0])
    assert inside_bouts(detected, bouts, 0.2).tolist() == [10.1, 10.6, 11.1, 11.6, 12.1]
    match = score_in_bouts(detected, bouts)
    assert match.n_detected == 5 and match.f1 == 1.0 and match.lag_s == pytest.approx(0.1)


def test_reference_scope_by_set():
    t, acc = np.arange(10) / 10, np.zeros((10, 3))
    bouts = [{"start": 1.0, "end": 2.0, "step_times": [1.0, 2.0]}]
    assert reference_scope(from_arrays(t, acc, {"truth": {"walking_bouts": bouts}}))[0] == "bouts"
    foot = from_arrays(t, acc, {"truth": {"step_times": [3.0, 5.0], "other_foot_step_times": [4.0]}})
    assert reference_scope(foot) == ("span", [{"start": 3.0, "end": 5.0, "step_times": [3.0, 5.0]}])
    assert reference_scope(from_arrays(t, acc, {"truth": {"step_times": [1.0]}}))[0] == "file"


def test_still_segments_find_the_quiet_part():
    rng = np.random.default_rng(0)
    fs = 100.0
    moving = rng.normal(0, 2.0, (500, 3)) + [0, 0, 9.81]
    still = rng.normal(0, 0.02, (800, 3)) + [0, 0, 9.81]
    segments = still_segments(np.vstack([moving, still, moving]), fs)
    assert len(segments) == 1
    begin, end = segments[0]
    assert abs(begin - 500) <= 100 and abs(end - 1300) <= 100
