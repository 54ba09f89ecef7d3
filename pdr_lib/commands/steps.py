"""``pdr steps REC.csv [--method NAME] [--json]``: detect the steps of a recording (thesis ch. 2).

The default ``--method auto`` is the detector measured best over all of ``data/`` for the
placement the sidecar states (:mod:`pdr_lib.steps.selection`): band-peaks inside walking bouts for
a phone (or an unknown placement), band-peaks at the waist, the thesis's 2-axis method on a foot.
Prints ``{"method", "n_steps", "step_times"}`` with ``--json`` (times in s on the recording's own
clock). Resampling of an irregular recording and any ``--repair`` are
reported on stderr, as is a tilted sensor read with ``--vertical z``.
"""

from __future__ import annotations

import sys

from ..cli import InputError, print_json, report_repairs
from ..recording import ensure_uniform, read_recording
from ..steps import METHODS, ORIGINS
from ..steps.selection import method_for
from ..vertical import MODES, UPRIGHT_TOLERANCE_DEG, tilt_deg

NAME = "steps"
HELP = "Detect steps: the five methods of thesis ch. 2 and a modern one (default: measured best)."


def add_arguments(parser):
    parser.add_argument("recording", help="a recording CSV (with its optional .json sidecar)")
    parser.add_argument("--method", default="auto", choices=["auto", *METHODS],
                        help="detector: auto (by the sidecar's placement: phones band-peaks-bouts, "
                             "waist band-peaks, feet combined), "
                             + ", ".join(f"{n} ({ORIGINS[n]})" for n in METHODS))
    parser.add_argument("--vertical", default="auto", choices=MODES,
                        help="auto: project on the estimated gravity (any orientation; default); "
                             "z: the sensor's z axis is vertical (the thesis's assumption)")
    parser.add_argument("--repair", action="store_true",
                        help="drop rows with missing values or repeated times")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of text")


def run(args) -> int:
    recording = read_recording(args.recording, repair=args.repair)
    if len(recording.t) < 10:
        raise InputError(f"{recording.path}: only {len(recording.t)} samples, too few to detect steps")
    uniform = ensure_uniform(recording)
    report_repairs(uniform)
    tilt = tilt_deg(uniform.acc)
    if args.vertical == "z" and tilt > UPRIGHT_TOLERANCE_DEG:
        print(f"pdr: warning: {recording.path}: the sensor is tilted {tilt:.0f}° from upright; "
              "--vertical auto projects on gravity", file=sys.stderr)
    method = method_for(recording) if args.method == "auto" else args.method
    detector = METHODS[method]()
    try:
        events = detector.detect(uniform, vertical=args.vertical)
    except ValueError as error:  # e.g. a rate too low for the method's filters
        raise InputError(f"{recording.path}: {error}") from None
    times = [round(float(t), 6) for t in events.times]
    if args.json:
        print_json({"method": method, "n_steps": len(times), "step_times": times})
        return 0
    print(f"{recording.path}: {len(times)} steps by {method} ({ORIGINS[method]}), "
          f"{uniform.rate_hz:.3f} Hz, vertical {args.vertical} (tilt {tilt:.0f}°)")
    if times:
        print(f"  first {times[0]:.3f} s, last {times[-1]:.3f} s")
    return 0
