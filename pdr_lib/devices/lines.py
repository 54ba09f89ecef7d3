"""Bytes to lines for a serial device: the carry-over buffer every line parser needs.

A read from a serial port returns whatever bytes have arrived — half a line, three lines, noise.
:class:`LineAssembler` keeps the unfinished tail between reads and hands out complete lines only
(terminated by LF; CRs before it are removed). It never raises on input and counts what it
drops: the fragment before the first terminator after (re)opening a port (the device was
mid-line, so its start is lost and what remains could parse as a wrong number), and runs of more
than ``max_line`` bytes without a terminator (noise, or a wrong baud rate).
"""

from __future__ import annotations

from collections import Counter


class LineAssembler:
    """Feed bytes, get complete lines (bytes, without CR/LF); ``counts`` says what was dropped."""

    def __init__(self, max_line: int = 80, synced: bool = False):
        self.max_line = int(max_line)
        self.counts: Counter = Counter()
        self._buffer = b""
        # Why bytes up to the next terminator are dropped: "open" (a cut first line, counted when
        # seen) or "overlong" (already counted); None when in step with the device.
        self._discard: str | None = None if synced else "open"

    def resync(self) -> None:
        """After (re)opening a port: the first fragment cannot be trusted."""
        self._buffer = b""
        self._discard = "open"

    def feed(self, data: bytes) -> list[bytes]:
        *complete, tail = (self._buffer + bytes(data)).split(b"\n")
        lines = []
        for line in complete:
            if self._discard is not None:
                if self._discard == "open" and line.strip(b"\r"):
                    self.counts["partial_first"] += 1
                self._discard = None
                continue
            if len(line) > self.max_line:
                self.counts["overlong"] += 1
                continue
            lines.append(line.rstrip(b"\r"))
        if len(tail) > self.max_line:
            if self._discard is None:
                self.counts["overlong"] += 1
            tail, self._discard = b"", "overlong"
        self._buffer = tail
        return lines


class LineParser:
    """Base of the device parsers: ``feed(bytes, t)`` → the readings completed by those bytes.

    A subclass sets ``_lines`` (a :class:`LineAssembler`) and ``_counts`` and defines
    ``_parse(line, t)``, which returns a reading or ``None`` (and counts why).
    """

    _lines: LineAssembler
    _counts: Counter

    @property
    def counts(self) -> Counter:
        """Readings and every drop reason, the line assembler's included."""
        return self._counts + self._lines.counts

    def resync(self) -> None:
        self._lines.resync()

    def feed(self, data: bytes, t: float) -> list:
        readings = []
        for line in self._lines.feed(data):
            reading = self._parse(line, t)
            if reading is not None:
                readings.append(reading)
        return readings

    def _parse(self, line: bytes, t: float):
        raise NotImplementedError
