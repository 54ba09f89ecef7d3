"""The command line says how good its answer is: reference steps, F1, true distance, checkpoint errors;
off-placement warnings; --plot/--csv outputs; defaults in --help; simulator files exact."""

import json

import numpy as np
import pandas as pd
import pytest

from pdr_lib.cli.main import main
from pdr_lib.evaluation.accuracy import placement_warning, track_placement_warning, worn_on
from pdr_lib.evaluation.steps import score_recording
from pdr_lib.io.recording import read_recording
from pdr_lib.paths import DATA
from pdr_lib.simulate import read_walk, simulate_walk
from pdr_lib.steps import DETECTORS
from pdr_lib.track.thesis_port import ThesisOptions, run_port

FOOT = DATA / "gaitmap" / "left_foot.csv"
WAIST = DATA / "mobgap" / "HA-001-Test5-Trial1.csv"


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim") / "walk.csv"
    assert main(["simulate", "--seed", "1", "--out", str(out)]) == 0
    return out


def _json(args, capsys):
    assert main([*args, "--json"]) == 0
    captured = capsys.readouterr()
    return json.loads(captured.out), captured.err


def test_simulated_file_reads_back_bit_for_bit(simulated):
    walk = simulate_walk(route="thesis", user="B", pace="normal", rate_hz=20.0, seed=1)
    back = read_walk(simulated).recording
    columns = list(walk.recording.samples.columns)
    assert np.array_equal(back.samples[columns].to_numpy(), walk.recording.samples[columns].to_numpy())


def test_faithful_track_of_the_file_equals_the_walk_in_memory(simulated, capsys):
    walk = simulate_walk(route="thesis", user="B", pace="normal", rate_hz=20.0, seed=1)
    meta = walk.recording.meta
    options = ThesisOptions(start_x=meta["start"]["x"], start_y=meta["start"]["y"],
                            heading_offset_deg=meta["declination_deg"])
    in_memory = run_port(walk.recording, options)
    summary, _ = _json(["track", "--faithful", str(simulated)], capsys)
    assert summary["n_steps"] == len(in_memory.steps)
    assert summary["distance_m"] == pytest.approx(in_memory.distance_m, abs=1e-4)


def test_track_reports_true_distance_and_checkpoint_errors(simulated, capsys):
    summary, _ = _json(["track", str(simulated)], capsys)
    accuracy = summary["accuracy"]
    assert accuracy["distance"]["true_m"] == pytest.approx(99.42, abs=0.01)
    assert accuracy["distance"]["error_m"] == pytest.approx(summary["distance_m"] - 99.42, abs=0.01)
    points = accuracy["checkpoints"]
    assert [p["point"] for p in points] == [1, 2, 3, 4, 5] and points[0]["error_m"] == 0.0
    assert all(p["error_m"] > 0 for p in points[1:])
    assert main(["track", str(simulated)]) == 0
    text = capsys.readouterr().out
    assert "true distance 99.42 m" in text and "checkpoint errors" in text


def test_track_on_mobgap_reports_distance_inside_bouts(capsys):
    summary, _ = _json(["track", str(DATA / "mobgap" / "HA-001-Test11-Trial1.csv")], capsys)
    bouts = read_recording(DATA / "mobgap" / "HA-001-Test11-Trial1.csv").truth["walking_bouts"]
    assert summary["accuracy"]["bouts"]["n"] == len(bouts)
    true_m = sum(b["length_m"] for b in bouts)
    assert summary["accuracy"]["bouts"]["true_m"] == pytest.approx(true_m, abs=1e-3)


def test_track_reports_the_reference_step_count_as_steps_does(capsys):
    oxford = DATA / "oxford" / "user1_bag.csv"
    summary, _ = _json(["track", str(oxford)], capsys)
    recording = read_recording(oxford)
    steps = summary["accuracy"]["steps"]
    assert steps["reference_steps"] == recording.truth["n_steps"] == 346
    assert steps["detected_in_scope"] == summary["n_steps"]  # the whole file is the reference's scope
    assert steps["count_error"] == summary["n_steps"] - 346
    waist, _ = _json(["track", str(DATA / "mobgap" / "HA-001-Test11-Trial1.csv")], capsys)
    assert waist["accuracy"]["steps"]["scope"] == "bouts"
    assert waist["accuracy"]["steps"]["detected_in_scope"] < waist["n_steps"]  # steps outside bouts drop out
    assert main(["track", str(oxford)]) == 0
    assert "reference: 346 steps over the whole file" in capsys.readouterr().out
    ms_indoor = sorted((DATA / "ms-indoor").glob("*.csv"))[0]
    assert "steps" not in _json(["track", str(ms_indoor)], capsys)[0]["accuracy"]  # no reference steps


def test_checkpoints_far_from_the_start_are_not_scored(capsys):
    path = sorted((DATA / "ms-indoor").glob("*.csv"))[0]
    summary, _ = _json(["track", str(path)], capsys)
    skipped = summary["accuracy"]["checkpoints_skipped"]
    assert skipped["start_offset_m"] > 1.0 and "checkpoints" not in summary["accuracy"]


def test_steps_reports_reference_count_error_and_f1(capsys):
    summary, _ = _json(["steps", str(WAIST), "--method", "zero-crossing"], capsys)
    recording = read_recording(WAIST)
    expected = score_recording(DETECTORS["zero-crossing"]().detect(recording).times, recording)
    accuracy = summary["accuracy"]
    assert accuracy["reference_steps"] == expected.n_reference == 9
    assert accuracy["f1"] == pytest.approx(expected.f1, abs=1e-4)
    assert accuracy["count_error"] == expected.n_detected - expected.n_reference


def test_waist_method_on_a_foot_says_so(capsys):
    summary, err = _json(["steps", str(FOOT), "--method", "peak"], capsys)
    assert "waist method" in err and "foot" in err
    assert summary["accuracy"]["reference_steps"] == 28
    _, err = _json(["steps", str(FOOT), "--method", "combined"], capsys)
    assert "warning" not in err
    _, err = _json(["steps", str(WAIST), "--method", "combined"], capsys)
    assert "foot method" in err
    assert "on a foot" in track_placement_warning(read_recording(FOOT).meta)
    assert track_placement_warning(read_recording(WAIST).meta) is None


def test_placement_words():
    assert worn_on({"placement": "right foot (shoe-mounted)"}) == "foot"
    assert worn_on({"placement": "trouser front pocket"}) == "body"
    assert worn_on({}) is None and placement_warning("peak", {}) is None


def test_plot_and_csv_are_written_and_byte_stable(simulated, tmp_path, capsys):
    first, second = tmp_path / "a.png", tmp_path / "b.png"
    for out in (first, second):
        assert main(["track", str(simulated), "--plot", str(out), "--csv", str(tmp_path / "t.csv")]) == 0
    assert first.read_bytes() == second.read_bytes() and first.read_bytes().startswith(b"\x89PNG")
    steps = pd.read_csv(tmp_path / "t.csv")
    capsys.readouterr()
    summary, _ = _json(["track", str(simulated)], capsys)
    assert list(steps.columns) == ["t", "length_m", "heading_deg", "x", "y"]
    assert len(steps) == summary["n_steps"]
    assert steps.length_m.sum() == pytest.approx(summary["distance_m"], abs=1e-3)
    assert main(["steps", str(WAIST), "--plot", str(tmp_path / "s.png")]) == 0
    assert (tmp_path / "s.png").read_bytes().startswith(b"\x89PNG")


def test_plot_into_a_missing_directory_is_one_clear_line(tmp_path, capsys):
    assert main(["steps", str(WAIST), "--plot", str(tmp_path / "nope" / "s.png")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "does not exist" in err


@pytest.mark.parametrize("command", ["steps", "track", "simulate"])
def test_help_shows_defaults(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    text = " ".join(capsys.readouterr().out.split())  # argparse wraps lines anywhere
    assert "(default: " in text
    if command == "track":
        # The step-length model's default (chapter 5); --K selects Weinberg, its unit defaults to g.
        assert "(default: zijlstra" in text and "(default: g)" in text
    if command == "simulate":
        assert "Froude" in text and "(default: normal)" in text


def test_no_step_detected_where_the_reference_has_steps_is_said_not_a_traceback(tmp_path, capsys):
    """Band-peaks with bouts of 8 on a foot at 10 Hz finds no step among the 29 reference steps:
    precision is 0 / 0 (null in --json), and the text says so (it once raised a TypeError)."""
    from pdr_lib.io.recording import resample_uniform, write_recording

    path = tmp_path / "foot10.csv"
    write_recording(resample_uniform(read_recording(DATA / "gaitmap" / "right_foot.csv"), 10.0), path)
    assert main(["steps", str(path), "--method", "band-peaks-bouts"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[1:] == ["  reference: 29 steps from the first to the last reference step; detected there 0 "
                       "(-29, -100.0 %)",
                       "  F1 0.000: no step detected there (precision undefined, recall 0.000)"]
    accuracy = _json(["steps", str(path), "--method", "band-peaks-bouts"], capsys)[0]["accuracy"]
    assert accuracy["precision"] is None and accuracy["f1"] == 0.0 and accuracy["detected_in_scope"] == 0


def test_accuracy_starts_where_the_truth_starts(simulated, tmp_path, capsys):
    """A GetSensorData walker reaches the first surveyed point a minute into the log: its position
    before then is unknown. Here the simulated walk's truth starts at checkpoint 2, placed at the
    origin (the default start, as POSI's first point is): ``pdr track`` once scored the track from the
    recording's start, ``pdr evaluate`` from the checkpoint; now both start at the checkpoint."""
    meta = json.loads(simulated.with_suffix(".json").read_text(encoding="utf-8"))
    later = meta["truth"]["checkpoints"][1:]
    x0, y0 = later[0]["x"], later[0]["y"]
    meta["truth"] = {"checkpoints": [dict(c, x=c["x"] - x0, y=c["y"] - y0) for c in later]}
    meta.pop("start", None)
    walk = tmp_path / "late.csv"
    walk.write_bytes(simulated.read_bytes())
    walk.with_suffix(".json").write_text(json.dumps(meta), encoding="utf-8")
    track, _ = _json(["track", str(walk)], capsys)
    scored = track["accuracy"]["checkpoints"]
    assert track["accuracy"]["scored_from"]["t"] == pytest.approx(later[0]["t"], abs=1e-3)
    assert track["accuracy"]["scored_from"]["moved_m"] > 5.0  # the walk to checkpoint 2, ≈ 10 m
    evaluated, _ = _json(["evaluate", str(walk)], capsys)
    assert scored[0]["error_m"] == 0.0
    assert [p["error_m"] for p in scored] == pytest.approx([r["error_m"] for r in evaluated["checkpoints"]],
                                                           abs=1e-3)
    assert main(["track", str(walk)]) == 0
    assert "scored from checkpoint 1, passed at t = " in capsys.readouterr().out
    plot = tmp_path / "late.png"
    assert main(["track", str(walk), "--plot", str(plot)]) == 0 and plot.stat().st_size > 0
