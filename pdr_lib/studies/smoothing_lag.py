"""Smoothing the step signal: the moving average against Kalman filters, lag against noise (ch. 3).

Units: signals in m/s², rates in Hz, delays in s; ``q`` of a Kalman model is given relative to
its measurement variance ``r`` (only the ratio q/r shapes the output of a linear filter).

A causal smoother trades delay for smoothness. To measure the trade on a real signal ``v`` the
signal is split, by a zero-phase 4th-order Butterworth at :data:`STEP_BAND_HZ` (human gait stays
below 3 Hz, ch. 3.1), into the step band ``below`` and the rest ``above`` (impacts, vibration,
sensor noise): ``v = below + above``. Every smoother here is linear, so its output is the sum of
its outputs on the two parts, and three numbers describe it on that recording:

* ``delay_s`` — how late its step-band output is: the lag of the peak of the cross-correlation
  of ``smooth(below)`` with ``below`` (refined between samples by a parabola);
* ``above_left`` — RMS of ``smooth(above)`` / RMS of ``above``: how much of the rest gets through;
* ``below_kept`` — RMS of ``smooth(below)`` / RMS of ``below``: how much of the step swing is kept
  (the swing is what the step detector and the step length need).

The smoothers (one interface: ``smoother(x) -> smoothed``, built by :func:`make_smoother`): the
corrected causal moving average of ``n`` samples; the local-level Kalman filter (a random walk
seen in noise: an exponential average); the constant-velocity Kalman filter (signal and rate).
The Kalman filters start at their steady-state covariance, so that each is one fixed linear filter
from the first sample (no start-up transient on short recordings), like the moving average; they
run in that form (:func:`pdr_lib.signal.kalman.steady_filter`, equal to the filter classes to rounding).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd

from pdr_lib.signal.filters import lowpass, moving_average_causal
from pdr_lib.signal.kalman import steady_filter

#: Upper edge of the step band [Hz]: walking stays below 3 Hz (ch. 3.1).
STEP_BAND_HZ = 3.0
FAMILIES = ("moving average", "Kalman local level", "Kalman constant velocity")
#: The parameter sweeps: window n in samples; q/r of each Kalman model (r = 1).
SWEEPS = {
    "moving average": (2, 3, 4, 5, 6, 7, 8),  # beyond 8 the rhythm falls into a side lobe (inverted)
    "Kalman local level": (3.0, 1.0, 0.3, 0.1, 0.03, 0.01, 0.005),
    "Kalman constant velocity": (3000.0, 1000.0, 300.0, 100.0, 30.0, 10.0, 3.0, 1.0, 0.3),
}


def make_smoother(family: str, parameter: float, fs: float) -> Callable[[np.ndarray], np.ndarray]:
    """The smoother of ``family`` with its parameter (n, or q/r), as a function of the signal."""
    if family == "moving average":
        return lambda x: moving_average_causal(x, int(parameter))
    if family == "Kalman local level":
        return lambda x: steady_filter("local level", float(parameter), 1.0, 1.0 / fs, x)
    if family == "Kalman constant velocity":
        return lambda x: steady_filter("constant velocity", float(parameter), 1.0, 1.0 / fs, x)
    raise ValueError(f"smoother family must be one of {FAMILIES}, got {family!r}")


def split_bands(v, fs: float, cutoff_hz: float = STEP_BAND_HZ) -> tuple[np.ndarray, np.ndarray]:
    """``(below, above)`` with ``below + above = v``: zero-phase 4th-order Butterworth at ``cutoff_hz``."""
    v = np.asarray(v, dtype=float)
    below = lowpass(v, fs, cutoff_hz, order=4, zero_phase=True)
    return below, v - below


def delay_s(y, x, fs: float, max_lag_s: float = 0.5) -> float:
    """How late ``y`` is behind ``x`` [s]: the cross-correlation peak, refined by a parabola.

    Searched within ±``max_lag_s``; a signal of one pure period shorter than that has several equal
    peaks there (real walking has steps and strides, so one peak wins).
    """
    x = np.asarray(x, dtype=float) - np.mean(x)
    y = np.asarray(y, dtype=float) - np.mean(y)
    max_lag = int(round(max_lag_s * fs))
    lags = np.arange(-max_lag, max_lag + 1)
    corr = np.array([np.dot(y[lag:], x[:len(x) - lag]) if lag >= 0 else np.dot(y[:lag], x[-lag:])
                     for lag in lags])
    k = int(np.argmax(corr))
    shift = 0.0
    if 0 < k < len(corr) - 1:
        a, b, c = corr[k - 1], corr[k], corr[k + 1]
        shift = 0.5 * (a - c) / (a - 2 * b + c)
    return float((lags[k] + shift) / fs)


def tradeoff(v, fs: float, smoother: Callable[[np.ndarray], np.ndarray],
             band_hz: float = STEP_BAND_HZ) -> dict:
    """``delay_s``, ``above_left`` and ``below_kept`` of one smoother on one signal (module docstring)."""
    below, above = split_bands(v, fs, band_hz)
    smooth_below, smooth_above = smoother(below), smoother(above)
    return {"delay_s": delay_s(smooth_below, below, fs),
            "above_left": float(np.std(smooth_above) / np.std(above)),
            "below_kept": float(np.std(smooth_below) / np.std(below))}


def sweep(signals, fs: float, sweeps=SWEEPS, band_hz: float = STEP_BAND_HZ) -> pd.DataFrame:
    """Every smoother of ``sweeps`` on every ``(name, placement, v)`` of ``signals``: one row each."""
    rows = []
    for name, placement, v in signals:
        for family, parameters in sweeps.items():
            for parameter in parameters:
                measured = tradeoff(v, fs, make_smoother(family, parameter, fs), band_hz)
                rows.append({"recording": name, "placement": placement, "family": family,
                             "parameter": parameter, **measured})
    return pd.DataFrame(rows)


def matched(table: pd.DataFrame, reference_n: int) -> pd.DataFrame:
    """Each Kalman family at the ``above_left`` of the moving average of ``reference_n``, per recording.

    The Kalman rows are interpolated (linearly in ``above_left``) to the point of their sweep where
    as much of the rest gets through as through the moving average; their delay, kept swing and
    q/r (log-interpolated) there are returned beside the moving average's; NaN where the sweep
    does not reach that level.
    """
    rows = []
    for name, group in table.groupby("recording", sort=False):
        reference = group[(group.family == "moving average") & (group.parameter == reference_n)]
        if reference.empty:
            continue
        level = float(reference.above_left.iloc[0])
        row = {"recording": name, "placement": group.placement.iloc[0], "above_left": level,
               "MA delay_s": float(reference.delay_s.iloc[0]),
               "MA below_kept": float(reference.below_kept.iloc[0])}
        for family in FAMILIES[1:]:
            ordered = group[group.family == family].sort_values("above_left")
            left = ordered.above_left.to_numpy()
            inside = len(left) >= 2 and left[0] <= level <= left[-1]
            for column in ("delay_s", "below_kept"):
                value = np.interp(level, left, ordered[column]) if inside else np.nan
                row[f"{family} {column}"] = float(value)
            log_q = np.interp(level, left, np.log(ordered.parameter.to_numpy())) if inside else np.nan
            row[f"{family} q/r"] = float(np.exp(log_q))
        rows.append(row)
    return pd.DataFrame(rows)
