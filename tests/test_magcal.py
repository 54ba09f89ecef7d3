"""Hard/soft-iron calibration (thesis ch. 4.3) on synthetic turns with a known distortion."""

import json

import numpy as np
import pytest

from pdr_lib.conventions import STANDARD_GRAVITY, rotation_body_to_map, wrap_degrees_signed
from pdr_lib.heading.magcal import (
    Calibration,
    CalibrationError,
    CircleFit,
    CorrectedPercentile,
    EllipseFit,
    EllipsoidFit,
    PrintedPercentile,
    SphereFit,
    coverage_deg,
    distort,
    fit_robust,
    heading_of,
)

HEADINGS = np.arange(0.0, 360.0, 2.0)
H = 26.5  # horizontal field [µT]
#: A known distortion: hard iron (µT) and a symmetric soft-iron matrix (rotated ellipse, 12 % stretch).
OFFSET_2D = np.array([7.0, -4.0])
SOFT_2D = np.array([[1.10, 0.05], [0.05, 0.92]])


def level_turn(headings=HEADINGS):
    h = np.deg2rad(headings)
    return np.column_stack((H * np.cos(h), H * np.sin(h)))  # (forward, left) of a level sensor


def max_heading_error(calibration, points, headings=HEADINGS):
    return float(np.max(np.abs(wrap_degrees_signed(heading_of(calibration.apply(points)) - headings))))


def test_heading_of_a_level_turn_is_the_heading():
    assert np.allclose(wrap_degrees_signed(heading_of(level_turn()) - HEADINGS), 0, atol=1e-9)


def test_ellipse_fit_recovers_a_known_distortion_to_half_a_degree():
    read = distort(level_turn(), OFFSET_2D, SOFT_2D)
    raw_error = max_heading_error(Calibration.identity(2), read)
    calibration = EllipseFit().fit(read)
    assert raw_error > 15  # the distortion matters
    assert max_heading_error(calibration, read) < 0.5
    assert np.allclose(calibration.offset, OFFSET_2D, atol=1e-6)
    # The corrected circle keeps the field's size (geometric mean of the axes).
    radius = np.linalg.norm(calibration.apply(read), axis=1)
    assert np.ptp(radius) < 1e-6
    assert radius.mean() == pytest.approx(H * np.sqrt(np.linalg.det(SOFT_2D)), rel=1e-6)


def test_ellipse_fit_with_noise_stays_under_half_a_degree():
    # Fitted on a turn with 0.3 µT noise, the calibration's own error (judged on the clean turn).
    rng = np.random.default_rng(3)
    clean = distort(level_turn(), OFFSET_2D, SOFT_2D)
    fitted = EllipseFit().fit(clean + rng.normal(0, 0.3, clean.shape))
    assert max_heading_error(fitted, clean) < 0.5


def test_circle_fit_removes_hard_iron_only():
    read = distort(level_turn(), OFFSET_2D, np.eye(2))
    assert max_heading_error(CircleFit().fit(read), read) < 1e-6
    stretched = distort(level_turn(), OFFSET_2D, SOFT_2D)
    assert max_heading_error(CircleFit().fit(stretched), stretched) > 3  # soft iron remains


def test_printed_offset_does_not_centre_the_circle_and_the_corrected_one_does():
    axis_aligned = np.diag([1.15, 0.9])
    read = distort(level_turn(), OFFSET_2D, axis_aligned)
    printed = PrintedPercentile().fit(read)
    corrected = CorrectedPercentile().fit(read)
    centre_printed = printed.apply(read).mean(axis=0)
    centre_corrected = corrected.apply(read).mean(axis=0)
    assert np.linalg.norm(centre_corrected) < 0.05 * H
    assert np.linalg.norm(centre_printed) > 0.5 * H  # (max − min)/2 − min: off by about a radius
    assert max_heading_error(corrected, read) < 1.0
    assert max_heading_error(printed, read) > 30


def test_printed_formula_as_written():
    read = distort(level_turn(), OFFSET_2D, np.diag([1.15, 0.9]))
    p05, p95 = np.percentile(read, 5, axis=0), np.percentile(read, 95, axis=0)
    xsf = max(1.0, (p95[1] - p05[1]) / (p95[0] - p05[0]))
    ysf = max(1.0, (p95[0] - p05[0]) / (p95[1] - p05[1]))
    xoff = 0.8 * ((p95[0] - p05[0]) / 2 - p05[0]) * xsf
    yoff = 0.8 * ((p95[1] - p05[1]) / 2 - p05[1]) * ysf
    expected = np.column_stack((xsf * read[:, 0] + xoff, ysf * read[:, 1] + yoff))
    assert np.allclose(PrintedPercentile().fit(read).apply(read), expected)


def test_ellipsoid_fit_recovers_a_3d_distortion_from_tilted_turns():
    field = np.array([0.0, H, -37.2])
    rng = np.random.default_rng(5)
    angles = zip(rng.uniform(0, 360, 400), rng.uniform(-60, 60, 400), rng.uniform(-60, 60, 400), strict=True)
    rotations = [rotation_body_to_map(h, p, r) for h, p, r in angles]
    true = np.array([R.T @ field for R in rotations])
    soft = np.array([[1.08, 0.03, -0.02], [0.03, 0.95, 0.04], [-0.02, 0.04, 1.02]])
    read = distort(true, [5.0, -3.0, 8.0], soft)
    calibration = EllipsoidFit().fit(read)
    assert np.allclose(calibration.offset, [5.0, -3.0, 8.0], atol=1e-6)
    corrected = calibration.apply(read)
    assert np.ptp(np.linalg.norm(corrected, axis=1)) < 1e-6
    from pdr_lib.conventions import heading_from_magnetometer

    gravity = np.array([R.T @ [0, 0, STANDARD_GRAVITY] for R in rotations])
    truth = heading_from_magnetometer(true, gravity)
    # Symmetric iron is undone exactly (the fit's matrix is its inverse, scaled): < 0.5° everywhere.
    errors = wrap_degrees_signed(heading_from_magnetometer(corrected, gravity) - truth)
    assert np.max(np.abs(errors)) < 0.5
    sphere = SphereFit().fit(distort(true, [5.0, -3.0, 8.0], np.eye(3)))
    assert np.allclose(sphere.offset, [5.0, -3.0, 8.0], atol=1e-6)


def test_robust_fit_ignores_a_local_disturbance():
    read = distort(level_turn(), OFFSET_2D, SOFT_2D)
    disturbed = read.copy()
    disturbed[20:30] += [15.0, 10.0]  # steel near the turn: 10 of 180 samples
    plain = EllipseFit().fit(disturbed)
    robust = fit_robust(disturbed, "ellipse")
    clean = np.ones(len(read), dtype=bool)
    clean[20:30] = False
    err = np.abs(wrap_degrees_signed(heading_of(robust.apply(read[clean])) - HEADINGS[clean]))
    err_plain = np.abs(wrap_degrees_signed(heading_of(plain.apply(read[clean])) - HEADINGS[clean]))
    assert err.max() < 0.5 < err_plain.max()


def test_auto_picks_ellipse_for_a_full_turn_and_refuses_a_straight_line():
    read = distort(level_turn(), OFFSET_2D, SOFT_2D)
    assert fit_robust(read).method == "ellipse"
    assert coverage_deg(read, OFFSET_2D) > 355
    arc = distort(level_turn(np.arange(0, 200, 2.0)), OFFSET_2D, np.eye(2))
    assert fit_robust(arc).method == "circle"
    with pytest.raises(CalibrationError, match="round"):
        fit_robust(distort(level_turn(np.linspace(0, 40, 50)), OFFSET_2D, np.eye(2)))
    with pytest.raises(CalibrationError):
        EllipseFit().fit(np.zeros((20, 2)))


def test_calibration_round_trips_through_a_profile_dict():
    c = EllipseFit().fit(distort(level_turn(), OFFSET_2D, SOFT_2D))
    back = Calibration.from_dict(json.loads(json.dumps(c.to_dict())))
    assert np.allclose(back.offset, c.offset) and np.allclose(back.matrix, c.matrix)
    with pytest.raises(ValueError, match="soft_iron"):
        Calibration.from_dict({"offset_uT": [1, 2], "soft_iron": [[1, 0, 0]]})
