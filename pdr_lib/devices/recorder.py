"""The recorder: devices → rows → a recording file that is valid at every moment.

The sidecar (``OUT.json``) is written first, atomically, with the devices and settings; the CSV
header follows, then each batch of rows as it is merged, flushed to the operating system at once
(and ``fsync``-ed at least every second). A recorder that is killed, or whose device disappears,
leaves a file :func:`pdr_lib.io.recording.read_recording` reads with every row written so far (at
worst the last row of a batch cut by a power loss). On a normal stop the sidecar is rewritten
with what happened: why it stopped, rows, and every device's counters (readings and drops).

:func:`record` runs a session: reading threads (:mod:`.reader`), the merger, and any number of
sinks (the writer, a live view). It ends when ``duration`` has passed, when every device has been
silent for ``idle_s`` (a walk that is over), when a device is ``gone`` (lost and not back within
its reconnect time), or on Ctrl-C. Units: s; the rows are in the recording format's units.
"""

from __future__ import annotations

import json
import os
import queue
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from pdr_lib.devices.h48c import G_PER_COUNT, AccelFormat
from pdr_lib.devices.hmr3300 import CompassFormat
from pdr_lib.devices.reader import DevicePort, Event, RowMerger, compass_commands, parsers_for
from pdr_lib.io.files import write_text_atomic
from pdr_lib.io.sidecar import sidecar_path

FSYNC_EVERY_S = 1.0
#: Readings waiting for the merger, at most (then the reading threads wait: memory stays bounded).
QUEUE_EVENTS = 2000


class RecordingWriter:
    """Writes rows of ``columns`` to ``path`` as they come; see the module docstring."""

    def __init__(self, path, columns, meta: dict):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.columns = tuple(columns)
        self.meta = dict(meta)
        self.rows = 0
        write_text_atomic(sidecar_path(self.path), _json(self.meta))
        self._file = open(self.path, "w", encoding="utf-8", newline="\n")
        self._file.write(",".join(self.columns) + "\n")
        self._sync(force=True)

    def write(self, rows) -> None:
        if not rows:
            return
        self._file.write("".join(_format(row) for row in rows))
        self.rows += len(rows)
        self._sync()

    def _sync(self, force: bool = False) -> None:
        self._file.flush()
        now = time.monotonic()
        if force or now - getattr(self, "_synced", 0.0) >= FSYNC_EVERY_S:
            os.fsync(self._file.fileno())
            self._synced = now

    def close(self, summary: dict | None = None) -> None:
        if self._file.closed:
            return
        self._sync(force=True)
        self._file.close()
        if summary is not None:
            self.meta["recorder"] = summary
            write_text_atomic(sidecar_path(self.path), _json(self.meta))


def _format(row) -> str:
    return f"{row[0]:.6f}," + ",".join(f"{v:.7g}" for v in row[1:]) + "\n"


def _json(meta: dict) -> str:
    return json.dumps(meta, indent=1, ensure_ascii=False, allow_nan=False) + "\n"


@dataclass
class DeviceSpec:
    """One device to read: its port (name, URL or an open pyserial object) and format."""

    port: object
    format: object


@dataclass
class SessionResult:
    """How a session ended: ``stop`` is duration / idle / interrupted (normal), gone (a device lost
    and not back), no_data (nothing readable), unavailable (a port that never opened)."""

    stop: str
    rows: int
    duration_s: float
    message: str = ""
    counts: dict = field(default_factory=dict)
    reconnects: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.stop in ("duration", "idle", "interrupted")

    def table(self):
        """Every counter as rows (device, count, n): readings, drops by reason, rows and what the
        merger skipped — what a session lost, and why."""
        import pandas as pd

        return pd.DataFrame([{"device": device, "count": name, "n": n}
                             for device, counts in self.counts.items() for name, n in counts.items()])

    def summary(self) -> dict:
        return {"state": "closed", "stop": self.stop, "message": self.message, "rows": self.rows,
                "duration_s": round(self.duration_s, 3), "counts": self.counts, "reconnects": self.reconnects}


def recording_meta(compass: DeviceSpec | None, accel: DeviceSpec, declination_deg: float | None = None,
                   rate_hz: float | None = None) -> dict:
    """The sidecar written before the first row: devices, formats, units, clock."""
    devices = {"accel": {"model": "Hitachi H48C (Parallax #28026) behind a microcontroller",
                         "port": _label(accel.port), "baud": 19200,
                         "line": "AX,AY,AZ,VREF*HH (ADC counts, XOR checksum)",
                         "g_per_count": G_PER_COUNT, "axes": list(accel.format.axes)}}
    if compass is not None:
        devices["compass"] = {"model": "Honeywell HMR3300", "port": _label(compass.port), "baud": 19200,
                              "mode": compass.format.mode, "field_order": list(compass.format.order)}
        if compass.format.mode == "magnetometer":
            devices["compass"]["counts_per_uT"] = compass.format.counts_per_uT
    names = " + ".join(d["model"] for d in devices.values())
    meta = {"source": "recorded with pdr record (pdr_lib.devices)",
            "device": names,
            "devices": devices,
            "units": {"t": "s (host monotonic clock since the recording started)", "acc": "m/s^2",
                      "heading": "deg (magnetic, cw from north; the compass's latest reading, held)",
                      "pitch": "deg", "roll": "deg", "mag": "uT"},
            "recorder": {"state": "recording (the file holds every row read so far)"}}
    if rate_hz:
        meta["recorder"]["thinned_to_hz"] = float(rate_hz)
    if declination_deg is not None:
        meta["declination_deg"] = float(declination_deg)
    return meta


def _label(port) -> str:
    return port if isinstance(port, str) else getattr(port, "name", None) or repr(port)


def record(accel: DeviceSpec, compass: DeviceSpec | None = None, sinks: tuple[Callable, ...] = (),
           duration_s: float | None = None, idle_s: float = 2.0, reconnect_s: float = 3.0,
           rate_hz: float | None = None, clock=time.monotonic, on_event: Callable | None = None,
           columns_ready: Callable | None = None, stop_event=None) -> SessionResult:
    """Read both devices until a stop condition; every batch of rows goes to each of ``sinks``.

    ``columns_ready(columns)`` is called once, before the first row (a writer needs the header).
    ``on_event(event, t_session)`` sees open / lost / back / gone events (for messages).
    ``stop_event`` (a ``threading.Event``): set it to stop as Ctrl-C would (from another thread).
    """
    events: queue.Queue = queue.Queue(maxsize=QUEUE_EVENTS)
    compass_mode = compass.format.mode if compass is not None else None
    parsers = parsers_for(compass.format if compass else CompassFormat(), accel.format)
    ports = {"accel": DevicePort("accel", accel.port, parsers["accel"], events, clock,
                                 reconnect_s=reconnect_s)}
    if compass is not None:
        ports["compass"] = DevicePort("compass", compass.port, parsers["compass"], events, clock,
                                      reconnect_s=reconnect_s, commands=compass_commands(compass_mode))
    start = clock()
    merger = RowMerger(t0=start, compass_mode=compass_mode, rate_hz=rate_hz)
    if columns_ready is not None:
        columns_ready(merger.columns)
    for port in ports.values():
        port.start()
    last_data, lost, stop, message = start, {}, None, ""
    try:
        while stop is None:
            now = clock()
            if stop_event is not None and stop_event.is_set():
                stop = "interrupted"
                break
            if duration_s is not None and now - start >= duration_s:
                stop = "duration"
                break
            if not lost and now - last_data >= idle_s:
                stop = "idle" if merger.counts["rows"] else "no_data"
                if stop == "no_data":
                    message = (f"no rows in {now - start:.1f} s: "
                               + "; ".join(f"{n} {p.label} sent {p.bytes_read} bytes"
                                           for n, p in ports.items()))
                break
            try:
                event: Event = events.get(timeout=0.05)
            except queue.Empty:
                continue
            if event.kind == "data":
                last_data = event.t
                rows = merger.add(event.readings)
                if rows:
                    for sink in sinks:
                        sink(rows)
                continue
            if on_event is not None:
                on_event(event, event.t - start)
            if event.kind in ("lost", "waiting"):
                lost[event.device] = event
            elif event.kind in ("open", "back"):
                lost.pop(event.device, None)
                last_data = clock()
            elif event.kind == "gone" and not ports[event.device].opened:
                stop, message = _unopened(ports, stop, message)
            elif event.kind == "gone":
                stop = "gone"
                label = ports[event.device].label
                message = (f"{event.device} ({label}) lost at t = {event.t - start:.2f} s "
                           f"({event.detail}) and not back within {reconnect_s:g} s")
    except KeyboardInterrupt:
        stop = "interrupted"
    finally:
        stop, message = _unopened(ports, stop, message)
        for port in ports.values():
            port.stop()
        # Rows of readings still queued when the stop came are kept.
        while True:
            try:
                event = events.get_nowait()
            except queue.Empty:
                break
            if event.kind == "data":
                rows = merger.add(event.readings)
                if rows:
                    for sink in sinks:
                        sink(rows)
    counts = {name: dict(sorted(parsers[name].counts.items())) for name in ports}
    counts["merger"] = dict(sorted(merger.counts.items()))
    return SessionResult(stop or "interrupted", merger.counts["rows"], clock() - start, message, counts,
                         {name: port.reconnects for name, port in ports.items()})


#: At a stop, how long to wait for a port's first open attempt still under way [s].
FIRST_OPEN_WAIT_S = 1.0


def _unopened(ports: dict, stop, message: str):
    """A port that has never opened makes the session ``unavailable`` however it stopped (a short
    ``duration``, Ctrl-C), so a wrong port name is always the same one line (exit 2), never "0 rows";
    the line names every such port, in a fixed order (accelerometer, compass)."""
    failed = []
    for name, port in ports.items():
        if not port.opened:
            port.first_attempt.wait(FIRST_OPEN_WAIT_S)  # a stop before its first try: let it try once
        if not port.opened and port.open_error is not None:
            failed.append(f"{name}: cannot open {port.label} ({port.open_error})")
    return ("unavailable", "; ".join(failed)) if failed else (stop, message)


def record_to_file(out, accel: DeviceSpec, compass: DeviceSpec | None = None, declination_deg=None,
                   extra_sinks: tuple[Callable, ...] = (), **options) -> SessionResult:
    """:func:`record` into ``out`` (CSV + sidecar), closed with the session's summary."""
    meta = recording_meta(compass, accel, declination_deg, options.get("rate_hz"))
    holder = {}

    def open_writer(columns):
        holder["writer"] = RecordingWriter(out, columns, meta)

    def write(rows):
        holder["writer"].write(rows)

    result = record(accel, compass, sinks=(write, *extra_sinks), columns_ready=open_writer, **options)
    holder["writer"].close(result.summary())
    return result


__all__ = ["AccelFormat", "CompassFormat", "DeviceSpec", "RecordingWriter", "SessionResult", "record",
           "record_to_file", "recording_meta"]
