"""Importers: phone-app exports → the recording format (:mod:`pdr_lib.recording`).

``import_path(path)`` recognises the format by content (never by file name alone) and returns a
:class:`~pdr_lib.recording.Recording` with a sidecar saying where it came from, how its frame was
mapped and what was repaired. Formats (one module each; each module's docstring states the app's
units, frames and timestamps):

==================  ===========================================================================
``phyphox``         phyphox CSV export: zip, folder, or one ``Raw Data.csv``
``sensor-logger``   Sensor Logger export (Android, iOS): zip or folder
``getsensordata``   GetSensorData log (the IPIN competition format): ``ACCE;…`` lines; ``POSI``
                    lines become ``truth.checkpoints``
``ms-indoor``       Microsoft indoor-location 2020 path trace: ``TYPE_*`` lines; waypoints become
                    ``truth.checkpoints``
==================  ===========================================================================

Common rules (:mod:`pdr_lib.importers._common`): the accelerometer's own timestamps are ``t``, the
other sensors are interpolated onto them, and the phone frame becomes the body frame for a phone
held in front (``placement="front"``, the default) or is kept (``"other"``), see
:mod:`pdr_lib.placement`. Units stay SI (m/s², rad/s, µT; orientation in degrees).
"""

from __future__ import annotations

from pathlib import Path

from ..recording import Recording, RecordingError
from . import getsensordata, ms_indoor, phyphox, sensor_logger
from ._common import Export, to_recording

#: Format name → module (checked in this order when recognising a file).
FORMATS = {m.NAME: m for m in (getsensordata, ms_indoor, sensor_logger, phyphox)}


def detect_format(path) -> str:
    """The format of ``path`` by its content; :class:`RecordingError` (one line) if none fits."""
    export = Export(path)
    first_text = _first_text(export)
    if export.is_single_file and first_text is not None and first_text.lstrip().startswith("t,ax,ay,az"):
        raise RecordingError(path, "this is already a pdr recording (header t,ax,ay,az): use it directly")
    for name, module in FORMATS.items():
        if module.looks_like(export, first_text):
            return name
    if export.is_single_file and first_text is not None and first_text.startswith("time,seconds_elapsed"):
        raise RecordingError(path, "one table of a Sensor Logger export: import the whole export "
                                   "(its zip or folder, with Metadata.csv)")
    raise RecordingError(path, "not a format pdr import knows (" + ", ".join(FORMATS) + ")")


def import_path(path, fmt: str = "auto", placement: str = "front") -> Recording:
    """Read an app export into a recording (see the module docstring)."""
    name = detect_format(path) if fmt == "auto" else fmt
    if name not in FORMATS:
        raise RecordingError(path, f"unknown format {fmt!r}; choose from auto, {', '.join(FORMATS)}")
    export = Export(path)
    streams = FORMATS[name].read(export)
    streams.meta = {"name": Path(path).stem, "source": str(Path(path).name), **streams.meta}
    recording = to_recording(streams, Path(path), placement)
    recording.meta["import_format"] = name
    return recording


def _first_text(export: Export, limit: int = 8192) -> str | None:
    if not export.is_single_file:
        return None
    with open(export.path, "rb") as handle:
        head = handle.read(limit)
    try:
        return head.decode("utf-8-sig", errors="strict")
    except UnicodeDecodeError as error:
        if error.start > limit - 4:  # a character cut at the limit
            return head[:error.start].decode("utf-8-sig")
        return None


__all__ = ["FORMATS", "Export", "detect_format", "import_path"]
