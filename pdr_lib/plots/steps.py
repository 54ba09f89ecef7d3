"""Drawing helpers for the chapter-2 figures, so the notebook shows the method, not the plotting.

Times on the x axes are in s, accelerations in m/s². Reference steps are always drawn the same way
(thin red lines) and detected steps as green markers or dashed lines, so every figure reads alike.
Labels and legends sit outside the axes, so they never hide a trace or a detected step.
"""

from __future__ import annotations

import numpy as np
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

from pdr_lib.plots import style as plotting

REFERENCE = {"color": "C3", "label": "reference step"}
DETECTED = {"color": "C2"}


def _window(t, t0, t1):
    return (t >= t0) & (t <= t1)


def _reference(ax, reference, t0, t1, label=True):
    reference = np.asarray(reference)
    inside = reference[(reference >= t0) & (reference <= t1)]
    plotting.mark_times(ax, inside, color=REFERENCE["color"], label=REFERENCE["label"] if label else None)


def signal_with_reference(t, v, reference, t0, t1, title, ylabel="vertical acceleration [m/s²]"):
    """One signal over [t0, t1] with the reference steps (Figs 2.3b and 2.4)."""
    fig, ax = plotting.figure()
    w = _window(t, t0, t1)
    ax.plot(t[w], v[w], lw=0.9, color="C0", label="vertical acceleration (gravity removed)")
    _reference(ax, reference, t0, t1)
    ax.set(xlabel="time [s]", ylabel=ylabel, title=title, xlim=(t0, t1))
    ax.legend(loc="upper right")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return fig


def peak_trace(t, v, trace, reference, t0, t1, title):
    """Fig 2.1.2: the smoothed signal, all its maxima and minima, and the accepted steps."""
    fig, ax = plotting.figure(figsize=(8.0, 4.0))
    w = _window(t, t0, t1)
    ax.plot(t[w], v[w], lw=0.6, color="0.7", label="vertical acceleration")
    ax.plot(t[w], trace["smoothed"][w], lw=1.2, color="C0", label="moving average")
    for key, marker, color, label in (("maxima", "^", "C1", "local maximum"),
                                      ("minima", "v", "C4", "local minimum")):
        idx = trace[key][w[trace[key]]]
        ax.plot(t[idx], trace["smoothed"][idx], marker, color=color, ms=4, ls="none", label=label)
    steps = trace["steps"][w[trace["steps"]]]
    ax.plot(t[steps], trace["smoothed"][steps], "o", mfc="none", mec=DETECTED["color"], ms=10, mew=1.6,
            ls="none", label="accepted step (at the minimum)")
    _reference(ax, reference, t0, t1)
    ax.set(xlabel="time [s]", ylabel="vertical acceleration [m/s²]", title=title, xlim=(t0, t1))
    ax.legend(loc="upper right", ncol=3)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return fig


def steps_as_lines(t, y, steps, reference, t0, t1, title, label="smoothed vertical acceleration"):
    """Fig 2.2.1: detected steps as vertical lines on the filtered signal."""
    fig, ax = plotting.figure()
    w = _window(t, t0, t1)
    ax.plot(t[w], y[w], lw=1.1, color="C0", label=label)
    ax.axhline(0.0, color="0.3", lw=0.8)
    inside = steps[w[steps]]
    # Detected steps in the upper half, reference steps in the lower: both stay visible where they agree.
    plotting.mark_times(ax, t[inside], color=DETECTED["color"], label="detected step (upper half)", ls="--",
                        ymin=0.5, ymax=1.0)
    reference = np.asarray(reference)
    plotting.mark_times(ax, reference[(reference >= t0) & (reference <= t1)], color=REFERENCE["color"],
                        label="reference step (lower half)", ymin=0.0, ymax=0.5)
    ax.set(xlabel="time [s]", ylabel="vertical acceleration [m/s²]", xlim=(t0, t1))
    ax.set_title(title, loc="left")
    ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.07), ncol=4)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return fig


def stages(t, panels, t0, t1, reference=None, steps=None, title=None, height_per_panel=1.15):
    """Stacked panels (a), (b), … sharing the time axis: Figs 2.3.2, 2.4.2, 2.5.2.

    ``panels`` is a list of ``(label, [(y, style dict), ...], ylabel)``; reference steps are drawn in
    every panel, detected steps (sample indices) as markers in the last one.
    """
    n = len(panels)
    fig, axes = plotting.figure(n, 1, sharex=True, figsize=(9.0, 1.0 + (height_per_panel + 0.2) * n))
    axes = np.atleast_1d(axes)
    w = _window(t, t0, t1)
    for i, (ax, (label, curves, ylabel)) in enumerate(zip(axes, panels, strict=True)):
        for y, style in curves:
            ax.plot(t[w], np.asarray(y)[w], **{"lw": 0.9, **style})
        if reference is not None:
            _reference(ax, reference, t0, t1, label=i == 0)
        ax.set_ylabel(ylabel, fontsize=8)
        # The panel's label above it, outside the data; legends to the right, outside too.
        ax.set_title(f"({chr(97 + i)}) {label}", loc="left", fontsize=8.5, pad=3)
        if any(s.get("label") for _, s in curves) or (reference is not None and i == 0):
            ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=7.5)
    if steps is not None:
        inside = steps[w[steps]]
        last_y = np.asarray(panels[-1][1][0][0])
        axes[-1].plot(t[inside], last_y[inside], "*", color=DETECTED["color"], ms=9, ls="none",
                      label="detected step")
        axes[-1].legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=7.5)
    axes[-1].set(xlabel="time [s]", xlim=(t0, t1))
    if title:
        fig.suptitle(title, x=0.01, ha="left", fontsize=10)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return fig


def block_diagram(blocks, title):
    """A left-to-right chain of boxes (Figs 2.3.1, 2.4.1, 2.5.1, redrawn)."""
    # Boxes fill the figure and the text is body-sized: no 7 pt labels lost in white space.
    fig, ax = plotting.figure(figsize=(10.0, 1.45))
    ax.set_axis_off()
    n = len(blocks)
    width, gap = 0.885 / n, 0.115 / max(n - 1, 1)
    for i, text in enumerate(blocks):
        x = i * (width + gap)
        ax.add_patch(FancyBboxPatch((x, 0.04), width, 0.92, boxstyle="round,pad=0.01", fc="#e8f0fb", ec="C0"))
        ax.text(x + width / 2, 0.5, text, ha="center", va="center", fontsize=8.5, linespacing=1.15)
        if i < n - 1:
            ax.add_patch(FancyArrowPatch((x + width + 0.002, 0.5), (x + width + gap - 0.002, 0.5),
                                         arrowstyle="-|>", mutation_scale=11, color="0.3"))
    ax.set(xlim=(-0.01, 1.01), ylim=(-0.02, 1.02))
    ax.set_title(title, loc="left", fontsize=9.5)
    fig.tight_layout(pad=0.2)
    return fig


def lowpass_responses(curves, title):
    """Magnitude responses ``[(f [Hz], |H|, label), ...]`` with the step band shaded."""
    fig, ax = plotting.figure()
    ax.axvspan(0.5, 3.0, color="C2", alpha=0.12, label="step frequencies (0.5–3 Hz)")
    for f, h, label in curves:
        ax.plot(f, h, lw=1.2, label=label)
    ax.axhline(1 / np.sqrt(2), color="0.4", lw=0.8, ls=":", label="−3 dB")
    ax.set(xscale="log", xlim=(0.1, 100), ylim=(0, 1.05), xlabel="frequency [Hz]", ylabel="|H(f)|",
           title=title)
    ax.legend(loc="lower left")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return fig
