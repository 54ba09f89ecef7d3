"""Gyroscope + magnetometer heading (thesis ch. 3.2 and 4): the two-state Kalman filter
(:class:`FusedHeading`, causal and streaming) and its Rauch–Tung–Striebel smoother over a finished
recording (:class:`SmoothedFusedHeading`, batch only).

Units: headings in degrees clockwise from north (the filter's state in radians), rates rad/s,
field µT, dip degrees, times s. The gyroscope's rate about the sensed vertical carries the turns,
the calibrated, tilt-compensated magnetometer (:mod:`pdr_lib.heading.tilt`,
:mod:`pdr_lib.heading.magcal`) the long term; blocks whose field strays from the walk's own (the
median of its blocks, :class:`HistogramMedian`) are down-weighted, and a clean, steady
magnetometer that the gate has kept out for 4 s re-aligns the filter (docs/deviations/ch4.md D-4.5,
D-4.9).

Reference: H. E. Rauch, F. Tung and C. T. Striebel, "Maximum likelihood estimates of linear dynamic
systems", AIAA Journal 3(8), 1965 (the fixed-interval smoother).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from pdr_lib.conventions import wrap_degrees
from pdr_lib.heading.magcal import Calibration
from pdr_lib.heading.tilt import chunk_columns
from pdr_lib.signal.filters import MovingSum, samples_for


class HistogramMedian:
    """Streaming median of values on a fixed grid of bins (``low``..``high`` by ``width``; values
    outside go to the end bins): bounded state, the same answer for any chunking, and each
    :meth:`add` moves the median's bin by a few bins at most (no sort of the history). Plain Python
    lists and ints: one add costs about a microsecond (numpy's scalar indexing would cost ten)."""

    def __init__(self, low: float, high: float, width: float):
        self.low, self.width = float(low), float(width)
        self.counts = [0] * int(round((high - low) / width))
        self.count = 0
        self._bin, self._below = 0, 0  # the median's bin and how many values lie below it

    def add(self, value: float) -> None:
        last = len(self.counts) - 1
        k = min(max(int((value - self.low) // self.width), 0), last) if value == value else 0
        counts = self.counts
        counts[k] += 1
        self.count += 1
        if self.count == 1:
            self._bin, self._below = k, 0
            return
        m, below = self._bin, self._below
        if k < m:
            below += 1
        half = self.count / 2.0
        while below + counts[m] < half:  # the median moved up
            below += counts[m]
            m += 1
        while below >= half:  # or down
            m -= 1
            below -= counts[m]
        self._bin, self._below = m, below

    def median(self) -> float:
        """The centre of the median's bin (to within half a bin)."""
        return self.low + (self._bin + 0.5) * self.width


class HeadingKalman:
    """The two-state filter of :class:`FusedHeading` (heading, gyro bias [rad, rad/s]) written out
    for scalars: the equations of :class:`pdr_lib.signal.kalman.KalmanFilter` with ``F = [[1, −T], [0, 1]]``,
    ``H = [1, 0]``, the angle residual wrapped and the Joseph-form covariance update — the same
    numbers (``tests/test_heading_ch4.py``), without numpy's per-call cost on 2 × 2 matrices."""

    def __init__(self, heading_rad: float, var_heading: float, var_bias: float):
        self.h, self.b = float(heading_rad), 0.0
        self.p00, self.p01, self.p11 = float(var_heading), 0.0, float(var_bias)

    def predict(self, turned_rad: float, T: float, q_heading: float, q_bias: float) -> None:
        """Heading += gyro turn − bias·T; P ← F P Fᵀ + Q."""
        self.h += turned_rad - self.b * T
        p00, p01, p11 = self.p00, self.p01, self.p11
        self.p00 = p00 - 2.0 * T * p01 + T * T * p11 + q_heading
        self.p01 = p01 - T * p11
        self.p11 = p11 + q_bias

    def innovation(self, z: float) -> float:
        return (z - self.h + math.pi) % (2.0 * math.pi) - math.pi

    def update(self, z: float, variance: float) -> None:
        y = self.innovation(z)
        p00, p01, p11 = self.p00, self.p01, self.p11
        S = p00 + variance
        k0, k1 = p00 / S, p01 / S
        self.h += k0 * y
        self.b += k1 * y
        a = 1.0 - k0
        self.p00 = a * a * p00 + variance * k0 * k0
        self.p01 = a * (p01 - k1 * p00) + variance * k0 * k1
        self.p11 = k1 * k1 * p00 - 2.0 * k1 * p01 + p11 + variance * k1 * k1


class FusedHeading:
    """Gyroscope + magnetometer heading: a two-state Kalman filter (heading, gyro bias about the
    vertical) predicted by the gyro and corrected by the magnetometer every ``update_s``.

    Per sample the heading turns by ``−(ω·up)·dt`` (clockwise from above is positive) minus the bias;
    the output is that prediction, so the gyro carries every turn without lag. Every ``update_s``
    the block's circular-mean magnetometer heading (tilt-compensated, calibrated, declination added)
    updates the filter with variance ``σ_mag²·(1 + (ΔF/σ_F)² + (ΔI/σ_I)²)``, where ΔF and ΔI are
    the block's field intensity and dip minus the reference: the local IGRF field when ``field`` is
    given (:class:`pdr_lib.heading.geomag.Field`), else a running mean of the accepted blocks. Blocks with
    ΔF > 3σ_F or ΔI > 3σ_I (steel, lifts) or an innovation beyond ``gate`` σ are skipped — unless
    ``resync_s`` has passed without a magnetometer update, when the next block is taken anyway.

    Blocks are counted from the first sample, so any chunking gives the same headings as the batch.
    Defaults (σ_mag 24°, gyro 0.3°/s, σ_F 8 µT, σ_I 8°) were chosen on ``data/ms-indoor``, the only
    shipped recordings with a gyroscope (docs/deviations/ch4.md D-4.5 gives the grid and its spread).
    """

    name = "fused"

    def __init__(self, rate_hz: float, declination_deg: float = 0.0, calibration: Calibration | None = None,
                 field=None, update_s: float = 0.2, gravity_window_s: float = 1.0,
                 sigma_mag_deg: float = 24.0, gyro_noise_deg_s: float = 0.3, bias_walk_deg_s2: float = 0.01,
                 sigma_intensity_uT: float = 8.0, sigma_dip_deg: float = 8.0, gate: float = 3.0,
                 resync_s: float = 10.0, realign_s: float | None = 4.0, learn_s: float = 10.0):
        self.rate_hz = float(rate_hz)
        self.dt = 1.0 / self.rate_hz
        self.declination_deg = float(declination_deg)
        self.calibration = calibration
        self.field = field
        self.block = samples_for(update_s, rate_hz)
        self.block_s = self.block * self.dt
        self.sigma_mag = np.deg2rad(sigma_mag_deg)
        self.q = np.diag([np.deg2rad(gyro_noise_deg_s) ** 2 * self.block_s,
                          np.deg2rad(bias_walk_deg_s2) ** 2 * self.block_s])
        self.sigma_F, self.sigma_I = float(sigma_intensity_uT), float(sigma_dip_deg)
        self.gate2 = float(gate) ** 2
        self.resync_blocks = max(1, int(round(resync_s / self.block_s)))
        # None: the filter of D-4.5 as it was (no re-alignment, the reference a running mean).
        self.realign_blocks = None if realign_s is None else max(2, int(round(realign_s / self.block_s)))
        self.learn_blocks = max(1, int(round(learn_s / self.block_s)))
        self._gravity = MovingSum(samples_for(gravity_window_s, rate_hz), width=3)
        self.reset()

    def reset(self) -> None:
        self._gravity.reset()
        self._kf = None
        self._pending = np.empty((0, 5))  # rate, sin, cos, intensity, dip of the unfinished block
        field = self.field
        self._reference = None if field is None else (field.intensity_uT, field.inclination_deg)
        self._intensities = HistogramMedian(0.0, 256.0, 0.25)  # every block's field, µT
        self._dips = HistogramMedian(-90.0, 90.0, 0.25)  # and its dip, degrees
        self._disagree = []  # innovations [rad] of the clean blocks gated one after another
        self._skipped = 0
        self.blocks = 0
        self.blocks_disturbed = 0
        self.blocks_gated = 0
        self.realignments = 0

    def _per_sample(self, chunk):
        """Per sample: yaw rate [rad/s], sin and cos of the magnetometer heading, intensity, dip.

        The same arithmetic as :func:`horizontal_components` and :func:`dip_deg`, written out once
        for speed (one normalisation of gravity, no repeated norms)."""
        acc = chunk_columns(chunk, ("ax", "ay", "az"))
        gyr = chunk_columns(chunk, ("gx", "gy", "gz"))
        mag = chunk_columns(chunk, ("mx", "my", "mz"))
        gravity, _ = self._gravity.update(acc)
        up = gravity / np.sqrt(np.einsum("ij,ij->i", gravity, gravity))[:, None]
        rate = -np.einsum("ij,ij->i", gyr, up)  # rad/s, clockwise seen from above
        if self.calibration is not None and self.calibration.dims == 3:
            mag = self.calibration.apply(mag)
        vertical = np.einsum("ij,ij->i", mag, up)  # Hz of 4.2, up positive
        forward = mag[:, 0] - up[:, 0] * vertical  # Hx
        left = up[:, 2] * mag[:, 1] - up[:, 1] * mag[:, 2]  # −Hy
        if self.calibration is not None and self.calibration.dims == 2:
            forward, left = self.calibration.apply(np.column_stack((forward, left))).T
        heading = np.arctan2(left, forward) + math.radians(self.declination_deg)
        intensity = np.sqrt(np.einsum("ij,ij->i", mag, mag))
        dip = np.degrees(np.arcsin(np.clip(-vertical / intensity, -1.0, 1.0)))
        return np.column_stack((rate, np.sin(heading), np.cos(heading), intensity, dip))

    def _reference_field(self, intensity, dip):
        """The field (intensity µT, dip deg) a clean block should have, learned from the walk: the
        median of every block so far (robust to a disturbed start, unlike the first block or a mean
        of accepted ones); the field model (or the first block) until ``learn_s`` of blocks are in."""
        self._intensities.add(intensity)
        self._dips.add(dip)
        if self.realign_blocks is None:  # D-4.5's rule: the model, else a running mean of accepted blocks
            if self._reference is None:
                self._reference = (intensity, dip)
            return self._reference
        if self._intensities.count < self.learn_blocks:
            if self._reference is None:
                self._reference = (intensity, dip)
            return self._reference
        return self._intensities.median(), self._dips.median()

    def _measurement(self, sin_sum, cos_sum, intensity, dip):
        """(heading rad, variance, clean) of one block, or None when the block is disturbed."""
        z = math.atan2(sin_sum, cos_sum)
        reference = self._reference_field(intensity, dip)
        dF = (intensity - reference[0]) / self.sigma_F
        dI = (dip - reference[1]) / self.sigma_I
        disturbed = abs(dF) > 3 or abs(dI) > 3
        if disturbed and self._skipped < self.resync_blocks:
            self.blocks_disturbed += 1
            self._disagree.clear()  # a disturbance breaks a run of clean disagreement
            return None
        if self.realign_blocks is None and self.field is None and not disturbed:
            a = 0.05  # D-4.5's rule: learn the building's field slowly
            F0, I0 = self._reference
            self._reference = ((1 - a) * F0 + a * intensity, (1 - a) * I0 + a * dip)
        return z, self.sigma_mag ** 2 * (1.0 + dF * dF + dI * dI), not disturbed

    def _close_block(self, turned, sin_sum, cos_sum, intensity, dip):
        self._kf.predict(turned * self.dt, self.block_s, self.q[0, 0], self.q[1, 1])
        self.blocks += 1
        self._correct(sin_sum, cos_sum, intensity, dip)

    def _correct(self, sin_sum, cos_sum, intensity, dip):
        """The magnetometer update of one closed block (or the reason it is skipped).

        A clean block (its field as the walk's) that the χ² gate rejects is kept in a run; when
        ``realign_s`` of clean blocks in a row have all been rejected, and they agree with each
        other (the gyroscope carried the heading between them, so a wrong filter sees one steady
        offset), the filter re-aligns: its heading moves by their mean innovation and its variance
        goes back to σ_mag². A disturbance lasts less than that, or changes the field; a filter
        that went wrong (a handled start, a disturbed first reading) can no longer lock itself out."""
        kf = self._kf
        measured = self._measurement(sin_sum, cos_sum, intensity, dip)
        if measured is None:
            self._skipped += 1
            return
        z, variance, clean = measured
        innovation = kf.innovation(z)
        if innovation ** 2 / (kf.p00 + variance) > self.gate2 and self._skipped < self.resync_blocks:
            self.blocks_gated += 1  # χ² gate: KalmanFilter.mahalanobis2 for one angle
            self._skipped += 1
            if self.realign_blocks is not None and clean:
                self._disagree.append(innovation)
                if len(self._disagree) >= self.realign_blocks:
                    self._realign()
            elif not clean:
                self._disagree.clear()
            return
        self._disagree.clear()
        kf.update(z, variance)
        self._skipped = 0

    def _realign(self) -> None:
        """Move the heading by the run's mean innovation when the run agrees (resultant length
        ≥ 0.9, a circular spread of about 26°); else drop its oldest block and keep watching."""
        run = np.asarray(self._disagree)
        s, c = float(np.sin(run).sum()), float(np.cos(run).sum())
        if math.hypot(s, c) < 0.9 * len(run):
            self._disagree.pop(0)
            return
        kf = self._kf
        kf.h += math.atan2(s, c)
        kf.p00, kf.p01 = max(kf.p00, self.sigma_mag ** 2), 0.0
        self.realignments += 1
        self._disagree.clear()
        self._skipped = 0

    def _initial_filter(self, rows) -> HeadingKalman:
        """The filter at the first sample: its magnetometer heading, variance σ_mag², bias ±0.5°/s."""
        h0 = float(np.arctan2(rows[0, 1], rows[0, 2]))
        return HeadingKalman(h0, self.sigma_mag ** 2, np.deg2rad(0.5) ** 2)

    def update(self, chunk: Mapping[str, np.ndarray]) -> np.ndarray:
        rows = self._per_sample(chunk)
        if len(rows) == 0:
            return np.empty(0)
        if self._kf is None:
            self._kf = self._initial_filter(rows)
        already = len(self._pending)  # samples of the open block already output
        rows = np.concatenate((self._pending, rows))
        B = self.block
        n_full = len(rows) // B
        # Running sums along each block (sequential, so every chunking gives the same bits).
        blocks = rows[:n_full * B].reshape(n_full, B, 5)
        running = np.cumsum(blocks, axis=1)
        totals = running[:, -1, :].tolist()
        kf = self._kf
        states = []
        for turned, sin_sum, cos_sum, intensity, dip in totals:
            states.append((kf.h, kf.b))
            self._close_block(turned, sin_sum, cos_sum, intensity / B, dip / B)
        states.append((kf.h, kf.b))
        starts = np.array(states)
        self._pending = rows[n_full * B:]
        count = np.arange(1, B + 1)
        out = (starts[:n_full, :1] + (running[:, :, 0] - starts[:n_full, 1:] * count) * self.dt).ravel()
        if len(self._pending):
            h, bias = starts[n_full]
            tail = h + (np.cumsum(self._pending[:, 0]) - bias * count[:len(self._pending)]) * self.dt
            out = np.concatenate((out, tail))
        return wrap_degrees(np.rad2deg(out[already:]))

    def smoothed(self, chunk: Mapping[str, np.ndarray]) -> np.ndarray:
        """Batch, a whole recording: the same filter run forward, then a Rauch–Tung–Striebel pass
        backward over its blocks, so every heading is estimated from *all* the magnetometer blocks
        (before and after it), the gyroscope still carrying the turns within each block [deg].

        Forward, every block records the state after its prediction (``x⁻``, ``P⁻``) and after its
        magnetometer update, if any (``x⁺``, ``P⁺``); backward, ``x̂_k = x⁺_k + C_k (x̂_{k+1} − x⁻_{k+1})``
        with ``C_k = P⁺_k Fᵀ (P⁻_{k+1})⁻¹`` and ``F = [[1, −T], [0, 1]]`` (the gyro's turn is a known
        input: it cancels in the difference). The start of each block is its smoothed state; the
        samples inside it are integrated from there as in :meth:`update`. Not causal: a live tracker
        uses :meth:`update` (the forward pass alone, which is what this is at the last block).
        """
        self.reset()
        n = len(chunk["t"])
        if n == 0:
            return np.empty(0)
        B, T = self.block, self.block_s
        # The samples in pieces of whole blocks (bit-identical to one piece: the gravity window
        # streams), keeping only each sample's yaw rate and each block's sums: memory stays ~3
        # floats a sample.
        rates, totals, piece = np.empty(n), [], B * 4096
        for start in range(0, n, piece):
            rows = self._per_sample({k: np.asarray(v)[start:start + piece] for k, v in chunk.items()})
            if start == 0:
                self._kf = self._initial_filter(rows)
            rates[start:start + len(rows)] = rows[:, 0]
            whole = len(rows) // B
            totals.append(np.cumsum(rows[:whole * B].reshape(whole, B, 5), axis=1)[:, -1, :])
        totals = np.concatenate(totals)
        kf = self._kf
        n_full = len(totals)
        # filtered[k]: the state at the start of block k (k = 0: the prior, else after block k−1's
        # magnetometer update); predicted[k]: after block k−1's prediction. Rows: h, b, P00, P01, P11.
        filtered = np.empty((n_full + 1, 5))
        predicted = np.empty((n_full + 1, 5))
        filtered[0] = kf.h, kf.b, kf.p00, kf.p01, kf.p11
        for k, (turned, sin_sum, cos_sum, intensity, dip) in enumerate(totals.tolist(), start=1):
            kf.predict(turned * self.dt, T, self.q[0, 0], self.q[1, 1])
            self.blocks += 1
            predicted[k] = kf.h, kf.b, kf.p00, kf.p01, kf.p11
            self._correct(sin_sum, cos_sum, intensity / B, dip / B)
            filtered[k] = kf.h, kf.b, kf.p00, kf.p01, kf.p11
        starts = rts_means(filtered, predicted, T)
        count = np.arange(1, B + 1)
        turned_so_far = np.cumsum(rates[:n_full * B].reshape(n_full, B), axis=1)
        out = (starts[:n_full, :1] + (turned_so_far - starts[:n_full, 1:] * count) * self.dt).ravel()
        tail = rates[n_full * B:]
        if len(tail):
            h, bias = starts[n_full]
            out = np.concatenate((out, h + (np.cumsum(tail) - bias * count[:len(tail)]) * self.dt))
        return wrap_degrees(np.rad2deg(out))


def rts_means(filtered: np.ndarray, predicted: np.ndarray, T: float) -> np.ndarray:
    """The Rauch–Tung–Striebel smoothed means (h, b) of a two-state heading filter with
    ``F = [[1, −T], [0, 1]]``, from its filtered and predicted rows (h, b, P00, P01, P11).

    :func:`pdr_lib.signal.kalman.rts_smooth`'s means when the filter has no input and no angle
    wraps (``tests/test_heading_smoothed.py``); here the predicted rows carry the gyroscope's turn
    (a known input, which ``rts_smooth``'s ``F x̂_k`` leaves out) and the heading residual is wrapped
    to ±π, and the 2 × 2 algebra is written out (the same floats as before the split)."""
    smoothed = filtered[:, :2].copy()
    for k in range(len(filtered) - 2, -1, -1):
        a, b, c = filtered[k, 2:]
        d, e, f = predicted[k + 1, 2:]
        # C = P⁺ Fᵀ (P⁻)⁻¹, written out for 2 × 2 matrices.
        m00, m01, m10, m11 = a - b * T, b, b - c * T, c  # P⁺ Fᵀ
        det = d * f - e * e
        c00, c01 = (m00 * f - m01 * e) / det, (m01 * d - m00 * e) / det
        c10, c11 = (m10 * f - m11 * e) / det, (m11 * d - m10 * e) / det
        dh = (smoothed[k + 1, 0] - predicted[k + 1, 0] + math.pi) % (2.0 * math.pi) - math.pi
        db = smoothed[k + 1, 1] - predicted[k + 1, 1]
        smoothed[k, 0] = filtered[k, 0] + c00 * dh + c01 * db
        smoothed[k, 1] = filtered[k, 1] + c10 * dh + c11 * db
    return smoothed


class SmoothedFusedHeading:
    """Gyroscope + magnetometer, smoothed: :class:`FusedHeading`'s filter forward, then backward
    (:meth:`FusedHeading.smoothed`) — for a finished recording, where every sample can use the
    magnetometer blocks after it as well as before. ``pdr track``'s default when the recording has a
    gyroscope (docs/deviations/ch4.md D-4.5, D-4.7): on ``data/ms-indoor`` it halves the causal filter's
    error on each walk's first segment (whose blocks have only the first magnetometer readings to go on).

    A batch source with the common interface: :meth:`fit` takes the whole recording's columns, then
    ``update(chunk)`` returns the next ``len(chunk)`` headings (the tracker feeds chunks) and
    ``reset()`` rewinds. It cannot stream from a live device (the future is not there yet): use
    ``fused`` for that. ``fused_options`` are :class:`FusedHeading`'s (same defaults). Memory: a
    few floats per sample (the headings, each sample's yaw rate) and per block — 63 bytes a sample at
    peak on 3.3 hours at 50 Hz (`tracemalloc`), the filter's per-sample work done in pieces.
    """

    name = "fused-smoothed"

    def __init__(self, rate_hz: float, declination_deg: float = 0.0, **fused_options):
        self.filter = FusedHeading(rate_hz, declination_deg, **fused_options)
        self._headings = None
        self._next = 0

    def fit(self, columns: Mapping[str, np.ndarray]) -> SmoothedFusedHeading:
        self._headings = self.filter.smoothed(columns)
        self._next = 0
        return self

    def reset(self) -> None:
        self._next = 0

    def update(self, chunk: Mapping[str, np.ndarray]) -> np.ndarray:
        if self._headings is None:
            raise ValueError("the fused-smoothed heading is batch only: fit() it on the whole recording "
                             "first (a live stream needs --heading fused)")
        n = len(chunk["t"])
        if self._next + n > len(self._headings):
            raise ValueError(f"the fused-smoothed heading was fitted on {len(self._headings)} samples; "
                             f"asked for samples {self._next}–{self._next + n}")
        out = self._headings[self._next:self._next + n].copy()
        self._next += n
        return out
