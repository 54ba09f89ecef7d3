"""Chapter 4 heading: the printed tilt formulas, the thesis's angle average, gyro + magnetometer
fusion with disturbances — pinned with synthetic rotations of known heading, pitch and roll."""

import numpy as np
import pytest

from pdr_lib.conventions import (
    STANDARD_GRAVITY,
    heading_from_magnetometer,
    rotation_body_to_map,
    wrap_degrees_signed,
)
from pdr_lib.heading.circular import circular_moving_average, thesis_angle_average
from pdr_lib.heading.fusion import FusedHeading
from pdr_lib.heading.geomag import Field
from pdr_lib.heading.sources import MagnetometerHeading, best_source_name, source_for
from pdr_lib.heading.tilt import (
    azimuth_printed,
    heading_from_pitch_roll,
    tilt_printed,
)

FIELD_MAP = np.array([0.0, 26.5, -37.2])  # east, north, up [µT]; Athens-like dip 54.5°
FIELD = Field(0.0, float(np.degrees(np.arctan2(37.2, 26.5))), float(np.linalg.norm(FIELD_MAP)), 26.5)


def _tilted(n=300, seed=0):
    rng = np.random.default_rng(seed)
    h, p, r = rng.uniform(0, 360, n), rng.uniform(-45, 45, n), rng.uniform(-45, 45, n)
    R = [rotation_body_to_map(*a) for a in zip(h, p, r, strict=True)]
    mag = np.array([Ri.T @ FIELD_MAP for Ri in R])
    acc = np.array([Ri.T @ [0, 0, STANDARD_GRAVITY] for Ri in R])
    return h, mag, acc


def test_printed_weights_are_an_exact_tilt_compensation_but_the_azimuth_is_mirrored():
    h, mag, acc = _tilted()
    hx, hy, hz = tilt_printed(mag, acc)
    # Hz is the vertical component (up), Hx the forward axis' share of the horizontal field.
    assert np.allclose(hz, FIELD_MAP[2], atol=1e-9)
    printed = azimuth_printed(hx, hy)
    assert np.allclose(wrap_degrees_signed(printed + h), 0, atol=1e-9)  # atan2(Hy, Hx) = −heading
    assert np.allclose(wrap_degrees_signed(azimuth_printed(hx, -hy) - h), 0, atol=1e-9)
    # With the accelerometer's sign flipped (ā pointing down) the printed azimuth is the heading.
    hx_d, hy_d, _ = tilt_printed(mag, -acc)
    assert np.allclose(wrap_degrees_signed(azimuth_printed(hx_d, hy_d) - h), 0, atol=1e-9)


def test_rotation_form_and_vector_form_agree():
    h, mag, acc = _tilted(seed=1)
    assert np.allclose(wrap_degrees_signed(heading_from_pitch_roll(mag, acc) - h), 0, atol=1e-9)
    assert np.allclose(wrap_degrees_signed(heading_from_magnetometer(mag, acc) - h), 0, atol=1e-9)


def test_thesis_angle_average_differs_from_the_circular_mean_only_across_the_window_first():
    steady = np.array([350.0, 355.0, 5.0, 10.0, 2.0, 358.0])
    difference = wrap_degrees_signed(thesis_angle_average(steady, 3) - circular_moving_average(steady, 3))
    assert np.all(np.abs(difference) < 0.01)  # mean of angles vs angle of the mean vector
    # 0°, 170°, 350°: the patch moves 350 to −10 against the first (0) and keeps 170 → mean 53.3°;
    # the unit vectors' mean is 0°.
    spread = np.array([0.0, 170.0, 350.0])
    assert thesis_angle_average(spread, 3)[-1] == pytest.approx(160.0 / 3.0)
    assert abs(wrap_degrees_signed(circular_moving_average(spread, 3)[-1])) < 1e-9


def _walk(rate=50.0, seconds=120.0, bias_deg_s=0.5, mag_noise=1.0, disturbance=None, seed=2):
    """A level-ish walk: straight legs and 90° turns, gyro with a bias, noisy magnetometer."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * rate)) / rate
    turn_rate = np.where((t % 20.0) > 18.0, 45.0, 0.0)  # deg/s: 90° in 2 s every 20 s
    heading = (30.0 + np.cumsum(turn_rate) / rate) % 360.0
    pitch, roll = 8.0 + 2 * np.sin(2 * np.pi * 1.8 * t), -4.0 + 2 * np.cos(2 * np.pi * 0.9 * t)
    R = np.array([rotation_body_to_map(*a) for a in zip(heading, pitch, roll, strict=True)])
    field = np.broadcast_to(FIELD_MAP, (len(t), 3)).copy()
    if disturbance is not None:
        t0, t1, vector = disturbance
        field[(t >= t0) & (t < t1)] += vector
    mag = np.einsum("nji,nj->ni", R, field) + rng.normal(0, mag_noise, (len(t), 3))
    acc = np.einsum("nji,j->ni", R, [0, 0, STANDARD_GRAVITY]) + rng.normal(0, 0.3, (len(t), 3))
    # Turning clockwise seen from above is a negative rate about the map's up axis.
    omega_map = np.column_stack((np.zeros(len(t)), np.zeros(len(t)), -np.deg2rad(turn_rate)))
    gyr = np.einsum("nji,nj->ni", R, omega_map) + np.deg2rad(bias_deg_s)
    cols = {"t": t, "ax": acc[:, 0], "ay": acc[:, 1], "az": acc[:, 2], "gx": gyr[:, 0], "gy": gyr[:, 1],
            "gz": gyr[:, 2], "mx": mag[:, 0], "my": mag[:, 1], "mz": mag[:, 2]}
    return cols, heading


def _errors(source, cols, heading, skip=250):
    return np.abs(wrap_degrees_signed(source.update(cols) - heading))[skip:]


def test_fused_heading_follows_turns_without_lag_and_removes_gyro_bias():
    cols, heading = _walk()
    fused = _errors(FusedHeading(50.0), cols, heading)
    magnetometer = _errors(MagnetometerHeading(50.0), cols, heading)
    gyro_only = _errors(FusedHeading(50.0, sigma_mag_deg=1e6), cols, heading)
    assert np.percentile(fused, 90) < 3.0
    assert np.percentile(fused, 90) < np.percentile(magnetometer, 90)  # no smoothing lag on turns
    assert gyro_only[-1] > 20  # ~0.5°/s bias about the vertical over two minutes, uncorrected


def test_fused_heading_streams_exactly_like_batch():
    cols, _ = _walk(seconds=30.0)
    batch = FusedHeading(50.0).update(cols)
    source = FusedHeading(50.0)
    sizes = np.random.default_rng(4).integers(1, 37, 200)
    bounds = np.concatenate(([0], np.cumsum(sizes)))
    pairs = [(a, b) for a, b in zip(bounds[:-1], bounds[1:], strict=True) if a < len(cols["t"])]
    parts = [source.update({k: v[a:b] for k, v in cols.items()}) for a, b in pairs]
    assert np.array_equal(np.concatenate(parts), batch)
    source.reset()
    assert np.array_equal(source.update(cols), batch)


def test_a_magnetic_disturbance_is_detected_and_down_weighted():
    # Steel for 15 s while walking straight (east 15, north −15, up +18 µT): the field's intensity
    # drops by 18 µT and its direction by ~50°; the magnetometer alone is pulled far off.
    cols, heading = _walk(disturbance=(40.0, 55.0, np.array([15.0, -15.0, 18.0])))
    during = slice(int(40 * 50), int(58 * 50))
    tight = {"sigma_mag_deg": 6.0, "gyro_noise_deg_s": 1.0}  # a filter that trusts the magnetometer
    with_model = FusedHeading(50.0, field=FIELD, sigma_intensity_uT=4.0, sigma_dip_deg=4.0, **tight)
    err_model = np.abs(wrap_degrees_signed(with_model.update(cols) - heading))[during]
    blind = FusedHeading(50.0, sigma_intensity_uT=1e9, sigma_dip_deg=1e9, gate=1e9, **tight)
    err_blind = np.abs(wrap_degrees_signed(blind.update(cols) - heading))[during]
    err_mag = np.abs(wrap_degrees_signed(MagnetometerHeading(50.0).update(cols) - heading))[during]
    assert np.median(err_mag) > 30
    assert with_model.blocks_disturbed >= 70  # of the 75 blocks of 0.2 s in the steel
    assert err_model.max() < 6.0 and err_blind.max() > 20
    # The defaults (σ_F = σ_I = 8, chosen on a mall's wandering field) only down-weight this one:
    # pulled up to ~19°, where the magnetometer alone is off by > 30° for the whole 15 s.
    default = np.abs(wrap_degrees_signed(FusedHeading(50.0, field=FIELD).update(cols) - heading))[during]
    assert np.median(default) < 0.5 * np.median(err_mag) and default.max() < 25


def test_source_names_and_missing_columns_are_errors():
    cols = ["t", "ax", "ay", "az", "gx", "gy", "gz", "mx", "my", "mz"]
    assert best_source_name(cols) == "fused" and isinstance(source_for(cols, 50.0), FusedHeading)
    assert best_source_name(cols + ["heading"]) == "compass"
    assert best_source_name(["t", "mx", "my", "mz"]) == "magnetometer"
    with pytest.raises(ValueError, match="needs the column"):
        source_for(["t", "ax", "ay", "az", "heading"], 20.0, prefer="magnetometer")
    with pytest.raises(ValueError, match="needs the column"):
        source_for(["t", "ax", "ay", "az", "mx", "my", "mz"], 20.0, prefer="fused")
    with pytest.raises(ValueError, match="no heading"):
        source_for(["t", "ax", "ay", "az"], 20.0, prefer="magnetometer")


def test_scalar_heading_filter_is_the_chapter_3_kalman_filter():
    from pdr_lib.heading.fusion import HeadingKalman
    from pdr_lib.signal.kalman import KalmanFilter, wrap_angle_residual

    rng = np.random.default_rng(9)
    T, q = 0.2, (1e-5, 1e-8)
    scalar = HeadingKalman(3.0, 0.1, 1e-4)
    general = KalmanFilter([3.0, 0.0], np.diag([0.1, 1e-4]))
    for _ in range(200):
        turned, z, variance = rng.normal(0, 0.05), rng.uniform(-np.pi, np.pi), rng.uniform(0.01, 0.2)
        scalar.predict(turned, T, *q)
        x = general.x
        general.predict(F=[[1, -T], [0, 1]], Q=np.diag(q), x_pred=[x[0] + turned - x[1] * T, x[1]])
        scalar.update(z, variance)
        general.update(z, [[1.0, 0.0]], [[variance]], wrap_angle_residual)
        assert np.allclose([scalar.h, scalar.b], general.x, rtol=0, atol=1e-12)
        P = [[scalar.p00, scalar.p01], [scalar.p01, scalar.p11]]
        assert np.allclose(P, general.P, rtol=0, atol=1e-12)


def test_magnetometer_source_with_a_field_model_holds_through_a_disturbance():
    # Walking straight (no turn during the steel): holding the last undisturbed heading beats averaging.
    cols, heading = _walk(disturbance=(40.0, 55.0, np.array([15.0, -15.0, 18.0])))
    during = slice(int(41 * 50), int(55 * 50))
    held = MagnetometerHeading(50.0, field=FIELD)
    err_held = np.abs(wrap_degrees_signed(held.update(cols) - heading))[during]
    err_plain = np.abs(wrap_degrees_signed(MagnetometerHeading(50.0).update(cols) - heading))[during]
    assert held.samples_disturbed >= 0.9 * 15 * 50
    assert np.median(err_held) < 5.0 < 30.0 < np.median(err_plain)
    source = MagnetometerHeading(50.0, field=FIELD)
    parts = [source.update({k: v[i:i + 64] for k, v in cols.items()}) for i in range(0, len(cols["t"]), 64)]
    assert np.array_equal(np.concatenate(parts), MagnetometerHeading(50.0, field=FIELD).update(cols))
