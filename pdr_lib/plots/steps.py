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


def _legend_above(ax, ncol=4):
    """The legend in a row above the axes, left-aligned: it never hides a trace."""
    ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=ncol, borderaxespad=0.2, handlelength=1.5,
              columnspacing=1.0)


def signal_with_reference(t, v, reference, t0, t1, title, ylabel="vertical acc. [m/s²]"):
    """One signal over [t0, t1] with the reference steps (Figs 2.3b and 2.4)."""
    fig, ax = plotting.figure(figsize=(plotting.WIDTH, 3.4))
    w = _window(t, t0, t1)
    ax.plot(t[w], v[w], lw=0.9, color="C0", label="vertical acceleration (gravity removed)")
    _reference(ax, reference, t0, t1)
    ax.set(xlabel="time [s]", ylabel=ylabel, xlim=(t0, t1))
    _legend_above(ax, ncol=2)
    fig.suptitle(title, x=0.01, ha="left")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return fig


def peak_trace(t, v, trace, reference, t0, t1, title):
    """Fig 2.1.2: the smoothed signal, all its maxima and minima, and the accepted steps."""
    fig, ax = plotting.figure(figsize=(plotting.WIDTH, 4.4))
    w = _window(t, t0, t1)
    ax.plot(t[w], v[w], lw=0.6, color="0.7", label="vertical acceleration")
    ax.plot(t[w], trace["smoothed"][w], lw=1.4, color="C0", label="moving average")
    for key, marker, color, label in (("maxima", "^", "C1", "local maximum"),
                                      ("minima", "v", "C4", "local minimum")):
        idx = trace[key][w[trace[key]]]
        ax.plot(t[idx], trace["smoothed"][idx], marker, color=color, ms=6, ls="none", label=label)
    steps = trace["steps"][w[trace["steps"]]]
    ax.plot(t[steps], trace["smoothed"][steps], "o", mfc="none", mec=DETECTED["color"], ms=12, mew=1.8,
            ls="none", label="step (accepted minimum)")
    _reference(ax, reference, t0, t1)
    ax.set(xlabel="time [s]", ylabel="vertical acc. [m/s²]", xlim=(t0, t1))
    _legend_above(ax, ncol=3)
    fig.suptitle(title, x=0.01, ha="left")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return fig


def steps_as_lines(t, y, steps, reference, t0, t1, title, label="smoothed vertical acceleration"):
    """Fig 2.2.1: detected steps as vertical lines on the filtered signal."""
    fig, ax = plotting.figure(figsize=(plotting.WIDTH, 3.6))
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
    ax.set(xlabel="time [s]", ylabel="vertical acc. [m/s²]", xlim=(t0, t1))
    _legend_above(ax, ncol=2)
    fig.suptitle(title, x=0.01, ha="left")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return fig


def stages(t, panels, t0, t1, reference=None, steps=None, title=None, height_per_panel=1.15):
    """Stacked panels (a), (b), … sharing the time axis: Figs 2.3.2, 2.4.2, 2.5.2.

    ``panels`` is a list of ``(label, [(y, style dict), ...], ylabel)``; reference steps are drawn in
    every panel, detected steps (sample indices) as markers in the last one. A curve whose style has
    ``"signs": True`` is a sign signal (+1 / −1): drawn as shaded spans — green where it is +1, grey
    where it is −1 — instead of a comb of vertical jumps.
    """
    n = len(panels)
    fig, axes = plotting.figure(n, 1, sharex=True,
                                figsize=(plotting.WIDTH, 1.0 + (height_per_panel + 0.45) * n))
    axes = np.atleast_1d(axes)
    w = _window(t, t0, t1)
    for i, (ax, (label, curves, ylabel)) in enumerate(zip(axes, panels, strict=True)):
        for y, style in curves:
            style = dict(style)
            if style.pop("signs", False):
                y = np.asarray(y)[w]
                for sign, colour, name in ((1, "C2", "rising (+1)"), (-1, "0.55", "falling (−1)")):
                    ax.fill_between(t[w], 0, 1, where=y == sign, step="mid", color=colour, alpha=0.35, lw=0,
                                    transform=ax.get_xaxis_transform(), label=style.get("label") and name)
                continue
            ax.plot(t[w], np.asarray(y)[w], **{"lw": 0.9, **style})
        if reference is not None:
            _reference(ax, reference, t0, t1, label=i == 0)
        ax.set_ylabel(ylabel)
        # The panel's label above it at the left, its legend (if any) above it at the right: outside the data.
        ax.set_title(f"({chr(97 + i)}) {label}", loc="left", fontsize=10, pad=3)
        if any(s.get("label") for _, s in curves) or (reference is not None and i == 0):
            ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=3, borderaxespad=0.1,
                      handlelength=1.5, columnspacing=1.0)
    if steps is not None:
        inside = steps[w[steps]]
        last_y = np.asarray(panels[-1][1][0][0])
        axes[-1].plot(t[inside], last_y[inside], "*", color=DETECTED["color"], ms=11, ls="none",
                      label="detected step")
        axes[-1].legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=3, borderaxespad=0.1,
                        handlelength=1.5)
    axes[-1].set(xlabel="time [s]", xlim=(t0, t1))
    if title:
        fig.suptitle(title, x=0.01, ha="left")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return fig


def block_diagram(blocks, title, per_row=4):
    """A chain of boxes joined by arrows (Figs 2.3.1, 2.4.1, 2.5.1, redrawn).

    At most ``per_row`` boxes a row, so each box is wide enough for 10 pt text in an 8 in figure; the
    rows snake (the second runs right to left), so every arrow is a short straight one between two
    neighbours, with a clear gap on both sides of its head.
    """
    n = len(blocks)
    columns = min(n, per_row)
    rows = -(-n // columns)
    width, height, gap_x, gap_y = 1.55, 0.95, 0.45, 0.45  # inches
    fig_w = columns * width + (columns - 1) * gap_x + 0.2
    fig_h = rows * height + (rows - 1) * gap_y + 0.55
    fig, ax = plotting.figure(figsize=(fig_w, fig_h))
    ax.set_axis_off()
    ax.set_position((0, 0, 1, 1))
    ax.set(xlim=(0, fig_w), ylim=(0, fig_h))
    centres = []
    for i, text in enumerate(blocks):
        row, k = divmod(i, columns)
        column = k if row % 2 == 0 else columns - 1 - k
        x = 0.1 + column * (width + gap_x)
        y = fig_h - 0.45 - (row + 1) * height - row * gap_y
        ax.add_patch(FancyBboxPatch((x, y), width, height, boxstyle="round,pad=0,rounding_size=0.08",
                                    fc="#e8f0fb", ec="C0", lw=1.2))
        ax.text(x + width / 2, y + height / 2, text, ha="center", va="center", fontsize=10, linespacing=1.15)
        centres.append((x, y))
    for (x0, y0), (x1, y1) in zip(centres, centres[1:]):
        if y0 == y1:  # same row: from the side of one box to the side of the next
            left_to_right = x1 > x0
            start = (x0 + width + 0.06, y0 + height / 2) if left_to_right else (x0 - 0.06, y0 + height / 2)
            end = (x1 - 0.06, y1 + height / 2) if left_to_right else (x1 + width + 0.06, y1 + height / 2)
        else:  # down to the next row
            start, end = (x0 + width / 2, y0 - 0.06), (x1 + width / 2, y1 + height + 0.06)
        ax.add_patch(FancyArrowPatch(start, end, arrowstyle="-|>", mutation_scale=16, lw=1.4, color="0.25",
                                     shrinkA=0, shrinkB=0))
    ax.text(0.1, fig_h - 0.12, title, ha="left", va="top", fontsize=11)
    return fig


def lowpass_responses(curves, title):
    """Magnitude responses ``[(f [Hz], |H|, label), ...]`` with the step band shaded."""
    fig, ax = plotting.figure(figsize=(plotting.WIDTH, 4.4))
    ax.axvspan(0.5, 3.0, color="C2", alpha=0.12, label="step frequencies (0.5–3 Hz)")
    for f, h, label in curves:
        ax.plot(f, h, lw=1.4, label=label)
    ax.axhline(1 / np.sqrt(2), color="0.4", lw=0.8, ls=":", label="−3 dB")
    ax.set(xscale="log", xlim=(0.1, 100), ylim=(0, 1.05), xlabel="frequency [Hz]", ylabel="|H(f)|")
    ax.legend(loc="lower left")
    fig.suptitle(title, x=0.01, ha="left")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return fig
