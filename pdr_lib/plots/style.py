"""Figure style and the plotting helpers the notebooks share, so a notebook shows only the idea.

Figures are byte-stable on the same library versions: fixed size and DPI, and PNG metadata without
timestamps. Every figure says where its data came from (``source`` argument: "real: <recording>" or
"simulated: <what>"), as the deviations record promises.

Showing and writing are separate. ``save_figure`` always shows the figure inline when it runs in a
notebook (the PNG bytes shown are the bytes a file would get, so executed notebooks stay byte-stable
too), and writes ``figures/fig-<number>.png`` only when writing is switched on: by the environment
variable ``PDR_WRITE_FIGURES=1`` (``make figures`` sets it) or by ``write_figures(True)``. So a
student re-running a notebook with other parameters never overwrites the tracked figures.
Outside a notebook (scripts, the command line) the Agg backend is used, so no display is needed.
"""

from __future__ import annotations

import io
import os
import sys

import matplotlib


def _in_notebook() -> bool:
    """True inside a Jupyter kernel (where figures are shown inline)."""
    ipython = sys.modules.get("IPython")
    shell = ipython.get_ipython() if ipython is not None else None
    return shell is not None and getattr(shell, "kernel", None) is not None


if not _in_notebook():
    # Scripts and the command line draw off screen; a notebook keeps its own (inline) backend.
    matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from pdr_lib.paths import FIGURES, figure_path, table_path  # noqa: E402

#: Environment variable that switches writing into figures/ on (``make figures`` sets it to 1).
WRITE_ENV = "PDR_WRITE_FIGURES"
_write_override: bool | None = None

#: The widest figure [in]: at 100 dpi, with the tight bounding box's 0.1 in pad on each side, 800 px, so a
#: notebook (about 800 px wide) shows it at its own size and text set in 10 pt stays 10 pt on screen.
WIDTH = 7.8
STYLE = {
    "figure.figsize": (WIDTH, 3.6),
    "figure.dpi": 100,
    "savefig.dpi": 100,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "font.size": 10,
    "axes.titlesize": 11,
    "figure.titlesize": 11,
    "legend.fontsize": 10,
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


def write_figures(on: bool | None = True) -> None:
    """Switch writing into figures/ on or off for this process (``None``: back to the environment)."""
    global _write_override
    _write_override = on


def writing_figures() -> bool:
    """Whether ``save_figure``/``save_table`` write files: ``write_figures`` or ``PDR_WRITE_FIGURES=1``."""
    if _write_override is not None:
        return _write_override
    return os.environ.get(WRITE_ENV, "") not in ("", "0")


#: Metadata per format that keeps the bytes free of dates (the formats not named take none).
FORMAT_METADATA = {"png": PNG_METADATA, "svg": {"Date": None}, "svgz": {"Date": None},
                   "pdf": {"CreationDate": None}}
#: Formats matplotlib writes through Pillow, and the Pillow feature each needs (None: always built in).
PILLOW_FORMATS = {"jpg": "jpg", "jpeg": "jpg", "webp": "webp", "avif": "avif", "gif": None, "tif": None,
                  "tiff": None}


def figure_format(path) -> str:
    """The format a figure file at ``path`` is written in: its extension (``png`` without one, as
    matplotlib's default); ValueError, naming the formats this installation writes, for one it
    cannot (``.txt``, ``.json``, ``.jpg`` without Pillow, ``.pgf`` without LaTeX)."""
    from matplotlib.backend_bases import FigureCanvasBase

    suffix = os.path.splitext(str(path))[1].lower().lstrip(".")
    fmt = suffix or "png"
    writable = sorted(f for f in FigureCanvasBase.get_supported_filetypes() if _can_write(f))
    if fmt not in writable:
        why = "" if fmt in FigureCanvasBase.get_supported_filetypes() else "; matplotlib has no such format"
        raise ValueError(f"cannot draw a .{fmt} figure here{why} (it writes "
                         f"{', '.join('.' + f for f in writable)})")
    return fmt


def _can_write(fmt: str) -> bool:
    """Whether this installation has what matplotlib needs for ``fmt`` (Pillow, a LaTeX for pgf)."""
    if fmt in PILLOW_FORMATS:
        try:
            from PIL import features
        except ImportError:
            return False
        feature = PILLOW_FORMATS[fmt]
        return feature is None or bool(features.check(feature))
    if fmt == "pgf":
        import shutil

        return shutil.which(plt.rcParams["pgf.texsystem"]) is not None
    return True


def figure_bytes(fig, fmt: str = "png", tight: bool = True) -> bytes:
    """The figure in ``fmt`` (:func:`figure_format`), with the format's date-free metadata and, with
    ``tight``, the tight bounding box the command line's and notebooks' figures use."""
    buffer = io.BytesIO()
    options = {"bbox_inches": "tight", "pad_inches": 0.1} if tight else {}
    fig.savefig(buffer, format=fmt, metadata=FORMAT_METADATA.get(fmt), **options)
    return buffer.getvalue()


def png_bytes(fig) -> bytes:
    """The figure as PNG bytes, with the project's fixed metadata and tight bounding box."""
    return figure_bytes(fig, "png")


def write_figure(fig, path, tight: bool = True):
    """The one writer of figure files the command line names (``--plot``, ``--png``): drawn in the
    format of ``path``'s extension, then written atomically (:func:`pdr_lib.io.files.atomic_write`), so
    a full disk or a failed draw leaves the old file or none, never a part of one."""
    from pathlib import Path

    from pdr_lib.io.files import atomic_write

    data = figure_bytes(fig, figure_format(path), tight)  # drawn whole before the file is touched
    path = Path(path)
    with atomic_write(path, mode="wb", encoding=None) as handle:
        handle.write(data)
    return path


def stamp_source(fig, source: str) -> None:
    """Write the data source ("real: …" / "simulated: …") under the figure."""
    # Below the axes, outside them: bbox_inches="tight" grows the canvas to include it. A source longer
    # than the figure is wide (about 11 characters an inch at 10 pt) is broken into lines, at "; " first,
    # so the stamp never widens the figure (which would shrink all its text on screen).
    import textwrap

    width = max(20, int(fig.get_figwidth() * 11))
    lines = []
    for part in source.split("; ") if len(source) > width else [source]:
        lines += textwrap.wrap(part, width) or [""]
    fig.text(0.99, -0.01, "\n".join(lines), ha="right", va="top", fontsize=10, color="0.35")


def show(fig) -> None:
    """Show the figure inline in a notebook (no file written) and release it from pyplot."""
    _display_png(png_bytes(fig))
    plt.close(fig)


def save_figure(fig, number: str, source: str) -> None:
    """Stamp the source, show the figure inline, and write figures/fig-<number>.png if writing is on."""
    stamp_source(fig, source)
    png = png_bytes(fig)
    if writing_figures():
        # Same bytes as shown: the file and the notebook's image cannot disagree.
        _write_figure_file(number, png)
    _display_png(png)
    # Closed, so the inline backend does not draw it a second time at the end of the cell.
    plt.close(fig)


def _write_figure_file(number: str, png: bytes) -> None:
    """figures/fig-<number>.png, written atomically (an interrupted ``make figures`` leaves no half file)."""
    from pdr_lib.io.files import atomic_write

    path = figure_path(number)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path, mode="wb", encoding=None) as handle:
        handle.write(png)


def save_table(table: pd.DataFrame, number: str, float_format: str = "%.3f") -> None:
    """Write figures/table-<number>.csv with a fixed float format, if writing is on."""
    if not writing_figures():
        return
    path = table_path(number)
    FIGURES.mkdir(parents=True, exist_ok=True)
    table.to_csv(path, index=False, float_format=float_format, lineterminator="\n")


def _display_png(png: bytes, display_id: bool = False):
    """Show PNG bytes inline in a notebook; with ``display_id``, return the handle that updates them."""
    if _in_notebook():
        from IPython.display import Image, display

        return display(Image(data=png, format="png"), display_id=display_id or None)
    return None


def slider(draw, values, value, description: str, number: str | None = None, source: str | None = None):
    """Draw ``draw(value)`` now; in a running notebook, a slider under it redraws it for each of ``values``.

    ``draw(v)`` returns a new matplotlib figure for the knob's value ``v``. The figure at ``value``
    (the notebook's default) is the one an executed notebook keeps and, with ``number``, the one
    ``save_figure`` writes; moving the slider replaces the picture in place and never writes a file.
    The slider exists only where ipywidgets and a live kernel are, and ``notebook_tools strip``
    drops its output, so committed notebooks and ``make figures`` stay byte-stable. Returns the
    slider (``None`` outside a notebook).
    """
    values = list(values)
    if value not in values:
        raise ValueError(f"slider {description!r}: the default {value!r} is not among its values {values}")

    def render(v) -> bytes:
        fig = draw(v)
        if source is not None:
            stamp_source(fig, source)
        png = png_bytes(fig)
        plt.close(fig)
        return png

    png = render(value)
    if number is not None and writing_figures():
        _write_figure_file(number, png)
    handle = _display_png(png, display_id=True)
    if handle is None:
        return None
    try:
        import ipywidgets
        from IPython.display import Image, display
    except ImportError:  # the static figure is still shown: only the knob is missing
        return None
    knob = ipywidgets.SelectionSlider(options=values, value=value, description=description,
                                      continuous_update=False, style={"description_width": "initial"},
                                      layout=ipywidgets.Layout(width="60%"))

    def redraw(change) -> None:
        handle.update(Image(data=render(change["new"]), format="png"))

    knob.observe(redraw, names="value")
    display(knob)
    return knob


def mark_times(ax, times, color="C3", label=None, **kwargs):
    """Vertical lines at ``times`` (e.g. reference steps); one legend entry."""
    for i, t in enumerate(np.asarray(times)):
        ax.axvline(t, color=color, lw=0.8, alpha=0.7, label=label if i == 0 else None, **kwargs)


def show_placements(panels, seconds=3.0):
    """One row per (title, recording, signal, start_s): ``seconds`` of signal with reference steps."""
    fig, axes = figure(len(panels), 1, figsize=(WIDTH, 1.9 * len(panels)), sharex=False)
    for ax, (title, recording, signal, start) in zip(np.atleast_1d(axes), panels):
        t = recording.t
        window = (t >= start) & (t < start + seconds)
        ax.plot(t[window] - start, np.asarray(signal)[window], lw=1.0, color="C0")
        steps = np.asarray(recording.truth.get("step_times", []))
        mark_times(ax, steps[(steps >= start) & (steps < start + seconds)] - start, label="reference step")
        ax.set_title(title, loc="left")
        ax.set_ylabel("m/s²")
        ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0))  # above the axes: hides no trace
    np.atleast_1d(axes)[-1].set_xlabel("time from the window's start [s]")
    fig.tight_layout()
    return fig
