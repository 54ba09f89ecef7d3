"""A broken input gives a refusal (one line, exit 2) or a stated repair, never a number.

Every case is generated here from the simulated thesis walk and each defect case failed
on the code before it: a confident answer from a broken input, or a traceback. The helpers
(``refused``: exit 2 and one ``pdr: error:`` line) are those of ``tests/test_hostile.py``.
"""

from __future__ import annotations

import json
import threading

import numpy as np
import pandas as pd
import pytest
from test_hostile import refused, sidecar_of, succeeds, variant

from pdr_lib.simulate import simulate_walk, write_walk


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    """The simulated thesis walk (seed 1, 20 Hz, 144 steps, 99.42 m) as CSV + sidecar."""
    return write_walk(simulate_walk(seed=1), tmp_path_factory.mktemp("walk") / "walk.csv")


def _without_rate(walk):
    meta = sidecar_of(walk)
    meta.pop("rate_hz", None)
    return meta


# ------------------------------------------------------------------ regularity on the whole time axis

def test_a_rate_change_inside_the_file_is_found_and_resampled(capsys, tmp_path, walk):
    samples = pd.read_csv(walk)
    change = int(len(samples) * 0.55)  # 20 Hz for 55 % of the walk, then every other sample: 10 Hz
    path = variant(walk, tmp_path, samples=pd.concat([samples.iloc[:change], samples.iloc[change::2]]),
                   meta=_without_rate(walk))
    out, _ = succeeds(capsys, "info", path, "--json")
    info = json.loads(out)
    assert info["regular"] is False
    at = samples["t"].iloc[change - 1]
    assert "from 20 Hz to 10 Hz" in info["timing_anomaly"] and f"{at:g}" in info["timing_anomaly"]
    out, err = succeeds(capsys, "track", path, "--json")
    assert "resampled" in err and "the rate changes from 20 Hz to 10 Hz" in err
    true_m = sidecar_of(walk)["truth"]["distance_m"]
    assert abs(json.loads(out)["distance_m"] - true_m) < 0.05 * true_m  # used as 20 Hz: 8.6 % short


def test_a_burst_of_dropped_samples_is_found_and_resampled(capsys, tmp_path, walk):
    samples = pd.read_csv(walk)
    keep = np.ones(len(samples), dtype=bool)
    keep[1000:1400:2] = False  # 200 samples lost in 20 s: every interval there is twice the median
    path = variant(walk, tmp_path, samples=samples[keep], meta=_without_rate(walk))
    out, _ = succeeds(capsys, "info", path, "--json")
    info = json.loads(out)
    assert info["regular"] is False and info["gaps"] == []
    assert "burst" in info["timing_anomaly"] and "about 200 samples missing" in info["timing_anomaly"]
    out, err = succeeds(capsys, "track", path, "--json")
    assert "about 200 samples missing" in err
    resampled = json.loads(out)["n_steps"]
    out, _ = succeeds(capsys, "track", walk, "--json")
    # as the walk itself (144 true steps; with the chapter-6 rules 139 when used as uniformly sampled)
    assert resampled == json.loads(out)["n_steps"]


def test_jitter_without_drift_stays_regular(capsys, tmp_path, walk):
    samples = pd.read_csv(walk)
    rng = np.random.default_rng(3)
    samples["t"] += rng.uniform(-0.004, 0.004, len(samples))  # ±8 % of an interval, no drift
    path = variant(walk, tmp_path, samples=samples, meta=_without_rate(walk))
    out, _ = succeeds(capsys, "info", path, "--json")
    assert json.loads(out)["regular"] is True and json.loads(out)["timing_anomaly"] is None


# ------------------------------------------------------------------ JSON files: one loader, one line

HUGE_INT = "1" * 5000  # past Python's 4,300-digit int-string limit (a ValueError deep in json)


def _profile(tmp_path, text: str):
    path = tmp_path / "me.json"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("case, words", [
    ("huge int", ("line 2", "'x'", "5000 digits")),
    ("deep", ("nested too deeply",)),
    ("1e400", ("'x'", "1e400 (beyond ±1.8e308)")),
])
def test_every_json_file_refuses_what_json_cannot_hold(capsys, tmp_path, walk, case, words):
    text = {"huge int": '{"version": 1,\n "x": ' + HUGE_INT + "}",
            "deep": "[" * 100_000 + "]" * 100_000, "1e400": '{"version": 1, "x": 1e400}'}[case]
    sidecar = variant(walk, tmp_path, name="side", sidecar_text=text.replace('"version": 1', '"name": "w"'))
    line = refused(capsys, "info", sidecar, words=words)
    assert "side.json" in line
    profile = _profile(tmp_path, text)
    line = refused(capsys, "track", walk, "--profile", profile, words=words)
    assert "me.json" in line
    checkpoints = tmp_path / "points.json"
    checkpoints.write_text(text.replace('"version": 1', '"checkpoints": []'), encoding="utf-8")
    line = refused(capsys, "evaluate", walk, "--checkpoints", checkpoints, words=words)
    assert "points.json" in line
    fixes = tmp_path / "fixes.json"
    fixes.write_text(text.replace('"version": 1', '"fixes": []'), encoding="utf-8")
    line = refused(capsys, "track", walk, "--fixes", fixes, words=words)
    assert "fixes.json" in line


@pytest.mark.parametrize("change, words", [
    ({"truth": {"walking_bouts": "all"}}, ("truth.walking_bouts", "list")),
    ({"truth": {"walking_bouts": [{}]}}, ("truth.walking_bouts[0]", "start, end, step_times")),
    ({"truth": {"walking_bouts": [{"start": 0, "end": 5, "step_times": [], "length_m": "far"}]}},
     ("truth.walking_bouts[0].length_m",)),
    ({"geomagnetic_field": {}}, ("geomagnetic_field.inclination_deg", "missing")),
    ({"geomagnetic_field": {"inclination_deg": 50, "intensity_uT": 1e308}},
     ("geomagnetic_field.intensity_uT",)),
    ({"units": "SI"}, ("units",)),
])
def test_sidecar_structures_are_checked_at_reading(capsys, tmp_path, walk, change, words):
    path = variant(walk, tmp_path, meta={**sidecar_of(walk), **change})
    for command in ("info", "track", "steps"):
        assert "rec.json" in refused(capsys, command, path, words=words)


@pytest.mark.parametrize("section, words", [
    ({"step_length": {"model": "zijlstra-hof", "params": {"c": -1.26, "sensor_height_m": 1.02}}},
     ("'c'", "(0, 10]", "-1.26")),
    ({"step_length": {"model": "weinberg", "params": {"K": -0.5, "units": "g"}}}, ("'K'", "(0, 10]")),
    ({"step_length": {"model": "zijlstra-hof", "params": {"c": 1e300, "sensor_height_m": 1.02}}}, ("'c'",)),
    ({"step_length": {"model": "frequency", "params": {"a": 1e300, "b": 0.4}}}, ("typical walking steps",)),
    ({"step_length": {"model": "zijlstra-hof", "params": {"c": 1.2, "sensor_height_m": 40}}},
     ("sensor_height_m",)),
    ({"step_length": {"model": "weinberg", "params": {"K": 0.9}, "turn_half_deg": 1e9}}, ("turn_half_deg",)),
    ({"compass": {"offset_uT": [0, 0], "soft_iron": [[0, 0], [0, 0]]}}, ("compass.soft_iron", "singular")),
    ({"compass": {"offset_uT": [1e308, 0], "soft_iron": [[1, 0], [0, 1]]}}, ("compass.offset_uT[0]",)),
    ({"compass": {"offset_uT": {"x": 0}}}, ("compass.offset_uT", "list of 2 or 3")),
    ({"compass": {"offset_uT": [0, 0], "soft_iron": [[1, 0], [0, -1]]}}, ("mirrored",)),
])
def test_profile_parameters_are_range_checked_like_their_options(capsys, tmp_path, walk, section, words):
    profile = _profile(tmp_path, json.dumps({"version": 1, **section}))
    line = refused(capsys, "track", walk, "--profile", profile, words=words)
    assert "me.json" in line


def test_k_from_a_profile_and_from_the_command_line_share_one_range(capsys, walk, tmp_path):
    option = refused(capsys, "track", walk, "--K", "-0.5")
    profile = _profile(tmp_path, json.dumps({"version": 1, "step_length": {
        "model": "weinberg", "params": {"K": -0.5, "units": "g"}}}))
    from_file = refused(capsys, "track", walk, "--profile", profile)
    assert "(0, 10]" in option and "(0, 10]" in from_file


def test_the_heading_offset_is_range_checked(capsys, walk):
    for command in ("track", "evaluate"):
        refused(capsys, command, walk, "--heading-offset", "1e20", words=("--heading-offset", "[-360, 360]"))


def test_record_refuses_a_nan_declination(capsys, tmp_path):
    refused(capsys, "record", "--accel", tmp_path / "port", "--out", tmp_path / "r.csv",
            "--declination", "nan", words=("--declination",))


def test_record_with_a_garbage_compass_is_an_error_not_zero_rows(capsys, tmp_path):
    from pdr_lib.devices.emulator import Emulator, parse_fault

    short = simulate_walk(route="straight", length_m=6.0, standing_s=(1.0, 1.0), seed=3).recording
    emulator = Emulator(short, speed=1.0, faults=tuple(parse_fault("compass.garble:1")))
    thread = threading.Thread(target=emulator.run, daemon=True)
    thread.start()
    try:
        paths = emulator.paths()
        line = refused(capsys, "record", "--compass", paths["compass"], "--accel", paths["accel"],
                       "--out", tmp_path / "r.csv", "--duration", "1.5", "--quiet",
                       words=("no row recorded", "compass 0 readings"))
    finally:
        emulator.stop()
        thread.join(10)
    assert "r.csv" in line


# ------------------------------------------------------------------ checkpoints and reference steps

def _truth_changed(walk, tmp_path, change, name="rec"):
    meta = sidecar_of(walk)
    change(meta["truth"])
    return variant(walk, tmp_path, name=name, meta=meta)


def _swap_two(truth):
    truth["checkpoints"][1]["t"], truth["checkpoints"][2]["t"] = \
        truth["checkpoints"][2]["t"], truth["checkpoints"][1]["t"]


def _share_a_time(truth):
    truth["checkpoints"][2]["t"] = truth["checkpoints"][1]["t"]


@pytest.mark.parametrize("change, words", [
    (_swap_two, ("truth.checkpoints[2]", "not after checkpoint 2", "time order")),
    (_share_a_time, ("truth.checkpoints[2]", "each at its own time")),
    (lambda truth: truth["checkpoints"][0].update(t=-30.0), ("truth.checkpoints[0]", "outside")),
    (lambda truth: truth["checkpoints"][4].update(t=500.0), ("truth.checkpoints[4]", "outside")),
    (lambda truth: truth.update(step_times=[t + 1000 for t in truth["step_times"]]),
     ("truth.step_times[0]", "reference step 1", "outside the recording")),
    (lambda truth: truth.update(distance_m=0), ("truth.distance_m", "> 0 m")),
    (lambda truth: [c.update(x=1.0, y=2.0) for c in truth["checkpoints"]], ("checkpoints", "one point")),
])
def test_sidecar_truth_is_checked_against_the_recording_in_every_command(capsys, tmp_path, walk, change,
                                                                         words):
    path = _truth_changed(walk, tmp_path, change)
    for argv in (("track",), ("track", "--json"), ("evaluate",), ("steps",), ("info",)):
        assert "rec.json" in refused(capsys, *argv, path, words=words)


@pytest.mark.parametrize("rows, words", [
    ("door,49.09,21.14,0.5\nlift,49.09,46.51,30\nhall,71.85,46.51,30\n", ("line 4", "each at its own time")),
    ("door,1,1,0.5\nlift,1,1,30\n", ("'x', 'y'", "one point")),
    ("door,1e308,1,0.5\nlift,1,1,30\n", ("line 2", "'x'", "coordinate")),
])
def test_a_checkpoint_file_is_checked_the_same_way(capsys, tmp_path, walk, rows, words):
    """(Out of order and outside the recording were refused already: tests/test_checkpoints.py.)"""
    points = tmp_path / "points.csv"
    points.write_text("name,x,y,t\n" + rows, encoding="utf-8")
    assert "points.csv" in refused(capsys, "evaluate", walk, "--checkpoints", points, words=words)


def test_a_fix_at_1e308_is_refused_not_a_traceback(capsys, tmp_path, walk):
    fixes = tmp_path / "fixes.json"
    fixes.write_text(json.dumps([{"t": 10, "x": 1e308, "y": 0}, {"t": 30, "x": 5, "y": 5}]), encoding="utf-8")
    for argv in (("track",), ("track", "--json"), ("evaluate",)):
        refused(capsys, *argv, walk, "--fixes", fixes, words=("fixes.json", "fix 1", "'x'", "coordinate"))


def test_a_checkpoint_passed_twice_at_once_says_undefined_not_a_traceback(capsys, tmp_path, walk):
    def back_at_the_start(truth):  # checkpoint 2 at checkpoint 1's place: nothing walked between them
        truth["checkpoints"][1].update(x=truth["checkpoints"][0]["x"], y=truth["checkpoints"][0]["y"])
    path = _truth_changed(walk, tmp_path, back_at_the_start)
    out, _ = succeeds(capsys, "track", path)
    second = next(line for line in out.splitlines() if line.strip().startswith("2: t ="))
    assert "% of the distance walked" not in second and "error" in second


# ------------------------------------------------------------------ non-finite results

@pytest.mark.parametrize("latitude", ["90", "-90"])
def test_the_declination_at_a_pole_is_refused(capsys, walk, latitude):
    refused(capsys, "declination", latitude, "0", "2020", words=("pole", "undefined"))
    for argv in (("track",), ("track", "--json"), ("evaluate", "--json")):
        refused(capsys, *argv, walk, "--lat", latitude, "--lon", "0", "--date", "2020", words=("pole",))


def test_a_pole_in_the_sidecar_is_refused(capsys, tmp_path, walk):
    path = variant(walk, tmp_path, meta={**sidecar_of(walk), "place": {"lat": 90, "lon": 0, "date": "2020"}})
    refused(capsys, "track", path, "--json", words=("pole",))


# ------------------------------------------------------------------ units the numbers do not say

def _field_scaled(walk, tmp_path, factor, stated=None):
    samples = pd.read_csv(walk)
    samples[["mx", "my", "mz"]] *= factor
    meta = sidecar_of(walk)
    meta["units"] = {k: v for k, v in meta["units"].items() if k != "mag"}
    if stated:
        meta["units"]["mag"] = stated
    return variant(walk, tmp_path, samples=samples, meta=meta)


@pytest.mark.parametrize("factor, words", [(0.01, ("gauss", "multiply mx, my, mz by 100")),
                                           (10.0, ("milligauss", "by 0.1", "units"))])
def test_a_magnetometer_in_gauss_or_milligauss_is_refused_naming_the_unit(capsys, tmp_path, walk, factor,
                                                                          words):
    path = _field_scaled(walk, tmp_path, factor)
    profile = tmp_path / "me.json"
    for argv in (("info", path), ("track", path), ("calibrate", "compass", path, "--profile", profile)):
        assert "column 'mx'" in refused(capsys, *argv, words=words)
    assert not profile.exists()  # no gauss offset written as µT


def test_a_large_field_stated_as_microtesla_is_read(capsys, tmp_path, walk):
    out, _ = succeeds(capsys, "info", _field_scaled(walk, tmp_path, 10.0, stated="uT"), "--json")
    assert json.loads(out)["samples"] == 1672


def _turn(tmp_path, degrees: float, name="turn"):
    """A level turn in place at 20 Hz through ``degrees``, field 25 µT horizontal, 40 µT down."""
    t = np.arange(600) / 20.0
    heading = np.deg2rad(np.linspace(0.0, degrees, len(t)))
    frame = pd.DataFrame({"t": t, "ax": 0.0, "ay": 0.0, "az": 9.81, "mx": 25 * np.cos(heading) + 7.0,
                          "my": -25 * np.sin(heading) - 3.0, "mz": -40.0})
    path = tmp_path / f"{name}.csv"
    frame.to_csv(path, index=False)
    return path


@pytest.mark.parametrize("method", ["circle", "ellipse", "printed", "percentile"])
@pytest.mark.parametrize("degrees", [0.0, 19.0])
def test_every_compass_method_refuses_what_auto_refuses(capsys, tmp_path, method, degrees):
    path, profile = _turn(tmp_path, degrees), tmp_path / "me.json"
    refused(capsys, "calibrate", "compass", path, "--profile", profile, "--method", method,
            words=("turn.csv", "round: need at least 150°"))
    assert not profile.exists()


def test_a_full_turn_still_calibrates_with_every_method(capsys, tmp_path):
    path = _turn(tmp_path, 400.0)
    for method in ("auto", "circle", "ellipse", "percentile"):
        succeeds(capsys, "calibrate", "compass", path, "--profile", tmp_path / f"{method}.json",
                 "--method", method)


def test_time_in_minutes_is_refused_naming_the_unit(capsys, tmp_path, walk):
    samples = pd.read_csv(walk)
    samples["t"] /= 60.0
    path = variant(walk, tmp_path, samples=samples, meta=_without_rate(walk))
    for command in ("info", "steps", "track"):
        refused(capsys, command, path, words=("column 't'", "minutes", "multiply t by 60"))


def test_a_fast_recording_in_seconds_is_not_taken_for_minutes(capsys, tmp_path, walk):
    from pdr_lib.io.recording import read_recording, resample_uniform, write_recording

    recording = read_recording(walk)
    fast = resample_uniform(recording, 400.0)
    fast.meta.pop("rate_hz")
    out, _ = succeeds(capsys, "track", write_recording(fast, tmp_path / "fast.csv"), "--json")
    assert abs(json.loads(out)["n_steps"] - 144) <= 3


@pytest.mark.parametrize("argv, words", [
    (("live", "--declination", "nan"), ("--declination", "finite")),
    (("live", "--K", "-0.5"), ("--K", "(0, 10]")),
    (("calibrate", "steps", "REC", "--distance", "99", "--profile", "PROFILE", "--height", "1e9"),
     ("--height", "[0.5, 2.6] m")),
])
def test_the_other_commands_share_the_option_ranges(capsys, tmp_path, walk, argv, words):
    argv = [{"REC": walk, "PROFILE": tmp_path / "me.json"}.get(a, a) for a in argv]
    refused(capsys, *argv, words=words)
    assert not (tmp_path / "me.json").exists()


def test_a_profile_height_is_range_checked_like_the_option(capsys, tmp_path, walk):
    profile = _profile(tmp_path, json.dumps({"version": 1, "person": {"height_m": 170},
                                             "step_length": {"model": "weinberg", "params": {"K": 0.9}}}))
    refused(capsys, "track", walk, "--profile", profile, words=("me.json", "person.height_m", "[0.5, 2.6] m"))
