"""``pdr import EXPORT --out REC.csv``: a phone app's export → a recording (CSV + JSON sidecar).

The format is recognised by content (phyphox, Sensor Logger, GetSensorData/IPIN, Microsoft
indoor-location traces, a generic CSV with a time and three acceleration columns;
:mod:`pdr_lib.io.importers`, ``docs/phone-formats.md``). ``--columns t=Time,ax=AccX,…`` names a generic
CSV's columns and ``--units t=ms,acc=g,…`` states its units (else they are recognised by their
magnitudes, and every conversion is said). ``--placement front`` (default) maps the phone
frame to the body frame for a phone held in front, top edge forward; ``--placement other`` keeps
the phone frame (pocket, bag, armband, swinging hand: steps still work, heading is the device's).
Every repair made while importing is listed in the sidecar (``import_repairs``) and on stderr.
"""

from __future__ import annotations

import sys
from pathlib import Path

from pdr_lib.cli.main import InputError, check_outputs, print_json, recording_outputs
from pdr_lib.io.importers import FORMATS, import_path
from pdr_lib.io.importers.generic import parse_columns, parse_units
from pdr_lib.io.placement import PLACEMENTS
from pdr_lib.io.recording import write_recording

NAME = "import"
HELP = ("Convert a phone app's export (phyphox, Sensor Logger, GetSensorData, MS indoor, or a generic CSV) "
        "to a recording.")


def add_arguments(parser):
    parser.add_argument("export", help="the app's export: a zip, a folder, or a log file")
    parser.add_argument("--out", required=True, help="recording CSV to write (its .json sidecar beside it)")
    parser.add_argument("--format", default="auto", choices=["auto", *FORMATS],
                        help="the export's format (default: recognised by content)")
    parser.add_argument("--placement", default="front", choices=PLACEMENTS,
                        help="front: phone held in front, top edge forward → body frame (default); "
                             "other: keep the phone frame")
    parser.add_argument("--columns", metavar="t=H,ax=H,ay=H,az=H",
                        help="a generic CSV's columns by header name (also gx..gz, mx..mz); default: "
                             "common names recognised")
    parser.add_argument("--units", metavar="t=s|ms|us|ns,acc=m/s2|g|mg,gyr=rad/s|deg/s,mag=uT|gauss|mG|nT",
                        help="a generic CSV's units (default: from the header's brackets, else the"
                             " magnitudes)")
    parser.add_argument("--json", action="store_true", help="print one JSON summary instead of text")


def run(args) -> int:
    out = Path(args.out)
    if out.suffix.lower() != ".csv":
        raise InputError(f"{out}: --out must name a .csv file")
    check_outputs(recording_outputs("--out", out), exports=[args.export], make_folders=True)
    try:
        columns = parse_columns(args.columns) if args.columns else None
        units = parse_units(args.units) if args.units else None
    except ValueError as error:
        raise InputError(str(error)) from None
    recording = import_path(args.export, args.format, args.placement, columns=columns, units=units)
    write_recording(recording, out)
    for repair in recording.meta.get("import_repairs", []):
        print(f"pdr: import {args.export}: {repair}", file=sys.stderr)
    checkpoints = recording.truth.get("checkpoints", [])
    summary = {"export": str(args.export), "format": recording.meta["import_format"], "out": str(out),
               "samples": len(recording.samples), "duration_s": round(recording.duration, 3),
               "columns": list(recording.samples.columns), "checkpoints": len(checkpoints),
               "axis_mapping": recording.meta["axis_mapping"]}
    if args.json:
        print_json(summary)
        return 0
    print(f"{args.export}: {summary['format']}, {summary['samples']} samples, {summary['duration_s']:.2f} s, "
          f"columns {', '.join(summary['columns'])}, {summary['checkpoints']} checkpoints → {out}")
    return 0
