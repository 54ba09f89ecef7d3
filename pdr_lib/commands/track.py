"""``pdr track REC.csv``: dead-reckon a recording (thesis ch. 6) and print the track.

The corrected streaming tracker (:mod:`pdr_lib.tracker`) by default; ``--faithful`` runs the port
of the thesis's appendix program (:mod:`pdr_lib.thesis`, the intended reading of its doubtful
lines). Positions in m, x east, y north; headings in degrees. The start point and the declination
default to the sidecar's ``start`` and ``declination_deg`` when present, so a simulated walk is
tracked in its own map frame with no options. ``--fixes FIXES.json`` (known positions
``[{"t", "x", "y"}, …]``, map frame) fuses landmark fixes with the steps (:mod:`pdr_lib.fixes`, ch. 6.4):
the track is then in the fixes' frame.
"""

from __future__ import annotations

import math

from ..cli import InputError, print_json, report_repairs
from ..recording import read_recording
from ..step_length import UNITS
from ..thesis import ThesisOptions, run_port
from ..tracker import TrackerParams, track
from ..walks import FIX_METHODS

NAME = "track"
HELP = "Dead-reckon a recording: steps, Weinberg lengths, compass heading; print the track."


def add_arguments(parser):
    parser.add_argument("recording", help="a recording CSV (with its optional .json sidecar)")
    parser.add_argument("--json", action="store_true", help="print {n_steps, distance_m, track} as JSON")
    parser.add_argument("--faithful", action="store_true", help="run the port of the thesis's program")
    parser.add_argument("--start", metavar="X,Y",
                        help="start position [m] (default: sidecar start, else 0,0)")
    parser.add_argument("--heading-offset", type=float, default=0.0, metavar="DEG",
                        help="degrees added to every heading (e.g. a known mounting offset)")
    parser.add_argument("--declination", type=float, metavar="DEG",
                        help="magnetic declination, east positive (default: sidecar declination_deg, else 0)")
    parser.add_argument("--K", type=float, default=0.95, help="Weinberg constant (default 0.95)")
    parser.add_argument("--K-units", choices=UNITS, default="g", help="unit of ΔA that K belongs to")
    parser.add_argument("--heading", choices=("compass", "magnetometer"), default="compass",
                        help="heading source of the corrected tracker (default: the compass column)")
    parser.add_argument("--repair", action="store_true",
                        help="drop rows with missing values or repeated times")
    parser.add_argument("--fixes", metavar="FIXES.json",
                        help='known positions, a JSON list of {"t": s, "x": m, "y": m} (map frame)')
    parser.add_argument("--fix-method", choices=FIX_METHODS, default="filter",
                        help="how fixes are used: Kalman filter (default), filter + smoothing, or snap")


def parse_start(text, meta) -> tuple[float, float]:
    if text is None:
        start = meta.get("start") or {}
        return float(start.get("x", 0.0)), float(start.get("y", 0.0))
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"--start: expected X,Y in metres (e.g. 49.09,21.14), got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InputError(f"--start: coordinates must be finite, got {text!r}")
    return x, y


def run(args) -> int:
    recording = read_recording(args.recording, repair=args.repair)
    report_repairs(recording)
    if len(recording.samples) < 2:
        raise InputError(f"{recording.path}: too few samples to track ({len(recording.samples)})")
    if not (math.isfinite(args.K) and args.K > 0):
        raise InputError(f"--K must be a positive number, got {args.K}")
    x0, y0 = parse_start(args.start, recording.meta)
    declination = args.declination if args.declination is not None else float(
        recording.meta.get("declination_deg", 0.0))
    if args.faithful:
        if not recording.has("heading"):
            raise InputError(f"{recording.path}: --faithful needs the compass column 'heading'")
        acc_units = "g" if args.K_units == "g" else "m/s2"
        options = ThesisOptions(K=args.K, acc_units=acc_units, start_x=x0, start_y=y0,
                                heading_offset_deg=args.heading_offset + declination)
        result = run_port(recording, options)
    else:
        params = TrackerParams(K=args.K, K_units=args.K_units, start_x=x0, start_y=y0,
                               heading_offset_deg=args.heading_offset)
        try:
            result = track(recording, params, declination_deg=declination, heading=args.heading)
        except ValueError as error:
            raise InputError(f"{recording.path}: {error}") from None
    positions = result.track
    if args.fixes:
        from ._fixes import track_with_fixes

        positions = track_with_fixes(result, args.fixes, args.fix_method,
                                     span=(float(recording.t[0]), float(recording.t[-1])))
    rows = [[round(float(t), 4), round(float(x), 4), round(float(y), 4)] for t, x, y in positions]
    summary = {"n_steps": len(result.steps), "distance_m": round(result.distance_m, 4), "track": rows}
    if args.json:
        print_json(summary)
        return 0
    print(f"{recording.path}: {summary['n_steps']} steps, {summary['distance_m']:.2f} m"
          f" ({'faithful port' if args.faithful else 'corrected tracker'})")
    t, x, y = rows[-1]
    if args.fixes:
        x0, y0 = rows[0][1], rows[0][2]
        print(f"  fused with the fixes of {args.fixes} ({args.fix_method}); track in their frame")
    print(f"  start ({x0:.2f}, {y0:.2f}) m, end ({x:.2f}, {y:.2f}) m at t = {t:.2f} s")
    return 0
