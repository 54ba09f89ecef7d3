"""Heading for the tracker (thesis ch. 4.1, 4.4 and 6.2): where the walker faces, per sample.

Units and conventions (:mod:`pdr_lib.conventions`): heading in degrees clockwise from north in
[0, 360); body frame x forward, y left, z up; magnetic field in µT; specific force in m/s².
Declination is east-positive: ``true = magnetic + declination`` (ch. 4.4).

Smoothing is a *circular* moving average — the mean of the unit vectors (sin h, cos h) over the
last ``window_s`` seconds, turned back into an angle — so 359° and 1° average to 0°, with no
special case. The thesis's appendix P3 instead unwraps each value against the window's first by a
±180° test; :mod:`pdr_lib.track.thesis_port` keeps that for the faithful port.

A heading source is anything with ``reset()`` and ``update(chunk) -> headings``, where ``chunk``
maps column names (``t``, ``ax``…, ``mx``…, ``heading``) to equal-length arrays and the result is
the true heading [deg] of each sample. Sources are streaming (bounded state) so the tracker can
run live; ``source.update(whole_recording_columns)`` is the batch form and gives the same values.

Sources (one class each, streaming but one; :data:`SOURCES` names them for ``pdr track --heading``):

* :class:`CompassHeading` — a compass's own ``heading`` column, smoothed (4.1), declination added;
* :class:`MagnetometerHeading` — ``mx, my, mz`` tilt-compensated with gravity from the
  accelerometer (4.2), optionally hard/soft-iron calibrated (4.3, :mod:`pdr_lib.heading.magcal`);
* :class:`FusedHeading` — the gyroscope's rate about the vertical carries the turns, the calibrated
  magnetometer the long term, in the Kalman filter of ch. 3.2 (:mod:`pdr_lib.signal.kalman`), with blocks
  whose field magnitude or dip strays from the walk's own (the median of its blocks) down-weighted,
  and a re-alignment when a clean, steady magnetometer has been gated out for 4 s (D-4.9);
* :class:`SmoothedFusedHeading` — the same filter forward and a Rauch–Tung–Striebel pass backward
  over a finished recording (batch only: the one source that is not streaming);
* :class:`GyroHeading` — the gyroscope alone, relative to the start (when the magnetometer is dead).

Tilt compensation (4.2), three equal forms, pinned by ``tests/test_heading.py``:
:func:`tilt_printed` is the thesis's weights ``w = ā/|ā|``, ``Hz = w·m̄``, ``Hy = wy·Z̄ − wz·Ȳ``,
``Hx = X̄ − wx·Hz`` exactly; :func:`heading_from_magnetometer` the vector form (east = m × up);
:func:`heading_from_pitch_roll` the rotation form (pitch and roll from the accelerometer, then the
field levelled). With ``ā`` the specific force (up, as every accelerometer reads it) the printed
azimuth ``atan2(Hy, Hx)`` is the heading mirrored (−h): the printed weights are exact at any tilt,
the printed azimuth's sign is not; ``atan2(−Hy, Hx)`` is the heading (docs/deviations/ch4.md D-4.2).

References: M. J. Caruso, "Applications of magnetic sensors for low cost compass systems",
IEEE PLANS 2000 (tilt compensation); NOAA NCEI / IAGA IGRF for declination; H. E. Rauch, F. Tung and
C. T. Striebel, "Maximum likelihood estimates of linear dynamic systems", AIAA Journal 3(8), 1965
(the fixed-interval smoother).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Protocol

import numpy as np

from pdr_lib.conventions import wrap_degrees
from pdr_lib.heading.magcal import Calibration
from pdr_lib.signal.filters import MovingSum, samples_for

#: The thesis's smoothing window: 8 samples at 20 Hz (appendix P2), as a duration.
THESIS_WINDOW_S = 0.40


class HeadingSource(Protocol):
    """Maps chunks of samples to the true heading [deg, cw from north] of each sample."""

    def reset(self) -> None: ...

    def update(self, chunk: Mapping[str, np.ndarray]) -> np.ndarray: ...


class _CircularMean:
    """Streaming circular moving average of angles in degrees over ``n`` samples."""

    def __init__(self, n: int):
        self._sum = MovingSum(n, width=2)

    def reset(self) -> None:
        self._sum.reset()

    def update(self, heading_deg) -> np.ndarray:
        radians = np.deg2rad(np.asarray(heading_deg, dtype=float))
        total, _ = self._sum.update(np.column_stack((np.sin(radians), np.cos(radians))))
        return wrap_degrees(np.rad2deg(np.arctan2(total[:, 0], total[:, 1])))


def circular_moving_average(heading_deg, n: int) -> np.ndarray:
    """Batch circular moving average over the last ``n`` samples (fewer at the start)."""
    return _CircularMean(n).update(heading_deg)


def apply_declination(magnetic_deg, declination_deg: float = 0.0) -> np.ndarray:
    """True heading from magnetic heading, declination east-positive (ch. 4.4)."""
    return wrap_degrees(np.asarray(magnetic_deg, dtype=float) + declination_deg)


def heading_from_magnetometer(mag, gravity) -> np.ndarray:
    """Tilt-compensated magnetic heading [deg] of the body's forward (x) axis.

    ``mag`` (N, 3) µT and ``gravity`` (N, 3) — the accelerometer's specific force averaged enough to
    leave only gravity, pointing up — both in the body frame. Horizontal east is ``m × up`` and north
    ``up × east``; the heading is the angle of the forward axis between them.
    """
    mag = np.atleast_2d(np.asarray(mag, dtype=float))
    up = np.atleast_2d(np.asarray(gravity, dtype=float))
    up = up / np.linalg.norm(up, axis=1, keepdims=True)
    east = np.cross(mag, up)
    north = np.cross(up, east)
    return wrap_degrees(np.rad2deg(np.arctan2(east[:, 0], north[:, 0])))


def thesis_angle_average(heading_deg, n: int) -> np.ndarray:
    """The appendix's moving average of angles (P3, faithful): each value in the last ``n`` is
    shifted by ±360° when it is over 180° from the window's first, then the plain mean is taken.

    It agrees with the circular mean while the window spans < 180°; when the values straddle the
    window's first ±180° (e.g. 0°, 170°, 350° — a fast turn or noise around south) they differ."""
    h = np.asarray(heading_deg, dtype=float)
    out = np.empty(len(h))
    for k in range(len(h)):
        window = h[max(0, k - n + 1):k + 1]
        first = window[0]
        shifted = window - 360.0 * (window - first > 180) + 360.0 * (window - first < -180)
        out[k] = shifted.mean()
    return wrap_degrees(out)


def tilt_printed(mag_mean, acc_mean):
    """Ch. 4.2 exactly as printed: weights ``w = ā/|ā|``, ``Hz = wx·X̄ + wy·Ȳ + wz·Z̄``,
    ``Hy = wy·Z̄ − wz·Ȳ``, ``Hx = X̄ − wx·Hz``. Returns (Hx, Hy, Hz), arrays of µT."""
    m = np.atleast_2d(np.asarray(mag_mean, dtype=float))
    a = np.atleast_2d(np.asarray(acc_mean, dtype=float))
    w = a / np.linalg.norm(a, axis=1, keepdims=True)
    hz = np.sum(w * m, axis=1)
    hy = w[:, 1] * m[:, 2] - w[:, 2] * m[:, 1]
    hx = m[:, 0] - w[:, 0] * hz
    return hx, hy, hz


def azimuth_printed(hx, hy) -> np.ndarray:
    """Ch. 4.3's azimuth ``atan2(Hy, Hx)`` in degrees [0, 360) — with ā pointing up, this is −heading."""
    return wrap_degrees(np.rad2deg(np.arctan2(hy, hx)))


def heading_from_pitch_roll(mag, acc) -> np.ndarray:
    """Rotation form of tilt compensation: pitch θ and roll φ from the accelerometer (FLU, specific
    force up), the field levelled by them, heading = atan2(left, forward) of the level field [deg]."""
    m = np.atleast_2d(np.asarray(mag, dtype=float))
    a = np.atleast_2d(np.asarray(acc, dtype=float))
    pitch = np.arctan2(a[:, 0], np.hypot(a[:, 1], a[:, 2]))  # nose up positive
    roll = np.arctan2(a[:, 1], a[:, 2])  # right side down positive
    left = np.cos(roll) * m[:, 1] - np.sin(roll) * m[:, 2]
    up_r = np.sin(roll) * m[:, 1] + np.cos(roll) * m[:, 2]
    forward = np.cos(pitch) * m[:, 0] - np.sin(pitch) * up_r
    return wrap_degrees(np.rad2deg(np.arctan2(left, forward)))


def horizontal_components(mag, up) -> np.ndarray:
    """(N, 2) horizontal field along the body's forward axis and 90° to its left, ``(Hx, −Hy)`` of
    4.2 with ``w`` = up; the magnetic heading is ``atan2(left, forward)`` (:func:`magcal.heading_of`)."""
    hx, hy, _ = tilt_printed(mag, up)
    return np.column_stack((hx, -hy))


def dip_deg(mag, up) -> np.ndarray:
    """Inclination of the measured field below the horizontal [deg], from the body-frame up vector."""
    m = np.atleast_2d(np.asarray(mag, dtype=float))
    u = np.atleast_2d(np.asarray(up, dtype=float))
    u = u / np.linalg.norm(u, axis=1, keepdims=True)
    return np.rad2deg(np.arcsin(np.clip(-np.sum(m * u, axis=1) / np.linalg.norm(m, axis=1), -1, 1)))


def _calibrated_heading(mag, up, calibration: Calibration | None) -> np.ndarray:
    """Magnetic heading [deg] of the forward axis; a 3-D calibration acts on the body-frame field,
    a 2-D one on the horizontal components (the thesis's order: 4.2 then 4.3)."""
    if calibration is not None and calibration.dims == 3:
        mag = calibration.apply(mag)
    horizontal = horizontal_components(mag, up)
    if calibration is not None and calibration.dims == 2:
        horizontal = calibration.apply(horizontal)
    return wrap_degrees(np.rad2deg(np.arctan2(horizontal[:, 1], horizontal[:, 0])))


def _columns(chunk, names):
    return np.column_stack([np.asarray(chunk[name], dtype=float) for name in names])


class CompassHeading:
    """The compass's ``heading`` column, circular-averaged over ``window_s``, declination added."""

    name = "compass"

    def __init__(self, rate_hz: float, window_s: float = THESIS_WINDOW_S, declination_deg: float = 0.0):
        self.declination_deg = float(declination_deg)
        self._mean = _CircularMean(samples_for(window_s, rate_hz))

    def reset(self) -> None:
        self._mean.reset()

    def update(self, chunk: Mapping[str, np.ndarray]) -> np.ndarray:
        return apply_declination(self._mean.update(chunk["heading"]), self.declination_deg)


class MagnetometerHeading:
    """Heading from ``mx, my, mz`` tilt-compensated with gravity from ``ax, ay, az``.

    Gravity is the accelerometer averaged over ``gravity_window_s`` (walking accelerations average
    out over a second or so); a ``calibration`` (:mod:`pdr_lib.heading.magcal`) removes hard/soft iron; the
    heading is then circular-averaged over ``window_s``. With a ``field`` model
    (:class:`pdr_lib.heading.geomag.Field`), samples whose levelled field strays from the model's horizontal
    intensity by more than ``intensity_tolerance`` (a fraction) or whose dip strays by more than
    ``dip_tolerance_deg`` are left out of the average; while a whole window is disturbed the last
    undisturbed heading is held (with no gyroscope, walking on is the best guess).
    """

    name = "magnetometer"

    def __init__(self, rate_hz: float, window_s: float = THESIS_WINDOW_S, gravity_window_s: float = 1.0,
                 declination_deg: float = 0.0, calibration: Calibration | None = None, field=None,
                 intensity_tolerance: float = 0.15, dip_tolerance_deg: float = 6.0):
        self.declination_deg = float(declination_deg)
        self.calibration = calibration
        self.field = field
        self.intensity_tolerance, self.dip_tolerance = float(intensity_tolerance), float(dip_tolerance_deg)
        self._gravity = MovingSum(samples_for(gravity_window_s, rate_hz), width=3)
        self._mean = MovingSum(samples_for(window_s, rate_hz), width=3)
        self.reset()

    def reset(self) -> None:
        self._gravity.reset()
        self._mean.reset()
        self._held = np.nan
        self.samples_disturbed = 0

    def _disturbed(self, mag, gravity) -> np.ndarray:
        if self.field is None:
            return np.zeros(len(mag), dtype=bool)
        if self.calibration is not None and self.calibration.dims == 3:
            mag = self.calibration.apply(mag)
        horizontal = horizontal_components(mag, gravity)
        if self.calibration is not None and self.calibration.dims == 2:
            horizontal = self.calibration.apply(horizontal)
        expected = self.field.intensity_uT * np.cos(np.deg2rad(self.field.inclination_deg))
        off_intensity = np.abs(np.linalg.norm(horizontal, axis=1) / expected - 1.0) > self.intensity_tolerance
        off_dip = np.abs(dip_deg(mag, gravity) - self.field.inclination_deg) > self.dip_tolerance
        return off_intensity | off_dip

    def update(self, chunk: Mapping[str, np.ndarray]) -> np.ndarray:
        acc = _columns(chunk, ("ax", "ay", "az"))
        mag = _columns(chunk, ("mx", "my", "mz"))
        gravity, _ = self._gravity.update(acc)  # a sum points the same way as the mean
        magnetic = np.deg2rad(_calibrated_heading(mag, gravity, self.calibration))
        weight = (~self._disturbed(mag, gravity)).astype(float)
        self.samples_disturbed += int(len(weight) - weight.sum())
        total, _ = self._mean.update(np.column_stack((weight * np.sin(magnetic), weight * np.cos(magnetic),
                                                      weight)))
        heading = np.rad2deg(np.arctan2(total[:, 0], total[:, 1]))
        heading[total[:, 2] < 0.5] = np.nan  # the whole window disturbed: hold the last good heading
        if self._held != self._held and np.isnan(heading[0]):
            heading[0] = np.rad2deg(magnetic[0])  # nothing to hold yet: take the sample as it is
        heading = pd_ffill(np.concatenate(([self._held], heading)))[1:]
        self._held = heading[-1]
        return apply_declination(heading, self.declination_deg)


def pd_ffill(values: np.ndarray) -> np.ndarray:
    """Forward-fill NaNs with the last finite value (the first value must be finite or NaN-led)."""
    index = np.where(np.isnan(values), 0, np.arange(len(values)))
    np.maximum.accumulate(index, out=index)
    return values[index]


class HistogramMedian:
    """Streaming median of values on a fixed grid of bins (``low``..``high`` by ``width``; values
    outside go to the end bins): bounded state, the same answer for any chunking, and each
    :meth:`add` moves the median's bin by a few bins at most (no sort of the history). Plain Python
    lists and ints: one add costs about a microsecond (numpy's scalar indexing would cost ten)."""

    def __init__(self, low: float, high: float, width: float):
        self.low, self.width = float(low), float(width)
        self.counts = [0] * int(round((high - low) / width))
        self.count = 0
        self._bin, self._below = 0, 0  # the median's bin and how many values lie below it

    def add(self, value: float) -> None:
        last = len(self.counts) - 1
        k = min(max(int((value - self.low) // self.width), 0), last) if value == value else 0
        counts = self.counts
        counts[k] += 1
        self.count += 1
        if self.count == 1:
            self._bin, self._below = k, 0
            return
        m, below = self._bin, self._below
        if k < m:
            below += 1
        half = self.count / 2.0
        while below + counts[m] < half:  # the median moved up
            below += counts[m]
            m += 1
        while below >= half:  # or down
            m -= 1
            below -= counts[m]
        self._bin, self._below = m, below

    def median(self) -> float:
        """The centre of the median's bin (to within half a bin)."""
        return self.low + (self._bin + 0.5) * self.width


class HeadingKalman:
    """The two-state filter of :class:`FusedHeading` (heading, gyro bias [rad, rad/s]) written out
    for scalars: the equations of :class:`pdr_lib.signal.kalman.KalmanFilter` with ``F = [[1, −T], [0, 1]]``,
    ``H = [1, 0]``, the angle residual wrapped and the Joseph-form covariance update — the same
    numbers (``tests/test_heading_ch4.py``), without numpy's per-call cost on 2 × 2 matrices."""

    def __init__(self, heading_rad: float, var_heading: float, var_bias: float):
        self.h, self.b = float(heading_rad), 0.0
        self.p00, self.p01, self.p11 = float(var_heading), 0.0, float(var_bias)

    def predict(self, turned_rad: float, T: float, q_heading: float, q_bias: float) -> None:
        """Heading += gyro turn − bias·T; P ← F P Fᵀ + Q."""
        self.h += turned_rad - self.b * T
        p00, p01, p11 = self.p00, self.p01, self.p11
        self.p00 = p00 - 2.0 * T * p01 + T * T * p11 + q_heading
        self.p01 = p01 - T * p11
        self.p11 = p11 + q_bias

    def innovation(self, z: float) -> float:
        return (z - self.h + math.pi) % (2.0 * math.pi) - math.pi

    def update(self, z: float, variance: float) -> None:
        y = self.innovation(z)
        p00, p01, p11 = self.p00, self.p01, self.p11
        S = p00 + variance
        k0, k1 = p00 / S, p01 / S
        self.h += k0 * y
        self.b += k1 * y
        a = 1.0 - k0
        self.p00 = a * a * p00 + variance * k0 * k0
        self.p01 = a * (p01 - k1 * p00) + variance * k0 * k1
        self.p11 = k1 * k1 * p00 - 2.0 * k1 * p01 + p11 + variance * k1 * k1


class FusedHeading:
    """Gyroscope + magnetometer heading: a two-state Kalman filter (heading, gyro bias about the
    vertical) predicted by the gyro and corrected by the magnetometer every ``update_s``.

    Per sample the heading turns by ``−(ω·up)·dt`` (clockwise from above is positive) minus the bias;
    the output is that prediction, so the gyro carries every turn without lag. Every ``update_s``
    the block's circular-mean magnetometer heading (tilt-compensated, calibrated, declination added)
    updates the filter with variance ``σ_mag²·(1 + (ΔF/σ_F)² + (ΔI/σ_I)²)``, where ΔF and ΔI are
    the block's field intensity and dip minus the reference: the local IGRF field when ``field`` is
    given (:class:`pdr_lib.heading.geomag.Field`), else a running mean of the accepted blocks. Blocks with
    ΔF > 3σ_F or ΔI > 3σ_I (steel, lifts) or an innovation beyond ``gate`` σ are skipped — unless
    ``resync_s`` has passed without a magnetometer update, when the next block is taken anyway.

    Blocks are counted from the first sample, so any chunking gives the same headings as the batch.
    Defaults (σ_mag 24°, gyro 0.3°/s, σ_F 8 µT, σ_I 8°) were chosen on ``data/ms-indoor``, the only
    shipped recordings with a gyroscope (docs/deviations/ch4.md D-4.5 gives the grid and its spread).
    """

    name = "fused"

    def __init__(self, rate_hz: float, declination_deg: float = 0.0, calibration: Calibration | None = None,
                 field=None, update_s: float = 0.2, gravity_window_s: float = 1.0,
                 sigma_mag_deg: float = 24.0, gyro_noise_deg_s: float = 0.3, bias_walk_deg_s2: float = 0.01,
                 sigma_intensity_uT: float = 8.0, sigma_dip_deg: float = 8.0, gate: float = 3.0,
                 resync_s: float = 10.0, realign_s: float | None = 4.0, learn_s: float = 10.0):
        self.rate_hz = float(rate_hz)
        self.dt = 1.0 / self.rate_hz
        self.declination_deg = float(declination_deg)
        self.calibration = calibration
        self.field = field
        self.block = samples_for(update_s, rate_hz)
        self.block_s = self.block * self.dt
        self.sigma_mag = np.deg2rad(sigma_mag_deg)
        self.q = np.diag([np.deg2rad(gyro_noise_deg_s) ** 2 * self.block_s,
                          np.deg2rad(bias_walk_deg_s2) ** 2 * self.block_s])
        self.sigma_F, self.sigma_I = float(sigma_intensity_uT), float(sigma_dip_deg)
        self.gate2 = float(gate) ** 2
        self.resync_blocks = max(1, int(round(resync_s / self.block_s)))
        # None: the filter of D-4.5 as it was (no re-alignment, the reference a running mean).
        self.realign_blocks = None if realign_s is None else max(2, int(round(realign_s / self.block_s)))
        self.learn_blocks = max(1, int(round(learn_s / self.block_s)))
        self._gravity = MovingSum(samples_for(gravity_window_s, rate_hz), width=3)
        self.reset()

    def reset(self) -> None:
        self._gravity.reset()
        self._kf = None
        self._pending = np.empty((0, 5))  # rate, sin, cos, intensity, dip of the unfinished block
        field = self.field
        self._reference = None if field is None else (field.intensity_uT, field.inclination_deg)
        self._intensities = HistogramMedian(0.0, 256.0, 0.25)  # every block's field, µT
        self._dips = HistogramMedian(-90.0, 90.0, 0.25)  # and its dip, degrees
        self._disagree = []  # innovations [rad] of the clean blocks gated one after another
        self._skipped = 0
        self.blocks = 0
        self.blocks_disturbed = 0
        self.blocks_gated = 0
        self.realignments = 0

    def _per_sample(self, chunk):
        """Per sample: yaw rate [rad/s], sin and cos of the magnetometer heading, intensity, dip.

        The same arithmetic as :func:`horizontal_components` and :func:`dip_deg`, written out once
        for speed (one normalisation of gravity, no repeated norms)."""
        acc = _columns(chunk, ("ax", "ay", "az"))
        gyr = _columns(chunk, ("gx", "gy", "gz"))
        mag = _columns(chunk, ("mx", "my", "mz"))
        gravity, _ = self._gravity.update(acc)
        up = gravity / np.sqrt(np.einsum("ij,ij->i", gravity, gravity))[:, None]
        rate = -np.einsum("ij,ij->i", gyr, up)  # rad/s, clockwise seen from above
        if self.calibration is not None and self.calibration.dims == 3:
            mag = self.calibration.apply(mag)
        vertical = np.einsum("ij,ij->i", mag, up)  # Hz of 4.2, up positive
        forward = mag[:, 0] - up[:, 0] * vertical  # Hx
        left = up[:, 2] * mag[:, 1] - up[:, 1] * mag[:, 2]  # −Hy
        if self.calibration is not None and self.calibration.dims == 2:
            forward, left = self.calibration.apply(np.column_stack((forward, left))).T
        heading = np.arctan2(left, forward) + math.radians(self.declination_deg)
        intensity = np.sqrt(np.einsum("ij,ij->i", mag, mag))
        dip = np.degrees(np.arcsin(np.clip(-vertical / intensity, -1.0, 1.0)))
        return np.column_stack((rate, np.sin(heading), np.cos(heading), intensity, dip))

    def _reference_field(self, intensity, dip):
        """The field (intensity µT, dip deg) a clean block should have, learned from the walk: the
        median of every block so far (robust to a disturbed start, unlike the first block or a mean
        of accepted ones); the field model (or the first block) until ``learn_s`` of blocks are in."""
        self._intensities.add(intensity)
        self._dips.add(dip)
        if self.realign_blocks is None:  # D-4.5's rule: the model, else a running mean of accepted blocks
            if self._reference is None:
                self._reference = (intensity, dip)
            return self._reference
        if self._intensities.count < self.learn_blocks:
            if self._reference is None:
                self._reference = (intensity, dip)
            return self._reference
        return self._intensities.median(), self._dips.median()

    def _measurement(self, sin_sum, cos_sum, intensity, dip):
        """(heading rad, variance, clean) of one block, or None when the block is disturbed."""
        z = math.atan2(sin_sum, cos_sum)
        reference = self._reference_field(intensity, dip)
        dF = (intensity - reference[0]) / self.sigma_F
        dI = (dip - reference[1]) / self.sigma_I
        disturbed = abs(dF) > 3 or abs(dI) > 3
        if disturbed and self._skipped < self.resync_blocks:
            self.blocks_disturbed += 1
            self._disagree.clear()  # a disturbance breaks a run of clean disagreement
            return None
        if self.realign_blocks is None and self.field is None and not disturbed:
            a = 0.05  # D-4.5's rule: learn the building's field slowly
            F0, I0 = self._reference
            self._reference = ((1 - a) * F0 + a * intensity, (1 - a) * I0 + a * dip)
        return z, self.sigma_mag ** 2 * (1.0 + dF * dF + dI * dI), not disturbed

    def _close_block(self, turned, sin_sum, cos_sum, intensity, dip):
        self._kf.predict(turned * self.dt, self.block_s, self.q[0, 0], self.q[1, 1])
        self.blocks += 1
        self._correct(sin_sum, cos_sum, intensity, dip)

    def _correct(self, sin_sum, cos_sum, intensity, dip):
        """The magnetometer update of one closed block (or the reason it is skipped).

        A clean block (its field as the walk's) that the χ² gate rejects is kept in a run; when
        ``realign_s`` of clean blocks in a row have all been rejected, and they agree with each
        other (the gyroscope carried the heading between them, so a wrong filter sees one steady
        offset), the filter re-aligns: its heading moves by their mean innovation and its variance
        goes back to σ_mag². A disturbance lasts less than that, or changes the field; a filter
        that went wrong (a handled start, a disturbed first reading) can no longer lock itself out."""
        kf = self._kf
        measured = self._measurement(sin_sum, cos_sum, intensity, dip)
        if measured is None:
            self._skipped += 1
            return
        z, variance, clean = measured
        innovation = kf.innovation(z)
        if innovation ** 2 / (kf.p00 + variance) > self.gate2 and self._skipped < self.resync_blocks:
            self.blocks_gated += 1  # χ² gate: KalmanFilter.mahalanobis2 for one angle
            self._skipped += 1
            if self.realign_blocks is not None and clean:
                self._disagree.append(innovation)
                if len(self._disagree) >= self.realign_blocks:
                    self._realign()
            elif not clean:
                self._disagree.clear()
            return
        self._disagree.clear()
        kf.update(z, variance)
        self._skipped = 0

    def _realign(self) -> None:
        """Move the heading by the run's mean innovation when the run agrees (resultant length
        ≥ 0.9, a circular spread of about 26°); else drop its oldest block and keep watching."""
        run = np.asarray(self._disagree)
        s, c = float(np.sin(run).sum()), float(np.cos(run).sum())
        if math.hypot(s, c) < 0.9 * len(run):
            self._disagree.pop(0)
            return
        kf = self._kf
        kf.h += math.atan2(s, c)
        kf.p00, kf.p01 = max(kf.p00, self.sigma_mag ** 2), 0.0
        self.realignments += 1
        self._disagree.clear()
        self._skipped = 0

    def _initial_filter(self, rows) -> HeadingKalman:
        """The filter at the first sample: its magnetometer heading, variance σ_mag², bias ±0.5°/s."""
        h0 = float(np.arctan2(rows[0, 1], rows[0, 2]))
        return HeadingKalman(h0, self.sigma_mag ** 2, np.deg2rad(0.5) ** 2)

    def update(self, chunk: Mapping[str, np.ndarray]) -> np.ndarray:
        rows = self._per_sample(chunk)
        if len(rows) == 0:
            return np.empty(0)
        if self._kf is None:
            self._kf = self._initial_filter(rows)
        already = len(self._pending)  # samples of the open block already output
        rows = np.concatenate((self._pending, rows))
        B = self.block
        n_full = len(rows) // B
        # Running sums along each block (sequential, so every chunking gives the same bits).
        blocks = rows[:n_full * B].reshape(n_full, B, 5)
        running = np.cumsum(blocks, axis=1)
        totals = running[:, -1, :].tolist()
        kf = self._kf
        states = []
        for turned, sin_sum, cos_sum, intensity, dip in totals:
            states.append((kf.h, kf.b))
            self._close_block(turned, sin_sum, cos_sum, intensity / B, dip / B)
        states.append((kf.h, kf.b))
        starts = np.array(states)
        self._pending = rows[n_full * B:]
        count = np.arange(1, B + 1)
        out = (starts[:n_full, :1] + (running[:, :, 0] - starts[:n_full, 1:] * count) * self.dt).ravel()
        if len(self._pending):
            h, bias = starts[n_full]
            tail = h + (np.cumsum(self._pending[:, 0]) - bias * count[:len(self._pending)]) * self.dt
            out = np.concatenate((out, tail))
        return wrap_degrees(np.rad2deg(out[already:]))

    def smoothed(self, chunk: Mapping[str, np.ndarray]) -> np.ndarray:
        """Batch, a whole recording: the same filter run forward, then a Rauch–Tung–Striebel pass
        backward over its blocks, so every heading is estimated from *all* the magnetometer blocks
        (before and after it), the gyroscope still carrying the turns within each block [deg].

        Forward, every block records the state after its prediction (``x⁻``, ``P⁻``) and after its
        magnetometer update, if any (``x⁺``, ``P⁺``); backward, ``x̂_k = x⁺_k + C_k (x̂_{k+1} − x⁻_{k+1})``
        with ``C_k = P⁺_k Fᵀ (P⁻_{k+1})⁻¹`` and ``F = [[1, −T], [0, 1]]`` (the gyro's turn is a known
        input: it cancels in the difference). The start of each block is its smoothed state; the
        samples inside it are integrated from there as in :meth:`update`. Not causal: a live tracker
        uses :meth:`update` (the forward pass alone, which is what this is at the last block).
        """
        self.reset()
        n = len(chunk["t"])
        if n == 0:
            return np.empty(0)
        B, T = self.block, self.block_s
        # The samples in pieces of whole blocks (bit-identical to one piece: the gravity window
        # streams), keeping only each sample's yaw rate and each block's sums: memory stays ~3
        # floats a sample.
        rates, totals, piece = np.empty(n), [], B * 4096
        for start in range(0, n, piece):
            rows = self._per_sample({k: np.asarray(v)[start:start + piece] for k, v in chunk.items()})
            if start == 0:
                self._kf = self._initial_filter(rows)
            rates[start:start + len(rows)] = rows[:, 0]
            whole = len(rows) // B
            totals.append(np.cumsum(rows[:whole * B].reshape(whole, B, 5), axis=1)[:, -1, :])
        totals = np.concatenate(totals)
        kf = self._kf
        n_full = len(totals)
        # filtered[k]: the state at the start of block k (k = 0: the prior, else after block k−1's
        # magnetometer update); predicted[k]: after block k−1's prediction. Rows: h, b, P00, P01, P11.
        filtered = np.empty((n_full + 1, 5))
        predicted = np.empty((n_full + 1, 5))
        filtered[0] = kf.h, kf.b, kf.p00, kf.p01, kf.p11
        for k, (turned, sin_sum, cos_sum, intensity, dip) in enumerate(totals.tolist(), start=1):
            kf.predict(turned * self.dt, T, self.q[0, 0], self.q[1, 1])
            self.blocks += 1
            predicted[k] = kf.h, kf.b, kf.p00, kf.p01, kf.p11
            self._correct(sin_sum, cos_sum, intensity / B, dip / B)
            filtered[k] = kf.h, kf.b, kf.p00, kf.p01, kf.p11
        starts = _rts_means(filtered, predicted, T)
        count = np.arange(1, B + 1)
        turned_so_far = np.cumsum(rates[:n_full * B].reshape(n_full, B), axis=1)
        out = (starts[:n_full, :1] + (turned_so_far - starts[:n_full, 1:] * count) * self.dt).ravel()
        tail = rates[n_full * B:]
        if len(tail):
            h, bias = starts[n_full]
            out = np.concatenate((out, h + (np.cumsum(tail) - bias * count[:len(tail)]) * self.dt))
        return wrap_degrees(np.rad2deg(out))


def _rts_means(filtered: np.ndarray, predicted: np.ndarray, T: float) -> np.ndarray:
    """The Rauch–Tung–Striebel smoothed means (h, b) of a two-state heading filter with
    ``F = [[1, −T], [0, 1]]``, from its filtered and predicted rows (h, b, P00, P01, P11)."""
    smoothed = filtered[:, :2].copy()
    for k in range(len(filtered) - 2, -1, -1):
        a, b, c = filtered[k, 2:]
        d, e, f = predicted[k + 1, 2:]
        # C = P⁺ Fᵀ (P⁻)⁻¹, written out for 2 × 2 matrices.
        m00, m01, m10, m11 = a - b * T, b, b - c * T, c  # P⁺ Fᵀ
        det = d * f - e * e
        c00, c01 = (m00 * f - m01 * e) / det, (m01 * d - m00 * e) / det
        c10, c11 = (m10 * f - m11 * e) / det, (m11 * d - m10 * e) / det
        dh = (smoothed[k + 1, 0] - predicted[k + 1, 0] + math.pi) % (2.0 * math.pi) - math.pi
        db = smoothed[k + 1, 1] - predicted[k + 1, 1]
        smoothed[k, 0] = filtered[k, 0] + c00 * dh + c01 * db
        smoothed[k, 1] = filtered[k, 1] + c10 * dh + c11 * db
    return smoothed


class SmoothedFusedHeading:
    """Gyroscope + magnetometer, smoothed: :class:`FusedHeading`'s filter forward, then backward
    (:meth:`FusedHeading.smoothed`) — for a finished recording, where every sample can use the
    magnetometer blocks after it as well as before. ``pdr track``'s default when the recording has a
    gyroscope (docs/deviations/ch4.md D-4.5, D-4.7): on ``data/ms-indoor`` it halves the causal filter's
    error on each walk's first segment (whose blocks have only the first magnetometer readings to go on).

    A batch source with the common interface: :meth:`fit` takes the whole recording's columns, then
    ``update(chunk)`` returns the next ``len(chunk)`` headings (the tracker feeds chunks) and
    ``reset()`` rewinds. It cannot stream from a live device (the future is not there yet): use
    ``fused`` for that. ``fused_options`` are :class:`FusedHeading`'s (same defaults). Memory: a
    few floats per sample (the headings, each sample's yaw rate) and per block — 63 bytes a sample at
    peak on 3.3 hours at 50 Hz (`tracemalloc`), the filter's per-sample work done in pieces.
    """

    name = "fused-smoothed"

    def __init__(self, rate_hz: float, declination_deg: float = 0.0, **fused_options):
        self.filter = FusedHeading(rate_hz, declination_deg, **fused_options)
        self._headings = None
        self._next = 0

    def fit(self, columns: Mapping[str, np.ndarray]) -> SmoothedFusedHeading:
        self._headings = self.filter.smoothed(columns)
        self._next = 0
        return self

    def reset(self) -> None:
        self._next = 0

    def update(self, chunk: Mapping[str, np.ndarray]) -> np.ndarray:
        if self._headings is None:
            raise ValueError("the fused-smoothed heading is batch only: fit() it on the whole recording "
                             "first (a live stream needs --heading fused)")
        n = len(chunk["t"])
        if self._next + n > len(self._headings):
            raise ValueError(f"the fused-smoothed heading was fitted on {len(self._headings)} samples; "
                             f"asked for samples {self._next}–{self._next + n}")
        out = self._headings[self._next:self._next + n].copy()
        self._next += n
        return out


class GyroHeading:
    """The gyroscope alone: the rate about the sensed vertical (gravity from the accelerometer
    averaged over ``gravity_window_s``), integrated from ``start_deg`` — a heading *relative to the
    start* (the direction faced at the first sample is ``start_deg``), which drifts with the gyro's
    bias (0.5°/s is 30° a minute). The fallback when the magnetometer cannot be used (dead, constant,
    saturated: :func:`pdr_lib.heading.setup.magnetometer_fault`); streaming, any chunking the same."""

    name = "gyro"

    def __init__(self, rate_hz: float, start_deg: float = 0.0, gravity_window_s: float = 1.0):
        self.dt = 1.0 / float(rate_hz)
        self.start_deg = float(start_deg)
        self._gravity = MovingSum(samples_for(gravity_window_s, rate_hz), width=3)
        self.reset()

    def reset(self) -> None:
        self._gravity.reset()
        self._turned = 0.0  # rad, clockwise from above, up to the last sample given

    def update(self, chunk: Mapping[str, np.ndarray]) -> np.ndarray:
        gravity, _ = self._gravity.update(_columns(chunk, ("ax", "ay", "az")))
        up = gravity / np.sqrt(np.einsum("ij,ij->i", gravity, gravity))[:, None]
        rate = -np.einsum("ij,ij->i", _columns(chunk, ("gx", "gy", "gz")), up)  # clockwise seen from above
        turned = self._turned + np.cumsum(rate) * self.dt - rate * self.dt  # the first sample is the start
        if len(rate):
            self._turned = float(turned[-1] + rate[-1] * self.dt)
        return wrap_degrees(self.start_deg + np.rad2deg(turned))


#: The heading sources by name (``pdr track --heading NAME``), and the columns each needs.
SOURCES = {"compass": ("heading",), "fused": ("gx", "gy", "gz", "mx", "my", "mz"),
           "fused-smoothed": ("gx", "gy", "gz", "mx", "my", "mz"), "magnetometer": ("mx", "my", "mz"),
           "gyro": ("ax", "ay", "az", "gx", "gy", "gz")}
#: Sources that need the whole recording at once (``samples`` of :func:`source_for`): not for live input.
BATCH_ONLY = ("fused-smoothed",)
#: The one order of the automatic choice when there is nothing to weigh (a live stream's columns):
#: the device's own heading column, else gyro + magnetometer, else the magnetometer, else the
#: gyroscope alone. :func:`pdr_lib.heading.setup.setup_heading` starts from the same order and lets a
#: finished recording's evidence move a source down (a heading column that disagrees with the
#: gyroscope, a fused heading far from its magnetometer) or up (a calibration that passed its test);
#: docs/deviations/ch4.md D-4.6, D-4.9.
AUTO_ORDER = ("compass", "fused", "magnetometer", "gyro")


def missing_columns(name: str, columns) -> list[str]:
    """The columns heading source ``name`` needs that ``columns`` lacks (ValueError: no such source)."""
    if name not in SOURCES:
        raise ValueError(f"heading source must be one of auto, {', '.join(SOURCES)}; got {name!r}")
    return [c for c in SOURCES[name] if c not in set(columns)]


def check_source_columns(name: str, columns) -> None:
    """ValueError naming the missing columns when source ``name`` cannot run on ``columns``."""
    missing = missing_columns(name, columns)
    if missing:
        if name != "gyro":
            best_source_name(columns)  # "no heading" when the recording has none at all
        raise ValueError(f"--heading {name} needs the column(s) {', '.join(missing)}, "
                         "which the recording lacks")


def best_source_name(columns) -> str:
    """The first source of :data:`AUTO_ORDER` that the columns allow (no evidence weighed: a live
    stream). A finished recording goes through :func:`pdr_lib.heading.setup.setup_heading`."""
    columns = set(columns)
    for name in AUTO_ORDER:
        if name != "gyro" and set(SOURCES[name]) <= columns:
            return name
    raise ValueError("no heading: the recording has neither a 'heading' column nor 'mx, my, mz'")


def source_for(columns, rate_hz: float, declination_deg: float = 0.0, prefer: str = "auto",
               window_s: float = THESIS_WINDOW_S, calibration: Calibration | None = None,
               field=None, samples: Mapping[str, np.ndarray] | None = None,
               start_deg: float = 0.0) -> HeadingSource:
    """The heading source ``prefer`` (a name of :data:`SOURCES`, or ``auto``: :func:`best_source_name`)
    for a recording's columns; a source whose columns are missing is an error, never a fallback.
    A batch-only source (:data:`BATCH_ONLY`) is fitted on ``samples``, the whole recording's columns;
    ``start_deg`` is the gyroscope-only source's heading at the first sample."""
    columns = set(columns)
    name = best_source_name(columns) if prefer == "auto" else prefer  # also: no source at all is an error
    check_source_columns(name, columns)
    if name == "gyro":
        return GyroHeading(rate_hz, start_deg)
    if name == "compass":
        return CompassHeading(rate_hz, window_s, declination_deg)
    if name == "fused":
        return FusedHeading(rate_hz, declination_deg, calibration=calibration, field=field)
    if name == "fused-smoothed":
        if samples is None:
            raise ValueError("--heading fused-smoothed needs the whole recording (it is not for live "
                             "input: use --heading fused)")
        source = SmoothedFusedHeading(rate_hz, declination_deg, calibration=calibration, field=field)
        return source.fit(samples)
    return MagnetometerHeading(rate_hz, window_s, declination_deg=declination_deg, calibration=calibration)
