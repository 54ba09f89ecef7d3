"""``pdr track REC.csv``: dead-reckon a recording (thesis ch. 6) and print the track.

The corrected streaming tracker (:mod:`pdr_lib.tracker`) by default; ``--faithful`` runs the port
of the thesis's appendix program (:mod:`pdr_lib.thesis`, the intended reading of its doubtful
lines). Positions in m, x east, y north; headings in degrees. The start point and the declination
default to the sidecar's ``start`` and ``declination_deg`` when present, so a simulated walk is
tracked in its own map frame with no options.

Step length: ``--profile me.json`` uses the person's calibrated model (``pdr calibrate``); else
``--model`` (default: the uncalibrated Zijlstra & Hof model, sized by ``--height``); ``--K`` means
Weinberg with that constant. Steps are shortened by their heading change unless
``--no-turn-shortening``. A recording without a heading source is tracked along one direction (the
distance and step count hold; stderr says so).
"""

from __future__ import annotations

import math
import sys

from .. import step_length as sl
from ..cli import InputError, print_json, report_repairs
from ..profile import load_profile
from ..recording import read_recording
from ..step_length import UNITS
from ..step_profile import DETECTOR_NAMES, StepConfig, from_section
from ..thesis import ThesisOptions, run_port
from ..tracker import TrackerParams, has_heading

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
    parser.add_argument("--profile", help="a person's profile (pdr calibrate): their step-length model")
    parser.add_argument("--model", choices=sl.MODELS,
                        help=f"step-length model, uncalibrated (default {sl.DEFAULT_MODEL}; --K: weinberg)")
    parser.add_argument("--height", type=float, metavar="M",
                        help="the walker's height [m], sizing the uncalibrated model (default 1.70)")
    parser.add_argument("--detector", choices=DETECTOR_NAMES,
                        help="step detector (default chapter6, the tracker's own rules; or the profile's)")
    parser.add_argument("--no-turn-shortening", action="store_true",
                        help="do not shorten steps by their heading change")
    parser.add_argument("--K", type=float, help="Weinberg constant (the thesis's: 0.95 with --K-units g)")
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


def step_config(args) -> StepConfig:
    """Model, detector and turn shortening from ``--profile``, ``--K``, ``--model`` and ``--height``."""
    if args.profile:
        profile = load_profile(args.profile)
        section = profile.get("step_length")
        if not section:
            raise InputError(f"{args.profile}: no 'step_length' section (run pdr calibrate steps first)")
        config = from_section(section, args.profile)
    else:
        height = args.height
        try:
            if args.K is not None:
                model = sl.Weinberg(args.K, args.K_units)
            else:
                model = sl.default_model(args.model or sl.DEFAULT_MODEL, height)
        except ValueError as error:
            raise InputError(f"--height: {error}") from None
        config = StepConfig(model)
    detector = args.detector or config.detector_name
    turn = None if args.no_turn_shortening else config.turn_half_deg
    return StepConfig(config.model, detector, turn)


def run(args) -> int:
    recording = read_recording(args.recording, repair=args.repair)
    report_repairs(recording)
    if len(recording.samples) < 2:
        raise InputError(f"{recording.path}: too few samples to track ({len(recording.samples)})")
    if args.K is not None and not (math.isfinite(args.K) and args.K > 0):
        raise InputError(f"--K must be a positive number, got {args.K}")
    x0, y0 = parse_start(args.start, recording.meta)
    declination = args.declination if args.declination is not None else float(
        recording.meta.get("declination_deg", 0.0))
    if args.faithful:
        if not recording.has("heading"):
            raise InputError(f"{recording.path}: --faithful needs the compass column 'heading'")
        acc_units = "g" if args.K_units == "g" else "m/s2"
        K = sl.K_CODE if args.K is None else args.K
        options = ThesisOptions(K=K, acc_units=acc_units, start_x=x0, start_y=y0,
                                heading_offset_deg=args.heading_offset + declination)
        result = run_port(recording, options)
    else:
        config = step_config(args)
        params = TrackerParams(start_x=x0, start_y=y0, heading_offset_deg=args.heading_offset)
        if not has_heading(recording):
            print(f"pdr: {recording.path}: no heading source (no 'heading' column, no mx, my, mz):"
                  f" distance and steps only, the track runs along one direction", file=sys.stderr)
        try:
            result = config.track(recording, params, declination_deg=declination, heading=args.heading)
        except ValueError as error:
            raise InputError(f"{recording.path}: {error}") from None
    rows = [[round(float(t), 4), round(float(x), 4), round(float(y), 4)] for t, x, y in result.track]
    summary = {"n_steps": len(result.steps), "distance_m": round(result.distance_m, 4), "track": rows}
    if args.json:
        print_json(summary)
        return 0
    print(f"{recording.path}: {summary['n_steps']} steps, {summary['distance_m']:.2f} m"
          f" ({'faithful port' if args.faithful else 'corrected tracker'})")
    t, x, y = rows[-1]
    print(f"  start ({x0:.2f}, {y0:.2f}) m, end ({x:.2f}, {y:.2f}) m at t = {t:.2f} s")
    return 0
