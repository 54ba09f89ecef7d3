"""``pdr emulate REC.csv``: the HMR3300 compass and the H48C accelerometer on pseudo-terminals.

Prints one JSON line ``{"compass": "/dev/pts/N", "accel": "/dev/pts/M"}`` first (flushed), waits
for a reader to open both, replays the recording in real time (``--speed``), then keeps both ports
open and silent until the reader has closed them, and exits 0 (1 if no reader came within
``--wait`` seconds). See :mod:`pdr_lib.devices.emulator` for the faults.
"""

from __future__ import annotations

import json
import math
import signal
import sys
from pathlib import Path

from pdr_lib.cli.main import InputError, check_outputs, recording_inputs
from pdr_lib.io.option_types import float_in
from pdr_lib.io.recording import read_recording

NAME = "emulate"
HELP = "Emulate the compass and accelerometer on pseudo-terminals, replaying a recording (no hardware)."
#: Replay speeds accepted: a hundred times slower to ten thousand times faster than real time (slower
#: than that, one sample of a 20 Hz file would take over 5 s to come).
SPEED_RANGE = (0.01, 10_000.0)
#: The longest wait for a reader, and the most replays back to back: a day each way.
MAX_WAIT_S = 86_400.0
MAX_REPEAT = 10_000


def add_arguments(parser):
    parser.add_argument("recording", help="a recording CSV: ax, ay, az and heading (or mx, my, mz)")
    parser.add_argument("--speed", default="1", metavar="X",
                        help="replay X times faster than real time "
                             f"({SPEED_RANGE[0]:g} to {SPEED_RANGE[1]:g}), or 'max' for as fast as read")
    parser.add_argument("--fault", action="append", default=None, metavar="SPEC",
                        help="[compass.|accel.]drop:P | garble:P | pause:T+D | disconnect:T[+D] (repeatable)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the drop and garble faults")
    parser.add_argument("--repeat", type=int, default=1,
                        help=f"replay the recording N times back to back (1 to {MAX_REPEAT:,})")
    parser.add_argument("--link", metavar="DIR",
                        help="make DIR/compass and DIR/accel links to the ports and print those (stable "
                             "paths across a disconnect:T+D)")
    parser.add_argument("--wait", type=float_in(0.0, MAX_WAIT_S, low_open=True, unit=" s"), default=30.0,
                        metavar="S", help="give up if no reader opens both ports within S seconds "
                                          f"(at most {MAX_WAIT_S:g})")
    parser.add_argument("--compass-order", default="heading,pitch,roll",
                        help="field order of the compass sentences")


def parse_speed(text: str) -> float | None:
    if text.strip().lower() in ("max", "inf"):
        return None
    try:
        speed = float(text)
    except ValueError:
        raise InputError(f"--speed: expected a positive number or 'max', got {text!r}") from None
    low, high = SPEED_RANGE
    if not (math.isfinite(speed) and low <= speed <= high):
        raise InputError(f"--speed must be a number in [{low:g}, {high:g}] or 'max', got {text!r}")
    return speed


def run(args) -> int:
    from pdr_lib.devices.emulator import Emulator, FaultError, parse_fault
    from pdr_lib.devices.hmr3300 import CompassFormat

    speed = parse_speed(args.speed)
    if args.link is not None:  # the two links it makes (DIR/compass, DIR/accel) replace no file it reads
        check_outputs([("--link", Path(args.link) / name) for name in ("compass", "accel")],
                      recording_inputs(args.recording))
    try:
        faults = tuple(f for text in args.fault or () for f in parse_fault(text))
        compass_format = CompassFormat(order=tuple(n.strip() for n in args.compass_order.split(",")))
    except (FaultError, ValueError) as error:
        raise InputError(str(error)) from None
    if not 1 <= args.repeat <= MAX_REPEAT:
        raise InputError(f"--repeat must be 1 to {MAX_REPEAT:,}, got {args.repeat}")
    recording = read_recording(args.recording)
    try:
        emulator = Emulator(recording, speed=speed, faults=faults, seed=args.seed, repeat=args.repeat,
                            link_dir=args.link, wait_s=args.wait, compass_format=compass_format)
    except ValueError as error:
        raise InputError(f"{recording.path}: {error}") from None
    except FileNotFoundError as error:
        raise InputError(f"--link: {error.filename}: no such directory") from None
    signal.signal(signal.SIGTERM, lambda *_: emulator.stop())
    sys.stdout.write(json.dumps(emulator.paths()) + "\n")
    sys.stdout.flush()
    try:
        status = emulator.run()
    except KeyboardInterrupt:
        status = 0
    finally:
        emulator.close()
    if status:
        print(f"pdr: error: no reader opened {emulator.paths()['compass']} and {emulator.paths()['accel']} "
              f"within {args.wait:g} s", file=sys.stderr)
    return status
