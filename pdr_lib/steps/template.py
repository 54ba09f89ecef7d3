"""Template matching (thesis 2.4, after Ying et al. 2007).

The vertical acceleration [m/s²] is low-passed (``lowpass_hz``; the printed 20 Hz is above the
Nyquist frequency at 20 Hz and passes everything that matters at 100 Hz, see DEVIATIONS D-2.4) and
cut into blocks of ``block_s`` (10 s). A template of one step (``template_s``) slides along each
block and the normalised cross-correlation

    R_N[k] = Σ_i x[k+i]·y[i] / sqrt(Σ_i x[k+i]² · Σ_i y[i]²)          (|R_N| ≤ 1)

is computed (the thesis prints the denominator as sqrt(‖X‖·‖Y‖), which is not bounded by 1 and
changes with the signal's scale; the R_XX(0), R_YY(0) form it also prints is the one used). Where
R_N exceeds ``threshold`` lies a peak-detection interval; its highest R_N marks a step, at the
template's centre. R_N ignores amplitude, so windows whose RMS is below ``min_rms`` [m/s²] (a
sensor at rest) are not matched — an addition to the printed method.

The first template is one cosine period of ``template_s`` (a generic step; the thesis's "first
block as provisional template" cannot be correlated with the block it came from). After each block,
the detected steps are aligned and averaged into a new template, which replaces the stored one
while it is provisional or when the block's mean R_N at its steps falls below ``update_below``
(the printed 0.55).

Streaming: a block is processed once ``block_s`` plus one template length has arrived, so steps
come up to ``block_s`` late; intervals that cross a block edge are carried over, so the result does
not depend on the chunking.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pdr_lib.signal.filters import SosStream, butter_sos
from pdr_lib.steps.base import Core, StepDetector


def normalised_correlation(x: np.ndarray, template: np.ndarray, min_rms: float = 0.0) -> np.ndarray:
    """R_N[k] for every full overlap of ``template`` on ``x`` (length len(x) − len(template) + 1)."""
    from scipy import signal  # lazy: importing scipy takes ~1 s
    m = len(template)
    cross = signal.correlate(x, template, mode="valid")
    energy = np.concatenate([[0.0], np.cumsum(x * x)])
    window = energy[m:] - energy[:-m]
    denominator = np.sqrt(np.maximum(window, 0.0) * float(template @ template))
    quiet = window < m * min_rms**2
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.where(quiet | (denominator == 0), 0.0, cross / denominator)
    return r


def printed_correlation(x: np.ndarray, template: np.ndarray) -> np.ndarray:
    """The printed denominator sqrt(‖X‖·‖Y‖): unbounded and scale-dependent (for the deviation record)."""
    from scipy import signal  # lazy: importing scipy takes ~1 s
    m = len(template)
    cross = signal.correlate(x, template, mode="valid")
    energy = np.concatenate([[0.0], np.cumsum(x * x)])
    norm_x = np.sqrt(np.maximum(energy[m:] - energy[:-m], 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        return cross / np.sqrt(norm_x * np.linalg.norm(template))


def cosine_template(fs: float, template_s: float) -> np.ndarray:
    n = max(3, int(round(template_s * fs)))
    return np.cos(2 * np.pi * (np.arange(n) - (n - 1) / 2) / n)


@dataclass(frozen=True)
class TemplateDetector(StepDetector):
    lowpass_hz: float = 5.0
    block_s: float = 10.0
    template_s: float = 0.5
    threshold: float = 0.5
    update_below: float = 0.55
    min_rms: float = 0.3
    min_step_interval_s: float = 0.3
    name = "template"

    def core(self, fs: float) -> Core:
        return _TemplateCore(self, fs)

    def trace(self, v, fs: float) -> dict:
        """Low-passed signal, R_N over the whole signal, each block's template and the steps (Fig 2.4.2)."""
        v = np.asarray(v, float)
        core = _TemplateCore(self, fs)
        core.record = []
        steps = core.process(v, 0) + core.flush()
        lowpassed = SosStream(butter_sos(fs, min(self.lowpass_hz, 0.45 * fs), "lowpass", 2)).update(v)
        r = np.full(len(v), np.nan)
        centre = core.m // 2
        for lag, block_r, _ in core.record:  # R_N[k] belongs to the template centred at k + centre
            r[lag + centre:lag + centre + len(block_r)] = block_r[:max(0, len(v) - lag - centre)]
        return {"lowpass": lowpassed, "correlation": r, "templates": [t for _, _, t in core.record],
                "block_starts": [lag for lag, _, _ in core.record], "steps": np.asarray(steps, int),
                "template_centre": core.m // 2}


class _TemplateCore(Core):
    def __init__(self, p: TemplateDetector, fs: float):
        self.p = p
        self.lowpass = SosStream(butter_sos(fs, min(p.lowpass_hz, 0.45 * fs), "lowpass", 2))
        self.block = max(1, int(round(p.block_s * fs)))
        self.template = cosine_template(fs, p.template_s)
        self.m = len(self.template)
        self.provisional = True
        self.latency = self.block + self.m
        self.min_step = p.min_step_interval_s * fs
        self.buffer = np.empty(0)  # low-passed samples from buffer_start on
        self.buffer_start = 0  # absolute index of buffer[0]
        self.next_lag = 0  # first template position not yet correlated
        self.open = None  # (best R_N, lag) of an interval still above threshold
        self.last_step = -np.inf
        self.record = None  # a list to collect (first lag, R_N, template) per block, for figures

    def process(self, x, start):
        self.buffer = np.concatenate([self.buffer, self.lowpass.update(x)])
        steps = []
        while self.buffer_start + len(self.buffer) >= self.next_lag + self.block + self.m - 1:
            steps += self._block(self.block)
        return steps

    def flush(self):
        remaining = self.buffer_start + len(self.buffer) - self.m + 1 - self.next_lag
        steps = self._block(remaining) if remaining > 0 else []
        if self.open is not None:
            steps += self._close(self.open[1])
            self.open = None
        return steps

    def _block(self, n_lags: int) -> list[int]:
        lo = self.next_lag - self.buffer_start
        segment = self.buffer[lo:lo + n_lags + self.m - 1]
        r = normalised_correlation(segment, self.template, self.p.min_rms)
        if self.record is not None:
            self.record.append((self.next_lag, r.copy(), self.template.copy()))
        steps, scores = [], []
        above = r > self.p.threshold
        # Interval edges within this block; an interval open from the previous block continues.
        edges = np.flatnonzero(np.diff(np.concatenate([[self.open is not None], above]).astype(int)))
        state = self.open
        cursor = 0
        for e in edges.tolist():
            if state is None:  # an interval starts at lag e
                cursor = e
                state = (-np.inf, -1)
            else:  # the interval ends before lag e
                k = cursor + int(np.argmax(r[cursor:e])) if e > cursor else -1
                if k >= 0 and r[k] > state[0]:
                    state = (float(r[k]), self.next_lag + k)
                steps += self._close(state[1], scores, state[0])
                state = None
        if state is not None:  # still above threshold at the block's end
            k = cursor + int(np.argmax(r[cursor:])) if len(r) > cursor else -1
            if k >= 0 and r[k] > state[0]:
                state = (float(r[k]), self.next_lag + k)
        self.open = state
        self._update_template(steps, scores)
        self.next_lag += n_lags
        drop = self.next_lag - self.m - self.buffer_start  # keep one template length before next_lag
        if drop > 0:
            self.buffer, self.buffer_start = self.buffer[drop:], self.buffer_start + drop
        return steps

    def _close(self, lag: int, scores=None, score=None) -> list[int]:
        step = lag + self.m // 2
        if lag < 0 or step - self.last_step < self.min_step:
            return []
        self.last_step = step
        if scores is not None:
            scores.append((score, lag))
        return [step]

    def _update_template(self, steps, scores):
        if len(scores) < 3:
            return
        mean_score = float(np.mean([s for s, _ in scores]))
        if not (self.provisional or mean_score < self.p.update_below):
            return
        segments = []
        for _, lag in scores:
            lo = lag - self.buffer_start
            if lo >= 0 and lo + self.m <= len(self.buffer):
                segments.append(self.buffer[lo:lo + self.m])
        if len(segments) >= 3:
            template = np.mean(segments, axis=0)
            if np.linalg.norm(template) > 0:
                self.template, self.provisional = template - template.mean(), False
