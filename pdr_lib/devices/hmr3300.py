"""The Honeywell HMR3300 digital compass: its serial protocol, parsed and produced.

Link: 19200 baud, 8 data bits, no parity, 1 stop bit. Commands are ``*X`` followed by CR LF:

========  ==================================================================================
``*H``    heading mode (factory default): ``heading, pitch, roll`` in decimal degrees, 8 Hz
``*M``    magnetometer mode: ``x, y, z`` in signed ADC counts
``*S``    toggles the output on and off (most settings need it off)
``*Q``    one reading while the output is off
========  ==================================================================================

An unknown command is answered ``#I``; other replies also start with ``#``. Sentences carry no
checksum. Example: ``123.4, 18.6, -0.5``. One public driver reads the fields as heading, *roll*,
pitch, so the field order is a setting (:class:`CompassFormat`). Heading is degrees clockwise from
*magnetic* north in [0, 360); pitch (nose up) and roll in degrees — the recording format's
``heading, pitch, roll`` columns. The compass tilt-compensates itself (its own two-axis
accelerometer): do not correct its heading for tilt again. Magnetometer counts become µT with
``counts_per_uT`` — a scale we could not confirm for this model: set it from your unit (the
emulator uses the same default, so a round trip is exact).

:class:`HMR3300Parser` never raises on input: every line is either a reading or counted in
``counts`` under the reason it was dropped (see :data:`DROP_REASONS`); text lines (a power-on
banner) and replies are kept in ``messages`` (the last few).
"""

from __future__ import annotations

import re
from collections import Counter, deque
from dataclasses import dataclass

from pdr_lib.devices.lines import LineAssembler, LineParser

BAUD = 19200
RATE_HZ = 8.0
COMMANDS = {"heading_mode": b"*H\r\n", "magnetometer_mode": b"*M\r\n", "start_stop": b"*S\r\n",
            "query": b"*Q\r\n"}
INVALID_COMMAND = b"#I"
#: Default magnetometer scale (unconfirmed for the HMR3300: 1 count = 1 mG = 0.1 µT).
COUNTS_PER_UT = 10.0
#: Why a line gave no reading (besides the line assembler's partial_first / overlong).
DROP_REASONS = ("empty", "not_ascii", "malformed", "out_of_range", "other_mode", "text", "reply",
                "invalid_command")

_DECIMAL = r"\s*([-+]?\d{1,4}\.\d{1,3})\s*"
_INTEGER = r"\s*([-+]?\d{1,6})\s*"
_HEADING_LINE = re.compile(",".join([_DECIMAL] * 3))
_MAG_LINE = re.compile(",".join([_INTEGER] * 3))
_TEXT_LINE = re.compile(r"[ -~]*[A-Za-z]{2}[ -~]*")


@dataclass(frozen=True)
class CompassFormat:
    """What the compass sends: the order of the three heading-mode fields, and the mode expected."""

    order: tuple[str, str, str] = ("heading", "pitch", "roll")
    mode: str = "heading"  # "heading" or "magnetometer": the other mode's sentences are dropped
    counts_per_uT: float = COUNTS_PER_UT

    def __post_init__(self):
        if sorted(self.order) != ["heading", "pitch", "roll"]:
            raise ValueError(f"order must name heading, pitch and roll once each, got {self.order}")
        if self.mode not in ("heading", "magnetometer"):
            raise ValueError(f"mode must be 'heading' or 'magnetometer', got {self.mode!r}")


DEFAULT_FORMAT = CompassFormat()


@dataclass(frozen=True)
class CompassReading:
    """A heading-mode sentence: host time [s], heading, pitch, roll [deg]."""

    t: float
    heading: float
    pitch: float
    roll: float


@dataclass(frozen=True)
class MagnetometerReading:
    """A magnetometer-mode sentence: host time [s] and the field in the compass's frame [µT]."""

    t: float
    mx: float
    my: float
    mz: float


class HMR3300Parser(LineParser):
    """``feed(bytes, t)`` → readings completed by those bytes, each stamped with host time ``t``."""

    def __init__(self, fmt: CompassFormat = DEFAULT_FORMAT, messages: int = 8):
        self.format = fmt
        self._lines = LineAssembler()
        self._counts: Counter = Counter()
        self.messages: deque[str] = deque(maxlen=messages)
        self._index = [fmt.order.index(name) for name in ("heading", "pitch", "roll")]

    def _parse(self, line: bytes, t: float):
        count = self._counts
        if not line.strip():
            count["empty"] += 1
            return None
        try:
            text = line.decode("ascii")
        except UnicodeDecodeError:
            count["not_ascii"] += 1
            return None
        match = _HEADING_LINE.fullmatch(text)
        if match:
            if self.format.mode != "heading":
                count["other_mode"] += 1
                return None
            values = [float(v) for v in match.groups()]
            heading, pitch, roll = (values[i] for i in self._index)
            if not (0.0 <= heading < 360.0 and -90.0 <= pitch <= 90.0 and -180.0 <= roll <= 180.0):
                count["out_of_range"] += 1
                return None
            count["heading"] += 1
            return CompassReading(t, heading, pitch, roll)
        match = _MAG_LINE.fullmatch(text)
        if match:
            if self.format.mode != "magnetometer":
                count["other_mode"] += 1
                return None
            counts = [int(v) for v in match.groups()]
            if max(abs(c) for c in counts) > 32767:
                count["out_of_range"] += 1
                return None
            count["magnetometer"] += 1
            scale = self.format.counts_per_uT
            return MagnetometerReading(t, counts[0] / scale, counts[1] / scale, counts[2] / scale)
        stripped = text.strip()
        if stripped.startswith("#"):
            count["invalid_command" if stripped == INVALID_COMMAND.decode() else "reply"] += 1
            self.messages.append(stripped)
        elif _TEXT_LINE.fullmatch(stripped):
            count["text"] += 1  # a banner or other message
            self.messages.append(stripped)
        else:
            count["malformed"] += 1
        return None


def heading_sentence(heading: float, pitch: float, roll: float,
                     fmt: CompassFormat = DEFAULT_FORMAT) -> bytes:
    """The sentence a compass in heading mode sends (0.1° resolution), in ``fmt.order``."""
    values = {"heading": round(heading % 360.0, 1) % 360.0, "pitch": pitch, "roll": roll}
    return (", ".join(f"{values[name]:.1f}" for name in fmt.order) + "\r\n").encode("ascii")


def magnetometer_sentence(mx: float, my: float, mz: float,
                          fmt: CompassFormat = DEFAULT_FORMAT) -> bytes:
    """The sentence of magnetometer mode: the field [µT] as signed counts."""
    counts = (int(round(v * fmt.counts_per_uT)) for v in (mx, my, mz))
    return (", ".join(str(max(-32767, min(32767, c))) for c in counts) + "\r\n").encode("ascii")
