"""``pdr live``: the live view outside JupyterLab — from the devices, or a replayed recording.

``pdr live --compass DEV --accel DEV [--out OUT.csv]`` reads the devices as ``pdr record`` does
(and records too with ``--out``); ``pdr live --replay REC.csv [--speed X]`` replays a file. Where it
draws (``--view``): ``window`` (a matplotlib window: needs a screen and an interactive backend),
``terminal`` (one line per step, then the status), or ``auto`` (default: the window if there is a
screen, else the terminal). ``--png PATH`` also writes the figure to PATH every ``--every``
seconds, atomically — on a machine without a screen, open it in any image viewer.
"""

from __future__ import annotations

import math
import queue
import sys
import threading

from pdr_lib.cli.commands.record import check_record_out, check_seconds, device_specs, interrupt_on_sigterm
from pdr_lib.cli.main import (
    InputError,
    check_figure_output,
    check_outputs,
    recording_inputs,
    recording_outputs,
)
from pdr_lib.io.option_types import option_in
from pdr_lib.io.recording import read_recording
from pdr_lib.length import models as length_models

NAME = "live"
HELP = "Watch the track grow (steps, heading) from the devices or a replayed recording."


def add_arguments(parser):
    parser.add_argument("--replay", metavar="REC.csv", help="replay a recording instead of reading devices")
    parser.add_argument("--speed", default="1", metavar="X",
                        help="replay speed (1 = real time; 'max': as fast as drawn)")
    parser.add_argument("--compass", metavar="DEV", help="the compass's port or pyserial URL")
    parser.add_argument("--accel", metavar="DEV", help="the accelerometer's port or URL")
    parser.add_argument("--out", metavar="OUT.csv", help="with devices: also record to this file (and its"
                                                         " .json sidecar; neither may exist unless --force)")
    parser.add_argument("--force", action="store_true", help="replace an existing --out recording")
    parser.add_argument("--view", choices=("auto", "window", "terminal"), default="auto",
                        help="where to draw (auto: a window if there is a screen, else the terminal)")
    parser.add_argument("--png", metavar="PATH", help="also write the figure to PATH at every frame")
    parser.add_argument("--every", type=float, default=1.0, metavar="S",
                        help="seconds of data between frames")
    parser.add_argument("--rate", type=float, default=20.0, metavar="HZ",
                        help="with devices: the accelerometer's rate the tracker is set for")
    parser.add_argument("--declination", type=option_in("declination_deg"), metavar="DEG",
                        help="magnetic declination, east positive (default: the replay's sidecar, else 0)")
    parser.add_argument("--idle", type=float, default=2.0, metavar="S",
                        help="with devices: stop when both have been silent for S seconds")
    parser.add_argument("--reconnect", type=float, default=3.0, metavar="S",
                        help="with devices: wait S seconds for a lost device to come back")
    parser.add_argument("--profile", help="a person's profile (pdr calibrate): their step-length model")
    parser.add_argument("--model", choices=length_models.MODELS,
                        help=f"step-length model, uncalibrated "
                             f"(default: {length_models.DEFAULT_MODEL}, as pdr track)")
    parser.add_argument("--height", type=option_in("height_m"), metavar="M",
                        help="the walker's height [m], sizing the uncalibrated model (default 1.70)")
    parser.add_argument("--K", type=option_in("K"), default=None, help="Weinberg's K instead of a model")
    parser.add_argument("--K-units", choices=length_models.UNITS, default="g",
                        help="unit of ΔA that K belongs to")
    # As pdr track without options: its detector and turn shortening; the devices' formats are
    # pdr record's defaults (record with pdr record to change them).
    parser.set_defaults(detector=None, no_turn_shortening=False, compass_mode="heading",
                        compass_order="heading,pitch,roll", mag_counts_per_uT=None,
                        accel_axes="x,y,z")


def views_for(args, live, figure_factory):
    from pdr_lib.devices.live import PngView, TerminalView, WindowView, interactive_backend

    views = []
    window = args.view in ("auto", "window") and interactive_backend() is not None
    if args.view == "window" and not window:
        raise InputError("--view window: no screen or no interactive matplotlib backend here "
                         "(use --view terminal, with --png PATH for pictures)")
    figure = figure_factory(window) if (window or args.png) else None
    if window:
        views.append(WindowView(figure))
    else:
        views.append(TerminalView(live))
    if args.png:
        views.append(PngView(figure, args.png))
    return views


def run(args) -> int:
    from pdr_lib.cli.commands.emulate import parse_speed
    from pdr_lib.cli.commands.track import step_config
    from pdr_lib.devices.live import LiveFigure, LiveTrack, chunk_of, replay_chunks
    from pdr_lib.devices.live import run as run_live
    from pdr_lib.track.params import TrackerParams

    check_seconds("every", args.every, allow_none=False)
    check_outputs([("--png", args.png), *recording_outputs("--out", args.out)],
                  [*recording_inputs(args.replay), ("the --profile file", args.profile),
                   ("the --compass device", args.compass), ("the --accel device", args.accel)])
    check_figure_output(args.png, "--png")
    check_record_out(args)
    if args.K is not None and not (math.isfinite(args.K) and args.K > 0):
        raise InputError(f"--K must be a positive number, got {args.K}")
    config = step_config(args)  # the step-length model and detector pdr track would use
    sizing = {"model": config.model, "detector": config.detector(),
              "params": TrackerParams(turn_half_deg=config.turn_half_deg)}
    if args.replay:
        if args.compass or args.accel:
            raise InputError("give either --replay REC.csv or --compass/--accel devices, not both")
        recording = read_recording(args.replay)
        config = step_config(args, recording=recording)  # as pdr track: detector and height for the recording
        sizing = {**sizing, "model": config.model, "detector": config.detector(recording)}
        options = dict(sizing)
        if args.declination is not None:
            options["declination_deg"] = args.declination
        try:
            live = LiveTrack.for_recording(recording, **options)
        except ValueError as error:
            raise InputError(f"{recording.path}: {error}") from None
        truth = None
        if recording.truth.get("checkpoints"):
            points = recording.truth["checkpoints"]
            truth = ([p["x"] for p in points], [p["y"] for p in points])

        def make_figure(window):
            return LiveFigure(live, title=f"live: replay of {recording.name}", truth_xy=truth, window=window)

        views = views_for(args, live, make_figure)
        interrupt_on_sigterm()
        try:
            run_live(live, replay_chunks(recording, speed=parse_speed(args.speed)), views, args.every)
        except KeyboardInterrupt:
            pass
        return 0
    if not args.accel:
        raise InputError("give --replay REC.csv, or --accel DEV (and --compass DEV) for live devices")
    if not args.compass:  # the track needs a heading (pdr record takes the accelerometer alone)
        raise InputError("--accel without --compass: the live track needs the compass's heading "
                         "(pdr record --accel DEV records the accelerometer alone)")
    if not (math.isfinite(args.rate) and args.rate > 0):
        raise InputError(f"--rate must be a positive number of Hz, got {args.rate}")
    return _run_devices(args, LiveFigure, LiveTrack, chunk_of, run_live, sizing)


def _run_devices(args, LiveFigure, LiveTrack, chunk_of, run_live, sizing) -> int:
    """The session (reader threads, merger, optional file) in a thread; the view in this one."""
    from pdr_lib.devices.recorder import record, record_to_file
    from pdr_lib.io.files import WriteError

    compass, accel = device_specs(args)
    columns = _columns(compass)
    rows_queue, stop, outcome, done = queue.Queue(maxsize=1000), threading.Event(), {}, object()

    def say(event, t):
        if event.kind in ("lost", "back"):
            print(f"pdr: {event.device} {event.kind} at t = {t:.2f} s", file=sys.stderr)

    def session():
        options = {"idle_s": args.idle, "reconnect_s": args.reconnect, "stop_event": stop, "on_event": say}
        try:
            if args.out:
                outcome["result"] = record_to_file(args.out, accel, compass, declination_deg=args.declination,
                                                   extra_sinks=(rows_queue.put,), **options)
            else:
                outcome["result"] = record(accel, compass, sinks=(rows_queue.put,), **options)
        except OSError as error:  # the sidecar's WriteError names itself
            outcome["error"] = str(error) if isinstance(error, WriteError) else \
                f"cannot write {args.out}: {error.strerror}"
        finally:
            rows_queue.put(done)

    def chunks():
        while (rows := rows_queue.get()) is not done:
            yield chunk_of(columns, rows)

    live = LiveTrack(columns, args.rate, declination_deg=args.declination or 0.0, **sizing)
    views = views_for(args, live, lambda window: LiveFigure(live, title="live: devices", window=window))
    interrupt_on_sigterm()
    thread = threading.Thread(target=session, daemon=True)
    thread.start()
    try:
        run_live(live, chunks(), views, args.every)
    except KeyboardInterrupt:
        stop.set()
    thread.join(10)
    if "error" in outcome:
        raise InputError(outcome["error"])
    result = outcome.get("result")
    if result is not None and result.stop == "unavailable":
        raise InputError(result.message)
    if result is not None and not result.ok:
        print(f"pdr: error: {result.message}", file=sys.stderr)
        return 1
    return 0


def _columns(compass):
    from pdr_lib.devices.reader import COMPASS_COLUMNS

    mode = compass.format.mode if compass is not None else None
    return ("t", "ax", "ay", "az", *COMPASS_COLUMNS[mode])
