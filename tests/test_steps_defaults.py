"""The step defaults against the plain baseline (D-0.8): the gravity estimate's start, the phone
default on the real Sensor Logger walks, and what the simulated walks that end after a U-turn show."""

from pathlib import Path

import numpy as np
import pytest

from pdr_lib.steps import METHODS
from pdr_lib.steps.selection import DEFAULTS
from pdr_lib.steps.vertical import VerticalStream, vertical_acceleration, warm_up_samples
from pdr_lib.studies import defaults as ds
from pdr_lib.studies import defaults_sets

G = 9.80665
APP_EXPORTS = Path(defaults_sets.APP_EXPORTS)


def walk_with_a_jolted_start(fs=100.0, seconds=8.0, jolt=(4.7, 0.45, 9.56), seed=3):
    """A sensor upright, bouncing 1.5 m/s² at 1.8 Hz, whose first sample is off (a phone still
    moving in the hand when the recording starts: |a| = 10.7 m/s², 26° from the vertical)."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * fs)) / fs
    bounce = 1.5 * np.sin(2 * np.pi * 1.8 * t)
    acc = np.column_stack([np.zeros_like(t), np.zeros_like(t), G + bounce])
    acc += 0.02 * rng.standard_normal(acc.shape)
    acc[0] = jolt
    return t, acc, bounce


def test_one_jolted_first_sample_does_not_bias_the_first_seconds():
    t, acc, bounce = walk_with_a_jolted_start()
    v = vertical_acceleration(acc, 100.0)
    early = (t >= 0.5) & (t < 2.5)  # whole periods of the bounce
    # Started from the first sample alone, the low-pass carried its 0.9 m/s² error for seconds.
    assert abs(np.mean(v[early])) < 0.1
    assert np.sqrt(np.mean((v[early] - bounce[early]) ** 2)) < 0.3


@pytest.mark.parametrize("chunk", [1, 13, 159, 4000])
def test_the_warm_up_streams_as_it_runs_in_one_go(chunk):
    _, acc, _ = walk_with_a_jolted_start(seconds=4.0)
    assert warm_up_samples(100.0) == 159  # one time constant of the 0.1 Hz low-pass
    for mode in ("auto", "z"):
        stream = VerticalStream(100.0, mode)
        got = np.concatenate([stream.update(acc[i:i + chunk]) for i in range(0, len(acc), chunk)])
        assert np.array_equal(got, vertical_acceleration(acc, 100.0, mode))  # the same floats


@pytest.mark.skipif(not APP_EXPORTS.is_dir(), reason="../shared/data/app-exports is absent")
def test_the_phone_default_is_not_behind_find_peaks_on_the_sensor_logger_walks():
    exports = defaults_sets.app_export_set(APP_EXPORTS)
    assert len(exports.cases) == 3, exports.note
    ours, baseline = [], []
    for case in exports.cases:
        ours.append(abs(case.count_error_pct(ds.tracked(case, DEFAULTS["phones"]).steps["t"])))
        baseline.append(abs(case.count_error_pct(ds.find_peaks_steps(case.recording))))
    assert np.mean(ours) <= np.mean(baseline)
    # The 28-step walk starts with the phone still moving: zero crossing counted 26 of its steps.
    walk = next(c for c in exports.cases if c.true_steps == 28)
    assert len(ds.tracked(walk, "zero-crossing").steps) >= 27


def test_band_peaks_counts_every_step_of_the_simulated_u_turn_walks():
    """The 10 m – U-turn – 10 m walks: every true step found, the turn's and the closing one's
    (before D-S.10 the closing step had no collision peak, 0.06 of the walk's, and every detector
    missed it). What band-peaks still counts over is a peak of the gait's start, before the first
    true step, on some seeds (11 of these three)."""
    options = dict(defaults_sets.STEP_STRESS["stress: 10 m, U-turn, 10 m"])
    options.pop("seeds")
    for seed in (11, 12, 13):
        case = defaults_sets.simulated_case("u-turn", seed=seed, **options)
        rec = case.recording
        truth = np.asarray(rec.truth["step_times"])
        found = METHODS["band-peaks"]().detect(rec).times
        v = vertical_acceleration(rec.acc, rec.rate_hz)

        peaks = [v[(rec.t >= x - 0.05) & (rec.t <= x + 0.3)].max() for x in truth]
        assert peaks[-1] > 0.5 * np.median(peaks[1:-1]), seed  # the closing step has its collision
        matched = [np.any((found >= x - 0.05) & (found <= x + 0.3)) for x in truth]
        assert all(matched), seed
        assert not np.any(found > truth[-1] + 0.3), seed  # nothing after the closing step
        assert np.sum(found < truth[0] - 0.05) <= 1, seed  # the only other: the gait's start
        assert len(found) >= len(truth), seed
