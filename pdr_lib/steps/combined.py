"""Combined 2-axis peak detection for a foot-mounted sensor (thesis 2.5, after Ying et al. 2007).

Input: two columns, forward (x) and vertical (z) acceleration [m/s²]. Stages (Fig 2.5.1):

a. band-pass each axis (``band_hz``, Butterworth, causal);
b. keep the negative parts only and add them: c = min(x, 0) + min(z, 0) — at heel strike both
   axes decelerate together;
c. moving-window integration over ``window_s``;
d. squaring: e = (∫c)², large only where both axes are strongly negative;
e. threshold = ¼ of the maximum of e. The thesis takes the maximum of the whole recording, which a
   live detector cannot know and which one hard stamp would dominate; here it is the maximum over
   the last ``threshold_window_s`` (causal), and never below ``min_energy`` [m²/s⁴] so that a foot
   at rest gives no steps (DEVIATIONS D-2.5);
f. in each interval where e exceeds the threshold (the thesis writes "greater than 0", which holds
   almost everywhere once squared), the maximum of the original vertical acceleration is the step.

A foot sensor sees its own foot's steps only (one per stride).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pdr_lib.signal.filters import MovingAverageStream, SosStream, butter_sos, window_samples
from pdr_lib.steps.base import Core, StepDetector


@dataclass(frozen=True)
class CombinedDetector(StepDetector):
    band_hz: tuple = (0.5, 8.0)
    window_s: float = 0.1
    threshold_fraction: float = 0.25
    threshold_window_s: float = 4.0
    min_energy: float = 1.0
    min_step_interval_s: float = 0.5
    name = "combined"
    input_kind = "foot"

    def core(self, fs: float) -> Core:
        return _CombinedCore(self, fs)

    def stages(self, xz, fs: float) -> dict:
        """Every stage's output on a whole (N, 2) signal (for Fig 2.5.2); the detector's own filters."""
        core = _CombinedCore(self, fs)
        band, combined, integrated, energy, threshold = core.transform(np.asarray(xz, float))
        return {"bandpass": band, "combined": combined, "integrated": integrated, "energy": energy,
                "threshold": threshold}


class _CombinedCore(Core):
    def __init__(self, p: CombinedDetector, fs: float):
        self.p = p
        if fs <= 2 * p.band_hz[1]:  # the band's top must sit below the Nyquist frequency
            raise ValueError(f"the combined (foot) method band-passes up to {p.band_hz[1]:g} Hz and needs"
                             f" more than {2 * p.band_hz[1]:g} Hz sampling; this signal is {fs:g} Hz"
                             " (a foot's heel strikes need a faster recording)")
        self.band = SosStream(butter_sos(fs, list(p.band_hz), "bandpass", 2))
        self.integrate = MovingAverageStream(window_samples(p.window_s, fs))
        self.span = max(1, int(round(p.threshold_window_s * fs)))
        self.energy_tail = np.empty(0)  # the last span − 1 energies, for the running maximum
        self.min_step = p.min_step_interval_s * fs
        self.latency = int(2 * fs)
        self.open = None  # (best vertical value, index) of an interval still above threshold
        self.was_above = False
        self.last_step = -np.inf

    def transform(self, xz):
        from scipy.ndimage import maximum_filter1d  # lazy: importing scipy takes ~1 s
        band = self.band.update(xz)
        combined = np.minimum(band[:, 0], 0.0) + np.minimum(band[:, 1], 0.0)
        integrated = self.integrate.update(combined)
        energy = integrated * integrated
        joined = np.concatenate([self.energy_tail, energy])
        # Causal running maximum: window ending at each sample (origin shifts the window back).
        running = maximum_filter1d(joined, size=self.span, origin=(self.span - 1) // 2, mode="nearest")
        running = running[len(self.energy_tail):]
        self.energy_tail = joined[-(self.span - 1):] if self.span > 1 else np.empty(0)
        threshold = np.maximum(self.p.threshold_fraction * running, self.p.min_energy)
        return band, combined, integrated, energy, threshold

    def process(self, xz, start):
        vertical = xz[:, 1]
        _, _, _, energy, threshold = self.transform(xz)
        above = energy > threshold
        edges = np.flatnonzero(np.diff(np.concatenate([[self.was_above], above]).astype(int)))
        self.was_above = bool(above[-1])
        steps = []
        state, cursor = self.open, 0
        for e in edges.tolist():
            if state is None:
                state, cursor = (-np.inf, -1), e
            else:
                if e > cursor:
                    k = cursor + int(np.argmax(vertical[cursor:e]))
                    if vertical[k] > state[0]:
                        state = (float(vertical[k]), start + k)
                steps += self._close(state[1])
                state = None
        if state is not None and len(vertical) > cursor:
            k = cursor + int(np.argmax(vertical[cursor:]))
            if vertical[k] > state[0]:
                state = (float(vertical[k]), start + k)
        self.open = state
        return steps

    def flush(self):
        steps = self._close(self.open[1]) if self.open is not None else []
        self.open = None
        return steps

    def _close(self, k: int) -> list[int]:
        if k < 0 or k - self.last_step < self.min_step:
            return []
        self.last_step = k
        return [k]
