"""Importers on real app exports (tests/samples/, see its README), and `pdr import`.

Each format: recognised by content, units and frames as documented, clocks merged, the app's
orientation kept with its convention checked against the magnetometer; bad files → one line, exit 2.
"""

import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from pdr_lib.conventions import heading_from_magnetometer
from pdr_lib.io.format import RecordingError
from pdr_lib.io.importers import detect_format, import_path
from pdr_lib.io.importers.getsensordata import EARTH_RADIUS_M
from pdr_lib.io.recording import read_recording
from pdr_lib.paths import DATA

SAMPLES = Path(__file__).parent / "samples"
IPIN = SAMPLES / "getsensordata" / "IPIN2023_T3_TrainingTrial01_repetition01_excerpt.txt"
SENSOR_LOGGER = SAMPLES / "sensor_logger" / "inhand-20-steps"
PHYPHOX = SAMPLES / "phyphox" / "accelerometer_semicolon"
PHYPHOX_LINEAR = SAMPLES / "phyphox" / "linear_walk"
MS_TRACE = SAMPLES / "ms_indoor" / "5dd3a32544333f00067aa5ab_excerpt.txt"


def run_pdr(*args):
    return subprocess.run([sys.executable, "-m", "pdr_lib", *args], capture_output=True, text=True)


def magnetometer_heading(recording, mask):
    """Tilt-compensated heading [deg] of the body's x axis, gravity = the segment's mean."""
    mag = recording.samples[["mx", "my", "mz"]].to_numpy()[mask]
    gravity = np.tile(recording.acc[mask].mean(axis=0), (int(mask.sum()), 1))
    return float(np.median(heading_from_magnetometer(mag, gravity)))


@pytest.mark.parametrize(("path", "expected"), [(IPIN, "getsensordata"), (SENSOR_LOGGER, "sensor-logger"),
                                                (PHYPHOX, "phyphox"), (PHYPHOX_LINEAR, "phyphox"),
                                                (PHYPHOX_LINEAR / "Raw Data.csv", "phyphox"),
                                                (MS_TRACE, "ms-indoor")])
def test_formats_are_recognised_by_content(path, expected, tmp_path):
    assert detect_format(path) == expected
    if path.is_file():  # the name plays no part: the same content under another name
        renamed = tmp_path / "export.dat"
        shutil.copyfile(path, renamed)
        assert detect_format(renamed) == expected


def test_getsensordata_clocks_frame_and_columns():
    rec = import_path(IPIN)
    assert rec.meta["device"] == "samsung SM-A520F"
    assert list(rec.samples.columns) == ["t", "ax", "ay", "az", "gx", "gy", "gz", "mx", "my", "mz",
                                         "heading", "pitch", "roll"]
    t = rec.t
    assert t[0] == 0 and np.all(np.diff(t) > 0)
    # Accelerometer intervals follow SensorTimestamp (≈ 20 ms here), not the app's read times.
    assert np.median(np.diff(t[t < 1])) == pytest.approx(0.020, abs=0.001)
    # The first ACCE line precedes the first AHRS record and is cut (counted); the second is
    # phone (0.22505, 8.30788, 8.50420): body x = phone y, y = −phone x, z = phone z.
    assert any("cut 2 accelerometer samples" in r for r in rec.meta["import_repairs"])
    assert rec.acc[0] == pytest.approx([8.30788, -0.22505, 8.50420])
    assert 9.0 < np.linalg.norm(rec.acc, axis=1).mean() < 11.0  # m/s², with gravity


def test_getsensordata_yaw_turns_counter_clockwise():
    """Between the log's first and last half second the magnetometer heading falls by 26°; the
    imported heading (−YawZ) falls too, by 17° — with +YawZ it would rise (DEVIATIONS D-9.1)."""
    rec = import_path(IPIN)
    start, end = rec.t < 1, rec.t > 200
    mag_change = magnetometer_heading(rec, end) - magnetometer_heading(rec, start)
    app = rec.samples["heading"].to_numpy()
    app_change = (np.median(app[end]) - np.median(app[start]) + 180) % 360 - 180
    assert mag_change == pytest.approx(-26.0, abs=1.0) and app_change == pytest.approx(-16.9, abs=1.0)
    offsets = [(magnetometer_heading(rec, m) - np.median(app[m]) + 180) % 360 - 180 for m in (start, end)]
    assert offsets == pytest.approx([29.1, 20.0], abs=1.0)


def test_getsensordata_posi_lines_become_checkpoints(tmp_path):
    # The excerpt has no POSI line; these two follow the header's own POSI format line, 0.0001° of
    # latitude and of longitude from each other, at times inside the excerpt.
    log = tmp_path / "log.txt"
    log.write_text(IPIN.read_text(encoding="utf-8")
                   + "POSI;0.1000;1;49.461269;11.111049;0;0\nPOSI;0.4000;2;49.461369;11.111149;1;0\n",
                   encoding="utf-8")
    rec = import_path(log)
    first, second = rec.truth["checkpoints"]
    assert (first["x"], first["y"], first["floor"], second["floor"]) == (0.0, 0.0, 0, 1)
    assert second["y"] == pytest.approx(np.radians(1e-4) * EARTH_RADIUS_M, abs=0.01)  # 11.13 m north
    assert second["x"] == pytest.approx(np.radians(1e-4) * EARTH_RADIUS_M * np.cos(np.radians(49.461269)),
                                        abs=0.01)
    t0 = rec.meta["t0_source_clock_s"]  # the first kept ACCE sample, on the app clock
    assert 0.0 < t0 < 0.06 and first["t"] == pytest.approx(0.1000 - t0, abs=1e-4)
    assert second["t"] - first["t"] == pytest.approx(0.3, abs=1e-4)


@pytest.mark.parametrize(("line", "message"), [
    ("ACCE;0.5;65094.0;1.0;x;9.8;3", "column 'ACCE.y'"),
    ("GYRO;0.5;65094.0;1.0", "GYRO record has 3 fields"),
])
def test_getsensordata_bad_records_name_the_line(tmp_path, line, message):
    log = tmp_path / "bad.txt"
    text = IPIN.read_text(encoding="utf-8")
    log.write_text(text + line + "\n", encoding="utf-8")
    with pytest.raises(RecordingError, match=message) as error:
        import_path(log)
    assert f"line {len(text.splitlines()) + 1}" in str(error.value)


def test_sensor_logger_gravity_added_and_yaw_agrees_with_magnetometer():
    rec = import_path(SENSOR_LOGGER)
    assert rec.meta["source_format"] == "Sensor Logger export (android)"
    assert rec.meta["acceleration_from"] == "Accelerometer.csv + Gravity.csv"
    # First row: Accelerometer (x, y, z) + Gravity, columns given in the order z, y, x.
    phone = np.array([-0.003512999974191189 - 0.28251299262046814, 0.08089199662208557 + 1.6488909721374512,
                      0.4161520004272461 + 9.662904739379883])
    assert rec.acc[0] == pytest.approx([phone[1], -phone[0], phone[2]])
    everything = np.ones(len(rec.t), dtype=bool)
    assert magnetometer_heading(rec, everything) == pytest.approx(np.median(rec.samples["heading"]), abs=2.0)


def test_sensor_logger_zip_equals_folder_and_ios_is_negated(tmp_path):
    archive = tmp_path / "export.zip"
    with zipfile.ZipFile(archive, "w") as z:
        for f in SENSOR_LOGGER.iterdir():
            z.write(f, f"inhand-20-steps/{f.name}")
    folder, zipped = import_path(SENSOR_LOGGER), import_path(archive)
    assert np.array_equal(folder.samples.to_numpy(), zipped.samples.to_numpy())
    ios = tmp_path / "ios"
    shutil.copytree(SENSOR_LOGGER, ios)
    meta = (ios / "Metadata.csv").read_text(encoding="utf-8").replace(",android,", ",ios,")
    (ios / "Metadata.csv").write_text(meta, encoding="utf-8")
    flipped = import_path(ios)
    assert flipped.acc == pytest.approx(-folder.acc)
    # An Android yaw read by the iOS rule (x axis, counter-clockwise: -yaw - 90) disagrees with the
    # magnetometer: the app's heading is dropped, and said (tests/test_importers_formats.py has real iOS).
    assert "heading" not in flipped.samples
    assert any("dropped the app's heading" in r for r in flipped.meta["import_repairs"])


def test_sensor_logger_without_gravity_is_refused(tmp_path):
    export = tmp_path / "no_gravity"
    shutil.copytree(SENSOR_LOGGER, export)
    (export / "Gravity.csv").unlink()
    with pytest.raises(RecordingError, match="no Gravity.csv"):
        import_path(export)


def test_phyphox_semicolon_and_decimal_comma(tmp_path):
    rec = import_path(PHYPHOX)
    assert list(rec.samples.columns) == ["t", "ax", "ay", "az"]
    assert rec.acc[0] == pytest.approx([6.137237549, 0.9798623657, 6.895410919])
    assert rec.t[1] == pytest.approx(1.134341667e-2 - 1.420416665e-3)
    comma = tmp_path / "comma"
    comma.mkdir()
    text = (PHYPHOX / "Accelerometer.csv").read_text(encoding="utf-8")
    (comma / "Accelerometer.csv").write_text(text.replace(".", ","), encoding="utf-8")
    assert np.array_equal(import_path(comma).samples.to_numpy(), rec.samples.to_numpy())


def test_phyphox_zip_equals_folder(tmp_path):
    archive = tmp_path / "phyphox.zip"
    with zipfile.ZipFile(archive, "w") as z:
        z.write(PHYPHOX / "Accelerometer.csv", "Accelerometer.csv")
    assert detect_format(archive) == "phyphox"
    assert np.array_equal(import_path(archive).samples.to_numpy(), import_path(PHYPHOX).samples.to_numpy())


def test_phyphox_linear_acceleration_is_refused_in_one_line():
    result = run_pdr("import", str(PHYPHOX_LINEAR), "--out", "never.csv")
    assert result.returncode == 2 and result.stdout == ""
    assert len(result.stderr.strip().splitlines()) == 1 and "gravity removed" in result.stderr
    assert not Path("never.csv").exists()


def test_ms_trace_reads_as_make_data_does():
    rec = import_path(MS_TRACE)
    shipped = read_recording(DATA / "ms-indoor" / "5dd3a32544333f00067aa5ab.csv")
    n = len(rec.t)
    assert n == 148 and rec.timing()["regular"]
    for name in ("t", "ax", "ay", "az", "gx", "gy", "gz", "mx", "my", "mz"):
        assert rec.samples[name].to_numpy() == pytest.approx(shipped.samples[name].to_numpy()[:n], rel=1e-6,
                                                             abs=1e-6)
    assert [c["x"] for c in rec.truth["checkpoints"]] == [c["x"] for c in shipped.truth["checkpoints"][:2]]


def test_ms_indoor_data_card_says_what_its_files_hold():
    """The card once said "~50 Hz (irregular)": the files hold the phone's stamps, 19 or 20 ms apart."""
    from pdr_lib.datasets.ms_indoor import datacard

    recordings = [read_recording(p) for p in sorted((DATA / "ms-indoor").glob("*.csv"))]
    card = (DATA / "ms-indoor" / "DATACARD.md").read_text(encoding="utf-8")
    assert card == datacard(recordings)  # what make data writes, measured on the files
    intervals = np.round(np.concatenate([np.diff(r.t) for r in recordings]) * 1000.0)
    assert set(intervals) == {19.0, 20.0} and "irregular" not in card
    assert "19 ms 19.2 %, 20 ms 80.8 %" in card and "21216 in all" in card


def test_pdr_import_writes_a_recording_that_reads_back(tmp_path):
    out = tmp_path / "walk.csv"
    result = run_pdr("import", str(IPIN), "--out", str(out), "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["format"] == "getsensordata" and summary["samples"] == 27
    rec = read_recording(out)
    assert rec.meta["import_format"] == "getsensordata"
    assert rec.meta["axis_mapping"].startswith("x_fwd = phone y")
    assert "interpolated" in result.stderr  # repairs are reported
    kept = run_pdr("import", str(IPIN), "--out", str(tmp_path / "phone.csv"), "--placement", "other")
    assert kept.returncode == 0
    phone = read_recording(tmp_path / "phone.csv")
    assert phone.acc[0] == pytest.approx([0.22505, 8.30788, 8.50420])  # the phone frame, kept


@pytest.mark.parametrize("content", [b"", b"hello\n", b"t,ax,ay,az\n0,0,0,9.8\n", b"\xff\xfe\x00garbage",
                                     b"time,seconds_elapsed,z,y,x\n1,0.1,9.8,0,0\n"])
def test_bad_exports_exit_2_with_one_line(tmp_path, content):
    bad = tmp_path / "bad.txt"
    bad.write_bytes(content)
    result = run_pdr("import", str(bad), "--out", str(tmp_path / "x.csv"))
    assert result.returncode == 2 and result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "bad.txt" in lines[0] and "Traceback" not in result.stderr


def test_out_must_be_a_csv(tmp_path):
    result = run_pdr("import", str(IPIN), "--out", str(tmp_path / "x.json"))
    assert result.returncode == 2 and "--out must name a .csv" in result.stderr


def test_every_sample_states_its_licence_and_unlicensed_ones_stay_small():
    """A sample is either under a licence whose file sits beside it, or says plainly that none is
    stated — and then stays a small fixture (a few hundred lines per file)."""
    readme = (SAMPLES / "README.md").read_text(encoding="utf-8")
    rows = [line for line in readme.splitlines() if line.startswith("| `")]
    folders = {row.split("`")[1].rstrip("/"): row.rsplit("|", 2)[1].strip() for row in rows}
    on_disk = {str(p.parent.relative_to(SAMPLES)) for p in SAMPLES.rglob("*")
               if p.is_file() and p.name not in ("README.md", "LICENSE") and p.parent.name != "meta"}
    assert on_disk == set(folders)
    for folder, licence in folders.items():
        if (SAMPLES / folder / "LICENSE").exists():
            assert licence.startswith("MIT") and f"{folder}/LICENSE" in licence
            continue
        assert licence.startswith("none stated"), (folder, licence)
        for path in (SAMPLES / folder).rglob("*"):
            if path.is_file():
                assert len(path.read_bytes().splitlines()) <= 300, path
