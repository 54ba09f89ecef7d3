"""The pictures the command line draws with ``--plot OUT.png`` (``pdr steps``, ``pdr track``).

Units: s, m/s², m; map x east, y north. Written byte-stable (the project's fixed PNG metadata), with
the recording's name as the source line, and only to the path the user gave, in the format its
extension names (``.png``, ``.svg``, ``.pdf`` …: :func:`pdr_lib.plots.style.figure_format`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pdr_lib.plots.style import WIDTH, figure, mark_times, stamp_source, write_figure

#: Length of the zoomed panel of ``pdr steps --plot`` [s].
ZOOM_S = 8.0


def steps_figure(t, vertical, step_times, reference_times, title: str):
    """Whole recording with detected (and reference) steps, and the first seconds of walking zoomed."""
    fig, (whole, zoom) = figure(2, 1, figsize=(WIDTH, 5.0))
    step_times, reference_times = np.asarray(step_times, float), np.asarray(reference_times, float)
    for ax in (whole, zoom):
        ax.plot(t, vertical, color="0.45", lw=0.6, label="vertical acceleration")
        mark_times(ax, reference_times, color="C3", label="reference step" if len(reference_times) else None)
        height = np.interp(step_times, t, vertical) if len(step_times) else []
        ax.plot(step_times, height, "v", color="C2", ms=5, label=f"detected step ({len(step_times)})")
        ax.set_ylabel("m/s²")
    start = step_times[0] - 1.0 if len(step_times) else float(t[0])
    zoom.set_xlim(start, start + ZOOM_S)
    window = (t >= start) & (t <= start + ZOOM_S)
    if window.any():
        low, high = float(np.min(vertical[window])), float(np.max(vertical[window]))
        zoom.set_ylim(low - 0.1 * (high - low + 1e-9), high + 0.1 * (high - low + 1e-9))
    whole.set_title(title, loc="left")
    zoom.set_title(f"the first {ZOOM_S:g} s from one second before the first detected step", loc="left")
    zoom.set_xlabel("time [s]")
    # Outside the axes, so the legend never hides a trace or a step marker.
    whole.legend(loc="lower left", bbox_to_anchor=(0.0, 1.08), ncol=3)
    fig.tight_layout()
    return fig


def track_figure(track, title: str, truth_path=None, checkpoints=None):
    """The track (start, then the position after each step), the true path and the checkpoints if known."""
    fig, ax = figure(figsize=(7.0, 6.0))
    if truth_path is not None:
        ax.plot(truth_path["x"], truth_path["y"], color="0.2", lw=1.4, label="true path")
    ax.plot(track[:, 1], track[:, 2], color="C0", lw=1.0, marker=".", ms=3,
            label=f"track ({len(track) - 1} steps)")
    ax.plot(track[0, 1], track[0, 2], "o", color="C2", label="start")
    ax.plot(track[-1, 1], track[-1, 2], "x", color="C3", ms=8, label="end")
    if checkpoints:
        cx, cy = np.array([[c["x"], c["y"]] for c in checkpoints]).T
        ax.plot(cx, cy, "ks", ms=6, mfc="none", label="checkpoints (truth)")
        for i, (x, y) in enumerate(zip(cx, cy, strict=True)):
            ax.annotate(str(i + 1), (x, y), textcoords="offset points", xytext=(6, 6), fontsize=10)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("y north [m]")
    ax.set_title(title, loc="left")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.tight_layout()
    return fig


def write_plot(fig, path, source: str) -> Path:
    """Stamp the source and write the figure to ``path`` in its extension's format (PNG without one),
    atomically (:func:`pdr_lib.plots.style.write_figure`: nothing half-written on error); ``--plot`` of
    ``pdr steps``, ``pdr track`` and ``pdr evaluate``."""
    import matplotlib.pyplot as plt

    stamp_source(fig, source)
    try:
        return write_figure(fig, path)
    finally:
        plt.close(fig)
