"""Command line of chapter 4: pdr track --heading/--profile/--lat --lon --date, pdr calibrate compass."""

import json

import numpy as np
import pytest

from pdr_lib.cli.main import main
from pdr_lib.conventions import STANDARD_GRAVITY, rotation_body_to_map
from pdr_lib.heading.magcal import distort
from pdr_lib.io.recording import from_arrays, write_recording

FIELD_MAP = np.array([0.0, 26.5, -37.2])
OFFSET = np.array([6.0, -5.0, 3.0])


def _turn(path, seconds=40.0, rate=50.0, with_gyro=False, offset=OFFSET):
    """A slow turn in place (one full circle every 20 s), sensor level, with hard iron."""
    t = np.arange(int(seconds * rate)) / rate
    heading = (18.0 * t) % 360.0
    R = np.array([rotation_body_to_map(h, 2.0, -1.0) for h in heading])
    mag = distort(np.einsum("nji,j->ni", R, FIELD_MAP), offset, np.eye(3))
    acc = np.einsum("nji,j->ni", R, [0, 0, STANDARD_GRAVITY])
    columns = {"mx": mag[:, 0], "my": mag[:, 1], "mz": mag[:, 2]}
    if with_gyro:
        gyr = np.einsum("nji,j->ni", R, [0, 0, -np.deg2rad(18.0)])
        columns.update(gx=gyr[:, 0], gy=gyr[:, 1], gz=gyr[:, 2])
    write_recording(from_arrays(t, acc, {"name": "turn"}, **columns), path)
    return path


def test_calibrate_compass_writes_the_profile_section(tmp_path, capsys):
    turn = _turn(tmp_path / "turn.csv")
    profile = tmp_path / "me.json"
    assert main(["calibrate", "compass", str(turn), "--profile", str(profile), "--json"]) == 0
    section = json.loads(capsys.readouterr().out)
    saved = json.loads(profile.read_text())["compass"]
    assert saved["method"] == "ellipse" and saved == section
    # Level turn: the levelled field's forward/left offset is the body x/y hard iron (to ~0.1 µT at 2° tilt).
    assert np.allclose(saved["offset_uT"], OFFSET[:2], atol=0.3)
    assert saved["radius_spread_pct"] < 0.5
    assert main(["calibrate", "compass", str(turn), "--profile", str(profile), "--method", "printed"]) == 0
    assert json.loads(profile.read_text())["compass"]["method"] == "printed"


def test_calibrate_compass_bad_input_is_one_line(tmp_path, capsys):
    no_mag = tmp_path / "no_mag.csv"
    no_mag.write_text("t,ax,ay,az\n0,0,0,9.8\n0.02,0,0,9.8\n")
    assert main(["calibrate", "compass", str(no_mag), "--profile", str(tmp_path / "p.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "mx" in err[0]
    short = _turn(tmp_path / "short.csv", seconds=2.0)  # 36° of a turn
    assert main(["calibrate", "compass", str(short), "--profile", str(tmp_path / "p.json")]) == 2
    assert "round" in capsys.readouterr().err


def test_track_heading_choice_is_reported_and_missing_columns_are_errors(tmp_path, capsys):
    turn = _turn(tmp_path / "turn.csv", with_gyro=True)
    assert main(["track", str(turn), "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["heading"]["source"] == "fused-smoothed"  # a file: the smoothed filter
    assert "pdr: heading fused-smoothed" in captured.err
    assert main(["track", str(turn), "--json", "--heading", "fused"]) == 0  # the causal filter on request
    assert json.loads(capsys.readouterr().out)["heading"]["source"] == "fused"
    plain = tmp_path / "plain.csv"
    plain.write_text("t,ax,ay,az,heading\n0,0,0,9.8,10\n0.05,0,0,9.8,10\n0.1,0,0,9.8,10\n")
    assert main(["track", str(plain), "--heading", "magnetometer"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--heading magnetometer needs the column(s) mx, my, mz" in err[0]
    assert main(["track", str(plain), "--heading", "fused"]) == 2
    assert "gx" in capsys.readouterr().err
    assert main(["track", str(plain), "--heading", "fused-smoothed"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "gx" in err[0]


def test_track_profile_and_place(tmp_path, capsys):
    turn = _turn(tmp_path / "turn.csv")
    profile = tmp_path / "me.json"
    assert main(["calibrate", "compass", str(turn), "--profile", str(profile)]) == 0
    capsys.readouterr()
    assert main(["track", str(turn), "--json", "--profile", str(profile), "--lat", "40.71", "--lon", "-74.01",
                 "--date", "2008-10-15"]) == 0
    heading = json.loads(capsys.readouterr().out)["heading"]
    assert heading["calibration"] == "profile" and heading["source"] == "magnetometer"
    assert heading["declination_deg"] == pytest.approx(-13.15, abs=0.01)
    assert "IGRF" in heading["declination_from"]
    assert main(["track", str(turn), "--lat", "40.71", "--lon", "-74.01"]) == 2
    assert "go together" in capsys.readouterr().err
    assert main(["track", str(turn), "--lat", "40.71", "--lon", "-74.01", "--date", "1800"]) == 2
    assert "date" in capsys.readouterr().err
    assert main(["track", str(turn), "--calibration", "profile"]) == 2
    assert "compass" in capsys.readouterr().err
    # A profile with only a compass section sizes steps as without a profile.
    assert main(["track", str(turn), "--profile", str(profile), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["heading"]["calibration"] == "profile"


def test_a_straight_walk_is_not_self_calibrated(tmp_path, capsys):
    from pdr_lib.simulate import simulate_walk, write_walk

    walk = simulate_walk(route="straight", user="A", pace="normal", rate_hz=20, seed=21, length_m=30.0)
    path = write_walk(walk, tmp_path / "straight.csv")
    assert main(["track", str(path), "--json"]) == 0
    heading = json.loads(capsys.readouterr().out)["heading"]
    # 30 m straight does not go round: no calibration, so the compass column is the best source.
    assert heading["source"] == "compass"
    assert main(["track", str(path), "--json", "--heading", "magnetometer"]) == 0
    assert "round: need at least 150°" in json.loads(capsys.readouterr().out)["heading"]["calibration"]


def test_calibrate_compass_3d_needs_tilted_turns(tmp_path, capsys):
    level = _turn(tmp_path / "level.csv")
    profile = str(tmp_path / "p.json")
    assert main(["calibrate", "compass", str(level), "--profile", profile, "--method", "sphere"]) == 2
    assert "tilts" in capsys.readouterr().err
    # Turned through every attitude: the 3-D fit finds the 3-D hard iron.
    rng = np.random.default_rng(8)
    n = 600
    R = np.array([rotation_body_to_map(h, p, r) for h, p, r in
                  zip(rng.uniform(0, 360, n), rng.uniform(-70, 70, n), rng.uniform(-70, 70, n), strict=True)])
    mag = np.einsum("nji,j->ni", R, FIELD_MAP) + OFFSET
    acc = np.einsum("nji,j->ni", R, [0, 0, STANDARD_GRAVITY])
    tumble = tmp_path / "tumble.csv"
    write_recording(from_arrays(np.arange(n) / 50.0, acc, {"name": "tumble"}, mx=mag[:, 0], my=mag[:, 1],
                                mz=mag[:, 2]), tumble)
    assert main(["calibrate", "compass", str(tumble), "--profile", str(tmp_path / "p.json"), "--method",
                 "ellipsoid", "--json"]) == 0
    section = json.loads(capsys.readouterr().out)
    assert section["frame"] == "3-D body field" and np.allclose(section["offset_uT"], OFFSET, atol=1e-3)


def test_track_takes_place_and_date_from_the_sidecar(tmp_path, capsys):
    turn = _turn(tmp_path / "turn.csv")
    sidecar = tmp_path / "turn.json"
    meta = json.loads(sidecar.read_text()) if sidecar.exists() else {}
    meta["place"] = {"lat": 37.98, "lon": 23.73, "date": "2009-05-15"}  # Athens, the thesis's month
    sidecar.write_text(json.dumps(meta))
    assert main(["track", str(turn), "--json"]) == 0
    heading = json.loads(capsys.readouterr().out)["heading"]
    assert heading["declination_deg"] == pytest.approx(3.61, abs=0.01) and heading["field"] == "IGRF"
    assert main(["track", str(turn), "--json", "--declination", "1.5"]) == 0  # an explicit value wins
    assert json.loads(capsys.readouterr().out)["heading"]["declination_from"] == "option"


@pytest.mark.parametrize("words, calibrated", [
    ("uT (Android-calibrated)", True), ("calibrated uT", True),
    ("as recorded (uncalibrated, nominally uT)", False), ("not calibrated", False), ("raw counts", False),
    ("uT", False), (None, False)])
def test_only_a_sidecar_that_says_calibrated_skips_the_self_calibration(tmp_path, capsys, words, calibrated):
    # "uncalibrated" contains "calibrated": the mobgap sidecars were once read as calibrated.
    from pdr_lib.io.recording import read_recording

    recording = read_recording(_turn(tmp_path / "turn.csv"))
    path = tmp_path / "worded.csv"
    meta = {**recording.meta, "units": {"mag": words} if words is not None else {}}
    samples = recording.samples
    write_recording(from_arrays(samples["t"].to_numpy(), samples[["ax", "ay", "az"]].to_numpy(), meta,
                                **{c: samples[c].to_numpy() for c in ("mx", "my", "mz")}), path)
    assert main(["track", str(path), "--json"]) == 0
    calibration = json.loads(capsys.readouterr().out)["heading"]["calibration"]
    assert calibration.startswith("none (sidecar") == calibrated
    assert calibration.startswith("self") == (not calibrated)
