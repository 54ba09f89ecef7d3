"""Sensor Logger exports (Kelvin Choi's app, Android and iOS): a zip or folder of CSV tables.

Layout (checked on a public export, see ``tests/samples/README.md``; units and frames as the app's
own documentation states them): ``Metadata.csv`` (``platform`` android/ios, ``device name``,
``appVersion`` …) and one table per sensor with columns ``time`` (ns since the epoch),
``seconds_elapsed`` (s since the start) and the values by name (``x, y, z`` in any column order):

* ``TotalAcceleration.csv`` — specific force with gravity [m/s²] (Android only), or
  ``Accelerometer.csv`` (gravity removed) + ``Gravity.csv``, added sample by sample (gravity is
  interpolated onto the accelerometer's times);
* ``Gyroscope.csv`` [rad/s], ``Magnetometer.csv`` [µT];
* ``Orientation.csv`` — the app's fused orientation: ``yaw, pitch, roll`` [rad] (and a quaternion).

Frames: the phone's axes (x right, y top, z out of the screen). Android reports the specific force
(flat: +9.81 on z); iOS the opposite sign — iOS accelerations and gravity are negated here so every
recording follows Android's convention (:mod:`pdr_lib.placement`). The app's ``yaw`` is the heading
of the phone's top edge: on Android clockwise from magnetic north, on iOS counter-clockwise from
true north; it becomes the ``heading`` column in degrees clockwise (iOS negated), with ``pitch`` and
``roll`` in degrees as the app gives them. Time: ``seconds_elapsed``; the accelerometer's clock
is ``t``.
"""

from __future__ import annotations

import numpy as np

from ..recording import RecordingError
from ._common import Export, Streams, wrap_heading
from ._table import column, read_table

NAME = "sensor-logger"


def looks_like(export: Export, first_text: str | None) -> bool:
    return bool(export.find("Metadata.csv")) and bool(export.find("TotalAcceleration.csv",
                                                                  "Accelerometer.csv"))


def read(export: Export) -> Streams:
    props = _metadata(export)
    platform = props.get("platform", "").lower()
    if platform not in ("android", "ios"):
        raise RecordingError(export.where(export.find("Metadata.csv")),
                             f"platform must be android or ios, got {props.get('platform')!r}",
                             column="platform")
    sign = -1.0 if platform == "ios" else 1.0  # iOS reports minus the specific force
    total = export.find("TotalAcceleration.csv")
    repairs = []
    if total:
        acc = _xyz(export, total)
        acc = (acc[0], sign * acc[1])
        source = "TotalAcceleration.csv"
    else:
        user, gravity = _xyz(export, export.find("Accelerometer.csv")), export.find("Gravity.csv")
        if gravity is None:
            raise RecordingError(export.path, "Accelerometer.csv has gravity removed and there is no "
                                              "Gravity.csv (or TotalAcceleration.csv) to add it back")
        t_g, g = _xyz(export, gravity)
        g_on_acc = np.column_stack([np.interp(user[0], t_g, g[:, i]) for i in range(3)])
        inside = (user[0] >= t_g[0]) & (user[0] <= t_g[-1])
        if not inside.all():
            repairs.append(f"cut {int((~inside).sum())} accelerometer samples without gravity "
                           "samples around them")
        acc = (user[0][inside], sign * (user[1] + g_on_acc)[inside])
        source = "Accelerometer.csv + Gravity.csv"
    gyr = _xyz(export, export.find("Gyroscope.csv")) if export.find("Gyroscope.csv") else None
    mag = _xyz(export, export.find("Magnetometer.csv")) if export.find("Magnetometer.csv") else None
    orientation = None
    name = export.find("Orientation.csv")
    if name:
        header, rows = read_table(export.read_text(name), export.where(name))
        t = _finite(column(header, rows, export.where(name), "seconds_elapsed"), export.where(name),
                    "seconds_elapsed")
        yaw, pitch, roll = (np.degrees(column(header, rows, export.where(name), c))
                            for c in ("yaw", "pitch", "roll"))
        heading = wrap_heading(yaw if platform == "android" else -yaw)
        orientation = (t, np.column_stack([heading, pitch, roll]))
    meta = {"source_format": f"Sensor Logger export ({platform})",
            "device": props.get("device name") or None,
            "app_version": f"Sensor Logger {props['appVersion']}" if props.get("appVersion") else None,
            "units": {"acc": "m/s^2", "gyr": "rad/s", "mag": "uT"},
            "acceleration_from": source,
            "heading_from": ("Orientation.csv yaw: " + (
                "clockwise from magnetic north" if platform == "android"
                else "iOS counter-clockwise from true north, negated")) if orientation else None}
    return Streams(acc=acc, gyr=gyr, mag=mag, orientation=orientation,
                   meta={k: v for k, v in meta.items() if v is not None}, repairs=repairs)


def _metadata(export: Export) -> dict:
    name = export.find("Metadata.csv")
    lines = [line for line in export.read_text(name).splitlines() if line.strip()]
    if len(lines) < 2:
        raise RecordingError(export.where(name), "expected a header and one row of values", line=2)
    keys, values = lines[0].split(","), lines[1].split(",")
    return dict(zip((k.strip() for k in keys), (v.strip() for v in values)))


def _xyz(export: Export, name: str) -> tuple[np.ndarray, np.ndarray]:
    where = export.where(name)
    header, rows = read_table(export.read_text(name), where)
    t = _finite(column(header, rows, where, "seconds_elapsed"), where, "seconds_elapsed")
    values = np.column_stack([_finite(column(header, rows, where, axis), where, axis) for axis in "xyz"])
    return t, values


def _finite(values: np.ndarray, where: str, name: str) -> np.ndarray:
    """``values`` if every one is a finite number, else one line naming the first empty cell's line
    (the table's rows start at line 2) and its column."""
    bad = np.flatnonzero(~np.isfinite(values))
    if len(bad):
        raise RecordingError(where, "empty or non-finite value", line=int(bad[0]) + 2, column=name)
    return values
