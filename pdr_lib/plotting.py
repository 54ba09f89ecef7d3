"""Figure style and the plotting helpers the notebooks share, so a notebook shows only the idea.

Figures are byte-stable on the same library versions: Agg backend, fixed size and DPI, and PNG
metadata without timestamps. Every figure says where its data came from (``source`` argument:
"real: <recording>" or "simulated: <what>"), as the deviations record promises.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from .paths import FIGURES, REPO, figure_path, table_path  # noqa: E402

STYLE = {
    "figure.figsize": (8.0, 3.6),
    "figure.dpi": 100,
    "savefig.dpi": 100,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "font.size": 9,
    "legend.fontsize": 8,
    "legend.frameon": False,
    "svg.hashsalt": "pdr",
}
#: PNG metadata: the software line only (no dates), so the bytes depend on the content alone.
PNG_METADATA = {"Software": f"matplotlib {matplotlib.__version__}"}


def use_style() -> None:
    plt.rcParams.update(STYLE)


def figure(nrows=1, ncols=1, **kwargs):
    use_style()
    return plt.subplots(nrows, ncols, **kwargs)


def save_figure(fig, number: str, source: str):
    """Stamp the data source under the figure and write figures/fig-<number>.png; returns the path."""
    # Below the axes, outside them: bbox_inches="tight" grows the canvas to include it.
    fig.text(0.99, -0.01, source, ha="right", va="top", fontsize=7, color="0.35")
    path = figure_path(number)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, metadata=PNG_METADATA, bbox_inches="tight", pad_inches=0.1)
    return _shown(path)


def save_table(table: pd.DataFrame, number: str, float_format: str = "%.3f"):
    """Write figures/table-<number>.csv with a fixed float format; returns the path."""
    path = table_path(number)
    FIGURES.mkdir(parents=True, exist_ok=True)
    table.to_csv(path, index=False, float_format=float_format, lineterminator="\n")
    return _shown(path)


def _shown(path):
    """The path relative to the repository, so a notebook's output is the same on every machine."""
    try:
        return path.relative_to(REPO)
    except ValueError:
        return path


def mark_times(ax, times, color="C3", label=None, **kwargs):
    """Vertical lines at ``times`` (e.g. reference steps); one legend entry."""
    for i, t in enumerate(np.asarray(times)):
        ax.axvline(t, color=color, lw=0.8, alpha=0.7, label=label if i == 0 else None, **kwargs)


def show_placements(panels, seconds=3.0):
    """One row per (title, recording, signal, start_s): ``seconds`` of signal with reference steps."""
    fig, axes = figure(len(panels), 1, figsize=(8.0, 1.9 * len(panels)), sharex=False)
    for ax, (title, recording, signal, start) in zip(np.atleast_1d(axes), panels):
        t = recording.t
        window = (t >= start) & (t < start + seconds)
        ax.plot(t[window] - start, np.asarray(signal)[window], lw=1.0, color="C0")
        steps = np.asarray(recording.truth.get("step_times", []))
        mark_times(ax, steps[(steps >= start) & (steps < start + seconds)] - start, label="reference step")
        ax.set_title(title, loc="left")
        ax.set_ylabel("m/s²")
        ax.legend(loc="upper right")
    np.atleast_1d(axes)[-1].set_xlabel("time from the window's start [s]")
    fig.tight_layout()
    return fig
