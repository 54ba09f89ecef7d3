"""``pdr evaluate REC.csv``: score a whole walk at its checkpoints (thesis Tables 6.3.1–6.3.3, Fig 6.3.4).

Checkpoints come from ``--checkpoints FILE`` (format: ``docs/checkpoints.md``, :mod:`pdr_lib.io.checkpoints`;
a route plus ``--taps FILE`` works too) or else from the recording's sidecar ``truth.checkpoints``.
The walk is dead-reckoned from the first checkpoint as ``pdr track`` does it, with the same options and
defaults (detector, step lengths, heading source and its calibration: :mod:`pdr_lib.track.tracker`);
``--fixes FILE`` or ``--fix-every N`` add landmark fixes (:mod:`pdr_lib.track.fixes`) and then only the
checkpoints that are not fixes are scored. Positions in m in the checkpoints' frame (x east, y north
when the heading offset turns the compass onto it); errors in m and % of the distance walked.
"""

from __future__ import annotations

import math

from pdr_lib.cli.commands._options import add_direction_options, add_heading_options, add_step_length_options
from pdr_lib.cli.main import (
    InputError,
    check_figure_output,
    check_outputs,
    print_json,
    recording_inputs,
    report_placement,
    report_repairs,
)
from pdr_lib.evaluation.walks import FIX_METHODS, evaluate_walk
from pdr_lib.io.checkpoints import CheckpointError, check_within, from_sidecar, read_checkpoints
from pdr_lib.io.recording import read_recording
from pdr_lib.track.fixes import FixesError, check_fixes_within, every_nth, read_fixes
from pdr_lib.track.params import TrackerParams

NAME = "evaluate"
HELP = "Score a whole walk at checkpoints: Tables 6.3.1-6.3.3 and Fig 6.3.4 for your recording."


def add_arguments(parser):
    parser.add_argument("recording", help="a recording CSV (with its optional .json sidecar)")
    parser.add_argument("--checkpoints", metavar="FILE",
                        help="checkpoints CSV/JSON (name,x,y,t), or a route with --taps (default: the"
                             " sidecar's truth.checkpoints)")
    parser.add_argument("--taps", metavar="FILE",
                        help="passing times for a route file (t or name,t per line)")
    parser.add_argument("--fixes", metavar="FILE", help='known positions: JSON list of {"t", "x", "y"}')
    parser.add_argument("--fix-every", type=int, metavar="N",
                        help="use checkpoints 1, N+1, 2N+1, ... as fixes and score the others")
    parser.add_argument("--method", choices=FIX_METHODS, default="smooth",
                        help="how fixes are used: Kalman filter + smoothing (default: a recorded walk is"
                             " finished), the causal filter alone, or snap")
    parser.add_argument("--plot", metavar="OUT.png", help="draw Fig 6.3.4 for this walk into OUT.png")
    parser.add_argument("--json", action="store_true", help="print the table and summary as JSON")
    add_heading_options(parser)
    add_direction_options(parser, "degrees added to every heading (the map's rotation from north,"
                                  " a mounting offset)")
    parser.add_argument("--profile", help="a person's profile (pdr calibrate): their step-length model "
                                          "and compass calibration")
    add_step_length_options(parser)
    parser.add_argument("--step-length", type=float, metavar="M",
                        help="a constant step length [m] instead of Weinberg's (ch. 5.1)")
    parser.add_argument("--repair", action="store_true",
                        help="drop rows with missing values or repeated times")


def load_checkpoints(args, recording) -> list[dict]:
    try:
        if args.checkpoints:
            points = read_checkpoints(args.checkpoints, taps=args.taps)
            where = args.checkpoints
        else:
            if args.taps:
                raise InputError("--taps needs --checkpoints ROUTE (the route the taps belong to)")
            points = from_sidecar(recording.truth)
            where = f"{recording.path} (sidecar truth.checkpoints)"
            if len(points) < 2:
                raise InputError(f"{recording.path}: no checkpoints: give --checkpoints FILE"
                                 " (see docs/checkpoints.md)")
        check_within(points, float(recording.t[0]), float(recording.t[-1]), str(where))
    except CheckpointError as error:
        raise InputError(str(error)) from None
    return points


def load_fixes(args, checkpoints, recording) -> list[dict]:
    if args.fixes and args.fix_every:
        raise InputError("give --fixes FILE or --fix-every N, not both")
    if args.fix_every is not None:
        if args.fix_every < 2:
            raise InputError(f"--fix-every must be 2 or more (1 would leave nothing to score),"
                             f" got {args.fix_every}")
        return every_nth(checkpoints, args.fix_every)[0]
    if args.fixes:
        try:
            fixes = read_fixes(args.fixes)
            check_fixes_within(fixes, float(recording.t[0]), float(recording.t[-1]), args.fixes)
        except FixesError as error:
            raise InputError(str(error)) from None
        if not fixes:
            raise InputError(f"{args.fixes}: no fixes in the list")
        return fixes
    return []


def check_options(args) -> None:
    for name in ("step_length",):
        value = getattr(args, name)
        if value is not None and not (math.isfinite(value) and value > 0):
            raise InputError(f"--{name.replace('_', '-')} must be a positive number, got {value}")
    if not math.isfinite(args.heading_offset):
        raise InputError(f"--heading-offset must be finite, got {args.heading_offset}")


def run(args) -> int:
    check_options(args)
    check_outputs([("--plot", args.plot)],
                  [*recording_inputs(args.recording), ("the --checkpoints file", args.checkpoints),
                   ("the --taps file", args.taps), ("the --fixes file", args.fixes),
                   ("the --profile file", args.profile)])
    check_figure_output(args.plot, "--plot")
    recording = read_recording(args.recording, repair=args.repair)
    report_repairs(recording)
    if len(recording.samples) < 2:
        raise InputError(f"{recording.path}: too few samples to track ({len(recording.samples)})")
    checkpoints = load_checkpoints(args, recording)
    fixes = load_fixes(args, checkpoints, recording)
    declination = args.declination if args.declination is not None else float(
        recording.meta.get("declination_deg", 0.0))
    from pdr_lib.cli.commands.track import (
        check_finite_track,
        detector_from_placement,
        heading_place,
        print_heading,
        step_config,
        track_with_heading,
    )
    from pdr_lib.io.profile import load_profile

    # The same steps, lengths and heading as `pdr track` with the same options.
    profile = load_profile(args.profile) if args.profile else {}
    place = heading_place(args, profile)
    params = TrackerParams(heading_offset_deg=args.heading_offset)
    config = step_config(args, profile, recording)  # detector and height as pdr track picks them
    result, setup = track_with_heading(args, recording, config, params, profile, place, declination)
    steps = result.steps
    if args.step_length is not None:
        steps = steps.assign(length_m=args.step_length)
    if len(steps) == 0:
        raise InputError(f"{recording.path}: no steps detected: nothing to score")
    evaluation = evaluate_walk(steps, result.start_t, checkpoints, fixes, args.method)
    check_finite_track(evaluation.track, recording.path)
    compare = {}
    if fixes:
        compare["dead reckoning"] = evaluate_walk(steps, result.start_t, checkpoints).checkpoint_summary
        for method in FIX_METHODS:
            if method != args.method:
                scored = evaluate_walk(steps, result.start_t, checkpoints, fixes, method)
                compare[method] = scored.checkpoint_summary
    if args.plot:
        from pdr_lib.plots.command_line import write_plot
        from pdr_lib.plots.walks import plot_walk

        tracks = {f"track ({evaluation.method})": evaluation.track}
        fig = plot_walk(checkpoints, tracks, fixes, title=f"Fig 6.3.4 for {recording.path.name}:"
                        f" {len(steps)} steps, {evaluation.method}")
        write_plot(fig, args.plot, source=f"real: {recording.path.name}")  # a failed write: WriteError
    print_heading(setup)  # after the refusals and the file: an error stays the only line on stderr
    if detector_from_placement(args, profile):
        report_placement(recording)  # once scored and drawn: a refusal stays one line
    summary = evaluation.checkpoint_summary
    if args.json:
        rows = [_finite(row) for row in evaluation.table.round(4).to_dict(orient="records")]
        report = {"method": evaluation.method, "n_steps": int(len(steps)), "checkpoints": rows,
                  "summary": _finite(summary), "compare": {k: _finite(v) for k, v in compare.items()}}
        if setup is not None:
            report["heading"] = setup.summary()
        print_json(report)
        return 0
    print_tables(recording.path, evaluation, len(steps))
    for name, other in compare.items():
        print(f"  {name:>15}: 75th pct {other['p75_m']:.2f} m, median {other['median_m']:.2f} m")
    if args.plot:
        print(f"  Fig 6.3.4 written to {args.plot}")
    return 0


def _finite(values: dict) -> dict:
    """Floats rounded, NaN (e.g. % walked at the start) as null; numpy scalars as plain numbers."""
    out = {}
    for key, value in values.items():
        if hasattr(value, "item"):
            value = value.item()
        if isinstance(value, float):
            value = round(value, 4) if math.isfinite(value) else None
        out[key] = value
    return out


def print_tables(path, evaluation, n_steps: int) -> None:
    table = evaluation.table
    print(f"{path}: {n_steps} steps, {len(table)} checkpoints, {evaluation.method}")
    print("Table 6.3.1 true / 6.3.2 estimated / 6.3.3 error")
    print(f"{'pt':>3} {'name':<12} {'t [s]':>7} {'true x':>8} {'true y':>8} {'est x':>8} {'est y':>8}"
          f" {'error m':>8} {'% walked':>8}  role")
    for row in table.itertuples():
        pct = f"{row.error_pct:8.1f}" if math.isfinite(row.error_pct) else f"{'-':>8}"
        print(f"{row.point:>3} {str(row.name)[:12]:<12} {row.t:7.2f} {row.true_x:8.2f} {row.true_y:8.2f}"
              f" {row.est_x:8.2f} {row.est_y:8.2f} {row.error_m:8.2f} {pct}  {row.role}")
    s = evaluation.checkpoint_summary
    if s["n_scored"]:
        print(f"  scored {s['n_scored']} checkpoints over {s['walked_m']:.1f} m:"
              f" median {s['median_m']:.2f} m, 75th pct {s['p75_m']:.2f} m, max {s['max_m']:.2f} m")
    else:
        print("  no checkpoint left to score (every one is a fix)")
