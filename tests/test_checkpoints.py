"""Checkpoint files students write (pdr_lib.io.checkpoints): every accepted form, and one-line errors."""

import json

import pytest

from pdr_lib.io.checkpoints import CheckpointError, check_within, from_sidecar, read_checkpoints

EXPECTED = [{"name": "door", "x": 0.0, "y": 0.0, "t": 1.0}, {"name": "lift", "x": 10.0, "y": 0.0, "t": 12.5},
            {"name": "stairs", "x": 10.0, "y": 8.0, "t": 20.0}]


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_csv_with_times(tmp_path):
    path = write(tmp_path, "cp.csv", "name,x,y,t\ndoor,0,0,1\nlift,10,0,12.5\n\nstairs,10,8,20\n")
    assert read_checkpoints(path) == EXPECTED


def test_csv_without_names_numbers_the_points(tmp_path):
    path = write(tmp_path, "cp.csv", "t,x,y\n0,1,2\n5,3,4\n")
    assert [p["name"] for p in read_checkpoints(path)] == ["P1", "P2"]


def test_json_list_and_object(tmp_path):
    assert read_checkpoints(write(tmp_path, "a.json", json.dumps(EXPECTED))) == EXPECTED
    assert read_checkpoints(write(tmp_path, "b.json", json.dumps({"checkpoints": EXPECTED}))) == EXPECTED


def test_route_plus_taps_in_route_order(tmp_path):
    route = write(tmp_path, "route.csv", "name,x,y\ndoor,0,0\nlift,10,0\nstairs,10,8\n")
    taps = write(tmp_path, "taps.txt", "t\n1\n12.5\n20\n")
    assert read_checkpoints(route, taps=taps) == EXPECTED


def test_route_plus_named_taps_revisiting_a_point(tmp_path):
    route = write(tmp_path, "route.json", json.dumps([{"name": n, "x": x, "y": y} for n, x, y in
                                                      (("door", 0, 0), ("lift", 10, 0))]))
    taps = write(tmp_path, "taps.csv", "name,t\ndoor,1\nlift,12.5\ndoor,30\n")
    points = read_checkpoints(route, taps=taps)
    passings = [(p["name"], p["x"], p["t"]) for p in points]
    assert passings == [("door", 0, 1), ("lift", 10, 12.5), ("door", 0, 30)]


def test_route_with_inline_taps(tmp_path):
    data = {"route": [{"name": "door", "x": 0, "y": 0}, {"name": "lift", "x": 10, "y": 0},
                      {"name": "stairs", "x": 10, "y": 8}], "taps": [1, 12.5, 20]}
    assert read_checkpoints(write(tmp_path, "r.json", json.dumps(data))) == EXPECTED


@pytest.mark.parametrize("name, text, message", [
    ("a.csv", "name,x,t\ndoor,0,1\n", r"a.csv: line 1: no column 'y'"),
    ("a.csv", "name,x,y,t\ndoor,0,0,1\nlift,ten,0,2\n", r"a.csv: line 3: field 'x' must be a number"),
    ("a.csv", "name,x,y,t\ndoor,0,0,5\nlift,1,0,2\n", r"a.csv: line 3: field 't' = 2.0 is before"),
    ("a.csv", "name,x,y,t\ndoor,0,0,\nlift,1,0,2\n", r"a.csv: line 2: field 't' is missing"),
    ("a.csv", "name,x,y,t\ndoor,0,0,1\n", r"1 checkpoint\(s\): need at least 2"),
    ("a.csv", "name,x,y\ndoor,0,0\nlift,1,0\n", r"a route without times: give the passing times with --taps"),
    ("a.json", '[{"x": 0, "y": 0, "t": 0},\n {"x": 1, "t": 1}]', r"a.json: entry 2: field 'y' is missing"),
    ("a.json", '[{"x": 0, "y": 0, "t": 0},\n {"x": 1 "y": 1}]', r"a.json: line 2: not valid JSON"),
    ("a.json", '{"points": []}', r"a.json: expected a list of checkpoints"),
    ("a.json", '[{"x": 0, "y": 0, "t": 0}, {"x": 1, "y": 1, "t": Infinity}]',
     r"a.json: line 1: field '\[1\].t': Infinity is not a JSON number"),
])
def test_bad_checkpoint_files_name_file_line_and_field(tmp_path, name, text, message):
    with pytest.raises(CheckpointError, match=message):
        read_checkpoints(write(tmp_path, name, text))


def test_bad_taps_name_the_tap(tmp_path):
    route = write(tmp_path, "route.csv", "name,x,y\ndoor,0,0\nlift,10,0\n")
    with pytest.raises(CheckpointError, match=r"taps.txt: line 4: tap 3 but the route has 2 points"):
        read_checkpoints(route, taps=write(tmp_path, "taps.txt", "t\n1\n2\n3\n"))
    with pytest.raises(CheckpointError, match=r"taps.csv: line 3: field 'name' = 'roof' is not a point"):
        read_checkpoints(route, taps=write(tmp_path, "taps.csv", "name,t\ndoor,1\nroof,2\n"))
    with pytest.raises(CheckpointError, match=r"tap 2: field 't' = 0.5 is before"):
        read_checkpoints(route, taps=write(tmp_path, "taps2.txt", "1\n0.5\n"))
    with pytest.raises(CheckpointError, match=r"nothere.txt: no such file"):
        read_checkpoints(route, taps=tmp_path / "nothere.txt")


def test_passings_outside_the_recording_are_refused():
    check_within(EXPECTED, 0.0, 20.5, "cp.csv")
    with pytest.raises(CheckpointError, match=r"cp.csv: checkpoint 3 \(stairs\): field 't' = 20.0 s is"):
        check_within(EXPECTED, 0.0, 15.0, "cp.csv")


def test_sidecar_checkpoints_get_names():
    expected = [{"name": "P1", "x": 1.0, "y": 2.0, "t": 0.0}]
    assert from_sidecar({"checkpoints": [{"t": 0, "x": 1, "y": 2}]}) == expected
