"""The walking simulator: route truth, determinism, frames, compass, and realism against mobgap."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from pdr_lib.cli.main import main
from pdr_lib.conventions import STANDARD_GRAVITY, wrap_degrees_signed
from pdr_lib.io.recording import read_recording
from pdr_lib.paths import DATA
from pdr_lib.simulate import (
    THESIS_CHECKPOINTS,
    USERS,
    simulate_walk,
    truth_path_file,
    write_walk,
)
from pdr_lib.simulate.realism import gait_stats, real_range
from pdr_lib.simulate.sensors import H48C_G_PER_COUNT

#: Every sensor effect off: the signals are the body's motion alone.
CLEAN = {name: False for name in ("noise", "bias", "quantisation", "tilt", "hard_iron", "soft_iron",
                                  "disturbances", "compass_error")}
NO_MAGNETIC_DISTORTION = {"hard_iron": False, "soft_iron": False, "disturbances": False}


def test_thesis_route_length_and_checkpoints():
    walk = simulate_walk(route="thesis", user="B", pace="normal", seed=1)
    truth = walk.recording.truth
    assert truth["distance_m"] == pytest.approx(99.41, abs=0.05)
    assert sum(truth["step_lengths"]) == pytest.approx(truth["distance_m"], abs=1e-4)
    points = [(c["x"], c["y"]) for c in truth["checkpoints"]]
    assert points == [tuple(p) for p in THESIS_CHECKPOINTS]
    times = [c["t"] for c in truth["checkpoints"]]
    assert np.all(np.diff(times) > 5.0)
    # The per-sample truth passes through each checkpoint at its time. Between two 20 Hz samples the
    # linear interpolation cuts a 90° corner by up to v·Δt/(2√2) = 0.023 m at 1.3 m/s: 0.02 held by
    # where the samples fell; D-S.10's steps moved a corner's passing time and gave 0.022 (0.02 → 0.025).
    path = walk.truth_path
    for c in truth["checkpoints"]:
        x, y = np.interp(c["t"], path["t"], path["x"]), np.interp(c["t"], path["t"], path["y"])
        assert np.hypot(x - c["x"], y - c["y"]) < 0.025
    # Start facing point 2 (north), end at point 5.
    assert walk.recording.meta["start"] == {"x": 49.09, "y": 21.14, "heading_deg": 0.0}
    assert (path["x"].iloc[-1], path["y"].iloc[-1]) == pytest.approx(THESIS_CHECKPOINTS[-1], abs=1e-6)


def test_straight_default_is_75_m_and_cli(tmp_path):
    walk = simulate_walk(route="straight", seed=3)
    assert walk.recording.truth["distance_m"] == pytest.approx(75.0, abs=1e-6)
    out = tmp_path / "s.csv"
    assert main(["simulate", "--route", "straight", "--seed", "3", "--out", str(out)]) == 0
    assert read_recording(out).truth["distance_m"] == pytest.approx(75.0, abs=1e-6)
    assert main(["simulate", "--route", "straight", "--length", "20", "--out", str(out)]) == 0
    assert read_recording(out).truth["distance_m"] == pytest.approx(20.0, abs=1e-6)
    assert main(["simulate", "--route", "0,0;10,0;10,10", "--out", str(out)]) == 0
    assert read_recording(out).truth["distance_m"] == pytest.approx(20.0, abs=1e-6)


def test_same_seed_same_bytes_different_seed_differs(tmp_path):
    files = []
    for name, seed in (("a", 7), ("b", 7), ("c", 8)):
        path = write_walk(simulate_walk(route="straight", length_m=20, seed=seed), tmp_path / f"{name}.csv")
        files.append([path.read_bytes(), path.with_suffix(".json").read_bytes(),
                      truth_path_file(path).read_bytes()])
    assert files[0] == files[1]
    assert all(a != c for a, c in zip(files[0], files[2]))


def test_generator_seed_is_used():
    a = simulate_walk(route="straight", length_m=10, seed=np.random.default_rng(5))
    b = simulate_walk(route="straight", length_m=10, seed=np.random.default_rng(5))
    assert np.array_equal(a.recording.acc, b.recording.acc)


def test_sidecar_has_the_agreed_fields(tmp_path):
    path = write_walk(simulate_walk(seed=2), tmp_path / "walk.csv")
    meta = json.loads(path.with_suffix(".json").read_text())
    for key in ("source", "rate_hz", "units", "declination_deg", "seed", "user", "pace", "route", "effects",
                "start"):
        assert key in meta
    assert meta["source"] == "simulated" and meta["rate_hz"] == 20.0 and meta["seed"] == 2
    truth = meta["truth"]
    assert len(truth["step_times"]) == len(truth["step_lengths"]) == len(truth["step_feet"])
    assert set(truth["step_feet"]) == {"L", "R"}
    assert all(a != b for a, b in zip(truth["step_feet"][:-1], truth["step_feet"][1:]))
    recording = read_recording(path)
    assert recording.has("t", "ax", "ay", "az", "mx", "my", "mz", "heading", "pitch", "roll")
    assert np.allclose(np.diff(recording.t), 0.05)
    header = truth_path_file(path).read_text().splitlines()[0]
    assert header.startswith("t,x,y,heading_deg")


def test_still_upright_sensor_reads_plus_g():
    walk = simulate_walk(route="straight", length_m=10, seed=4, effects=CLEAN)
    rec = walk.recording
    still = rec.t < rec.truth["walk_start"] - 0.1
    assert np.allclose(rec.acc[still], [0.0, 0.0, STANDARD_GRAVITY], atol=1e-6)


def test_quantisation_gives_whole_h48c_counts():
    rec = simulate_walk(route="straight", length_m=10, seed=4).recording
    counts = rec.acc / (H48C_G_PER_COUNT * STANDARD_GRAVITY)
    assert np.allclose(counts, np.round(counts), atol=1e-4)
    assert np.abs(rec.acc).max() <= 3.0 * STANDARD_GRAVITY + 1e-6


def test_compass_is_magnetic_heading_within_hmr3300_error():
    errors = []
    for seed in range(3):
        walk = simulate_walk(seed=seed, effects=NO_MAGNETIC_DISTORTION)
        rec, path = walk.recording, walk.truth_path
        walking = (rec.t > rec.truth["walk_start"]) & (rec.t < rec.truth["walk_end"])
        magnetic = path["sensor_heading_deg"] - rec.meta["declination_deg"]
        errors.append(wrap_degrees_signed(rec.column("heading") - magnetic)[walking])
    error = np.concatenate(errors)
    assert abs(error.mean()) < 1.0  # no leftover declination (3.6°) or sign error
    assert np.sqrt(np.mean(error**2)) < 4.5  # HMR3300: 3° RMS within ±30° tilt


def test_a_left_turn_turns_the_field_and_the_force_the_right_way():
    # East for 10 m, then north: a 90° turn to the left (heading 90° → 0°).
    walk = simulate_walk(route=[(0, 0), (10, 0), (10, 10)], seed=1, effects=CLEAN)
    rec, path = walk.recording, walk.truth_path
    field_angle = np.degrees(np.arctan2(rec.column("my"), rec.column("mx")))
    declination = rec.meta["declination_deg"]
    before = (path["distance_m"] > 2) & (path["distance_m"] < 6)
    after = (path["distance_m"] > 14) & (path["distance_m"] < 18)
    # Level FLU sensor: the field's horizontal angle in the body is heading − declination.
    assert np.median(wrap_degrees_signed(field_angle[before] - (90 - declination))) == pytest.approx(0, abs=5)
    assert np.median(wrap_degrees_signed(field_angle[after] - (0 - declination))) == pytest.approx(0, abs=5)
    # Turning left, the centripetal specific force points to the left (+y).
    turning = (path["distance_m"] > 9) & (path["distance_m"] < 11)
    assert rec.column("ay")[turning].mean() > 0.2
    assert path["heading_deg"].iloc[-1] == pytest.approx(0.0, abs=1e-6)


def test_left_right_asymmetry_and_variability():
    truth = simulate_walk(route="straight", length_m=200, seed=9).recording.truth
    lengths, feet = np.array(truth["step_lengths"][3:-3]), np.array(truth["step_feet"][3:-3])
    asymmetry = lengths[feet == "L"].mean() - lengths[feet == "R"].mean()
    assert asymmetry == pytest.approx(USERS["B"].asymmetry_m, abs=0.015)
    cv = np.std(np.diff(truth["step_times"])[3:-3]) / np.mean(np.diff(truth["step_times"])[3:-3])
    assert 0.01 < cv < 0.05


def test_not_weinberg_backwards():
    """K = L / ΔA^¼ is not a constant of the simulated walker: it moves with pace."""
    ks = {}
    for pace in ("slow", "fast"):
        walk = simulate_walk(route="straight", length_m=60, pace=pace, rate_hz=100, seed=1, effects=CLEAN)
        stats = gait_stats(walk.recording)
        ks[pace] = np.median(walk.recording.truth["step_lengths"][2:-2]) / np.median(stats.p2p_raw) ** 0.25
    assert abs(ks["slow"] / ks["fast"] - 1) > 0.03


def test_timing_faults_when_switched_on():
    faults = {"jitter": True, "drops": True}
    rec = simulate_walk(route="straight", length_m=30, seed=2, effects=faults).recording
    dt = np.diff(rec.t)
    assert np.all(dt > 0)
    assert len(rec.t) < 1 + rec.duration * 20 - 2  # some samples lost
    assert np.std(dt[dt < 0.075]) > 0.001  # jittered


def test_bad_input_is_a_clear_error(capsys, tmp_path):
    bad = (["--route", "0,0;oops"], ["--route", "0,0;0,0"], ["--rate", "0"],
           ["--length", "-3", "--route", "straight"])
    for argv in bad:
        assert main(["simulate", *argv, "--out", str(tmp_path / "never-written.csv")]) == 2
        assert not (tmp_path / "never-written.csv").exists()
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("pdr: error:")
    with pytest.raises(ValueError, match="unknown sensor effect"):
        simulate_walk(effects={"magic": False})
    with pytest.raises(ValueError, match="unknown user"):
        simulate_walk(user="Z")


def test_command_runs_as_a_program(tmp_path):
    out = tmp_path / "walk.csv"
    result = subprocess.run([sys.executable, "-m", "pdr_lib", "simulate", "--route", "thesis", "--user", "B",
                             "--pace", "normal", "--rate", "20", "--seed", "1", "--out", str(out)],
                            capture_output=True, text=True, check=True)
    assert "99.42 m" in result.stdout
    assert out.exists() and out.with_suffix(".json").exists() and truth_path_file(out).exists()


MOBGAP = sorted((DATA / "mobgap").glob("*.csv"))


@pytest.fixture(scope="module")
def real_span():
    if not MOBGAP:
        pytest.fail("data/mobgap is missing: the realism check needs the converted recordings")
    return real_range([gait_stats(read_recording(p)) for p in MOBGAP])


@pytest.mark.parametrize("user", sorted(USERS))
def test_normal_pace_is_inside_the_real_lower_back_range(user, real_span):
    walk = simulate_walk(route="straight", user=user, pace="normal", rate_hz=100, seed=11)
    stats = gait_stats(walk.recording)
    low, high = real_span["cadence_hz"]
    assert low <= stats.cadence_hz[0] <= high
    low, high = real_span["p2p_raw_ms2"]
    assert low <= np.median(stats.p2p_raw) <= high
    low, high = real_span["p2p_thesis_ms2"]
    assert low <= np.median(stats.p2p_thesis) <= high


def test_rotations_and_compass_formulas_against_conventions():
    """Synthetic rotations: the vectorised matrices, the tilt and the tilt-compensated heading."""
    from pdr_lib.conventions import rotation_body_to_map
    from pdr_lib.simulate.sensors import (
        earth_field_enu,
        rotations,
        tilt_compensated_heading,
        tilt_from_specific_force,
        to_body,
    )

    rng = np.random.default_rng(0)
    heading, pitch, roll = rng.uniform(0, 360, 50), rng.uniform(-40, 40, 50), rng.uniform(-40, 40, 50)
    rot = rotations(heading, pitch, roll)
    for i in range(0, 50, 7):
        assert np.allclose(rot[i], rotation_body_to_map(heading[i], pitch[i], roll[i]))
    force = to_body(rot, np.array([0.0, 0.0, STANDARD_GRAVITY]))
    p, r = tilt_from_specific_force(force)
    assert np.allclose(p, pitch) and np.allclose(r, roll)
    field = earth_field_enu(45.71, 54.5, 3.61)
    assert field[1] > 0 and field[2] < 0 and field[0] > 0  # north, down, a little east
    assert np.linalg.norm(field) == pytest.approx(45.71)
    compass = tilt_compensated_heading(to_body(rot, field), p, r)
    assert np.allclose(wrap_degrees_signed(compass - (heading - 3.61)), 0.0, atol=1e-9)


def test_route_text_and_polyline():
    from pdr_lib.simulate import Polyline, parse_route_text, route_polyline

    assert parse_route_text("0,0; 3,4") == [(0.0, 0.0), (3.0, 4.0)]
    with pytest.raises(ValueError, match="waypoint 2"):
        parse_route_text("0,0;3")
    line = Polyline(route_polyline([(0, 0), (0, 10), (10, 10)]))
    assert line.length == pytest.approx(20.0)
    assert line.turns == [(10.0, 90.0)]  # north then east: a right (clockwise) turn
    assert line.position(15.0) == pytest.approx((5.0, 10.0))
    assert Polyline(route_polyline("thesis")).length == pytest.approx(99.42, abs=0.005)
    with pytest.raises(ValueError, match="unknown route"):
        route_polyline("circle")


def test_read_walk_round_trip(tmp_path):
    from pdr_lib.io.format import RecordingError
    from pdr_lib.simulate import read_walk

    walk = simulate_walk(route="straight", length_m=15, seed=6)
    path = write_walk(walk, tmp_path / "w.csv")
    back = read_walk(path)
    xy = ["x", "y"]
    assert np.allclose(back.truth_path[xy].to_numpy(), walk.truth_path[xy].to_numpy(), atol=1e-5)
    assert back.recording.truth["step_times"] == walk.recording.truth["step_times"]
    truth_path_file(path).unlink()
    with pytest.raises(RecordingError, match="truth.csv"):
        read_walk(path)


def test_vertical_excursion_of_a_known_motion():
    """A sensor bobbing ±2 cm once per step (1.8 Hz) has a 4 cm excursion; Zijlstra & Hof's c inverts."""
    from pdr_lib.io.recording import from_arrays
    from pdr_lib.simulate.realism import pendulum_correction, vertical_excursion

    rate, f, amplitude = 100.0, 1.8, 0.02
    t = np.arange(0, 20, 1 / rate)
    up = STANDARD_GRAVITY + amplitude * (2 * np.pi * f) ** 2 * np.cos(2 * np.pi * f * t)
    rec = from_arrays(t, np.column_stack([np.zeros_like(t), np.zeros_like(t), up]),
                      meta={"rate_hz": rate, "truth": {"step_times": list(np.arange(1, 19, 1 / f))}})
    assert vertical_excursion(rec) == pytest.approx(2 * amplitude, rel=0.03)
    leg, h = 1.0, 0.04
    pendulum_step = 2 * np.sqrt(2 * leg * h - h * h)
    assert pendulum_correction(1.25 * pendulum_step, leg, h) == pytest.approx(1.25)


def test_disturbance_field_by_cells_equals_every_anomaly_everywhere():
    """The cell search skips only points where an anomaly's weight is exactly 0.0: same floats."""
    from pdr_lib.simulate.sensors import disturbance_field

    rng = np.random.default_rng(5)
    x, y = rng.uniform(-300, 300, 20_000), rng.uniform(-300, 300, 20_000)
    anomalies = [{"x": float(a), "y": float(b), "field_uT": list(rng.normal(0, 10, 3)), "sigma_m": 1.5}
                 for a, b in rng.uniform(-300, 300, (40, 2))]
    brute = np.zeros((len(x), 3))
    for d in anomalies:
        weight = np.exp(-((x - d["x"]) ** 2 + (y - d["y"]) ** 2) / (2 * d["sigma_m"] ** 2))
        brute += weight[:, None] * np.asarray(d["field_uT"])[None, :]
    assert np.array_equal(disturbance_field(anomalies, x, y), brute)
    assert np.count_nonzero(brute) > 0


def test_simulate_shows_no_progress_bar_when_stderr_is_not_a_terminal(tmp_path):
    result = subprocess.run([sys.executable, "-m", "pdr_lib", "simulate", "--out", str(tmp_path / "w.csv")],
                            capture_output=True, text=True)
    assert result.returncode == 0 and result.stderr == ""


@pytest.mark.parametrize("pace, rate_hz", [("slow", 20.0), ("normal", 50.0), ("fast", 100.0)])
def test_the_last_step_has_a_collision_peak_like_the_others(pace, rate_hz):
    """D-S.10: the walk's last heel strike redirects the CoM like every other one, so its vertical
    peak is near the walk's median step peak (mobgap's 19 bouts: 0.90 median; before the stop was
    modelled the simulated last step reached 0.01–0.10 of it), and the first step's too."""
    from pdr_lib.steps.vertical import vertical_acceleration

    for user, seed in (("A", 3), ("B", 4), ("C", 5)):
        walk = simulate_walk("straight", user, pace, rate_hz, seed, length_m=20.0)
        rec = walk.recording
        v = vertical_acceleration(rec.acc, rec.rate_hz)
        truth = np.asarray(rec.truth["step_times"])
        peaks = np.array([v[(rec.t >= x - 0.05) & (rec.t <= x + 0.3)].max() for x in truth])
        median = np.median(peaks[1:-1])
        assert 0.5 * median < peaks[-1] < 1.6 * median, (user, seed, peaks[-1] / median)
        assert 0.3 * median < peaks[0] < 1.6 * median, (user, seed, peaks[0] / median)
        # The walker stands still at the route's end after the stop, and not before the last strike.
        plan = walk.hidden["plan"]
        assert plan.end > truth[-1] + 0.1
        assert rec.truth["walk_end"] == pytest.approx(plan.end, abs=1e-6)
        moving = np.gradient(walk.truth_path["distance_m"].to_numpy(), rec.t)
        assert np.all(moving[(rec.t > truth[-1]) & (rec.t < plan.end - 0.05)] > 0.0)
        assert np.all(np.abs(moving[rec.t > plan.end + 0.05]) < 1e-9)
