"""Band-pass peaks with an adaptive prominence rule: a sixth, modern detector (not in the thesis).

Input: the vertical acceleration [m/s²] — the specific force projected on the gravity estimate
(:mod:`pdr_lib.steps.vertical`), so the phone's pose does not matter. Steps:

1. band-pass ``band_hz`` (Butterworth, order 2, causal): keeps the step frequency (walking
   1.4–2.4 Hz) and removes the slow drift and the impacts' high-frequency ringing;
2. a sample is a candidate peak when it is the largest within ``peak_window_s`` on both sides
   (the first of equal values wins);
3. its prominence — its height above the higher of the two minima within ``prominence_window_s``
   before and after it — must reach ``relative_prominence`` × the standard deviation of the
   band-passed signal over the last ``adapt_window_s`` (an adaptive threshold that follows how
   hard the walker steps and how loosely the phone is held) and never less than
   ``min_prominence`` [m/s²] (a still or barely moving phone counts nothing);
4. steps are at least ``min_step_interval_s`` apart;
5. optionally (``min_bout_steps`` > 1) steps count only inside walking bouts: ``min_bout_steps``
   in a row, each within ``max_bout_gap_s`` of the previous and within a factor 2 of the previous
   interval — the debounce phone pedometers use, which drops the peaks of putting a phone into a
   pocket or taking it out (the bout's first steps are reported once it is confirmed; a walk of
   fewer steps counts nothing). :class:`BandPeakBoutDetector` is band-peaks with bouts of 8 (``pdr
   steps``' phone default, judged on the count, D-2.8); :class:`BandPeakShortBoutDetector` with
   bouts of 4 (``pdr track``'s phone default, judged on the count and on the positions of hand-held
   walks that pause at every surveyed point, whose legs are 3–7 steps: D-5.8).

This is the textbook recipe of scipy's ``find_peaks`` with a prominence criterion, written as a
stream: a candidate is decided once ``max(peak_window_s, prominence_window_s)`` of samples after it
have arrived (in batches of :data:`DECIDE_EVERY_S`, so a step is reported at most ~0.8 s late),
and batch and streaming give the same steps (the batch form is the stream fed once;
the end of the input is padded with its last value). Its defaults were chosen by measurement over
every recording of ``data/`` with reference steps (``notebooks/evidence/09_step_counters.ipynb``,
DEVIATIONS D-2.8).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import as_strided

from pdr_lib.signal.filters import SosStream, butter_sos
from pdr_lib.steps.base import Core, StepDetector


@dataclass(frozen=True)
class BandPeakDetector(StepDetector):
    band_hz: tuple[float, float] = (0.6, 3.0)
    peak_window_s: float = 0.3
    prominence_window_s: float = 0.5
    adapt_window_s: float = 4.0
    relative_prominence: float = 1.0
    min_prominence: float = 0.3
    min_step_interval_s: float = 0.3
    min_bout_steps: int = 0
    max_bout_gap_s: float = 1.5
    name = "band-peaks"

    def core(self, fs: float) -> Core:
        return _BandPeakCore(self, fs)


#: Candidates are decided in batches of this many seconds of signal: the same steps, fewer calls.
DECIDE_EVERY_S = 0.5


class _BandPeakCore(Core):
    def __init__(self, p: BandPeakDetector, fs: float):
        high = min(p.band_hz[1], 0.45 * fs)  # a low rate keeps the band below Nyquist
        self.filter = SosStream(butter_sos(fs, (p.band_hz[0], high), "bandpass", 2))
        self.w = max(1, int(round(p.peak_window_s * fs)))
        self.pw = max(1, int(round(p.prominence_window_s * fs)))
        self.aw = max(2, int(round(p.adapt_window_s * fs)))
        self.lookahead = max(self.w, self.pw)  # samples after a candidate needed to decide it
        self.every = max(1, int(round(DECIDE_EVERY_S * fs)))  # decide in batches (speed only)
        self.latency = self.lookahead + self.every + int(p.min_bout_steps * p.max_bout_gap_s * fs)
        self.history = max(self.w, self.pw, self.aw)
        self.relative, self.floor = p.relative_prominence, p.min_prominence
        self.min_step = p.min_step_interval_s * fs
        self.bout_steps, self.bout_gap = p.min_bout_steps, p.max_bout_gap_s * fs
        self.pending: list[int] = []  # steps of a walking bout not yet confirmed
        self.in_bout = False
        self.buffer = np.empty(0)
        self.buffer_start = 0  # absolute index of buffer[0]
        self.next_k = 0  # first candidate not yet decided
        self.last_step = -np.inf
        self.last_value = None

    def process(self, x, start):
        y = self.filter.update(x)
        if len(y):
            self.last_value = float(y[-1])
        self.buffer = np.concatenate([self.buffer, y])
        stop = self.buffer_start + len(self.buffer) - self.lookahead
        return self._decide(stop) if stop - self.next_k >= self.every else []

    def flush(self):
        if self.last_value is None:
            return []
        end = self.buffer_start + len(self.buffer)
        self.buffer = np.concatenate([self.buffer, np.full(self.lookahead, self.last_value)])
        return self._decide(end)

    def _decide(self, stop: int) -> list[int]:
        """Decide candidates next_k .. stop − 1 (each has ``latency`` samples after it)."""
        if stop <= self.next_k:
            return []
        b0 = self.buffer_start
        # Pad the history before the first sample with +inf for maxima/minima tests (never wins)
        # and leave the adaptive window short at the start.
        lo = self.next_k - self.history
        pad = max(0, b0 - lo)
        segment = self.buffer[max(lo - b0, 0):stop - b0 + self.lookahead]
        ks = np.arange(self.next_k, stop)
        pos = ks - lo  # position of each candidate in the padded segment
        padded = np.concatenate([np.full(pad, np.nan), segment])
        value = padded[pos]
        # Only the neighbourhood of the candidates is needed for the window tests.
        r0 = self.history - self.lookahead
        near = padded[r0:]
        low_pad = np.where(np.isnan(near), -np.inf, near)  # padding never wins a maximum
        high_pad = np.where(np.isnan(near), np.inf, near)  # ... nor a minimum
        p = pos - r0
        maxima = _running(low_pad, self.w, np.max)
        left_max, right_max = maxima[p - self.w], maxima[p + 1]
        is_peak = (value > left_max) & (value >= right_max)
        minima = _running(high_pad, self.pw, np.min)
        left_min, right_min = minima[p - self.pw], minima[p + 1]
        base = np.fmax(np.where(np.isfinite(left_min), left_min, -np.inf),
                       np.where(np.isfinite(right_min), right_min, -np.inf))
        prominence = value - base
        spread = _window_std(padded, pos - self.aw + 1, self.aw)
        threshold = np.maximum(self.floor, self.relative * spread)
        candidates = ks[is_peak & (prominence >= threshold)]
        steps = []
        for k in candidates.tolist():
            if k - self.last_step >= self.min_step:
                steps += self._bout(k)
                self.last_step = k
        self.next_k = stop
        keep_from = self.next_k - self.history
        if keep_from - self.buffer_start > 4 * self.history:  # amortised trimming
            cut = keep_from - self.buffer_start
            self.buffer = self.buffer[cut:]
            self.buffer_start += cut
        return steps


    def _bout(self, k: int) -> list[int]:
        """Steps count inside walking bouts: ``min_bout_steps`` in a row, each within ``max_bout_gap_s``
        of the previous one and within a factor 2 of the previous interval."""
        if self.bout_steps <= 1:
            return [k]
        gap = k - self.last_step
        if gap > self.bout_gap:
            self.in_bout, self.pending = False, [k]
            return []
        if self.in_bout:
            return [k]
        if len(self.pending) >= 2:
            previous = self.pending[-1] - self.pending[-2]
            if not 0.5 <= gap / previous <= 2.0:
                self.pending = self.pending[-1:]
        self.pending.append(k)
        if len(self.pending) >= self.bout_steps:
            confirmed, self.pending, self.in_bout = self.pending, [], True
            return confirmed
        return []


def _running(values: np.ndarray, n: int, reduce) -> np.ndarray:
    """``reduce`` over values[i:i+n] for every i (a strided view: no copy of the windows)."""
    stride = values.strides[0]
    view = as_strided(values, shape=(len(values) - n + 1, n), strides=(stride, stride), writeable=False)
    return reduce(view, axis=1)


def _window_std(values: np.ndarray, starts: np.ndarray, n: int) -> np.ndarray:
    """Standard deviation over values[s:s+n] (0 ≤ s, s + n ≤ len) ignoring NaN (a stream's short start)."""
    finite = ~np.isnan(values)
    filled = np.where(finite, values, 0.0)
    c1 = np.concatenate(([0.0], np.cumsum(filled)))
    c2 = np.concatenate(([0.0], np.cumsum(filled * filled)))
    cn = np.concatenate(([0], np.cumsum(finite)))
    ends = starts + n
    count = cn[ends] - cn[starts]
    safe = np.maximum(count, 1)
    mean = (c1[ends] - c1[starts]) / safe
    var = (c2[ends] - c2[starts]) / safe - mean * mean
    return np.where(count > 1, np.sqrt(np.maximum(var, 0.0)), 0.0)


@dataclass(frozen=True)
class BandPeakBoutDetector(BandPeakDetector):
    """band-peaks counting only inside walking bouts of ≥ 8 steps (the phones' default, D-2.8)."""

    min_bout_steps: int = 8
    name = "band-peaks-bouts"


@dataclass(frozen=True)
class BandPeakShortBoutDetector(BandPeakDetector):
    """band-peaks counting only inside walking bouts of ≥ 4 steps (``pdr track``'s phone default, D-5.8).

    Bouts of 8 drop the short walks between pauses (12 of the 79 legs between surveyed points of
    ``data/ms-indoor``, 3–7 steps each, after the walker stops at a point); 4 steps drop none and
    still keep the Oxford phones' count within 1 % (the pocketing peaks come in ones to threes).
    """

    min_bout_steps: int = 4
    name = "band-peaks-bouts4"
