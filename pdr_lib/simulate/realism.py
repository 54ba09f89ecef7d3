"""Gait statistics that compare a simulated walk with a real waist-worn recording.

Both are reduced the same way, inside walking bouts only (the reference steps of mobgap exist only
there): the vertical acceleration is the specific force projected on the bout's mean direction of
gravity (the real belt leans a few degrees), minus g. Per step (heel strike to next heel strike):
its duration and its peak-to-peak vertical acceleration, raw and after the thesis's chain — resample
to 20 Hz, then an 8-sample moving average (ch. 2.1, 3.1, 6.2). Per bout: cadence = 1 / median step
time, and the RMS of each axis (sensor frame, all of it and above 2.5 Hz). Spectrum: Welch's power
spectral density of the vertical acceleration of all bouts.

Units: s, Hz, m/s². Inputs are :class:`pdr_lib.io.recording.Recording` objects whose ``truth`` has
``walking_bouts`` (real) or ``step_times`` (simulated, taken as one bout).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

from pdr_lib.conventions import STANDARD_GRAVITY
from pdr_lib.signal.filters import moving_average_causal

#: The thesis's sampling rate and moving-average length (ch. 6.2).
THESIS_RATE_HZ = 20.0
THESIS_WINDOW = 8
#: A reference interval longer than this is a pause inside a bout, not a step.
MAX_STEP_S = 1.2


@dataclass
class GaitStats:
    """Per-step and per-bout numbers of one recording."""

    name: str
    step_s: np.ndarray      # duration of each step [s]
    p2p_raw: np.ndarray     # peak-to-peak vertical acceleration per step, native rate [m/s²]
    p2p_thesis: np.ndarray  # the same after 20 Hz resampling and the 8-sample moving average [m/s²]
    cadence_hz: np.ndarray  # one per bout: 1 / median step duration [steps/s]
    freq_hz: np.ndarray     # Welch frequencies
    psd: np.ndarray         # Welch PSD of the vertical acceleration [(m/s²)²/Hz]
    axis_rms: np.ndarray    # RMS of forward, lateral, vertical acceleration about its bout mean [m/s²]
    axis_rms_high: np.ndarray  # the same above 2.5 Hz (the part the gait's harmonics leave) [m/s²]


def bouts_of(recording) -> list[np.ndarray]:
    """Heel-strike times per walking bout: mobgap's ``walking_bouts``, else all ``step_times``."""
    truth = recording.truth
    if "walking_bouts" in truth:
        bouts = truth["walking_bouts"]
        return [np.asarray(b["step_times"], float) for b in bouts if len(b["step_times"]) >= 4]
    return [np.asarray(truth["step_times"], float)]


def vertical(t, acc, t0, t1) -> tuple[np.ndarray, np.ndarray]:
    """Times and vertical acceleration [m/s², gravity removed] between ``t0`` and ``t1``."""
    inside = (t >= t0) & (t <= t1)
    segment = acc[inside]
    up = segment.mean(axis=0)
    up /= np.linalg.norm(up)
    return t[inside], segment @ up - STANDARD_GRAVITY


def moving_average_20hz(t, a) -> tuple[np.ndarray, np.ndarray]:
    """Linear resampling to 20 Hz (no anti-aliasing, like a slow poll) and an 8-sample trailing mean."""
    grid = np.arange(t[0], t[-1], 1.0 / THESIS_RATE_HZ)
    a20 = np.interp(grid, t, a)
    smooth = moving_average_causal(a20, THESIS_WINDOW)  # the first n − 1 outputs (warm-up) are dropped
    return grid[THESIS_WINDOW - 1:], smooth[THESIS_WINDOW - 1:]


def gait_stats(recording, name: str | None = None) -> GaitStats:
    """The per-step, per-bout and spectral numbers of a recording (see the module docstring)."""
    t, acc = recording.t, recording.acc
    rate = recording.rate_hz
    steps, raw, thesis, cadence, pieces, axes = [], [], [], [], [], []
    high = signal.butter(4, 2.5, btype="high", fs=rate, output="sos")
    for heel in bouts_of(recording):
        bout = acc[(t >= heel[0]) & (t <= heel[-1])]
        bout = bout - bout.mean(axis=0)
        axes.append(np.concatenate([np.sqrt(np.mean(bout**2, axis=0)),
                                    np.sqrt(np.mean(signal.sosfiltfilt(high, bout, axis=0) ** 2, axis=0))]))
        tv, av = vertical(t, acc, heel[0] - 0.5, heel[-1] + 0.5)
        t20, a20 = moving_average_20hz(tv, av)
        durations = np.diff(heel)
        cadence.append(1.0 / np.median(durations[durations < MAX_STEP_S]))
        pieces.append(av[(tv >= heel[0]) & (tv <= heel[-1])])
        for start, end in zip(heel[:-1], heel[1:]):
            if end - start >= MAX_STEP_S:
                continue
            step = (tv >= start) & (tv < end)
            step20 = (t20 >= start) & (t20 < end)
            if step.sum() < 3 or step20.sum() < 2:
                continue
            steps.append(end - start)
            raw.append(np.ptp(av[step]))
            thesis.append(np.ptp(a20[step20]))
    joined = np.concatenate(pieces)
    nper = min(len(joined), int(round(4 * rate)))
    freq, psd = signal.welch(joined - joined.mean(), fs=rate, nperseg=nper)
    # Per recording: the axes' RMS of the bouts, weighted equally.
    axis = np.median(np.array(axes), axis=0)
    return GaitStats(name or recording.name, np.array(steps), np.array(raw), np.array(thesis),
                     np.array(cadence), freq, psd, axis[:3], axis[3:])


def band_rms(stats: GaitStats, low_hz: float, high_hz: float) -> float:
    """RMS [m/s²] of the vertical acceleration between two frequencies, from the Welch PSD."""
    inside = (stats.freq_hz >= low_hz) & (stats.freq_hz <= high_hz)
    return float(np.sqrt(np.trapezoid(stats.psd[inside], stats.freq_hz[inside])))


def real_range(stats: list[GaitStats]) -> dict:
    """Span on real recordings: per-bout cadence (min–max), per-step peak-to-peak (5–95 %)."""
    cadence = np.concatenate([s.cadence_hz for s in stats])
    raw = np.concatenate([s.p2p_raw for s in stats])
    thesis = np.concatenate([s.p2p_thesis for s in stats])
    return {"cadence_hz": (float(cadence.min()), float(cadence.max())),
            "p2p_raw_ms2": tuple(float(v) for v in np.percentile(raw, [5, 95])),
            "p2p_thesis_ms2": tuple(float(v) for v in np.percentile(thesis, [5, 95]))}


def summary_row(stats: GaitStats, data: str) -> dict:
    """One row of the realism table: cadence, per-step peak-to-peak (median and 5–95 %), spectral peak."""
    return {
        "recording": stats.name, "data": data, "steps": len(stats.step_s),
        "cadence_hz": float(np.median(stats.cadence_hz)),
        "p2p_raw_median": float(np.median(stats.p2p_raw)),
        "p2p_raw_p5": float(np.percentile(stats.p2p_raw, 5)),
        "p2p_raw_p95": float(np.percentile(stats.p2p_raw, 95)),
        "p2p_20hz_ma8_median": float(np.median(stats.p2p_thesis)),
        "spectral_peak_hz": float(stats.freq_hz[np.argmax(stats.psd)]),
        "vertical_rms_6_12hz": band_rms(stats, 6.0, 12.0),
        "forward_rms": float(stats.axis_rms[0]), "lateral_rms": float(stats.axis_rms[1]),
        "vertical_rms": float(stats.axis_rms[2]),
        "forward_rms_above_2_5hz": float(stats.axis_rms_high[0]),
        "lateral_rms_above_2_5hz": float(stats.axis_rms_high[1]),
    }


def weinberg_k_per_bout(recording, name: str | None = None) -> list[dict]:
    """Weinberg's K = step / ΔA^¼ per walking bout, ΔA after the thesis's 20 Hz + MA8 chain [m/s²].

    The step length is half the bout's median reference stride (mobgap) or the median true step
    (simulated); bouts with fewer than 4 steps or 3 strides are skipped.
    """
    truth, rows = recording.truth, []
    if "walking_bouts" in truth:
        bouts = [(np.asarray(b["step_times"], float),
                  [s / 2 for s in b["stride_lengths"] if s is not None]) for b in truth["walking_bouts"]]
    else:
        bouts = [(np.asarray(truth["step_times"], float), truth["step_lengths"][2:-2])]
    for heel, lengths in bouts:
        if len(heel) < 4 or len(lengths) < 3:
            continue
        tv, av = vertical(recording.t, recording.acc, heel[0] - 0.5, heel[-1] + 0.5)
        t20, a20 = moving_average_20hz(tv, av)
        durations, swings = np.diff(heel), []
        for start, end in zip(heel[:-1], heel[1:]):
            inside = (t20 >= start) & (t20 < end)
            if end - start < MAX_STEP_S and inside.sum() >= 2:
                swings.append(np.ptp(a20[inside]))
        if len(swings) < 3:
            continue
        step = float(np.median(lengths))
        cadence = float(1.0 / np.median(durations[durations < MAX_STEP_S]))
        rows.append({"recording": name or recording.name, "steps": len(heel), "step_m": step,
                     "cadence_hz": cadence, "speed_ms": step * cadence,
                     "p2p_20hz_ma8": float(np.median(swings)),
                     "K": step / float(np.median(swings)) ** 0.25})
    return rows


def vertical_excursion(recording, skip_steps: int = 3) -> float:
    """Median per-step vertical excursion [m] of the sensor: the vertical acceleration integrated twice.

    Each integration is followed by a zero-phase high-pass at 0.3 × the step frequency, which
    removes the drift and leaves the step-periodic motion; the first and last ``skip_steps`` steps
    (starting, stopping) are left out.
    """
    heel = bouts_of(recording)[0]
    tv, av = vertical(recording.t, recording.acc, heel[0], heel[-1])
    fs = recording.rate_hz
    cadence = 1.0 / np.median(np.diff(heel))
    sos = signal.butter(2, 0.3 * cadence, btype="high", fs=fs, output="sos")
    speed = signal.sosfiltfilt(sos, np.cumsum(av) / fs)
    height = signal.sosfiltfilt(sos, np.cumsum(speed) / fs)
    inner = heel[skip_steps:-skip_steps]
    swings = [np.ptp(height[(tv >= a) & (tv < b)]) for a, b in zip(inner[:-1], inner[1:])]
    return float(np.median(swings))


def pendulum_correction(step_m: float, leg_m: float, excursion_m: float) -> float:
    """Zijlstra & Hof's factor c = true step / inverted-pendulum step ``2·sqrt(2lh − h²)``."""
    return step_m / (2.0 * np.sqrt(2.0 * leg_m * excursion_m - excursion_m**2))
