"""phyphox exports (RWTH Aachen's phone-sensor app): a zip or folder of CSV tables, or one table.

What phyphox writes (checked on public exports, see ``tests/samples/README.md``, and on the app's
own documentation of its export formats, ``docs/phone-formats.md``):

* one table per sensor — ``Accelerometer.csv``, ``Gyroscope.csv``, ``Magnetometer.csv``,
  ``Linear Accelerometer.csv`` — with headers ``"Time (s)"; "X (m/s^2)"; …``, or a single
  ``Raw Data.csv`` of one experiment (``"Acceleration x (m/s^2)"`` … for *Acceleration (with g)*,
  ``"Linear Acceleration x (m/s^2)"``, ``"Gyroscope x (rad/s)"``, ``"Magnetic field x (µT)"``);
  custom experiments name their buffers freely — ``Acceleration.csv`` with ``"time","Acceleration x"``
  and no units is common;
* ``meta/device.csv`` (``"property","value"``: deviceModel, deviceBrand, version) and
  ``meta/time.csv`` (START/PAUSE events);
* delimiter comma, semicolon or tab; with a semicolon or tab, possibly a decimal comma;
* the "Excel" export (``.xlsx``) needs a spreadsheet library this project does not install: it is
  refused with one line asking for the CSV export.

Each table is classified by its header (the sensor named in the columns, else by its unit, else by
its file name), so the file's name plays no part when the header says what it holds. Units: s,
m/s², rad/s, µT as phyphox documents them; a table without units is checked by its magnitudes
(:mod:`pdr_lib.io.importers._common`). Frame: the phone frame in Android's convention (x right, y top,
z out of the screen; a phone lying flat reads +9.81 m/s² on z) — phyphox uses it on both
platforms. *Linear Acceleration* (gravity removed) cannot be imported: the step detectors need
gravity to find the vertical, so such an export is refused with a one-line reason (phyphox exports
no gravity table to add back). Timestamps: each sensor's own time column, kept (phyphox samples
irregularly). phyphox records no orientation.
"""

from __future__ import annotations

import re

import numpy as np

from pdr_lib.io.format import RecordingError
from pdr_lib.io.importers._common import (
    Export,
    GravityFreeError,
    Streams,
    check_time_axis,
    seconds_from,
    time_unit,
)
from pdr_lib.io.importers._table import read_table

NAME = "phyphox"
ACC_NAMES = ("Accelerometer.csv", "Acceleration with g.csv", "Acceleration.csv")
#: Sensor words in a column name (lower case) → kind; "linear" checked before "acceleration".
SENSOR_WORDS = (("linear acceleration", "linear"), ("acceleration", "acc"), ("gyroscope", "gyr"),
                ("angular velocity", "gyr"), ("magnetic field", "mag"))
UNIT_WORDS = (("m/s^2", "acc"), ("m/s²", "acc"), ("rad/s", "gyr"), ("µt", "mag"), ("ut)", "mag"))
FILE_WORDS = (("linear", "linear"), ("accel", "acc"), ("gyro", "gyr"), ("magnet", "mag"))
TIME_NAMES = ("time (s)", "time", "t (s)", "t")
GRAVITY_HINT = "in phyphox, record 'Acceleration (with g)' (its 'Raw Data.csv' or 'Accelerometer.csv')"


def looks_like(export: Export, first_text: str | None) -> bool:
    if export.find("meta/device.csv", "meta/time.csv", "Raw Data.csv", *ACC_NAMES,
                   "Linear Accelerometer.csv"):
        return not any(n.lower().endswith("metadata.csv") for n in export.names)  # Sensor Logger's
    if first_text is not None and first_text.strip():
        return _time_column(_header(first_text.splitlines()[0])) is not None and \
            bool(_kinds(_header(first_text.splitlines()[0]), export.names[0]))
    return False


def read(export: Export) -> Streams:
    meta = {"source_format": "phyphox export", "units": {"acc": "m/s^2", "gyr": "rad/s", "mag": "uT"},
            "gravity_hint": GRAVITY_HINT}
    device = export.find("meta/device.csv")
    if device:
        props = _properties(export.read_text(device))
        model = " ".join(v for v in (props.get("deviceBrand"), props.get("deviceModel")) if v)
        if model:
            meta["device"] = model
        if props.get("version"):
            meta["app_version"] = f"phyphox {props['version']}"
    streams, sources, repairs = {}, {}, []
    tables = [n for n in export.names if n.lower().endswith((".csv", ".txt")) and not n.startswith("meta/")]
    order = ("Raw Data.csv", *ACC_NAMES, "Gyroscope.csv", "Magnetometer.csv")
    preferred = {n: i for i, n in enumerate(order)}
    tables.sort(key=lambda n: preferred.get(n, len(preferred)))
    for name in tables:
        text = export.read_text(name)
        if not text.strip():
            continue
        kinds = _kinds(_header(text.splitlines()[0]), name)
        if not kinds or all(k in streams for k in kinds):
            continue
        where = export.where(name)
        header, rows = read_table(text, where)
        time = _time_column(header)
        if time is None:
            raise RecordingError(where, f"no time column (header is {', '.join(header)})", line=1,
                                 column="Time (s)")
        t = rows[:, header.index(time)]
        for kind, columns in kinds.items():
            if kind in streams:
                continue
            values = np.column_stack([rows[:, header.index(c)] for c in columns])
            streams[kind] = _complete(t, values, where, repairs) + (time,)
            sources[kind] = where
    # phyphox writes seconds; a spacing that says otherwise, judged on the accelerometer, is converted
    first = "acc" if "acc" in streams else "linear" if "linear" in streams else None
    unit = time_unit(streams[first][0], sources[first], streams[first][3]) if first else "s"
    for kind, (t, values, lines, time) in list(streams.items()):
        t, note = seconds_from(t, sources[kind], time, stated=unit)
        if note:
            repairs.append(note)
        streams[kind] = (check_time_axis(t, sources[kind], time, lines=lines), values)
    if "acc" not in streams:
        if "linear" in streams:
            raise GravityFreeError(sources["linear"], "phyphox 'Linear Acceleration' has gravity removed, so "
                                   f"the vertical cannot be found: {GRAVITY_HINT}")
        raise RecordingError(export.path, "no accelerometer table in this phyphox export (a table whose "
                                          "header names Acceleration x/y/z or X/Y/Z (m/s^2) and a time "
                                          "column)")
    return Streams(acc=streams["acc"], gyr=streams.get("gyr"), mag=streams.get("mag"), meta=meta,
                   repairs=repairs, sources=sources)


def _header(line: str) -> list[str]:
    from pdr_lib.io.importers._table import sniff_delimiter

    return [h.strip().strip('"').strip() for h in line.lstrip("\ufeff").split(sniff_delimiter(line))]


def _time_column(header: list[str]) -> str | None:
    lower = [h.lower() for h in header]
    return next((header[lower.index(n)] for n in TIME_NAMES if n in lower), None)


def _kinds(header: list[str], file_name: str) -> dict[str, list[str]]:
    """Sensor kind → its x, y, z column names, from the header (sensor word, else unit, else file name)."""
    out = {}
    for axis_set in _axis_triples(header):
        words = " ".join(axis_set).lower()
        kind = next((k for w, k in SENSOR_WORDS if w in words), None) or \
            next((k for w, k in UNIT_WORDS if w in words), None)
        if kind == "acc" and "linear" in file_name.lower() and "acceleration" not in words:
            kind = "linear"  # "X (m/s^2)" in Linear Accelerometer.csv
        if kind is None:
            kind = next((k for w, k in FILE_WORDS if w in file_name.lower()), None)
        if kind is not None and kind not in out:
            out[kind] = axis_set
    return out


def _axis_triples(header: list[str]) -> list[list[str]]:
    """Column triples that differ only by the axis letter x, y, z (e.g. ``Gyroscope x (rad/s)``)."""
    triples = []
    for h in header:
        m = re.match(r"^(.*?)\b([xX])\b(.*)$", h)
        if not m:
            continue
        names = [f"{m.group(1)}{a}{m.group(3)}" for a in ("x", "y", "z")]
        upper = [f"{m.group(1)}{a}{m.group(3)}" for a in ("X", "Y", "Z")]
        for candidate in (names, upper):
            if all(c in header for c in candidate):
                triples.append(candidate)
                break
    return triples


def _properties(text: str) -> dict:
    props = {}
    for line in text.splitlines()[1:]:
        cells = [c.strip().strip('"') for c in line.split(",", 1)]
        if len(cells) == 2:
            props[cells[0]] = cells[1]
    return props


def _complete(t, values, where, repairs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The rows with every cell (times, values, their file lines); the dropped ones counted."""
    good = np.isfinite(t) & np.isfinite(values).all(axis=1)
    if good.sum() < 2:
        raise RecordingError(where, "fewer than two complete samples")
    if not good.all():
        repairs.append(f"{where}: dropped {int((~good).sum())} rows with empty cells")
    return t[good], values[good], np.flatnonzero(good) + 2
