"""Importers: phone-app exports → the recording format (:mod:`pdr_lib.io.recording`).

``import_path(path)`` recognises the format by content (never by file name alone) and returns a
:class:`~pdr_lib.io.recording.Recording` with a sidecar saying where it came from, how its frame was
mapped and what was repaired. Formats (one module each; each module's docstring states the app's
units, frames and timestamps):

==================  ===========================================================================
``phyphox``         phyphox CSV export: zip, folder, or one ``Raw Data.csv``
``sensor-logger``   Sensor Logger export (Android, iOS): zip or folder
``getsensordata``   GetSensorData log (the IPIN competition format): ``ACCE;…`` lines; ``POSI``
                    lines become ``truth.checkpoints``
``ms-indoor``       Microsoft indoor-location 2020 path trace: ``TYPE_*`` lines; waypoints become
                    ``truth.checkpoints``
``generic-csv``     any one table with a time column and three acceleration columns (common names
                    recognised, or ``--columns t=…,ax=…,ay=…,az=…``), comma or semicolon
==================  ===========================================================================

Refused with one line saying what the file looks like and what is accepted: a pdr recording
(header ``t,ax,ay,az``: use it directly), one table of a Sensor Logger export or an export without
its ``Metadata.csv`` (the platform sets the signs), an Excel workbook (no spreadsheet library is
installed: export CSV), anything else. Per-app frames, units and their sources:
``docs/phone-formats.md``.

Common rules (:mod:`pdr_lib.io.importers._common`): the accelerometer's own timestamps are ``t``, the
other sensors are interpolated onto them, and the phone frame becomes the body frame for a phone
held in front (``placement="front"``, the default) or is kept (``"other"``), see
:mod:`pdr_lib.io.placement`. Units stay SI (m/s², rad/s, µT; orientation in degrees).
"""

from __future__ import annotations

from pathlib import Path

from pdr_lib.io.format import RecordingError
from pdr_lib.io.importers import generic, getsensordata, ms_indoor, phyphox, sensor_logger
from pdr_lib.io.importers._common import Export, check_importable, to_recording
from pdr_lib.io.recording import Recording
from pdr_lib.io.validate import printable

#: Format name → module (checked in this order when recognising a file).
FORMATS = {m.NAME: m for m in (getsensordata, ms_indoor, sensor_logger, phyphox, generic)}
#: What a refusal lists as accepted.
ACCEPTED = ("it reads phyphox, Sensor Logger (with Metadata.csv), GetSensorData, MS indoor, and a CSV of "
            "time and 3 acceleration columns (--columns t=..,ax=..,ay=..,az=..); a pdr recording "
            "(t,ax,ay,az) needs no import")
#: The first bytes of an Excel 97-2003 workbook (OLE2 compound file).
OLE2_MAGIC = bytes.fromhex("d0cf11e0a1b11ae1")


def detect_format(path) -> str:
    """The format of ``path`` by its content; :class:`RecordingError` (one line) if none fits."""
    export = Export(path)
    _refuse_spreadsheet(export)
    first_text = _first_text(export)
    first_line = first_text.lstrip().splitlines()[0].strip() if first_text and first_text.strip() else ""
    if export.is_single_file and first_line.replace(" ", "").startswith("t,ax,ay,az"):
        raise RecordingError(path, "this is already a pdr recording (header t,ax,ay,az): use it directly")
    if not sensor_logger.looks_like(export, first_text):
        _refuse_sensor_logger_part(export, first_line)
    for name, module in FORMATS.items():
        if module.looks_like(export, first_text):
            return name
    raise RecordingError(path, f"{_describe(export, first_text)}: not an export pdr import knows; {ACCEPTED}")


def import_path(path, fmt: str = "auto", placement: str = "front", columns: dict | None = None,
                units: dict | None = None) -> Recording:
    """Read an app export into a recording (see the module docstring); ``columns`` and ``units``
    (generic CSV only) name the columns and state the units (:mod:`pdr_lib.io.importers.generic`)."""
    if (columns or units) and fmt == "auto":
        fmt = generic.NAME
    name = detect_format(path) if fmt == "auto" else fmt
    if name not in FORMATS:
        raise RecordingError(path, f"unknown format {fmt!r}; choose from auto, {', '.join(FORMATS)}")
    export = Export(path)
    if name == generic.NAME:
        _refuse_spreadsheet(export)
        if not export.is_single_file:
            raise RecordingError(path, "a generic CSV is one file, not a folder or zip")
        streams = generic.read(export, columns, units)
    elif columns or units:
        raise RecordingError(path, f"--columns and --units are for a generic CSV, not a {name} export")
    else:
        streams = FORMATS[name].read(export)
    streams.meta = {"name": Path(path).stem, "source": str(Path(path).name), **streams.meta}
    recording = to_recording(streams, Path(path), placement)
    recording.meta["import_format"] = name
    check_importable(recording, path)
    return recording


def _refuse_spreadsheet(export: Export) -> None:
    xlsx = {"[Content_Types].xml", "xl/workbook.xml"} <= set(export.names)
    xls = export.is_single_file and export.path.is_file() and _head(export.path, 8) == OLE2_MAGIC
    if xlsx or xls:
        raise RecordingError(export.path, "an Excel workbook: reading it needs a spreadsheet library this "
                                          "project does not install; export CSV instead (phyphox: 'CSV "
                                          "(Comma, decimal point)') and import that")


def _refuse_sensor_logger_part(export: Export, first_line: str) -> None:
    """One table of a Sensor Logger export, or an export without Metadata.csv: the platform is unknown."""
    if export.is_single_file and sensor_logger.is_table_header(first_line):
        raise RecordingError(export.path, f"one table of a Sensor Logger export (header "
                                          f"{printable(first_line, 50)}): import the whole export (its zip "
                                          "or folder, with Metadata.csv, whose platform sets the axes' "
                                          "signs)")
    if export.is_single_file or export.find("Metadata.csv"):
        return
    name = export.find(*sensor_logger.ACC_TABLES)
    if name:
        if sensor_logger.is_table_header(export.read_text(name).lstrip().split("\n", 1)[0]):
            raise RecordingError(export.path, "a Sensor Logger export without its Metadata.csv: the "
                                              "platform (android or ios) sets the axes' signs; import it "
                                              "with Metadata.csv")


def _describe(export: Export, first_text: str | None) -> str:
    """What a file the importers do not know looks like, in a few words."""
    if not export.is_single_file:
        kind = "zip archive" if export.path.is_file() else "folder"
        shown = ", ".join(export.names[:4]) + (", …" if len(export.names) > 4 else "")
        return f"a {kind} of {len(export.names)} files ({shown or 'none'})"
    if export.path.stat().st_size == 0:
        return "an empty file"
    if first_text is None:
        return "not a UTF-8 text file"
    if not first_text.strip():
        return "a file of blank lines"
    line = first_text.lstrip().splitlines()[0]
    return f"a text file whose first line is {printable(line, 40)!r}"


def _head(path: Path, n: int) -> bytes:
    with open(path, "rb") as handle:
        return handle.read(n)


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
