"""Zero-crossing detection at the waist (thesis 2.2): the smoothed vertical acceleration rises through 0.

Gravity is removed first (:mod:`pdr_lib.steps.vertical`), so walking makes the signal oscillate about 0.
The signal is smoothed as in 2.1 (causal moving average of ``smoothing_s``). An upward crossing
(v(t−1) < 0 ≤ v(t)) is a step when checks like those of 2.1 pass: since the previous step the
signal went at least ``min_swing`` [m/s²] below and above zero (one full oscillation, a hysteresis
that keeps sensor noise from crossing), and at least ``min_step_interval_s`` has passed. Swings
from before a pause longer than ``max_step_s`` without crossings do not count.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pdr_lib.signal.filters import MovingAverageStream, window_samples
from pdr_lib.steps.base import Core, StepDetector


@dataclass(frozen=True)
class ZeroCrossingDetector(StepDetector):
    smoothing_s: float = 0.2
    min_swing: float = 0.25
    min_step_interval_s: float = 0.3
    max_step_s: float = 1.5
    name = "zero-crossing"

    def core(self, fs: float) -> Core:
        return _ZeroCrossingCore(self, fs)

    def trace(self, v, fs: float) -> dict:
        """The smoothed signal and the accepted steps (Fig 2.2.1)."""
        smoothed = MovingAverageStream(window_samples(self.smoothing_s, fs)).update(v)
        return {"smoothed": smoothed, "steps": self.detect(v, fs).index}


class _ZeroCrossingCore(Core):
    latency = 1

    def __init__(self, p: ZeroCrossingDetector, fs: float):
        self.smooth = MovingAverageStream(window_samples(p.smoothing_s, fs))
        self.min_swing = p.min_swing
        self.min_step = p.min_step_interval_s * fs
        self.max_step = p.max_step_s * fs
        self.last_crossing = -np.inf
        self.last_value = None
        self.low, self.high = np.inf, -np.inf  # extremes since the previous step (closed segments)
        self.seg_low, self.seg_high = np.inf, -np.inf  # extremes since the previous crossing
        self.last_step = -np.inf

    def smoothed(self, x):
        return self.smooth.update(x)

    def process(self, x, start):
        y = self.smooth.update(x)
        if self.last_value is None:
            self.last_value = y[0]
        previous = np.concatenate([[self.last_value], y[:-1]])
        crossings = np.flatnonzero((previous < 0) & (y >= 0))
        self.last_value = y[-1]
        if len(crossings) == 0:
            self.seg_low, self.seg_high = min(self.seg_low, y.min()), max(self.seg_high, y.max())
            return []
        # Segments between crossings: [0, c0), [c0, c1), ...; the first continues the open one.
        bounds = np.unique(np.concatenate([[0], crossings]))
        lows = np.minimum.reduceat(y, bounds).tolist()
        highs = np.maximum.reduceat(y, bounds).tolist()
        if crossings[0] == 0:
            lows, highs = [np.inf] + lows, [-np.inf] + highs
        lows[0], highs[0] = min(lows[0], self.seg_low), max(highs[0], self.seg_high)
        low, high, last_step, last_crossing = self.low, self.high, self.last_step, self.last_crossing
        steps = []
        for i, c in enumerate(crossings.tolist()):
            k = start + c
            if k - last_crossing > self.max_step:  # swings from before a long pause are stale
                low, high = lows[i], highs[i]
            else:
                low, high = min(low, lows[i]), max(high, highs[i])
            last_crossing = k
            if low <= -self.min_swing and high >= self.min_swing and k - last_step >= self.min_step:
                steps.append(k)
                last_step, low, high = k, np.inf, -np.inf
        self.low, self.high, self.last_step, self.last_crossing = low, high, last_step, last_crossing
        self.seg_low, self.seg_high = lows[-1], highs[-1]
        return steps
