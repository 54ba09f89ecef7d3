"""Vertical acceleration from a 3-axis accelerometer in any orientation.

The thesis assumes the sensor's z axis is vertical (ch. 2, 6.2). A tilted belt or a phone in a
pocket breaks that. Here gravity is estimated as the low-passed specific force ĝ(t) = LP(a)(t)
(causal Butterworth, :data:`GRAVITY_CUTOFF_HZ`; for its first time constant the running mean of
the samples so far, :func:`warm_up_samples`, D-0.8) and the vertical acceleration is the projection

    v(t) = a(t) · ĝ(t)/|ĝ(t)| − |ĝ(t)|          [m/s², positive up, zero on average]

(the specific force of a still sensor is +g upwards, see :mod:`pdr_lib.conventions`). Mode ``"z"``
is the thesis's assumption: v = a_z − LP(a_z).

Units: acceleration m/s² (body or phone frame, (N, 3)); rates Hz; angles degrees.
The same computation runs on a whole array (:func:`vertical_acceleration`) and chunk by chunk
(:class:`VerticalStream`), with equal output to rounding.
"""

from __future__ import annotations

import numpy as np

from pdr_lib.io.recording import Recording, ensure_uniform
from pdr_lib.signal.filters import butter_sos

#: Gravity low-pass cut-off [Hz]: well below the step frequency (≥ 0.8 Hz), so a step's vertical
#: oscillation leaks into the gravity estimate by less than 2 % (second-order roll-off).
GRAVITY_CUTOFF_HZ = 0.1
#: A sensor counts as upright when its mean specific force is within this angle of +z [deg].
UPRIGHT_TOLERANCE_DEG = 15.0
MODES = ("auto", "z")


class VerticalStream:
    """Vertical acceleration chunk by chunk: ``update(acc_chunk (n, 3)) -> v (n,)``.

    The gravity estimate starts as the running mean of the samples so far, for one time constant of
    the low-pass (1 / (2π · cut-off): :func:`warm_up_samples`), and the low-pass takes over from
    there in its steady state at that mean. A low-pass started from the first sample alone carries
    that sample's error (a phone picked up, a hand still moving) for several seconds.
    """

    def __init__(self, fs: float, mode: str = "auto", cutoff_hz: float = GRAVITY_CUTOFF_HZ):
        if mode not in MODES:
            raise ValueError(f"vertical mode must be one of {MODES}, not {mode!r}")
        self.fs, self.mode = float(fs), mode
        self._sos = butter_sos(fs, cutoff_hz, "lowpass", 2)
        self._warm_up = warm_up_samples(fs, cutoff_hz)
        self._zi = None  # the low-pass's state once it has taken over
        self._n = 0  # samples seen
        self._sum = None  # their sum (the running mean's numerator)

    def _gravity(self, x: np.ndarray) -> np.ndarray:
        """The gravity estimate of each row of ``x`` ((n, k)): the running mean, then the low-pass."""
        from scipy import signal  # lazy: importing scipy takes ~1 s

        if self._sum is None:
            self._sum = np.zeros(x.shape[1])
        out = np.empty_like(x)
        head = max(0, min(len(x), self._warm_up - self._n))
        if head:
            # Summed on from the carried sum, one sample at a time: any chunking gives the same floats.
            sums = np.cumsum(np.vstack([self._sum, x[:head]]), axis=0)[1:]
            out[:head] = sums / (self._n + 1 + np.arange(head))[:, None]
            self._sum, self._n = sums[-1], self._n + head
        if head < len(x):
            if self._zi is None:
                mean = self._sum / max(self._n, 1) if self._n else x[head]
                self._zi = signal.sosfilt_zi(self._sos)[..., None] * mean
            out[head:], self._zi = signal.sosfilt(self._sos, x[head:], axis=0, zi=self._zi)
        return out

    def update(self, acc_chunk) -> np.ndarray:
        # C order whatever the caller's layout: einsum's sums differ in the last bit between layouts,
        # and a recording's columns (Fortran order) must give the floats of the chunks detect() stacks.
        acc = np.ascontiguousarray(acc_chunk, dtype=float)
        if acc.ndim != 2 or acc.shape[1] != 3:
            raise ValueError(f"acceleration chunks must have shape (n, 3), not {acc.shape}")
        if len(acc) == 0:
            return np.empty(0)
        if self.mode == "z":
            return acc[:, 2] - self._gravity(acc[:, 2:3])[:, 0]
        gravity = self._gravity(acc)
        norm = np.sqrt(np.einsum("ij,ij->i", gravity, gravity))
        # An all-zero start (some phone exports begin with a zero row) has no direction yet.
        safe = np.where(norm > 1e-9, norm, np.inf)
        return np.einsum("ij,ij->i", acc, gravity) / safe - norm


def warm_up_samples(fs: float, cutoff_hz: float = GRAVITY_CUTOFF_HZ) -> int:
    """Samples during which gravity is the running mean: one time constant 1 / (2π · cut-off)."""
    return max(1, int(round(float(fs) / (2.0 * np.pi * cutoff_hz))))


def gravity_estimate_of(acc, fs: float, cutoff_hz: float = GRAVITY_CUTOFF_HZ) -> np.ndarray:
    """The gravity estimate ĝ(t) [m/s², (N, 3)] of a whole (N, 3) array: the one the vertical is
    projected on (running mean for :func:`warm_up_samples`, then the low-pass; module docstring)."""
    return VerticalStream(fs, "auto", cutoff_hz)._gravity(np.ascontiguousarray(acc, dtype=float))


def vertical_acceleration(acc, fs: float, mode: str = "auto", cutoff_hz: float = GRAVITY_CUTOFF_HZ):
    """Vertical acceleration [m/s²] of a whole (N, 3) array; see the module docstring."""
    return VerticalStream(fs, mode, cutoff_hz).update(acc)


def tilt_deg(acc) -> float:
    """Angle [deg] between the mean specific force and the sensor's +z axis (0 = upright)."""
    mean = np.asarray(acc, dtype=float).mean(axis=0)
    return float(np.degrees(np.arccos(np.clip(mean[2] / np.linalg.norm(mean), -1.0, 1.0))))


def is_upright(acc, tolerance_deg: float = UPRIGHT_TOLERANCE_DEG) -> bool:
    return tilt_deg(acc) <= tolerance_deg


def uniform_recording(recording: Recording) -> Recording:
    """The recording on a uniform time grid (resampled, and reported in ``repairs``, if irregular)."""
    return ensure_uniform(recording)
