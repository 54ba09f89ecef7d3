"""The recording format: round trip, validation messages that name file/line/column, repairs."""

import json

import numpy as np
import pytest

from pdr_lib.io.format import RecordingError
from pdr_lib.io.recording import (
    ensure_uniform,
    from_arrays,
    read_recording,
    resample_uniform,
    write_recording,
)

# file → (line, column, words the message must contain); line None = not about one line
BAD = {
    "missing_column.csv": (1, "az", "missing required column"),
    "non_numeric.csv": (5, "ay", "not a number: 'abc'"),
    "nan_value.csv": (4, "az", "missing value"),
    "time_backwards.csv": (6, "t", "time goes backwards"),
    "duplicate_time.csv": (5, "t", "duplicated timestamp"),
    "in_g.csv": (None, "ax", "looks like it is in g"),
    "malformed.csv": (3, None, "malformed CSV"),
    "empty.csv": (1, None, "the file is empty"),
    "header_only.csv": (2, None, "no samples"),
    "heading_not_degrees.csv": (5, "heading", "not in degrees"),
    "bad_sidecar.csv": (3, None, "not valid JSON"),
    "bad_truth.csv": (None, "truth.step_times", "list of numbers"),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_file_gives_clear_error(bad_file, name):
    line, column, words = BAD[name]
    with pytest.raises(RecordingError) as caught:
        read_recording(bad_file(name))
    message = str(caught.value)
    assert words in message
    assert caught.value.line == line
    assert caught.value.column == column
    assert name.split(".")[0] in message  # the file is named (the CSV or its sidecar)


def test_missing_file(tmp_path):
    with pytest.raises(RecordingError, match="no such file"):
        read_recording(tmp_path / "nope.csv")


def test_repair_drops_and_counts(bad_file):
    nan = read_recording(bad_file("nan_value.csv"), repair=True)
    assert len(nan.samples) == 5
    assert nan.repairs == ["dropped 1 rows with missing values (first at line 4)"]
    dup = read_recording(bad_file("duplicate_time.csv"), repair=True)
    assert len(dup.samples) == 5 and np.all(np.diff(dup.t) > 0)
    assert "dropped 1 rows repeating the previous timestamp (first at line 5)" in dup.repairs


def test_repair_never_fixes_time_going_backwards(bad_file):
    with pytest.raises(RecordingError, match="backwards"):
        read_recording(bad_file("time_backwards.csv"), repair=True)


def test_irregular_rate_is_detected_and_resampled_with_a_report(bad_file):
    recording = read_recording(bad_file("irregular_rate.csv"))
    timing = recording.timing()
    assert not timing["regular"] and timing["jitter"] > 0.1
    uniform = ensure_uniform(recording)
    assert uniform.timing()["regular"]
    assert np.allclose(np.diff(uniform.t), 1 / uniform.rate_hz)
    assert "resampled 400 irregular samples" in uniform.repairs[-1]
    # a 2 Hz sine survives resampling: the interpolated signal matches the analytic one
    expected = 9.81 + np.sin(2 * np.pi * 2 * uniform.t)
    assert np.max(np.abs(uniform.samples["az"] - expected)) < 0.01
    assert ensure_uniform(uniform) is uniform


def test_heading_is_resampled_on_the_circle():
    t = np.array([0.0, 0.01, 0.03])
    rec = from_arrays(t, np.tile([0, 0, 9.81], (3, 1)), heading=[350.0, 10.0, 10.0])
    out = resample_uniform(rec, rate_hz=200.0)
    # halfway between 350° and 10° is 0°, not 180°
    assert min(out.samples["heading"].iloc[1], 360 - out.samples["heading"].iloc[1]) < 0.5


def test_round_trip_is_byte_stable(tmp_path):
    rng = np.random.default_rng(0)
    t = np.arange(200) / 20.0
    acc = rng.normal([0, 0, 9.81], 0.5, size=(200, 3))
    meta = {"rate_hz": 20.0, "truth": {"step_times": [1.0, 1.5], "distance_m": 1.3}}
    rec = from_arrays(t, acc, meta, heading=rng.uniform(0, 360, 200))
    first = write_recording(rec, tmp_path / "a.csv")
    back = read_recording(first)
    assert back.truth == meta["truth"] and back.rate_hz == 20.0
    assert np.allclose(back.acc, acc, rtol=1e-6)
    second = write_recording(back, tmp_path / "b.csv")
    assert first.read_bytes() == second.read_bytes()
    assert json.loads((tmp_path / "b.json").read_text()) == meta


def test_extra_columns_are_kept(tmp_path):
    path = tmp_path / "x.csv"
    path.write_text("t,ax,ay,az,steps\n0,0,0,9.8,0\n0.1,0,0,9.8,1\n")
    rec = read_recording(path)
    assert list(rec.samples.columns) == ["t", "ax", "ay", "az", "steps"]
    with pytest.raises(RecordingError, match="no such column"):
        rec.column("heading")


# The parse without skipinitialspace (D-6.19) must give the floats of the parse with it, or fall back.
SPACED_FILES = {
    "spaces after commas": "t, ax, ay, az\n0.0, 1.5,  2.5, 9.8\n0.01,1.0 , 2.0,9.8\n",
    "missing text after a space": "t,ax,ay,az\n0.0, nan, 2.5, 9.8\n0.01,1.0,2.0, NA\n",
    "a line of spaces": "t,ax,ay,az\n0.0,1,2,9.8\n   \n0.01,1.0,2.0,9.8\n",
    "a quoted cell after a space": 't,ax,ay,az\n0.0, "1",2,9.8\n0.01,1.0,2.0,9.8\n',
    "a tab after a comma": "t,ax,ay,az\n0.0,\t1,2,9.8\n0.01,1.0,2.0,9.8\n",
}


@pytest.mark.parametrize("name", sorted(SPACED_FILES))
def test_parse_without_skipping_spaces_gives_the_skipping_parse(tmp_path, name):
    from pdr_lib.io import csv_parser

    path = tmp_path / "spaced.csv"
    path.write_text(SPACED_FILES[name])
    header = csv_parser._read_header(path)
    fast, fast_finite = csv_parser._parse_floats(path, header)
    skipping, skipping_finite = csv_parser._parse_floats_with(path, header, skip_spaces=True)
    assert np.array_equal(fast, skipping, equal_nan=True)
    assert fast_finite == skipping_finite


def test_a_clean_file_is_parsed_once_without_skipping_spaces(tmp_path, monkeypatch):
    from pdr_lib.io import csv_parser

    path = tmp_path / "clean.csv"
    path.write_text("t,ax,ay,az\n0.0,1.5,2.5,9.8\n0.01,1.0,2.0,9.8\n")
    calls = []
    original = csv_parser._parse_floats_with
    monkeypatch.setattr(csv_parser, "_parse_floats_with",
                        lambda p, h, skip_spaces: calls.append(skip_spaces) or original(p, h, skip_spaces))
    csv_parser._parse_floats(path, csv_parser._read_header(path))
    assert calls == [False]


def test_a_large_file_with_a_spaced_missing_cell_falls_back_in_both_halves(tmp_path):
    from pdr_lib.io import csv_parser

    rows = 320_000  # > 8 MB: parsed in two halves on two threads
    t = np.arange(rows) / 100.0
    lines = [f"{v:.6f},1.25,-0.5,9.81" for v in t]
    lines[rows - 10] = f"{t[rows - 10]:.6f}, nan,-0.5,9.81"  # in the second half
    path = tmp_path / "large.csv"
    path.write_text("t,ax,ay,az\n" + "\n".join(lines) + "\n")
    assert path.stat().st_size >= csv_parser._PARALLEL_BYTES
    header = csv_parser._read_header(path)
    fast, fast_finite = csv_parser._parse_floats(path, header)
    skipping, _ = csv_parser._parse_floats_with(path, header, skip_spaces=True)
    assert not fast_finite and np.isnan(fast[rows - 10, 1])
    assert np.array_equal(fast, skipping, equal_nan=True)
