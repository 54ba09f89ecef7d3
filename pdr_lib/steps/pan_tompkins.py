"""Pan–Tompkins step detection (thesis 2.3, after Pan & Tompkins 1985 and Ying et al. 2007).

Stages, each defined in physical units so the method works from 20 Hz to 200 Hz:

a. low-pass: the printed H(z) = (1/16)(1 − z⁻⁴)²/(1 − z⁻¹)² is two 4-sample running sums in series.
   In samples, its pass band scales with the rate: −3 dB at ≈ 0.08·fs, i.e. 16 Hz at 200 Hz (the
   ECG rate it was designed for) but 1.6 Hz at 20 Hz, below the step frequency. Here the two running
   sums have length M = round(0.32·fs/``lowpass_hz``) (≥ 1), which puts −3 dB at ``lowpass_hz``
   (see :func:`lowpass_length` and DEVIATIONS D-2.3); below ≈ 14 Hz M is 1 and the stage passes the
   signal as it is (the rate's own band limit is then the only low-pass);
b. derivative: the printed 5-point operator (1/8)[2x(n) + x(n−1) − x(n−3) − 2x(n−4)], rescaled by
   fs·8/10 so that it returns dv/dt in m/s³ at every rate (its low-frequency gain is 10/8 per sample);
c. squaring;
d. moving-window integration over ``window_s`` (the printed N = 20 samples: 0.2 s at 100 Hz);
e. fiducial points: the slope sign of the integrated signal, +1 rising and −1 falling; a (+1, −1)
   pair is a hump. Humps lower than ``min_energy`` [m²/s⁶] (stillness) or not falling below
   ``fall_fraction`` of their height before the next rise (a ripple) do not count;
f. the step: the maximum of the low-passed vertical acceleration inside each hump's interval (from
   the trough before it to the trough after it, moved back by the derivative's and integrator's
   delays), at least ``min_step_interval_s`` after the last.

On the "pairs": the squared derivative of one oscillation has two humps (the rising and the falling
flank), so a cycle is a pair of (+1, −1) pairs, as the thesis says. The acceleration maximum sits on
the boundary of the two humps; both humps find it and the second is dropped by
``min_step_interval_s``, so each cycle gives one step without having to count pairs (which a merged
or a missing hump would throw out of phase).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pdr_lib.signal.filters import MovingAverageStream, window_samples
from pdr_lib.steps.base import Core, ExtremaFinder, StepDetector

#: The printed derivative operator (thesis 2.3), per sample, before the 1/8.
DERIVATIVE_TAPS = np.array([2.0, 1.0, 0.0, -1.0, -2.0])


def lowpass_length(fs: float, cutoff_hz: float) -> int:
    """Length M of the two running sums whose cascade has −3 dB near ``cutoff_hz`` at ``fs``."""
    return max(1, int(round(0.32 * fs / cutoff_hz)))


def printed_lowpass_taps() -> np.ndarray:
    """The thesis's H(z) = (1/16)(1 − z⁻⁴)²/(1 − z⁻¹)² as FIR taps (two 4-sample running sums)."""
    return np.convolve(np.ones(4), np.ones(4)) / 16.0


def stage_taps(fs: float, cutoff_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """FIR taps of stage a (low-pass, unit DC gain) and of stages a+b (low-pass then derivative, m/s³)."""
    m = lowpass_length(fs, cutoff_hz)
    lowpass = np.convolve(np.ones(m), np.ones(m)) / m**2
    derivative = DERIVATIVE_TAPS * fs / 10.0
    return lowpass, np.convolve(lowpass, derivative)


def initial_state(taps: np.ndarray, x0: float) -> np.ndarray:
    """``lfilter``'s state for a signal that has been ``x0`` forever; none for a one-tap filter (at a
    rate so low that M = 1, the low-pass is the identity: scipy's ``lfilter_zi`` needs two taps)."""
    from scipy import signal  # lazy: importing scipy takes ~1 s
    return signal.lfilter_zi(taps, 1.0) * x0 if len(taps) > 1 else np.zeros(0)


def cutoff_hz_of(taps: np.ndarray, fs: float) -> float:
    """The −3 dB frequency [Hz] of a low-pass FIR with unit DC gain."""
    from scipy import signal  # lazy: importing scipy takes ~1 s
    f, h = signal.freqz(taps, worN=8192, fs=fs)
    return float(f[np.argmax(np.abs(h) < 1 / np.sqrt(2))])


@dataclass(frozen=True)
class PanTompkinsDetector(StepDetector):
    lowpass_hz: float = 3.0
    window_s: float = 0.2
    min_energy: float = 10.0
    fall_fraction: float = 0.7
    min_step_interval_s: float = 0.3
    name = "pan-tompkins"

    def core(self, fs: float) -> Core:
        return _PanTompkinsCore(self, fs)

    def stages(self, v, fs: float) -> dict:
        """Every stage's output on a whole signal (for Fig 2.3.2); the same filters as the detector."""
        from scipy import signal  # lazy: importing scipy takes ~1 s
        lowpass, both = stage_taps(fs, self.lowpass_hz)
        v = np.asarray(v, float)
        smoothed = signal.lfilter(lowpass, 1.0, v, zi=initial_state(lowpass, v[0]))[0]
        derivative = signal.lfilter(both, 1.0, v, zi=initial_state(both, v[0]))[0]
        squared = derivative**2
        integrated = MovingAverageStream(window_samples(self.window_s, fs)).update(squared)
        slope = np.sign(np.diff(integrated, prepend=integrated[0]))
        return {"lowpass": smoothed, "derivative": derivative, "squared": squared,
                "integrated": integrated, "slope": slope}


class _PanTompkinsCore(Core):
    def __init__(self, p: PanTompkinsDetector, fs: float):
        self.lowpass_taps, self.both_taps = stage_taps(fs, p.lowpass_hz)
        self.zi_lowpass = self.zi_both = None
        n = window_samples(p.window_s, fs)
        self.integrate = MovingAverageStream(n)
        # The energy lags the low-passed signal by the derivative's and the integrator's delays.
        self.delay = int(round(2 + (n - 1) / 2))
        self.extrema = ExtremaFinder()
        self.min_energy, self.fall = p.min_energy, p.fall_fraction
        self.min_step = p.min_step_interval_s * fs
        self.latency = int(2 * fs)
        self.max_hump = int(2 * fs)
        self.hump_start = 0  # the trough before the current hump
        self.peak = None  # (index, value) of the current hump's top
        self.last_step = -np.inf
        self.history = np.empty(0)  # low-passed signal since hump_start
        self.history_start = 0

    def process(self, x, start):
        from scipy import signal  # lazy: importing scipy takes ~1 s
        if self.zi_lowpass is None:
            self.zi_lowpass = initial_state(self.lowpass_taps, x[0])
            self.zi_both = initial_state(self.both_taps, x[0])
        smoothed, self.zi_lowpass = signal.lfilter(self.lowpass_taps, 1.0, x, zi=self.zi_lowpass)
        derivative, self.zi_both = signal.lfilter(self.both_taps, 1.0, x, zi=self.zi_both)
        integrated = self.integrate.update(derivative * derivative)
        self.history = np.concatenate([self.history, smoothed])
        is_max, index, value = self.extrema.find(integrated, start)
        steps = []
        for top, k, e in zip(is_max.tolist(), index.tolist(), value.tolist(), strict=True):
            if top:
                if self.peak is None or e > self.peak[1]:
                    self.peak = (k, e)
                continue
            if self.peak is None or self.peak[1] < self.min_energy:
                self.hump_start, self.peak = k, None  # a trough with no hump worth the name
                continue
            if e > self.fall * self.peak[1]:
                continue  # a ripple on the hump's flank: the hump goes on
            lo = max(self.hump_start - self.delay - self.history_start, 0)
            hi = max(k - self.delay - self.history_start + 1, lo + 1)
            step = self.history_start + lo + int(np.argmax(self.history[lo:hi]))
            if step - self.last_step >= self.min_step:
                steps.append(step)
                self.last_step = step
            self.hump_start, self.peak = k, None
        self._trim(start + len(x))
        return steps

    def _trim(self, end: int):
        # Keep the low-passed samples from the current hump's start, at most max_hump of them.
        keep_from = max(self.hump_start - self.delay, end - self.max_hump)
        cut = keep_from - self.history_start
        if cut > self.max_hump:
            self.history = self.history[cut:]
            self.history_start = keep_from
