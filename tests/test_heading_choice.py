"""The one automatic heading rule (heading_setup.setup_heading, D-4.9): a bad magnetometer is left
out with one stderr line, a self-calibration is kept only when it passes its test on the walk, the
recording's heading column is taken when the magnetometer is suspect, and the library's track()
follows the same rule as pdr track."""

import json

import numpy as np
import pytest

from pdr_lib.cli.main import main
from pdr_lib.conventions import wrap_degrees_signed
from pdr_lib.heading import setup as heading_setup
from pdr_lib.heading.magcal import Calibration
from pdr_lib.heading.setup import calibration_test, magnetometer_fault, setup_heading
from pdr_lib.io.recording import Recording, ensure_uniform, write_recording
from pdr_lib.studies.heading_defaults import stress_walk, walk_errors
from pdr_lib.track.batch import columns_of, track


def _calm_walk(seed=5):
    recording, truth = stress_walk(seed, burst_rad_s=0.0, handled_field_uT=0.0, extra_disturbances=0)
    return ensure_uniform(recording), truth


def _with(recording, **columns):
    samples = recording.samples.copy()
    for name, values in columns.items():
        samples[name] = values
    return Recording(samples, recording.meta)


def _faulty(recording, kind):
    n = len(recording.samples)
    mag = recording.samples[["mx", "my", "mz"]].to_numpy(float)
    if kind == "dead":
        mag = np.zeros((n, 3))
    elif kind == "constant":
        mag = np.tile(mag[0], (n, 1))
    else:  # saturated: mx clipped at ±20 µT for most of the walk
        mag[:, 0] = np.clip(mag[:, 0] * 4.0, -20.0, 20.0)
    return _with(recording, mx=mag[:, 0], my=mag[:, 1], mz=mag[:, 2])


def test_magnetometer_faults_are_named_and_a_healthy_one_passes():
    recording, _ = _calm_walk()
    assert magnetometer_fault(recording.samples) is None
    assert magnetometer_fault(_faulty(recording, "dead").samples).startswith("dead")
    assert magnetometer_fault(_faulty(recording, "constant").samples).startswith("constant")
    assert magnetometer_fault(_faulty(recording, "saturated").samples).startswith("saturated (mx")
    nan = _with(recording, mx=np.full(len(recording.samples), np.nan))
    assert magnetometer_fault(nan.samples).startswith("dead")


@pytest.mark.parametrize("kind", ["dead", "constant", "saturated"])
def test_a_bad_magnetometer_gives_one_line_and_the_gyroscope_relative_to_the_start(tmp_path, capsys, kind):
    recording, truth = _calm_walk()
    path = write_recording(_faulty(recording, kind), tmp_path / "walk.csv")
    assert main(["track", str(path), "--json"]) == 0
    captured = capsys.readouterr()
    heading = json.loads(captured.out)["heading"]
    assert heading["source"] == "gyro" and heading["reason"].startswith(f"the magnetometer is {kind}")
    lines = [line for line in captured.err.splitlines() if "magnetometer is" in line]
    assert len(lines) == 1 and "relative to the start" in lines[0] and "Traceback" not in captured.err
    # Relative to the start: the sidecar's start heading at the first sample, then the gyro's turns.
    setup = setup_heading(_faulty(recording, kind))
    gyro = setup.source(recording).update(columns_of(recording))
    assert gyro[0] == pytest.approx(recording.meta["start"]["heading_deg"], abs=1e-9)
    start_offset = float(truth["heading_deg"].iloc[0]) - gyro[0]
    drift = walk_errors(recording, truth, gyro + start_offset)
    assert np.median(drift) < 30  # a 0.5°/s bias over 90 s, not a silent north


def test_the_gyro_source_by_name_and_its_missing_columns(tmp_path, capsys):
    recording, _ = _calm_walk()
    path = write_recording(recording, tmp_path / "walk.csv")
    assert main(["track", str(path), "--json", "--heading", "gyro"]) == 0
    assert json.loads(capsys.readouterr().out)["heading"]["source"] == "gyro"
    plain = tmp_path / "plain.csv"
    plain.write_text("t,ax,ay,az,heading\n0,0,0,9.8,10\n0.05,0,0,9.8,10\n0.1,0,0,9.8,10\n")
    assert main(["track", str(plain), "--heading", "gyro"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--heading gyro needs the column(s) gx, gy, gz" in err[0]


def test_the_fused_heading_on_a_dead_magnetometer_is_refused_unless_asked_for():
    recording, _ = _calm_walk()
    dead = _faulty(recording, "dead")
    assert setup_heading(dead).name == "gyro"
    asked = setup_heading(dead, "fused-smoothed")
    assert asked.name == "fused-smoothed" and "dead" in asked.reason


def test_a_self_calibration_is_kept_only_when_it_passes_its_test(monkeypatch):
    recording, _ = _calm_walk()
    cols = columns_of(recording)
    turns = heading_setup.gyro_turns(cols, recording.rate_hz)
    kept, why, evidence = calibration_test(recording, Calibration.identity(2), cols, turns)
    assert not kept and "does not shrink" in why  # the identity shrinks nothing
    wrong = Calibration(np.array([25.0, -10.0]), np.eye(2), "circle")  # a hard iron that is not there
    kept, why, evidence = calibration_test(recording, wrong, cols, turns)
    assert not kept and evidence["spread_after_pct"] > evidence["spread_before_pct"]
    # Wired into the choice: a fit that fails its test is refused, and the reason says why.
    monkeypatch.setattr(heading_setup, "self_calibration", lambda recording: wrong)
    setup = setup_heading(recording)
    assert setup.calibration is None and setup.calibration_from.startswith("none (self-calibration refused")
    # Asked for, it is still tested: --calibration self fits the walk, the test decides (D-4.9).
    asked = setup_heading(recording, calibration="self")
    assert asked.calibration is None and "refused" in asked.calibration_from


def test_drift_disagreement_sees_a_heading_dependent_error_and_not_the_gyroscope_s_bias():
    t = np.arange(0.0, 120.0, 0.02)
    turns = 12.0 * t  # a walker going round four times
    # The gyroscope's unknown start and constant bias: a line in time, removed.
    assert heading_setup.drift_disagreement(turns + 40.0 + 0.5 * t, turns, t) < 1e-6
    # A hard iron's once-per-turn error of 10°: seen whatever the wrap.
    wrong = (turns + 40.0 + 10.0 * np.sin(np.deg2rad(turns))) % 360.0
    assert 5.0 < heading_setup.drift_disagreement(wrong, turns, t) < 10.0


def test_a_calibration_whose_five_second_turns_agree_but_whose_heading_does_not_is_refused():
    # Stress walk 12 (handled start, anomalies): the ellipse fit's 5 s turns agree a little better
    # with the gyroscope's (5.7° -> 5.6°), its heading over the walk much worse (4.6° -> 16.5°): the
    # fit is refused, and the smoothed fused heading is better for it.
    recording, truth = stress_walk(12)
    recording = ensure_uniform(recording)
    setup = setup_heading(recording)
    assert setup.calibration is None and "over the walk" in setup.calibration_from
    evidence = setup.evidence
    assert evidence["turns_after_deg"] < evidence["turns_before_deg"]
    assert evidence["gyro_after_deg"] > evidence["gyro_before_deg"] + 5.0
    cols = columns_of(recording)
    default = np.median(walk_errors(recording, truth, setup.source(recording).update(cols)))
    forced = heading_setup.SmoothedFusedHeading(recording.rate_hz, setup.declination_deg,
                                               calibration=heading_setup.self_calibration(recording))
    forced_error = np.median(walk_errors(recording, truth, forced.fit(cols).update(cols)))
    assert default < forced_error - 2.0


def test_a_real_hard_iron_is_calibrated_and_kept():
    recording, truth = _calm_walk()
    mag = recording.samples[["mx", "my", "mz"]].to_numpy(float) + np.array([12.0, -8.0, 5.0])
    iron = _with(recording, mx=mag[:, 0], my=mag[:, 1], mz=mag[:, 2])
    setup = setup_heading(iron)
    assert setup.calibration is not None and setup.calibration_from.startswith("self")
    assert setup.evidence["spread_after_pct"] < 0.5 * setup.evidence["spread_before_pct"]


def test_the_heading_column_is_taken_when_the_magnetometer_is_suspect():
    recording, truth = _calm_walk()
    truth_deg = np.interp(recording.t, truth["t"], np.rad2deg(np.unwrap(np.deg2rad(truth["heading_deg"]))))
    declination = recording.meta["declination_deg"]
    column = (truth_deg - declination) % 360.0  # a phone's own heading: magnetic, cw from north
    good = _with(recording, heading=column)
    setup = setup_heading(good)
    assert setup.name == "fused-smoothed" and "heading column passed over" in setup.reason
    # A hard iron larger than the horizontal field: the walk cannot be self-calibrated (its field
    # does not go round (0, 0)) and the magnetometer's turns are bent; the walk turns every 4 m.
    legs = [(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (8.0, 4.0), (8.0, 0.0), (12.0, 0.0), (12.0, 4.0), (16.0, 4.0),
            (16.0, 0.0), (20.0, 0.0), (20.0, 4.0), (24.0, 4.0)]
    zigzag, zigzag_truth = stress_walk(5, burst_rad_s=0.0, handled_field_uT=0.0, extra_disturbances=0,
                                       route=legs)
    zigzag = ensure_uniform(zigzag)
    mag = zigzag.samples[["mx", "my", "mz"]].to_numpy(float) + np.array([30.0, -20.0, 5.0])
    z_truth = np.interp(zigzag.t, zigzag_truth["t"],
                        np.rad2deg(np.unwrap(np.deg2rad(zigzag_truth["heading_deg"]))))
    rng = np.random.default_rng(3)
    bent = _with(zigzag, mx=mag[:, 0], my=mag[:, 1], mz=mag[:, 2],
                 heading=(z_truth - declination + rng.normal(0, 1.0, len(z_truth))) % 360.0)
    setup = setup_heading(bent)
    assert setup.calibration is None and "round" in setup.calibration_from
    assert setup.name == "compass" and "more than 2 ×" in setup.reason and "over the walk" in setup.reason
    error = np.abs(wrap_degrees_signed(setup.source(bent).update(columns_of(bent)) - z_truth))
    assert np.median(error) < 3


def test_a_magnetometer_that_wobbles_is_not_suspect_when_its_heading_over_the_walk_is_right():
    # The field turns ±12° about the vertical every 4 s (a swinging phone's own wobble): its 5 s
    # changes disagree with the gyroscope's by far more than the heading column's, yet over the walk
    # it is no worse than the column, which carries a slow 15° once-per-turn error of its own. The
    # fused filter takes its turns from the gyroscope: it is kept (the 5 s rule took the column).
    from pdr_lib.signal.filters import MovingSum, samples_for
    from pdr_lib.studies.heading_defaults import rotate_about

    recording, truth = _calm_walk()
    t = recording.t
    acc = recording.samples[["ax", "ay", "az"]].to_numpy(float)
    gravity, _ = MovingSum(samples_for(1.0, recording.rate_hz), width=3).update(acc)
    up = gravity / np.linalg.norm(gravity, axis=1, keepdims=True)
    mag = rotate_about(recording.samples[["mx", "my", "mz"]].to_numpy(float), up,
                       np.deg2rad(12.0) * np.sin(2 * np.pi * t / 4.0))
    truth_deg = np.interp(t, truth["t"], np.rad2deg(np.unwrap(np.deg2rad(truth["heading_deg"]))))
    column = (truth_deg - recording.meta["declination_deg"] + 15.0 * np.sin(np.deg2rad(truth_deg))) % 360.0
    wobbly = _with(recording, mx=mag[:, 0], my=mag[:, 1], mz=mag[:, 2], heading=column)
    setup = setup_heading(wobbly, calibration="none")
    evidence = setup.evidence
    assert evidence["magnetometer_turns_deg"] > 2 * evidence["compass_turns_deg"]  # the 5 s rule's column
    assert setup.name == "fused-smoothed" and "heading column passed over" in setup.reason
    fused = np.abs(wrap_degrees_signed(setup.source(wobbly).update(columns_of(wobbly)) - truth_deg))
    column_error = np.abs(wrap_degrees_signed(column + recording.meta["declination_deg"] - truth_deg))
    assert np.percentile(fused, 90) < np.percentile(column_error, 90)  # the column's worst legs


def test_the_library_track_uses_pdr_tracks_heading(tmp_path, capsys):
    recording, _ = _calm_walk()
    path = write_recording(recording, tmp_path / "walk.csv")
    assert main(["track", str(path), "--json", "--no-turn-shortening"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["heading"]["source"] == setup_heading(recording).name == "fused-smoothed"
    from pdr_lib.cli.commands import track as track_command

    library = track(recording, heading="auto").steps["heading_deg"].to_numpy()
    by_setup = track(recording, heading_source=setup_heading(recording).source(recording))
    assert np.allclose(library, by_setup.steps["heading_deg"].to_numpy())
    assert track_command is not None


def test_a_walk_there_and_back_without_a_gyroscope_refuses_its_self_calibration():
    # 10 m, U-turn, 10 m (the simulator's belt walk, no gyroscope): the field is sampled in two
    # opposite directions only, so a circle through them is not determined and the fit is refused,
    # naming the unsampled azimuth (D-4.11); the thesis route goes round and keeps its fit.
    from pdr_lib.heading.magcal import dwelt_coverage, walk_points
    from pdr_lib.simulate import simulate_walk

    route = [(0.0, 0.0), (0.0, 10.0), (0.3, 10.0), (0.3, 0.0)]
    there_and_back = ensure_uniform(simulate_walk(route, "B", "normal", 100.0, 12).recording)
    assert "gx" not in there_and_back.samples.columns
    setup = setup_heading(there_and_back, calibration="self")
    assert setup.calibration is None and "unsampled" in setup.calibration_from
    assert setup.evidence["empty_arc_deg"] >= heading_setup.MAX_EMPTY_ARC_DEG
    thesis = ensure_uniform(simulate_walk("thesis", "B", "normal", 20.0, 12).recording)
    kept = setup_heading(thesis, calibration="self")
    assert kept.calibration is not None and kept.calibration_from.startswith("self")
    assert kept.evidence["empty_arc_deg"] < heading_setup.MAX_EMPTY_ARC_DEG
    # The measure itself: sectors held for a second, the widest arc between them.
    sectors, empty = dwelt_coverage(walk_points(thesis), thesis.rate_hz)
    assert sectors >= 4 and empty <= 90.0
    assert dwelt_coverage(np.array([[1.0, 0.0]] * 30 + [[-1.0, 0.0]] * 30), 20.0) == (2, 150.0)
