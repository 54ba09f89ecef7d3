"""Reading the devices: one thread per serial port, merged into recording rows on the host clock.

:class:`DevicePort` opens a port by name (``/dev/ttyUSB0``, ``COM3``) or any pyserial URL
(``loop://``, ``socket://host:port``, ``rfc2217://…``), feeds what it reads to its parser and puts
the readings, stamped with the host's monotonic clock at the read that completed them, on a queue.
A port that fails (cable pulled, emulator killed) is reported ``lost`` and reopened every
``retry_s`` until it is back (``back``) or ``reconnect_s`` has passed (``gone``: the thread ends).
A pseudo-terminal is the exception: one that closed never comes back, and the system gives its
number (``/dev/pts/N``) to the next terminal any program opens — reopening the name would read
someone else's bytes. So a lost pty is reopened only through a link that has been replaced since
(the emulator's ``--link`` paths, which follow its new port), never by the same name or link.

:class:`RowMerger` turns readings into rows of the recording format (:mod:`pdr_lib.io.recording`):

* the accelerometer paces the rows — each of its samples is one row, at the time it was read;
  none is invented (a missing sample is a gap in ``t``, not a copy);
* the compass (8 Hz) is *held*: each row carries the latest compass reading; rows wait for the
  first one (the accelerometer samples before it are counted, not written);
* ``rate_hz`` (optional) thins a faster accelerometer to that rate, one row per period of a fixed
  grid (its firmware should be set to the rate: thinning without a low-pass aliases);
* times are seconds of the host's ``time.monotonic`` since the session started; samples completed
  by the same read share its time, so each later one is moved 1 µs after the one before (counted
  as ``time_nudged``: at real time rarely, at full replay speed nearly always);
* a row whose held compass value is older than ``stale_s`` (0.5 s) is counted ``compass_stale``
  (a compass that went quiet while the accelerometer goes on).

Units: s, m/s² (``ax, ay, az``, body frame x forward, y left, z up), degrees (``heading`` clockwise
from magnetic north, ``pitch``, ``roll``), µT (``mx, my, mz`` in magnetometer mode).
"""

from __future__ import annotations

import os
import queue
import re
import threading
import time
from collections import Counter
from dataclasses import dataclass, field

import serial

from pdr_lib.devices.h48c import AccelReading, H48CParser
from pdr_lib.devices.hmr3300 import BAUD as COMPASS_BAUD
from pdr_lib.devices.hmr3300 import COMMANDS, CompassReading, HMR3300Parser, MagnetometerReading

#: Read timeout [s]: how often a reading thread looks at its stop flag when the line is quiet.
READ_TIMEOUT_S = 0.05


@dataclass(frozen=True)
class Event:
    """What a reading thread reports: ``kind``: waiting (not yet open), open, data, lost, back, gone."""

    kind: str
    device: str
    t: float
    readings: tuple = ()
    detail: str = ""


class DevicePort:
    """A device on a serial port, read by its own thread; events go to ``events`` (a queue)."""

    def __init__(self, name: str, port, parser, events: queue.Queue, clock=time.monotonic,
                 baud: int = COMPASS_BAUD, reconnect_s: float = 3.0, retry_s: float = 0.2,
                 commands: tuple[bytes, ...] = ()):
        self.name, self.port, self.parser, self.events = name, port, parser, events
        self.clock, self.baud = clock, int(baud)
        self.reconnect_s, self.retry_s = float(reconnect_s), float(retry_s)
        self.commands = tuple(commands)
        self.reconnects = 0
        self.bytes_read = 0
        self.opened = False  # at least once
        #: Why the first open failed (None: it did not, or has not been tried yet).
        self.open_error: str | None = None
        #: Set once the first open has been tried (opened, or failed).
        self.first_attempt = threading.Event()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=f"pdr-{name}", daemon=True)
        self._serial = None

    @property
    def label(self) -> str:
        port = self.port
        return port if isinstance(port, str) else getattr(port, "name", None) or repr(port)

    def start(self) -> DevicePort:
        self._thread.start()
        return self

    def stop(self, timeout: float = 2.0) -> None:
        self._stop.set()
        self._thread.join(timeout)
        self._close()

    def _open(self):
        if not isinstance(self.port, str):
            return self.port  # an open pyserial-like object (tests): no reopening
        return serial.serial_for_url(self.port, baudrate=self.baud, timeout=READ_TIMEOUT_S)

    def _close(self) -> None:
        port, self._serial = self._serial, None
        if port is not None and isinstance(self.port, str):
            try:
                port.close()
            except (OSError, serial.SerialException):
                pass

    def _run(self) -> None:
        lost_at, reason = None, ""
        opened_pty = None  # the pty last opened (see pty_identity), while it is lost
        while not self._stop.is_set():
            try:
                identity = pty_identity(self.port)
                if opened_pty is not None and identity == opened_pty:
                    raise OSError("a closed pseudo-terminal is not reopened by the same name")
                self._serial = self._open()
                opened_pty = identity
            except (OSError, serial.SerialException, ValueError) as error:
                if lost_at is None:  # never opened: say so once, then keep trying like a lost device
                    lost_at, reason = self.clock(), _reason(error)
                    if not self.opened:
                        self.open_error = reason
                        self.first_attempt.set()
                    self._put(Event("waiting", self.name, lost_at, detail=reason))
                if self.clock() - lost_at > self.reconnect_s:
                    self._put(Event("gone", self.name, lost_at, detail=reason))
                    return
                self._stop.wait(self.retry_s)
                continue
            self.parser.resync()
            if lost_at is not None and self.opened:
                self.reconnects += 1
                self._put(Event("back", self.name, self.clock(), detail=f"after {reason}"))
                lost_at = None
            else:
                lost_at, self.opened, self.open_error = None, True, None
                self.first_attempt.set()
                self._put(Event("open", self.name, self.clock()))
            try:
                for command in self.commands:
                    self._serial.write(command)
                self._read_until_stopped()
                return
            except (OSError, serial.SerialException, TypeError, AttributeError) as error:
                # pyserial raises TypeError/AttributeError from a port closed under it.
                lost_at, reason = self.clock(), _reason(error)
                self._put(Event("lost", self.name, lost_at, detail=reason))
                self._close()
                if not isinstance(self.port, str):
                    self._put(Event("gone", self.name, lost_at, detail=reason))
                    return

    def _read_until_stopped(self) -> None:
        port = self._serial
        while not self._stop.is_set():
            data = port.read(max(1, port.in_waiting))
            if not data:
                continue
            t = self.clock()
            self.bytes_read += len(data)
            readings = self.parser.feed(data, t)
            if readings:
                self._put(Event("data", self.name, t, tuple(readings)))

    def _put(self, event: Event) -> None:
        """Wait while the queue is full (the reader is behind: back-pressure, not unbounded memory)."""
        while not self._stop.is_set():
            try:
                self.events.put(event, timeout=0.1)
                return
            except queue.Full:
                continue


_PTY_SLAVE = re.compile(r"/dev/pts/\d+|/dev/ttys\d+")  # Linux, macOS


def pty_identity(name):
    """Which pseudo-terminal ``name`` reaches: ``("pty", path)`` for a pty named directly,
    ``("link", inode, ctime)`` of the symbolic link for one reached through a link (a link that is
    replaced is a new port), None for anything else (a serial device, a URL)."""
    if not isinstance(name, str):
        return None
    try:
        if not _PTY_SLAVE.fullmatch(os.path.realpath(name)):
            return None
        if os.path.islink(name):
            link = os.lstat(name)
            return ("link", link.st_ino, link.st_ctime_ns)
    except (OSError, ValueError):
        return None
    return ("pty", os.path.realpath(name))


def _reason(error: Exception) -> str:
    """The operating system's words (``[Errno 5] Input/output error``), not pyserial's preamble."""
    text = (str(error).strip() or type(error).__name__).splitlines()[0]
    if "[Errno" in text:
        text = text[text.rindex("[Errno"):].split(": '")[0]
    return text[:120]


#: Row columns by compass mode (the accelerometer's three come first).
COMPASS_COLUMNS = {"heading": ("heading", "pitch", "roll"), "magnetometer": ("mx", "my", "mz"), None: ()}


@dataclass
class RowMerger:
    """Readings in arrival order → rows ``(t, ax, ay, az, compass…)``; see the module docstring."""

    t0: float
    compass_mode: str | None = "heading"  # None: no compass, rows from the accelerometer alone
    rate_hz: float | None = None
    stale_s: float = 0.5  # a held compass value older than this is counted as stale
    counts: Counter = field(default_factory=Counter)

    def __post_init__(self):
        self.columns = ("t", "ax", "ay", "az", *COMPASS_COLUMNS[self.compass_mode])
        self._compass = None
        self._compass_t = None
        self._last_t = -float("inf")
        self._period = 1.0 / self.rate_hz if self.rate_hz else 0.0
        self._due = -float("inf")  # thinning: the next row is due at this time (a fixed grid)

    def add(self, readings) -> list[tuple]:
        rows = []
        for reading in readings:
            if isinstance(reading, AccelReading):
                row = self._row(reading)
                if row is not None:
                    rows.append(row)
            elif isinstance(reading, CompassReading) and self.compass_mode == "heading":
                self._compass, self._compass_t = (reading.heading, reading.pitch, reading.roll), reading.t
            elif isinstance(reading, MagnetometerReading) and self.compass_mode == "magnetometer":
                self._compass, self._compass_t = (reading.mx, reading.my, reading.mz), reading.t
        return rows

    def _row(self, reading: AccelReading):
        if self.compass_mode is not None and self._compass is None:
            self.counts["before_compass"] += 1
            return None
        t = reading.t - self.t0
        if self._period:
            if t < self._due - 0.25 * self._period:  # a quarter period early is on time (jitter)
                self.counts["thinned"] += 1
                return None
            first = self._due == -float("inf")
            self._due = t + self._period if first else max(self._due + self._period, t + 0.5 * self._period)
        if t <= self._last_t:
            t = self._last_t + 1e-6
            self.counts["time_nudged"] += 1
        self._last_t = t
        if self.compass_mode is not None and reading.t - self._compass_t > self.stale_s:
            self.counts["compass_stale"] += 1
        self.counts["rows"] += 1
        return (t, reading.ax, reading.ay, reading.az, *(self._compass or ()))


def compass_commands(mode: str) -> tuple[bytes, ...]:
    """What to send the compass at open: nothing in heading mode (its default), ``*M`` otherwise."""
    return (COMMANDS["magnetometer_mode"],) if mode == "magnetometer" else ()


def parsers_for(compass_format, accel_format) -> dict:
    return {"compass": HMR3300Parser(compass_format), "accel": H48CParser(accel_format)}
