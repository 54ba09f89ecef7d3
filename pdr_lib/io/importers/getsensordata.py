"""GetSensorData logs (CAR-CSIC's Android app; the IPIN competition's smartphone-track format).

One text file, one record per line, fields separated by ``;``; lines starting with ``%`` are the
header (it states the format, the phone model and the Android version). The records used here, as
the header of a real log describes them:

=======  ==================================================================================
ACCE     ``AppTimestamp(s); SensorTimestamp(s); Acc_X; Acc_Y; Acc_Z (m/s²); Accuracy``
GYRO     ``AppTimestamp(s); SensorTimestamp(s); Gyr_X; Gyr_Y; Gyr_Z (rad/s); Accuracy``
MAGN     ``AppTimestamp(s); SensorTimestamp(s); Mag_X; Mag_Y; Mag_Z (µT); Accuracy``
AHRS     ``AppTimestamp(s); SensorTimestamp(s); PitchX; RollY; YawZ (deg); Quat(2..4); Accuracy``
POSI     ``Timestamp(s); Counter; Latitude; Longitude (deg); floor ID; Building ID``
=======  ==================================================================================

Everything else (WIFI, GNSS, PRES, SOUN, …) is skipped. Times: ``AppTimestamp`` is one clock for
all sensors but is stamped when the app reads the sample; ``SensorTimestamp`` is accurate between
samples of one sensor but has its own origin. Each sensor's samples are therefore placed at its
``SensorTimestamp`` moved onto the app clock by the median offset ``AppTimestamp − SensorTimestamp``
of that sensor; POSI's timestamp is on the app clock already. ``t`` = 0 at the first accelerometer
sample.

Frame: Android's phone frame (x right, y top, z out of the screen, specific force). AHRS is the
app's orientation from Android's rotation vector. ``YawZ`` increases *counter-clockwise*: on the
shipped excerpt of a real log the tilt-compensated magnetometer heading and YawZ turn opposite ways
(D-9.1). So ``heading = −YawZ`` wrapped to [0, 360) (clockwise from north; it then keeps a roughly
steady offset from the magnetometer's on that walk, D-9.1, an offset of the app's fusion or of the
indoor field that this importer does not guess at — ``tests/test_importers.py`` pins the numbers).
``PitchX`` → ``pitch``, ``RollY`` → ``roll`` as given.

POSI lines are the surveyed ground-truth positions the walker marked while passing them; they become
``truth.checkpoints`` with ``x`` east and ``y`` north in metres from the first POSI (a local
tangent plane: equirectangular projection, exact to centimetres over a building) and keep
``lat``, ``lon``, ``floor``, ``building``.
"""

from __future__ import annotations

import math

import numpy as np

from pdr_lib.io.format import RecordingError
from pdr_lib.io.importers._common import Export, Streams, wrap_heading
from pdr_lib.io.validate import parses_as_number

NAME = "getsensordata"
#: WGS-84 equatorial radius [m] for the local projection of POSI latitudes and longitudes.
EARTH_RADIUS_M = 6378137.0
FIELDS = {"ACCE": ("app_t", "sensor_t", "x", "y", "z", "accuracy"),
          "GYRO": ("app_t", "sensor_t", "x", "y", "z", "accuracy"),
          "MAGN": ("app_t", "sensor_t", "x", "y", "z", "accuracy"),
          "AHRS": ("app_t", "sensor_t", "pitch", "roll", "yaw", "q2", "q3", "q4", "accuracy"),
          "POSI": ("t", "counter", "latitude", "longitude", "floor", "building")}


def looks_like(export: Export, first_text: str | None) -> bool:
    if not export.is_single_file or first_text is None:
        return False
    lines = first_text.splitlines()
    return any("GetSensorData" in line for line in lines[:5] if line.startswith("%")) or \
        any(line[:5] in ("ACCE;", "GYRO;", "MAGN;", "AHRS;", "POSI;") for line in lines)


def read(export: Export) -> Streams:
    where = export.where(export.names[0])
    records = {kind: [] for kind in FIELDS}
    header = []
    for n, line in enumerate(export.read_text(export.names[0]).splitlines(), start=1):
        if line.startswith("%"):
            header.append(line)
            continue
        kind = line[:4]
        if kind not in records:
            continue
        cells = line.rstrip(";").split(";")[1:]
        names = FIELDS[kind]
        needed = len(names) - (1 if kind != "POSI" else 0)  # the trailing accuracy may be missing
        if len(cells) < needed:
            raise RecordingError(where, f"{kind} record has {len(cells)} fields, expected {len(names)}",
                                 line=n)
        bad = next((i for i, c in enumerate(cells[:needed]) if not _finite(c)), None)
        if bad is not None:  # 'nan' and 'inf' included: they would reach the file, or the sidecar
            raise RecordingError(where, f"not a finite number: {cells[bad]!r}", line=n,
                                 column=f"{kind}.{names[bad]}")
        records[kind].append([float(c) for c in cells[:needed]])
    if len(records["ACCE"]) < 2:
        raise RecordingError(where, "fewer than two ACCE (accelerometer) records: not a GetSensorData log "
                                    "with inertial data")
    streams = {kind: _on_app_clock(np.array(rows)) for kind, rows in records.items()
               if kind in ("ACCE", "GYRO", "MAGN", "AHRS") and len(rows) >= 2}
    orientation = None
    if "AHRS" in streams:
        t, v = streams["AHRS"]
        # YawZ turns counter-clockwise (module docstring): heading = −YawZ.
        orientation = (t, np.column_stack([wrap_heading(-v[:, 2]), v[:, 0], v[:, 1]]))
    meta = {"source_format": "GetSensorData log (IPIN format)",
            "units": {"acc": "m/s^2", "gyr": "rad/s", "mag": "uT"},
            "timestamps": "SensorTimestamp moved onto the AppTimestamp clock (median offset per sensor)"}
    device = _header_value(header, "Manufacturer"), _header_value(header, "Model")
    if any(device):
        meta["device"] = " ".join(d for d in device if d)
    if orientation is not None:
        meta["heading_from"] = ("AHRS YawZ (Android rotation vector), negated: YawZ increases "
                                "counter-clockwise")
    checkpoints = _checkpoints(np.array(records["POSI"])) if records["POSI"] else []
    if checkpoints:
        meta["truth"] = {"reference": "POSI lines: surveyed positions marked while walking; x east, y north "
                                      "from the first POSI"}
    return Streams(acc=_xyz(streams["ACCE"]), gyr=_xyz(streams.get("GYRO")), mag=_xyz(streams.get("MAGN")),
                   orientation=orientation, meta=meta, checkpoints=checkpoints)


def _on_app_clock(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    offset = float(np.median(rows[:, 0] - rows[:, 1]))
    order = np.argsort(rows[:, 1], kind="stable")  # sensor time is the sensor's own order
    return rows[order, 1] + offset, rows[order, 2:]


def _xyz(stream):
    return None if stream is None else (stream[0], stream[1][:, :3])


def _checkpoints(posi: np.ndarray) -> list[dict]:
    lat0, lon0 = np.radians(posi[0, 2]), np.radians(posi[0, 3])
    east = EARTH_RADIUS_M * (np.radians(posi[:, 3]) - lon0) * np.cos(lat0)
    north = EARTH_RADIUS_M * (np.radians(posi[:, 2]) - lat0)
    return [{"t": float(p[0]), "x": round(float(e), 3), "y": round(float(n), 3), "lat": float(p[2]),
             "lon": float(p[3]), "floor": int(p[4]), "building": int(p[5]), "counter": int(p[1])}
            for p, e, n in zip(posi, east, north)]


def _header_value(header: list[str], key: str) -> str | None:
    for line in header:
        body = line.lstrip("%").strip()
        if body.startswith(key + ":"):
            return body.split(":", 1)[1].strip() or None
    return None


def _finite(text: str) -> bool:
    return parses_as_number(text) and math.isfinite(float(text))
