"""The heading error budget (pdr_lib.studies.heading_budget): synthetic walks of known heading and
checkpoints, where each test's outcome is known, and the real walks' budget."""

import numpy as np
import pandas as pd
import pytest

from pdr_lib.evaluation.walks import TrackedWalk
from pdr_lib.io.recording import Recording
from pdr_lib.studies import heading_budget as hb

RATE = 50.0
# A rectangle walked at 1 m/s: 12 m east, 8 m north, 12 m west (legs of 12, 8 and 12 s).
CORNERS = [(0.0, 0.0), (12.0, 0.0), (12.0, 8.0), (0.0, 8.0)]


def _walk(name, heading_error_deg=0.0):
    times = np.concatenate(([0.0], np.cumsum([12.0, 8.0, 12.0])))
    checkpoints = [{"t": float(t), "x": x, "y": y} for t, (x, y) in zip(times, CORNERS, strict=True)]
    t = np.arange(0.0, times[-1], 1.0 / RATE)
    leg_heading = np.array([90.0, 0.0, 270.0])[np.minimum(np.searchsorted(times, t, side="right") - 1, 2)]
    samples = pd.DataFrame({"t": t, "ax": 0.0, "ay": 0.0, "az": 9.81, "mx": 20.0, "my": 0.0, "mz": -30.0})
    meta = {"rate_hz": RATE, "name": name, "truth": {"checkpoints": checkpoints}}
    recording = Recording(samples=samples, meta=meta)
    return recording, (leg_heading + heading_error_deg) % 360.0


def test_exact_headings_have_no_error_and_a_tap_shift_moves_the_turns_into_the_segments():
    recordings, headings = {}, {}
    for name in ("a", "b"):
        recordings[name], headings[name] = _walk(name)
    exact = hb.segment_errors(recordings, headings)
    # (a segment's last sample, at the waypoint, already faces the next leg: 0.1° at most)
    assert len(exact) == 6 and exact["abs_error_deg"].max() < 0.2
    shifted = hb.segment_errors(recordings, headings, shift_s=2.0)
    assert shifted["abs_error_deg"].max() > 5.0  # 2 s of the next leg (90° away) in each segment
    trimmed = hb.segment_errors(recordings, hb_shifted_headings(recordings, headings), trim_s=1.0)
    assert trimmed["abs_error_deg"].max() < 0.2  # the wrong half second at each end is trimmed away
    table = hb.tap_time_table(recordings, headings, shifts=(-1.0, 1.0), trims=(0.5,))
    assert list(table["variant"]) == ["waypoint times as given", "times shifted -1 s",
                                      "times shifted +1 s", "ends trimmed 0.5 s"]
    assert table["median_deg"].iloc[0] < 0.2 and (table["median_deg"].iloc[1:3] > 1).all()


def hb_shifted_headings(recordings, headings):
    """Headings that turn 0.5 s late: wrong only within a second of each waypoint."""
    out = {}
    for name, recording in recordings.items():
        t = recording.t
        out[name] = np.interp(t - 0.5, t, np.unwrap(np.deg2rad(headings[name])) * 180 / np.pi) % 360.0
    return out


def test_a_constant_heading_error_is_the_floor_rotation_and_the_oracle_removes_a_walks_own():
    recordings, headings = {}, {}
    for name, error in (("a", 10.0), ("b", 10.0), ("c", 10.0)):
        recordings[name], headings[name] = _walk(name, error)
    same = hb.segment_errors(recordings, headings)
    assert same["abs_error_deg"].max() < 0.2  # one rotation for the floor, learnt from the others
    recordings["d"], headings["d"] = _walk("d", 30.0)
    lengths = hb.length_table(recordings, headings, (4.0, 10.0))
    assert list(lengths["segments"]) == [12, 8]
    assert lengths["median_deg"].iloc[0] < 0.2  # the floor's rotation is the others' 10°: d's 20° is its own
    assert lengths["oracle_median_deg"].iloc[0] < 0.2  # per-walk constants only


def test_no_fix_budget_true_heading_and_length_is_exact_and_each_error_is_seen():
    recording, _ = _walk("a")
    checkpoints = recording.truth["checkpoints"]
    t = np.arange(0.5, 32.0, 0.5)  # a step every 0.5 s, 0.6 m, every heading 10° off
    leg = np.minimum(np.searchsorted([c["t"] for c in checkpoints], t) - 1, 2)
    heading = (np.array([90.0, 0.0, 270.0])[leg] + 10.0) % 360.0
    steps = pd.DataFrame({"t": t, "length_m": 0.6, "heading_deg": heading})
    walk = TrackedWalk("a", checkpoints, steps, 0.0)
    table = hb.no_fix_budget([walk], {"a": 0.0}, step_length_m=0.4, min_route_m=0.0).set_index(
        ["heading", "step length"])
    assert table.loc[("true (leg bearing)", "true (leg / steps)"), "p75_m"] == pytest.approx(0.0, abs=1e-9)
    assert table.loc[("measured", "true (leg / steps)"), "p75_m"] > 1.0  # 10° over 12–32 m
    assert table.loc[("true (leg bearing)", "constant 0.4 m"), "p75_m"] > 1.0  # the walker made 0.5 m steps


def test_the_real_walks_budget():
    from pdr_lib.heading.setup import setup_heading
    from pdr_lib.studies.heading_corrections import ms_indoor_recordings
    from pdr_lib.track.batch import columns_of

    recordings = ms_indoor_recordings()
    headings = {n: setup_heading(r).source(r).update(columns_of(r)) for n, r in recordings.items()}
    table, n = hb.heading_error_budget(recordings, headings)
    assert len(table) == 7 and n["first_segments"] == 9
    # At the recordings' mean rate (D-6.20), the fused filter's field learned as the walk's median
    # (D-4.9; 7.95 before).
    assert n["median"] == pytest.approx(8.33, abs=0.3)
    assert n["long6_median"] < n["median"] and n["first_median"] > n["other_median"]
    assert n["walking_median"] > 2 * n["median"]  # the acceleration's walking direction is worse


def test_step_heading_table_sample_row_is_the_trackers_default():
    from pdr_lib.evaluation.walks import score_walks, track_walks
    from pdr_lib.heading.setup import setup_heading
    from pdr_lib.length import models as length_models
    from pdr_lib.studies.heading_corrections import ms_indoor_recordings
    from pdr_lib.track.step_config import StepConfig

    recordings = [r for n, r in sorted(ms_indoor_recordings().items())][:4]
    table = hb.step_heading_table(recordings, detectors=("chapter6",), min_route_m=0.0)
    table = table.set_index("step_heading")
    walks = track_walks(recordings, heading_source_for=lambda r: setup_heading(r).source(r),
                        step_config=StepConfig(length_models.default_model(length_models.DEFAULT_MODEL,
                                                                           None)))
    assert table.loc["sample", "fix p75_m"] == pytest.approx(
        score_walks(walks, fix_every=3, method="smooth")["error_m"].quantile(0.75), abs=1e-12)
    assert table.loc["sample", "no-fix long p75_m"] == pytest.approx(
        score_walks(walks)["error_m"].quantile(0.75), abs=1e-12)
    # averaging over the step or the stride changes the track, so the errors differ
    assert table.loc["step", "no-fix long p75_m"] != table.loc["sample", "no-fix long p75_m"]
