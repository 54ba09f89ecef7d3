"""The step-detector interface shared by the five methods of thesis ch. 2.

Units: time s, acceleration m/s², rates Hz. Input is the vertical acceleration with gravity removed
(:mod:`pdr_lib.steps.vertical`), 1-D and uniformly sampled; the foot method (2.5) takes two columns
(forward, vertical).

A detector is a small frozen dataclass of parameters in physical units. It has two forms that give
the same steps (a test proves it on real recordings):

* ``detector.detect(signal_or_recording, fs) -> StepEvents`` on a whole recording;
* ``stream = detector.stream(fs)``; ``stream.update(chunk) -> list[Step]`` for chunks of any length
  (1 sample, 100, everything); ``stream.flush()`` at the end.

The batch form *is* the stream fed one chunk, so the two cannot drift apart; each method's core is
vectorised over the chunk and carries a small state (the last samples, the current candidate).

Every event carries what the step-length models of ch. 5 need: the maximum and minimum of the
vertical acceleration over the step (the input signal, unsmoothed, from the previous step to this
one — as the appendix code tracks raw extremes, P4), and the step's duration (time since the
previous step; NaN for the first step).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from pdr_lib.io.recording import Recording, ensure_uniform
from pdr_lib.steps.vertical import VerticalStream, vertical_acceleration

#: Longest step considered when annotating extremes [s]: an isolated step looks back this far.
MAX_STEP_S = 2.0
#: ``detect`` feeds its stream this many samples at a time (14 min at 20 Hz): the same steps as one
#: chunk (the stream's contract), with temporaries bounded by the chunk instead of the recording.
DETECT_CHUNK = 1 << 14


class Step(NamedTuple):
    time: float  # s
    index: int  # sample index in the detector's input
    a_max: float  # m/s², max of vertical acceleration over the step
    a_min: float  # m/s², min of vertical acceleration over the step
    duration: float  # s since the previous step (NaN for the first)


@dataclass
class StepEvents:
    """Detected steps: times [s] and, per step, vertical-acceleration extremes [m/s²] and duration [s]."""

    times: np.ndarray
    index: np.ndarray
    a_max: np.ndarray
    a_min: np.ndarray
    duration: np.ndarray

    @classmethod
    def from_steps(cls, steps) -> StepEvents:
        columns = list(zip(*steps, strict=True)) if steps else [[]] * 5
        return cls(np.asarray(columns[0], float), np.asarray(columns[1], int),
                   *(np.asarray(c, float) for c in columns[2:]))

    @classmethod
    def concatenate(cls, parts) -> StepEvents:
        """The events of ``parts`` one after the other (the parts of one stream, in order)."""
        return cls(*(np.concatenate([getattr(p, name) for p in parts])
                     for name in ("times", "index", "a_max", "a_min", "duration")))

    def __len__(self) -> int:
        return len(self.times)

    def at_times(self, t: np.ndarray, after: int = 0, delay_s: float = 0.0) -> StepEvents:
        """The same events with times read from a time axis ``t`` (one value per input sample): sample
        ``index + after``'s, less ``delay_s`` (:meth:`StepDetector.step_timing`)."""
        return StepEvents(np.asarray(t)[self.index + after] - delay_s, self.index, self.a_max, self.a_min,
                          self.duration)


class Core:
    """A method's chunk processor: ``process(x, start) -> step indices``; ``flush() -> indices``."""

    #: Samples by which a step is reported after it happened (bounds the annotation buffer).
    latency: int = 0

    def process(self, x: np.ndarray, start: int) -> list[int]:
        raise NotImplementedError

    def flush(self) -> list[int]:
        return []


class StepStream:
    """Feed chunks, get steps. ``vertical`` (a :class:`VerticalStream`) lets chunks be raw (n, 3)."""

    def __init__(self, core: Core, fs: float, t0: float = 0.0, vertical: VerticalStream | None = None,
                 foot: bool = False):
        self.core, self.fs, self.t0, self.vertical, self.foot = core, float(fs), float(t0), vertical, foot
        self.n = 0  # samples consumed
        self._keep = int(core.latency + MAX_STEP_S * fs) + 2
        self._buffer = np.empty(0)
        self._buffer_start = 0
        self._last_step: int | None = None

    def _prepare(self, chunk) -> tuple[np.ndarray, np.ndarray]:
        chunk = np.asarray(chunk, dtype=float)
        if self.vertical is not None:
            v = self.vertical.update(chunk)
            x = np.column_stack([chunk[:, 0], v]) if self.foot else v
        else:
            x = chunk
            v = x[:, 1] if self.foot else x
        return x, v

    def update(self, chunk) -> list[Step]:
        return self.consume(self.prepare(chunk))

    def prepare(self, chunk):
        """The part of :meth:`update` that depends on the chunk's samples alone (the projection to
        vertical): ``consume(prepare(chunk))`` is ``update(chunk)``, so a caller may run ``prepare``
        ahead of ``consume`` (on another thread), chunk after chunk in order."""
        return self._prepare(chunk)

    def consume(self, prepared) -> list[Step]:
        """The rest of :meth:`update`, on what :meth:`prepare` made of a chunk."""
        x, v = prepared
        if len(x) == 0:
            return []
        self._buffer = np.concatenate([self._buffer, v])
        indices = self.core.process(x, self.n)
        self.n += len(x)
        steps = self._annotate(indices)
        excess = len(self._buffer) - 2 * self._keep
        if excess > 0:  # amortised trimming: keep the last `_keep` samples
            cut = len(self._buffer) - self._keep
            self._buffer = self._buffer[cut:]
            self._buffer_start += cut
        return steps

    def flush(self) -> list[Step]:
        return self._annotate(self.core.flush())

    def consume_events(self, prepared) -> StepEvents:
        """:meth:`consume` as arrays (times on the stream's clock); a method may make them without
        one :class:`Step` per step."""
        return StepEvents.from_steps(self.consume(prepared))

    def flush_events(self) -> StepEvents:
        """:meth:`flush` as arrays."""
        return StepEvents.from_steps(self.flush())

    def candidate(self) -> int | None:
        """The index of a step found but not yet confirmed, when the method has one and says so (a
        caller keeps that sample's time and heading until the step is reported); None here."""
        return None

    def _annotate(self, indices) -> list[Step]:
        """Each step's extremes since the previous step, all the chunk's steps at once (segments of one
        length are one array reduced along its rows: max and min are exact, so the floats are those
        of one step at a time)."""
        index = np.asarray(indices, dtype=np.int64).reshape(-1)
        if len(index) == 0:
            return []
        longest = int(MAX_STEP_S * self.fs)
        first = -1 if self._last_step is None else self._last_step
        previous = np.concatenate(([first], index[:-1]))
        known = np.ones(len(index), dtype=bool)
        known[0] = self._last_step is not None
        begin = np.where(~known | (index - previous > longest), index - longest, previous)
        lo = np.maximum(begin - self._buffer_start, 0)
        hi = np.minimum(np.maximum(index - self._buffer_start + 1, 0), len(self._buffer))
        size = np.maximum(hi - lo, 0)
        high, low = np.full(len(index), np.nan), np.full(len(index), np.nan)
        for n in np.unique(size[size > 0]).tolist():
            rows = np.flatnonzero(size == n)
            block = self._buffer[lo[rows, None] + np.arange(n)]
            high[rows], low[rows] = block.max(axis=1), block.min(axis=1)
        duration = np.where(known, (index - previous) / self.fs, np.nan)
        self._last_step = int(index[-1])
        return [Step(self.t0 + k / self.fs, k, h, m, d)
                for k, h, m, d in zip(index.tolist(), high.tolist(), low.tolist(), duration.tolist())]


@dataclass(frozen=True)
class StepDetector:
    """Base of the five detectors: parameters in physical units, ``detect`` and ``stream``."""

    #: Registry name, e.g. "peak".
    name = "detector"
    #: "vertical" (1-D vertical acceleration), "foot" (two columns: forward, vertical) or "raw" (the
    #: (n, 3) body-frame axes x, y, z, no projection: the chapter-6 rules).
    input_kind = "vertical"

    def core(self, fs: float) -> Core:
        raise NotImplementedError

    def step_timing(self, fs: float) -> tuple[int, float]:
        """Where a step's time is read: ``(after, delay_s)``, the timestamp of sample ``index + after``
        less ``delay_s`` [s] (and the heading a tracker gives the step, at that sample). ``(0, 0.0)``:
        the step's own sample; the chapter-6 rules remove their smoothing's lag."""
        return 0, 0.0

    def stream(self, fs: float, t0: float = 0.0, vertical: str | None = None) -> StepStream:
        """A streaming detector. With ``vertical`` ("auto" or "z") chunks are raw (n, 3) accelerations."""
        projector = VerticalStream(fs, vertical) if vertical else None
        return StepStream(self.core(fs), fs, t0, projector, foot=self.input_kind == "foot")

    def detect(self, data, fs: float | None = None, vertical: str = "auto") -> StepEvents:
        """Steps of a whole recording (:class:`Recording`, any orientation) or of an input array."""
        if isinstance(data, Recording):
            # the raw accelerations a chunk at a time, projected in the stream: the whole-file input
            # and the detectors' temporaries were ~250 bytes a sample (a day at 20 Hz: 630 MB)
            uniform = ensure_uniform(data)
            fs, t = float(uniform.rate_hz), uniform.t
            stream = self.stream(fs, vertical=vertical)
            axes = [uniform.samples[name].to_numpy(dtype=float) for name in ("ax", "ay", "az")]  # views
            chunks = (np.column_stack([a[i:i + DETECT_CHUNK] for a in axes])
                      for i in range(0, len(axes[0]), DETECT_CHUNK))
        else:
            if fs is None:
                raise ValueError("an array needs its sampling rate fs [Hz]")
            x, t = np.asarray(data, dtype=float), None
            stream = self.stream(fs)
            chunks = (x[i:i + DETECT_CHUNK] for i in range(0, len(x), DETECT_CHUNK))
        # each chunk's steps as arrays at once: a day's 155,520 Step tuples were 30 MB more
        parts = [stream.consume_events(stream.prepare(chunk)) for chunk in chunks]
        parts.append(stream.flush_events())
        events = StepEvents.concatenate(parts)
        return events.at_times(t, *self.step_timing(fs)) if t is not None else events

    def input_from_recording(self, recording: Recording, vertical: str = "auto"):
        """``(x, fs, t)``: the method's input on a uniform grid (resampled if the recording is not)."""
        uniform = ensure_uniform(recording)
        fs = float(uniform.rate_hz)
        v = vertical_acceleration(uniform.acc, fs, vertical)
        if self.input_kind == "foot":
            return np.column_stack([uniform.acc[:, 0], v]), fs, uniform.t
        return v, fs, uniform.t


class ExtremaFinder:
    """Local maxima and minima from the sign of x(t) − x(t−1) (thesis 2.1), chunk by chunk.

    A flat run keeps the previous slope's sign, so a plateau yields one extremum at its end.
    ``find(x, start)`` returns ``(is_max, index, value)`` arrays for the extrema completed so far.
    """

    def __init__(self):
        self._last_value = None
        self._last_sign = 0.0

    def find(self, x: np.ndarray, start: int):
        if self._last_value is None:
            self._last_value = x[0]
        values = np.concatenate([[self._last_value], x])
        sign = np.sign(np.diff(values))
        # Carry the last non-zero slope across flat runs (forward fill of the sign).
        known = np.where(sign != 0, np.arange(len(sign)), -1)
        np.maximum.accumulate(known, out=known)
        filled = np.where(known >= 0, sign[np.maximum(known, 0)], self._last_sign)
        previous = np.concatenate([[self._last_sign], filled[:-1]])
        change = np.flatnonzero((filled != previous) & (previous != 0))
        self._last_value, self._last_sign = x[-1], filled[-1]
        # The extremum is the sample before the slope changed: values[j] is x[j - 1].
        return previous[change] > 0, start + change - 1, values[change]
