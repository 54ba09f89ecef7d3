"""A heading source computed ahead, on a second thread, for the batch tracking of a long recording.

The streaming sources built on numpy (:class:`pdr_lib.heading.MagnetometerHeading`,
:class:`pdr_lib.heading.CompassHeading`) spend their time in array operations that release the GIL,
while the tracker's step rules are Python. :class:`AheadHeading` runs such a source over the whole
recording on a worker thread, chunk after chunk in the tracker's chunking and at most
:data:`AHEAD_CHUNKS` chunks ahead (memory stays a few chunks', not a day's), while the tracker's
thread works on the steps of the chunks already done; ``update(chunk)`` hands out the headings of
the chunk's rows, waiting for the worker when it is behind. The headings are the source's own, bit
for bit (``tests/test_track_speed_paths.py``): the same source sees the same chunks in the same
order, only earlier. Units: degrees, clockwise from north (the source's).

Used by ``pdr track`` for recordings of at least :data:`AHEAD_MIN_SAMPLES` samples (a day at 20 Hz:
1.7 M); a shorter one is tracked as before, on one thread.
"""

from __future__ import annotations

import itertools
import queue
import threading
from collections.abc import Mapping

import numpy as np

from .heading import CompassHeading, MagnetometerHeading

#: Recordings shorter than this keep the plain source (a thread's cost is not worth it).
AHEAD_MIN_SAMPLES = 262_144
#: How many chunks the worker may run ahead of the tracker.
AHEAD_CHUNKS = 2
#: The sources worth running ahead: streaming and built on numpy (the fused ones are Python per sample).
AHEAD_SOURCES = (MagnetometerHeading, CompassHeading)


class _Failed:
    def __init__(self, error: BaseException):
        self.error = error


class AheadHeading:
    """``source`` run over ``columns`` (name → whole-recording array) on a worker thread, in chunks
    of ``chunk`` rows; ``update`` must then be fed those columns' rows in order (any chunking).

    ``reset()`` before any row was handed out is a no-op (the source starts fresh); later it resets
    the source and starts the worker again from the first row."""

    def __init__(self, source, columns: Mapping[str, np.ndarray], chunk: int):
        self.source = source
        self._columns, self._chunk = dict(columns), int(chunk)
        self._t = np.asarray(self._columns["t"])
        self._worker = None
        self._start()

    def _start(self) -> None:
        self._given = 0  # rows handed out
        self._left = np.empty(0)  # computed rows not yet handed out
        self._queue: queue.Queue = queue.Queue(maxsize=AHEAD_CHUNKS)
        self._stop = threading.Event()
        self._worker = threading.Thread(target=self._run, args=(self._queue, self._stop),
                                        name="heading-ahead", daemon=True)
        self._worker.start()

    def _run(self, results: queue.Queue, stop: threading.Event) -> None:
        from .tracker import iter_chunks  # the tracker's own chunking

        def put(item) -> bool:  # False when told to stop
            while not stop.is_set():
                try:
                    results.put(item, timeout=0.1)
                    return True
                except queue.Full:
                    continue
            return False

        try:
            for part in iter_chunks(self._columns, itertools.repeat(self._chunk)):
                if not put(np.asarray(self.source.update(part), dtype=float)):
                    return
        except BaseException as error:  # raised in the tracker's thread, where it belongs
            put(_Failed(error))

    def reset(self) -> None:
        if self._given == 0:
            return
        self._stop.set()
        self._worker.join()
        self.source.reset()
        self._start()

    def update(self, chunk: Mapping[str, np.ndarray]) -> np.ndarray:
        t = np.asarray(chunk["t"])
        first, end = self._given, self._given + len(t)
        if end > len(self._t) or not np.array_equal(t, self._t[first:end]):
            raise ValueError("AheadHeading: fed other samples than those it was made for")
        parts, have = [self._left], len(self._left)
        while have < len(t):
            got = self._queue.get()
            if isinstance(got, _Failed):
                raise got.error
            parts.append(got)
            have += len(got)
        joined = parts[0] if len(parts) == 1 else np.concatenate(parts)
        self._left = joined[len(t):]
        self._given = end
        return joined[:len(t)]


def ahead_if_worth_it(source, columns: Mapping[str, np.ndarray], chunk: int):
    """``AheadHeading(source, columns, chunk)`` for a long recording and a numpy source, else ``source``."""
    n = len(next(iter(columns.values())))
    if n < AHEAD_MIN_SAMPLES or type(source) not in AHEAD_SOURCES:
        return source
    return AheadHeading(source, columns, chunk)
