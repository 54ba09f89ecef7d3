"""Streaming building blocks shared by the heading sources and the tracker (thesis ch. 6.2).

A moving sum fed chunk by chunk must give the same bits as one fed the whole signal, so that a
streaming run and a batch run of the tracker agree exactly. :class:`MovingSum` therefore adds the
window's values one lag at a time, in the same order whatever the chunking (a running ``cumsum``
would round differently at every chunk boundary). Memory: the last ``n − 1`` rows, nothing else.

Units: whatever the caller feeds (m/s², unit-circle components); windows are in samples here and
converted from seconds by the callers (:func:`samples_for`).
"""

from __future__ import annotations

import numpy as np


def samples_for(seconds: float, rate_hz: float, minimum: int = 1) -> int:
    """A duration in s as a whole number of samples at ``rate_hz`` (at least ``minimum``)."""
    return max(minimum, int(round(seconds * rate_hz)))


class MovingSum:
    """Sum of the last ``n`` rows (the current one included), fed in chunks of shape (m, width).

    Before ``n`` rows have arrived the missing rows count as zeros; :meth:`update` also returns
    how many real rows each sum holds, so a mean divides by the right count.
    """

    def __init__(self, n: int, width: int = 1):
        if n < 1:
            raise ValueError(f"window must hold at least 1 sample, got {n}")
        self.n, self.width = int(n), int(width)
        self.reset()

    def reset(self) -> None:
        self._tail = np.zeros((self.n - 1, self.width))
        self._seen = 0

    def update(self, values) -> tuple[np.ndarray, np.ndarray]:
        values = np.asarray(values, dtype=float).reshape(-1, self.width)
        m = len(values)
        extended = np.concatenate((self._tail, values))
        total = extended[0:m].copy()
        for lag in range(1, self.n):
            total += extended[lag:lag + m]
        count = np.minimum(self._seen + np.arange(1, m + 1), self.n)
        self._seen = min(self._seen + m, self.n)
        if self.n > 1:
            self._tail = extended[len(extended) - (self.n - 1):].copy()
        return total, count
