"""The streaming tracker, a composition: step detector × step-length model × heading source.

    Tracker(params, heading_source=None, detector=None, model=None)

* ``detector`` — any :class:`pdr_lib.steps.StepDetector` (``METHODS[name]()``); ``None`` is the
  chapter-6 step rules (:mod:`pdr_lib.steps.chapter6`, the thesis's system, corrected) with the rule
  settings of ``params`` (:meth:`pdr_lib.track.params.TrackerParams.chapter6_detector`). Each chunk
  is fed to the detector's stream as the detector reads it: the vertical acceleration
  (:mod:`pdr_lib.steps.vertical`, gravity projection), the foot's two columns, or the raw axes;
* ``model`` — any :class:`pdr_lib.length.models.StepLengthModel`; ``None`` is Weinberg with
  ``params.K``/``params.K_units`` (the thesis's); each step's features (ΔA, duration, variance,
  excursion) are computed from the samples since the previous step;
* ``heading_source`` — any :class:`pdr_lib.heading.sources.HeadingSource` (``reset``, ``update(chunk) ->
  degrees``); ``None`` picks one for the chunk's columns; :class:`FixedHeading` when there is none
  (distance only: the track runs along one direction).

With ``params.turn_half_deg`` set, a step is shortened by its heading change
(:func:`pdr_lib.length.models.turn_factor`, half the change over the stride ending at it). Only the
features the model reads are computed (``params.step_features = "all"`` computes every one, to refit
other models on the same steps: :mod:`pdr_lib.track.step_config`, :mod:`pdr_lib.studies.step_length`).

``tracker.update(chunk) -> list[StepEvent]`` (chunk: column name → array: ``t``, ``ax, ay, az`` and
the heading source's columns), ``tracker.flush()`` at the end. Whatever the chunking, the steps
are the same as one batch call (:func:`pdr_lib.track.batch.track`). A step's time and heading are
read at the sample its detector names (:meth:`pdr_lib.steps.StepDetector.step_timing`).

    chunk ─► detector's input ─► step stream ─► features ─► step length
          └► heading source (circular mean, declination) ─────────────► x += L sin h, y += L cos h

Only a small state crosses chunk boundaries (the detector's, the last samples for the features, the
position), so memory stays bounded however long the tracker runs. There are no threads and no
waiting inside; a live device feeds it from a reader thread through a queue (:func:`track_queue`,
which blocks on the queue instead of spinning). An update is :meth:`Tracker.prepare` (what depends
on the samples alone) then :meth:`Tracker.consume`, so the batch form may prepare ahead.

Units: s, Hz, m/s², m, degrees (headings, cw from north); map x east, y north.
"""

from __future__ import annotations

import queue as queue_module
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from pdr_lib.conventions import wrap_degrees_signed
from pdr_lib.heading.circular import circular_mean_deg
from pdr_lib.heading.sources import HeadingSource, source_for
from pdr_lib.length.models import StepLengthModel, Weinberg, features_of_segments, turn_factor
from pdr_lib.steps.base import MAX_STEP_S, StepDetector, StepEvents
from pdr_lib.steps.vertical import VerticalStream
from pdr_lib.track.events import StepEvent, events_of, no_steps
from pdr_lib.track.params import STEP_HEADINGS, TrackerParams


@dataclass
class Prepared:
    """A chunk as :meth:`Tracker.prepare` leaves it for :meth:`Tracker.consume`: its times, the
    vertical acceleration the features are computed from, the headings, and what the detector's
    stream prepared of it."""

    t: np.ndarray
    vertical: np.ndarray
    heading: np.ndarray
    detector_input: Any


class Tracker:
    """Streaming tracker: ``update(chunk)`` returns the steps completed in that chunk."""

    def __init__(self, params: TrackerParams | None = None, heading_source: HeadingSource | None = None,
                 detector: StepDetector | None = None, model: StepLengthModel | None = None):
        self.params = params = params if params is not None else TrackerParams()
        self.heading_source = heading_source
        self.detector = detector if detector is not None else params.chapter6_detector()
        self.model = model if model is not None else Weinberg(params.K, params.K_units)
        if params.step_heading not in STEP_HEADINGS:
            raise ValueError(f"step_heading must be one of {', '.join(STEP_HEADINGS)}, "
                             f"not {params.step_heading!r}")
        # Recent vertical acceleration and headings, for each step's features and the stride's turn:
        # the longest step (two for a stride's heading) plus the latency with which a step is reported.
        latency = self.detector.core(params.rate_hz).latency
        steps_back = 2 if params.step_heading == "stride" else 1
        self._keep = steps_back * (int(MAX_STEP_S * params.rate_hz) + 1) + int(latency) + 2
        self._after, self._delay_s = self.detector.step_timing(params.rate_hz)
        self.reset()

    def reset(self) -> None:
        if self.heading_source is not None:
            self.heading_source.reset()
        self._history = _History(self._keep)
        self._step_headings = []  # headings of the last two steps (for the stride's turn)
        self._previous_index = None
        self._previous_begin = None  # first sample of the last step (for a stride's heading)
        self._pending = []  # (index, time, ΔA) arrays of the steps found in this chunk
        self._vertical = VerticalStream(self.params.rate_hz, "auto")
        self._stream = self.detector.stream(self.params.rate_hz)
        self._seen = 0
        self.x, self.y = self.params.start_x, self.params.start_y
        self.n_steps = 0
        self.distance_m = 0.0

    def update(self, chunk: Mapping[str, np.ndarray]) -> list[StepEvent]:
        return events_of(self.update_columns(chunk))

    def flush(self) -> list[StepEvent]:
        """End of input: a step still waiting for what confirms it counts (the detector's flush)."""
        return events_of(self.flush_columns())

    def update_columns(self, chunk: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """:meth:`update` as columns (name → array, one row per step;
        :data:`pdr_lib.track.events.STEP_COLUMNS`): the same numbers without one Python object per
        step (the batch form's path)."""
        prepared = self.prepare(chunk)
        return no_steps() if prepared is None else self.consume(prepared)

    def prepare(self, chunk: Mapping[str, np.ndarray]) -> Prepared | None:
        """The part of an update that depends on the samples alone, not on the steps found so far:
        the headings, the detector's input and what its stream prepares of it (numpy, which releases
        the GIL). Its state (the heading source, the projection, the stream's preparation) is its
        own, so :func:`pdr_lib.track.batch.track` runs it a few chunks ahead on a second thread: the
        same calls in the same order, the same floats."""
        t = np.asarray(chunk["t"], dtype=float)
        if len(t) == 0:
            return None
        acc = np.column_stack((chunk["ax"], chunk["ay"], chunk["az"])).astype(float)
        if self.heading_source is None:
            self.heading_source = source_for(chunk.keys(), self.params.rate_hz,
                                             prefer="compass" if "heading" in chunk else "auto")
        heading = np.asarray(self.heading_source.update(chunk), dtype=float) + self.params.heading_offset_deg
        kind = self.detector.input_kind
        if kind == "raw":  # the sensor's z as vertical (the chapter-6 rules)
            vertical, x = acc[:, 2], acc
        else:
            vertical = self._vertical.update(acc)
            x = np.column_stack((acc[:, 0], vertical)) if kind == "foot" else vertical
        return Prepared(t, vertical, heading, self._stream.prepare(x))

    def consume(self, prepared: Prepared) -> dict[str, np.ndarray]:
        """The rest of an update: the detector's stream on a chunk :meth:`prepare` made, then the
        steps' features, lengths and positions."""
        self._history.append(prepared.vertical, prepared.heading, prepared.t)
        self._queue(self._stream.consume_events(prepared.detector_input))
        self._seen += len(prepared.t)
        steps = self._emit_pending()
        waiting = self._stream.candidate()
        if waiting is not None:  # its time and heading outlive the samples kept
            self._history.pin(waiting + self._after)
        self._history.trim()
        return steps

    def flush_columns(self) -> dict[str, np.ndarray]:
        """:meth:`flush` as columns (see :meth:`update_columns`)."""
        self._queue(self._stream.flush_events())
        return self._emit_pending()

    def _queue(self, found: StepEvents) -> None:
        """Index, time and ΔA of the steps a stream found. The step's time is its sample's timestamp
        (not start + index / rate: a rate off by 1 % would put the steps of a minute's walk 0.6 s
        late), less the detector's delay."""
        if len(found):
            times = self._history.times(found.index + self._after) - self._delay_s
            self._pending.append((found.index, times, found.a_max - found.a_min))

    def _emit_pending(self) -> dict[str, np.ndarray]:
        """Features, lengths and positions of the steps found in this chunk, all at once.

        The same floats as taking the steps one by one: features row-wise per segment length
        (:func:`pdr_lib.length.models.features_of_segments`), lengths by the model's ``lengths_of``,
        and positions and distance as running sums in step order (``np.cumsum`` adds in sequence).
        """
        pending, self._pending = self._pending, []
        if not pending:
            return no_steps()
        p, fs = self.params, self.params.rate_hz
        index, t, delta_a = pending[0] if len(pending) == 1 else map(np.concatenate, zip(*pending))
        n = len(index)
        last = -1 if self._previous_index is None else self._previous_index
        previous = np.concatenate(([last], index[:-1]))
        isolated = index - previous > MAX_STEP_S * fs
        if self._previous_index is None:
            isolated[0] = True
        begin = np.where(isolated, np.maximum(index - int(round(fs / 1.8)), 0), previous)
        h = self._step_headings_of(index, begin, isolated)
        duration = np.where(isolated, np.nan, (index - previous) / fs)
        used = self.model.features_used
        variance = excursion = np.full(n, np.nan)
        if p.step_features == "all" or used & {"variance", "excursion"}:
            lo, hi = self._history.bounds(begin, index + 1)
            _, variance, excursion = features_of_segments(
                self._history.vertical_all(), lo, hi, fs,
                excursion=p.step_features == "all" or "excursion" in used)
        turn = self._turns(h, isolated)
        length = np.asarray(self.model.lengths_of(delta_a, duration, variance, excursion), dtype=float)
        if p.turn_half_deg is not None:
            length = length * turn_factor(turn, p.turn_half_deg)
        radians = np.deg2rad(h)
        x = np.cumsum(np.concatenate(([self.x], length * np.sin(radians))))[1:]
        y = np.cumsum(np.concatenate(([self.y], length * np.cos(radians))))[1:]
        self.distance_m = float(np.cumsum(np.concatenate(([self.distance_m], length)))[-1])
        self.x, self.y = x[-1], y[-1]
        self.n_steps += n
        self._previous_index = int(index[-1])
        self._previous_begin = int(begin[-1])
        return {"t": t, "index": index, "length_m": length, "heading_deg": np.mod(h, 360.0), "x": x, "y": y,
                "vertical_range": delta_a, "duration": duration, "variance": variance,
                "excursion": excursion, "turn_deg": turn}

    def _step_headings_of(self, index, begin, isolated) -> np.ndarray:
        """Each step's heading [deg] (``params.step_heading``).

        "sample": the history's heading at the sample the detector's timing names (the step's own,
        or for the chapter-6 rules the one after its minimum). "step": the circular mean of the
        history's headings over the samples the step's features use (``begin`` through ``index``).
        "stride": from the previous step's first sample through this one (an isolated step: its own
        samples)."""
        mode = self.params.step_heading
        if mode == "sample":
            return self._history.headings(index + self._after)
        first = begin
        if mode == "stride":
            carried = -1 if self._previous_begin is None else self._previous_begin
            before = np.concatenate(([carried], begin[:-1]))
            first = np.where(isolated, begin, before)
        lo, hi = self._history.bounds(first, index + 1)
        return circular_means_of_segments(self._history.headings_all(), lo, hi)

    def _turns(self, h: np.ndarray, isolated: np.ndarray) -> np.ndarray:
        """Heading change per step [deg], half the stride's (:func:`_stride_turn` step by step).

        A step compares its heading with the one two steps back (one, right after an isolated step);
        an isolated step turns 0. ``self._step_headings`` carries the last two across chunks."""
        n, carried = len(h), len(self._step_headings)
        order = np.arange(n)
        last_isolated = np.maximum.accumulate(np.where(isolated, order, -1))
        since = np.where(last_isolated >= 0, order - last_isolated, carried + order)
        span = np.where(isolated, 0, np.minimum(since, 2))
        extended = np.concatenate((np.asarray(self._step_headings, dtype=float), h))
        reference = extended[carried + order - span]
        change = np.abs(wrap_degrees_signed(h - reference)) / np.maximum(span, 1)
        turn = np.where(span > 0, change, 0.0)
        self._step_headings = extended[len(extended) - min(int(span[-1]) + 1, 2):].tolist()
        return turn


def _stride_turn(previous_headings: list[float], heading: float) -> float:
    """Heading change per step [deg]: half the change over the stride (two steps) ending here."""
    if not previous_headings:
        return 0.0
    span = len(previous_headings)
    return abs(float(wrap_degrees_signed(heading - previous_headings[0]))) / span


class _History:
    """The last samples of the vertical acceleration, heading and time, addressed by absolute index,
    and one pinned sample's time and heading (a step waiting to be confirmed may be older than the
    samples kept)."""

    def __init__(self, keep: int):
        self.keep, self.start = int(keep), 0
        self._vertical, self._heading, self._t = np.empty(0), np.empty(0), np.empty(0)
        self._pinned = None  # (index, time, heading)

    def append(self, vertical, heading, t) -> None:
        self._vertical = np.concatenate((self._vertical, np.asarray(vertical, float)))
        self._heading = np.concatenate((self._heading, np.asarray(heading, float)))
        self._t = np.concatenate((self._t, np.asarray(t, float)))

    def pin(self, index: int) -> None:
        """Keep sample ``index``'s time and heading past :meth:`trim` (while it is still kept now)."""
        if self._pinned is not None and self._pinned[0] == index:
            return
        position = index - self.start
        if 0 <= position < len(self._t):
            self._pinned = (index, float(self._t[position]), self._heading[position])

    def trim(self) -> None:
        cut = len(self._vertical) - self.keep
        if cut > 0:
            self._vertical, self._heading = self._vertical[cut:].copy(), self._heading[cut:].copy()
            self._t = self._t[cut:].copy()
            self.start += cut

    def times(self, index: np.ndarray) -> np.ndarray:
        """The timestamp [s] of each sample ``index`` (clipped to the samples kept, unless pinned)."""
        out = self._t[np.minimum(np.maximum(index - self.start, 0), len(self._t) - 1)]
        pinned = self._pinned
        if pinned is not None and pinned[0] < self.start:
            out = np.where(index == pinned[0], pinned[1], out)
        return out

    def vertical_all(self) -> np.ndarray:
        return self._vertical

    def bounds(self, begin: np.ndarray, end: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions in :meth:`vertical_all` of the absolute ranges ``[begin, end)`` (clipped to the
        samples kept)."""
        return np.maximum(begin - self.start, 0), np.maximum(end - self.start, 0)

    def headings_all(self) -> np.ndarray:
        return self._heading

    def headings(self, index: np.ndarray) -> np.ndarray:
        out = self._heading[np.clip(index - self.start, 0, len(self._heading) - 1)]
        pinned = self._pinned
        if pinned is not None and pinned[0] < self.start:
            out = np.where(index == pinned[0], pinned[2], out)
        return out


def circular_means_of_segments(heading_deg, begin, end) -> np.ndarray:
    """Circular mean [deg, in (−180, 180]] of ``heading_deg[begin[k]:end[k]]`` for every k, at once.

    The segments are grouped by length and each group is one (k, n) array of unit vectors summed
    along its rows, so a segment's mean depends on its samples only (not on where it sits in the
    array: the same floats whatever the chunking). An empty segment gives NaN."""
    heading_deg = np.asarray(heading_deg, dtype=float)
    begin = np.asarray(begin, dtype=np.int64)
    end = np.minimum(np.asarray(end, dtype=np.int64), len(heading_deg))
    size = np.maximum(end - begin, 0)
    out = np.full(len(size), np.nan)
    for n in np.unique(size[size > 0]).tolist():
        rows = np.flatnonzero(size == n)
        out[rows] = circular_mean_deg(heading_deg[begin[rows, None] + np.arange(n)], axis=1)
    return out


class FixedHeading:
    """A heading source for recordings without one: every step along ``heading_deg`` (distance only)."""

    def __init__(self, heading_deg: float = 0.0):
        self.heading_deg = float(heading_deg)

    def reset(self) -> None:
        pass

    def update(self, chunk: Mapping[str, np.ndarray]) -> np.ndarray:
        return np.full(len(chunk["t"]), self.heading_deg)


def track_queue(tracker: Tracker, source: queue_module.Queue, stop=None) -> Iterator[StepEvent]:
    """Steps from chunks a reader thread puts on ``source``; ``stop`` (default None) ends the stream.

    ``Queue.get`` blocks until a chunk arrives, so the consumer sleeps instead of spinning — the
    replacement for the thesis's busy-waited lock (appendix P3–P5).
    """
    while True:
        chunk = source.get()
        if chunk is stop:
            yield from tracker.flush()
            return
        yield from tracker.update(chunk)
