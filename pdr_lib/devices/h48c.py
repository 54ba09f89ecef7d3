"""The Hitachi H48C three-axis accelerometer (Parallax module #28026) behind a microcontroller.

The H48C is not a serial device: its MCP3204 12-bit ADC is read over SPI (channels X = 0, Y = 1,
Z = 2, VRef = 3) by a microcontroller whose firmware chooses the line format. This project defines
it (``docs/devices.md``), at 19200 baud 8N1, one line per sample::

    AX,AY,AZ,VREF*HH<CR><LF>        e.g.  2051,2040,2501,2048*24

four ADC counts (0–4095), then ``*`` and the XOR of every byte before the ``*`` as two hex
digits (as NMEA does), so a garbled line is caught; a line without ``*HH`` is accepted. Counts
become specific force as Parallax's ``g = (count − VRef) / 4095 · 3.3 / 0.3663``, i.e.
``(count − VRef) × 0.0022`` g, then × 9.80665 m/s² per g. The module's ±3 g range bounds the
counts. ``axes`` maps the module's axes onto the body frame (x forward, y left, z up), e.g.
``("x", "-y", "z")``. The result is in m/s² — the recording format's ``ax, ay, az``.

:class:`H48CParser` never raises on input; every line is a reading or a counted drop.
"""

from __future__ import annotations

import re
from collections import Counter
from dataclasses import dataclass

from pdr_lib.conventions import STANDARD_GRAVITY
from pdr_lib.devices.lines import LineAssembler, LineParser

BAUD = 19200
G_PER_COUNT = 0.0022
RANGE_G = 3.0
VREF_NOMINAL = 2048
DROP_REASONS = ("empty", "not_ascii", "malformed", "checksum", "out_of_range")

_LINE = re.compile(rb"\s*(\d{1,4}),(\d{1,4}),(\d{1,4}),(\d{1,4})(?:\*([0-9A-Fa-f]{2}))?\s*")


def checksum(body: bytes) -> int:
    value = 0
    for byte in body:
        value ^= byte
    return value


@dataclass(frozen=True)
class AccelFormat:
    """How the module's axes sit in the body frame: three of ``x, y, z`` each with an optional ``-``."""

    axes: tuple[str, str, str] = ("x", "y", "z")

    def __post_init__(self):
        if sorted(a.lstrip("-") for a in self.axes) != ["x", "y", "z"] or any(
                a not in ("x", "y", "z", "-x", "-y", "-z") for a in self.axes):
            raise ValueError(f"axes must be x, y, z once each, optionally signed, got {self.axes}")

    def mapping(self) -> list[tuple[int, float]]:
        """For each body axis: (module axis index, sign)."""
        return [("xyz".index(a.lstrip("-")), -1.0 if a.startswith("-") else 1.0) for a in self.axes]


DEFAULT_FORMAT = AccelFormat()


@dataclass(frozen=True)
class AccelReading:
    """One sample: host time [s] and specific force in the body frame [m/s²]."""

    t: float
    ax: float
    ay: float
    az: float


class H48CParser(LineParser):
    """``feed(bytes, t)`` → the samples completed by those bytes, stamped with host time ``t``."""

    def __init__(self, fmt: AccelFormat = DEFAULT_FORMAT):
        self.format = fmt
        self._lines = LineAssembler()
        self._counts: Counter = Counter()
        self._map = fmt.mapping()
        self._limit = int(RANGE_G / G_PER_COUNT) + 2  # counts from VRef at full scale (a margin)

    def _parse(self, line: bytes, t: float):
        count = self._counts
        if not line.strip():
            count["empty"] += 1
            return None
        match = _LINE.fullmatch(line)
        if not match:
            count["not_ascii" if any(b > 127 for b in line) else "malformed"] += 1
            return None
        x, y, z, vref = (int(v) for v in match.groups()[:4])
        if match.group(5) is not None:
            body = line.strip()[: line.strip().index(b"*")]
            if checksum(body) != int(match.group(5), 16):
                count["checksum"] += 1
                return None
        if max(x, y, z, vref) > 4095 or max(abs(x - vref), abs(y - vref), abs(z - vref)) > self._limit:
            count["out_of_range"] += 1
            return None
        count["accel"] += 1
        scale = G_PER_COUNT * STANDARD_GRAVITY
        module = ((x - vref) * scale, (y - vref) * scale, (z - vref) * scale)
        body = [sign * module[i] for i, sign in self._map]
        return AccelReading(t, body[0], body[1], body[2])


def counts_of(acc_body, vref: int = VREF_NOMINAL,
              fmt: AccelFormat = DEFAULT_FORMAT) -> tuple[int, int, int]:
    """The module's counts for a body-frame specific force [m/s²], saturated at ±3 g as the module is."""
    module = [0.0, 0.0, 0.0]
    for value, (i, sign) in zip(acc_body, fmt.mapping()):
        module[i] = sign * value
    full_scale = int(RANGE_G / G_PER_COUNT)  # 1363 counts
    counts = (int(round(a / (G_PER_COUNT * STANDARD_GRAVITY))) for a in module)
    return tuple(max(0, min(4095, vref + max(-full_scale, min(full_scale, c)))) for c in counts)


def accel_sentence(acc_body, vref: int = VREF_NOMINAL, fmt: AccelFormat = DEFAULT_FORMAT) -> bytes:
    """The line the firmware sends for a body-frame specific force [m/s²], checksum included."""
    body = ",".join(str(c) for c in (*counts_of(acc_body, vref, fmt), vref)).encode("ascii")
    return body + b"*%02X\r\n" % checksum(body)
