"""One rule for an unstated placement (D-0.8): inferred from the signal, said on stderr, the same in
``pdr steps``, ``pdr track``, ``pdr evaluate`` and the Python API; and the defaults table's rule."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pdr_lib.cli.main import main
from pdr_lib.io.placement import infer_placement
from pdr_lib.io.recording import from_arrays, read_recording, write_recording
from pdr_lib.paths import DATA
from pdr_lib.simulate import simulate_walk
from pdr_lib.steps.selection import DEFAULTS, placement_of
from pdr_lib.studies import defaults as ds
from pdr_lib.studies import defaults_sets
from pdr_lib.track import step_config

G = 9.80665


def _unstated(path):
    recording = read_recording(path)
    recording.meta.pop("placement", None)
    return recording


# The measured answer for every shipped recording with its placement removed (D-0.8): the two neck
# pouches hang on the chest and move like a trunk — inferred as the waist, the one miss of 34.
EXPECTED = {"mobgap": "waist", "gaitmap": "feet", "ms-indoor": "phones", "oxford": "phones"}
TRUNK_LIKE = {"user1_neckpouch", "user2_neckpouch"}


@pytest.mark.parametrize("folder", sorted(EXPECTED))
def test_each_shipped_recording_is_inferred_where_it_was_worn(folder):
    paths = sorted((DATA / folder).glob("*.csv"))
    assert paths
    for path in paths:
        guess = placement_of(_unstated(path))
        expected = "waist" if path.stem in TRUNK_LIKE else EXPECTED[folder]
        assert (guess.group, guess.stated) == (expected, False), (path.name, guess)
        assert guess.line().startswith(f"placement: {expected} (inferred: ")
        assert guess.line().endswith("state it in the sidecar to override)")


def test_the_simulated_belt_is_a_waist_at_every_rate_and_pace():
    for user, pace, rate in (("A", "slow", 20.0), ("B", "normal", 50.0), ("C", "fast", 100.0)):
        walk = simulate_walk(route="straight", user=user, pace=pace, rate_hz=rate, seed=5, length_m=20.0)
        assert infer_placement(walk.recording).group == "waist", (user, pace, rate)


def test_a_stated_placement_is_not_second_guessed():
    recording = read_recording(DATA / "oxford" / "user1_neckpouch.csv")
    guess = placement_of(recording)
    assert (guess.group, guess.stated, guess.line()) == ("phones", True, None)


APP_EXPORTS = Path(defaults_sets.APP_EXPORTS)


@pytest.mark.skipif(not APP_EXPORTS.is_dir(), reason="../shared/data/app-exports is absent")
def test_the_sensor_logger_walks_are_hand_held_phones(tmp_path):
    from pdr_lib.io.importers import import_path

    for name in ("inhand-20-steps-Cxh.zip", "inhand-20-steps-Zyf.zip"):
        recording = import_path(APP_EXPORTS / name)
        recording.meta.pop("placement", None)
        assert infer_placement(recording).group == "phones", name


def hand_held_phone(fs=100.0, bouts=3, steps_per_bout=6, cadence_hz=1.8, pause_s=3.0, seed=7):
    """A phone held flat in the hand (phone frame, screen up): the hand bounces vertically at the
    step frequency, far more than it sways (D-0.8: ms-indoor's vertical/horizontal 3.2-5.5), with
    short walks between pauses — the hand-held walks of ms-indoor stop at every surveyed point.
    Returns the recording and its true step count."""
    rng = np.random.default_rng(seed)
    pieces = [np.zeros(int(2.0 * fs))]
    walk_s = steps_per_bout / cadence_hz
    for _ in range(bouts):
        tt = np.arange(int(walk_s * fs)) / fs
        pieces.append(np.sin(2 * np.pi * cadence_hz * tt) * np.sin(np.pi * tt / walk_s) ** 0.3)
        pieces.append(np.zeros(int(pause_s * fs)))
    bounce = np.concatenate(pieces)
    n = len(bounce)
    t = np.arange(n) / fs
    sway = 0.5 * np.roll(bounce, int(0.1 * fs))
    acc = np.column_stack([0.4 * sway, 0.6 * sway, G + 2.6 * bounce]) + rng.normal(0, 0.04, (n, 3))
    return from_arrays(t, acc), bouts * steps_per_bout


def belt(fs=50.0):
    walk = simulate_walk(route="straight", user="B", pace="normal", rate_hz=fs, seed=8, length_m=25.0)
    samples = walk.recording.samples[["t", "ax", "ay", "az"]]
    return from_arrays(samples.t.to_numpy(), samples[["ax", "ay", "az"]].to_numpy()), len(
        walk.recording.truth["step_times"])


def _run(argv, capsys):
    assert main(argv) == 0
    captured = capsys.readouterr()
    return json.loads(captured.out), captured.err


@pytest.mark.parametrize("make, group", [(hand_held_phone, "phones"), (belt, "waist")])
def test_one_file_one_count_in_every_command_and_the_python_api(tmp_path, capsys, make, group):
    recording, true_steps = make()
    path = write_recording(recording, tmp_path / "walk.csv")  # no sidecar: nothing stated
    assert not path.with_suffix(".json").exists()
    steps, steps_err = _run(["steps", str(path), "--json"], capsys)
    tracked, track_err = _run(["track", str(path), "--json"], capsys)
    line = f"pdr: {path}: placement: {group} (inferred: "
    for err in (steps_err, track_err):
        assert sum(line in row for row in err.splitlines()) == 1, err
    assert steps["method"] == tracked["step_length"]["detector"] == DEFAULTS[group]
    assert tracked["step_length"]["detector_from"] == f"auto: {group} placement, inferred"
    api = step_config.default_config(read_recording(path)).track(read_recording(path))
    assert steps["n_steps"] == tracked["n_steps"] == len(api.steps)
    assert abs(steps["n_steps"] - true_steps) <= 2, (steps["n_steps"], true_steps)


def test_a_stated_phone_gets_the_same_count_from_steps_and_track(tmp_path, capsys):
    # Before D-0.8 pdr steps counted a phone in bouts of 8 and pdr track in bouts of 4: on walks of 6
    # steps between pauses, 0 steps against 18.
    recording, true_steps = hand_held_phone()
    recording.meta["placement"] = "phone held flat in front of the body"
    path = write_recording(recording, tmp_path / "phone.csv")
    steps, steps_err = _run(["steps", str(path), "--json"], capsys)
    tracked, _ = _run(["track", str(path), "--json"], capsys)
    assert "placement:" not in steps_err  # stated: nothing inferred, nothing said
    assert steps["n_steps"] == tracked["n_steps"]
    assert abs(steps["n_steps"] - true_steps) <= 2


def test_pdr_evaluate_says_the_inferred_placement_once(tmp_path, capsys):
    recording = read_recording(DATA / "ms-indoor" / "5dd3ac0427889b0006b76db6.csv")
    checkpoints = recording.truth["checkpoints"]
    recording.meta.pop("placement")
    path = write_recording(recording, tmp_path / "walk.csv")
    sidecar = json.loads(path.with_suffix(".json").read_text())
    assert "placement" not in sidecar and sidecar["truth"]["checkpoints"] == checkpoints
    evaluated, err = _run(["evaluate", str(path), "--json"], capsys)
    assert sum("placement: phones (inferred: " in row for row in err.splitlines()) == 1
    tracked, _ = _run(["track", str(path), "--json"], capsys)
    assert evaluated["n_steps"] == tracked["n_steps"]


# --- the defaults table's rule ------------------------------------------------------------------

def _table(rows: dict, kind="steps") -> pd.DataFrame:
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.insert(0, "kind", kind)
    return table


def test_the_rule_keeps_a_candidate_that_never_loses_and_leaves_each_set_out():
    base = ds.BASELINE["steps"]
    table = _table({base: {"a": 2.0, "b": 2.0, "c": 2.0},
                    "never loses": {"a": 1.5, "b": 2.0, "c": 1.9},
                    "best mean, loses on c": {"a": 0.1, "b": 0.1, "c": 2.5}})
    chosen, lost = ds.choose(table, ["a", "b", "c"])
    assert (chosen, lost) == ("never loses", [])
    out = ds.leave_one_set_out(table, ["a", "b", "c"])
    by_set = out.set_index("left out")
    # Left out c, the other sets cannot see its loss: the best mean is chosen and loses there.
    assert by_set.loc["c", "chosen on the others"] == "best mean, loses on c"
    assert bool(by_set.loc["c", "loses there"]) is True
    assert by_set.loc["a", "chosen on the others"] == "never loses"
    assert by_set.loc["(none: all sets)", "chosen on the others"] == "never loses"


def test_the_rule_falls_back_to_the_baseline_and_pools_the_simulated_sets():
    base = ds.BASELINE["length"]
    table = _table({base: {"real": 10.0, "sim1": 2.0, "sim2": 2.0},
                    "model": {"real": 12.0, "sim1": 0.1, "sim2": 0.1}}, "length")
    # Every candidate loses on the real set; pooled (the simulator one source) the baseline is better.
    assert ds.choose(table, ["real", "sim1", "sim2"], simulated=["sim1", "sim2"]) == (base, [])
    # Counted as three sources the two simulated variants would outvote the real walks.
    assert ds.pooled_mean(table.loc["model"], ["real", "sim1", "sim2"]) < ds.pooled_mean(
        table.loc[base], ["real", "sim1", "sim2"])


def test_the_table_code_on_a_small_scale(tmp_path):
    data = tmp_path / "data"
    (data / "mobgap").mkdir(parents=True)
    for path in sorted((DATA / "mobgap").glob("*Test5-Trial1.*")):
        (data / "mobgap" / path.name).write_bytes(path.read_bytes())
    stress = {"stress: 50 Hz": {"rate_hz": 50.0, "route": "straight"}}
    sets = defaults_sets.load_sets(data, tmp_path / "no-exports", stress=stress, small=True)
    names = [s.name for s in sets]
    assert names == ["mobgap", "simulator", "app-exports", "stress: 50 Hz"]
    assert sets[2].note.startswith("skipped: ") and "no-exports" in sets[2].note and not sets[2].cases
    assert all(s.cases[0].recording.meta.get("placement") is None for s in sets if s.cases)
    steps, results = ds.step_rows(sets, ["band-peaks", "chapter6"])
    assert list(steps.index) == [ds.BASELINE["steps"], "band-peaks", "chapter6"]  # the baseline first
    assert {"mobgap", "simulator", "stress: 50 Hz"} <= set(steps.columns)
    assert np.isfinite(steps.drop(columns="kind").to_numpy(float)).all()
    lengths = ds.length_rows(sets, results, lambda case: "band-peaks")
    assert ds.BASELINE["length"] in lengths.index and "zijlstra-hof" in lengths.index
    # The constant step's cell, recomputed by hand: 0.6 m × the steps counted over the true distance.
    case = sets[1].cases[0]
    n = len(results[("simulator", case.name, "band-peaks")].steps)
    expected = abs(100 * (ds.CONSTANT_STEP_M * n / case.recording.truth["distance_m"] - 1))
    assert lengths.loc[ds.BASELINE["length"], "simulator"] == pytest.approx(expected)
    chosen = ds.choices(pd.concat([steps, lengths]), sets)
    assert set(chosen["default"]) == {"steps, waist", "length, waist"}


@pytest.mark.parametrize("seconds, words", [(1.5, "1.5 s recorded, too short to tell"),
                                            (10.0, "0.0 s of walking, too little to tell")])
def test_too_little_to_tell_is_said_not_a_traceback(tmp_path, capsys, seconds, words):
    fs = 100.0
    t = np.arange(int(seconds * fs)) / fs
    acc = np.tile([0.0, 0.0, G], (len(t), 1)) + np.random.default_rng(2).normal(0, 0.02, (len(t), 3))
    path = write_recording(from_arrays(t, acc), tmp_path / "still.csv")
    out, err = _run(["steps", str(path), "--json"], capsys)
    assert f"placement: phones (inferred: {words}; taken as a phone;" in err
    assert out["method"] == DEFAULTS["phones"] and "Traceback" not in err
