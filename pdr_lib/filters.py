"""Smoothing filters: the thesis's moving averages (as printed, as coded, corrected) and filters in Hz.

Units: signals in any unit (the library passes m/s²), sampling rate ``fs`` in Hz, cut-offs in Hz,
windows in samples (``n``) or seconds (``window_s``).

Moving averages (thesis ch. 3.1 and appendix P3):

* :func:`moving_average_printed` — the formula of 3.1, ``(1/n) Σ_{i=t−n}^{t} a(i)``: n + 1 terms
  divided by n, so its gain is (n + 1)/n (1.125 for n = 8), a scale error that reaches the
  step lengths.
* :func:`moving_average_appendix` — the C# of the appendix: the mean of the *previous* n samples,
  excluding the newest one, which adds one sample of delay.
* :func:`moving_average_causal` — corrected: the mean of the last n samples including the newest
  (delay (n − 1)/2 samples); :func:`moving_average_centred` — the zero-delay version for batch use.

Every variant starts on a steady state: samples before the first are taken equal to the first, so
the first outputs are not pulled towards zero.

Filters in Hz (``lowpass``, ``bandpass``): Butterworth second-order sections from
``scipy.signal.butter``; causal by default (what a live system can do), ``zero_phase=True`` for the
batch plots. :class:`SosStream` runs the same causal filter chunk by chunk with carried state and
gives the batch output to rounding.
"""

from __future__ import annotations

import numpy as np
from scipy import signal


def _padded(x, n: int) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    return np.concatenate([np.full(n, x[0]), x])


def _window_sums(x, n: int, lag: int = 0) -> np.ndarray:
    """Sum over x[t−n+1−lag .. t−lag] for each t, with the first sample repeated before the start."""
    padded = _padded(x, n + lag)
    cumulative = np.concatenate([[0.0], np.cumsum(padded)])
    end = np.arange(len(x)) + n + 1  # one past the newest padded sample for t = 0 without lag
    return cumulative[end] - cumulative[end - n]


def moving_average_printed(x, n: int = 8) -> np.ndarray:
    """Thesis 3.1 as printed: the n + 1 samples a(t−n) … a(t), summed and divided by n."""
    return _window_sums(x, n + 1) / n


def moving_average_appendix(x, n: int = 8) -> np.ndarray:
    """Appendix P3 as coded: the mean of a(t−n) … a(t−1), the newest sample excluded."""
    return _window_sums(x, n, lag=1) / n


def moving_average_causal(x, n: int = 8) -> np.ndarray:
    """Corrected causal moving average: the mean of a(t−n+1) … a(t)."""
    return _window_sums(x, n) / n


def moving_average_centred(x, n: int = 8) -> np.ndarray:
    """Zero-delay moving average (odd n centres exactly; even n leans half a sample late)."""
    x = np.asarray(x, dtype=float)
    shift = n // 2
    extended = np.concatenate([x, np.full(shift, x[-1])])
    return moving_average_causal(extended, n)[shift:]


def window_samples(window_s: float, fs: float) -> int:
    """A window given in seconds as a whole number of samples (at least 1)."""
    return max(1, int(round(window_s * fs)))


def butter_sos(fs: float, cutoff_hz, btype: str = "lowpass", order: int = 2) -> np.ndarray:
    """Butterworth sections for ``cutoff_hz`` (a pair for band-pass); refuses cut-offs at or above Nyquist."""
    nyquist = fs / 2.0
    for f in np.atleast_1d(cutoff_hz):
        if not 0 < f < nyquist:
            raise ValueError(f"cut-off {f:g} Hz is not between 0 and the Nyquist frequency {nyquist:g} Hz "
                             f"(sampling at {fs:g} Hz)")
    return signal.butter(order, cutoff_hz, btype=btype, fs=fs, output="sos")


def lowpass(x, fs: float, cutoff_hz: float, order: int = 2, zero_phase: bool = False) -> np.ndarray:
    """Butterworth low-pass at ``cutoff_hz``; causal (steady-state start) unless ``zero_phase``."""
    sos = butter_sos(fs, cutoff_hz, "lowpass", order)
    return _apply(sos, x, zero_phase)


def bandpass(x, fs: float, low_hz: float, high_hz: float, order: int = 2, zero_phase: bool = False):
    """Butterworth band-pass between ``low_hz`` and ``high_hz``; causal unless ``zero_phase``."""
    sos = butter_sos(fs, [low_hz, high_hz], "bandpass", order)
    return _apply(sos, x, zero_phase)


def _apply(sos, x, zero_phase: bool) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if zero_phase:
        return signal.sosfiltfilt(sos, x, axis=0)
    return SosStream(sos).update(x)


class SosStream:
    """A causal sos filter run chunk by chunk; the first sample sets a steady-state start.

    Works on 1-D chunks or on (n, k) chunks filtered column by column.
    """

    def __init__(self, sos: np.ndarray):
        self.sos = np.asarray(sos, dtype=float)
        self._zi_unit = signal.sosfilt_zi(self.sos)
        self._zi = None

    def update(self, chunk) -> np.ndarray:
        chunk = np.asarray(chunk, dtype=float)
        if len(chunk) == 0:
            return chunk.copy()
        if self._zi is None:
            first = chunk[0]
            # Steady state for a constant input equal to the first sample (no start-up transient).
            self._zi = self._zi_unit[..., None] * first if chunk.ndim == 2 else self._zi_unit * first
        out, self._zi = signal.sosfilt(self.sos, chunk, axis=0, zi=self._zi)
        return out


class MovingAverageStream:
    """Causal moving average of the last ``n`` samples, chunk by chunk (1-D)."""

    def __init__(self, n: int):
        self.n = int(n)
        self._tail = None  # the last n samples seen (steady-state padded at the start)

    def update(self, chunk) -> np.ndarray:
        chunk = np.asarray(chunk, dtype=float)
        if len(chunk) == 0:
            return chunk.copy()
        if self._tail is None:
            self._tail = np.full(self.n, chunk[0])
        joined = np.concatenate([self._tail, chunk])
        cumulative = np.cumsum(joined)
        sums = cumulative[self.n:] - cumulative[:-self.n]
        self._tail = joined[-self.n:]
        return sums / self.n
