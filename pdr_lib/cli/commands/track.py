"""``pdr track REC.csv``: dead-reckon a recording (thesis ch. 6) and print the track.

The corrected streaming tracker (:mod:`pdr_lib.track.tracker`) by default; ``--faithful`` runs the port
of the thesis's appendix program (:mod:`pdr_lib.track.thesis_port`, the intended reading of its doubtful
lines). Positions in m, x east, y north; headings in degrees. The start point and the declination
default to the sidecar's ``start`` and ``declination_deg`` when present, so a simulated walk is
tracked in its own map frame with no options.

When the sidecar carries truth the command says how good the track is (:mod:`pdr_lib.evaluation.accuracy`):
the reference step count and the count error (scored as `pdr steps` scores them),
the true distance and its error (inside the reference walking bouts for mobgap), and the error at
each checkpoint (thesis Table 6.3.3 for the simulated route). ``--csv OUT.csv`` writes one row per
step (``t, length_m, heading_deg, x, y``), ``--plot OUT.png`` draws the track beside the truth.

Step length: ``--profile me.json`` uses the person's calibrated model (``pdr calibrate``); else
``--model`` (default by the placement, :data:`pdr_lib.track.defaults.LENGTH_DEFAULTS`: at the waist
the uncalibrated Zijlstra & Hof model, sized by ``--height``, else by the height the sidecar gives —
``pdr simulate`` writes the walker's; on a phone a constant 0.6 m step, D-0.8); ``--K`` means
Weinberg with that constant. Steps are shortened by their heading change unless
``--no-turn-shortening``. The step detector is ``--detector``, else the profile's, else ``auto``:
the one chosen for the recording's placement, the same table as ``pdr steps``'
(:mod:`pdr_lib.track.defaults`, D-0.8: band-peaks at the waist, zero crossing on a phone, combined
on a foot; a placement the sidecar does not state is inferred from the signal, and stderr says so).
Stderr says which detector, model and height were used (``step_length`` in ``--json``). A
recording without a heading source is tracked along one direction (the distance and step count
hold; stderr says so).

Heading (ch. 4, :mod:`pdr_lib.heading.setup`, the rule the library's ``track()`` uses too):
``--heading auto`` (default) weighs the recording's evidence — the recording's own heading column
when the magnetometer's turns disagree with the gyroscope's twice as much as its own, else gyro +
magnetometer (``fused-smoothed``: the filter run forward and back over the file; ``fused`` is the
causal one), else the calibrated magnetometer, else the compass column; a dead, constant or
saturated magnetometer is left out (the gyroscope alone, relative to the start, when nothing else is
left) — and says on stderr in one line (and under ``heading`` in ``--json``) which source and why,
which calibration (a self-calibration is kept only when it passes its test on the walk) and
declination it used. The profile's ``compass`` section (``pdr calibrate compass``) is applied when
present; a profile may hold either section or both.

``--fixes FIXES.json`` (known positions ``[{"t", "x", "y"}, …]``, map frame) fuses landmark fixes
with the steps (:mod:`pdr_lib.track.fixes`, ch. 6.4): the track, its CSV and its plot are then in the
fixes' frame; ``pdr evaluate --fixes`` scores such a track at checkpoints.
"""

from __future__ import annotations

import math
import sys

from pdr_lib.cli.commands._options import add_direction_options, add_heading_options, add_step_length_options
from pdr_lib.cli.main import (
    InputError,
    RoundedRows,
    check_figure_output,
    check_outputs,
    print_json,
    recording_inputs,
    report_placement,
    report_repairs,
)
from pdr_lib.evaluation.accuracy import (
    phone_step_length_caveat,
    track_accuracy,
    track_lines,
    track_placement_warning,
)
from pdr_lib.evaluation.walks import FIX_METHODS
from pdr_lib.heading.geomag import GeomagError, check_place, parse_date
from pdr_lib.heading.setup import setup_heading
from pdr_lib.io.profile import load_profile
from pdr_lib.io.recording import ensure_uniform, read_recording, resample_uniform, truth_path_file
from pdr_lib.io.validate import MAX_COORDINATE_M, rates_match
from pdr_lib.length import models as length_models
from pdr_lib.track.batch import has_heading
from pdr_lib.track.defaults import default_model_for, height_of
from pdr_lib.track.params import TrackerParams
from pdr_lib.track.step_config import StepConfig, from_section
from pdr_lib.track.thesis_port import ThesisOptions, run_port

NAME = "track"
HELP = "Dead-reckon a recording: steps, step lengths (a model or your profile), heading; print the track."


def add_arguments(parser):
    parser.add_argument("recording", help="a recording CSV (with its optional .json sidecar)")
    parser.add_argument("--json", action="store_true",
                        help="print {n_steps, distance_m, track[, accuracy], heading} as JSON")
    parser.add_argument("--csv", metavar="OUT.csv", help="write the steps (t, length_m, heading_deg, x, y)")
    parser.add_argument("--plot", metavar="OUT.png", help="draw the track (and the truth, if known)")
    parser.add_argument("--faithful", action="store_true", help="run the port of the thesis's program")
    parser.add_argument("--start", metavar="X,Y",
                        help="start position [m] (default: sidecar start, else 0,0)")
    add_direction_options(parser, "degrees added to every heading (e.g. a known mounting offset)")
    parser.add_argument("--profile", help="a person's profile (pdr calibrate): their step-length model "
                                          "and compass calibration")
    add_step_length_options(parser)
    add_heading_options(parser)
    parser.add_argument("--repair", action="store_true",
                        help="drop rows with missing values or repeated times")
    parser.add_argument("--fixes", metavar="FIXES.json",
                        help='known positions, a JSON list of {"t": s, "x": m, "y": m} (map frame)')
    parser.add_argument("--fix-method", choices=FIX_METHODS, default="smooth",
                        help="how fixes are used: Kalman filter + smoothing (default: a recorded walk is"
                             " finished), the causal filter alone, or snap")


def parse_start(text, meta) -> tuple[float, float]:
    if text is None:
        start = meta.get("start") or {}
        return float(start.get("x", 0.0)), float(start.get("y", 0.0))
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"--start: expected X,Y in metres (e.g. 49.09,21.14), got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)) or max(abs(x), abs(y)) > MAX_COORDINATE_M:
        raise InputError(f"--start: coordinates must be finite, within ±{MAX_COORDINATE_M:g} m, got {text!r}")
    return x, y


def track_with_heading(args, recording, config: StepConfig, params: TrackerParams, profile: dict, place,
                       declination: float):
    """Track with the heading ``--heading``/``--calibration`` name (``pdr track`` and ``pdr evaluate``).

    Returns ``(result, setup)``; ``setup`` is None when the recording has no heading source at all."""
    try:
        if has_heading(recording) or args.heading != "auto":
            setup = setup_heading(recording, args.heading, args.calibration, profile, place, args.declination)
            return config.track(recording, params, heading_source=setup.source(recording)), setup
        print(f"pdr: {recording.path}: no heading source (no 'heading' column, no mx, my, mz):"
              f" distance and steps only, the track runs along one direction", file=sys.stderr)
        return config.track(recording, params, declination_deg=declination), None
    except (ValueError, GeomagError) as error:
        raise InputError(f"{recording.path}: {error}") from None


def print_heading(setup) -> None:
    """The heading source, calibration and declination used, one line on stderr."""
    if setup is not None:
        h = setup.summary()
        print(f"pdr: heading {h['source']} ({h['reason']}); calibration {h['calibration']}; declination "
              f"{h['declination_deg']:+.2f}° ({h['declination_from']})", file=sys.stderr)


def heading_place(args, profile: dict):
    """The place and date for IGRF from ``--lat/--lon/--date`` (or None); checks ``--calibration``."""
    if args.calibration == "profile" and "compass" not in profile:
        raise InputError("--calibration profile needs --profile with a 'compass' section "
                         "(pdr calibrate compass)")
    return _place(args)


def _place(args):
    given = [v is not None for v in (args.lat, args.lon, args.date)]
    if not any(given):
        return None
    if not all(given):
        raise InputError("--lat, --lon and --date go together (the place and date for IGRF)")
    try:
        lat, lon = check_place(args.lat, args.lon)
        return lat, lon, parse_date(args.date).isoformat()
    except GeomagError as error:
        raise InputError(str(error)) from None


def step_config(args, profile=None, recording=None) -> StepConfig:
    """Model, detector and turn shortening from ``--profile``, ``--K``, ``--model``, ``--height``
    and ``--detector``; with none of them, :mod:`pdr_lib.track.defaults` (the detector for the
    recording's placement, the model sized by the sidecar's height when it gives one).

    A profile with only a ``compass`` section sizes steps as if there were no profile."""
    profile = profile if profile is not None else (load_profile(args.profile) if args.profile else {})
    section = profile.get("step_length")
    if args.profile and not section and not profile.get("compass"):
        raise InputError(f"{args.profile}: no 'step_length' section and no 'compass' section "
                         "(run pdr calibrate first)")
    if section:
        config = from_section(section, args.profile)
    else:
        height = args.height
        if height is None and recording is not None:
            height = height_of(recording.meta)[0]
        try:
            if args.K is not None:
                model = length_models.Weinberg(args.K, args.K_units)
            elif args.model is None and recording is not None:
                model = default_model_for(recording, height)  # by the placement (D-0.8)
            else:
                model = length_models.default_model(args.model or length_models.DEFAULT_MODEL, height)
        except ValueError as error:
            raise InputError(f"--height: {error}") from None
        config = StepConfig(model, "auto")
    detector = args.detector or config.detector_name
    turn = None if args.no_turn_shortening else config.turn_half_deg
    return StepConfig(config.model, StepConfig(config.model, detector).detector_for(recording), turn)


def detector_from_placement(args, profile) -> bool:
    """Whether the detector is the placement's default (no ``--detector``, no profile's detector)."""
    if args.detector not in (None, "auto"):
        return False
    return args.detector == "auto" or not (profile or {}).get("step_length")


def sizing_summary(args, profile, recording, config) -> dict:
    """Which detector and model sized the steps, and from where (stderr and ``--json``)."""
    from_profile = bool(profile.get("step_length"))
    if args.detector is not None and args.detector != "auto":
        detector_from = "--detector"
    elif from_profile and args.detector is None:
        detector_from = "profile"
    else:
        from pdr_lib.steps.selection import placement_of

        guess = placement_of(recording)
        detector_from = f"auto: {guess.group} placement{'' if guess.stated else ', inferred'}"
    params = config.model.params()
    height, height_from = None, None
    if "sensor_height_m" in params or "height_m" in params:
        if from_profile:
            height_from = "profile"
        elif args.height is not None:
            height, height_from = args.height, "--height"
        else:
            height, height_from = height_of(recording.meta)
            if height is None:
                height = length_models.STANDARD_HEIGHT_M
                height_from = "standard, no --height or sidecar height"
    return {"detector": config.detector_name, "detector_from": detector_from, "model": config.model.name,
            "params": params, "height_m": height, "height_from": height_from}


def run(args) -> int:
    check_outputs([("--csv", args.csv), ("--plot", args.plot)],
                  [*recording_inputs(args.recording), ("the --profile file", args.profile),
                   ("the --fixes file", args.fixes)])
    check_figure_output(args.plot, "--plot")
    recording = read_recording(args.recording, repair=args.repair)
    regular = recording.timing()["regular"]
    if args.faithful and not (rates_match(recording.rate_hz, 20.0, 1e-9) and regular):
        recording = resample_uniform(recording, 20.0)  # the port runs at the thesis's 20 Hz
    elif not args.faithful:
        recording = ensure_uniform(recording)  # what track() would do; done here so it is reported
    report_repairs(recording)
    if len(recording.samples) < 2:
        raise InputError(f"{recording.path}: too few samples to track ({len(recording.samples)})")
    if args.K is not None and not (math.isfinite(args.K) and args.K > 0):
        raise InputError(f"--K must be a positive number, got {args.K}")
    warning = track_placement_warning(recording.meta)
    if warning:
        print(f"pdr: warning: {recording.path}: {warning}", file=sys.stderr)
    x0, y0 = parse_start(args.start, recording.meta)
    declination = args.declination if args.declination is not None else float(
        recording.meta.get("declination_deg", 0.0))
    profile = load_profile(args.profile) if args.profile else {}
    place = heading_place(args, profile)
    setup = sizing = None
    if args.faithful:
        if not recording.has("heading"):
            raise InputError(f"{recording.path}: --faithful needs the compass column 'heading'")
        acc_units = "g" if args.K_units == "g" else "m/s2"
        K = length_models.K_CODE if args.K is None else args.K
        options = ThesisOptions(K=K, acc_units=acc_units, start_x=x0, start_y=y0,
                                heading_offset_deg=args.heading_offset + declination)
        result = run_port(recording, options)
    else:
        config = step_config(args, profile, recording)
        sizing = sizing_summary(args, profile, recording, config)
        params = TrackerParams(start_x=x0, start_y=y0, heading_offset_deg=args.heading_offset)
        result, setup = track_with_heading(args, recording, config, params, profile, place, declination)
    positions, steps = result.track, result.steps
    if args.fixes:
        from pdr_lib.cli.commands._fixes import steps_on_track, track_with_fixes

        positions = track_with_fixes(result, args.fixes, args.fix_method,
                                     span=(float(recording.t[0]), float(recording.t[-1])))
        steps = steps_on_track(result.steps, positions)
    check_finite_track(positions, recording.path)
    rows = RoundedRows(positions, 4)  # written a block at a time (--json)
    summary = {"n_steps": len(result.steps), "distance_m": round(result.distance_m, 4), "track": rows}
    if setup is not None:
        summary["heading"] = setup.summary()
    if sizing is not None:
        summary["step_length"] = sizing
    # With fixes the raw track's scores do not apply; `pdr evaluate --fixes` scores the fused one.
    accuracy = None if args.fixes else track_accuracy(result, recording)
    if accuracy is not None:
        summary["accuracy"] = accuracy
    # Every line of the report made before anything is written or printed: a failure is the only line.
    report = None if args.json else report_lines(args, recording, summary, rows, accuracy, x0, y0)
    if args.csv:
        write_steps_csv(steps, args.csv)
    if args.plot:
        plot_track_file(result, recording, args, positions)
    if sizing is not None and detector_from_placement(args, profile):
        report_placement(recording)  # after the files too: a refusal stays one line
    if sizing is not None:  # after the files: an error writing them stays the only line on stderr
        height = "" if sizing["height_m"] is None else (f", height {sizing['height_m']:.2f} m"
                                                        f" ({sizing['height_from']})")
        if "length_m" in sizing["params"]:  # a constant step says how long
            height = f" {sizing['params']['length_m']:g} m a step"
        print(f"pdr: steps by {sizing['detector']} ({sizing['detector_from']}); lengths"
              f" {sizing['model']}{height}", file=sys.stderr)
        calibrated = args.K is not None or bool(profile.get("step_length"))
        caveat = None if calibrated else phone_step_length_caveat(recording, sizing)
        if caveat:
            print(f"pdr: warning: {recording.path}: {caveat}", file=sys.stderr)
    print_heading(setup)
    if args.json:
        print_json(summary)
        return 0
    print("\n".join(report))
    return 0


def report_lines(args, recording, summary, rows, accuracy, x0: float, y0: float) -> list[str]:
    """The text answer of ``pdr track``, line by line."""
    lines = [f"{recording.path}: {summary['n_steps']} steps, {summary['distance_m']:.2f} m"
             f" ({'faithful port' if args.faithful else 'corrected tracker'})"]
    t, x, y = rows[-1]
    if args.fixes:
        x0, y0 = rows[0][1], rows[0][2]
        lines.append(f"  fused with the fixes of {args.fixes} ({args.fix_method}); track in their frame")
    lines.append(f"  start ({x0:.2f}, {y0:.2f}) m, end ({x:.2f}, {y:.2f}) m at t = {t:.2f} s")
    lines += track_lines(accuracy) if accuracy is not None else []
    lines += [f"  {option}: {path}" for option, path in (("csv", args.csv), ("plot", args.plot)) if path]
    return lines


def check_finite_track(positions, path) -> None:
    """A position that is not a finite number is refused where it arises, never printed as nan."""
    import numpy as np

    bad = np.flatnonzero(~np.isfinite(np.asarray(positions, dtype=float)).all(axis=1))
    if len(bad):
        t = float(positions[bad[0]][0])
        raise InputError(f"{path}: the track is not finite from t = {t:g} s ({len(bad)} of {len(positions)}"
                         " positions): a non-finite heading, declination or fix reached it")


def write_steps_csv(steps, path) -> None:
    """One row per step, 6 decimals, byte-stable; atomic (no half-written file)."""
    from pdr_lib.io.files import atomic_write

    columns = ["t", "length_m", "heading_deg", "x", "y"]
    with atomic_write(path, newline="") as stream:
        steps[columns].to_csv(stream, index=False, float_format="%.6f", lineterminator="\n")


def plot_track_file(result, recording, args, positions=None) -> None:
    import pandas as pd

    from pdr_lib.io.files import open_regular
    from pdr_lib.plots.command_line import track_figure, write_plot

    truth_file = truth_path_file(recording.path)  # written by pdr simulate
    truth_path = None
    if truth_file.exists():
        with open_regular(truth_file, "truth file") as stream:  # a FIFO of that name would block
            truth_path = pd.read_csv(stream, usecols=["x", "y"])
    method = "faithful port" if args.faithful else "corrected tracker"
    title = f"{recording.path.name}: {len(result.steps)} steps, {result.distance_m:.1f} m ({method})"
    if args.fixes:
        title += f", fused with {len(positions) - len(result.track)} fixes ({args.fix_method})"
    track_rows = result.track if positions is None else positions
    checkpoints = recording.truth.get("checkpoints")
    if checkpoints and not args.fixes:  # drawn as scored: from where the truth starts
        from pdr_lib.evaluation.accuracy import scored_track

        scored, moved_m, _ = scored_track(track_rows, checkpoints)
        if scored is not None and moved_m > 0:
            track_rows = scored
            title += f"; moved {moved_m:.1f} m onto checkpoint 1 at t = {checkpoints[0]['t']:.1f} s"
    fig = track_figure(track_rows, title, truth_path, checkpoints)
    command = "pdr track --faithful" if args.faithful else "pdr track"
    write_plot(fig, args.plot, source=f"{command} {recording.path.name}")
