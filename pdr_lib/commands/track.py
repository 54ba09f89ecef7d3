"""``pdr track REC.csv``: dead-reckon a recording (thesis ch. 6) and print the track.

The corrected streaming tracker (:mod:`pdr_lib.tracker`) by default; ``--faithful`` runs the port
of the thesis's appendix program (:mod:`pdr_lib.thesis`, the intended reading of its doubtful
lines). Positions in m, x east, y north; headings in degrees. The start point and the declination
default to the sidecar's ``start`` and ``declination_deg`` when present, so a simulated walk is
tracked in its own map frame with no options.
"""

from __future__ import annotations

import math

from ..cli import InputError, print_json, report_repairs, rounded_rows
from ..recording import ensure_uniform, read_recording, resample_uniform
from ..step_length import UNITS
from ..thesis import ThesisOptions, run_port
from ..tracker import TrackerParams, track
from ..validate import finite_float, float_in, rates_match

NAME = "track"
HELP = "Dead-reckon a recording: steps, Weinberg lengths, compass heading; print the track."


def add_arguments(parser):
    parser.add_argument("recording", help="a recording CSV (with its optional .json sidecar)")
    parser.add_argument("--json", action="store_true", help="print {n_steps, distance_m, track} as JSON")
    parser.add_argument("--faithful", action="store_true", help="run the port of the thesis's program")
    parser.add_argument("--start", metavar="X,Y",
                        help="start position [m] (default: sidecar start, else 0,0)")
    parser.add_argument("--heading-offset", type=finite_float, default=0.0, metavar="DEG",
                        help="degrees added to every heading (e.g. a known mounting offset)")
    parser.add_argument("--declination", type=float_in(-180.0, 180.0), metavar="DEG",
                        help="magnetic declination, east positive (default: sidecar declination_deg, else 0)")
    parser.add_argument("--K", type=float_in(0.0, 10.0, low_open=True), default=0.95,
                        help="Weinberg constant, in (0, 10] (default 0.95)")
    parser.add_argument("--K-units", choices=UNITS, default="g", help="unit of ΔA that K belongs to")
    parser.add_argument("--heading", choices=("compass", "magnetometer"), default="compass",
                        help="heading source of the corrected tracker (default: the compass column)")
    parser.add_argument("--repair", action="store_true",
                        help="drop rows with missing values or repeated times")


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
    regular = recording.timing()["regular"]
    if args.faithful and not (rates_match(recording.rate_hz, 20.0, 1e-9) and regular):
        recording = resample_uniform(recording, 20.0)  # the port runs at the thesis's 20 Hz
    elif not args.faithful:
        recording = ensure_uniform(recording)  # what track() would do; done here so it is reported
    report_repairs(recording)
    if args.heading == "magnetometer" and not args.faithful and not recording.has("mx", "my", "mz"):
        raise InputError(f"{recording.path}: --heading magnetometer needs the columns mx, my, mz")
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
    rows = rounded_rows(result.track, 4)
    summary = {"n_steps": len(result.steps), "distance_m": round(result.distance_m, 4), "track": rows}
    if args.json:
        print_json(summary)
        return 0
    print(f"{recording.path}: {summary['n_steps']} steps, {summary['distance_m']:.2f} m"
          f" ({'faithful port' if args.faithful else 'corrected tracker'})")
    t, x, y = rows[-1]
    print(f"  start ({x0:.2f}, {y0:.2f}) m, end ({x:.2f}, {y:.2f}) m at t = {t:.2f} s")
    return 0
