"""Heading for the tracker (thesis ch. 4.1, 4.4 and 6.2): where the walker faces, per sample — the
heading sources and their registry (:data:`SOURCES`, ``pdr track --heading NAME``).

Units and conventions (:mod:`pdr_lib.conventions`): heading in degrees clockwise from north in
[0, 360); body frame x forward, y left, z up; magnetic field in µT; specific force in m/s².
Declination is east-positive: ``true = magnetic + declination`` (ch. 4.4).

Smoothing is a *circular* moving average (:class:`pdr_lib.heading.circular.CircularMean`) — the
mean of the unit vectors (sin h, cos h) over the last ``window_s`` seconds, turned back into an
angle — so 359° and 1° average to 0°, with no special case; :mod:`pdr_lib.track.thesis_port` keeps
the appendix's ±180° test for the faithful port.

A heading source is anything with ``reset()`` and ``update(chunk) -> headings``, where ``chunk``
maps column names (``t``, ``ax``…, ``mx``…, ``heading``) to equal-length arrays and the result is
the true heading [deg] of each sample. Sources are streaming (bounded state) so the tracker can
run live; ``source.update(whole_recording_columns)`` is the batch form and gives the same values.

Sources (one class each, streaming but one):

* :class:`CompassHeading` — a compass's own ``heading`` column, smoothed (4.1), declination added;
* :class:`MagnetometerHeading` — ``mx, my, mz`` tilt-compensated with gravity from the
  accelerometer (4.2, :mod:`pdr_lib.heading.tilt`), optionally hard/soft-iron calibrated (4.3,
  :mod:`pdr_lib.heading.magcal`);
* :class:`~pdr_lib.heading.fusion.FusedHeading` and
  :class:`~pdr_lib.heading.fusion.SmoothedFusedHeading` — gyroscope + magnetometer, causal and
  smoothed over a finished recording (:mod:`pdr_lib.heading.fusion`);
* :class:`GyroHeading` — the gyroscope alone, relative to the start (when the magnetometer is dead).

Reference: NOAA NCEI / IAGA IGRF for declination (:mod:`pdr_lib.heading.geomag`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Protocol

import numpy as np

from pdr_lib.conventions import wrap_degrees
from pdr_lib.heading.circular import CircularMean
from pdr_lib.heading.fusion import FusedHeading, SmoothedFusedHeading
from pdr_lib.heading.magcal import Calibration
from pdr_lib.heading.tilt import chunk_columns, dip_deg, horizontal_components
from pdr_lib.signal.filters import MovingSum, samples_for

#: The thesis's smoothing window: 8 samples at 20 Hz (appendix P2), as a duration.
THESIS_WINDOW_S = 0.40


class HeadingSource(Protocol):
    """Maps chunks of samples to the true heading [deg, cw from north] of each sample."""

    def reset(self) -> None: ...

    def update(self, chunk: Mapping[str, np.ndarray]) -> np.ndarray: ...


def apply_declination(magnetic_deg, declination_deg: float = 0.0) -> np.ndarray:
    """True heading from magnetic heading, declination east-positive (ch. 4.4)."""
    return wrap_degrees(np.asarray(magnetic_deg, dtype=float) + declination_deg)


def _calibrated_heading(mag, up, calibration: Calibration | None) -> np.ndarray:
    """Magnetic heading [deg] of the forward axis; a 3-D calibration acts on the body-frame field,
    a 2-D one on the horizontal components (the thesis's order: 4.2 then 4.3)."""
    if calibration is not None and calibration.dims == 3:
        mag = calibration.apply(mag)
    horizontal = horizontal_components(mag, up)
    if calibration is not None and calibration.dims == 2:
        horizontal = calibration.apply(horizontal)
    return wrap_degrees(np.rad2deg(np.arctan2(horizontal[:, 1], horizontal[:, 0])))


class CompassHeading:
    """The compass's ``heading`` column, circular-averaged over ``window_s``, declination added."""

    name = "compass"

    def __init__(self, rate_hz: float, window_s: float = THESIS_WINDOW_S, declination_deg: float = 0.0):
        self.declination_deg = float(declination_deg)
        self._mean = CircularMean(samples_for(window_s, rate_hz))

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
        acc = chunk_columns(chunk, ("ax", "ay", "az"))
        mag = chunk_columns(chunk, ("mx", "my", "mz"))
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
        gravity, _ = self._gravity.update(chunk_columns(chunk, ("ax", "ay", "az")))
        up = gravity / np.sqrt(np.einsum("ij,ij->i", gravity, gravity))[:, None]
        gyr = chunk_columns(chunk, ("gx", "gy", "gz"))
        rate = -np.einsum("ij,ij->i", gyr, up)  # clockwise seen from above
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
