"""Vertical acceleration from a 3-axis accelerometer in any orientation.

The thesis assumes the sensor's z axis is vertical (ch. 2, 6.2). A tilted belt or a phone in a
pocket breaks that. Here gravity is estimated as the low-passed specific force ĝ(t) = LP(a)(t)
(causal Butterworth, :data:`GRAVITY_CUTOFF_HZ`) and the vertical acceleration is the projection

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
from pdr_lib.signal.filters import SosStream, butter_sos

#: Gravity low-pass cut-off [Hz]: well below the step frequency (≥ 0.8 Hz), so a step's vertical
#: oscillation leaks into the gravity estimate by less than 2 % (second-order roll-off).
GRAVITY_CUTOFF_HZ = 0.1
#: A sensor counts as upright when its mean specific force is within this angle of +z [deg].
UPRIGHT_TOLERANCE_DEG = 15.0
MODES = ("auto", "z")


class VerticalStream:
    """Vertical acceleration chunk by chunk: ``update(acc_chunk (n, 3)) -> v (n,)``."""

    def __init__(self, fs: float, mode: str = "auto", cutoff_hz: float = GRAVITY_CUTOFF_HZ):
        if mode not in MODES:
            raise ValueError(f"vertical mode must be one of {MODES}, not {mode!r}")
        self.fs, self.mode = float(fs), mode
        self._lowpass = SosStream(butter_sos(fs, cutoff_hz, "lowpass", 2))

    def update(self, acc_chunk) -> np.ndarray:
        acc = np.asarray(acc_chunk, dtype=float)
        if acc.ndim != 2 or acc.shape[1] != 3:
            raise ValueError(f"acceleration chunks must have shape (n, 3), not {acc.shape}")
        if self.mode == "z":
            return acc[:, 2] - self._lowpass.update(acc[:, 2:3])[:, 0]
        gravity = self._lowpass.update(acc)
        norm = np.sqrt(np.einsum("ij,ij->i", gravity, gravity))
        # An all-zero start (some phone exports begin with a zero row) has no direction yet.
        safe = np.where(norm > 1e-9, norm, np.inf)
        return np.einsum("ij,ij->i", acc, gravity) / safe - norm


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
