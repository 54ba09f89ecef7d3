"""Drawing helpers for the chapter-3 figures (moving averages, Bayesian fusion, Kalman smoothing).

Times in s, accelerations in m/s², frequencies in Hz. Each helper returns a matplotlib figure; the
notebook saves it with :func:`pdr_lib.plots.style.save_figure`, which stamps the data source.
"""

from __future__ import annotations

import numpy as np

from pdr_lib.plots import style as plotting
from pdr_lib.signal.filters import moving_average_causal, moving_average_response

COLOURS = {"raw": "0.6", "causal": "C0", "printed": "C1", "csharp": "C2", "listing": "C3"}


def _gaussian(x, mean, var):
    return np.exp(-0.5 * (x - mean) ** 2 / var) / np.sqrt(2 * np.pi * var)


def response(windows, fs: float, step_hz: float):
    """|H(f)| of the causal moving average for each n, and a step-rhythm sine through each."""
    fig, (ax_gain, ax_time) = plotting.figure(1, 2, figsize=(plotting.WIDTH, 3.4))
    f = np.linspace(0, fs / 2, 801)
    t = np.arange(0, 3.0, 1 / fs)
    rhythm = np.sin(2 * np.pi * step_hz * t)
    ax_time.plot(t, rhythm, color="0.5", lw=1.2, label=f"{step_hz:g} Hz input")
    for i, n in enumerate(windows):
        h = moving_average_response(f, n, fs)
        delay = (n - 1) / 2 / fs
        ax_gain.plot(f, np.abs(h), color=f"C{i}", label=f"n = {n} ({n / fs:.2f} s, delay {delay:.3f} s)")
        ax_time.plot(t, moving_average_causal(rhythm, n), color=f"C{i}", lw=1.0, label=f"n = {n}")
    ax_gain.axvline(step_hz, color="C3", lw=0.8, ls="--", label=f"step rhythm {step_hz:g} Hz")
    ax_gain.set(xlabel="frequency [Hz]", ylabel="|H(f)|", title=f"gain of the moving average at {fs:g} Hz",
                xlim=(0, fs / 2), ylim=(0, 1.02))
    ax_time.set(xlabel="time [s]", ylabel="signal", title="a step rhythm through each window", xlim=(0, 3.0),
                ylim=(-1.15, 1.6))
    ax_gain.legend(loc="upper right")
    ax_time.legend(loc="upper center", ncol=2)
    fig.tight_layout()
    return fig


def variants(t, raw, outputs: dict, listing: dict, t0: float, t1: float, reference=()):
    """Fig 3.1.1: each printed variant against the corrected one, and the C listing as printed.

    ``outputs`` maps labels to signals on the raw signal's scale (the corrected one first);
    ``listing`` maps labels to the C program's outputs (not divided by n: their own axis).
    """
    fig, (ax, ax_listing) = plotting.figure(2, 1, figsize=(plotting.WIDTH, 5.6), sharex=True)
    w = (t >= t0) & (t <= t1)
    ax.plot(t[w], raw[w], color=COLOURS["raw"], lw=0.8, label="raw (20 Hz)")
    for i, (label, y) in enumerate(outputs.items()):
        ax.plot(t[w], y[w], lw=1.3 if i == 0 else 1.0, color=f"C{i}", ls="-" if i == 0 else "--", label=label)
    steps = np.asarray(reference)
    plotting.mark_times(ax, steps[(steps >= t0) & (steps <= t1)], color="0.2", label="reference step", ls=":")
    top = float(np.max(raw[w]))
    ax.set(ylabel="vertical acceleration [m/s²]", title="(a) the moving averages of 3.1 and of the C# code",
           ylim=(float(np.min(raw[w])) - 0.3, top + 0.6 * (top - float(np.min(raw[w])))))
    ax.legend(loc="upper right", ncol=2)
    for i, (label, y) in enumerate(listing.items()):
        ax_listing.plot(t[w], y[w], color=f"C{i + 3}", lw=1.0, label=label)
    ax_listing.set(xlabel="time [s]", ylabel="listing output [mm/s², not ÷ n]",
                   title="(b) the C listing of Fig 3.1.1 as printed, run on a safe copy", xlim=(t0, t1))
    ax_listing.legend(loc="upper right")
    fig.tight_layout()
    return fig


def conditional_density(grid, densities, shown, truth, measurements, kalman_mean, kalman_var):
    """Fig 3.1: f(x(i) | z(1) … z(i)) for the steps ``shown``, Bayes on a grid and Kalman's Gaussian."""
    fig, (ax_density, ax_track) = plotting.figure(1, 2, figsize=(plotting.WIDTH, 3.4))
    for j, i in enumerate(shown):
        colour = f"C{j}"
        ax_density.plot(grid, densities[i], color=colour, lw=1.4, label=f"i = {i + 1}")
        ax_density.plot(grid, _gaussian(grid, kalman_mean[i], kalman_var[i]), color="k", lw=0.7, ls=":")
        ax_density.axvline(truth[i], color=colour, lw=0.7, alpha=0.6)
    ax_density.plot([], [], color="k", lw=0.7, ls=":", label="Kalman N(x̂, P)")
    ax_density.set(xlabel="x", ylabel="f(x(i) | z(1) … z(i))", title="conditional density (Bayes on a grid)")
    ax_density.legend(loc="upper left")
    steps = np.arange(1, len(truth) + 1)
    sd = np.sqrt(kalman_var)
    ax_track.fill_between(steps, kalman_mean - 2 * sd, kalman_mean + 2 * sd, color="C0", alpha=0.2,
                          label="x̂ ± 2σ")
    ax_track.plot(steps, kalman_mean, color="C0", label="x̂(i) (mean = mode = median)")
    ax_track.plot(steps, truth, color="k", lw=1.0, label="true x(i)")
    ax_track.plot(steps, measurements, "o", ms=3, color="C3", label="z(i)")
    ax_track.set(xlabel="i", ylabel="x", title="the estimate and its spread over time")
    ax_track.legend(loc="best")
    fig.tight_layout()
    return fig


def fusion(z1, var1, z2, var2, mean, var, labels=("z1", "z2")):
    """Fig 3.2: two measurement densities and the fused one (3.2's formulas)."""
    fig, ax = plotting.figure(figsize=(7.0, 3.4))
    spread = 4 * np.sqrt(max(var1, var2))
    x = np.linspace(min(z1, z2) - spread, max(z1, z2) + spread, 1201)
    for value, v, label, colour in ((z1, var1, labels[0], "C0"), (z2, var2, labels[1], "C1")):
        label = f"{label} = {value:g}, σ = {np.sqrt(v):.2f}"
        ax.plot(x, _gaussian(x, value, v), color=colour, lw=1.3, label=label)
        ax.axvline(value, color=colour, lw=0.6, ls=":")
    label = f"fused μ = {mean:.2f}, σ = {np.sqrt(var):.2f}"
    ax.plot(x, _gaussian(x, mean, var), color="k", lw=1.8, label=label)
    ax.axvline(mean, color="k", lw=0.6, ls=":")
    ax.set(xlabel="x", ylabel="density", title="two measurements of one quantity and their fusion")
    ax.legend(loc="upper left")
    fig.tight_layout()
    return fig


def tradeoff(table, highlight: str | None = None):
    """Delay and kept step swing against the share of the > 3 Hz content let through, per family.

    The families are the table's ``family`` values in their order of appearance (the smoothing
    study's sweep order), coloured C0, C1, … in that order.
    """
    fig, (ax_delay, ax_kept) = plotting.figure(1, 2, figsize=(plotting.WIDTH, 3.6))
    for i, family in enumerate(dict.fromkeys(table["family"])):
        rows = table[table.family == family]
        median = rows.groupby("parameter").median(numeric_only=True).sort_values("above_left")
        colour = f"C{i}"
        for _, one in rows.groupby("recording"):
            one = one.sort_values("above_left")
            ax_delay.plot(one.above_left, one.delay_s, color=colour, lw=0.4, alpha=0.25)
            ax_kept.plot(one.above_left, one.below_kept, color=colour, lw=0.4, alpha=0.25)
        ax_delay.plot(median.above_left, median.delay_s, "o-", color=colour, ms=3, lw=1.6,
                      label=f"{family} (median)")
        ax_kept.plot(median.above_left, median.below_kept, "o-", color=colour, ms=3, lw=1.6)
    ax_delay.set(xlabel="share of the > 3 Hz content let through", ylabel="delay of the step band [s]",
                 title="(a) delay", xlim=(0, 1), ylim=(0, 0.25))
    ax_kept.set(xlabel="share of the > 3 Hz content let through", ylabel="share of the step swing kept",
                title="(b) step swing kept", xlim=(0, 1))
    ax_delay.legend(loc="upper right")
    fig.tight_layout()
    return fig


def smoothing_example(t, raw, smoothed: dict, t0: float, t1: float, reference=(),
                      title: str = "the same share of the > 3 Hz content let through, three smoothers"):
    """A few seconds of a real signal with several smoothers over it."""
    fig, ax = plotting.figure(figsize=(plotting.WIDTH, 3.4))
    w = (t >= t0) & (t <= t1)
    ax.plot(t[w], raw[w], color=COLOURS["raw"], lw=0.8, label="raw (20 Hz)")
    for i, (label, y) in enumerate(smoothed.items()):
        ax.plot(t[w], y[w], color=f"C{i}", lw=1.2, label=label)
    steps = np.asarray(reference)
    plotting.mark_times(ax, steps[(steps >= t0) & (steps <= t1)], color="0.2", label="reference step", ls=":")
    ax.set(xlabel="time [s]", ylabel="vertical acceleration [m/s²]", xlim=(t0, t1), title=title)
    ax.legend(loc="upper right", ncol=2)
    fig.tight_layout()
    return fig
