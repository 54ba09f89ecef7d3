"""The fast paths of ``pdr track`` give the numbers of the step-by-step code they replace.

* per-step features computed for all steps at once equal the one-step functions bit for bit;
* every model's ``lengths_of`` equals its scalar ``length`` bit for bit (a model with only ``length``
  falls back to it);
* the tracker's column form equals its event form;
* the self-calibration's blocked normal equations agree with SVD least squares;
* ``pdr track``'s results on recordings of ``data/`` are pinned (values of the step-by-step
  tracker before it was vectorised), within 1e-9.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from pdr_lib.cli.commands import track as track_command
from pdr_lib.heading import magcal
from pdr_lib.heading.setup import setup_heading
from pdr_lib.io.recording import ensure_uniform, read_recording
from pdr_lib.length import models as length_models
from pdr_lib.track.batch import columns_of, has_heading, iter_chunks, make_tracker
from pdr_lib.track.events import STEP_COLUMNS
from pdr_lib.track.params import TrackerParams

DATA = Path(__file__).resolve().parent.parent / "data"


def test_features_of_segments_equal_one_step_features_bit_for_bit():
    rng = np.random.default_rng(3)
    signal = 9.81 + rng.normal(0.0, 2.0, 3000)
    begin = rng.integers(0, 2990, 400)
    end = begin + rng.integers(0, 45, 400)  # empty, shorter than 4, and up to 44 samples
    end[:5] = len(signal) + 3  # past the end: clipped as slicing clips
    delta_a, variance, excursion = length_models.features_of_segments(signal, begin, end, 20.0)
    for k in range(len(begin)):
        one = length_models.features_of_segment(signal[begin[k]:end[k]], 20.0, 0.5)
        assert (delta_a[k], variance[k], excursion[k]) == (one[0], one[2], one[3])
    _, _, none = length_models.features_of_segments(signal, begin, end, 20.0, excursion=False)
    assert np.isnan(none).all()


def test_step_excursions_rows_equal_step_excursion():
    rng = np.random.default_rng(4)
    block = rng.normal(0.0, 3.0, (50, 37))
    rows = length_models.step_excursions(block, 50.0)
    assert [length_models.step_excursion(row, 50.0) for row in block] == rows.tolist()


def _features(n, rng):
    delta_a = rng.uniform(-0.5, 12.0, n)
    duration = rng.uniform(0.1, 3.0, n)
    duration[::7] = np.nan  # isolated steps
    variance = rng.uniform(0.0, 6.0, n)
    excursion = rng.uniform(-0.01, 1.5, n)  # negative and above the sensor height: clipped
    return delta_a, duration, variance, excursion


@pytest.mark.parametrize("name", list(length_models.MODELS))
@pytest.mark.parametrize("height", [None, 1.55])
def test_lengths_of_equals_length_bit_for_bit(name, height):
    model = length_models.default_model(name, height)
    columns = _features(500, np.random.default_rng(5))
    expected = [model.length(*row) for row in zip(*(c.tolist() for c in columns))]
    assert model.lengths_of(*columns).tolist() == expected


@dataclass(frozen=True)
class _OnlyScalar(length_models.StepLengthModel):
    """A user's model that defines only the scalar ``length``."""

    name = "only-scalar"
    features_used = frozenset({"delta_a", "duration"})

    def length(self, delta_a, duration, variance=0.0, excursion=0.0) -> float:
        return 0.3 + 0.01 * delta_a + (0.0 if np.isnan(duration) else 0.1 * duration)


def test_a_model_with_only_length_is_called_step_by_step():
    columns = _features(40, np.random.default_rng(6))
    model = _OnlyScalar()
    assert model.lengths_of(*columns).tolist() == [model.length(*row) for row in zip(*columns)]


def test_tracker_columns_equal_its_events(tmp_path):
    recording = read_recording(DATA / "mobgap" / "HA-001-Test5-Trial1.csv")
    model = length_models.default_model("ladetto")
    by_events = make_tracker(recording, TrackerParams(turn_half_deg=31.0), model=model)
    by_columns = make_tracker(recording, TrackerParams(turn_half_deg=31.0), model=model)
    events, parts = [], []
    for chunk in iter_chunks(columns_of(recording), [100, 7, 1000, 3]):
        events += by_events.update(chunk)
        parts.append(by_columns.update_columns(chunk))
    events += by_events.flush()
    parts.append(by_columns.flush_columns())
    assert len(events) > 5
    for name in STEP_COLUMNS:
        column = np.concatenate([p[name] for p in parts])
        np.testing.assert_array_equal(column, [getattr(e, name) for e in events])


def test_blocked_normal_equations_agree_with_svd_least_squares(monkeypatch):
    rng = np.random.default_rng(7)
    angle = rng.uniform(0.0, 2 * np.pi, 200_000)  # more rows than one block
    points = magcal.distort(np.column_stack((np.cos(angle), np.sin(angle))) * 20.0,
                            [3.0, -2.0], [[1.1, 0.05], [0.05, 0.9]]) + rng.normal(0, 0.2, (200_000, 2))
    fast = magcal.EllipseFit().fit(points)
    monkeypatch.setattr(magcal, "_NORMAL_CONDITION", 0.0)  # always the SVD fallback
    svd = magcal.EllipseFit().fit(points)
    np.testing.assert_allclose(fast.offset, svd.offset, rtol=0, atol=1e-10)
    np.testing.assert_allclose(fast.matrix, svd.matrix, rtol=0, atol=1e-12)


#: ``pdr track`` on data/ (file, options, steps, distance [m], end x, end y [m]), measured with the
#: step-by-step tracker before the per-chunk vectorisation (main at cc046d1, its default heading).
#: Re-pinned deliberately when a regular recording without a sidecar rate took its mean rate instead
#: of 1 / median interval (D-6.20): oxford/user1_bag (100.02 → 100.14 Hz; before: 225.52245397990913,
#: end y 225.52245397990916) and ms-indoor/5dd3a325 (50 → 50.34 Hz; before: 77.42734438123075,
#: end 44.648877949094064, −10.686213348493453); the step counts did not change. Re-pinned when the
#: fused heading learned the walk's field as the median of its blocks (D-4.9): the three
#: gyroscope recordings' distances (turn shortening reads the heading) and ends moved, by at most
#: 0.84 m (before: mobgap/HA-001 6.713063018000287, 4.465587312497426, −5.001232651035961;
#: ms-indoor/5dd3a325 76.9754762195635, 44.70531765819057, −10.785148261595166; mobgap/MS-001
#: 42.93677903362892, 12.97650751498386, −12.168860171082367).
#: The chapter-6 rules are named since D-0.8 (they were the default here; the pins hold the vectorised
#: chapter-6 path). Re-pinned when the vertical's gravity estimate started from the running mean of its
#: first 1.6 s instead of the first sample (D-0.8): gaitmap/left_foot with zero crossing, the same 60
#: steps, its first steps' extremes moved (before: 65.55451585323813, end y 65.55451585323813); the
#: chapter-6 pins do not use that vertical and did not move.
CHAPTER6 = ["--detector", "chapter6"]
PINNED = [
    ("mobgap/HA-001-Test5-Trial1.csv", CHAPTER6, 12, 6.7133209202207045, 4.4242749498660965,
     -5.038248031792128),
    ("oxford/user1_bag.csv", CHAPTER6, 382, 225.25514526463928, 0.0, 225.25514526463914),
    ("ms-indoor/5dd3a32544333f00067aa5ab.csv", CHAPTER6, 105, 76.99882398471446, 44.19112923625822,
     -11.454217914633647),
    ("gaitmap/left_foot.csv", ["--detector", "zero-crossing"], 60, 65.50984405698742, 0.0, 65.50984405698739),
    ("mobgap/MS-001-Test11-Trial1.csv", ["--model", "ladetto", *CHAPTER6], 121, 42.95236503985816,
     12.942407432210077, -12.541981089775655),
    ("oxford/user2_hand.csv", ["--K", "0.95", *CHAPTER6], 342, 334.3461376445873, 0.0, 334.34613764458743),
]


@pytest.mark.parametrize("name, options, n_steps, distance_m, x, y", PINNED)
def test_pdr_track_results_on_data_are_pinned(name, options, n_steps, distance_m, x, y):
    path = DATA / name
    parser = argparse.ArgumentParser()
    track_command.add_arguments(parser)
    args = parser.parse_args([str(path), *options])
    recording = ensure_uniform(read_recording(path))
    config = track_command.step_config(args, {})
    if has_heading(recording):  # what `pdr track` does (commands/track.py run)
        setup = setup_heading(recording, args.heading, args.calibration, {}, None, args.declination)
        result = config.track(recording, TrackerParams(), heading_source=setup.source(recording))
    else:
        result = config.track(recording, TrackerParams())
    steps = result.steps
    assert len(steps) == n_steps
    assert result.distance_m == pytest.approx(distance_m, abs=1e-9)
    assert float(steps["x"].iloc[-1]) == pytest.approx(x, abs=1e-9)
    assert float(steps["y"].iloc[-1]) == pytest.approx(y, abs=1e-9)


def _outcome(path, repair=False):
    from pdr_lib.io.format import RecordingError

    try:
        recording = read_recording(path, repair=repair)
    except RecordingError as error:
        return str(error)
    return recording.samples.to_numpy().tobytes(), list(recording.samples.columns), recording.repairs


BAD_FILES = sorted((Path(__file__).resolve().parent / "bad_files").glob("*.csv"))


@pytest.mark.parametrize("path", BAD_FILES + [DATA / "mobgap" / "HA-001-Test5-Trial1.csv"],
                         ids=lambda p: p.name)
def test_reading_in_two_halves_gives_what_one_parse_gives(path, monkeypatch):
    from pdr_lib.io import csv_parser

    one = _outcome(path), _outcome(path, repair=True)
    monkeypatch.setattr(csv_parser, "_PARALLEL_BYTES", 0)  # every file split in two
    assert (_outcome(path), _outcome(path, repair=True)) == one


def _write_rows(path, rows):
    path.write_text("t,ax,ay,az\n" + "".join(rows))
    return path


@pytest.mark.parametrize("damage", ["blank lines", "non-number late", "wide row late", "short row late",
                                    "missing late", "crlf", "no final newline"])
def test_split_read_of_damaged_files_matches_one_parse(damage, tmp_path, monkeypatch):
    from pdr_lib.io import csv_parser

    rows = [f"{k / 20:.6f},0.1,0.2,9.81\n" for k in range(400)]
    if damage == "blank lines":
        rows[10] += "\n\n"
        rows[300] += "\n"
    elif damage == "non-number late":
        rows[350] = "17.5,0.1,abc,9.81\n"
    elif damage == "wide row late":
        rows[351] = "17.55,0.1,0.2,9.81,4\n"
    elif damage == "short row late":
        rows[352] = "17.6,0.1\n"
    elif damage == "missing late":
        rows[353] = "17.65,0.1,,9.81\n"
    elif damage == "crlf":
        rows = [r.replace("\n", "\r\n") for r in rows]
    else:
        rows[-1] = rows[-1].rstrip("\n")
    path = _write_rows(tmp_path / "walk.csv", rows)
    one = _outcome(path), _outcome(path, repair=True)
    monkeypatch.setattr(csv_parser, "_PARALLEL_BYTES", 0)
    halves = []
    parse_halves = csv_parser._parse_halves
    monkeypatch.setattr(csv_parser, "_parse_halves",
                        lambda *a, **k: halves.append(a) or parse_halves(*a, **k))
    assert (_outcome(path), _outcome(path, repair=True)) == one
    assert halves  # the file was read in two halves


def test_print_json_writes_rounded_rows_as_json_dumps_would(capsys):
    import json

    from pdr_lib.cli.main import RoundedRows, print_json, rounded_rows

    rng = np.random.default_rng(8)
    track = rng.normal(0.0, 3000.0, (20_000, 3))  # several blocks of 8192
    track[5] = [-0.00001, 0.00005, 1e-12]  # rounds to -0.0, 0.0001, 0.0
    summary = {"n_steps": 19_999, "distance_m": 1.5, "track": RoundedRows(track, 4),
               "heading": {"source": "x"}}
    print_json(summary)
    expected = json.dumps({**summary, "track": rounded_rows(track, 4)}, allow_nan=False) + "\n"
    assert capsys.readouterr().out == expected
    assert summary["track"][-1] == rounded_rows(track[-1:], 4)[0]


def _features_step_by_step(vertical, fs, index, max_step_s=2.0):
    """The loop :func:`pdr_lib.length.models.features_from_signal` replaced (its reference)."""
    rows, previous, longest = [], None, int(max_step_s * fs)
    for k in index:
        if previous is None or k - previous > longest:
            begin, duration = max(k - int(fs / length_models.TYPICAL_STEP_HZ), 0), float("nan")
        else:
            begin, duration = previous, (k - previous) / fs
        rows.append(length_models.features_of_segment(vertical[begin:k + 1], fs, duration))
        previous = k
    return np.array(rows, dtype=float).reshape(-1, 4).T


def test_features_from_signal_equals_the_step_by_step_loop():
    rng = np.random.default_rng(9)
    vertical = 9.81 + rng.normal(0.0, 2.0, 5000)
    index = np.cumsum(rng.integers(3, 60, 120))  # steps, and pauses longer than 2 s at 20 Hz
    index = index[index < len(vertical)]
    fast = length_models.features_from_signal(vertical, 20.0, index)
    reference = _features_step_by_step(vertical, 20.0, index.tolist())
    for got, want in zip((fast.delta_a, fast.duration, fast.variance, fast.excursion), reference):
        np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("kind", ["positions", "near halves", "exact halves", "huge", "tiny", "signed zeros"])
def test_round_like_python_is_round_bit_for_bit(kind):
    from pdr_lib.cli.main import round_like_python

    rng = np.random.default_rng(10)
    values = {"positions": rng.normal(0.0, 3000.0, 200_000),
              "near halves": (rng.integers(-10**7, 10**7, 50_000) + 0.5) / 1e4 + rng.normal(0, 1e-12, 50_000),
              "exact halves": rng.integers(-10**6, 10**6, 50_000) / 2.0 ** 5,
              "huge": rng.normal(0.0, 1e14, 10_000),
              "tiny": rng.normal(0.0, 1e-5, 10_000),
              "signed zeros": np.array([-0.0, 0.0, -0.00004, 0.00004, -0.00005, 0.00005])}[kind]
    got = round_like_python(values.reshape(-1, 2), 4).reshape(-1)
    want = np.array([round(v, 4) for v in values.tolist()])
    assert got.view(np.int64).tolist() == want.view(np.int64).tolist()  # bits: -0.0 is not 0.0


def test_small_fits_keep_their_floats():
    """Fits of recordings the size of data/'s are made as before the blocked path existed: these are
    the pre-change floats, bit for bit (a 1e-13 change once moved a table of notebook 04 by 0.27°)."""
    recording = ensure_uniform(read_recording(DATA / "ms-indoor" / "5dd3bbc027889b0006b76fb5.csv"))
    field = recording.samples[["mx", "my", "mz"]].to_numpy(float)[:, :2]  # a strided view
    calibration = magcal.fit_robust(field)
    assert calibration.method == "circle"
    assert calibration.offset.tolist() == [11.710638285747617, -0.31640841889991833]


def _long_walk(n, rate_hz=20.0, seed=11):
    """A level walk turning round and round with hard and soft iron and a tilted, bouncing sensor."""
    from pdr_lib.io.recording import from_arrays

    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate_hz
    heading = np.cumsum(rng.normal(0.0, 0.02, n)) + t * 2 * np.pi / 300.0
    level = np.column_stack((20.0 * np.cos(heading), -20.0 * np.sin(heading)))
    field = magcal.distort(level, [4.0, -3.0], [[1.08, 0.04], [0.04, 0.93]]) + rng.normal(0, 0.3, (n, 2))
    bounce = 1.5 * np.sin(2 * np.pi * 1.8 * t)
    acc = np.column_stack((rng.normal(0, 0.5, n), rng.normal(0, 0.5, n), 9.81 + bounce))
    return from_arrays(t, acc, {"rate_hz": rate_hz}, mx=field[:, 0], my=field[:, 1],
                       mz=-37.0 + rng.normal(0, 0.3, n))


def test_self_calibration_of_a_long_walk_fits_a_subsample_within_two_hundredths_of_a_degree():
    """Measured 0.0071° at most here (0.3 µT noise on a 20 µT field, 60,429 of 302,144 points);
    0.0022° on the 24 h day of benchmarks/bench_cli.py (D-6.19)."""
    n = magcal.SUBSAMPLE_ABOVE + 40_000
    recording = _long_walk(n)
    stride = magcal.subsample_stride(n)
    assert stride == 5
    points = magcal.walk_points(recording)
    strided = magcal.walk_points(recording, stride=stride)  # gravity summed from the samples
    np.testing.assert_allclose(strided, points[::stride], rtol=0, atol=1e-11)
    whole, subsampled = magcal.fit_robust(points), magcal.self_calibration(recording)
    assert whole.method == subsampled.method == "ellipse"
    assert not np.array_equal(whole.offset, subsampled.offset)  # the subsample was fitted, not all
    heading = magcal.heading_of(subsampled.apply(points)), magcal.heading_of(whole.apply(points))
    difference = wrap_signed(heading[0] - heading[1])
    assert np.abs(difference).max() < 0.02


def test_self_calibration_of_a_walk_at_the_threshold_fits_every_point():
    recording = _long_walk(magcal.SUBSAMPLE_ABOVE, seed=12)
    assert magcal.subsample_stride(len(recording.samples)) == 1
    whole = magcal.fit_robust(magcal.walk_points(recording))
    calibration = magcal.self_calibration(recording)
    assert calibration.offset.tolist() == whole.offset.tolist()
    assert calibration.matrix.tolist() == whole.matrix.tolist()


def wrap_signed(degrees):
    return (np.asarray(degrees) + 180.0) % 360.0 - 180.0


@pytest.mark.parametrize("digits", [1, 2, 3, 4])
@pytest.mark.parametrize("kind", ["positions", "tiny", "whole numbers", "signed zeros", "near the limit",
                                  "one column"])
def test_rows_as_json_writes_what_json_dumps_writes(kind, digits):
    import json

    from pdr_lib.cli.main import round_like_python, rows_as_json

    rng = np.random.default_rng(14)
    values = {"positions": rng.normal(0.0, 3000.0, (30_000, 3)),
              "tiny": rng.normal(0.0, 1e-4, (3000, 3)),  # many round to ±0.0 and to 0.0001
              "whole numbers": rng.integers(-10**6, 10**6, (3000, 3)).astype(float),
              "signed zeros": np.array([[-0.0, 0.0, -0.00004], [0.00004, -0.00005, 0.00005]]),
              "near the limit": rng.uniform(-1.0, 1.0, (3000, 2)) * 10.0 ** (15 - digits),
              "one column": rng.normal(0.0, 50.0, (3000, 1))}[kind]
    rounded = round_like_python(values, digits)
    text = rows_as_json(rounded, digits)
    assert text is not None
    assert text == json.dumps(rounded.tolist())[1:-1]


def test_rows_as_json_leaves_what_it_cannot_write_to_json():
    from pdr_lib.cli.main import rows_as_json

    assert rows_as_json(np.array([[1.0, np.nan]]), 4) is None
    assert rows_as_json(np.array([[1.0, 1e11]]), 4) is None  # 4 decimals may not be repr's digits
    assert rows_as_json(np.array([[1.0, 2.0]]), 5) is None  # repr writes 1e-05


@pytest.mark.parametrize("detector", [None, "peak"])
def test_chunks_prepared_ahead_give_the_same_steps_bit_for_bit(detector, monkeypatch):
    import pdr_lib.track.batch as batch
    from pdr_lib.steps import METHODS

    recording = ensure_uniform(read_recording(DATA / "ms-indoor" / "5dd3a32544333f00067aa5ab.csv"))

    def steps():
        return batch.track(recording, TrackerParams(turn_half_deg=31.0), heading="magnetometer",
                           detector=METHODS[detector]() if detector else None).steps

    plain = steps()
    prepared = []
    original = batch._prepared_ahead
    monkeypatch.setattr(batch, "PREPARE_AHEAD_SAMPLES", 0)  # this short walk counts as long
    monkeypatch.setattr(batch, "BATCH_CHUNK", 1000)  # several chunks, two ahead
    monkeypatch.setattr(batch, "_prepared_ahead", lambda *a: prepared.append(1) or original(*a))
    ahead = steps()
    assert prepared and len(plain) > 20
    for name in STEP_COLUMNS:
        np.testing.assert_array_equal(ahead[name].to_numpy(), plain[name].to_numpy())


def test_an_error_while_preparing_ahead_is_raised_in_the_callers_thread():
    from pdr_lib.track.batch import _prepared_ahead
    from pdr_lib.track.tracker import Tracker

    class Broken:
        def reset(self):
            pass

        def update(self, chunk):
            if chunk["t"][0] >= 5:
                raise ValueError("the source failed")
            return np.zeros(len(chunk["t"]))

    t = np.arange(100.0)
    columns = {"t": t, "ax": t * 0, "ay": t * 0, "az": 9.81 + np.sin(t)}
    tracker = Tracker(TrackerParams(), Broken())
    got = _prepared_ahead(tracker, iter_chunks(columns, [5] * 20))
    assert len(next(got).t) == 5
    with pytest.raises(ValueError, match="the source failed"):
        next(got)
