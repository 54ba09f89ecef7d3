"""Emulators of the HMR3300 compass and the H48C accelerometer on pseudo-terminals.

Each emulated device is a pty pair: the emulator writes on the master side, a reader opens the
slave side (``/dev/pts/N``) exactly as it would open ``/dev/ttyUSB0`` — pyserial, baud rate and all
(the baud rate of a pty is not enforced). What they send is a recording replayed on its own
clock: the accelerometer one line per row at the row's time, the compass at its 8 Hz with the
recording's latest ``heading, pitch, roll`` (or, without those columns, a tilt-compensated
heading from ``mx, my, mz``), both divided by ``speed`` (``speed=None``: as fast as the reader
takes them). The compass answers ``*S`` (output off/on), ``*Q`` (one reading), ``*H``/``*M``
(heading / magnetometer mode) and anything else with ``#I``, as the real one does.

Streaming starts when a reader has opened every port (a pty drops what is written before), or
one of them for a second (a reader of one device); after the recording the ports stay open and
silent, like devices at rest, until the reader has closed them all for a second. Faults on
demand, each for one device (``compass.`` / ``accel.``) or both:

==========================  ===============================================================
``drop:P``                  each line lost with probability P
``garble:P``                each line, with probability P, has a byte replaced by a random one
``pause:T+D``               silent from stream time T for D seconds (lines not sent)
``disconnect:T``            the port closes at T for good (the reader sees the device vanish)
``disconnect:T+D``          … and a new port opens D seconds later (behind ``link`` paths)
==========================  ===============================================================

Randomness only from ``numpy.random.default_rng(seed)``. Units: s; the recording's (m/s², deg, µT).
"""

from __future__ import annotations

import errno
import os
import select
import threading
import time
import tty
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pdr_lib.conventions import heading_from_magnetometer
from pdr_lib.devices.h48c import DEFAULT_FORMAT as ACCEL_FORMAT
from pdr_lib.devices.h48c import AccelFormat, accel_sentence
from pdr_lib.devices.hmr3300 import DEFAULT_FORMAT as COMPASS_FORMAT
from pdr_lib.devices.hmr3300 import RATE_HZ as COMPASS_RATE_HZ
from pdr_lib.devices.hmr3300 import CompassFormat, heading_sentence, magnetometer_sentence
from pdr_lib.io.recording import Recording
from pdr_lib.signal.filters import gravity_estimate

DEVICES = ("compass", "accel")
FAULT_KINDS = ("drop", "garble", "pause", "disconnect")
#: After a reader opens a port, wait this long before writing (pyserial flushes input on open).
SETTLE_S = 0.15
#: With only one port opened, start streaming after this long (a reader of one device).
ONE_PORT_GRACE_S = 1.0
#: The reader has gone when every port has been closed this long.
CLOSED_FOR_S = 1.0
#: At full speed, lines are written in blocks of about this many bytes.
MAX_SPEED_BLOCK = 1024


class FaultError(ValueError):
    """A --fault that cannot be parsed."""


@dataclass(frozen=True)
class Fault:
    device: str  # "compass", "accel"
    kind: str
    value: float  # probability, or start time [s]
    length: float | None = None  # duration [s] of a pause / of a disconnect before the port returns


def parse_fault(text: str) -> list[Fault]:
    """``[compass.|accel.]kind:args`` → one fault per device it applies to."""
    devices, spec = DEVICES, text.strip()
    head, dot, rest = spec.partition(".")
    if dot and head in DEVICES:
        devices, spec = (head,), rest
    kind, colon, args = spec.partition(":")
    if kind not in FAULT_KINDS or not colon:
        raise FaultError(f"--fault {text!r}: expected [compass.|accel.]KIND:ARGS, KIND one of "
                         f"{', '.join(FAULT_KINDS)} (e.g. drop:0.05, pause:3+1.5, accel.disconnect:4)")
    try:
        start, plus, length = args.partition("+")
        value, length = float(start), (float(length) if plus else None)
    except ValueError:
        raise FaultError(f"--fault {text!r}: {args!r} is not a number (or T+D)") from None
    bad_length = length is not None and not (np.isfinite(length) and length >= 0)
    if not np.isfinite(value) or value < 0 or bad_length:
        raise FaultError(f"--fault {text!r}: times and probabilities must be finite and ≥ 0")
    if kind in ("drop", "garble"):
        if length is not None or value > 1:
            raise FaultError(f"--fault {text!r}: {kind} takes one probability between 0 and 1")
    elif kind == "pause" and length is None:
        raise FaultError(f"--fault {text!r}: pause takes T+D (start and duration in s)")
    return [Fault(device, kind, value, length) for device in devices]


class PtyPort:
    """One emulated device's port: a pty whose slave a reader opens; optional stable ``link``."""

    def __init__(self, link: Path | None = None):
        self.link = Path(link) if link is not None else None
        self.master = None
        self.closed_for_good = False
        #: Whether the emulator is stopping: a write waiting for a reader that does not read gives up.
        self.stopping = lambda: False
        self._open()

    def _open(self) -> None:
        master, slave = os.openpty()
        tty.setraw(slave)  # no echo, no CR/LF translation: bytes pass as they are
        self.device = os.ttyname(slave)
        os.close(slave)  # the reader's open() is the only one: its close is visible here (POLLHUP)
        os.set_blocking(master, False)  # a full buffer waits in write(), where a stop is seen
        self.master = master
        self._poll = select.poll()
        self._poll.register(master, select.POLLIN | select.POLLHUP)
        if self.link is not None:
            temporary = self.link.with_name(self.link.name + ".new")
            temporary.unlink(missing_ok=True)
            temporary.symlink_to(self.device)
            os.replace(temporary, self.link)

    @property
    def path(self) -> str:
        return str(self.link) if self.link is not None else self.device

    def _flags(self) -> int:
        if self.master is None:
            return select.POLLHUP
        flags = 0
        for _, bits in self._poll.poll(0):
            flags |= bits
        return flags

    def connected(self) -> bool:
        """A reader holds the slave open."""
        return not self._flags() & select.POLLHUP

    def write(self, data: bytes) -> bool:
        """Send ``data`` if a reader is there (blocking while its buffer is full); False if not."""
        if self.master is None or not self.connected():
            return False
        view = memoryview(data)
        try:
            while view:
                try:
                    view = view[os.write(self.master, view):]
                except BlockingIOError:  # the reader is not reading: wait for room, but not past a stop
                    if self.stopping():
                        return False
                    select.select([], [self.master], [], 0.05)
        except OSError as error:
            if error.errno in (errno.EIO, errno.EBADF):
                return False
            raise
        return True

    def read_available(self) -> bytes:
        """What the reader has written to the device (commands), without waiting."""
        if self.master is None or not self._flags() & select.POLLIN:
            return b""
        try:
            return os.read(self.master, 1024)
        except OSError:
            return b""

    def close(self, for_good: bool = True) -> None:
        if self.master is not None:
            os.close(self.master)
            self.master = None
        self.closed_for_good = for_good

    def reopen(self) -> None:
        self.close(for_good=False)
        self._open()


class CompassDevice:
    """The HMR3300's behaviour: output on/off, mode, and replies to commands."""

    def __init__(self, fmt: CompassFormat = COMPASS_FORMAT, has_magnetometer: bool = True):
        self.format, self.has_magnetometer = fmt, has_magnetometer
        self.running, self.mode = True, "heading"
        self._pending = b""

    def sentence(self, values: dict) -> bytes:
        if self.mode == "magnetometer":
            return magnetometer_sentence(values["mx"], values["my"], values["mz"], self.format)
        return heading_sentence(values["heading"], values["pitch"], values["roll"], self.format)

    def commands(self, data: bytes, values: dict) -> bytes:
        """Replies to the commands in ``data`` (``*X`` CR LF each)."""
        *complete, self._pending = (self._pending + data).split(b"\n")
        self._pending = self._pending[-64:]
        replies = b""
        for line in complete:
            command = line.strip().upper()
            if not command:
                continue
            if command == b"*S":
                self.running = not self.running
            elif command == b"*Q":
                replies += self.sentence(values)
            elif command == b"*H":
                self.mode = "heading"
            elif command == b"*M" and self.has_magnetometer:
                self.mode = "magnetometer"
            else:
                replies += b"#I\r\n"
        return replies


def compass_values(recording: Recording) -> dict[str, np.ndarray]:
    """Per row: heading, pitch, roll [deg] (the compass columns, or from the magnetometer) and mx..mz."""
    samples = recording.samples
    n = len(samples)
    values = {}
    has_mag = all(c in samples for c in ("mx", "my", "mz"))
    if "heading" in samples:
        values["heading"] = samples["heading"].to_numpy(dtype=float)
    elif has_mag:
        acc = samples[["ax", "ay", "az"]].to_numpy(dtype=float)
        gravity = gravity_estimate(acc, recording.rate_hz, 1.0)  # ~1 s of accelerometer leaves gravity
        mag = samples[["mx", "my", "mz"]].to_numpy(dtype=float)
        values["heading"] = heading_from_magnetometer(mag, gravity)
    else:
        raise ValueError("the compass needs a 'heading' column or 'mx, my, mz'")
    for name in ("pitch", "roll"):
        values[name] = samples[name].to_numpy(dtype=float) if name in samples else np.zeros(n)
    if has_mag:
        for name in ("mx", "my", "mz"):
            values[name] = samples[name].to_numpy(dtype=float)
    return values


def schedule(t: np.ndarray, repeat: int = 1):
    """Stream times [s from the start] of every (device, row) in time order, ``repeat`` times over.

    The accelerometer sends at each row's time; the compass at 8 Hz, the latest row at each tick.
    """
    t = np.asarray(t, dtype=float) - float(t[0])
    period = float(t[-1]) + (float(np.median(np.diff(t))) if len(t) > 1 else 0.05)
    ticks = np.arange(0.0, t[-1] + 1e-9, 1.0 / COMPASS_RATE_HZ)
    tick_rows = np.searchsorted(t, ticks, side="right") - 1
    times = np.concatenate((t, ticks))
    kinds = np.concatenate((np.ones(len(t), dtype=np.int8), np.zeros(len(ticks), dtype=np.int8)))
    rows = np.concatenate((np.arange(len(t)), tick_rows))
    order = np.lexsort((kinds, times))  # the compass first at equal times
    times, kinds, rows = times[order], kinds[order], rows[order]
    for k in range(int(repeat)):
        offset = k * period
        for s, kind, row in zip((times + offset).tolist(), kinds.tolist(), rows.tolist()):
            yield s, DEVICES[kind], row


class Emulator:
    """Both devices replaying ``recording``; ``run()`` streams and waits (see the module docstring)."""

    def __init__(self, recording: Recording, speed: float | None = 1.0, faults: tuple[Fault, ...] = (),
                 seed: int = 0, repeat: int = 1, link_dir=None, wait_s: float = 30.0,
                 compass_format: CompassFormat = COMPASS_FORMAT, accel_format: AccelFormat = ACCEL_FORMAT):
        if speed is not None and not (np.isfinite(speed) and speed > 0):
            raise ValueError(f"speed must be a positive number, got {speed}")
        if not (np.isfinite(wait_s) and wait_s > 0):  # nan: the wait for a reader would never end
            raise ValueError(f"the wait for a reader must be a positive number of seconds, got {wait_s}")
        self.recording, self.speed, self.faults = recording, speed, tuple(faults)
        self.repeat, self.wait_s = int(repeat), float(wait_s)
        self.rng = np.random.default_rng(seed)
        self.acc = recording.samples[["ax", "ay", "az"]].to_numpy(dtype=float)
        self.compass_values = compass_values(recording)
        self.compass = CompassDevice(compass_format, has_magnetometer="mx" in self.compass_values)
        self.accel_format = accel_format
        link_dir = Path(link_dir) if link_dir is not None else None
        self.ports = {name: PtyPort(link_dir / name if link_dir else None) for name in DEVICES}
        for port in self.ports.values():
            port.stopping = lambda: self._stopping
        self.sent = {name: 0 for name in DEVICES}
        self.dropped = {name: 0 for name in DEVICES}
        self._stopping = False
        self._out = {name: b"" for name in DEVICES}

    def paths(self) -> dict[str, str]:
        return {name: port.path for name, port in self.ports.items()}

    def specs(self):
        """(accelerometer, compass) :class:`~pdr_lib.devices.recorder.DeviceSpec` for these ports."""
        from pdr_lib.devices.recorder import DeviceSpec

        return (DeviceSpec(self.ports["accel"].path, self.accel_format),
                DeviceSpec(self.ports["compass"].path, self.compass.format))

    def stop(self) -> None:
        self._stopping = True

    def close(self) -> None:
        for port in self.ports.values():
            port.close()

    def _values_at(self, row: int) -> dict:
        return {name: float(v[row]) for name, v in self.compass_values.items()}

    def _faults(self, device: str, kind: str):
        return [f for f in self.faults if f.device == device and f.kind == kind]

    def run(self) -> int:
        """Wait for a reader, stream, stay silent until the reader has gone; 0, or 1 if none came."""
        deadline = time.monotonic() + self.wait_s
        first_open = None
        while not all(p.connected() for p in self.ports.values()):
            now = time.monotonic()
            if first_open is None and any(p.connected() for p in self.ports.values()):
                first_open = now
            if first_open is not None and now - first_open >= ONE_PORT_GRACE_S:
                break  # a reader of one device only (e.g. the accelerometer alone)
            if self._stopping or now > deadline:
                return 1
            time.sleep(0.02)
        time.sleep(SETTLE_S)
        start = time.monotonic()
        disconnects = {d: sorted(self._faults(d, "disconnect"), key=lambda f: f.value) for d in DEVICES}
        reopen_at = {}
        last_row = 0
        for s, device, row in schedule(self.recording.t, self.repeat):
            if self._stopping:
                break
            if self.speed is not None:
                self._wait_until(start + s / self.speed, row)
            else:
                self._answer_commands(row)
            last_row = row
            port = self.ports[device]
            while disconnects[device] and s >= disconnects[device][0].value:
                fault = disconnects[device].pop(0)
                if fault.length is None:
                    port.close(for_good=True)
                else:
                    port.close(for_good=False)
                    reopen_at[device] = s + fault.length
            if device in reopen_at and s >= reopen_at[device]:
                port.reopen()
                del reopen_at[device]
            if port.master is None:
                continue
            line = self._line(device, row)
            if line is None or not self._deliver(device, s, line):
                self.dropped[device] += 1
            else:
                self.sent[device] += 1
        return self._rest(last_row)

    def _line(self, device: str, row: int) -> bytes | None:
        if device == "accel":
            return accel_sentence(self.acc[row], fmt=self.accel_format)
        if not self.compass.running:
            return None
        return self.compass.sentence(self._values_at(row))

    def _deliver(self, device: str, s: float, line: bytes) -> bool:
        for fault in self._faults(device, "pause"):
            if fault.value <= s < fault.value + fault.length:
                return False
        for fault in self._faults(device, "drop"):
            if self.rng.random() < fault.value:
                return False
        for fault in self._faults(device, "garble"):
            if self.rng.random() < fault.value:
                data = bytearray(line)
                data[int(self.rng.integers(len(data)))] = int(self.rng.integers(256))
                line = bytes(data)
        if self.speed is None:  # as fast as possible: whole blocks of lines per write, both devices
            self._out[device] += line
            if len(self._out[device]) >= MAX_SPEED_BLOCK:
                self._flush()
            return True
        return self.ports[device].write(line)

    def _flush(self) -> None:
        for device, pending in self._out.items():
            if pending and self.ports[device].master is not None:
                self.ports[device].write(pending)
            self._out[device] = b""

    def _answer_commands(self, row: int) -> None:
        port = self.ports["compass"]
        data = port.read_available()
        if data:
            reply = self.compass.commands(data, self._values_at(row))
            if reply:
                port.write(reply)

    def _wait_until(self, when: float, row: int) -> None:
        while not self._stopping:  # a stop (SIGTERM, the end of ``emulated``) ends any wait
            self._answer_commands(row)
            left = when - time.monotonic()
            if left <= 0:
                return
            time.sleep(min(left, 0.02))

    def _rest(self, row: int) -> int:
        """Open and silent until every port has been closed by the reader for CLOSED_FOR_S."""
        self._flush()
        closed_since = None
        while not self._stopping:
            self._answer_commands(row)
            if any(p.master is not None and p.connected() for p in self.ports.values()):
                closed_since = None
            elif closed_since is None:
                closed_since = time.monotonic()
            elif time.monotonic() - closed_since >= CLOSED_FOR_S:
                break
            time.sleep(0.05)
        self.close()
        return 0


class emulated:
    """``with emulated(recording, speed=2) as devices:`` — an :class:`Emulator` running in a thread.

    ``devices.paths()`` are the two ports; ``devices.specs()`` the recorder's
    :class:`~pdr_lib.devices.recorder.DeviceSpec` pair (accelerometer, compass). Leaving the block
    stops the emulator and closes its ports.
    """

    def __init__(self, recording: Recording, **options):
        self.emulator = Emulator(recording, **options)
        self._thread = threading.Thread(target=self.emulator.run, name="pdr-emulator", daemon=True)

    def __enter__(self) -> Emulator:
        self._thread.start()
        return self.emulator

    def __exit__(self, *exc) -> None:
        self.emulator.stop()
        self._thread.join(5.0)
        self.emulator.close()
