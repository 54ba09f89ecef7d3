"""The corrected streaming tracker (thesis ch. 6, corrected): steps, lengths, positions,
streaming = batch, bounded state, physical units at 20 and 100 Hz; and the track evaluation."""

import queue
import threading

import numpy as np
import pytest

from pdr_lib.conventions import STANDARD_GRAVITY
from pdr_lib.evaluation.track import (
    THESIS_ERRORS,
    bout_distances,
    checkpoint_errors,
    percentile_of,
    thesis_tables,
)
from pdr_lib.heading.sources import CompassHeading
from pdr_lib.io.recording import from_arrays
from pdr_lib.length.models import convert_K, fit_weinberg_K, weinberg
from pdr_lib.track.batch import calibrate_K, columns_of, iter_chunks, make_tracker, track
from pdr_lib.track.events import events_frame
from pdr_lib.track.params import TrackerParams
from pdr_lib.track.positions import position_at
from pdr_lib.track.tracker import Tracker, track_queue


def synthetic_walk(rate_hz=20.0, cadence_hz=1.8, walk_s=20.0, standing_s=3.0, heading_deg=30.0,
                   amplitude=3.0, horizontal=2.0, noise=0.05, seed=0):
    """Standing, then walking with a sinusoidal vertical acceleration (one trough per step), then standing.

    Returns the recording and the true step times (the troughs of a_z).
    """
    rng = np.random.default_rng(seed)
    t = np.arange(int(round((walk_s + 2 * standing_s) * rate_hz))) / rate_hz
    walking = (t >= standing_s) & (t < standing_s + walk_s)
    phase = 2 * np.pi * cadence_hz * (t - standing_s)
    az = STANDARD_GRAVITY + walking * amplitude * np.sin(phase) + rng.normal(0, noise, len(t))
    ax = walking * horizontal * np.sin(phase + 1.0) + rng.normal(0, noise, len(t))
    ay = walking * 0.3 * horizontal * np.sin(phase / 2) + rng.normal(0, noise, len(t))
    heading = np.broadcast_to(np.asarray(heading_deg, dtype=float), t.shape) % 360.0
    recording = from_arrays(t, np.column_stack((ax, ay, az)), meta={"rate_hz": rate_hz}, heading=heading)
    k = np.arange(int(walk_s * cadence_hz) + 1)
    troughs = standing_s + (0.75 + k) / cadence_hz
    return recording, troughs[troughs < standing_s + walk_s]


@pytest.mark.parametrize("rate_hz", [20.0, 100.0])
def test_one_step_per_cycle_at_the_true_times_at_20_and_100_hz(rate_hz):
    recording, truth = synthetic_walk(rate_hz=rate_hz)
    steps = track(recording).steps
    assert len(truth) - 1 <= len(steps) <= len(truth)
    nearest = np.abs(steps["t"].to_numpy()[:, None] - truth[None, :]).min(axis=1)
    # The smoothing lag is taken out of the step times: within one 20 Hz sample of the true troughs
    # (the last step, where walking stops and the smoothing window holds standing samples, within 2).
    assert nearest[:-1].max() <= 0.05 + 1e-9 and nearest.max() <= 0.1


def test_rate_does_not_change_the_result_much():
    distances = [track(synthetic_walk(rate_hz=r, noise=0.0)[0]).distance_m for r in (20.0, 100.0)]
    assert distances[1] == pytest.approx(distances[0], rel=0.02)


def test_positions_follow_the_heading_and_weinberg():
    recording, _ = synthetic_walk(heading_deg=30.0, noise=0.0)
    result = track(recording, TrackerParams(start_x=5.0, start_y=-2.0))
    steps = result.steps
    expected = weinberg(steps["vertical_range"], 0.95, "g")
    assert np.allclose(steps["length_m"], expected)
    # Range of a 3 m/s² sine is 6 m/s²: L = 0.95·(6/g)^¼.
    assert np.allclose(steps["length_m"], 0.95 * (6.0 / STANDARD_GRAVITY) ** 0.25, rtol=0.01)
    end = result.track[-1, 1:]
    assert np.arctan2(end[0] - 5.0, end[1] + 2.0) == pytest.approx(np.deg2rad(30.0))
    assert np.hypot(end[0] - 5.0, end[1] + 2.0) == pytest.approx(result.distance_m)


def test_heading_offset_and_declination_rotate_the_track():
    recording, _ = synthetic_walk(heading_deg=0.0, noise=0.0)
    east = track(recording, TrackerParams(heading_offset_deg=90.0)).track[-1, 1:]
    assert east[1] == pytest.approx(0.0, abs=1e-9) and east[0] > 10
    south = track(recording, declination_deg=180.0).track[-1, 1:]
    assert south[0] == pytest.approx(0.0, abs=1e-9) and south[1] < -10


def test_standing_still_gives_no_steps():
    recording, _ = synthetic_walk(walk_s=0.0, standing_s=30.0, noise=0.1)
    assert len(track(recording).steps) == 0


def test_no_horizontal_motion_means_no_counted_step():
    recording, _ = synthetic_walk(horizontal=0.0, noise=0.01)
    assert len(track(recording).steps) == 0
    assert len(track(recording, TrackerParams(min_horizontal_range=0.0)).steps) > 30


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("rate_hz", [20.0, 100.0])
def test_streaming_in_random_chunks_equals_batch_exactly(seed, rate_hz):
    recording, _ = synthetic_walk(rate_hz=rate_hz, heading_deg=np.linspace(350, 370, 1), noise=0.3, seed=seed)
    batch = track(recording).steps
    rng = np.random.default_rng(seed)
    tracker = make_tracker(recording)
    sizes = rng.integers(1, 97, size=len(recording.samples))
    events = []
    for chunk in iter_chunks(columns_of(recording), sizes):
        events += tracker.update(chunk)
    events += tracker.flush()
    streamed = events_frame(events)
    assert len(batch) > 20
    assert streamed.equals(batch)  # bit for bit, not approximately


def test_one_sample_at_a_time_equals_batch_with_a_turning_heading():
    recording, _ = synthetic_walk(heading_deg=0.0, noise=0.2, seed=3)
    turning = (np.arange(len(recording.samples)) * 1.5) % 360.0
    recording.samples["heading"] = turning
    batch = track(recording).steps
    tracker = make_tracker(recording)
    one_by_one = iter_chunks(columns_of(recording), [1] * len(turning))
    events = [e for chunk in one_by_one for e in tracker.update(chunk)]
    assert events_frame(events).equals(batch)


def _state_bytes(obj, seen=None):
    """Bytes of every numpy array reachable from ``obj``'s attributes."""
    seen = seen if seen is not None else set()
    if id(obj) in seen:
        return 0
    seen.add(id(obj))
    if isinstance(obj, np.ndarray):
        return obj.nbytes
    if isinstance(obj, (list, tuple)):
        return sum(_state_bytes(v, seen) for v in obj)
    if hasattr(obj, "__dict__"):
        return sum(_state_bytes(v, seen) for v in vars(obj).values())
    return 0


def test_state_stays_the_same_size_however_long_it_runs():
    recording, _ = synthetic_walk(walk_s=600.0, noise=0.2)
    tracker = make_tracker(recording)
    chunks = list(iter_chunks(columns_of(recording), [200] * 100000))
    n_steps = 0
    sizes = []
    for i, chunk in enumerate(chunks):
        n_steps += len(tracker.update(chunk))
        if i in (5, len(chunks) - 1):
            sizes.append(_state_bytes(tracker))
    assert n_steps > 1000
    assert sizes[0] == sizes[1] and sizes[0] < 10_000


def test_a_reader_thread_feeds_it_through_a_queue():
    recording, _ = synthetic_walk(noise=0.2)
    chunks = queue.Queue(maxsize=4)

    def reader():
        for chunk in iter_chunks(columns_of(recording), [7] * 1000):
            chunks.put(chunk)
        chunks.put(None)

    thread = threading.Thread(target=reader)
    thread.start()
    events = list(track_queue(make_tracker(recording), chunks))
    thread.join(timeout=10)
    assert events_frame(events).equals(track(recording).steps)


def test_tracker_needs_a_heading():
    recording = from_arrays(np.arange(10) / 20, np.zeros((10, 3)) + [0, 0, 9.8])
    with pytest.raises(ValueError, match="no heading"):
        Tracker(TrackerParams()).update(columns_of(recording))


def test_compass_heading_source_is_plugged_in():
    recording, _ = synthetic_walk(heading_deg=0.0, noise=0.0)
    west = track(recording, heading_source=CompassHeading(20.0, declination_deg=-90.0)).track[-1, 1:]
    assert west[0] < -10 and west[1] == pytest.approx(0.0, abs=1e-9)


# --- Weinberg and its units -----------------------------------------------------------------------

def test_K_in_g_and_in_m_s2_give_the_same_length():
    delta = np.array([2.0, 5.0, 9.0])
    K_ms2 = convert_K(0.95, "g", "m/s2")
    assert K_ms2 == pytest.approx(0.95 / STANDARD_GRAVITY ** 0.25)
    assert K_ms2 == pytest.approx(0.537, abs=0.001)
    assert np.allclose(weinberg(delta, 0.95, "g"), weinberg(delta, K_ms2, "m/s2"))
    assert convert_K(K_ms2, "m/s2", "g") == pytest.approx(0.95)
    assert fit_weinberg_K(delta, weinberg(delta, 0.7, "g").sum(), "g") == pytest.approx(0.7)
    # A turning step is shortened before K is fitted, as the tracker shortens it (31°: half length).
    turned = weinberg(delta, 0.7, "g") * np.array([1.0, 0.5, 1.0])
    assert fit_weinberg_K(delta, turned.sum(), "g", [0.0, 31.0, 0.0], 31.0) == pytest.approx(0.7)
    assert fit_weinberg_K(delta, turned.sum(), "g") < 0.7 * 0.9
    with pytest.raises(ValueError):
        weinberg(delta, 0.95, "mg")


# --- evaluation -----------------------------------------------------------------------------------

def test_thesis_tables_reproduce_the_printed_errors():
    table = thesis_tables()
    for point, printed in THESIS_ERRORS.items():
        assert table.loc[table.point == point, "error_m"].item() == pytest.approx(printed, abs=0.005)
    assert table["walked_m"].iloc[-1] == pytest.approx(99.41, abs=0.02)


def test_checkpoint_errors_use_the_position_after_the_last_completed_step():
    track_rows = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 1.0], [2.0, 1.0, 1.0]])
    assert position_at(track_rows, [0.5, 1.0, 1.9, 5.0]).tolist() == [[0, 0], [0, 1], [0, 1], [1, 1]]
    table = checkpoint_errors(track_rows, [{"t": 0.0, "x": 0, "y": 0}, {"t": 1.5, "x": 0, "y": 2},
                                           {"t": 3.0, "x": 2, "y": 2}])
    assert table["error_m"].tolist() == pytest.approx([0.0, 1.0, np.hypot(1, 1)])
    assert table["walked_m"].tolist() == pytest.approx([0.0, 2.0, 4.0])
    assert table["error_pct"].iloc[2] == pytest.approx(100 * np.hypot(1, 1) / 4)


def test_bout_distances_and_percentile():
    steps = events_frame([])
    steps = steps.reindex(range(4))
    steps["t"], steps["length_m"] = [1.0, 2.0, 3.0, 9.0], [0.5, 0.5, 0.5, 0.5]
    bouts = [{"start": 0.5, "end": 3.5, "length_m": 1.2, "step_times": [1, 2, 3]}]
    row = bout_distances(steps, bouts).iloc[0]
    assert row["steps"] == 3 and row["error_m"] == pytest.approx(0.3)
    assert row["error_pct"] == pytest.approx(25.0)
    assert percentile_of(2.0, [1, 2, 3, 4]) == 50.0


def test_calibrated_K_makes_the_known_walk_its_true_length():
    recording, truth = synthetic_walk(noise=0.1)
    K = calibrate_K(recording, 30.0)
    assert track(recording, TrackerParams(K=K)).distance_m == pytest.approx(30.0)
    assert 0.5 * 30.0 / len(truth) < K < 2.0 * 30.0 / len(truth) / 0.9


def test_calibrated_K_is_the_one_weinberg_fit_and_refuses_another_model():
    from pdr_lib.length.models import ConstantLength, fit_weinberg_K

    recording, _ = synthetic_walk(noise=0.1)
    params = TrackerParams(turn_half_deg=90.0)
    steps = track(recording, params).steps
    assert calibrate_K(recording, 30.0, params) == fit_weinberg_K(
        steps["vertical_range"], 30.0, "g", steps["turn_deg"], 90.0)
    with pytest.raises(ValueError, match="fits Weinberg's K"):
        calibrate_K(recording, 30.0, model=ConstantLength())


# --- the command line -----------------------------------------------------------------------------

def _write_walk(tmp_path, **kwargs):
    from pdr_lib.io.recording import write_recording

    recording, truth = synthetic_walk(**kwargs)
    recording.meta.update({"declination_deg": 90.0, "start": {"x": 10.0, "y": 20.0, "heading_deg": 0.0}})
    return write_recording(recording, tmp_path / "walk.csv"), truth


def test_pdr_track_json_uses_the_sidecar_start_and_declination(tmp_path, capsys):
    import json

    from pdr_lib.cli.main import main

    path, truth = _write_walk(tmp_path, heading_deg=0.0, noise=0.0)
    assert main(["track", str(path), "--json", "--K", "0.95"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"n_steps", "distance_m", "track", "heading", "step_length"}
    assert out["heading"]["source"] == "compass" and out["heading"]["declination_from"] == "sidecar"
    assert out["n_steps"] == len(out["track"]) - 1 >= len(truth) - 1
    assert out["track"][0][1:] == [10.0, 20.0]
    end = out["track"][-1]
    assert end[2] == pytest.approx(20.0, abs=1e-3) and end[1] > 20  # magnetic north + 90° = east
    assert out["distance_m"] == pytest.approx(end[1] - 10.0, abs=1e-3)
    assert main(["track", str(path), "--json", "--declination", "0", "--start", "0,0", "--K", "0.5"]) == 0
    north = json.loads(capsys.readouterr().out)
    assert north["track"][-1][1] == pytest.approx(0.0, abs=1e-3)
    assert north["distance_m"] == pytest.approx(out["distance_m"] * 0.5 / 0.95, rel=1e-3)


def test_pdr_track_faithful_and_bad_options(tmp_path, capsys):
    import json

    from pdr_lib.cli.main import main

    path, truth = _write_walk(tmp_path, cadence_hz=1.5, heading_deg=0.0, noise=0.0)
    assert main(["track", str(path), "--json", "--faithful", "--heading-offset", "-90"]) == 0
    out = json.loads(capsys.readouterr().out)
    # Declination +90° and offset −90° cancel: the port walks north from the sidecar's start.
    assert out["n_steps"] == len(truth) and out["track"][-1][1] == pytest.approx(10.0, abs=1e-3)
    assert out["track"][-1][2] > 40
    assert main(["track", str(path), "--start", "north"]) == 2
    assert "--start" in capsys.readouterr().err
    no_heading = tmp_path / "no_heading.csv"
    no_heading.write_text("t,ax,ay,az\n0,0,0,9.8\n0.05,0,0,9.8\n0.1,0,0,9.8\n")
    assert main(["track", str(no_heading)]) == 0  # distance only (tests/test_step_length.py)
    assert "no heading source" in capsys.readouterr().err
    assert main(["track", str(no_heading), "--faithful"]) == 2
    assert "'heading'" in capsys.readouterr().err


def test_pdr_track_on_a_written_simulated_walk_needs_no_options(tmp_path, capsys):
    import json

    from pdr_lib.cli.main import main
    from pdr_lib.simulate import simulate_walk, write_walk

    walk = simulate_walk(route="thesis", user="B", pace="normal", rate_hz=20.0, seed=1)
    path = tmp_path / "walk.csv"
    write_walk(walk, path)
    thesis = ["--K", "0.95", "--no-turn-shortening", "--detector", "chapter6"]  # the thesis's system (D-0.8)
    assert main(["track", str(path), "--json", *thesis]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["track"][0][1:] == [49.09, 21.14]  # checkpoint 1, from the sidecar
    # 144 true steps; chapter6 counts one more ~0.5 s after the last heel strike, where the walker
    # stops (D-S.10; before, the walker stopped at the heel strike and 144 were counted).
    assert out["n_steps"] == len(walk.recording.truth["step_times"]) + 1
    # The same track as the library with the sidecar's start and declination (CSV rounding aside).
    from pdr_lib.evaluation.track import IMPLEMENTATIONS, route_run

    expected = route_run(walk=walk)["results"][IMPLEMENTATIONS[1]].track[-1]  # on the compass column
    # The default heading is the self-calibrated magnetometer (ch. 4), the library's default too
    # (one rule, heading_setup.setup_heading); the chapter-6 comparison runs on the compass column.
    assert out["heading"]["source"] == "magnetometer" and out["heading"]["calibration"].startswith("self")
    cps = walk.recording.truth["checkpoints"]
    library = track(walk.recording, TrackerParams(K=0.95, turn_half_deg=None, start_x=cps[0]["x"],
                                                  start_y=cps[0]["y"])).track[-1]
    assert out["track"][-1] == pytest.approx(library.tolist(), abs=0.05)
    end = walk.recording.truth["checkpoints"][-1]
    auto_error = np.hypot(out["track"][-1][1] - end["x"], out["track"][-1][2] - end["y"])
    assert main(["track", str(path), "--json", "--heading", "compass", *thesis]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["track"][-1] == pytest.approx(expected.tolist(), abs=0.05)
    assert auto_error < 0.5 * np.hypot(expected[1] - end["x"], expected[2] - end["y"])
    assert main(["track", str(path), "--json", "--declination", "0", "--heading", "compass", *thesis]) == 0
    undeclined = json.loads(capsys.readouterr().out)["track"][-1]
    assert np.hypot(undeclined[1] - expected[1], undeclined[2] - expected[2]) > 0.5  # 3.61° turned
