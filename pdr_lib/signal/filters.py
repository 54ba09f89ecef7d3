"""Smoothing filters (thesis ch. 3.1): the one moving window of the library, its variants, and filters in Hz.

Units: signals in any unit (the library passes m/s², unit-circle components), sampling rate ``fs``
in Hz, cut-offs in Hz, windows in samples (``n``) or seconds (converted by :func:`samples_for`).

**One moving window.** :class:`MovingSum` is the only moving-average code in the library; every
moving average (the detectors of ch. 2, the tracker and the heading sources of ch. 6, the variants
below, the gravity estimate :func:`gravity_estimate`, the devices' compass emulator) is built on it.
It is fed chunk by chunk and gives the *same bits* for any chunking, so a streaming run equals a
batch run exactly: each window sum is formed from blocks of 1, 2, 4, … samples (the binary digits
of n), always grouped the same way whatever the chunk boundaries — a running ``cumsum`` would round
differently at every boundary, and adding the n lags one by one costs n passes instead of log₂ n.
Memory: the last ``n − 1 + lag`` rows. The other sliding windows are not a moving mean of a stream:
band-peaks' running maximum, minimum and standard deviation and the template detector's windowed
energy (each over the chunk it is given), Pan–Tompkins' low-pass (the thesis's two running sums as
FIR taps, one filter with its derivative stage), the vertical signal's warm-up mean (growing, not a
window) and the Kalman grid's Gaussian spreading of a density (:func:`pdr_lib.signal.kalman.grid_posterior`).

**The moving averages of the thesis** (one class, :class:`MovingAverage`, with a ``variant``):

=============  ===========================================  ========  ==========  ===============
variant        window of output t                           divisor   delay       start
=============  ===========================================  ========  ==========  ===============
``printed``    a(t−n) … a(t): the formula of 3.1, n+1 terms  n         n/2         first repeated
``csharp``     a(t−n+1) … a(t−1): appendix P3's loop         count     n/2         partial window
``causal``     a(t−n+1) … a(t) (corrected)                   n         (n−1)/2     first repeated
=============  ===========================================  ========  ==========  ===============

(delays in samples; n = 8 at 20 Hz: 0.2 s printed and C#, 0.175 s corrected.) The printed formula's
gain is (n + 1)/n = 1.125 for n = 8. The C# loop runs from index ``Count − 2`` down to
``Count − n``: n − 1 = 7 samples, the newest excluded, divided by how many it found (the faithful
port :mod:`pdr_lib.track.thesis_port` also tops the sum up from its store, :func:`csharp_window_sum`).
"first repeated" means the samples before the first are taken equal to it (no pull towards zero at
the start); "partial window" divides by the samples present, and the very first output is the first
sample itself, as in P3. :func:`moving_average_centred` is the zero-delay form for batch plots.

**The C listing of Fig 3.1.1**, :func:`c_listing_moving_average`, runs the printed program on a copy
that cannot crash: ``int j = j − n`` reads an uninitialised ``j`` (modelled two ways), there is no
division by n, and ``i <= 1000`` on 1000-element arrays reads and writes one element past the end
(the copy reads 0 there and counts both). :func:`c_listing_fixed` is the program corrected.

Frequency response (:func:`moving_average_response`): the mean of n samples has
``|H(f)| = |sin(π f n / fs) / (n sin(π f / fs))|`` and a constant group delay of (n − 1)/2 samples.

Filters in Hz (``lowpass``, ``bandpass``): Butterworth second-order sections from
``scipy.signal.butter``; causal by default (what a live system can do), ``zero_phase=True`` for the
batch plots. :class:`SosStream` runs the same causal filter chunk by chunk with carried state and
gives the batch output to rounding.

References: S. W. Smith, *The Scientist and Engineer's Guide to DSP* (1997), ch. 15 (the moving
average is optimal for reducing white noise at a given step sharpness); appendix P3 of the thesis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: The thesis's window: 8 samples (appendix P2 ``moving_average_elements``) at 20 Hz.
THESIS_N = 8
VARIANTS = ("printed", "csharp", "causal")
STARTS = ("first", "zeros")


def samples_for(seconds: float, rate_hz: float, minimum: int = 1) -> int:
    """A duration in s as a whole number of samples at ``rate_hz`` (at least ``minimum``)."""
    return max(minimum, int(round(seconds * rate_hz)))


def window_samples(window_s: float, fs: float) -> int:
    """A window given in seconds as a whole number of samples (at least 1); :func:`samples_for`."""
    return samples_for(window_s, fs)


def _sliding_sums(extended: np.ndarray, n: int) -> np.ndarray:
    """``out[i] = Σ extended[i : i + n]`` (rows), in blocks of powers of two grouped alike for every i."""
    k = len(extended)
    width = k - n + 1
    total = None
    block, size, offset = extended, 1, 0  # block[j] = Σ extended[j : j + size]
    while True:
        if n & size:
            part = block[offset:offset + width]
            total = part.copy() if total is None else total + part
            offset += size
        if 2 * size > n:
            return total
        block = block[:-size] + block[size:]
        size *= 2


class MovingSum:
    """Sum of ``terms`` rows ending ``lag`` rows before the current one, fed in chunks of shape (m, width).

    ``terms`` defaults to ``n`` (the window holds the current row and the n − 1 before it).
    ``start="zeros"``: rows before the first count as zeros and :meth:`update` reports how many real
    rows each sum holds (so a mean divides by the right count); ``start="first"``: rows before the
    first equal the first (a steady-state start; the count is then always ``terms``).
    Returns ``(sums (m, width), counts (m,))``; any chunking gives the same bits.
    """

    def __init__(self, n: int, width: int = 1, start: str = "zeros", lag: int = 0):
        if n < 1:
            raise ValueError(f"window must hold at least 1 sample, got {n}")
        if start not in STARTS:
            raise ValueError(f"start must be one of {STARTS}, got {start!r}")
        if lag < 0:
            raise ValueError(f"lag must be 0 or more samples, got {lag}")
        self.n, self.width, self.start, self.lag = int(n), int(width), start, int(lag)
        self.reset()

    def reset(self) -> None:
        self._tail = None if self.start == "first" else np.zeros((self.n - 1 + self.lag, self.width))
        self._seen = 0

    def update(self, values) -> tuple[np.ndarray, np.ndarray]:
        values = np.asarray(values, dtype=float).reshape(-1, self.width)
        m = len(values)
        if m == 0:
            return np.zeros((0, self.width)), np.zeros(0, dtype=int)
        if self._tail is None:  # start="first": the history is the first row, repeated
            self._tail = np.repeat(values[:1], self.n - 1 + self.lag, axis=0)
        extended = np.concatenate((self._tail, values))
        total = _sliding_sums(extended, self.n)[:m]
        if self.start == "first":
            count = np.full(m, self.n)
        else:
            count = np.clip(self._seen + np.arange(1, m + 1) - self.lag, 0, self.n)
        self._seen = min(self._seen + m, self.n + self.lag)
        keep = self.n - 1 + self.lag
        self._tail = extended[len(extended) - keep:].copy() if keep else extended[:0].copy()
        return total, count


@dataclass(frozen=True)
class _Variant:
    terms_more: int  # window length = n + terms_more
    lag: int  # samples between the window's newest row and the current one
    divisor: str  # "n" or "count"
    start: str


_VARIANT_RULES = {
    "printed": _Variant(terms_more=1, lag=0, divisor="n", start="first"),
    "csharp": _Variant(terms_more=-1, lag=1, divisor="count", start="zeros"),
    "causal": _Variant(terms_more=0, lag=0, divisor="n", start="first"),
}


class MovingAverage:
    """A moving average of ``n`` (see the module table for ``variant``), chunk by chunk.

    1-D chunks give 1-D output; (m, k) chunks are averaged column by column. Batch use is one
    ``update`` with the whole signal; any chunking gives the same bits.
    """

    def __init__(self, n: int = THESIS_N, variant: str = "causal"):
        if variant not in _VARIANT_RULES:
            raise ValueError(f"moving-average variant must be one of {VARIANTS}, got {variant!r}")
        if variant == "csharp" and n < 2:
            raise ValueError("the C# variant averages the n − 1 previous samples: n must be at least 2")
        self.n, self.variant = int(n), variant
        self._rule = _VARIANT_RULES[variant]
        self._sum = None

    def reset(self) -> None:
        self._sum = None

    def update(self, chunk) -> np.ndarray:
        chunk = np.asarray(chunk, dtype=float)
        if len(chunk) == 0:
            return chunk.copy()
        rows = chunk.reshape(len(chunk), -1)
        if self._sum is None:
            rule = self._rule
            self._sum = MovingSum(self.n + rule.terms_more, rows.shape[1], rule.start, rule.lag)
        total, count = self._sum.update(rows)
        if self._rule.divisor == "n":
            out = total / self.n
        else:
            # P3: the very first sample is passed through (nothing before it to average).
            safe = np.maximum(count, 1)[:, None]
            out = np.where(count[:, None] > 0, total / safe, rows)
        return out.reshape(chunk.shape)


def moving_average(x, n: int = THESIS_N, variant: str = "causal") -> np.ndarray:
    """Batch form of :class:`MovingAverage`."""
    return MovingAverage(n, variant).update(x)


def moving_average_printed(x, n: int = THESIS_N) -> np.ndarray:
    """Thesis 3.1 as printed: the n + 1 samples a(t−n) … a(t), summed and divided by n."""
    return moving_average(x, n, "printed")


def moving_average_csharp(x, n: int = THESIS_N) -> np.ndarray:
    """Appendix P3 as coded (store empty): the mean of the n − 1 samples before the newest."""
    return moving_average(x, n, "csharp")


#: Earlier name of :func:`moving_average_csharp` (the appendix's code).
moving_average_appendix = moving_average_csharp


def moving_average_causal(x, n: int = THESIS_N) -> np.ndarray:
    """Corrected causal moving average: the mean of a(t−n+1) … a(t)."""
    return moving_average(x, n, "causal")


def moving_average_centred(x, n: int = THESIS_N) -> np.ndarray:
    """Zero-delay moving average (odd n centres exactly; even n leans half a sample late)."""
    x = np.asarray(x, dtype=float)
    shift = n // 2
    extended = np.concatenate([x, np.repeat(x[-1:], shift, axis=0)])
    return moving_average_causal(extended, n)[shift:]


#: Rows :func:`moving_mean_same` feeds its moving sum at a time.
_MEAN_BLOCK = 1 << 16


def moving_mean_same(x, n: int) -> np.ndarray:
    """The mean of the ``n`` samples around each, as ``np.convolve(x, np.ones(n) / n, "same")`` gives
    it (column by column), built on :class:`MovingSum`.

    The window of sample i is i − n + 1 + (n − 1)//2 … i + (n − 1)//2: centred for odd n, half a
    sample early for even n. Samples beyond the ends count as zeros and the sum is still divided
    by n, so the output shrinks towards zero within n/2 of each end. A window longer than ``x`` is
    cut to ``len(x)`` (``np.convolve`` would return ``n`` values). Both the edges and the even-n lean
    differ from :func:`moving_average_centred` (ends repeated, even n half a sample late): this is the
    batch boxcar whose output only its *direction* is used from, :func:`gravity_estimate`.
    """
    x = np.asarray(x, dtype=float)
    if len(x) == 0:
        return x.copy()
    rows = x.reshape(len(x), -1)
    m, width = rows.shape
    n = max(1, min(int(n), m))
    ahead = (n - 1) // 2  # samples after i in its window: the sum for i is complete at row i + ahead
    sums = MovingSum(n, width, start="zeros")
    out = np.empty(rows.shape)
    # fed in blocks (the same bits as one block): the temporaries stay a few MB for a day's samples
    for first in range(0, m + ahead, _MEAN_BLOCK):
        stop = min(first + _MEAN_BLOCK, m + ahead)
        block = rows[first:min(stop, m)]
        if stop > m:  # the zeros beyond the end
            block = np.concatenate((block, np.zeros((stop - max(first, m), width))))
        total, _ = sums.update(block)
        done = max(first, ahead)  # rows of the output this block completes: done − ahead … stop − ahead
        if stop > done:
            out[done - ahead:stop - ahead] = total[done - first:] / n
    return out.reshape(x.shape)


def gravity_estimate(acc, fs: float, window_s: float = 1.0) -> np.ndarray:
    """Gravity in the sensor's frame, (N, 3) [m/s²]: the specific force ``acc`` (N, 3) sampled at
    ``fs`` [Hz] averaged over ``window_s`` [s] (:func:`window_samples`), centred
    (:func:`moving_mean_same`). Within half a window of either end the vector is shorter (the
    missing samples count as zeros); its direction is that of the samples present, and the direction
    ("up") is what the callers use: placement's walking direction, the importers' check of an app's
    heading, the walks' yaw about gravity, the heading budget's dip."""
    return moving_mean_same(np.asarray(acc, dtype=float), window_samples(window_s, fs))


class MovingAverageStream(MovingAverage):
    """The corrected causal moving average of the last ``n`` samples, chunk by chunk (the detectors' name)."""

    def __init__(self, n: int):
        super().__init__(n, "causal")


def csharp_window_sum(buffer, store, n: int = THESIS_N, patch=None) -> tuple[float, int]:
    """One output of P3's loops for the newest element of ``buffer``: (sum, count).

    The first loop visits ``buffer[Count−2]`` down to ``buffer[Count−n]`` (n − 1 values, newest
    first); if fewer than n were found and ``store`` is not empty, the second loop adds
    ``store[0], store[1], …`` until n. ``patch(value, first) -> (value, first)`` adjusts each value
    (the heading's ±180° unwrap); ``None`` adds values as they are. Sums in P3's order.
    """
    count = len(buffer)
    total, found, first = 0.0, 0, None
    x = count - 2
    while x >= count - n and x >= 0:
        value = buffer[x]
        if patch is not None:
            value, first = patch(value, first)
        total += value
        found += 1
        x -= 1
    if found < n and len(store):
        pointer = -1
        while found < n and pointer + 1 <= len(store) - 1:
            pointer += 1
            value = store[pointer]
            if patch is not None:
                value, first = patch(value, first)
            total += value
            found += 1
    return total, found


def moving_average_response(f_hz, n: int, fs: float) -> np.ndarray:
    """Complex response H(f) of the causal mean of n samples (module docstring: |H|, delay (n−1)/2)."""
    w = 2 * np.pi * np.asarray(f_hz, dtype=float) / fs
    k = np.arange(n)
    return np.exp(-1j * np.multiply.outer(w, k)).mean(axis=-1)


def moving_average_amplitude(f_hz, n: int, fs: float) -> np.ndarray:
    """Signed gain A(f) = sin(π f n / fs) / (n sin(π f / fs)), the delay taken out: H = A e^{−jπf(n−1)/fs}.

    Negative in the odd side lobes: a rhythm there comes out upside down (late by half a period).
    """
    f_hz = np.asarray(f_hz, dtype=float)
    return np.real(moving_average_response(f_hz, n, fs) * np.exp(1j * np.pi * f_hz * (n - 1) / fs))


def moving_average_delay_s(n: int, fs: float, variant: str = "causal") -> float:
    """Group delay [s] of a variant at ``fs``: (n−1)/2 samples corrected, n/2 printed and C#."""
    samples = {"causal": (n - 1) / 2, "printed": n / 2, "csharp": 1 + (n - 2) / 2}[variant]
    return samples / fs


@dataclass(frozen=True)
class CListingRun:
    """What the Fig 3.1.1 program did on a copy: its output and where it left its arrays."""

    filtered: np.ndarray  # filtered[0 .. N−1], the in-bounds part, as the program left it
    past_end_value: float  # what it wrote to filtered[N], one past the end
    reads_past_end: int  # reads of z[N] (the copy reads 0 there)
    terms: np.ndarray  # how many z[j] each filtered[i] summed (i = 0 … N)


def c_listing_moving_average(z, n: int = THESIS_N, uninitialised_j: str = "stale") -> CListingRun:
    """Fig 3.1.1 exactly as printed, on a copy that cannot crash::

        for (int i=0;i<=N;i++) { filtered[i] = 0;
            for (int j=j-n;j<=i;j++) if (j>=0) filtered[i] += z[j]; }

    ``int j = j − n`` reads ``j`` before it has a value (undefined in C). ``"stale"``: the variable
    keeps its storage between the outer turns and still holds the previous inner loop's exit value
    (i, after the loop ``j <= i − 1``), so ``j`` starts at i − n — by accident the ``i − n`` that
    was meant — and at 0 − n on the first turn; ``"zero"``: it reads 0 every time, so every turn
    starts at −n and sums z[0 … i]. The arrays are ``int`` as printed: input values are truncated
    to integers (give it counts, e.g. mm/s²), sums are exact. Nothing is divided by n.
    """
    if uninitialised_j not in ("stale", "zero"):
        raise ValueError(f"uninitialised_j must be 'stale' or 'zero', got {uninitialised_j!r}")
    values = np.trunc(np.asarray(z, dtype=float)).astype(np.int64)  # C: int z[N]
    N = len(values)
    guarded = np.concatenate([values, [0]])  # z[N], one past the end, reads 0 in the copy
    filtered = np.zeros(N + 1, dtype=np.int64)  # filtered[N] is the cell past the end
    terms = np.zeros(N + 1, dtype=int)
    reads_past_end = 0
    j_storage = 0
    for i in range(N + 1):  # i <= N, one turn too many
        filtered[i] = 0
        j = (j_storage if uninitialised_j == "stale" else 0) - n
        while j <= i:
            if j >= 0:
                filtered[i] += guarded[j]
                terms[i] += 1
                reads_past_end += int(j == N)
            j += 1
        j_storage = j
    return CListingRun(filtered[:N].astype(float), float(filtered[N]), reads_past_end, terms)


def c_listing_fixed(z, n: int = THESIS_N) -> np.ndarray:
    """Fig 3.1.1 corrected: ``i < N``, ``j = i − n + 1``, divided by n — the causal mean of n
    (the start averages fewer samples, divided by how many there are)."""
    values = np.asarray(z, dtype=float)
    out = np.empty(len(values))
    for i in range(len(values)):
        window = values[max(0, i - n + 1):i + 1]
        out[i] = window.sum() / len(window)
    return out


def butter_sos(fs: float, cutoff_hz, btype: str = "lowpass", order: int = 2) -> np.ndarray:
    """Butterworth sections for ``cutoff_hz`` (a pair for band-pass); refuses cut-offs at or above Nyquist."""
    from scipy import signal  # lazy: importing scipy takes ~1 s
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
    from scipy import signal  # lazy: importing scipy takes ~1 s
    x = np.asarray(x, dtype=float)
    if zero_phase:
        return signal.sosfiltfilt(sos, x, axis=0)
    return SosStream(sos).update(x)


class SosStream:
    """A causal sos filter run chunk by chunk; the first sample sets a steady-state start.

    Works on 1-D chunks or on (n, k) chunks filtered column by column.
    """

    def __init__(self, sos: np.ndarray):
        from scipy import signal  # lazy: importing scipy takes ~1 s
        self.sos = np.asarray(sos, dtype=float)
        self._zi_unit = signal.sosfilt_zi(self.sos)
        self._zi = None

    def update(self, chunk) -> np.ndarray:
        from scipy import signal  # lazy: importing scipy takes ~1 s
        chunk = np.asarray(chunk, dtype=float)
        if len(chunk) == 0:
            return chunk.copy()
        if self._zi is None:
            first = chunk[0]
            # Steady state for a constant input equal to the first sample (no start-up transient).
            self._zi = self._zi_unit[..., None] * first if chunk.ndim == 2 else self._zi_unit * first
        out, self._zi = signal.sosfilt(self.sos, chunk, axis=0, zi=self._zi)
        return out
