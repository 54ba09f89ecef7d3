"""``pdr record --compass DEV --accel DEV --out OUT.csv``: record the belt's devices to a file.

DEV is a port name (``/dev/ttyUSB0``, ``COM3``, a pty from ``pdr emulate``) or a pyserial URL
(``socket://host:port``). Rows are written and flushed as they come, after the sidecar, so the file
is valid at every moment. Stops with exit 0 when ``--duration`` has passed, when both devices have
been silent for ``--idle`` seconds, or on Ctrl-C; with exit 1 and one line on stderr when a device
disappears and is not back within ``--reconnect`` seconds (the file keeps every row read so far).
"""

from __future__ import annotations

import math
import signal
import sys

from pdr_lib.cli.main import (
    InputError,
    check_new_recording,
    check_output_path,
    check_outputs,
    print_json,
    recording_outputs,
)
from pdr_lib.io.option_types import option_in

NAME = "record"
HELP = "Record the HMR3300 compass and the H48C accelerometer from serial ports (or emulators) to a file."


def add_device_arguments(parser, compass_required: bool = False):
    parser.add_argument("--compass", required=compass_required, metavar="DEV",
                        help="the compass's port or pyserial URL (omit: accelerometer only)")
    parser.add_argument("--accel", required=True, metavar="DEV", help="the accelerometer's port or URL")
    parser.add_argument("--compass-mode", choices=("heading", "magnetometer"), default="heading",
                        help="heading: heading, pitch, roll; magnetometer: the raw field mx, my, mz "
                             "(sends *M)")
    parser.add_argument("--compass-order", default="heading,pitch,roll",
                        help="field order of the compass's sentences (the sources disagree)")
    parser.add_argument("--mag-counts-per-uT", type=float, default=10.0, metavar="C",
                        help="magnetometer counts per µT (unconfirmed for the HMR3300)")
    parser.add_argument("--accel-axes", default="x,y,z",
                        help="the module's axes in the body frame x forward, y left, z up (e.g. x,-y,-z)")
    parser.add_argument("--reconnect", type=float, default=3.0, metavar="S",
                        help="wait S seconds for a lost device to come back")


def device_specs(args):
    from pdr_lib.devices.h48c import AccelFormat
    from pdr_lib.devices.hmr3300 import COUNTS_PER_UT, CompassFormat
    from pdr_lib.devices.recorder import DeviceSpec

    scale = args.mag_counts_per_uT if args.mag_counts_per_uT is not None else COUNTS_PER_UT
    check_record_out(args)
    try:
        if not (math.isfinite(scale) and scale > 0):
            raise ValueError(f"--mag-counts-per-uT must be a positive number, got {scale}")
        compass_format = CompassFormat(order=tuple(n.strip() for n in args.compass_order.split(",")),
                                       mode=args.compass_mode, counts_per_uT=scale)
        accel_format = AccelFormat(axes=tuple(a.strip() for a in args.accel_axes.split(",")))
    except ValueError as error:
        raise InputError(str(error).replace("order", "--compass-order").replace("axes", "--accel-axes", 1)) \
            from None
    if not (math.isfinite(args.reconnect) and args.reconnect >= 0):
        raise InputError(f"--reconnect must be a number of seconds ≥ 0, got {args.reconnect}")
    compass = DeviceSpec(args.compass, compass_format) if args.compass else None
    return compass, DeviceSpec(args.accel, accel_format)


def check_record_out(args) -> None:
    """``--out`` of ``pdr record`` and ``pdr live``: not a device read, a new ``NAME.csv`` (and
    ``NAME.json``) unless ``--force``."""
    out = getattr(args, "out", None)
    if out is None:
        return
    check_output_path(out, "--out")  # a folder that is missing, a directory: said first
    check_new_recording(out, getattr(args, "force", False))
    check_outputs(recording_outputs("--out", out),
                  [("the --compass device", args.compass), ("the --accel device", args.accel)])


def add_arguments(parser):
    add_device_arguments(parser)
    parser.add_argument("--out", required=True,
                        help="output NAME.csv; its sidecar NAME.json is written beside it (neither may exist"
                             " unless --force)")
    parser.add_argument("--force", action="store_true",
                        help="replace an existing --out recording and its sidecar")
    parser.add_argument("--duration", type=float, metavar="S", help="stop after S seconds")
    parser.add_argument("--idle", type=float, default=2.0, metavar="S",
                        help="stop when both devices have been silent for S seconds")
    parser.add_argument("--rate", type=float, metavar="HZ",
                        help="thin a faster accelerometer to HZ rows per second (default: every sample)")
    parser.add_argument("--declination", type=option_in("declination_deg"), metavar="DEG",
                        help="magnetic declination east positive, written to the sidecar for pdr track")
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    parser.add_argument("--quiet", action="store_true", help="no messages about devices lost and back")


def what_arrived(counts: dict) -> str:
    """Each device's readings and the lines it dropped, by reason, in words: why no row was made."""
    parts = []
    for device, tally in counts.items():
        if device == "merger":
            continue
        dropped = ", ".join(f"{n} {reason.replace('_', ' ')}" for reason, n in tally.items()
                            if reason != device)
        parts.append(f"{device} {tally.get(device, 0)} readings"
                     + (f" (dropped: {dropped})" if dropped else ""))
    return "; ".join(parts) + " — check the device and its --compass-mode/--compass-order/--accel-axes"


def check_seconds(name, value, allow_none=True):
    if value is None and allow_none:
        return
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"--{name} must be a positive number of seconds, got {value}")


def interrupt_on_sigterm() -> None:
    """SIGTERM stops a recording like Ctrl-C: the file is closed with its summary."""
    def handler(*_):
        raise KeyboardInterrupt
    signal.signal(signal.SIGTERM, handler)


def run(args) -> int:
    from pdr_lib.devices.recorder import record_to_file
    from pdr_lib.io.files import WriteError

    compass, accel = device_specs(args)
    check_seconds("duration", args.duration)
    check_seconds("idle", args.idle, allow_none=False)
    if args.rate is not None and not (math.isfinite(args.rate) and args.rate > 0):
        raise InputError(f"--rate must be a positive number of Hz, got {args.rate}")

    def say(event, t):
        if not args.quiet and event.kind in ("lost", "back"):
            print(f"pdr: {event.device} {event.kind} at t = {t:.2f} s"
                  + (f" ({event.detail})" if event.detail else ""), file=sys.stderr)

    interrupt_on_sigterm()
    try:
        result = record_to_file(args.out, accel, compass, declination_deg=args.declination,
                                duration_s=args.duration, idle_s=args.idle, reconnect_s=args.reconnect,
                                rate_hz=args.rate, on_event=say)
    except WriteError:  # the sidecar: its own path named
        raise
    except OSError as error:
        raise InputError(f"cannot write {args.out}: {error.strerror}") from None
    summary = {"file": str(args.out), "stop": result.stop, "rows": result.rows,
               "duration_s": round(result.duration_s, 3), "counts": result.counts}
    if result.stop == "unavailable":
        raise InputError(result.message)
    if not result.ok:
        print(f"pdr: error: {result.message}; {args.out} holds {result.rows} rows", file=sys.stderr)
        return 1
    if result.rows == 0:  # devices that sent only what cannot be read: no recording, whatever stopped it
        raise InputError(f"{args.out}: no row recorded in {result.duration_s:.1f} s ({result.stop}): "
                         f"{what_arrived(result.counts)}")
    if args.json:
        print_json(summary)
    else:
        print(f"{args.out}: {result.rows} rows in {result.duration_s:.1f} s (stopped: {result.stop})")
    return 0
