"""The five detectors: synthetic walks at 20–200 Hz, stillness, batch ≡ streaming on real recordings."""

import json

import numpy as np
import pytest
from conftest import shipped_recordings

from pdr_lib.cli.main import main
from pdr_lib.conventions import STANDARD_GRAVITY
from pdr_lib.evaluation.steps import match_steps, still_segments
from pdr_lib.io.recording import ensure_uniform, from_arrays, read_recording
from pdr_lib.paths import DATA
from pdr_lib.steps import DETECTORS, StepEvents
from pdr_lib.steps.pan_tompkins import cutoff_hz_of, printed_lowpass_taps, stage_taps
from pdr_lib.steps.template import normalised_correlation, printed_correlation

WAIST = ["peak", "zero-crossing", "pan-tompkins", "template"]


def synthetic_walk(fs, rng, seconds=40.0, step_s=0.55, amplitude=2.0, noise=0.05, still_s=3.0):
    """Waist vertical acceleration: still, then steps (one bump-and-dip per step), then still."""
    t = np.arange(int(seconds * fs)) / fs
    step_times = np.arange(still_s, seconds - still_s, step_s) + rng.normal(0, 0.01, 1)
    phase = np.interp(t, step_times, np.arange(len(step_times)), left=0.0, right=len(step_times) - 1)
    walking = (t > step_times[0]) & (t < step_times[-1])
    v = np.where(walking, amplitude * np.sin(2 * np.pi * phase), 0.0) + rng.normal(0, noise, len(t))
    return t, v, step_times[1:-1]  # the first and last have no full cycle around them


def synthetic_foot(fs, rng, seconds=40.0, stride_s=1.1, noise=0.1):
    """Foot (forward, vertical): at each heel strike both axes dip sharply, then a swing bump."""
    t = np.arange(int(seconds * fs)) / fs
    strikes = np.arange(3.0, seconds - 3.0, stride_s)
    x, z = rng.normal(0, noise, len(t)), rng.normal(0, noise, len(t))
    def pulse(centre, width):
        return np.exp(-0.5 * ((t - centre) / width) ** 2)

    for s in strikes:
        x += -15 * pulse(s, 0.03) + 6 * pulse(s - 0.45, 0.08)
        z += -12 * pulse(s + 0.01, 0.03) + 8 * pulse(s + 0.04, 0.02)
    return t, np.column_stack([x, z]), strikes


def test_registry_names_the_five_methods():
    assert list(DETECTORS) == ["peak", "zero-crossing", "pan-tompkins", "template", "combined"]
    assert DETECTORS["combined"].input_kind == "foot"


@pytest.mark.parametrize("fs", [20.0, 50.0, 100.0, 200.0])
@pytest.mark.parametrize("name", WAIST)
def test_waist_detectors_find_every_synthetic_step_at_every_rate(name, fs):
    t, v, truth = synthetic_walk(fs, np.random.default_rng(1))
    events = DETECTORS[name]().detect(v, fs)
    match = match_steps(events.times, truth, tolerance_s=0.15)
    assert abs(match.n_detected - len(truth)) <= 2, (match.n_detected, len(truth))
    assert match.f1 > 0.95
    assert np.nanmedian(events.duration) == pytest.approx(0.55, abs=0.03)
    # Each step spans one oscillation of amplitude 2 m/s²: its extremes are the input's ±2 (+ noise).
    assert np.median(events.a_max[1:]) == pytest.approx(2.0, abs=0.2)
    assert np.median(events.a_min[1:]) == pytest.approx(-2.0, abs=0.2)


@pytest.mark.parametrize("fs", [50.0, 102.4, 204.8])
def test_combined_finds_synthetic_heel_strikes(fs):
    _, xz, strikes = synthetic_foot(fs, np.random.default_rng(2))
    events = DETECTORS["combined"]().detect(xz, fs)
    match = match_steps(events.times, strikes, tolerance_s=0.05)
    assert match.n_detected == len(strikes) and match.f1 == 1.0


@pytest.mark.parametrize("name", list(DETECTORS))
def test_no_steps_on_a_still_noisy_sensor(name):
    rng = np.random.default_rng(5)
    fs = 100.0
    acc = np.array([0.3, -0.2, STANDARD_GRAVITY]) + rng.normal(0, 0.05, (int(60 * fs), 3))
    recording = from_arrays(np.arange(len(acc)) / fs, acc, meta={"rate_hz": fs})
    assert len(DETECTORS[name]().detect(recording)) == 0


@pytest.mark.parametrize("name", list(DETECTORS))
def test_no_steps_in_the_still_segments_of_real_recordings(name):
    # The first and last 1.5 s of a still segment are left out: the gravity estimate settles after a
    # posture change, and the step that ends a walk is declared at its acceleration minimum.
    margin = 1.5
    checked = 0.0
    for path in sorted((DATA / "mobgap").glob("*.csv")):
        recording = read_recording(path)
        events = DETECTORS[name]().detect(recording)
        for begin, end in still_segments(recording.acc, recording.rate_hz):
            lo, hi = recording.t[begin] + margin, recording.t[end - 1] - margin
            if hi > lo:
                checked += hi - lo
                assert not np.any((events.times > lo) & (events.times < hi)), (path.name, lo, hi)
    assert checked > 100.0  # seconds of real stillness examined


def _chunked(detector, recording, chunk):
    uniform = ensure_uniform(recording)
    stream = detector.stream(uniform.rate_hz, vertical="auto")
    acc = uniform.acc
    steps = []
    for i in range(0, len(acc), chunk):
        steps += stream.update(acc[i:i + chunk])
    return StepEvents.from_steps(steps + stream.flush()).at_times(uniform.t)


REAL = ["mobgap/HA-001-Test11-Trial1.csv", "oxford/user2_bag.csv", "gaitmap/left_foot.csv"]


@pytest.mark.parametrize("chunk", [1, 7, 100, None])
@pytest.mark.parametrize("name", list(DETECTORS))
@pytest.mark.parametrize("relative", REAL)
def test_batch_and_streaming_agree_on_real_recordings(relative, name, chunk):
    recording = read_recording(DATA / relative)
    if chunk == 1:  # sample by sample is slow in Python: the first 40 s suffice
        recording = from_arrays(recording.t[:4000], recording.acc[:4000], meta=recording.meta)
    detector = DETECTORS[name]()
    batch = detector.detect(recording)
    streamed = _chunked(detector, recording, chunk or len(recording.t))
    assert len(batch) > 5
    # Same steps: equal in number and index (the filters carry exact state; rounding may move one
    # extremum by a sample at most).
    assert len(streamed) == len(batch)
    assert np.max(np.abs(streamed.index - batch.index)) <= 1
    assert np.allclose(streamed.a_max, batch.a_max, atol=1e-6)


def test_pan_tompkins_printed_lowpass_moves_with_the_rate_and_ours_does_not():
    printed = [cutoff_hz_of(printed_lowpass_taps(), fs) for fs in (20.0, 200.0)]
    assert printed[0] == pytest.approx(1.64, abs=0.05) and printed[1] == pytest.approx(16.4, abs=0.3)
    ours = [cutoff_hz_of(stage_taps(fs, 3.0)[0], fs) for fs in (50.0, 100.0, 200.0)]
    assert max(ours) - min(ours) < 0.5 and all(2.5 < f < 3.6 for f in ours)


def test_normalised_correlation_is_bounded_and_the_printed_one_is_not():
    rng = np.random.default_rng(0)
    template = np.sin(np.linspace(0, 2 * np.pi, 50))
    x = np.concatenate([rng.normal(0, 0.1, 100), 7 * template, rng.normal(0, 0.1, 100)])
    r = normalised_correlation(x, template)
    assert np.max(np.abs(r)) <= 1 + 1e-12 and np.argmax(r) == 100 and r[100] == pytest.approx(1.0)
    printed = printed_correlation(x, template)
    assert np.nanmax(printed) > 3  # scale-dependent: 7 × the template does not give 1


@pytest.mark.parametrize("name", list(DETECTORS))
@pytest.mark.parametrize("path", shipped_recordings(), ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_pdr_steps_on_every_shipped_recording(path, name, capsys):
    assert main(["steps", str(path), "--method", name, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["method"] == name and out["n_steps"] == len(out["step_times"]) > 5
    assert out["step_times"] == sorted(out["step_times"])


def test_pdr_steps_reports_resampling_and_tilt(capsys):
    path = DATA / "oxford" / "user2_hand.csv"
    assert main(["steps", str(path), "--vertical", "z", "--json"]) == 0
    err = capsys.readouterr().err
    assert "resampled" in err and "tilted" in err


def test_pdr_steps_bad_input_is_one_line(tmp_path, capsys):
    short = tmp_path / "short.csv"
    short.write_text("t,ax,ay,az\n0,0,0,9.8\n0.01,0,0,9.8\n")
    assert main(["steps", str(short)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "too few" in err


def test_the_foot_method_below_twice_its_band_says_what_rate_it_needs(tmp_path, capsys):
    from pdr_lib.io.recording import resample_uniform, write_recording
    from pdr_lib.steps.combined import CombinedDetector

    with pytest.raises(ValueError, match="more than 16 Hz sampling; this signal is 15 Hz"):
        CombinedDetector().core(15.0)
    CombinedDetector().core(16.5)  # just above: accepted
    foot = resample_uniform(read_recording(DATA / "gaitmap" / "left_foot.csv"), 15.0)
    write_recording(foot, tmp_path / "foot15.csv")
    assert main(["steps", str(tmp_path / "foot15.csv")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"pdr: error: {tmp_path / 'foot15.csv'}: the combined (foot) method band-passes up to 8 Hz"
                   " and needs more than 16 Hz sampling; this signal is 15 Hz (a foot's heel strikes need a"
                   " faster recording)"]


@pytest.mark.parametrize("name", ["peak", "zero-crossing", "pan-tompkins", "template"])
def test_every_thesis_waist_method_counts_a_10_hz_recording(name):
    """At 10 Hz Pan-Tompkins' low-pass is one sample (M = 1, the identity); scipy's filter state needs
    two taps, and the method once failed there with scipy's own message. Batch and stream agree."""
    from pdr_lib.io.recording import resample_uniform

    recording = resample_uniform(read_recording(DATA / "oxford" / "user2_bag.csv"), 10.0)  # 361 steps
    detector = DETECTORS[name]()
    batch = detector.detect(recording)
    assert abs(len(batch) - 361) <= 0.1 * 361  # measured: 364-370 (peak 386)
    streamed = _chunked(detector, recording, 37)
    assert len(streamed) == len(batch)
    assert np.max(np.abs(streamed.index - batch.index)) <= 1
