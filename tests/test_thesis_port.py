"""The faithful port of appendix P2–P5 (thesis ch. 6.2): constants, buffers, and each printed/intended
switch changing the result the way notebooks/06_system.ipynb and docs/deviations/ch6.md D-6.1–D-6.5 say."""

import numpy as np
import pytest
from test_tracker import synthetic_walk

from pdr_lib.conventions import STANDARD_GRAVITY
from pdr_lib.track import thesis_port as thesis
from pdr_lib.track.thesis_port import PRINTED, ThesisOptions, ThesisPort, run_port


def phase_after_trough(steps, truth, cadence_hz):
    """Mean phase (0–1 of a step period) of the step times after the true troughs."""
    phase = (steps["t"].to_numpy() - truth[0]) * cadence_hz
    return float(np.angle(np.mean(np.exp(2j * np.pi * phase))) / (2 * np.pi) % 1.0)


def test_constants_are_the_thesis_s():
    assert (thesis.MIN_ACC_DIFF, thesis.MIN_HOR_ACC_DIFF, thesis.MOVING_AVERAGE_ELEMENTS) == (0.20, 0.15, 8)
    timing = (thesis.EXTREMA_DETECTION_MINIMUM_TIME, thesis.COLLECT_DELAY_MS, thesis.STRIDE_CHECK_DELAY_MS)
    assert timing == (4, 50, 200)
    assert (thesis.K, thesis.CLEANUP_ABOVE, thesis.CLEANUP_DROP, thesis.RATE_HZ) == (0.95, 200, 50, 20.0)


def test_moving_average_uses_the_seven_previous_samples_then_the_store():
    port = ThesisPort()
    for i in range(10):
        port.collect(i * 0.05, float(i + 1), 0.0, 0.0, 0.0)
    # Sample 10 (value 10): the loop visits indices 8..2 → values 3..9, the new one excluded.
    assert port.b.filtered["z"][-1] == pytest.approx(np.mean(np.arange(3, 10)))
    port.b.storage = {"z": [100.0] * 8, "x": [0.0] * 8, "y": [0.0] * 8, "d": [0.0] * 8}
    port.collect(0.5, 11.0, 0.0, 0.0, 0.0)
    # With a store, the 8th term is the store's newest element, however stale.
    assert port.b.filtered["z"][-1] == pytest.approx((np.arange(4, 11).sum() + 100.0) / 8)


def test_heading_patch_unwraps_against_the_first_value_of_the_window():
    port = ThesisPort()
    for i, d in enumerate([350.0, 355.0, 5.0, 10.0]):
        port.collect(i * 0.05, 1.0, 0.0, 0.0, d)
    # Last filtered value: previous samples 5, 355, 350 with the first met (5) as reference → 5, −5, −10.
    assert port.b.filtered["d"][-1] == pytest.approx((5.0 - 5.0 - 10.0) / 3)


def test_buffers_stay_bounded_by_the_clean_up_while_standing():
    recording, _ = synthetic_walk(walk_s=0.0, standing_s=60.0, noise=0.01)
    port = ThesisPort()
    longest = 0
    for t, a in zip(recording.t, recording.acc / STANDARD_GRAVITY, strict=True):
        port.step_tick(t, a[2], a[0], a[1], 0.0)
        longest = max(longest, len(port.b.raw["z"]))
    assert port.tick > 1000 and 200 < longest <= 205 and not port.steps


def test_intended_program_counts_every_step_at_normal_cadence():
    recording, truth = synthetic_walk(cadence_hz=1.5, walk_s=30.0)
    result = run_port(recording)
    assert len(result.steps) == len(truth)
    # The step is declared one sample after the smoothed minimum; the average of 7 previous samples
    # lags 4 samples: 0.25 s after the true trough, i.e. 0.375 of a 1.5 Hz step.
    assert phase_after_trough(result.steps, truth, 1.5) == pytest.approx(0.375, abs=0.03)


def test_intended_program_misses_steps_at_2_hz_but_the_printed_else_does_not():
    recording, truth = synthetic_walk(cadence_hz=2.0, walk_s=30.0)
    intended = run_port(recording)
    printed_else = run_port(recording, ThesisOptions(else_binding="printed"))
    assert len(intended.steps) < 0.75 * len(truth)
    assert abs(len(printed_else.steps) - len(truth)) <= 1


def test_printed_inputs_never_detect_a_step():
    recording, _ = synthetic_walk(cadence_hz=1.5)
    assert len(run_port(recording, PRINTED).steps) == 0
    assert len(run_port(recording, ThesisOptions(inputs="printed")).steps) == 0


def test_y_from_z_disables_the_horizontal_check():
    recording, truth = synthetic_walk(cadence_hz=1.5, horizontal=0.0, noise=0.005)
    intended = run_port(recording)
    assert len(intended.steps) == 0 and intended.rejected >= len(truth) - 1
    y_from_z = run_port(recording, ThesisOptions(inputs="y_from_z"))
    assert len(y_from_z.steps) >= len(truth) - 1 and y_from_z.rejected == 0


def test_printed_labels_put_the_step_half_a_step_later():
    recording, truth = synthetic_walk(cadence_hz=1.5, walk_s=30.0)
    intended = phase_after_trough(run_port(recording).steps, truth, 1.5)
    printed = phase_after_trough(run_port(recording, ThesisOptions(labels="printed")).steps, truth, 1.5)
    assert (printed - intended) % 1.0 == pytest.approx(0.5, abs=0.03)


def test_printed_else_declares_the_step_right_after_the_maximum():
    recording, truth = synthetic_walk(cadence_hz=1.5, walk_s=30.0)
    printed = phase_after_trough(run_port(recording, ThesisOptions(else_binding="printed")).steps, truth, 1.5)
    # True maximum at phase 0.5; +0.2 s of filter lag, +0.1 s (two samples) to reach the "minimum" branch.
    assert printed == pytest.approx(0.5 + 0.3 * 1.5, abs=0.03)


def test_acceleration_units_scale_lengths_by_g_to_the_quarter_and_move_the_threshold():
    recording, _ = synthetic_walk(cadence_hz=1.5, noise=0.0)
    in_g = run_port(recording).steps
    in_ms2 = run_port(recording, ThesisOptions(acc_units="m/s2")).steps
    common = np.intersect1d(in_g["t"], in_ms2["t"])
    assert len(common) > 20
    ratio = (in_ms2.set_index("t").loc[common, "length_m"] / in_g.set_index("t").loc[common, "length_m"])
    assert np.allclose(ratio, STANDARD_GRAVITY ** 0.25)
    weak, _ = synthetic_walk(cadence_hz=1.5, amplitude=0.5, horizontal=1.0, noise=0.0)  # 1 m/s² range
    assert len(run_port(weak).steps) == 0
    assert len(run_port(weak, ThesisOptions(acc_units="m/s2")).steps) > 20


def test_options_are_checked_and_start_and_offset_apply():
    with pytest.raises(ValueError, match="labels"):
        ThesisOptions(labels="upside down")
    recording, _ = synthetic_walk(cadence_hz=1.5, heading_deg=0.0, noise=0.0)
    result = run_port(recording, ThesisOptions(start_x=49.09, start_y=21.14, heading_offset_deg=90.0))
    assert result.track[0, 1:].tolist() == [49.09, 21.14]
    assert result.track[-1, 2] == pytest.approx(21.14) and result.track[-1, 1] > 60


def test_other_rates_are_resampled_to_20_hz():
    recording, truth = synthetic_walk(rate_hz=100.0, cadence_hz=1.5, walk_s=30.0)
    assert len(run_port(recording).steps) == len(truth)
