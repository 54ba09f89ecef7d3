"""The corrected dead-reckoning tracker: one streaming pipeline (thesis ch. 6.2, corrected).

The thesis ran three threads sharing lists under a busy-waited string lock (appendix P3–P5). Here
the same stages are one pipeline, fed a chunk of samples at a time:

    chunk ─► moving average of a_z ─► sign changes (extrema) ─► step rules ─► Weinberg length
          └► heading source (circular mean, declination) ──────────────────► x += L sin h, y += L cos h

Each chunk is processed with numpy; only a small state crosses chunk boundaries (the last window
of samples, the last extremum, the running max/min since the last step, the position), so memory
stays bounded however long the tracker runs. There are no threads and no waiting inside; a live
device feeds it from a reader thread through a queue (:func:`track_queue`, which blocks on the
queue instead of spinning). :func:`track` is the batch form and gives identical steps.

The step rules are those of ch. 2.1 / appendix P4 with the printed code's errors corrected
(DEVIATIONS.md D-6.x): a step is a local minimum of the smoothed vertical acceleration that follows
a local maximum; extrema closer than ``min_extremum_gap_s`` to the previous one are ignored, as are
two of the same kind in a row; a step counts when the raw vertical range since the last step
reaches ``min_vertical_range`` and a raw horizontal range (x or y) reaches ``min_horizontal_range``
(appendix P5). Its length is Weinberg's on the raw range (ch. 5.2).

Units: s, Hz, m/s², m, degrees (headings, cw from north); map x east, y north. Parameters are in
physical units so the tracker works at any rate; the thesis's values (20 Hz, appendix P2):
8 samples = 0.40 s smoothing, 4 samples = 0.20 s between extrema, 0.20 and 0.15 g ranges
(= 1.961 and 1.471 m/s², D-6.5), K = 0.95 for ΔA in g (= 0.537 for ΔA in m/s², D-5.1).
"""

from __future__ import annotations

import queue as queue_module
from collections.abc import Iterator, Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .conventions import STANDARD_GRAVITY
from .heading import THESIS_WINDOW_S, HeadingSource, source_for
from .recording import Recording, ensure_uniform
from .step_length import weinberg
from .streaming import MovingSum, samples_for

_PEAK, _TROUGH = 1, -1


@dataclass(frozen=True)
class TrackerParams:
    """Tracker settings, physical units; defaults are the thesis's constants converted."""

    rate_hz: float = 20.0
    smoothing_s: float = THESIS_WINDOW_S
    min_extremum_gap_s: float = 0.20
    min_vertical_range: float = 0.20 * STANDARD_GRAVITY  # m/s²
    min_horizontal_range: float = 0.15 * STANDARD_GRAVITY  # m/s²
    K: float = 0.95
    K_units: str = "g"
    start_x: float = 0.0
    start_y: float = 0.0
    heading_offset_deg: float = 0.0

    def with_rate(self, rate_hz: float) -> TrackerParams:
        return TrackerParams(**{**self.__dict__, "rate_hz": float(rate_hz)})


@dataclass(frozen=True)
class StepEvent:
    """One accepted step: time [s], sample index, length [m], heading [deg], position after it [m]."""

    t: float
    index: int
    length_m: float
    heading_deg: float
    x: float
    y: float
    vertical_range: float  # raw a_z max − min over the step [m/s²]


class Tracker:
    """Streaming tracker: ``update(chunk)`` returns the steps completed in that chunk."""

    def __init__(self, params: TrackerParams = TrackerParams(), heading_source: HeadingSource | None = None):
        self.params = params
        self.heading_source = heading_source
        self._n = samples_for(params.smoothing_s, params.rate_hz)
        self._gap = samples_for(params.min_extremum_gap_s, params.rate_hz, minimum=0)
        # The smoothed signal lags the raw one by (n − 1)/2 samples; the extremum sits one sample
        # before the sign change that reveals it. Step times are moved back by both.
        self._lag_s = (1.0 + (self._n - 1) / 2.0) / params.rate_hz
        self._smooth = MovingSum(self._n)
        self.reset()

    def reset(self) -> None:
        self._smooth.reset()
        if self.heading_source is not None:
            self.heading_source.reset()
        self._seen = 0
        self._last_value = None
        self._last_sign = 0
        self._last_extremum = -(10 ** 12)
        self._last_type = _TROUGH  # a step needs a maximum first
        self._ranges = np.array([np.inf, -np.inf] * 3)  # z min, z max, x min, x max, y min, y max
        self.x, self.y = self.params.start_x, self.params.start_y
        self.n_steps = 0
        self.distance_m = 0.0

    def update(self, chunk: Mapping[str, np.ndarray]) -> list[StepEvent]:
        t = np.asarray(chunk["t"], dtype=float)
        m = len(t)
        if m == 0:
            return []
        raw = np.column_stack((chunk["az"], chunk["ax"], chunk["ay"])).astype(float)
        if self.heading_source is None:
            self.heading_source = source_for(chunk.keys(), self.params.rate_hz)
        heading = np.asarray(self.heading_source.update(chunk), dtype=float) + self.params.heading_offset_deg
        total, count = self._smooth.update(raw[:, 0])
        smooth = total[:, 0] / count
        previous = smooth[0] if self._last_value is None else self._last_value
        diff = np.diff(smooth, prepend=previous)
        sign = np.where(diff >= 0, 1, -1)
        if self._last_value is None:
            sign[0] = 0  # no slope before the first sample
        before = np.concatenate(([self._last_sign], sign[:-1]))
        change = np.flatnonzero((sign != before) & (before != 0) & (sign != 0))
        events = self._apply_rules(change, before[change], raw, t, heading)
        self._last_value, self._last_sign = smooth[-1], int(sign[-1])
        self._seen += m
        return events

    def flush(self) -> list[StepEvent]:
        """End of input: a step needs the sign change after its minimum, so none is pending."""
        return []

    def _apply_rules(self, change, before_sign, raw, t, heading) -> list[StepEvent]:
        m = len(raw)
        # Raw min/max of each segment ending at a sign change, so the loop below folds scalars.
        starts = np.concatenate(([0], change + 1))
        starts = starts[starts < m]
        seg_min = np.minimum.reduceat(raw, starts, axis=0)
        seg_max = np.maximum.reduceat(raw, starts, axis=0)
        ranges = self._ranges
        p = self.params
        events = []
        for j, i in enumerate(change):
            ranges = _fold(ranges, seg_min[j], seg_max[j])
            index = self._seen + int(i)
            kind = _PEAK if before_sign[j] > 0 else _TROUGH  # rising then falling: a maximum
            if index - 1 - self._last_extremum < self._gap or kind == self._last_type:
                continue
            self._last_extremum, self._last_type = index - 1, kind
            if kind != _TROUGH:
                continue
            vertical = ranges[1] - ranges[0]
            if vertical < p.min_vertical_range:
                continue
            horizontal_ok = max(ranges[3] - ranges[2], ranges[5] - ranges[4]) >= p.min_horizontal_range
            ranges = np.array([np.inf, -np.inf] * 3)
            if not horizontal_ok:
                continue  # P5: the buffer is dropped, the step is not counted
            length = float(weinberg(vertical, p.K, p.K_units))
            h = float(heading[i])
            self.x += length * np.sin(np.deg2rad(h))
            self.y += length * np.cos(np.deg2rad(h))
            self.n_steps += 1
            self.distance_m += length
            events.append(StepEvent(float(t[i]) - self._lag_s, index - 1, length, h % 360.0, self.x, self.y,
                                    float(vertical)))
        if len(starts) > len(change):
            ranges = _fold(ranges, seg_min[-1], seg_max[-1])
        self._ranges = ranges
        return events


def _fold(ranges, seg_min, seg_max):
    return np.array([min(ranges[0], seg_min[0]), max(ranges[1], seg_max[0]),
                     min(ranges[2], seg_min[1]), max(ranges[3], seg_max[1]),
                     min(ranges[4], seg_min[2]), max(ranges[5], seg_max[2])])


@dataclass
class TrackResult:
    """Steps (one row per step) and the track: the start point then the position after each step."""

    steps: pd.DataFrame
    start_t: float
    start: tuple[float, float]

    @property
    def track(self) -> np.ndarray:
        """Array (n_steps + 1, 3) of ``t, x, y``."""
        head = np.array([[self.start_t, *self.start]])
        return np.vstack((head, self.steps[["t", "x", "y"]].to_numpy())) if len(self.steps) else head

    @property
    def distance_m(self) -> float:
        return float(self.steps["length_m"].sum())


def events_frame(events: list[StepEvent]) -> pd.DataFrame:
    columns = ["t", "index", "length_m", "heading_deg", "x", "y", "vertical_range"]
    return pd.DataFrame([e.__dict__ for e in events], columns=columns)


def columns_of(recording: Recording) -> dict[str, np.ndarray]:
    return {name: recording.samples[name].to_numpy() for name in recording.samples.columns}


def make_tracker(recording: Recording, params: TrackerParams | None = None,
                 heading_source: HeadingSource | None = None, declination_deg: float | None = None,
                 heading: str = "compass") -> Tracker:
    """A tracker set up for a recording's rate, with the default heading source for its columns."""
    params = (params or TrackerParams()).with_rate(recording.rate_hz)
    if declination_deg is None:
        declination_deg = float(recording.meta.get("declination_deg", 0.0))
    if heading_source is None:
        heading_source = source_for(recording.samples.columns, params.rate_hz, declination_deg,
                                    prefer=heading)
    return Tracker(params, heading_source)


def track(recording: Recording, params: TrackerParams | None = None,
          heading_source: HeadingSource | None = None, declination_deg: float | None = None,
          heading: str = "compass") -> TrackResult:
    """Batch tracking of a whole recording (made uniform first if its sampling is irregular)."""
    recording = ensure_uniform(recording)
    tracker = make_tracker(recording, params, heading_source, declination_deg, heading)
    events = tracker.update(columns_of(recording)) + tracker.flush()
    start = (tracker.params.start_x, tracker.params.start_y)
    return TrackResult(events_frame(events), float(recording.t[0]), start)


def iter_chunks(columns: Mapping[str, np.ndarray], sizes) -> Iterator[dict[str, np.ndarray]]:
    """Split column arrays into consecutive chunks of the given sizes (the last takes the rest)."""
    n = len(next(iter(columns.values())))
    start = 0
    for size in sizes:
        if start >= n:
            return
        yield {k: v[start:start + int(size)] for k, v in columns.items()}
        start += int(size)
    if start < n:
        yield {k: v[start:] for k, v in columns.items()}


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
