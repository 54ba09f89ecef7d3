"""Step-length models (ch. 5), their fitting, calibration profiles and the composed tracker."""

import json

import numpy as np
import pytest

from pdr_lib.cli.main import main
from pdr_lib.io.recording import from_arrays, write_recording
from pdr_lib.length import models as length_models
from pdr_lib.simulate import simulate_walk, write_walk
from pdr_lib.steps import DETECTORS
from pdr_lib.track.batch import columns_of, iter_chunks, make_tracker, track
from pdr_lib.track.events import events_frame
from pdr_lib.track.params import TrackerParams


def random_features(n, rng):
    return length_models.StepFeatures(rng.uniform(2, 8, n), rng.uniform(0.4, 0.8, n), rng.uniform(0.5, 4, n),
                           rng.uniform(0.01, 0.05, n))


def test_weinberg_model_is_the_formula_and_K_carries_its_unit():
    f = length_models.StepFeatures(np.array([9.80665, 4.0]), np.array([0.5, 0.5]), np.zeros(2), np.zeros(2))
    assert length_models.Weinberg(0.95, "g").lengths(f)[0] == pytest.approx(0.95)
    same = length_models.Weinberg(length_models.convert_K(0.95, "g", "m/s2"), "m/s2").lengths(f)
    assert same == pytest.approx(length_models.Weinberg(0.95, "g").lengths(f))
    expected = float(length_models.weinberg(4.0, 0.95, "g"))
    assert length_models.Weinberg(0.95, "g").lengths(f)[1] == pytest.approx(expected)
    with pytest.raises(ValueError):
        length_models.Weinberg(1.0, "cm/s2")


@pytest.mark.parametrize("name", list(length_models.MODELS))
def test_fitting_recovers_the_parameters_of_walks_the_model_made(name):
    rng = np.random.default_rng(3)
    truth = length_models.default_model(name, 1.80)
    # Parameters away from the starting model, so the fit must move them.
    truth = truth.with_theta(truth.theta() * rng.uniform(0.8, 1.3, len(truth.theta())))
    walks = []
    for _ in range(12):
        f = random_features(int(rng.integers(10, 40)), rng)
        walks.append((f, float(truth.lengths(f).sum())))
    fitted = length_models.fit_model(length_models.default_model(name, 1.80), walks)
    assert fitted.theta() == pytest.approx(truth.theta(), rel=1e-6)
    # One walk: only the scale is fitted, and that walk then comes out exactly its length.
    one = length_models.fit_model(length_models.default_model(name, 1.80), walks[:1])
    assert one.lengths(walks[0][0]).sum() == pytest.approx(walks[0][1], rel=1e-9)


def test_excursion_of_a_known_vertical_oscillation():
    fs, f, amplitude = 100.0, 2.0, 0.02
    t = np.arange(int(fs / f) + 1) / fs  # one step, both heel strikes included (as the tracker cuts it)
    a = -amplitude * (2 * np.pi * f) ** 2 * np.sin(2 * np.pi * f * t)  # z = A sin: up and down by 2A
    assert length_models.step_excursion(a + 9.81, fs) == pytest.approx(2 * amplitude, rel=0.02)


def test_zijlstra_hof_is_the_inverted_pendulum_chord():
    leg, h = 1.0, 0.03
    f = length_models.StepFeatures(np.ones(1), np.ones(1), np.ones(1), np.array([h]))
    # A leg of length l pivoting over the foot drops by h when it is at half-step s/2 from vertical.
    half_step = np.sqrt(leg**2 - (leg - h) ** 2)
    assert length_models.ZijlstraHof(1.0, leg).lengths(f)[0] == pytest.approx(2 * half_step)
    assert length_models.default_model("zijlstra-hof", 1.80).sensor_height_m == pytest.approx(1.08)


def test_turn_factor_and_the_stride_turn_across_north():
    assert length_models.turn_factor([0.0, 31.0, -62.0]) == pytest.approx([1.0, 0.5, 1 / 3])
    from pdr_lib.studies.step_length import stride_turn_deg

    turns = stride_turn_deg([350.0, 10.0, 30.0, 30.0])  # a 20° turn per step, through north
    assert turns == pytest.approx([0.0, 20.0, 20.0, 10.0])


def test_model_from_params_round_trip_and_bad_fields():
    for name in length_models.MODELS:
        model = length_models.default_model(name, 1.65)
        back = length_models.model_from_params(name, model.params())
        assert type(back) is type(model)
        for key, value in model.params().items():
            assert getattr(back, key) == (pytest.approx(value, abs=1e-6) if key != "units" else value)
    with pytest.raises(ValueError, match="no parameter"):
        length_models.model_from_params("weinberg", {"K": 0.9, "Q": 1})
    with pytest.raises(ValueError, match="finite"):
        length_models.model_from_params("constant", {"length_m": "long"})
    with pytest.raises(ValueError, match="height"):
        length_models.default_model("zijlstra-hof", 170.0)  # centimetres


@pytest.fixture(scope="module")
def walk():
    return simulate_walk(route="thesis", user="B", pace="normal", rate_hz=20, seed=1)


@pytest.mark.parametrize("name", [None, *DETECTORS])
def test_any_detector_model_and_heading_compose_and_stream_equals_batch(walk, name):
    recording = walk.recording
    detector = DETECTORS[name]() if name else None
    model = length_models.default_model("zijlstra-hof", 2.0)
    params = TrackerParams(turn_half_deg=36.0)
    batch = track(recording, params, detector=detector, model=model).steps
    tracker = make_tracker(recording, params, detector=detector, model=model)
    events = []
    for chunk in iter_chunks(columns_of(recording), [7] * 100000):
        events += tracker.update(chunk)
    streamed = events_frame(events + tracker.flush())
    assert streamed.equals(batch)
    true_steps = len(recording.truth["step_times"])
    if name != "combined":  # the foot method is not for a waist belt
        assert abs(len(batch) - true_steps) <= 2
        assert batch.length_m.sum() == pytest.approx(recording.truth["distance_m"], rel=0.05)


def test_default_configuration_is_the_thesis_weinberg(walk):
    steps = track(walk.recording).steps
    assert steps.length_m.to_numpy() == pytest.approx(length_models.weinberg(steps.vertical_range, 0.95, "g"))


def test_distance_without_a_heading_source(tmp_path, walk, capsys):
    rec = walk.recording
    bare = from_arrays(rec.t, rec.acc, meta={"rate_hz": rec.rate_hz})
    path = write_recording(bare, tmp_path / "belt.csv")
    assert main(["track", str(path), "--json"]) == 0
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert "no heading source" in captured.err and "one direction" in captured.err
    assert abs(out["n_steps"] - len(rec.truth["step_times"])) <= 2
    end = out["track"][-1]
    assert end[1] == pytest.approx(0.0, abs=1e-9)  # along north
    assert end[2] == pytest.approx(out["distance_m"], abs=1e-3)
    assert out["distance_m"] == pytest.approx(rec.truth["distance_m"], rel=0.06)


def test_calibrate_then_track_with_the_profile(tmp_path, capsys):
    paths = {}
    for pace, seed in (("normal", 21), ("fast", 22), ("slow", 23)):
        w = simulate_walk(route="straight", user="A", pace=pace, rate_hz=20, seed=seed, length_m=30.0)
        paths[pace] = write_walk(w, tmp_path / f"{pace}.csv")
    profile = tmp_path / "me.json"
    assert main(["calibrate", str(paths["normal"]), "--distance", "30", "--profile", str(profile),
                 "--height", "1.77"]) == 0
    written = json.loads(profile.read_text())
    assert written["version"] == 1 and written["person"]["height_m"] == 1.77
    section = written["step_length"]
    assert section["model"] == length_models.DEFAULT_MODEL and len(section["fitted_on"]) == 1
    assert section["fitted_on"][0]["estimated_m"] == pytest.approx(30.0, abs=1e-3)
    capsys.readouterr()
    assert main(["track", str(paths["normal"]), "--profile", str(profile), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["distance_m"] == pytest.approx(30.0, abs=0.01)
    # A second call adds walks; the fit uses all three.
    assert main(["calibrate", "steps", str(paths["fast"]), str(paths["slow"]), "--distance", "30", "30",
                 "--pace", "fast", "--profile", str(profile)]) == 0
    section = json.loads(profile.read_text())["step_length"]
    assert len(section["fitted_on"]) == 3
    total = sum(w["estimated_m"] for w in section["fitted_on"])
    assert total == pytest.approx(90.0, rel=0.01)  # one parameter, least squares over the three
    assert all(abs(w["estimated_m"] - 30.0) < 2.5 for w in section["fitted_on"])
    # A compass section written by the other calibration is kept and tolerated.
    data = json.loads(profile.read_text())
    data["compass"] = {"offset_uT": [1.0, 2.0, 3.0]}
    profile.write_text(json.dumps(data))
    capsys.readouterr()
    # --heading compass: the heading the fit was made with (with a compass section the default would
    # take the calibrated magnetometer, whose per-step heading changes shorten the steps differently).
    argv = ["track", str(paths["fast"]), "--profile", str(profile), "--json", "--heading", "compass"]
    assert main(argv) == 0
    fast = next(w for w in section["fitted_on"] if w["pace"] == "fast")
    # As fitted (28.20 m with the chapter-6 steps; band-peaks at the waist since D-0.8).
    assert json.loads(capsys.readouterr().out)["distance_m"] == pytest.approx(fast["estimated_m"], abs=0.01)
    assert section["detector"] == "band-peaks" and 27.0 < fast["estimated_m"] < 32.5


@pytest.mark.parametrize("content, message", [
    ("{not json", "not valid JSON"),
    ('{"version": 1, "compass": {}}', "no 'step_length' section"),
    ('{"version": 1, "step_length": {"model": "stilts", "params": {}}}', "unknown step-length model"),
    ('{"version": 1, "step_length": {"model": "weinberg", "params": {"K": "x"}}}', "finite number"),
    ('{"version": 1, "step_length": {"model": "weinberg", "params": {"K": 0.9}, "detector": "?"}}',
     "detector"),
])
def test_a_bad_profile_is_one_line_and_exit_2(tmp_path, walk, capsys, content, message):
    path = write_walk(walk, tmp_path / "walk.csv")
    profile = tmp_path / "bad.json"
    profile.write_text(content)
    assert main(["track", str(path), "--profile", str(profile)]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1 and str(profile) in err


def test_too_few_steps_to_calibrate_is_exit_2(tmp_path, capsys):
    w = simulate_walk(route="straight", user="B", pace="normal", rate_hz=20, seed=5, length_m=3.0)
    path = write_walk(w, tmp_path / "short.csv")
    assert main(["calibrate", str(path), "--distance", "3", "--profile", str(tmp_path / "p.json")]) == 2
    err = capsys.readouterr().err
    assert "steps detected" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "p.json").exists()
    assert main(["calibrate", str(path), "--distance", "3", "4", "--profile", str(tmp_path / "p.json")]) == 2


def test_delta_a_per_step_raw_and_smoothed_on_a_known_oscillation():
    from pdr_lib.studies.weinberg_k import delta_a_per_step

    fs, f, amplitude = 100.0, 2.0, 3.0
    t = np.arange(0, 10, 1 / fs)
    a = amplitude * np.sin(2 * np.pi * f * t)
    steps = np.arange(2.0, 9.0, 1 / f)
    raw = delta_a_per_step(t, a, steps, None, 1)
    assert raw == pytest.approx(2 * amplitude, rel=5e-3)  # peaks fall between samples
    # A 0.4 s average keeps |sinc(f·0.4 s)| of a 2 Hz oscillation: sin(0.8π) / (0.8π) = 0.234.
    smoothed = delta_a_per_step(t, a, steps, None, "0.4s")
    assert smoothed == pytest.approx(2 * amplitude * np.sin(0.8 * np.pi) / (0.8 * np.pi), rel=0.02)
    at_20 = delta_a_per_step(t, a, steps, 20.0, 8)  # 8 samples at 20 Hz: the same 0.4 s
    assert at_20 == pytest.approx(smoothed, rel=0.05)


def test_fit_turn_half_recovers_a_known_shortening():
    import pandas as pd

    from pdr_lib.studies.step_length import fit_turn_half_deg

    turn = np.concatenate((np.zeros(50), np.linspace(5, 60, 200)))  # straight strides, then turning ones
    table = pd.DataFrame({"turn_per_step_deg": turn, "K": 0.6 * length_models.turn_factor(turn, 25.0)})
    assert fit_turn_half_deg(table) == pytest.approx(25.0, rel=1e-6)


def test_fitted_models_lopo_recovers_a_family_that_made_the_strides():
    """Strides made by the frequency family with one (a, b) for everybody: fitted on two people it
    sizes the third exactly; the default, 10 % long everywhere, is 10 % off, and rescaled it is exact."""
    import pandas as pd

    from pdr_lib.studies.step_length import fitted_models_lopo

    rng = np.random.default_rng(3)
    rows, heights = [], {}
    for person, height in (("HA-001", 1.6), ("HA-002", 1.7), ("MS-001", 1.8)):
        for trial in (1, 2):
            name = f"{person}-Test11-Trial{trial}"
            heights[name] = height
            duration = rng.uniform(0.45, 0.9, 30)
            turn = rng.uniform(0.0, 40.0, 30)
            stride = height * (0.1 + 0.35 / duration) * length_models.turn_factor(turn)
            rows += [{"recording": name, "stride_m": s, "model_m": 1.1 * s, "step_duration_s": d,
                      "turn_per_step_deg": h, "delta_a": 5.0, "variance": 2.0}
                     for s, d, h in zip(stride, duration, turn)]
    out = fitted_models_lopo(pd.DataFrame(rows), heights).set_index("family")
    assert out.loc["default (not fitted)", "mean |error| %"] == pytest.approx(10.0, abs=1e-9)
    assert out.loc["default × scale", "mean |error| %"] == pytest.approx(0.0, abs=1e-9)
    assert out.loc["frequency (5.3)", "mean |error| %"] == pytest.approx(0.0, abs=1e-9)
    # a single-column family cannot make a line through the origin fit a + b·f: it is off
    assert out.loc["Weinberg (5.2)", "mean |error| %"] > 1.0
    assert len(out.loc["frequency (5.3)", "errors_%"].split()) == 6
    # without turn shortening (a notebook knob) the frequency family no longer matches the strides
    plain = fitted_models_lopo(pd.DataFrame(rows), heights, turn_half_deg=None).set_index("family")
    assert plain.loc["default (not fitted)", "mean |error| %"] == pytest.approx(10.0, abs=1e-9)
    assert plain.loc["frequency (5.3)", "mean |error| %"] > 1.0
