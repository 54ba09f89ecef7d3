"""The error budget of landmark fixes (pdr_lib.studies.fix_budget) on synthetic walks whose errors are
known."""

import numpy as np
import pandas as pd
import pytest

from pdr_lib.evaluation.walks import TrackedWalk, steps_track
from pdr_lib.studies.fix_budget import (
    budget_row,
    leave_one_walk_out,
    leg_errors,
    leg_independence,
    oracle_steps,
    scored_errors,
    segment_fit_floor,
    shifted_checkpoints,
    with_oracle,
)

#: Legs of 8 steps of 0.7 m (5.6 m), true headings north, east, north, east, north (deg).
TRUE_HEADINGS = [0.0, 90.0, 0.0, 90.0, 0.0]
STEPS_PER_LEG, STEP_M, STEP_S = 8, 0.7, 0.5


def zigzag(heading_error_deg=(0, 0, 0, 0, 0), stretch=(1, 1, 1, 1, 1), name="w"):
    """A walk whose measured step headings are off by ``heading_error_deg`` per leg (clockwise) and
    whose measured lengths are the true ones divided by ``stretch`` per leg; checkpoints at the corners."""
    headings = np.repeat(TRUE_HEADINGS, STEPS_PER_LEG)
    t = STEP_S * np.arange(1, len(headings) + 1)
    measured = headings + np.repeat(heading_error_deg, STEPS_PER_LEG)
    lengths = STEP_M / np.repeat(np.asarray(stretch, float), STEPS_PER_LEG)
    true_track = steps_track(pd.DataFrame({"t": t, "length_m": STEP_M, "heading_deg": headings}), 0.0)
    corners = true_track[::STEPS_PER_LEG]
    checkpoints = [{"name": f"P{i + 1}", "t": float(r[0]), "x": float(r[1]), "y": float(r[2])}
                   for i, r in enumerate(corners)]
    steps = pd.DataFrame({"t": t, "length_m": lengths, "heading_deg": measured % 360})
    return TrackedWalk(name, checkpoints, steps, 0.0)


def test_leg_errors_recover_each_legs_turn_and_stretch():
    errors = (5.0, -15.0, 10.0, 0.0, 20.0)
    stretch = (1.0, 1.0, 1.2, 0.9, 1.0)
    legs = leg_errors([zigzag(errors, stretch)])
    assert len(legs) == 5
    # A heading measured 5° clockwise of the truth needs turning 5° anticlockwise: −5°.
    np.testing.assert_allclose(legs["turn_deg"], -np.array(errors), atol=1e-9)
    np.testing.assert_allclose(legs["stretch"], stretch, atol=1e-9)
    np.testing.assert_allclose(legs["length_m"], STEPS_PER_LEG * STEP_M, atol=1e-9)
    mean_turn = np.degrees(np.angle(np.mean(np.exp(-1j * np.radians(errors)))))
    np.testing.assert_allclose(legs["turn_dev_deg"], -np.array(errors) - mean_turn, atol=1e-9)


def test_leg_independence_sees_errors_that_flip_from_leg_to_leg():
    flipping = leg_independence(leg_errors([zigzag((10, -10, 10, -10, 10), (1.1, 0.9, 1.1, 0.9, 1.1))]))
    assert flipping["next_leg_corr_turn"] == pytest.approx(-1.0, abs=1e-9)
    assert flipping["next_leg_corr_stretch"] == pytest.approx(-1.0, abs=1e-9)
    assert flipping["rms_turn_dev_deg"] == pytest.approx(9.8, abs=0.3)  # mean 2° of ±10°


def test_oracle_with_true_heading_and_length_scores_zero():
    walk = zigzag((5, -15, 10, 0, 20), (1.0, 1.2, 0.8, 1.0, 1.1))
    for method in ("snap", "filter", "smooth"):
        assert scored_errors([walk], 3, method)["error_m"].max() > 0.5
        perfect = scored_errors(with_oracle([walk], heading=True, length=True), 3, method)
        assert perfect["error_m"].max() < 0.05, method


def test_oracle_heading_only_leaves_the_along_track_error():
    walk = zigzag((0, 0, 0, 0, 0), (1.0, 1.3, 1.0, 1.0, 1.0))  # leg 2 stepped 30 % short
    steps = oracle_steps(walk.steps, walk.checkpoints, heading=True)
    np.testing.assert_allclose(steps["heading_deg"], walk.steps["heading_deg"])  # headings already true
    errors = scored_errors([walk], 3, "snap")
    # Point 3 (the end of leg 2) is 30 % of 5.6 m / 1.3 short along the second leg (east), not across.
    point3 = errors.set_index("point").loc[3]
    assert point3["along_m"] == pytest.approx(-5.6 * (1 - 1 / 1.3), abs=1e-6)
    assert point3["across_m"] == pytest.approx(0.0, abs=1e-6)


def test_across_is_positive_to_the_left():
    walk = zigzag((10, 10, 10, 10, 10))  # every heading 10° clockwise: the track drifts right
    errors = scored_errors([walk], 3, "snap")
    assert (errors["across_m"] < 0).all()
    walk = zigzag((-10, -10, -10, -10, -10))
    assert (scored_errors([walk], 3, "snap")["across_m"] > 0).all()


def test_after_last_fix_marks_the_points_beyond_it():
    errors = scored_errors([zigzag()], 3, "smooth")  # 6 checkpoints: fixes 1, 4; scored 2, 3, 5, 6
    assert errors["point"].tolist() == [2, 3, 5, 6]
    assert errors["after_last_fix"].tolist() == [False, False, True, True]
    row = budget_row(errors.assign(error_m=[1.0, 2.0, 3.0, 4.0], along_m=[1.0, 0, 0, 0], across_m=0.0))
    assert row["p75_between_fixes_m"] == pytest.approx(1.75)
    assert row["p75_after_last_fix_m"] == pytest.approx(3.75)
    assert row["rms_along_m"] == pytest.approx(0.5)


def test_segment_fit_floor_is_zero_for_a_turned_and_stretched_track():
    walk = zigzag((12, 12, 12, 12, 12), (1.25,) * 5)  # one rotation and one scale for the whole walk
    assert segment_fit_floor([walk], 3)["error_m"].max() < 1e-9
    bent = zigzag((12, -12, 12, -12, 12))  # a new error on every leg: no rotation fits all points
    assert segment_fit_floor([bent], 3)["error_m"].max() > 0.3


def test_shifted_checkpoints_move_every_time():
    walk = zigzag()
    moved = shifted_checkpoints([walk], -0.5)[0]
    assert [c["t"] for c in moved.checkpoints] == [c["t"] - 0.5 for c in walk.checkpoints]
    assert [c["x"] for c in moved.checkpoints] == [c["x"] for c in walk.checkpoints]


def test_leave_one_walk_out_picks_from_the_other_walks_only():
    def frame(errors):  # walk → error, one set
        return pd.DataFrame({"walk": list(errors), "error_m": list(errors.values()), "set": "a"})

    # Walk C alone favours "y": left out, the others pick "x" for it. Leaving out A (or B), the pooled
    # 75th percentile of B, C is 4.0 m with "x" and 2.375 m with "y": "y".
    candidates = {"x": frame({"A": 1.0, "B": 1.0, "C": 5.0}), "y": frame({"A": 3.0, "B": 3.0, "C": 0.5})}
    held_out, chosen = leave_one_walk_out(candidates)
    assert chosen == {"A": "y", "B": "y", "C": "x"}
    assert held_out.set_index("walk")["error_m"].to_dict() == {"A": 3.0, "B": 3.0, "C": 5.0}
    # With two walks favouring "y", leaving out one of them still leaves "y" ahead on the other.
    candidates = {"x": frame({"A": 1.0, "B": 4.0, "C": 4.0}), "y": frame({"A": 3.0, "B": 0.5, "C": 0.5})}
    _, chosen = leave_one_walk_out(candidates)
    assert chosen == {"A": "y", "B": "y", "C": "y"}
