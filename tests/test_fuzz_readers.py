"""Property-based fuzzing of the CSV and sidecar readers (hypothesis, bounded: max_examples, no deadline).

For any mutation of a small valid recording — hostile cell texts, blank lines, extra or missing
fields, a sidecar of any JSON shape, time and acceleration in other units — reading gives either a
recording whose values are exactly the file's numbers, in the file's units, or a
:class:`RecordingError` on one line that names the file and the line or column (or sidecar field);
the command line exits 0 or 2 with one line. Never another exception, never a silent unit change.
"""

import json
import math
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pdr_lib.cli.main import main
from pdr_lib.io.format import RecordingError
from pdr_lib.io.recording import read_recording

FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
N_ROWS = 80
HEADER = ["t", "ax", "ay", "az", "heading"]


def base_rows():
    """80 samples at 20 Hz of a body-worn sensor: |a| ≈ 9.8 m/s², heading in degrees."""
    rows = []
    for i in range(N_ROWS):
        t = i / 20
        rows.append([f"{t:.6f}", f"{0.4 * math.sin(11 * t):.5f}", f"{0.2 * math.cos(7 * t):.5f}",
                     f"{9.8 + 1.5 * math.sin(11 * t):.5f}", f"{(40 + 30 * t) % 360:.1f}"])
    return rows


BASE = base_rows()
TOKENS = ["", "nan", "NA", "null", "NULL", "abc", "1e308", "-1e308", "inf", "-inf", "1e999", "0x10", "1,5",
          "\x00", " 2.5 ", "+3", ".5", "5.", "1e-400", "--1", "1_0", '"4"', "é", "9.8e0", "NaN", "  ", "1e5"]

mutations = st.lists(st.tuples(st.integers(0, N_ROWS - 1), st.integers(0, len(HEADER) - 1),
                               st.sampled_from(TOKENS)), max_size=3)
shapes = st.lists(st.tuples(st.integers(0, N_ROWS - 1), st.sampled_from(["blank", "extra", "short", "dup"])),
                  max_size=2)


def write_csv(folder: Path, rows, shape_changes) -> Path:
    lines = [",".join(HEADER)]
    for i, row in enumerate(rows):
        line = ",".join(row)
        for at, kind in shape_changes:
            if at == i and kind == "blank":
                lines.append("")
            elif at == i and kind == "extra":
                line += ",7"
            elif at == i and kind == "short":
                line = ",".join(row[:3])
            elif at == i and kind == "dup":
                lines.append(line)
        lines.append(line)
    path = folder / "fuzz.csv"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def assert_one_line_error(error: RecordingError, path: Path):
    message = str(error)
    assert "\n" not in message and "\x00" not in message
    assert path.stem in message
    assert error.line is not None or error.column is not None, message


def assert_cli_contract(capsys, *argv):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as stop:
        code = stop.code
    out, err = capsys.readouterr()
    assert code in (0, 2), err
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("pdr: error:") and out == ""
    return code, out


@FUZZ
@given(mutations=mutations, shape=shapes, repair=st.booleans())
def test_csv_reader_reads_right_or_names_line_and_column(capsys, mutations, shape, repair):
    rows = [list(r) for r in BASE]
    touched = set()
    for row, col, token in mutations:
        rows[row][col] = token
        touched.add(row)
    touched |= {at for at, kind in shape if kind in ("extra", "short", "dup")}
    with tempfile.TemporaryDirectory() as folder:
        path = write_csv(Path(folder), rows, shape)
        try:
            recording = read_recording(path, repair=repair)
        except RecordingError as error:
            assert_one_line_error(error, path)
        else:
            values = recording.samples[HEADER].to_numpy()
            assert np.all(np.isfinite(values)) and np.all(np.diff(recording.t) > 0)
            by_time = {round(float(v[0]), 6): v for v in values}
            for i, row in enumerate(BASE):  # every untouched row is read exactly as written
                if i not in touched:
                    assert np.array_equal(by_time[float(row[0])], [float(x) for x in row])
            assert 9.0 < float(np.median(np.linalg.norm(recording.acc, axis=1))) < 11.0  # units kept
            assert len(values) >= N_ROWS - len(touched)
        assert_cli_contract(capsys, "info", path, *(["--repair"] if repair else []))


json_values = st.recursive(st.none() | st.booleans() | st.integers(-10**6, 10**6) | st.floats(allow_nan=False)
                           | st.text(max_size=8), lambda inner: st.lists(inner, max_size=4)
                           | st.dictionaries(st.text(max_size=6), inner, max_size=4), max_leaves=12)
sidecar_keys = st.sampled_from(["rate_hz", "declination_deg", "start", "truth", "name", "source", "placement",
                                "units", "other"])
truth_keys = st.sampled_from(["step_times", "step_lengths", "stride_lengths", "distance_m", "checkpoints"])
sidecars = st.dictionaries(sidecar_keys, json_values | st.dictionaries(truth_keys, json_values, max_size=3),
                           max_size=5)


@FUZZ
@given(meta=sidecars | json_values)
def test_sidecar_reader_reads_or_names_the_field(capsys, meta):
    with tempfile.TemporaryDirectory() as folder:
        path = write_csv(Path(folder), BASE, [])
        path.with_suffix(".json").write_text(json.dumps(meta), encoding="utf-8")
        try:
            recording = read_recording(path)
        except RecordingError as error:
            message = str(error)
            assert "fuzz.json" in message or "fuzz.csv" in message
            assert "\n" not in message and (error.column is not None or error.line is not None
                                             or "JSON object" in message), message
        else:
            assert recording.meta == meta and recording.rate_hz == 20.0
        code, out = assert_cli_contract(capsys, "info", path, "--json")
        if code == 0:
            json.loads(out)
        assert_cli_contract(capsys, "track", path, "--json")


@FUZZ
@given(t_factor=st.sampled_from([1.0, 1e3, 1e6, 1e9]),
       acc_factor=st.sampled_from([1.0, 1 / 9.80665, 1000 / 9.80665, 100.0, 0.0]),
       offset=st.floats(0, 1e5), noise=st.floats(0, 0.2))
def test_no_silent_change_of_units(capsys, t_factor, acc_factor, offset, noise):
    rng = np.random.default_rng(0)
    rows = []
    for row in BASE:
        t = (float(row[0]) + offset) * t_factor
        acc = [(float(v) + noise * rng.standard_normal()) * acc_factor for v in row[1:4]]
        rows.append([repr(t)] + [repr(a) for a in acc] + [row[4]])
    with tempfile.TemporaryDirectory() as folder:
        path = write_csv(Path(folder), rows, [])
        code, _ = assert_cli_contract(capsys, "info", path)
        assert (code == 0) == (t_factor == 1.0 and acc_factor == 1.0)
