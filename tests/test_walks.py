"""Whole walks scored at checkpoints (pdr_lib.evaluation.walks) and the `pdr evaluate` / `pdr track --fixes`
commands."""

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from pdr_lib.cli.main import main
from pdr_lib.evaluation.walks import (
    anchor,
    error_spread,
    evaluate_walk,
    leave_one_out_rotation,
    map_rotation,
    score_walks,
    steps_track,
    track_walks,
)
from pdr_lib.io.checkpoints import from_sidecar
from pdr_lib.io.recording import read_recording
from pdr_lib.paths import DATA
from pdr_lib.track.batch import track

WALK = DATA / "ms-indoor" / "5dd3ac0427889b0006b76db6.csv"


def run_pdr(*args):
    return subprocess.run([sys.executable, "-m", "pdr_lib", *args], capture_output=True, text=True)


def straight_steps(heading_deg, n=10, length=1.0):
    return pd.DataFrame({"t": np.arange(1.0, n + 1), "length_m": length, "heading_deg": heading_deg})


def test_anchor_moves_the_track_onto_the_first_checkpoint():
    track_ = steps_track(straight_steps(90.0), 0.0)  # due east: x grows
    assert track_[-1, 1] == pytest.approx(10.0) and track_[-1, 2] == pytest.approx(0.0, abs=1e-12)
    moved = anchor(track_, {"t": 0.5, "x": 5.0, "y": 7.0})
    np.testing.assert_allclose(moved[-1, 1:], [15.0, 7.0])


def test_heading_offset_turns_the_track_clockwise():
    track_ = steps_track(straight_steps(0.0), 0.0, heading_offset_deg=90.0)
    np.testing.assert_allclose(track_[-1, 1:], [10.0, 0.0], atol=1e-9)


def test_map_rotation_recovers_a_known_turn():
    checkpoints = [{"t": 0.0, "x": 0.0, "y": 0.0}, {"t": 10.0, "x": 10.0, "y": 0.0}]  # walked east
    steps = straight_steps(70.0)  # the compass says 70°: the map is turned 20° from it
    assert map_rotation([(steps, checkpoints)]) == pytest.approx(20.0)


@pytest.mark.parametrize("rotation", [-170.0, -35.0, 0.0, 20.0, 90.0, 179.0])
def test_map_rotation_turns_a_rotated_track_back_onto_the_map(rotation):
    """An L-shaped walk (east 10 m, then north 6 m) whose headings are all off by −rotation: the
    rotation is recovered from both legs, from the first leg alone, and by the floor's bearing error
    with the opposite sign; adding it puts the track's corners on the checkpoints."""
    from pdr_lib.evaluation.heading import floor_bearing_error, segment_bearings

    rng = np.random.default_rng(7)
    checkpoints = [{"t": 0.0, "x": 0.0, "y": 0.0}, {"t": 10.0, "x": 10.0, "y": 0.0},
                   {"t": 16.0, "x": 10.0, "y": 6.0}]
    true = np.where(np.arange(1.0, 17.0) <= 10.0, 90.0, 0.0)
    sway = rng.normal(0.0, 3.0, true.size)
    sway -= np.where(true == 90.0, sway[true == 90.0].mean(), sway[true == 0.0].mean())  # each leg's mean 0
    steps = pd.DataFrame({"t": np.arange(1.0, 17.0), "length_m": 1.0,
                          "heading_deg": (true - rotation + sway) % 360})
    assert map_rotation([(steps, checkpoints)]) == pytest.approx(rotation, abs=0.2)
    assert map_rotation([(steps, checkpoints[:2])]) == pytest.approx(rotation, abs=0.2)
    track_ = steps_track(steps, 0.0, heading_offset_deg=map_rotation([(steps, checkpoints)]))
    np.testing.assert_allclose(track_[[10, 16], 1:], [[10.0, 0.0], [10.0, 6.0]], atol=0.3)
    segments = segment_bearings(steps["t"], steps["heading_deg"], checkpoints, min_length_m=1.0)
    error = floor_bearing_error({"walk": segments})
    assert (error + rotation + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=3.0)


def test_map_rotation_needs_a_step_on_a_leg():
    checkpoints = [{"t": 0.0, "x": 0.0, "y": 0.0}, {"t": 10.0, "x": 10.0, "y": 0.0}]
    with pytest.raises(ValueError, match="no legs with steps"):
        map_rotation([(straight_steps(0.0).assign(t=20.0), checkpoints)])


def test_dead_reckoning_table_roles_and_errors():
    checkpoints = [{"name": "a", "t": 0.0, "x": 0.0, "y": 0.0}, {"name": "b", "t": 10.0, "x": 10.0, "y": 0.0},
                   {"name": "c", "t": 10.5, "x": 10.0, "y": 3.0}]
    evaluation = evaluate_walk(straight_steps(90.0), 0.0, checkpoints)
    assert list(evaluation.table["role"]) == ["start", "scored", "scored"]
    np.testing.assert_allclose(evaluation.table["error_m"], [0.0, 0.0, 3.0], atol=1e-9)
    summary = evaluation.checkpoint_summary
    assert summary["n_scored"] == 2 and summary["max_m"] == pytest.approx(3.0)


def test_fixes_are_not_scored():
    checkpoints = [{"t": float(t), "x": float(t), "y": 0.0} for t in range(0, 11, 2)]
    evaluation = evaluate_walk(straight_steps(90.0), 0.0, checkpoints, fixes=checkpoints[::3], method="snap")
    assert list(evaluation.table["role"]) == ["fix", "scored", "scored", "fix", "scored", "scored"]


def test_real_walks_fixes_beat_dead_reckoning():
    other = DATA / "ms-indoor" / "5dd3bbd344333f00067aa804.csv"
    walks = track_walks([read_recording(WALK), read_recording(other)])
    dead = error_spread(score_walks(walks))
    smooth = error_spread(score_walks(walks, fix_every=3, method="smooth"))
    assert smooth["p75_m"] < 0.5 * dead["p75_m"]
    rotation = leave_one_out_rotation(walks)
    assert set(rotation) == {w.name for w in walks} and all(abs(v) < 45 for v in rotation.values())


def test_pdr_evaluate_prints_the_tables_and_draws_the_figure(tmp_path, capsys):
    out = tmp_path / "walk.png"
    assert main(["evaluate", str(WALK), "--plot", str(out)]) == 0
    text = capsys.readouterr().out
    assert "Table 6.3.1" in text and "75th pct" in text and out.stat().st_size > 10_000
    assert text.count("scored") == 14 + 1  # 14 scored rows and the summary line


def test_pdr_evaluate_json_matches_the_library(capsys):
    # --detector chapter6: the library tracker's own steps (by default a phone gets band-peaks-bouts4).
    argv = ["evaluate", str(WALK), "--fix-every", "3", "--K", "0.95", "--no-turn-shortening",
            "--detector", "chapter6", "--json"]
    assert main(argv) == 0
    report = json.loads(capsys.readouterr().out)
    recording = read_recording(WALK)
    from pdr_lib.heading.setup import setup_heading

    setup = setup_heading(recording)  # --heading auto, as pdr track: the best source the recording has
    result = track(recording, heading_source=setup.source(recording))
    checkpoints = from_sidecar(recording.truth)
    expected = evaluate_walk(result.steps, result.start_t, checkpoints, checkpoints[::3],
                             "smooth").checkpoint_summary
    assert report["heading"] == setup.summary()
    assert report["method"] == "smooth"  # the default: a recorded walk is finished
    assert report["summary"]["p75_m"] == pytest.approx(expected["p75_m"], abs=1e-3)
    assert set(report["compare"]) == {"dead reckoning", "filter", "snap"}
    assert report["checkpoints"][1]["role"] == "scored" and report["checkpoints"][0]["error_pct"] is None


def test_pdr_evaluate_with_a_students_checkpoint_file(tmp_path, capsys):
    cps = from_sidecar(read_recording(WALK).truth)[:4]
    path = tmp_path / "cp.csv"
    path.write_text("name,x,y,t\n" + "".join(f"p{i},{c['x']},{c['y']},{c['t']}\n" for i, c in enumerate(cps)))
    assert main(["evaluate", str(WALK), "--checkpoints", str(path), "--step-length", "0.7", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert [row["name"] for row in report["checkpoints"]] == ["p0", "p1", "p2", "p3"]


@pytest.mark.parametrize("content, extra, message", [
    ("name,x,y,t\na,0,0,0\nb,zero,0,1\n", [], "line 3: field 'x'"),
    ("name,x,y,t\na,0,0,0\nb,1,0,999\n", [], "checkpoint 2 (b): field 't' = 999.0 s is outside"),
    ("name,x,y,t\na,0,0,0\nb,1,0,5\n", ["--fix-every", "1"], "--fix-every must be 2 or more"),
    ("name,x,y,t\na,0,0,0\nb,1,0,5\n", ["--step-length", "-1"], "--step-length must be a positive number"),
])
def test_pdr_evaluate_bad_input_is_one_line(tmp_path, content, extra, message):
    path = tmp_path / "cp.csv"
    path.write_text(content)
    result = run_pdr("evaluate", str(WALK), "--checkpoints", str(path), *extra)
    assert result.returncode == 2 and result.stdout == ""
    assert len(result.stderr.strip().splitlines()) == 1 and message in result.stderr
    assert "Traceback" not in result.stderr


def test_pdr_evaluate_without_checkpoints_says_so():
    result = run_pdr("evaluate", str(DATA / "oxford" / "user2_bag.csv"))
    assert result.returncode == 2 and "no checkpoints: give --checkpoints FILE" in result.stderr


def test_pdr_track_with_fixes_is_in_the_fixes_frame(tmp_path, capsys):
    cps = from_sidecar(read_recording(WALK).truth)
    fixes = [{"t": c["t"], "x": c["x"], "y": c["y"]} for c in cps[::3]]
    path = tmp_path / "fixes.json"
    path.write_text(json.dumps(fixes))
    # A phone's default detector (band-peaks-bouts4): its last step before the first fix lies 0.09 m
    # from it (0.07 m with chapter6; 0.94 m with bouts of 8, which leave that walk's first leg without
    # a step): a frame check needs a step close to the fix.
    assert main(["track", str(WALK), "--fixes", str(path), "--json"]) == 0
    rows = np.array(json.loads(capsys.readouterr().out)["track"])
    at_first = rows[rows[:, 0] <= fixes[0]["t"]][-1]
    assert np.hypot(at_first[1] - fixes[0]["x"], at_first[2] - fixes[0]["y"]) < 0.5
    bad = tmp_path / "bad.json"
    bad.write_text('[{"t": 0, "x": 1}]')
    result = run_pdr("track", str(WALK), "--fixes", str(bad))
    assert result.returncode == 2 and "fix 1: field 'y' must be a finite number" in result.stderr


@pytest.mark.parametrize("up_axis", [2, 1])  # upright, and rolled onto its side (gravity along y)
def test_relative_yaw_turns_clockwise_for_a_negative_rate_about_up(up_axis):
    from pdr_lib.evaluation.walks import relative_yaw_deg
    from pdr_lib.io.recording import Recording

    t = np.arange(0, 10.0001, 0.02)
    columns = {"t": t, **{k: np.zeros_like(t) for k in ("ax", "ay", "az", "gx", "gy", "gz")}}
    columns["a" + "xyz"[up_axis]] = np.full_like(t, 9.81)
    columns["g" + "xyz"[up_axis]] = np.full_like(t, 0.1)  # counter-clockwise seen from above
    yaw = relative_yaw_deg(Recording(pd.DataFrame(columns)), [0.0, 5.0, 10.0])
    np.testing.assert_allclose(yaw, [0.0, -np.rad2deg(0.5), -np.rad2deg(1.0)], atol=1e-6)


def test_compass_and_gyro_agree_on_the_legs_of_real_walks():
    from pdr_lib.evaluation.walks import leg_deviations

    recordings = [read_recording(WALK), read_recording(DATA / "ms-indoor" / "5dd3a32544333f00067aa5ab.csv")]
    legs = leg_deviations(track_walks(recordings), recordings)
    assert len(legs) == 27
    assert np.corrcoef(legs["compass_deg"], legs["gyro_deg"])[0, 1] > 0.7


def test_evaluate_offers_the_heading_options_of_track():
    import argparse

    from pdr_lib.cli.commands import evaluate, track

    def heading_options(command):
        parser = argparse.ArgumentParser()
        command.add_arguments(parser)
        return {a.dest: (a.choices, a.default) for a in parser._actions
                if a.dest in ("heading", "calibration", "lat", "lon", "date")}

    assert heading_options(evaluate) == heading_options(track)
    assert heading_options(evaluate)["heading"][1] == "auto"


def test_track_walks_takes_any_heading_source():
    from pdr_lib.heading.sources import MagnetometerHeading

    recording = read_recording(WALK)
    plain = track_walks([recording])[0]
    turned = track_walks([recording], heading_source_for=lambda r: MagnetometerHeading(r.rate_hz,
                                                                                       declination_deg=90.0))[0]
    assert len(turned.steps) == len(plain.steps)
    difference = (turned.steps["heading_deg"] - plain.steps["heading_deg"]) % 360
    np.testing.assert_allclose(difference, 90.0, atol=1e-6)


@pytest.mark.parametrize("command", ["track", "evaluate"])
@pytest.mark.parametrize("fixes, message", [
    ([{"t": 999.0, "x": 0.0, "y": 0.0}], "fix 1: field 't' = 999.0 s is outside the recording"),
    ([], "no fixes in the list"),
])
def test_fixes_the_recording_cannot_use_are_one_line_errors(tmp_path, command, fixes, message):
    path = tmp_path / "fixes.json"
    path.write_text(json.dumps(fixes))
    result = run_pdr(command, str(WALK), "--fixes", str(path))
    assert result.returncode == 2 and message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.stderr


def test_plot_into_a_missing_folder_is_one_line(tmp_path):
    result = run_pdr("evaluate", str(WALK), "--plot", str(tmp_path / "no" / "such" / "walk.png"))
    assert result.returncode == 2 and "--plot" in result.stderr and "Traceback" not in result.stderr
