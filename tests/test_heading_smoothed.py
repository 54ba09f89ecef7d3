"""The smoothed gyro + magnetometer heading (forward filter, Rauch–Tung–Striebel backward pass):
conventions pinned on synthetic rotations of known heading, pitch and roll, the start-up and
disturbance errors of the causal filter removed, and the batch-only interface."""

import numpy as np
import pandas as pd
import pytest
from test_heading_ch4 import FIELD, _walk

from pdr_lib.conventions import wrap_degrees_signed
from pdr_lib.heading.fusion import FusedHeading, SmoothedFusedHeading, rts_means
from pdr_lib.heading.setup import setup_heading
from pdr_lib.heading.sources import BATCH_ONLY, SOURCES, source_for
from pdr_lib.io.recording import Recording
from pdr_lib.track.batch import track

STEEL = np.array([15.0, -15.0, 18.0])  # µT, east/north/up: the field's direction pulled ~50°


def _abs_error(heading, truth):
    return np.abs(wrap_degrees_signed(np.asarray(heading) - truth))


def test_smoothed_heading_is_the_true_heading_of_a_tilted_turning_walk():
    # Straight legs and 90° turns, pitch 8 ± 2°, roll −4 ± 2°, gyro bias 0.5°/s, 1 µT noise.
    cols, heading = _walk()
    smoothed = FusedHeading(50.0).smoothed(cols)
    causal = FusedHeading(50.0).update(cols)
    p90_smoothed = np.percentile(_abs_error(smoothed, heading), 90)
    assert p90_smoothed < 1.0 and p90_smoothed < 0.5 * np.percentile(_abs_error(causal, heading), 90)
    # The start: the causal filter has only the first readings; the smoothed one has them all.
    first_10_s = slice(0, 500)
    assert _abs_error(smoothed, heading)[first_10_s].max() < 0.5
    assert _abs_error(causal, heading)[first_10_s].max() > 2.0


def test_a_disturbed_start_is_corrected_from_the_blocks_after_it():
    # Steel for the first 8 s: the causal filter starts ~50° off and stays there until the resync.
    cols, heading = _walk(disturbance=(0.0, 8.0, STEEL))
    start = slice(0, 400)
    causal = _abs_error(FusedHeading(50.0, field=FIELD).update(cols), heading)[start]
    smoothed = _abs_error(FusedHeading(50.0, field=FIELD).smoothed(cols), heading)[start]
    assert np.median(causal) > 40
    assert smoothed.max() < 6.0


def test_the_last_samples_are_the_causal_filters_and_the_filter_is_left_as_it_was():
    cols, _ = _walk(seconds=30.1)  # 1505 samples: 150 blocks of 10 and a tail of 5
    causal_source = FusedHeading(50.0)
    causal = causal_source.update(cols)
    smoothing_source = FusedHeading(50.0)
    smoothed = smoothing_source.smoothed(cols)
    assert len(smoothed) == len(causal) == 1505
    # Nothing comes after the tail: smoothing cannot change it (the forward state is the smoothed one).
    assert np.array_equal(smoothed[-5:], causal[-5:])
    assert not np.allclose(smoothed[:100], causal[:100])
    assert smoothing_source.blocks == causal_source.blocks == 150
    assert len(FusedHeading(50.0).smoothed({k: v[:7] for k, v in cols.items()})) == 7  # shorter than a block
    assert len(FusedHeading(50.0).smoothed({k: v[:0] for k, v in cols.items()})) == 0


def test_batch_source_replays_in_any_chunks_and_refuses_what_it_was_not_fitted_on():
    cols, _ = _walk(seconds=20.0)
    whole = FusedHeading(50.0).smoothed(cols)
    source = SmoothedFusedHeading(50.0).fit(cols)
    sizes = np.random.default_rng(5).integers(1, 60, 100)
    bounds = np.concatenate(([0], np.cumsum(sizes)))
    parts = [source.update({"t": cols["t"][a:b]}) for a, b in zip(bounds[:-1], bounds[1:], strict=True)
             if a < len(cols["t"])]
    assert np.array_equal(np.concatenate(parts), whole)
    source.reset()
    assert np.array_equal(source.update(cols), whole)
    with pytest.raises(ValueError, match="fitted on 1000 samples"):
        source.update({"t": cols["t"][:1]})
    with pytest.raises(ValueError, match="batch only"):
        SmoothedFusedHeading(50.0).update(cols)


def test_source_names_setup_and_tracker():
    assert "fused-smoothed" in SOURCES and BATCH_ONLY == ("fused-smoothed",)
    cols, _ = _walk(seconds=40.0)
    with pytest.raises(ValueError, match="whole recording"):
        source_for(cols.keys(), 50.0, prefer="fused-smoothed")
    source = source_for(cols.keys(), 50.0, prefer="fused-smoothed", samples=cols)
    assert isinstance(source, SmoothedFusedHeading)
    assert np.array_equal(source.update(cols), FusedHeading(50.0).smoothed(cols))
    recording = Recording(samples=pd.DataFrame(cols), meta={"rate_hz": 50.0})
    setup = setup_heading(recording)
    assert setup.name == "fused-smoothed"  # a finished recording with a gyroscope
    assert setup_heading(recording, "fused").name == "fused"
    by_name = track(recording, heading="fused-smoothed")
    uncalibrated = setup_heading(recording, calibration="none")  # what track(heading=NAME) does
    by_setup = track(recording, heading_source=uncalibrated.source(recording))
    assert len(by_name.steps) == len(by_setup.steps)
    assert np.array_equal(by_name.steps["heading_deg"].to_numpy(), by_setup.steps["heading_deg"].to_numpy())


def test_the_backward_pass_is_the_rauch_tung_striebel_smoother_in_matrix_form():
    rng = np.random.default_rng(7)
    T, n = 0.2, 30
    F = np.array([[1.0, -T], [0.0, 1.0]])

    def spd():
        a = rng.normal(size=(2, 2))
        return a @ a.T + 0.1 * np.eye(2)

    filtered, predicted = np.empty((n, 5)), np.empty((n, 5))
    for rows in (filtered, predicted):
        for k in range(n):
            P = spd()
            rows[k] = (rng.uniform(-1, 1), rng.normal(0, 0.01), P[0, 0], P[0, 1], P[1, 1])
    ours = rts_means(filtered, predicted, T)
    expected = filtered[:, :2].copy()
    for k in range(n - 2, -1, -1):
        a, b, c = filtered[k, 2:]
        d, e, f = predicted[k + 1, 2:]
        Pf, Pp = np.array([[a, b], [b, c]]), np.array([[d, e], [e, f]])
        gain = Pf @ F.T @ np.linalg.inv(Pp)
        difference = expected[k + 1] - predicted[k + 1, :2]
        difference[0] = (difference[0] + np.pi) % (2 * np.pi) - np.pi  # the heading residual, wrapped
        expected[k] = filtered[k, :2] + gain @ difference
    assert np.allclose(ours, expected, atol=1e-9)


def test_the_backward_pass_is_the_library_s_rts_smoother_when_the_filter_has_no_input():
    # rts_smooth (pdr_lib.signal.kalman) on the same filtered run: the same means when the predicted
    # rows are F x⁺ with F P⁺ Fᵀ + Q (no gyroscope turn) and no heading residual crosses ±π.
    from pdr_lib.signal.kalman import rts_smooth

    rng = np.random.default_rng(11)
    T, n = 0.2, 40
    F = np.array([[1.0, -T], [0.0, 1.0]])
    Q = np.diag([1e-4, 1e-6])
    states = np.column_stack([rng.uniform(-0.5, 0.5, n), rng.normal(0, 0.01, n)])
    covariances = []
    for _ in range(n):
        a = rng.normal(size=(2, 2))
        covariances.append(a @ a.T * 0.01 + 1e-3 * np.eye(2))
    covariances = np.array(covariances)
    filtered = np.column_stack([states, covariances[:, 0, 0], covariances[:, 0, 1], covariances[:, 1, 1]])
    predicted = np.full_like(filtered, np.nan)
    for k in range(1, n):
        P = F @ covariances[k - 1] @ F.T + Q
        predicted[k] = (*(F @ states[k - 1]), P[0, 0], P[0, 1], P[1, 1])
    expected, _ = rts_smooth(states, covariances, F, Q)
    assert np.allclose(rts_means(filtered, predicted, T), expected, rtol=0, atol=1e-12)
    # With the gyroscope's turn as a known input (x⁻ = F x⁺ + u) they part: rts_smooth has no input.
    turned = predicted.copy()
    turned[1:, 0] += 0.05
    assert not np.allclose(rts_means(filtered, turned, T), expected, atol=1e-3)
