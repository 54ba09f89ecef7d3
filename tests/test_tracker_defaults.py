"""pdr track's defaults: the detector by placement, the walker's height from the sidecar, and the
calibration's plausibility bound (pdr_lib.track.defaults, step_profile, commands/track.py)."""

import json

import numpy as np
import pytest

from pdr_lib.cli.main import main
from pdr_lib.io.recording import Recording, read_recording
from pdr_lib.length import models as length_models
from pdr_lib.paths import DATA
from pdr_lib.simulate import USERS, simulate_walk, write_walk
from pdr_lib.track import defaults as track_defaults
from pdr_lib.track import step_config


def _with_placement(placement):
    meta = {} if placement is None else {"placement": placement}
    return Recording(samples=None, meta=meta)


@pytest.mark.parametrize("placement, group, detector", [
    # No placement and no samples to infer it from: taken as a phone (D-0.8), as pdr steps takes it.
    (None, "phones", "zero-crossing"), ("", "phones", "zero-crossing"),
    ("lower back (waist belt), sensor upright", "waist", "band-peaks"),
    ("waist belt (simulated H48C accelerometer and HMR3300 compass)", "waist", "band-peaks"),
    ("trouser back pocket", "phones", "zero-crossing"), ("phone held flat in front of the body", "phones",
                                                          "zero-crossing"),
    ("left foot (shoe-mounted)", "feet", "combined"),
])
def test_the_default_detector_follows_the_placement(placement, group, detector):
    recording = _with_placement(placement)
    assert track_defaults.placement_group(recording) == group
    assert track_defaults.detector_for(recording) == detector
    assert step_config.StepConfig(length_models.default_model(), "auto").detector_for(recording) == detector
    config = step_config.StepConfig(length_models.default_model(), "template")
    assert config.detector_for(recording) == "template"


def test_every_detector_of_the_library_is_available_to_the_tracker():
    from pdr_lib.steps import METHODS, TRACKER_METHODS

    assert set(METHODS) | set(TRACKER_METHODS) | {"chapter6", "auto"} == set(step_config.DETECTOR_NAMES)
    assert not set(TRACKER_METHODS) & set(METHODS)  # pdr steps' methods are judged on the count alone


@pytest.mark.parametrize("meta, height, source", [
    ({"height_m": 1.81}, 1.81, "sidecar height_m"),
    ({"participant": {"height_m": 1.59}}, 1.59, "sidecar participant.height_m"),
    ({"source": "simulated", "leg_m": 1.06}, 1.06 / 0.53, "sidecar leg_m / 0.53"),  # an old sidecar
    ({"height_m": 17.0}, None, "none"),  # centimetres or garbage: ignored, not trusted
    ({"height_m": True}, None, "none"),
    ({"leg_m": 1.06}, None, "none"),  # leg length of a real person: no ratio known
    ({}, None, "none"),
])
def test_height_from_the_sidecar(meta, height, source):
    got, where = track_defaults.height_of(meta)
    assert where == source
    assert (got is None) if height is None else got == pytest.approx(height)


def test_a_simulated_sidecar_carries_the_walkers_height_and_pdr_track_uses_it(tmp_path, capsys):
    walk = simulate_walk(route="straight", user="A", pace="normal", rate_hz=20, seed=4, length_m=30.0)
    assert walk.recording.meta["height_m"] == pytest.approx(USERS["A"].height, abs=1e-4)
    path = write_walk(walk, tmp_path / "a.csv")
    assert read_recording(path).meta["height_m"] == pytest.approx(USERS["A"].height, abs=1e-4)
    assert main(["track", str(path), "--json"]) == 0
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert out["step_length"]["height_m"] == pytest.approx(USERS["A"].height, abs=1e-4)
    assert out["step_length"]["height_from"] == "sidecar height_m"
    assert out["step_length"]["detector"] == "band-peaks"
    assert out["step_length"]["model"] == length_models.DEFAULT_MODEL
    assert "height 1.77 m (sidecar height_m)" in captured.err
    # --height overrides the sidecar: a taller walker's sensor is higher, so the steps are longer.
    assert main(["track", str(path), "--json", "--height", "2.2"]) == 0
    taller = json.loads(capsys.readouterr().out)
    assert taller["step_length"]["height_from"] == "--height"
    assert taller["n_steps"] == out["n_steps"] and taller["distance_m"] > out["distance_m"] * 1.05


def test_the_sidecar_height_brings_the_simulated_distance_close(tmp_path, capsys):
    walk = simulate_walk(route="straight", user="B", pace="normal", rate_hz=20, seed=2, length_m=60.0)
    path = write_walk(walk, tmp_path / "b.csv")
    assert main(["track", str(path), "--json"]) == 0
    with_height = json.loads(capsys.readouterr().out)["distance_m"]
    assert main(["track", str(path), "--json", "--height", "1.70"]) == 0
    standard = json.loads(capsys.readouterr().out)["distance_m"]
    # User B is 2.00 m tall: sized as a 1.70 m person the steps are ~8 % short (sqrt of 1.70/2.00).
    assert abs(with_height / 60.0 - 1) < 0.05 and standard < with_height * 0.95


def test_pdr_track_on_a_phone_uses_zero_crossing_and_any_detector_can_be_named(capsys):
    path = DATA / "oxford" / "user2_bag.csv"
    assert main(["track", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["step_length"]["detector"] == "zero-crossing"
    assert out["step_length"]["model"] == "constant" and out["step_length"]["params"] == {"length_m": 0.6}
    assert out["step_length"]["detector_from"] == "auto: phones placement"
    assert abs(out["n_steps"] - 361) <= 7  # the foot switch counts 361 (chapter6 alone: 361 too, but 172
    # of 335 on user1's armband: notebooks/evidence/06_tracker_detectors)
    for name in ("band-peaks", "band-peaks-bouts", "chapter6", "template"):
        assert main(["track", str(path), "--json", "--detector", name]) == 0
        assert json.loads(capsys.readouterr().out)["step_length"]["detector"] == name


def test_calibration_refuses_an_implausible_mean_step(capsys, tmp_path):
    walk = DATA / "oxford" / "user2_bag.csv"  # 361 steps by the foot switch
    profile = tmp_path / "me.json"
    assert main(["calibrate", str(walk), "--distance", "10", "--profile", str(profile)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "m a step" in err and "0.25–1.5 m" in err
    assert "user2_bag" in err
    assert not profile.exists()
    assert main(["calibrate", str(walk), "--distance", "900", "--profile", str(profile)]) == 2  # 2.5 m steps
    capsys.readouterr()
    assert main(["calibrate", str(walk), "--distance", "250", "--profile", str(profile)]) == 0
    section = json.loads(profile.read_text())["step_length"]
    assert section["detector"] == "zero-crossing"  # "auto" is stored resolved
    n = section["fitted_on"][0]["n_steps"]
    assert 0.25 <= 250 / n <= 1.5


def test_the_plausibility_bound_in_the_library():
    walk = simulate_walk(route="straight", user="B", pace="normal", rate_hz=20, seed=3, length_m=20.0)
    config = step_config.StepConfig(length_models.default_model(height_m=2.0))
    with pytest.raises(ValueError, match="outside the plausible"):
        step_config.calibrate(config, [walk.recording], [2.0])
    fitted, fitted_on = step_config.calibrate(config, [walk.recording], [20.0])
    assert fitted_on[0]["estimated_m"] == pytest.approx(20.0, rel=1e-3)
    assert np.isfinite(fitted.model.c)


def test_default_config_is_what_pdr_track_uses():
    walk = simulate_walk(route="straight", user="C", pace="normal", rate_hz=20, seed=6, length_m=20.0)
    config = step_config.default_config(walk.recording)
    assert config.detector_name == "band-peaks"  # the waist's (D-0.8; chapter6 before)
    expected = length_models.SENSOR_HEIGHT_PER_HEIGHT * USERS["C"].height
    assert config.model.sensor_height_m == pytest.approx(expected, abs=1e-3)


def test_the_detector_rule_picks_per_group_and_ignores_auto():
    import pandas as pd

    from pdr_lib.studies.detector_choice import choose_track_detectors

    grid = pd.DataFrame({"mobgap uncalibrated %": [6.0, 9.0, 1.0, 30.0],
                         "mobgap calibrated %": [3.0, 1.0, 1.0, 30.0],
                         "oxford count %": [12.0, 0.5, 0.1, 40.0],
                         "gaitmap count %": [150.0, 90.0, 0.0, 2.0]},
                        index=["chapter6", "band-peaks", "auto", "combined"])
    # chapter6: (6 + 3)/2 = 4.5 beats band-peaks' 5.0; "auto" (the result, not a candidate) never wins.
    # Phones: only band-peaks counts within 1 % (auto is no candidate), so its positions are not compared.
    grid["ms-indoor fix/3 p75 m"] = [1.0, 9.0, 0.1, 0.5]
    assert choose_track_detectors(grid) == {"waist": "chapter6", "phones": "band-peaks", "feet": "combined"}


def test_phones_are_judged_by_positions_among_the_detectors_that_count_within_the_target():
    import pandas as pd

    from pdr_lib.studies.detector_choice import PHONE_COUNT_TARGET_PCT, choose_track_detectors

    grid = pd.DataFrame({"mobgap uncalibrated %": [6.0, 9.0, 9.0, 9.0],
                         "mobgap calibrated %": [3.0, 9.0, 9.0, 9.0],
                         "gaitmap count %": [1.0, 90.0, 90.0, 90.0],
                         "oxford count %": [12.0, 0.3, 0.7, 1.1],
                         "ms-indoor fix/3 p75 m": [1.8, 2.9, 2.1, 2.0]},
                        index=["chapter6", "band-peaks-bouts", "band-peaks-bouts4", "band-peaks"])
    assert PHONE_COUNT_TARGET_PCT == 1.0
    # The best counter (0.3 %) loses to the one with better positions that still counts within 1 %;
    # band-peaks' and chapter6's positions are better still but they miss the count target.
    assert choose_track_detectors(grid)["phones"] == "band-peaks-bouts4"
    grid["oxford count %"] = [12.0, 1.5, 1.2, 1.1]  # none within the target: the best count
    assert choose_track_detectors(grid)["phones"] == "band-peaks"


def test_short_bouts_keep_the_legs_of_the_hand_held_walks_and_bouts_of_8_drop_some():
    from pdr_lib.evaluation.walks import load_walks
    from pdr_lib.studies.detector_choice import indoor_positions

    walks = load_walks(DATA / "ms-indoor")
    short, long = (indoor_positions(walks, name) for name in ("band-peaks-bouts4", "band-peaks-bouts"))
    # The walkers pause at each surveyed point; legs of 3-7 steps are no bout of 8 (D-5.8). Bouts of 4
    # miss one leg: 1.5 m at the end of 5dd3bbd3, after the walk's last detected step (D-6.20).
    assert short["empty legs"] == 1 and long["empty legs"] == 13
    assert short["steps"] == 670 and long["steps"] == 608
    assert short["fix p75 m"] < long["fix p75 m"] - 0.5


def test_the_error_budget_multiplies_count_and_length():
    from pdr_lib.studies.step_length import distance_error_budget

    recordings = [read_recording(p) for p in sorted((DATA / "mobgap").glob("*Test5*.csv"))]
    budget = distance_error_budget(recordings,
                                   lambda r: step_config.StepConfig(length_models.default_model(),
                                                                    "chapter6"))
    assert len(budget) == 4 and (budget["reference steps"] == 8).all()
    product = (1 + budget["count %"] / 100) * (1 + budget["length/step %"] / 100) - 1
    assert np.allclose(100 * product, budget["total %"], atol=1e-9)


def test_pdr_evaluate_counts_the_steps_pdr_track_counts(capsys):
    walk = DATA / "ms-indoor" / "5dd3ac0427889b0006b76db6.csv"  # a phone: zero-crossing by default
    assert main(["evaluate", str(walk), "--json"]) == 0
    evaluated = json.loads(capsys.readouterr().out)["n_steps"]
    assert main(["track", str(walk), "--json"]) == 0
    tracked = json.loads(capsys.readouterr().out)
    assert tracked["step_length"]["detector"] == "zero-crossing" and evaluated == tracked["n_steps"]
    assert main(["track", str(walk), "--json", "--detector", "chapter6"]) == 0
    assert json.loads(capsys.readouterr().out)["n_steps"] != evaluated  # the detector matters here (130)
