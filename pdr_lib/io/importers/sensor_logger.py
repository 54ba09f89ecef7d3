"""Sensor Logger exports (Kelvin Choi's app, Android and iOS): a zip or folder of CSV tables.

Source of every convention below: the app's own documentation, ``tszheichoi/awesome-sensor-logger``
(``UNITS.md``, ``COORDINATES.md``, ``CROSSPLATFORM.md``), and three real exports checked against it
(``docs/phone-formats.md``). Layout: ``Metadata.csv`` (a header and one row: ``version``,
``platform`` android/ios, ``device name``, ``appVersion``, since app 1.29 ``standardisation``) and
one table per sensor, values by column name (``x, y, z`` in any order, written ``z, y, x``):

* time: ``time`` [ns since the epoch] and ``seconds_elapsed`` [s since the start]; Metadata
  ``version`` 2 (2021) writes ``time`` only — then ``t`` is ``time`` in s from the first
  accelerometer sample (a unit the sample spacing contradicts is converted, and said);
* ``TotalAcceleration.csv`` (Android only) — specific force with gravity [m/s²]; else
  ``Accelerometer.csv`` (gravity removed, m/s²) + ``Gravity.csv`` [m/s²], added sample by sample
  (gravity interpolated onto the accelerometer's times); else ``AccelerometerUncalibrated.csv``
  (with gravity; in g on iOS unless ``standardisation`` is true, m/s² on Android);
* ``Gyroscope.csv`` [rad/s, the same signs on both platforms], ``Magnetometer.csv`` [µT];
* ``Orientation.csv`` — the app's fused attitude: ``yaw, pitch, roll`` [rad] and a quaternion.

Frames: the phone's axes (x right, y top, z out of the screen) on both platforms. Android reports
the specific force (flat: +9.81 on z); iOS the opposite sign for acceleration and gravity, so iOS
values are negated here — unless ``standardisation`` is true, when the app has already converted
them to Android's signs. Orientation: Android's ``yaw`` is the azimuth of the top edge (y),
clockwise from magnetic north. iOS's is CoreMotion's ``xTrueNorthZVertical`` attitude: the angle of
the phone's *x axis* (right edge) from true north, counter-clockwise; the top edge is 90°
counter-clockwise of it, so ``heading = −yaw − 90°``. With ``standardisation`` the iOS yaw turns
clockwise like Android's but keeps its x-axis reference: ``heading = yaw − 90°``. (Reading iOS yaw
as the top edge's heading, ``−yaw``, put the iPhone export a quarter turn from its own
magnetometer; ``−yaw − 90°`` agrees with it: D-9.3.) iOS's north is true north, Android's magnetic:
the sidecar says which (``heading_north``). ``pitch`` and ``roll`` are kept in degrees as the app
gives them. Units that the magnitudes contradict (yaw in degrees, a field in gauss) are converted
and said (:mod:`pdr_lib.io.importers._common`).
"""

from __future__ import annotations

import numpy as np

from pdr_lib.io.format import RecordingError
from pdr_lib.io.importers._common import (
    Export,
    Streams,
    check_time_axis,
    seconds_from,
    time_unit,
    wrap_heading,
)
from pdr_lib.io.importers._table import column, read_table

NAME = "sensor-logger"
#: Tables holding acceleration, in the order they are preferred.
ACC_TABLES = ("TotalAcceleration.csv", "Accelerometer.csv", "AccelerometerUncalibrated.csv")
#: What to record when an export's acceleration has no gravity (pdr import adds Gravity.csv back).
GRAVITY_HINT = ("record Gravity in Sensor Logger too (pdr import adds it back), or TotalAcceleration "
                "(Android) / AccelerometerUncalibrated")


def looks_like(export: Export, first_text: str | None) -> bool:
    return bool(export.find("Metadata.csv")) and bool(export.find(*ACC_TABLES))


def is_table_header(line: str) -> bool:
    """A Sensor Logger table's header: ``time`` first, then ``seconds_elapsed`` (version 3) or, in
    version 2, the app's own order ``z, y, x`` (a student's ``time,x,y,z`` is a generic CSV)."""
    names = [c.strip().strip('"') for c in line.strip().split(",")]
    return len(names) >= 2 and names[0] == "time" and (names[1] == "seconds_elapsed"
                                                       or names[1:4] == ["z", "y", "x"])


def read(export: Export) -> Streams:
    props = _metadata(export)
    meta_where = export.where(export.find("Metadata.csv"))
    platform = props.get("platform", "").lower()
    if platform not in ("android", "ios"):
        raise RecordingError(meta_where, f"platform must be android or ios, got {props.get('platform')!r}",
                             column="platform")
    standardised = _flag(props.get("standardisation", "false"), meta_where)
    # iOS reports minus the specific force, unless the app standardised it to Android's signs.
    sign = -1.0 if platform == "ios" and not standardised else 1.0
    repairs: list[str] = []
    clock = _Clock(export, repairs)
    sources: dict = {}
    total = export.find("TotalAcceleration.csv")
    user, gravity = export.find("Accelerometer.csv"), export.find("Gravity.csv")
    raw = export.find("AccelerometerUncalibrated.csv")
    if total:
        t, values = _xyz(export, total, clock)
        acc, source = (t, sign * values), "TotalAcceleration.csv"
    elif user and gravity:
        t_u, a_u = _xyz(export, user, clock)
        t_g, g = _xyz(export, gravity, clock)
        inside = (t_u >= t_g[0]) & (t_u <= t_g[-1])
        if inside.sum() < 2:
            raise RecordingError(export.path, "Accelerometer.csv and Gravity.csv do not overlap in time")
        if not inside.all():
            repairs.append(f"cut {int((~inside).sum())} accelerometer samples without gravity samples "
                           "around them")
        t_u, a_u = t_u[inside], a_u[inside]
        g_on_acc = np.column_stack([np.interp(t_u, t_g, g[:, i]) for i in range(3)])
        acc, source = (t_u, sign * (a_u + g_on_acc)), "Accelerometer.csv + Gravity.csv"
    elif raw:
        t, values = _xyz(export, raw, clock)
        # in g on iOS (standardisation off): converted by its magnitude, and said
        acc, source = (t, sign * values), "AccelerometerUncalibrated.csv"
    else:
        raise RecordingError(export.where(user or export.find("Metadata.csv")),
                             "Accelerometer.csv has gravity removed and there is no Gravity.csv, "
                             "TotalAcceleration.csv or AccelerometerUncalibrated.csv to add it back")
    sources["acc"] = export.where(source.split(" + ")[0])
    gyr = mag = orientation = None
    if export.find("Gyroscope.csv"):
        gyr = _xyz(export, export.find("Gyroscope.csv"), clock)
        sources["gyr"] = export.where(export.find("Gyroscope.csv"))
    if export.find("Magnetometer.csv"):
        mag = _xyz(export, export.find("Magnetometer.csv"), clock)
        sources["mag"] = export.where(export.find("Magnetometer.csv"))
    name = export.find("Orientation.csv")
    heading_from = None
    if name:
        orientation, heading_from = _orientation(export, name, clock, platform, standardised, repairs)
    meta = {"source_format": f"Sensor Logger export ({platform})",
            "device": props.get("device name") or None,
            "app_version": f"Sensor Logger {props['appVersion']}" if props.get("appVersion") else None,
            "sensor_logger_metadata_version": props.get("version") or None,
            "standardisation": standardised,
            "units": {"acc": "m/s^2", "gyr": "rad/s", "mag": "uT"},
            "acceleration_from": source, "heading_from": heading_from,
            "heading_north": ("true north (iOS CoreMotion)" if platform == "ios" else "magnetic north")
            if orientation else None,
            "gravity_hint": GRAVITY_HINT}
    return Streams(acc=acc, gyr=gyr, mag=mag, orientation=orientation,
                   meta={k: v for k, v in meta.items() if v is not None}, repairs=repairs, sources=sources)


def _orientation(export, name, clock, platform, standardised, repairs):
    where = export.where(name)
    header, rows = read_table(export.read_text(name), where)
    t = clock.times(header, rows, where)
    angles = np.column_stack([column(header, rows, where, c) for c in ("yaw", "pitch", "roll")])
    bad = np.flatnonzero(~np.isfinite(angles).all(axis=1))
    if len(bad):
        raise RecordingError(where, "empty or non-finite angle", line=int(bad[0]) + 2)
    largest = float(np.abs(angles).max())
    if largest > 2 * np.pi + 1e-6:  # the app writes radians; beyond 2π they can only be degrees
        repairs.append(f"{where}: yaw, pitch, roll read as degrees (largest |angle| {largest:.4g}, beyond "
                       "2π) instead of the app's radians")
        yaw, pitch, roll = angles.T
    else:
        yaw, pitch, roll = np.degrees(angles).T
    if platform == "android":
        heading, rule = yaw, "Orientation.csv yaw: top edge, clockwise from magnetic north"
    elif standardised:
        heading, rule = yaw - 90.0, ("Orientation.csv yaw (iOS, standardised: x axis, clockwise from true "
                                     "north) − 90°")
    else:
        heading, rule = -yaw - 90.0, ("Orientation.csv yaw (iOS: x axis, counter-clockwise from true north): "
                                      "−yaw − 90°")
    return (t, np.column_stack([wrap_heading(heading), pitch, roll])), rule


def _flag(text: str, where) -> bool:
    value = text.strip().lower()
    if value in ("true", "1", "yes"):
        return True
    if value in ("false", "0", "no", ""):
        return False
    raise RecordingError(where, f"standardisation must be true or false, got {text!r}",
                         column="standardisation")


def _metadata(export: Export) -> dict:
    name = None if export.is_single_file else export.find("Metadata.csv")
    if name is None:
        raise RecordingError(export.path, "no Metadata.csv: a Sensor Logger export is its zip or folder, "
                                          "with Metadata.csv")
    lines = [line for line in export.read_text(name).splitlines() if line.strip()]
    if len(lines) < 2:
        raise RecordingError(export.where(name), "expected a header and one row of values", line=2)
    keys, values = lines[0].split(","), lines[1].split(",")
    return dict(zip((k.strip() for k in keys), (v.strip() for v in values)))


class _Clock:
    """Every table's times in s on one clock: ``seconds_elapsed``, or (version 2) ``time`` [ns] from the
    first accelerometer sample's ``time``. A unit the sample spacing contradicts (``seconds_elapsed``
    in ms, ``time`` in ms) is converted and said (:func:`~pdr_lib.io.importers._common.seconds_from`)."""

    def __init__(self, export: Export, repairs: list[str]):
        self.origin = None
        self.unit = None
        self.export = export
        self.repairs = repairs

    def times(self, header, rows, where) -> np.ndarray:
        lower = [h.lower() for h in header]
        name = "seconds_elapsed" if "seconds_elapsed" in lower else "time"
        raw = column(header, rows, where, name)
        bad = np.flatnonzero(~np.isfinite(raw))
        if len(bad):
            raise RecordingError(where, "empty or non-numeric time", line=int(bad[0]) + 2, column=name)
        if name == "time":  # version 2: an epoch; from the first accelerometer sample on
            if self.origin is None:
                self.origin = float(raw[0])
            raw = raw - self.origin
        if self.unit is None:  # the first table read is the accelerometer's: it sets the unit
            self.unit = time_unit(raw, where, name)
        t, note = seconds_from(raw, where, name, stated=self.unit)
        if note:
            self.repairs.append(note)
        return check_time_axis(t, where, name)


def _xyz(export: Export, name: str, clock: _Clock) -> tuple[np.ndarray, np.ndarray]:
    where = export.where(name)
    header, rows = read_table(export.read_text(name), where)
    t = clock.times(header, rows, where)
    values = np.column_stack([column(header, rows, where, axis) for axis in "xyz"])
    if not np.isfinite(values).all():
        i = int(np.flatnonzero(~np.isfinite(values).all(axis=1))[0])
        raise RecordingError(where, "empty or non-finite value", line=i + 2)
    return t, values


def _finite(values: np.ndarray, where: str, name: str) -> np.ndarray:
    """``values`` if every one is a finite number, else one line naming the first empty cell's line
    (the table's rows start at line 2) and its column."""
    bad = np.flatnonzero(~np.isfinite(values))
    if len(bad):
        raise RecordingError(where, "empty or non-finite value", line=int(bad[0]) + 2, column=name)
    return values
