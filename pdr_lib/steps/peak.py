"""Peak detection at the waist (thesis 2.1): a local maximum followed by a local minimum.

The vertical acceleration (gravity removed, m/s²) is smoothed by a causal moving average of
``smoothing_s`` (the thesis: 8 samples at 20 Hz = 0.4 s). Extrema come from the sign of
v(t) − v(t−1). A step is declared at a minimum that follows a candidate maximum when the three
checks of 2.1 pass:

(i)   amplitude: max − min ≥ ``min_amplitude`` [m/s²];
(ii)  timing: the minimum comes at least ``min_extrema_interval_s`` after the maximum (the appendix:
      4 samples at 20 Hz = 0.2 s) and at least ``min_step_interval_s`` after the previous step;
(iii) alternation: maxima and minima alternate — of several maxima in a row the highest is the
      candidate; a candidate older than ``max_step_s`` is replaced by the next maximum.

The step time is the minimum's sample (as the appendix code declares it, P4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pdr_lib.signal.filters import MovingAverageStream, window_samples
from pdr_lib.steps.base import Core, ExtremaFinder, StepDetector


@dataclass(frozen=True)
class PeakDetector(StepDetector):
    smoothing_s: float = 0.2
    min_amplitude: float = 0.5
    min_extrema_interval_s: float = 0.2
    min_step_interval_s: float = 0.3
    max_step_s: float = 1.5
    name = "peak"

    def core(self, fs: float) -> Core:
        return _PeakCore(self, fs)

    def trace(self, v, fs: float) -> dict:
        """The smoothed signal, every maximum and minimum, and the accepted steps (Fig 2.1.2)."""
        smoothed = MovingAverageStream(window_samples(self.smoothing_s, fs)).update(v)
        is_max, index, _ = ExtremaFinder().find(smoothed, 0)
        index = index[index >= 0]
        is_max = is_max[-len(index):] if len(index) else is_max[:0]
        return {"smoothed": smoothed, "maxima": index[is_max], "minima": index[~is_max],
                "steps": self.detect(v, fs).index}


class _PeakCore(Core):
    latency = 2

    def __init__(self, p: PeakDetector, fs: float):
        self.smooth = MovingAverageStream(window_samples(p.smoothing_s, fs))
        self.extrema = ExtremaFinder()
        self.min_amplitude = p.min_amplitude
        self.min_gap = p.min_extrema_interval_s * fs
        self.min_step = p.min_step_interval_s * fs
        self.max_step = p.max_step_s * fs
        self.candidate = None  # (index, value) of the current maximum
        self.last_step = -np.inf

    def smoothed(self, x):
        return self.smooth.update(x)

    def process(self, x, start):
        is_max, index, value = self.extrema.find(self.smooth.update(x), start)
        steps = []
        candidate, last_step = self.candidate, self.last_step
        for peak, k, v in zip(is_max.tolist(), index.tolist(), value.tolist(), strict=True):
            if peak:
                if candidate is None or v >= candidate[1] or k - candidate[0] > self.max_step:
                    candidate = (k, v)
            elif (candidate is not None and k - candidate[0] >= self.min_gap
                  and candidate[1] - v >= self.min_amplitude and k - candidate[0] <= self.max_step
                  and k - last_step >= self.min_step):
                steps.append(k)
                last_step, candidate = k, None
        self.candidate, self.last_step = candidate, last_step
        return steps
