"""phyphox exports (RWTH Aachen's phone-sensor app): a zip or folder of CSV tables, or one table.

What phyphox writes (checked on public exports, see ``tests/samples/README.md``):

* one table per sensor — ``Accelerometer.csv``, ``Gyroscope.csv``, ``Magnetometer.csv``,
  ``Linear Accelerometer.csv`` — with headers ``"Time (s)"; "X (m/s^2)"; …``, or a single
  ``Raw Data.csv`` of one experiment (``"Acceleration x (m/s^2)"`` … for *Acceleration (with g)*,
  ``"Gyroscope x (rad/s)"``, ``"Magnetic field x (µT)"``);
* ``meta/device.csv`` (``"property","value"``: deviceModel, deviceBrand, version) and
  ``meta/time.csv`` (START/PAUSE events);
* delimiter comma, semicolon or tab; with a semicolon or tab, possibly a decimal comma.

Units: s, m/s², rad/s, µT. Frame: the phone frame in Android's convention (x right, y top, z out of
the screen; a phone lying flat reads +9.81 m/s² on z) — phyphox uses it on both platforms.
*Linear Acceleration* (gravity removed) cannot be imported: the step detectors need gravity to
find the vertical, so such an export is refused with a one-line reason.
Timestamps: each sensor's own ``Time (s)``, kept (phyphox samples irregularly).
phyphox records no orientation.
"""

from __future__ import annotations

import numpy as np

from ..recording import RecordingError
from ._common import Export, Streams
from ._table import column, read_table

NAME = "phyphox"
ACC_NAMES = ("Accelerometer.csv", "Acceleration with g.csv")


def looks_like(export: Export, first_text: str | None) -> bool:
    if export.find("meta/device.csv", "meta/time.csv", "Raw Data.csv", *ACC_NAMES,
                   "Linear Accelerometer.csv"):
        return True
    return first_text is not None and "Time (s)" in first_text.splitlines()[0] if first_text else False


def read(export: Export) -> Streams:
    meta = {"source_format": "phyphox export", "units": {"acc": "m/s^2", "gyr": "rad/s", "mag": "uT"}}
    device = export.find("meta/device.csv")
    if device:
        props = _properties(export.read_text(device))
        model = " ".join(v for v in (props.get("deviceBrand"), props.get("deviceModel")) if v)
        if model:
            meta["device"] = model
        if props.get("version"):
            meta["app_version"] = f"phyphox {props['version']}"
    _DROPPED.clear()
    streams = {}
    raw = export.find("Raw Data.csv") or (export.names[0] if export.is_single_file else None)
    if raw:
        header, rows = read_table(export.read_text(raw), export.where(raw))
        streams.update(_from_raw(header, rows, export.where(raw)))
    for kind, names in (("acc", ACC_NAMES), ("gyr", ("Gyroscope.csv",)), ("mag", ("Magnetometer.csv",))):
        name = export.find(*names)
        if name and kind not in streams:
            header, rows = read_table(export.read_text(name), export.where(name))
            streams[kind] = _xyz(header, rows, export.where(name))
    if "acc" not in streams:
        linear = export.find("Linear Accelerometer.csv")
        if linear or streams.get("linear"):
            raise RecordingError(export.where(linear or raw), "phyphox 'Linear Acceleration' has gravity "
                                 "removed, so the vertical cannot be found: record 'Acceleration (with g)'")
        raise RecordingError(export.path, "no accelerometer table (Accelerometer.csv or a Raw Data.csv of "
                                          "'Acceleration (with g)') in this phyphox export")
    return Streams(acc=streams["acc"], gyr=streams.get("gyr"), mag=streams.get("mag"), meta=meta,
                   repairs=list(_DROPPED))


def _properties(text: str) -> dict:
    props = {}
    for line in text.splitlines()[1:]:
        cells = [c.strip().strip('"') for c in line.split(",", 1)]
        if len(cells) == 2:
            props[cells[0]] = cells[1]
    return props


def _xyz(header, rows, where) -> tuple[np.ndarray, np.ndarray]:
    t = column(header, rows, where, "Time (s)")
    values = np.column_stack([column(header, rows, where, f"{a} (m/s^2)", f"{a} (rad/s)", f"{a} (µT)")
                              for a in ("X", "Y", "Z")])
    return _finite(t, values, where)


def _from_raw(header, rows, where) -> dict:
    """A 'Raw Data.csv' of one experiment: which sensor it holds follows from its column names."""
    t = column(header, rows, where, "Time (s)")
    out = {}
    for kind, prefix in (("acc", "Acceleration"), ("linear", "Linear Acceleration"), ("gyr", "Gyroscope"),
                         ("mag", "Magnetic field")):
        names = [f"{prefix} {a} " for a in "xyz"]
        found = [next((h for h in header if h.lower().startswith(n.lower())), None) for n in names]
        if all(found):
            out[kind] = _finite(t, np.column_stack([rows[:, header.index(h)] for h in found]), where)
    return out


def _finite(t, values, where) -> tuple[np.ndarray, np.ndarray]:
    good = np.isfinite(t) & np.isfinite(values).all(axis=1)
    if good.sum() < 2:
        raise RecordingError(where, "fewer than two complete samples")
    if not good.all():
        _DROPPED.append(f"{where}: dropped {int((~good).sum())} rows with empty cells")
    return t[good], values[good]


_DROPPED: list[str] = []  # rows with empty cells, collected while one export is read
