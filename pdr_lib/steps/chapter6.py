"""The chapter-6 step rules (thesis ch. 2.1 / 6.2, appendix P4–P5, corrected): the tracker's default.

The thesis ran three threads sharing lists under a busy-waited string lock (appendix P3–P5). Here
the rules are one detector fed a chunk of samples at a time::

    chunk ─► moving average of a_z ─► sign changes (extrema) ─► step rules ─► steps

Each chunk is processed with numpy; only a small state crosses chunk boundaries (the last window of
samples, the last extremum, the running max/min since the last step), so memory stays bounded however
long the detector runs.

The rules follow ch. 2.1 / appendix P4–P5 with the printed code's errors corrected and its fragile
parts replaced (docs/deviations/ch6.md D-6.1–D-6.8): a step is a local *minimum* of the smoothed
vertical acceleration after a local *maximum*; the smoothed signal must fall ``min_swing`` from the
maximum to the minimum and rise ``min_swing`` again after it (hysteresis: plateau wiggles of the
moving average are not extrema); of several minima in one fall the lowest wins; steps are at least
``min_step_interval_s`` apart. A step counts when the raw vertical range since the last step reaches
``min_vertical_range`` and a raw horizontal range (x or y) reaches ``min_horizontal_range``
(appendix P5). It is reported when the rise confirms it, about half a step later.

Unlike the other detectors of this folder, the rules read the sensor's raw axes (``input_kind =
"raw"``: (n, 3) body-frame x, y, z, the z axis taken as vertical, as the thesis's belt was worn;
no gravity projection) — the horizontal ranges need x and y. A step's ``a_max``/``a_min`` are the
raw z extremes over the step (P5's vertical range; Weinberg's ΔA, ch. 5.2). Its time is the
minimum's with the smoothing lag removed: the timestamp of the sample after the minimum (the sign
change that reveals it) less one sample and (n − 1)/2 samples of the n-sample moving average
(:meth:`Chapter6Detector.step_timing`).

Units: s, Hz, m/s². From the thesis's values (20 Hz, appendix P2): 8 samples = 0.40 s smoothing;
0.20 and 0.15 m/s² ranges (the unit the code's comments give, kept by measurement, D-6.5). New:
0.30 s between steps (ch. 2: steps come at most ~3 Hz) instead of 4 samples between extrema, and a
0.3 m/s² swing (D-6.8).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from pdr_lib.io.recording import Recording, ensure_uniform
from pdr_lib.signal.filters import MovingSum, samples_for
from pdr_lib.steps.base import Core, Step, StepDetector, StepEvents, StepStream

#: The thesis's smoothing window [s]: 8 samples at 20 Hz (appendix P2).
THESIS_SMOOTHING_S = 0.40


@dataclass(frozen=True)
class Chapter6Detector(StepDetector):
    """The tracker's chapter-6 rules as a detector: parameters in s and m/s² (module docstring)."""

    smoothing_s: float = THESIS_SMOOTHING_S
    min_step_interval_s: float = 0.30  # s; steps come at most ~3 Hz (ch. 2)
    min_swing: float = 0.3  # m/s², fall and rise of the smoothed a_z around a step's minimum (D-6.8)
    min_vertical_range: float = 0.20  # m/s² (D-6.5)
    min_horizontal_range: float = 0.15  # m/s² (D-6.5)
    name = "chapter6"
    input_kind = "raw"

    def core(self, fs: float) -> Chapter6Core:
        return Chapter6Core(self, fs)

    def stream(self, fs: float, t0: float = 0.0, vertical: str | None = None) -> Chapter6Stream:
        """A streaming detector fed raw (n, 3) accelerations x, y, z. ``vertical`` is accepted for the
        interface and not used: the rules read the sensor's z as vertical (the thesis's belt)."""
        return Chapter6Stream(self.core(fs), fs, t0, self.step_timing(fs))

    def step_timing(self, fs: float) -> tuple[int, float]:
        """The sample after the minimum (whose sign change reveals it), less the smoothing's lag: one
        sample and (n − 1)/2 samples of the n-sample moving average."""
        n = samples_for(self.smoothing_s, fs)
        return 1, (1.0 + (n - 1) / 2.0) / fs

    def input_from_recording(self, recording: Recording, vertical: str = "auto"):
        """``(acc (n, 3), fs, t)``: the raw body-frame axes on a uniform grid (``vertical`` unused)."""
        uniform = ensure_uniform(recording)
        return uniform.acc, float(uniform.rate_hz), uniform.t


@dataclass
class Prepared:
    """A chunk as :meth:`Chapter6Core.prepare` leaves it for :meth:`Chapter6Core.consume`: the smoothed
    signal's extrema (absolute index of each, the slope before it, its smoothed value) and the raw
    (z, x, y) min/max of each segment between sign changes."""

    length: int
    index: list
    rising_before: list
    value: list
    seg_min: np.ndarray
    seg_max: np.ndarray


#: Empty raw ranges: z min, z max, x min, x max, y min, y max.
_EMPTY = (np.inf, -np.inf, np.inf, -np.inf, np.inf, -np.inf)


class Chapter6Core(Core):
    """The rules' chunk processor. :meth:`prepare` depends on the samples alone (smoothing, sign
    changes, raw ranges: numpy, which releases the GIL), so a caller may run it ahead on another
    thread; :meth:`consume` applies the rules. ``process`` is the two in one (the :class:`Core`
    interface)."""

    def __init__(self, p: Chapter6Detector, fs: float):
        self.p = p
        # About a second: the rise that confirms a step comes within half a step while walking (a
        # minimum that waits longer is the stream's candidate, whose sample a caller pins).
        self.latency = int(fs)
        self._n = samples_for(p.smoothing_s, fs)
        self._gap = samples_for(p.min_step_interval_s, fs, minimum=0)
        self._smooth = MovingSum(self._n)
        self._prepared_rows = 0  # samples prepare has seen (it may run ahead of consume)
        self._last_value = None
        self._last_sign = 0
        self._seeking_trough = False
        self._peak = None  # (smoothed value, index) of the best maximum so far
        self._trough = None  # (smoothed value, index) of the best minimum after it
        self._last_step = -(10 ** 12)  # index of the last step's minimum
        self._ranges = _EMPTY  # raw z, x, y (min, max) from the last step through the best minimum
        self._after = _EMPTY  # raw ranges after the best minimum
        self._found = ([], [], [])  # index, z max, z min of the steps counted in this chunk

    def process(self, x, start):
        return self.consume(self.prepare(x, start))[0]

    def flush(self):
        return self.finish()[0]

    def candidate(self) -> int | None:
        """The index of the minimum waiting for the rise that confirms it (None: none)."""
        return self._trough[1] if self._seeking_trough and self._trough is not None else None

    def prepare(self, x: np.ndarray, start: int) -> Prepared:
        """The smoothed signal's turns and the raw ranges between them, for ``x`` (n, 3) x, y, z whose
        first row is sample ``start``."""
        raw = np.asarray(x, dtype=float)[:, [2, 0, 1]]  # z, x, y
        m = len(raw)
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
        # judged by are min/max over runs of whole segments between sign changes (see consume).
        starts = np.concatenate(([0], change + 1))
        starts = starts[starts < m]
        return Prepared(m, (change + (start - 1)).tolist(), before[change].tolist(),
                        with_previous[change].tolist(),
                        np.minimum.reduceat(raw, starts, axis=0), np.maximum.reduceat(raw, starts, axis=0))

    def consume(self, prepared: Prepared) -> tuple[list, list, list]:
        """Hysteresis on the smoothed signal: a maximum, a fall of ``min_swing``, the lowest minimum,
        a rise of ``min_swing`` — then the step at that minimum is confirmed (D-6.8); returns the
        index, z max and z min of the steps that pass P5's ranges (three lists).

        The raw ranges a step is judged by (P5) are min/max over runs of whole segments between sign
        changes, so the loop keeps only where the runs start — ``ranges`` over segments [a, b) (from
        the last step through the best minimum), ``after`` over [b, c) — plus what came before this
        chunk (``self._ranges``, ``self._after``, folded); each step's ranges are reduced after it.
        """
        seg_min, seg_max = prepared.seg_min, prepared.seg_max
        swing, gap = self.p.min_swing, self._gap
        seeking, peak, trough, last_step = self._seeking_trough, self._peak, self._trough, self._last_step
        carry_ranges, carry_after = self._ranges, self._after
        a = b = 0
        # Per closed step: a, b, its minimum; and the ranges carried from before the chunk for the
        # few steps that have any (the others' are _EMPTY, which folds to nothing).
        closed_a, closed_b, closed_troughs, carried = [], [], [], {}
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
                        trough = (value, index)
                        if carry_after is not _EMPTY:  # folding _EMPTY in changes nothing
                            carry_ranges = _fold(carry_ranges, *_unpack(carry_after))
                        carry_after, b = _EMPTY, c
                elif peak[0] - value >= swing:
                    seeking, trough, carry_after, b = True, (value, index), _EMPTY, c
        c = len(seg_min)  # the segment after the last sign change, if any, joins too
        if not seeking:
            b = c
        self._seeking_trough, self._peak, self._trough, self._last_step = seeking, peak, trough, last_step
        self._ranges = _fold(carry_ranges, *_span(seg_min, seg_max, a, b))
        self._after = _fold(carry_after, *_span(seg_min, seg_max, b, c))
        if closed_a:
            self._close_steps(closed_a, closed_b, closed_troughs, carried, seg_min, seg_max)
        found, self._found = self._found, ([], [], [])
        return found

    def finish(self) -> tuple[list, list, list]:
        """End of input: a minimum still waiting for the rise that confirms it counts as a step."""
        if self._seeking_trough and self._trough is not None:
            self._step()
        self._seeking_trough, self._peak, self._trough = False, None, None
        found, self._found = self._found, ([], [], [])
        return found

    def _close_steps(self, closed_a, closed_b, troughs, carried, seg_min, seg_max) -> None:
        """The P5 range test of the steps closed in a chunk, at once; those passing are kept.

        Step k's raw ranges are those of segments [a_k, b_k) folded with ``carried[k]`` when given."""
        p = self.p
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
        index, top, bottom = self._found
        index += [trough[1] for trough in itertools.compress(troughs, counted.tolist())]
        top += high[counted, 0].tolist()
        bottom += low[counted, 0].tolist()

    def _step(self) -> None:
        """Close the step at the best minimum; the samples after it start the next step."""
        p = self.p
        r = self._ranges
        _, index = self._trough
        self._last_step = index
        self._ranges, self._after = self._after, _EMPTY
        self._seeking_trough, self._trough = False, None
        vertical = r[1] - r[0]
        if vertical < p.min_vertical_range or max(r[3] - r[2], r[5] - r[4]) < p.min_horizontal_range:
            return  # P5: the samples are dropped, the step is not counted
        for column, value in zip(self._found, (index, r[1], r[0])):
            column.append(value)


class Chapter6Stream(StepStream):
    """Feed raw (n, 3) chunks x, y, z, get steps; ``prepare``/``consume`` split :meth:`update` at the
    point where it stops depending on the samples alone (:class:`Chapter6Core`)."""

    def __init__(self, core: Chapter6Core, fs: float, t0: float, timing: tuple[int, float]):
        super().__init__(core, fs, t0)
        self._after, self._delay_s = timing
        self._prepared_rows = 0

    def prepare(self, chunk) -> Prepared | None:
        x = np.asarray(chunk, dtype=float)
        if x.ndim != 2 or x.shape[1] != 3:
            raise ValueError(f"the chapter-6 rules read (n, 3) accelerations x, y, z, not shape {x.shape}")
        if len(x) == 0:
            return None
        start, self._prepared_rows = self._prepared_rows, self._prepared_rows + len(x)
        return self.core.prepare(x, start)

    def consume(self, prepared: Prepared | None) -> list[Step]:
        return _steps_of(self.consume_events(prepared))

    def flush(self) -> list[Step]:
        return _steps_of(self.flush_events())

    def consume_events(self, prepared: Prepared | None) -> StepEvents:
        if prepared is None:
            return StepEvents.from_steps([])
        self.n += prepared.length
        return self._events(self.core.consume(prepared))

    def flush_events(self) -> StepEvents:
        return self._events(self.core.finish())

    def candidate(self) -> int | None:
        return self.core.candidate()

    def _events(self, found) -> StepEvents:
        """The steps of the core's (index, z max, z min) lists, as arrays (time on the stream's own
        clock: t0 + (index + after) / fs − delay)."""
        index, top, bottom = found
        if not index:
            return StepEvents.from_steps([])
        at = np.array(index, dtype=np.int64)
        previous = np.concatenate(([-1 if self._last_step is None else self._last_step], at[:-1]))
        duration = (at - previous) / self.fs
        if self._last_step is None:
            duration[0] = np.nan
        self._last_step = int(at[-1])
        times = self.t0 + (at + self._after) / self.fs - self._delay_s
        return StepEvents(times, at, np.array(top, dtype=float), np.array(bottom, dtype=float), duration)


def _steps_of(events: StepEvents) -> list[Step]:
    return list(map(Step, events.times.tolist(), events.index.tolist(), events.a_max.tolist(),
                    events.a_min.tolist(), events.duration.tolist()))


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
