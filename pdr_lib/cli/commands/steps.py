"""``pdr steps REC.csv [--method NAME] [--json]``: detect the steps of a recording (thesis ch. 2).

The default ``--method auto`` is the detector chosen across every data set for the recording's
placement (:mod:`pdr_lib.steps.selection`, D-0.8) — the same as ``pdr track``'s: zero crossing on a
phone, band-peaks at the waist, the thesis's 2-axis method on a foot. A placement the sidecar does
not state is inferred from the signal, and stderr says so in one line.
Prints ``{"method", "n_steps", "step_times"}`` with ``--json`` (times in s on the recording's own
clock), plus ``accuracy`` when the recording carries reference steps (reference count, error, F1:
:mod:`pdr_lib.evaluation.accuracy`). Resampling of an irregular recording and any ``--repair`` are reported on
stderr, as are a tilted sensor read with ``--vertical z`` and a method used off its placement.
``--plot OUT.png`` draws the signal with the detected and reference steps.
"""

from __future__ import annotations

import sys

from pdr_lib.cli.main import (
    InputError,
    check_figure_output,
    check_outputs,
    print_json,
    recording_inputs,
    report_placement,
    report_repairs,
)
from pdr_lib.evaluation.accuracy import placement_warning, steps_accuracy, steps_lines
from pdr_lib.io.recording import ensure_uniform, read_recording
from pdr_lib.steps import METHODS, ORIGINS
from pdr_lib.steps.selection import DEFAULTS, placement_of
from pdr_lib.steps.vertical import MODES, UPRIGHT_TOLERANCE_DEG, tilt_deg

NAME = "steps"
HELP = "Detect steps: the five methods of thesis ch. 2 and two modern ones (default: measured best)."


def add_arguments(parser):
    parser.add_argument("recording", help="a recording CSV (with its optional .json sidecar)")
    parser.add_argument("--method", default="auto", choices=["auto", *METHODS],
                        help="auto: by the placement, the sidecar's or inferred (phones zero-crossing,"
                             " waist band-peaks, feet combined; as pdr track); peak … combined are thesis"
                             " 2.1–2.5, the band-peaks pair is modern (not in the thesis)")
    parser.add_argument("--vertical", default="auto", choices=MODES,
                        help="auto: project on the estimated gravity (any orientation; default); "
                             "z: the sensor's z axis is vertical (the thesis's assumption)")
    parser.add_argument("--repair", action="store_true",
                        help="drop rows with missing values or repeated times")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    parser.add_argument("--plot", metavar="OUT.png",
                        help="draw the vertical acceleration with detected and reference steps into OUT.png")


def run(args) -> int:
    check_outputs([("--plot", args.plot)], recording_inputs(args.recording))
    check_figure_output(args.plot, "--plot")
    recording = read_recording(args.recording, repair=args.repair)
    if len(recording.t) < 10:
        raise InputError(f"{recording.path}: only {len(recording.t)} samples, too few to detect steps")
    uniform = ensure_uniform(recording)
    report_repairs(uniform)
    tilt = tilt_deg(uniform.acc)
    if args.vertical == "z" and tilt > UPRIGHT_TOLERANCE_DEG:
        print(f"pdr: warning: {recording.path}: the sensor is tilted {tilt:.0f}° from upright; "
              "--vertical auto projects on gravity", file=sys.stderr)
    method, guess = args.method, None
    if method == "auto":
        guess = placement_of(uniform)
        method = DEFAULTS[guess.group]
    warning = placement_warning(method, recording.meta)
    if warning:
        print(f"pdr: warning: {recording.path}: {warning}", file=sys.stderr)
    detector = METHODS[method]()
    try:
        events = detector.detect(uniform, vertical=args.vertical)
    except ValueError as error:  # e.g. a rate too low for the method's filters
        raise InputError(f"{recording.path}: {error}") from None
    times = [round(float(t), 6) for t in events.times]
    accuracy = steps_accuracy(events.times, uniform)
    if args.plot:
        from pdr_lib.plots.command_line import steps_figure, write_plot
        from pdr_lib.steps.vertical import vertical_acceleration

        vertical = vertical_acceleration(uniform.acc, uniform.rate_hz, args.vertical)
        title = f"{recording.path.name}: {len(times)} steps by {method} ({ORIGINS[method]})"
        fig = steps_figure(uniform.t, vertical, events.times, recording.truth.get("step_times", []), title)
        write_plot(fig, args.plot, source=f"pdr steps --method {method} {recording.path.name}")
    if guess is not None:
        report_placement(recording, guess)  # after the plot is written: a refusal stays one line
    if args.json:
        out = {"method": method, "n_steps": len(times), "step_times": times}
        if accuracy is not None:
            out["accuracy"] = accuracy
        print_json(out)
        return 0
    print(f"{recording.path}: {len(times)} steps by {method} ({ORIGINS[method]}), "
          f"{uniform.rate_hz:.3f} Hz, vertical {args.vertical} (tilt {tilt:.0f}°)")
    if times:
        print(f"  first {times[0]:.3f} s, last {times[-1]:.3f} s")
    for line in steps_lines(accuracy) if accuracy is not None else []:
        print(line)
    if args.plot:
        print(f"  plot: {args.plot}")
    return 0
