"""Landmark fixes (pdr_lib.track.fixes): the EKF over position, heading bias and step scale; the snap
baseline."""

import json

import numpy as np
import pandas as pd
import pytest

from pdr_lib.evaluation.walks import steps_track
from pdr_lib.track.fixes import (
    CHI2_2DOF_999,
    FixesError,
    FixFilterParams,
    apply_fixes,
    every_nth,
    read_fixes,
    snap_to_fixes,
    validate_fixes,
)
from pdr_lib.track.positions import position_at


def square_walk(bias_deg=0.0, scale=1.0, n_side=20, length=0.7, seed=None, heading_noise_deg=0.0):
    """Steps around a square (north, east, south, west): as measured (heading − bias, length / scale)
    and the true track."""
    rng = np.random.default_rng(seed)
    true_heading = np.repeat([0.0, 90.0, 180.0, 270.0], n_side)
    t = 0.5 * np.arange(1, len(true_heading) + 1)
    measured = true_heading - bias_deg + (rng.normal(0, heading_noise_deg, len(t)) if seed is not None else 0)
    steps = pd.DataFrame({"t": t, "length_m": length / scale, "heading_deg": measured % 360})
    truth = steps_track(pd.DataFrame({"t": t, "length_m": length, "heading_deg": true_heading}), 0.0)
    return steps, truth


def fixes_at(truth, rows):
    return [{"t": float(truth[i, 0]), "x": float(truth[i, 1]), "y": float(truth[i, 2])} for i in rows]


def test_step_conventions_east_is_heading_90():
    steps = pd.DataFrame({"t": [1.0], "length_m": [2.0], "heading_deg": [90.0]})
    fixed = apply_fixes(steps, [], start=(0.0, 0.0))
    np.testing.assert_allclose(fixed.track[-1], [1.0, 2.0, 0.0], atol=1e-12)


def test_no_fixes_is_plain_dead_reckoning():
    steps, _ = square_walk(bias_deg=5.0, scale=1.1)
    fixed = apply_fixes(steps, [], start_t=0.0)
    np.testing.assert_allclose(fixed.track, steps_track(steps, 0.0), atol=1e-9)


def test_filter_learns_heading_bias_and_scale_from_fixes():
    steps, truth = square_walk(bias_deg=12.0, scale=1.25)
    fixes = fixes_at(truth, [0, 10, 20, 30, 40])
    fixed = apply_fixes(steps, fixes, start_t=0.0)
    assert fixed.bias_deg[-1] == pytest.approx(12.0, abs=1.5)
    assert fixed.scale[-1] == pytest.approx(1.25, abs=0.05)  # measured lengths are true / 1.25
    # After the fixes stop, the corrected steps stay on the square; the snapped track drifts.
    later = truth[41:, 0]
    filter_error = np.hypot(*(position_at(fixed.track, later) - truth[41:, 1:]).T).max()
    snap = snap_to_fixes(steps_track(steps, 0.0), fixes)
    snap_error = np.hypot(*(position_at(snap, later) - truth[41:, 1:]).T).max()
    assert filter_error < 1.0 < snap_error


def test_filter_with_exact_steps_stays_exact():
    steps, truth = square_walk()
    fixed = apply_fixes(steps, fixes_at(truth, [0, 40]), start_t=0.0)
    np.testing.assert_allclose(position_at(fixed.track, truth[:, 0]), truth[:, 1:], atol=1e-3)


def test_smoother_corrects_the_steps_before_a_fix():
    steps, truth = square_walk(bias_deg=10.0, scale=1.2)
    fixes = fixes_at(truth, [0, 20, 40, 60, 80])
    scored = [5, 15, 25, 35]
    causal = apply_fixes(steps, fixes, start_t=0.0)
    smooth = apply_fixes(steps, fixes, start_t=0.0, smooth=True)
    err = {name: np.hypot(*(position_at(f.track, truth[scored, 0]) - truth[scored, 1:]).T).mean()
           for name, f in (("causal", causal), ("smooth", smooth))}
    assert err["smooth"] < 0.5 * err["causal"]


def test_first_fix_places_the_track_before_it_too():
    steps, truth = square_walk()
    fixed = apply_fixes(steps, [{"t": float(truth[10, 0]), "x": 100 + truth[10, 1], "y": 50 + truth[10, 2]}],
                        start_t=0.0)
    np.testing.assert_allclose(fixed.track[0, 1:], [100.0, 50.0], atol=1e-3)


def test_gate_rejects_an_outlier_fix_and_keeps_a_good_one():
    steps, truth = square_walk()
    params = FixFilterParams(gate_chi2=CHI2_2DOF_999)
    good = fixes_at(truth, [0, 20])
    bad = {"t": float(truth[40, 0]), "x": float(truth[40, 1]) + 50.0, "y": float(truth[40, 2])}
    fixed = apply_fixes(steps, [*good, bad], params, start_t=0.0)
    assert fixed.rejected == [bad] and fixed.used == good


def test_snap_puts_the_track_on_each_fix_and_keeps_its_steps():
    steps, truth = square_walk(bias_deg=20.0)
    raw = steps_track(steps, 0.0)
    fixes = fixes_at(truth, [0, 30])
    snapped = snap_to_fixes(raw, fixes)
    for fix in fixes:
        np.testing.assert_allclose(position_at(snapped, fix["t"])[0], [fix["x"], fix["y"]], atol=1e-9)
    after = snapped[snapped[:, 0] > fixes[1]["t"]]
    raw_after = raw[raw[:, 0] > fixes[1]["t"]]
    np.testing.assert_allclose(np.diff(after[:, 1:], axis=0), np.diff(raw_after[:, 1:], axis=0))


def test_every_nth_splits_fixes_and_scored():
    points = [{"t": float(i), "x": 0.0, "y": 0.0} for i in range(7)]
    fixes, scored = every_nth(points, 3)
    assert [p["t"] for p in fixes] == [0, 3, 6] and [p["t"] for p in scored] == [1, 2, 4, 5]
    with pytest.raises(ValueError):
        every_nth(points, 0)


@pytest.mark.parametrize("data, message", [
    ({"t": 0}, "expected a JSON list"),
    ([[0, 1, 2]], "fix 1: expected an object"),
    ([{"t": 0, "x": 1}], "fix 1: field 'y'"),
    ([{"t": 0, "x": 1, "y": True}], "field 'y'"),
    ([{"t": 0, "x": float("nan"), "y": 0}], "field 'x'"),
    ([{"t": 5, "x": 0, "y": 0}, {"t": 1, "x": 0, "y": 0}], "fix 2: field 't'"),
])
def test_bad_fixes_name_the_entry_and_field(data, message):
    with pytest.raises(FixesError, match=message):
        validate_fixes(data, "f.json")


def test_read_fixes_reports_bad_json_with_its_line(tmp_path):
    path = tmp_path / "fixes.json"
    path.write_text('[\n{"t": 0, "x": 1, "y": 2},\n{"t": 1 "x": 2}\n]\n')
    with pytest.raises(FixesError, match=r"fixes.json: line 3: not valid JSON"):
        read_fixes(path)
    path.write_text(json.dumps([{"t": 0, "x": 1, "y": 2}]))
    assert read_fixes(path) == [{"t": 0.0, "x": 1.0, "y": 2.0}]


def test_step_events_or_their_frame_give_the_same_track():
    from pdr_lib.track.events import StepEvent

    steps, truth = square_walk(bias_deg=8.0)
    events = [StepEvent(t, i, length, heading, 0.0, 0.0, 1.0)
              for i, (t, length, heading) in enumerate(steps[["t", "length_m", "heading_deg"]].to_numpy())]
    fixes = fixes_at(truth, [0, 25, 50])
    np.testing.assert_array_equal(apply_fixes(events, fixes, start_t=0.0).track,
                                  apply_fixes(steps, fixes, start_t=0.0).track)


def test_tracks_stay_in_time_order_when_a_step_precedes_the_start():
    steps, truth = square_walk()
    early = steps.assign(t=steps["t"] - 0.6)  # the first step at -0.1 s, before the start at 0
    fixed = apply_fixes(early, fixes_at(truth, [0, 40]), start_t=0.0)
    assert np.all(np.diff(fixed.track[:, 0]) >= 0)
    assert np.all(np.diff(steps_track(early, 0.0)[:, 0]) >= 0)


@pytest.mark.parametrize("smooth", [False, True])
def test_a_fix_at_every_step_gives_the_fixes(smooth):
    steps, truth = square_walk(bias_deg=25.0, scale=0.7, seed=3, heading_noise_deg=20.0)
    fixes = fixes_at(truth, range(1, len(truth)))
    fixed = apply_fixes(steps, fixes, FixFilterParams(fix_sigma_m=0.01), start_t=0.0, smooth=smooth)
    at_fixes = position_at(fixed.track, truth[1:, 0])
    np.testing.assert_allclose(at_fixes, truth[1:, 1:], atol=0.02)
    # With the default 0.5 m fix noise the track still stays within a fix's uncertainty of each fix.
    loose = apply_fixes(steps, fixes, start_t=0.0, smooth=smooth)
    assert np.hypot(*(position_at(loose.track, truth[1:, 0]) - truth[1:, 1:]).T).max() < 0.5


def test_smoother_learns_a_constant_bias_and_scale_for_the_whole_walk():
    steps, truth = square_walk(bias_deg=-15.0, scale=1.2)
    fixed = apply_fixes(steps, fixes_at(truth, [0, 20, 40, 60, 80]), start_t=0.0, smooth=True)
    # After the backward pass every row carries the walk's bias and scale, the first as the last.
    np.testing.assert_allclose(fixed.bias_deg[1:], -15.0, atol=1.5)
    np.testing.assert_allclose(fixed.scale[1:], 1.2, atol=0.05)


def test_a_map_turned_beyond_the_prior_is_still_learnt():
    # A plan whose rotation nobody gave: every heading 40° off, beyond the ±30° prior; a fix every 10
    # steps round a 160-step square. (The defaults trust one step's heading little — 60° — so a
    # constant bias takes many fixes: 4 fixes 10 steps apart leave it at 36°.)
    steps, truth = square_walk(bias_deg=40.0, scale=0.85, n_side=40)
    fixes = fixes_at(truth, range(0, 161, 10))
    for smooth in (False, True):
        fixed = apply_fixes(steps, fixes, start_t=0.0, smooth=smooth)
        assert fixed.bias_deg[-1] == pytest.approx(40.0, abs=1.5)
        assert fixed.scale[-1] == pytest.approx(0.85, abs=0.02)
