"""Hard- and soft-iron calibration of a magnetometer (thesis ch. 4.3): from a turn or from the walk.

Conventions: field components in µT (or raw counts: every method is unit-free); 2-D points are the
horizontal components ``(h_fwd, h_left)`` — for a level sensor ``(mx, my)`` of the body frame (x
forward, y left, z up) — so that the heading is ``atan2(h_left, h_fwd)`` degrees clockwise from
magnetic north (:func:`heading_of`). 3-D points are ``(mx, my, mz)`` in the body frame.

A turn in place traces a circle centred on (0, 0); the carrier's own magnetised iron shifts it
(hard iron, an offset) and field-dependent iron stretches it into an ellipse (soft iron). Every
method here returns a :class:`Calibration` ``corrected = W (m − b)``, the same form for all:

* :class:`PrintedPercentile` — 4.3 exactly as printed: scale ``Xsf = max(1, ΔHy/ΔHx)``, offset
  ``Xoff = 0.8·[ΔHx/2 − Hx05]·Xsf`` with Δ the 95th − 5th percentile, ``H̄x = Xsf·Hx + Xoff``;
* :class:`CorrectedPercentile` — the same with the offset that centres the circle,
  ``[ΔHx/2 − Hx95]·Xsf`` (Honeywell/Caruso's ``(max − min)/2 − max``), and no 0.8;
* :class:`CircleFit` / :class:`EllipseFit` — least-squares circle (hard iron) and ellipse (hard and
  soft iron) in 2-D; :class:`SphereFit` / :class:`EllipsoidFit` the same in 3-D.

The fitted shape is mapped to a circle (sphere) of the same mean radius by the symmetric square root
of its matrix, so a calibration never rotates the headings on its own.

References: M. J. Caruso, "Applications of magnetic sensors for low cost compass systems", IEEE
PLANS 2000; Fitzgibbon, Pilu & Fisher, "Direct least square fitting of ellipses", IEEE PAMI 21
(1999) (algebraic conic fit, here in its plain normalised-constant form); Vasconcelos et al.,
"Geometric approach to strapdown magnetometer calibration in sensor frame", IEEE TAES 47 (2011).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pdr_lib.conventions import wrap_degrees
from pdr_lib.heading.tilt import horizontal_components
from pdr_lib.signal.filters import MovingSum, samples_for


class CalibrationError(ValueError):
    """Points that cannot determine the requested calibration (too few, too little of a turn)."""


@dataclass(frozen=True)
class Calibration:
    """``corrected = matrix @ (m − offset)`` for each row m; ``method`` says which fit made it."""

    offset: np.ndarray
    matrix: np.ndarray
    method: str = "none"

    @classmethod
    def identity(cls, dims: int = 3) -> Calibration:
        return cls(np.zeros(dims), np.eye(dims), "none")

    @property
    def dims(self) -> int:
        return len(self.offset)

    def apply(self, points) -> np.ndarray:
        points = np.atleast_2d(np.asarray(points, dtype=float))
        return (points - self.offset) @ self.matrix.T

    def to_dict(self) -> dict:
        return {"method": self.method, "offset_uT": [float(v) for v in self.offset],
                "soft_iron": [[float(v) for v in row] for row in self.matrix]}

    @classmethod
    def from_dict(cls, data: dict) -> Calibration:
        if "offset_uT" not in data:
            raise ValueError("compass calibration: no 'offset_uT' (run pdr calibrate compass)")
        offset = np.asarray(data["offset_uT"], dtype=float)
        matrix = np.asarray(data.get("soft_iron", np.eye(len(offset))), dtype=float)  # hard iron only
        if offset.ndim != 1 or matrix.shape != (len(offset), len(offset)) or len(offset) not in (2, 3):
            raise ValueError("compass calibration: 'offset_uT' must have 2 or 3 numbers and 'soft_iron' "
                             "the matching square matrix")
        if not (np.all(np.isfinite(offset)) and np.all(np.isfinite(matrix))):
            raise ValueError("compass calibration: values must be finite")
        return cls(offset, matrix, str(data.get("method", "profile")))


def heading_of(points_2d) -> np.ndarray:
    """Magnetic heading [deg, cw from north] of 2-D horizontal components ``(h_fwd, h_left)``."""
    p = np.atleast_2d(np.asarray(points_2d, dtype=float))
    return wrap_degrees(np.rad2deg(np.arctan2(p[:, 1], p[:, 0])))


def _check(points, dims, minimum):
    p = np.atleast_2d(np.asarray(points, dtype=float))
    if p.shape[1] != dims:
        raise CalibrationError(f"expected points with {dims} components, got {p.shape[1]}")
    if np.isfinite(p).all():  # rows in C order, as the row filter would give them (the sums' order)
        p = np.ascontiguousarray(p)
    else:
        p = p[np.all(np.isfinite(p), axis=1)]
    if len(p) < minimum:
        raise CalibrationError(f"need at least {minimum} finite points, got {len(p)}")
    return p


def _percentiles(points):
    p = _check(points, 2, 10)
    low, high = np.percentile(p, 5, axis=0), np.percentile(p, 95, axis=0)
    span = high - low
    if np.any(span <= 0):
        raise CalibrationError("the points do not vary on both axes: not a turn")
    scale = np.maximum(1.0, span[::-1] / span)  # Xsf = max(1, ΔHy/ΔHx), Ysf = max(1, ΔHx/ΔHy)
    return low, high, span, scale


class PrintedPercentile:
    """Ch. 4.3 as printed: ``H̄ = sf·H + off``, ``off = 0.8·[(H95 − H05)/2 − H05]·sf`` (2-D)."""

    name = "printed"

    def fit(self, points) -> Calibration:
        low, _, span, scale = _percentiles(points)
        off = 0.8 * (span / 2.0 - low) * scale
        return Calibration(-off / scale, np.diag(scale), self.name)  # sf·H + off = sf·(H − (−off/sf))


class CorrectedPercentile:
    """Ch. 4.3 corrected: ``off = [(H95 − H05)/2 − H95]·sf`` centres the circle; no 0.8 (2-D)."""

    name = "percentile"

    def fit(self, points) -> Calibration:
        _, high, span, scale = _percentiles(points)
        off = (span / 2.0 - high) * scale
        return Calibration(-off / scale, np.diag(scale), self.name)


def _spd_sqrt(matrix):
    values, vectors = np.linalg.eigh(matrix)
    if np.any(values <= 0):
        raise CalibrationError("the fitted conic is not an ellipse: the points do not go round")
    return (vectors * np.sqrt(values)) @ vectors.T, values


#: Rows per block when a fit builds its design matrix (bounds its memory to a few MB at any length).
_BLOCK_ROWS = 65_536
#: Above this condition number of the normal equations a fit falls back to SVD least squares.
_NORMAL_CONDITION = 1e6
#: Fits of up to this many points are made on whole arrays by SVD least squares, as they always were
#: (every recording in data/ is below it, so their calibrations keep their floats); larger ones by
#: blocks (a day at 20 Hz is 1.7 M points: 70 MB as one ellipse design matrix, 0.3 s an SVD).
_WHOLE_ROWS = 4 * _BLOCK_ROWS


def _blocks(n: int):
    return (slice(first, first + _BLOCK_ROWS) for first in range(0, n, _BLOCK_ROWS))


def _kept_blocks(points, keep):
    """The points block by block, only the rows ``keep`` marks (all when None)."""
    for rows in _blocks(len(points)):
        yield points[rows] if keep is None else points[rows][keep[rows]]


def _least_squares(points, keep, mean, scale, design_of, target_of) -> np.ndarray:
    """``x`` minimising ``|design_of(p) x − target_of(p)|`` for the normalised points
    ``p = (points − mean) / scale``: SVD least squares on the whole design for up to
    :data:`_WHOLE_ROWS` points, else the normal equations summed block by block.

    A walk's points are centred and scaled first, so the normal equations are well conditioned and
    agree with SVD least squares to ~1e-14 relative; when they are not (points nearly on a line),
    the SVD solution of the whole design is taken instead."""
    if keep is None and len(points) <= _WHOLE_ROWS:
        p = (points - mean) / scale
        solution, *_ = np.linalg.lstsq(design_of(p), target_of(p), rcond=None)
        return solution
    normal = target = None
    for block in _kept_blocks(points, keep):
        block = (block - mean) / scale
        design, b = design_of(block), target_of(block)
        normal = design.T @ design if normal is None else normal + design.T @ design
        target = design.T @ b if target is None else target + design.T @ b
    if np.isfinite(normal).all() and np.linalg.cond(normal) < _NORMAL_CONDITION:
        return np.linalg.solve(normal, target)
    p = ((points if keep is None else points[keep]) - mean) / scale
    solution, *_ = np.linalg.lstsq(design_of(p), target_of(p), rcond=None)
    return solution


def _circle_design(p):
    return np.column_stack((2 * p, np.ones(len(p))))


def _ellipse_design(p):
    x, y = p.T
    return np.column_stack((x * x, x * y, y * y, x, y))


def _ellipsoid_design(p):
    x, y, z = p.T
    return np.column_stack((x * x, y * y, z * z, 2 * x * y, 2 * x * z, 2 * y * z, 2 * x, 2 * y, 2 * z))


def _squared_norm(p):
    # Column by column: the same floats as np.sum(p ** 2, axis=1), without a reduction per row.
    return sum(p[:, j] ** 2 for j in range(p.shape[1]))


def _ones(p):
    return np.ones(len(p))


def _quadric(points, full: bool, keep=None) -> Calibration:
    """Least-squares ellipse/ellipsoid (``full``) or circle/sphere through the points (those ``keep``
    marks, when given: the fit never copies the points, however many)."""
    d = points.shape[1]
    if keep is not None and len(points) <= _WHOLE_ROWS:
        points, keep = points[keep], None
    # Centred and scaled (the fitted conic then never passes through the origin).
    if keep is None and len(points) <= _WHOLE_ROWS:
        mean = points.mean(axis=0)
        scale = np.sqrt(np.mean(_squared_norm(points - mean)))
    else:  # sums by blocks, no copy of the points
        count = len(points) if keep is None else int(np.count_nonzero(keep))
        mean = sum(block.sum(axis=0) for block in _kept_blocks(points, keep)) / count
        squares = sum(_squared_norm(block - mean).sum() for block in _kept_blocks(points, keep))
        scale = np.sqrt(squares / count)
    if not scale > 0:
        raise CalibrationError("all points are the same: not a turn")
    if not full:  # |p|² = 2 c·p + k
        solution = _least_squares(points, keep, mean, scale, _circle_design, _squared_norm)
        centre = solution[:d]
        radius2 = solution[d] + centre @ centre
        if radius2 <= 0:
            raise CalibrationError("circle fit failed")
        return Calibration(mean + centre * scale, np.eye(d), "circle" if d == 2 else "sphere")
    if d == 2:
        coef = _least_squares(points, keep, mean, scale, _ellipse_design, _ones)
        M = np.array([[coef[0], coef[1] / 2], [coef[1] / 2, coef[2]]])
        linear = coef[3:5]
    else:
        coef = _least_squares(points, keep, mean, scale, _ellipsoid_design, _ones)
        M = np.array([[coef[0], coef[3], coef[4]], [coef[3], coef[1], coef[5]], [coef[4], coef[5], coef[2]]])
        linear = 2 * coef[6:9]
    try:
        centre = -0.5 * np.linalg.solve(M, linear)
    except np.linalg.LinAlgError:
        raise CalibrationError("the fitted conic is degenerate: the points do not go round") from None
    k = 1.0 + centre @ M @ centre  # (p − c)ᵀ M (p − c) = k
    shape = M / k
    root, values = _spd_sqrt(shape)
    # Scale to the mean radius (geometric mean of the semi-axes), so |corrected| stays in µT.
    matrix = root * np.prod(values) ** (-1.0 / (2 * d))
    return Calibration(mean + centre * scale, matrix, "ellipse" if d == 2 else "ellipsoid")


class _QuadricFit:
    """A least-squares conic/quadric fit of ``dims``-D points (``full``: soft iron too)."""

    name: str
    dims: int
    min_points: int
    full: bool

    def fit(self, points) -> Calibration:
        return _quadric(_check(points, self.dims, self.min_points), full=self.full)

    def fit_kept(self, points, keep) -> Calibration:
        """:meth:`fit` of ``points[keep]`` (finite points) without copying them."""
        return _quadric(points, self.full, keep)


class CircleFit(_QuadricFit):
    """Least-squares circle (hard iron only) through 2-D points."""

    name, dims, min_points, full = "circle", 2, 3, False


class EllipseFit(_QuadricFit):
    """Least-squares ellipse (hard and soft iron) through 2-D points."""

    name, dims, min_points, full = "ellipse", 2, 5, True


class SphereFit(_QuadricFit):
    """Least-squares sphere (hard iron only) through 3-D points."""

    name, dims, min_points, full = "sphere", 3, 4, False


class EllipsoidFit(_QuadricFit):
    """Least-squares ellipsoid (hard and soft iron) through 3-D points."""

    name, dims, min_points, full = "ellipsoid", 3, 9, True


METHODS = {cls.name: cls for cls in (PrintedPercentile, CorrectedPercentile, CircleFit, EllipseFit,
                                     SphereFit, EllipsoidFit)}


def coverage_deg(points_2d, centre=None) -> float:
    """How much of a full turn [deg] the 2-D points go round ``centre`` (default: their mean):
    360 minus the largest empty gap between their angles."""
    p = np.atleast_2d(np.asarray(points_2d, dtype=float))
    c = p.mean(axis=0) if centre is None else np.asarray(centre)
    angles = np.empty(len(p))
    for rows in _blocks(len(p)):  # block by block, sorted in place: one day-sized array, not five
        angles[rows] = np.rad2deg(np.arctan2(p[rows, 1] - c[1], p[rows, 0] - c[0]))
    angles.sort()
    if len(angles) < 2:
        return 0.0
    widest = max(float(np.diff(angles[rows.start:rows.stop + 1]).max()) for rows in _blocks(len(angles) - 1))
    return float(360.0 - max(widest, angles[0] + 360.0 - angles[-1]))


#: :func:`dwelt_coverage` bins the field's azimuth into sectors this wide [deg] and counts a sector
#: when the walk dwells in it for at least this long [s] (a stride or more: a turn's transit, a
#: second for 180°, is not a direction the walk samples, D-4.11).
SECTOR_DEG = 30.0
DWELL_S = 1.0


def dwelt_coverage(points_2d, rate_hz: float, sector_deg: float = SECTOR_DEG,
                   dwell_s: float = DWELL_S) -> tuple[int, float]:
    """``(sectors, largest_empty_arc_deg)``: how many ``sector_deg`` sectors of the 2-D points'
    azimuth round (0, 0) hold at least ``dwell_s`` of samples at ``rate_hz``, and the widest arc
    [deg] between such sectors (360 when none is held). A walk there and back dwells in two opposite
    directions only and leaves two empty arcs of 120-180°; a circle or ellipse through two opposite
    arcs is not determined by them."""
    p = np.atleast_2d(np.asarray(points_2d, dtype=float))
    p = p[np.all(np.isfinite(p), axis=1)]
    n_sectors = int(round(360.0 / sector_deg))
    index = np.floor(heading_of(p) / sector_deg).astype(int) % n_sectors
    held = np.flatnonzero(np.bincount(index, minlength=n_sectors) >= dwell_s * rate_hz)
    if len(held) == 0:
        return 0, 360.0
    starts = held * sector_deg
    gaps = np.diff(np.r_[starts, starts[0] + 360.0]) - sector_deg
    return int(len(held)), float(gaps.max())


#: A 2-D calibration needs the levelled field to go at least this far round (0, 0) [deg].
MIN_TURN_DEG = 150.0


def fit_robust(points, method: str = "auto", rounds: int = 3, cut: float = 3.0) -> Calibration:
    """Fit ``method`` and refit without the points whose corrected radius is off by more than
    ``cut`` robust standard deviations (local magnetic disturbances); ``auto`` picks the ellipse
    when the points go most of the way round (≥ 300° of a 2-D turn) and the circle otherwise; a 2-D
    turn of less than :data:`MIN_TURN_DEG` round (0, 0) is refused whatever the method (the fit would
    be a guess)."""
    p = _check(points, np.atleast_2d(np.asarray(points)).shape[1], 10)
    if p.shape[1] == 2:
        # How far the sensor turned, judged round (0, 0) — a circle fitted to a short arc can put
        # its centre anywhere, and round that centre even a straight walk would seem to go round.
        # Every 2-D method, not only auto: each fits a guess to a constant field or a short arc.
        turned = coverage_deg(p, (0.0, 0.0))
        if turned < MIN_TURN_DEG:
            raise CalibrationError(f"the points go only {turned:.0f}° round: need at least {MIN_TURN_DEG:g}°")
    if method == "auto":
        if p.shape[1] == 3:
            method = "ellipsoid"
        else:
            first = CircleFit().fit(p)
            method = "ellipse" if coverage_deg(p, first.offset) >= 300.0 and turned >= 300.0 else "circle"
    fitter = METHODS[method]()
    keep = np.ones(len(p), dtype=bool)
    calibration = fitter.fit(p)
    for _ in range(rounds):
        if len(p) <= _WHOLE_ROWS:
            radius = np.linalg.norm(calibration.apply(p), axis=1)
        else:  # block by block: no day-sized temporaries
            radius = np.empty(len(p))
            for rows in _blocks(len(p)):
                radius[rows] = np.linalg.norm(calibration.apply(p[rows]), axis=1)
        # In place on copies the medians may reorder: one day-sized temporary at a time.
        median = np.median(radius[keep], overwrite_input=True)
        deviation = radius[keep]
        deviation -= median
        spread = 1.4826 * np.median(np.abs(deviation, out=deviation), overwrite_input=True)
        del deviation
        np.abs(np.subtract(radius, median, out=radius), out=radius)  # |radius − median|
        new_keep = radius <= cut * max(spread, 1e-9 * median)
        if new_keep.sum() < max(10, len(p) // 2) or np.array_equal(new_keep, keep):
            break
        keep = new_keep
        del radius
        calibration = fitter.fit_kept(p, keep) if hasattr(fitter, "fit_kept") else fitter.fit(p[keep])
    return calibration


def distort(points, offset, matrix) -> np.ndarray:
    """The inverse of a calibration: what a sensor with iron ``(offset, matrix)`` reads for ``points``
    (``m_read = matrix @ m + offset``) — for synthetic tests of the fits."""
    return np.atleast_2d(np.asarray(points, dtype=float)) @ np.asarray(matrix).T + np.asarray(offset)


#: A walk of more points than this is self-calibrated from every k-th point, the fewest k leaving at
#: most :data:`SUBSAMPLE_POINTS` (a day at 20 Hz: every 27th of 1.7 M). Every recording of ``data/``
#: is smaller and is fitted whole, its floats unchanged (docs/deviations/ch6.md D-6.19 measures the difference
#: on the 24 h day of ``benchmarks/bench_cli.py``: 0.0022° of heading at most).
SUBSAMPLE_ABOVE = _WHOLE_ROWS
SUBSAMPLE_POINTS = _BLOCK_ROWS


def subsample_stride(n: int) -> int:
    """Every how many points :func:`self_calibration` fits a walk of ``n`` samples (1: all)."""
    return 1 if n <= SUBSAMPLE_ABOVE else -(-n // SUBSAMPLE_POINTS)


def walk_points(recording, gravity_window_s: float = 1.0, stride: int = 1) -> np.ndarray:
    """The horizontal field ``(h_fwd, h_left)`` (N, 2) of each sample of a recording with
    ``ax..az, mx..mz``, levelled with gravity averaged over ``gravity_window_s`` (the magnetometer
    sources' own tilt compensation), for fitting a 2-D calibration.

    ``stride`` k > 1: the points of samples 0, k, 2k, … only (each still levelled with the gravity of
    the ``gravity_window_s`` before it, summed from the samples themselves)."""
    samples = recording.samples
    acc = [samples[c].to_numpy(float) for c in ("ax", "ay", "az")]
    mag = [samples[c].to_numpy(float) for c in ("mx", "my", "mz")]
    n_window = samples_for(gravity_window_s, recording.rate_hz)
    if stride > 1:
        return _strided_walk_points(acc, mag, n_window, int(stride))
    gravity = MovingSum(n_window, width=3)
    points = np.empty((len(samples), 2))
    # Block by block (any chunking gives MovingSum's same bits): temporaries of a block, not of a day.
    for first in range(0, len(samples), _BLOCK_ROWS):
        rows = slice(first, first + _BLOCK_ROWS)
        up, _ = gravity.update(np.column_stack([c[rows] for c in acc]))
        points[rows] = horizontal_components(np.column_stack([c[rows] for c in mag]), up)
    return points


def _strided_walk_points(acc, mag, n_window: int, stride: int) -> np.ndarray:
    """:func:`walk_points` at every ``stride``-th sample: the gravity of each is the sum of the
    ``n_window`` accelerations ending at it (fewer at the start), gathered block by block."""
    n = len(acc[0])
    chosen = np.arange(0, n, stride)
    points = np.empty((len(chosen), 2))
    back = np.arange(n_window)
    for first in range(0, len(chosen), _BLOCK_ROWS // 4):
        rows = chosen[first:first + _BLOCK_ROWS // 4]
        window = rows[:, None] - back  # the window's rows, newest first; negative: before the start
        valid = window >= 0
        np.maximum(window, 0, out=window)
        up = np.column_stack([np.where(valid, c[window], 0.0).sum(axis=1) for c in acc])
        points[first:first + len(rows)] = horizontal_components(np.column_stack([c[rows] for c in mag]), up)
    return points


def self_calibration(recording, method: str = "auto") -> Calibration:
    """Hard/soft iron from the walk itself: a robust 2-D fit (:func:`fit_robust`) of its levelled
    field. A walk must go at least 150° round (a corridor there and back does, a straight line
    does not); otherwise :class:`CalibrationError`. A walk longer than :data:`SUBSAMPLE_ABOVE`
    samples is fitted on an evenly spaced subset of them (:func:`subsample_stride`)."""
    return fit_robust(walk_points(recording, stride=subsample_stride(len(recording.samples))), method)
