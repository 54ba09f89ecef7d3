"""The dead-reckoning tracker as a composition: step detector × step-length model × heading source.

    Tracker(params, heading_source=None, detector=None, model=None)

* ``detector`` — ``None`` for the chapter-6 step rules below (the thesis's system, corrected), or any
  :class:`pdr_lib.steps.StepDetector` (``DETECTORS[name]()``), fed the vertical acceleration
  (:mod:`pdr_lib.steps.vertical`, gravity projection) of each chunk;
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
are the same as one batch call (:func:`track`). A :class:`StepEvent` carries what later stages need
— time ``t`` [s], ``length_m``, ``heading_deg`` and the position after it — so a landmark or map
stage can consume the stream of events without knowing which detector, model or source made them.

The chapter-6 step rules (the default detector):

The thesis ran three threads sharing lists under a busy-waited string lock (appendix P3–P5). Here
the same stages are one pipeline, fed a chunk of samples at a time:

    chunk ─► moving average of a_z ─► sign changes (extrema) ─► step rules ─► Weinberg length
          └► heading source (circular mean, declination) ──────────────────► x += L sin h, y += L cos h

Each chunk is processed with numpy; only a small state crosses chunk boundaries (the last window
of samples, the last extremum, the running max/min since the last step, the position), so memory
stays bounded however long the tracker runs. There are no threads and no waiting inside; a live
device feeds it from a reader thread through a queue (:func:`track_queue`, which blocks on the
queue instead of spinning). :func:`track` is the batch form and gives identical steps.

The step rules follow ch. 2.1 / appendix P4–P5 with the printed code's errors corrected and its
fragile parts replaced (docs/deviations/ch6.md D-6.1–D-6.8): a step is a local *minimum* of the smoothed
vertical acceleration after a local *maximum*; the smoothed signal must fall ``min_swing`` from the
maximum to the minimum and rise ``min_swing`` again after it (hysteresis: plateau wiggles of the
moving average are not extrema); of several minima in one fall the lowest wins; steps are at least
``min_step_interval_s`` apart. A step counts when the raw vertical range since the last step reaches
``min_vertical_range`` and a raw horizontal range (x or y) reaches ``min_horizontal_range``
(appendix P5). Its length is Weinberg's on the raw range (ch. 5.2); it is emitted when the rise
confirms it, about half a step later, with the time of its minimum (the smoothing lag removed).

Units: s, Hz, m/s², m, degrees (headings, cw from north); map x east, y north. Parameters are in
physical units so the tracker works at any rate. From the thesis's values (20 Hz, appendix P2):
8 samples = 0.40 s smoothing; 0.20 and 0.15 m/s² ranges (the unit the code's comments give, kept
by measurement, D-6.5); K = 0.95 for ΔA in g (= 0.537 for ΔA in m/s², D-5.1). New: 0.30 s between
steps (ch. 2: steps come at most ~3 Hz) instead of 4 samples between extrema, and a 0.3 m/s² swing.
"""

from __future__ import annotations

import itertools
import queue as queue_module
from collections.abc import Iterator, Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from pdr_lib.conventions import wrap_degrees_signed
from pdr_lib.heading.circular import circular_mean_deg
from pdr_lib.heading.sources import BATCH_ONLY, THESIS_WINDOW_S, HeadingSource, source_for
from pdr_lib.io.recording import Recording, ensure_uniform
from pdr_lib.length.models import StepLengthModel, Weinberg, features_of_segments, turn_factor
from pdr_lib.signal.filters import MovingSum, samples_for
from pdr_lib.steps.base import MAX_STEP_S, StepDetector
from pdr_lib.steps.vertical import VerticalStream

#: Samples per update in the batch form :func:`track`.
BATCH_CHUNK = 65_536
#: From this many samples :func:`track` prepares the chunks (headings, smoothing, extrema) on a
#: second thread, at most :data:`PREPARE_AHEAD_CHUNKS` ahead of the step rules.
PREPARE_AHEAD_SAMPLES = 262_144
PREPARE_AHEAD_CHUNKS = 2

#: The ways a step takes its heading from the heading source's samples (``TrackerParams.step_heading``).
STEP_HEADINGS = ("sample", "step", "stride")


@dataclass(frozen=True)
class TrackerParams:
    """Tracker settings, physical units; defaults are the thesis's constants converted."""

    rate_hz: float = 20.0
    smoothing_s: float = THESIS_WINDOW_S
    min_step_interval_s: float = 0.30  # s; steps come at most ~3 Hz (ch. 2)
    min_swing: float = 0.3  # m/s², fall and rise of the smoothed a_z around a step's minimum (D-6.8)
    min_vertical_range: float = 0.20  # m/s² (D-6.5)
    min_horizontal_range: float = 0.15  # m/s² (D-6.5)
    K: float = 0.95
    K_units: str = "g"
    start_x: float = 0.0
    start_y: float = 0.0
    heading_offset_deg: float = 0.0
    #: Heading change [deg] that halves a step (None: no turn shortening; the thesis had none).
    turn_half_deg: float | None = None
    #: Step features to compute: "model" (those the step-length model reads) or "all" (for refitting
    #: other models on the same steps); the others are NaN in the step events.
    step_features: str = "model"
    #: Each step's heading (:data:`STEP_HEADINGS`): "sample" — the heading source's at the step's
    #: sample; "step" — the circular mean over the step (from the previous step's sample through
    #: its own); "stride" — over the stride ending at it (the two steps' samples).
    step_heading: str = "sample"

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
    duration: float = float("nan")  # s since the previous step (NaN: first step or after a pause)
    variance: float = float("nan")  # of the vertical acceleration over the step [(m/s²)²]
    excursion: float = float("nan")  # vertical excursion over the step [m]
    turn_deg: float = float("nan")  # heading change per step (half the stride's) [deg]


@dataclass
class _Prepared:
    """A chunk as :meth:`Tracker._prepare` leaves it for :meth:`Tracker._consume`: its samples and
    headings and, for the chapter-6 rules, the smoothed signal's extrema (absolute index of each,
    the slope before it, its smoothed value, its time and heading) and the raw (z, x, y) min/max of
    each segment between sign changes."""

    t: np.ndarray
    raw: np.ndarray
    heading: np.ndarray
    index: list | None = None
    rising_before: list | None = None
    value: list | None = None
    t_at: list | None = None
    heading_at: list | None = None
    seg_min: np.ndarray | None = None
    seg_max: np.ndarray | None = None


class Tracker:
    """Streaming tracker: ``update(chunk)`` returns the steps completed in that chunk."""

    def __init__(self, params: TrackerParams = TrackerParams(), heading_source: HeadingSource | None = None,
                 detector: StepDetector | None = None, model: StepLengthModel | None = None):
        self.params = params
        self.heading_source = heading_source
        self.detector = detector
        self.model = model if model is not None else Weinberg(params.K, params.K_units)
        if params.step_heading not in STEP_HEADINGS:
            raise ValueError(f"step_heading must be one of {', '.join(STEP_HEADINGS)}, "
                             f"not {params.step_heading!r}")
        # Recent vertical acceleration and headings, for each step's features and the stride's turn:
        # the longest step (two for a stride's heading) plus the latency with which a step is reported.
        latency = detector.core(params.rate_hz).latency if detector is not None else int(params.rate_hz)
        steps_back = 2 if params.step_heading == "stride" else 1
        self._keep = steps_back * (int(MAX_STEP_S * params.rate_hz) + 1) + int(latency) + 2
        self._n = samples_for(params.smoothing_s, params.rate_hz)
        self._gap = samples_for(params.min_step_interval_s, params.rate_hz, minimum=0)
        # The smoothed signal lags the raw one by (n − 1)/2 samples; the extremum sits one sample
        # before the sign change that reveals it. Step times are moved back by both.
        self._lag_s = (1.0 + (self._n - 1) / 2.0) / params.rate_hz
        self._smooth = MovingSum(self._n)
        self.reset()

    def reset(self) -> None:
        self._smooth.reset()
        if self.heading_source is not None:
            self.heading_source.reset()
        self._history = _History(self._keep)
        self._step_headings = []  # headings of the last two steps (for the stride's turn)
        self._previous_index = None
        self._previous_begin = None  # first sample of the last step (for a stride's heading)
        self._pending = []  # (index, time, ΔA, heading or None) of the steps found in this chunk
        if self.detector is not None:
            self._vertical = VerticalStream(self.params.rate_hz, "auto")
            self._stream = self.detector.stream(self.params.rate_hz)
        self._seen = 0
        self._prepared_rows = 0  # samples _prepare has seen (it may run ahead of _seen)
        self._last_value = None
        self._last_sign = 0
        self._seeking_trough = False
        self._peak = None  # (smoothed value, index) of the best maximum so far
        self._trough = None  # (smoothed value, index, time, heading) of the best minimum after it
        self._last_step = -(10 ** 12)  # index of the last step's minimum
        self._ranges = _EMPTY  # raw z, x, y (min, max) from the last step through the best minimum
        self._after = _EMPTY  # raw ranges after the best minimum
        self.x, self.y = self.params.start_x, self.params.start_y
        self.n_steps = 0
        self.distance_m = 0.0

    def update(self, chunk: Mapping[str, np.ndarray]) -> list[StepEvent]:
        return _events(self.update_columns(chunk))

    def flush(self) -> list[StepEvent]:
        """End of input: a minimum still waiting for the rise that confirms it counts as a step."""
        return _events(self.flush_columns())

    def update_columns(self, chunk: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """:meth:`update` as columns (name → array, one row per step; :data:`STEP_COLUMNS`): the same
        numbers without one Python object per step (the batch form's path)."""
        prepared = self._prepare(chunk)
        return _no_steps() if prepared is None else self._consume(prepared)

    def _prepare(self, chunk: Mapping[str, np.ndarray]) -> _Prepared | None:
        """The part of an update that depends on the samples alone, not on the steps found so far:
        the headings, the smoothed signal's turns and the raw ranges between them (numpy, which
        releases the GIL). Its state (the heading source, the smoothing, the last slope) is its own,
        so :func:`track` runs it a few chunks ahead on a second thread: the same calls in the same
        order, the same floats."""
        t = np.asarray(chunk["t"], dtype=float)
        m = len(t)
        if m == 0:
            return None
        raw = np.column_stack((chunk["az"], chunk["ax"], chunk["ay"])).astype(float)
        if self.heading_source is None:
            self.heading_source = source_for(chunk.keys(), self.params.rate_hz,
                                             prefer="compass" if "heading" in chunk else "auto")
        heading = np.asarray(self.heading_source.update(chunk), dtype=float) + self.params.heading_offset_deg
        if self.detector is not None:
            return _Prepared(t, raw, heading)
        total, count = self._smooth.update(raw[:, 0])
        smooth = total[:, 0] / count
        previous = smooth[0] if self._last_value is None else self._last_value
        with_previous = np.concatenate(([previous], smooth))
        sign = np.where(np.diff(with_previous) >= 0, 1, -1)
        if self._last_value is None:
            sign[0] = 0  # no slope before the first sample
        before = np.concatenate(([self._last_sign], sign[:-1]))
        change = np.flatnonzero((sign != before) & (before != 0) & (sign != 0))
        self._last_value, self._last_sign = smooth[-1], int(sign[-1])
        # The extremum is the sample before the sign change that reveals it. The raw ranges a step is
        # judged by are min/max over runs of whole segments between sign changes (see _apply_rules).
        starts = np.concatenate(([0], change + 1))
        starts = starts[starts < m]
        seen, self._prepared_rows = self._prepared_rows, self._prepared_rows + m
        return _Prepared(t, raw, heading, (change + (seen - 1)).tolist(), before[change].tolist(),
                         with_previous[change].tolist(), t[change].tolist(), heading[change].tolist(),
                         np.minimum.reduceat(raw, starts, axis=0), np.maximum.reduceat(raw, starts, axis=0))

    def _consume(self, prepared: _Prepared) -> dict[str, np.ndarray]:
        """The rest of an update: the step rules (or the detector) on a chunk :meth:`_prepare` made."""
        if self.detector is not None:
            return self._update_detector(prepared.raw, prepared.t, prepared.heading)
        self._history.append(prepared.raw[:, 0], prepared.heading, prepared.t)
        self._apply_rules(prepared)
        self._seen += len(prepared.t)
        steps = self._emit_pending()
        self._history.trim()
        return steps

    def flush_columns(self) -> dict[str, np.ndarray]:
        """:meth:`flush` as columns (see :meth:`update_columns`)."""
        if self.detector is not None:
            for s in self._stream.flush():
                self._pending.append((s.index, self._history.time(s.index), s.a_max - s.a_min, None))
            return self._emit_pending()
        if self._seeking_trough and self._trough is not None:
            self._step()
        self._seeking_trough, self._peak, self._trough = False, None, None
        return self._emit_pending()

    def _update_detector(self, raw, t, heading) -> list[StepEvent]:
        """Any :class:`StepDetector` on the vertical acceleration (gravity projection) of the chunk."""
        acc = raw[:, [1, 2, 0]]  # back to x, y, z
        vertical = self._vertical.update(acc)
        self._history.append(vertical, heading, t)
        x = np.column_stack((acc[:, 0], vertical)) if self.detector.input_kind == "foot" else vertical
        found = self._stream.update(x)
        self._seen += len(t)
        for s in found:
            # the step's time is its sample's timestamp (not start + index / rate: a rate off by 1 %
            # would put the steps of a minute's walk 0.6 s late)
            self._pending.append((s.index, self._history.time(s.index), s.a_max - s.a_min, None))
        steps = self._emit_pending()
        self._history.trim()
        return steps

    def _emit_pending(self) -> dict[str, np.ndarray]:
        """Features, lengths and positions of the steps found in this chunk, all at once.

        The same floats as taking the steps one by one: features row-wise per segment length
        (:func:`pdr_lib.length.models.features_of_segments`), lengths by the model's ``lengths_of``,
        and positions and distance as running sums in step order (``np.cumsum`` adds in sequence).
        """
        pending, self._pending = self._pending, []
        if not pending:
            return _no_steps()
        p, fs = self.params, self.params.rate_hz
        n = len(pending)
        index = np.fromiter((s[0] for s in pending), dtype=np.int64, count=n)
        t = np.fromiter((s[1] for s in pending), dtype=float, count=n)
        delta_a = np.fromiter((s[2] for s in pending), dtype=float, count=n)
        last = -1 if self._previous_index is None else self._previous_index
        previous = np.concatenate(([last], index[:-1]))
        isolated = index - previous > MAX_STEP_S * fs
        if self._previous_index is None:
            isolated[0] = True
        begin = np.where(isolated, np.maximum(index - int(round(fs / 1.8)), 0), previous)
        h = self._step_headings_of(pending, index, begin, isolated)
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

    def _step_headings_of(self, pending, index, begin, isolated) -> np.ndarray:
        """Each step's heading [deg] (``params.step_heading``).

        "sample": rules steps carry the heading at their minimum, a detector's step reads it from
        the history at its sample. "step": the circular mean of the history's headings over the
        samples the step's features use (``begin`` through ``index``). "stride": from the previous
        step's first sample through this one (an isolated step: its own samples)."""
        mode = self.params.step_heading
        if mode == "sample":
            given = [s[3] for s in pending]
            if any(h is None for h in given):
                return self._history.headings(index)
            return np.array(given, dtype=float)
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

    def _apply_rules(self, prepared: _Prepared) -> None:
        """Hysteresis on the smoothed signal: a maximum, a fall of ``min_swing``, the lowest minimum,
        a rise of ``min_swing`` — then the step at that minimum is confirmed (D-6.8) and queued.

        The raw ranges a step is judged by (P5) are min/max over runs of whole segments between sign
        changes, so the loop keeps only where the runs start — ``ranges`` over segments [a, b) (from
        the last step through the best minimum), ``after`` over [b, c) — plus what came before this
        chunk (``self._ranges``, ``self._after``, folded); each step's ranges are reduced after it.
        """
        seg_min, seg_max = prepared.seg_min, prepared.seg_max
        swing, gap = self.params.min_swing, self._gap
        seeking, peak, trough, last_step = self._seeking_trough, self._peak, self._trough, self._last_step
        carry_ranges, carry_after = self._ranges, self._after
        a = b = 0
        # Per closed step: a, b, its minimum; and the ranges carried from before the chunk for the
        # few steps that have any (the others' are _EMPTY, which folds to nothing).
        closed_a, closed_b, closed_troughs, carried = [], [], [], {}
        # Times and headings where a minimum may be (the samples before sign changes), as floats.
        t_at, heading_at = prepared.t_at, prepared.heading_at
        for j, (index, rising_before, value) in enumerate(zip(prepared.index, prepared.rising_before,
                                                              prepared.value)):
            c = j + 1  # segments [0, c) seen
            if not seeking:
                b = c  # the segment joins ``ranges`` (``after`` is empty)
            if rising_before > 0:  # rising then falling: a maximum
                if seeking and value - trough[0] >= swing:
                    if carry_ranges is not _EMPTY:
                        carried[len(closed_a)] = carry_ranges
                    closed_a.append(a)
                    closed_b.append(b)
                    closed_troughs.append(trough)
                    last_step = trough[1]
                    carry_ranges, carry_after, a, b = carry_after, _EMPTY, b, c  # ranges ← after
                    seeking, trough = False, None
                    peak = (value, index)
                elif not seeking and (peak is None or value > peak[0]):
                    peak = (value, index)
            else:
                if peak is None or index - last_step < gap:
                    continue
                if seeking:
                    if value < trough[0]:
                        trough = (value, index, t_at[j], heading_at[j])
                        if carry_after is not _EMPTY:  # folding _EMPTY in changes nothing
                            carry_ranges = _fold(carry_ranges, *_unpack(carry_after))
                        carry_after, b = _EMPTY, c
                elif peak[0] - value >= swing:
                    seeking, trough, carry_after, b = True, (value, index, t_at[j], heading_at[j]), _EMPTY, c
        c = len(seg_min)  # the segment after the last sign change, if any, joins too
        if not seeking:
            b = c
        self._seeking_trough, self._peak, self._trough, self._last_step = seeking, peak, trough, last_step
        self._ranges = _fold(carry_ranges, *_span(seg_min, seg_max, a, b))
        self._after = _fold(carry_after, *_span(seg_min, seg_max, b, c))
        if closed_a:
            self._close_steps(closed_a, closed_b, closed_troughs, carried, seg_min, seg_max)

    def _close_steps(self, closed_a, closed_b, troughs, carried, seg_min, seg_max) -> None:
        """The P5 range test of the steps closed in a chunk, at once; those passing are queued.

        Step k's raw ranges are those of segments [a_k, b_k) folded with ``carried[k]`` when given."""
        p = self.params
        n = len(closed_a)
        a = np.array(closed_a, dtype=np.int64)
        b = np.array(closed_b, dtype=np.int64)
        low, high = np.full((n, 3), np.inf), np.full((n, 3), -np.inf)
        nonempty = np.flatnonzero(b > a)
        if len(nonempty):  # the runs follow one another: [a_k, b_k) then [b_k, …)
            bounds = a[nonempty]
            cut = int(b[nonempty[-1]])
            bounds = np.append(bounds, cut) if cut < len(seg_min) else bounds
            low[nonempty] = np.minimum.reduceat(seg_min, bounds, axis=0)[:len(nonempty)]
            high[nonempty] = np.maximum.reduceat(seg_max, bounds, axis=0)[:len(nonempty)]
        if carried:
            rows = list(carried)
            before = np.array([carried[k] for k in rows], dtype=float).reshape(len(rows), 6)
            low[rows] = np.minimum(low[rows], before[:, 0::2])
            high[rows] = np.maximum(high[rows], before[:, 1::2])
        vertical = high[:, 0] - low[:, 0]
        horizontal = np.maximum(high[:, 1] - low[:, 1], high[:, 2] - low[:, 2])
        # P5: a step without the vertical and horizontal ranges is dropped, its samples with it
        counted = ~((vertical < p.min_vertical_range) | (horizontal < p.min_horizontal_range))
        lag = self._lag_s
        self._pending += [(trough[1], trough[2] - lag, v, trough[3])
                          for trough, v in zip(itertools.compress(troughs, counted.tolist()),
                                               vertical[counted].tolist())]

    def _step(self) -> None:
        """Close the step at the best minimum; the samples after it start the next step."""
        p = self.params
        r = self._ranges
        _, index, t, h = self._trough
        self._last_step = index
        self._ranges, self._after = self._after, _EMPTY
        self._seeking_trough, self._trough = False, None
        vertical = r[1] - r[0]
        if vertical < p.min_vertical_range or max(r[3] - r[2], r[5] - r[4]) < p.min_horizontal_range:
            return  # P5: the samples are dropped, the step is not counted
        self._pending.append((index, t - self._lag_s, vertical, h))


def _stride_turn(previous_headings: list[float], heading: float) -> float:
    """Heading change per step [deg]: half the change over the stride (two steps) ending here."""
    if not previous_headings:
        return 0.0
    span = len(previous_headings)
    return abs(float(wrap_degrees_signed(heading - previous_headings[0]))) / span


class _History:
    """The last samples of the vertical acceleration, heading and time, addressed by absolute index."""

    def __init__(self, keep: int):
        self.keep, self.start = int(keep), 0
        self._vertical, self._heading, self._t = np.empty(0), np.empty(0), np.empty(0)

    def append(self, vertical, heading, t) -> None:
        self._vertical = np.concatenate((self._vertical, np.asarray(vertical, float)))
        self._heading = np.concatenate((self._heading, np.asarray(heading, float)))
        self._t = np.concatenate((self._t, np.asarray(t, float)))

    def trim(self) -> None:
        cut = len(self._vertical) - self.keep
        if cut > 0:
            self._vertical, self._heading = self._vertical[cut:].copy(), self._heading[cut:].copy()
            self._t = self._t[cut:].copy()
            self.start += cut

    def time(self, index: int) -> float:
        """The timestamp [s] of sample ``index`` (clipped to the samples kept)."""
        return float(self._t[min(max(index - self.start, 0), len(self._t) - 1)])

    def vertical(self, begin: int, end: int) -> np.ndarray:
        return self._vertical[max(begin - self.start, 0):max(end - self.start, 0)]

    def vertical_all(self) -> np.ndarray:
        return self._vertical

    def bounds(self, begin: np.ndarray, end: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions in :meth:`vertical_all` of the absolute ranges ``[begin, end)`` (clipped, as
        :meth:`vertical` clips them)."""
        return np.maximum(begin - self.start, 0), np.maximum(end - self.start, 0)

    def headings_all(self) -> np.ndarray:
        return self._heading

    def heading(self, index: int) -> float:
        return self._heading[min(max(index - self.start, 0), len(self._heading) - 1)]

    def headings(self, index: np.ndarray) -> np.ndarray:
        return self._heading[np.clip(index - self.start, 0, len(self._heading) - 1)]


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


#: Empty raw ranges: z min, z max, x min, x max, y min, y max.
_EMPTY = (np.inf, -np.inf, np.inf, -np.inf, np.inf, -np.inf)


def _unpack(r):
    return (r[0], r[2], r[4]), (r[1], r[3], r[5])


def _span(seg_min, seg_max, first: int, end: int):
    """(mins, maxes) of z, x, y over segments [first, end) (infinite when empty), for :func:`_fold`."""
    if end <= first:
        return (np.inf,) * 3, (-np.inf,) * 3
    return seg_min[first:end].min(axis=0).tolist(), seg_max[first:end].max(axis=0).tolist()


def _fold(r, seg_min, seg_max):
    return (min(r[0], seg_min[0]), max(r[1], seg_max[0]), min(r[2], seg_min[1]), max(r[3], seg_max[1]),
            min(r[4], seg_min[2]), max(r[5], seg_max[2]))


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
        return float(self.steps["length_m"].sum()) if len(self.steps) else 0.0


#: The columns of a step (the fields of :class:`StepEvent`), in order.
STEP_COLUMNS = ("t", "index", "length_m", "heading_deg", "x", "y", "vertical_range", "duration", "variance",
                "excursion", "turn_deg")


def _no_steps() -> dict[str, np.ndarray]:
    return {name: np.empty(0, dtype=np.int64 if name == "index" else float) for name in STEP_COLUMNS}


def _events(columns: Mapping[str, np.ndarray]) -> list[StepEvent]:
    """One :class:`StepEvent` per row of step columns."""
    rows = zip(*(columns[name].tolist() for name in STEP_COLUMNS))
    return [StepEvent(*row) for row in rows]


def events_frame(events: list[StepEvent]) -> pd.DataFrame:
    return pd.DataFrame([e.__dict__ for e in events], columns=list(STEP_COLUMNS))


def steps_frame(columns: list[Mapping[str, np.ndarray]]) -> pd.DataFrame:
    """One DataFrame of the step columns of several chunks (:meth:`Tracker.update_columns`)."""
    columns = list(columns) or [_no_steps()]
    return pd.DataFrame({name: np.concatenate([c[name] for c in columns]) for name in STEP_COLUMNS})


def columns_of(recording: Recording) -> dict[str, np.ndarray]:
    return {name: recording.samples[name].to_numpy() for name in recording.samples.columns}


def has_heading(recording: Recording) -> bool:
    """Whether the recording has a heading source (a compass column or a magnetometer)."""
    return recording.has("heading") or all(recording.has(c) for c in ("mx", "my", "mz"))


def make_tracker(recording: Recording, params: TrackerParams | None = None,
                 heading_source: HeadingSource | None = None, declination_deg: float | None = None,
                 heading: str = "auto", detector: StepDetector | None = None,
                 model: StepLengthModel | None = None, **heading_options) -> Tracker:
    """A tracker set up for a recording's rate, with the heading source ``heading`` for its columns.

    ``auto`` (the default) is ``pdr track``'s choice, the one rule of
    :func:`pdr_lib.heading.setup.setup_heading` (evidence, calibration test, declination from the
    sidecar's place or ``declination_deg``); ``compass`` falls back to the magnetometer when there is
    no compass column (the thesis's system); the other names are :func:`pdr_lib.heading.sources.source_for`'s
    (which takes ``heading_options``). ``heading="none"`` tracks without a heading
    (:class:`FixedHeading` along the sidecar's start heading, else north): the distance and step
    count hold, the direction does not.
    """
    params = (params or TrackerParams()).with_rate(recording.rate_hz)
    if heading_source is None and heading == "auto" and not heading_options and recording.has("t"):
        from pdr_lib.heading.setup import setup_heading  # it imports this module's neighbours, not this one

        if has_heading(recording):  # as pdr track: else along one direction (heading "none")
            setup = setup_heading(recording, declination_deg=declination_deg)
            return Tracker(params, setup.source(recording), detector, model)
        heading = "none"
    if declination_deg is None:
        declination_deg = float(recording.meta.get("declination_deg", 0.0))
    if heading_source is None and heading == "none":
        heading_source = FixedHeading(float((recording.meta.get("start") or {}).get("heading_deg", 0.0)))
    if heading_source is None:
        columns = recording.samples.columns
        if heading == "compass" and "heading" not in columns:
            heading = "magnetometer"
        if heading in BATCH_ONLY:  # fitted on the whole recording, then replayed chunk by chunk
            heading_options = {**heading_options, "samples": columns_of(ensure_uniform(recording))}
        heading_source = source_for(columns, params.rate_hz, declination_deg, prefer=heading,
                                    **heading_options)
    return Tracker(params, heading_source, detector, model)


def track(recording: Recording, params: TrackerParams | None = None,
          heading_source: HeadingSource | None = None, declination_deg: float | None = None,
          heading: str = "auto", detector: StepDetector | None = None,
          model: StepLengthModel | None = None, **heading_options) -> TrackResult:
    """Batch tracking of a whole recording (made uniform first if its sampling is irregular)."""
    recording = ensure_uniform(recording)
    tracker = make_tracker(recording, params, heading_source, declination_deg, heading, detector, model,
                           **heading_options)
    # Fed in chunks (bit-identical to one update, see the streaming tests), each chunk's events made
    # a frame at once: temporaries and event objects stay the size of a chunk, not of a day.
    chunks = iter_chunks(columns_of(recording), itertools.repeat(BATCH_CHUNK))
    if len(recording.samples) >= PREPARE_AHEAD_SAMPLES:  # a long walk: _prepare on a second thread
        parts = [*map(tracker._consume, _prepared_ahead(tracker, chunks)), tracker.flush_columns()]
    else:
        parts = [*map(tracker.update_columns, chunks), tracker.flush_columns()]
    steps = steps_frame(parts)
    start = (tracker.params.start_x, tracker.params.start_y)
    return TrackResult(steps, float(recording.t[0]), start)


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


def _prepared_ahead(tracker: Tracker, chunks) -> Iterator[_Prepared]:
    """``tracker._prepare`` of each chunk, computed on a worker thread at most
    :data:`PREPARE_AHEAD_CHUNKS` ahead of the caller; an error there is raised here, in order."""
    import threading

    results: queue_module.Queue = queue_module.Queue(maxsize=PREPARE_AHEAD_CHUNKS)
    stop = threading.Event()
    done = object()

    def put(item) -> bool:
        while not stop.is_set():
            try:
                results.put(item, timeout=0.1)
                return True
            except queue_module.Full:
                continue
        return False

    def work() -> None:
        try:
            for chunk in chunks:
                prepared = tracker._prepare(chunk)
                if prepared is not None and not put(prepared):
                    return
            put(done)
        except BaseException as error:  # raised in the caller's thread
            put(error)

    worker = threading.Thread(target=work, name="tracker-prepare", daemon=True)
    worker.start()
    try:
        while True:
            item = results.get()
            if item is done:
                return
            if isinstance(item, BaseException):
                raise item
            yield item
    finally:
        stop.set()
        worker.join()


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


def calibrate_K(recording: Recording, distance_m: float, params: TrackerParams | None = None,
                **track_options) -> float:
    """Weinberg's K (in ``params.K_units``) that makes a known walk come out ``distance_m`` long.

    The per-user calibration of ch. 5.2/5.4: walk a measured distance, count and size the steps,
    scale K. Steps do not depend on K, so one run with K = 1 suffices.
    """
    params = params or TrackerParams()
    unit = TrackerParams(**{**params.__dict__, "K": 1.0})
    estimated = track(recording, unit, **track_options).distance_m
    if estimated <= 0:
        raise ValueError("no steps detected: cannot calibrate K on this walk")
    return float(distance_m) / estimated
