"""The live view (the role of the thesis's GUI, Fig 6.3.5): the track, its step marks and the
current heading, drawn as they grow — from live devices or from a replayed recording.

:class:`LiveTrack` is the model: the streaming tracker (:class:`pdr_lib.track.tracker.Tracker`) fed chunk
by chunk, plus what a view needs — the steps so far, the latest time and the current heading (the
same heading source the tracker uses, a second instance, so the arrow also turns while standing).
The views draw it:

* :class:`LiveFigure` — a matplotlib figure; in JupyterLab :func:`show_in_notebook` redraws it in
  place (a PNG per frame, so it works headless and under nbval); with a screen,
  :class:`WindowView` shows it in a window;
* :class:`TerminalView` — one line per step, for a terminal without a screen (SSH, CI);
* :class:`PngView` — the figure written to a PNG file every few seconds, atomically, so any image
  viewer (or a browser that reloads) can watch it.

``pdr live`` picks the window when a display and an interactive matplotlib backend are
available, and the terminal (plus ``--png``) otherwise. Units: m, map x east, y north; heading in
degrees clockwise from north (true, declination added); time in s.
"""

from __future__ import annotations

import io
import os
import sys
import time
from collections.abc import Iterable, Iterator

import numpy as np
from matplotlib.figure import Figure

from pdr_lib.heading.sources import source_for
from pdr_lib.io.recording import Recording
from pdr_lib.plots.style import PNG_METADATA, WIDTH, figure, use_style, write_figure
from pdr_lib.track.batch import columns_of, iter_chunks
from pdr_lib.track.events import StepEvent
from pdr_lib.track.params import TrackerParams
from pdr_lib.track.tracker import Tracker


class LiveTrack:
    """The tracker and its latest state; ``feed(chunk)`` returns the steps completed in it."""

    def __init__(self, columns, rate_hz: float, declination_deg: float = 0.0, start=(0.0, 0.0),
                 params: TrackerParams | None = None, heading: str = "compass", detector=None, model=None):
        """``params``, ``detector``, ``model``: as :class:`pdr_lib.track.tracker.Tracker` takes them (the
        defaults: the chapter-6 step rules and Weinberg with the thesis's K = 0.95)."""
        params = params or TrackerParams()
        params = TrackerParams(**{**params.__dict__, "rate_hz": float(rate_hz),
                                  "start_x": float(start[0]), "start_y": float(start[1])})
        self.start = (float(start[0]), float(start[1]))
        self.tracker = Tracker(params, source_for(columns, rate_hz, declination_deg, prefer=heading),
                               detector, model)
        self._heading = source_for(columns, rate_hz, declination_deg, prefer=heading)
        self.steps: list[StepEvent] = []
        self.t = None
        self.t0 = None
        self.heading_deg = None
        self.samples = 0

    @classmethod
    def for_recording(cls, recording: Recording, **options) -> LiveTrack:
        """Set up as ``pdr track`` would: the recording's rate, and its sidecar's start and declination."""
        start = recording.meta.get("start") or {}
        options.setdefault("start", (float(start.get("x", 0.0)), float(start.get("y", 0.0))))
        options.setdefault("declination_deg", float(recording.meta.get("declination_deg", 0.0)))
        return cls(recording.samples.columns, recording.rate_hz, **options)

    def feed(self, chunk) -> list[StepEvent]:
        n = len(chunk["t"])
        if n == 0:
            return []
        events = self.tracker.update(chunk)
        self.heading_deg = float(np.asarray(self._heading.update(chunk))[-1])
        self.t = float(chunk["t"][-1])
        self.t0 = float(chunk["t"][0]) if self.t0 is None else self.t0
        self.samples += n
        self.steps += events
        return events

    def finish(self) -> list[StepEvent]:
        events = self.tracker.flush()
        self.steps += events
        return events

    @property
    def track(self) -> np.ndarray:
        """(n_steps + 1, 2): x, y [m] of the start and after each step."""
        points = [self.start] + [(e.x, e.y) for e in self.steps]
        return np.array(points, dtype=float)

    @property
    def position(self) -> tuple[float, float]:
        return (self.steps[-1].x, self.steps[-1].y) if self.steps else self.start

    @property
    def distance_m(self) -> float:
        return float(sum(e.length_m for e in self.steps))

    def status(self) -> str:
        x, y = self.position
        elapsed = 0.0 if self.t is None else self.t - self.t0
        heading = "—" if self.heading_deg is None else f"{self.heading_deg:5.1f}°"
        return (f"t {elapsed:6.1f} s   steps {len(self.steps):4d}   {self.distance_m:6.1f} m   "
                f"at ({x:6.1f}, {y:6.1f}) m   heading {heading}")


def chunk_of(columns, rows) -> dict[str, np.ndarray]:
    """Rows (tuples in ``columns`` order, as the recorder makes them) → a tracker chunk."""
    values = np.asarray(rows, dtype=float).reshape(len(rows), len(columns))
    return {name: values[:, i] for i, name in enumerate(columns)}


def replay_chunks(recording: Recording, chunk_s: float = 0.25, speed: float | None = None) -> Iterator[dict]:
    """The recording in chunks of ``chunk_s`` seconds; with ``speed``, each one when it is due."""
    size = max(1, int(round(chunk_s * recording.rate_hz)))
    t = recording.t
    began = time.monotonic()
    for chunk in iter_chunks(columns_of(recording), iter(lambda: size, None)):
        if speed is not None:
            due = began + (float(chunk["t"][-1]) - float(t[0])) / speed
            time.sleep(max(0.0, due - time.monotonic()))
        yield chunk


class LiveFigure:
    """The track (line), step marks (dots), current position and heading (arrow), and a status line."""

    def __init__(self, live: LiveTrack, title: str = "live track", truth_xy=None, extent=None,
                 window: bool = False):
        self.live = live
        if window:  # a pyplot figure, for a window
            self.fig, self.ax = figure(figsize=(WIDTH, 6.4))
        else:  # not pyplot's: nothing shows it behind our back (a notebook's inline backend would)
            use_style()
            self.fig = Figure(figsize=(WIDTH, 6.4))
            self.ax = self.fig.subplots()
        self.fig.subplots_adjust(left=0.09, right=0.78, top=0.88, bottom=0.09)
        ax = self.ax
        if truth_xy is not None:
            ax.plot(truth_xy[0], truth_xy[1], color="0.75", lw=1.2, label="true path")
        (self._line,) = ax.plot([], [], color="C0", lw=1.2, label="track")
        (self._marks,) = ax.plot([], [], "o", color="C0", ms=2.5, label="steps")
        (self._here,) = ax.plot([], [], "o", color="C3", ms=6, label="now")
        self._arrow = None
        ax.plot(*live.start, "ks", ms=5, mfc="none", label="start")
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x east [m]")
        ax.set_ylabel("y north [m]")
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0))
        ax.set_title(title, loc="left", pad=36)
        # 10 pt on two lines: on one the status runs past the figure's right edge at that size.
        self._status = ax.text(0.0, 1.015, "", transform=ax.transAxes, fontsize=10, family="monospace",
                               va="bottom")
        self._extent = extent
        self._truth = None if truth_xy is None else np.column_stack([np.asarray(v, float) for v in truth_xy])

    def draw(self):
        live, ax = self.live, self.ax
        track = live.track
        self._line.set_data(track[:, 0], track[:, 1])
        self._marks.set_data(track[1:, 0], track[1:, 1])
        x, y = live.position
        self._here.set_data([x], [y])
        if self._arrow is not None:
            self._arrow.remove()
            self._arrow = None
        if live.heading_deg is not None:
            h = np.deg2rad(live.heading_deg)
            self._arrow = ax.annotate("", xy=(x + 2.5 * np.sin(h), y + 2.5 * np.cos(h)), xytext=(x, y),
                                      arrowprops={"arrowstyle": "-|>", "color": "C3", "lw": 1.5})
        self._status.set_text(live.status().replace("   at (", "\nat (", 1))
        if self._extent is not None:
            ax.set_xlim(*self._extent[:2])
            ax.set_ylim(*self._extent[2:])
        else:
            shown = track if self._truth is None else np.vstack((track, self._truth))
            low, high = shown.min(axis=0) - 3.0, shown.max(axis=0) + 3.0  # the arrow's length of margin
            ax.set_xlim(low[0], high[0])
            ax.set_ylim(low[1], high[1])
        return self.fig

    def png(self) -> bytes:
        """The current frame as PNG bytes (the same bytes for the same state)."""
        buffer = io.BytesIO()
        self.draw().savefig(buffer, format="png", metadata=PNG_METADATA)
        return buffer.getvalue()


def run(live: LiveTrack, chunks: Iterable[dict], views=(), every_s: float = 1.0) -> LiveTrack:
    """Feed ``chunks`` to ``live``; each view's ``step(event)`` per step and ``frame()`` every
    ``every_s`` seconds of *data* time (so a replay gives the same frames however fast it runs)."""
    next_frame = None
    for chunk in chunks:
        for event in live.feed(chunk):
            for view in views:
                view.step(event)
        if next_frame is None:
            next_frame = live.t0 + every_s
        if live.t is not None and live.t >= next_frame:
            next_frame += every_s * max(1, np.floor((live.t - next_frame) / every_s) + 1)
            for view in views:
                view.frame()
    for event in live.finish():
        for view in views:
            view.step(event)
    for view in views:
        view.frame()
        view.close()
    return live


class View:
    """What :func:`run` calls: ``step(event)`` per step, ``frame()`` now and then, ``close()`` at the end."""

    def step(self, event: StepEvent) -> None:
        pass

    def frame(self) -> None:
        pass

    def close(self) -> None:
        pass


class TerminalView(View):
    """One line per step, and the status at the end: a live view for a terminal without a screen."""

    def __init__(self, live: LiveTrack, stream=None):
        self.live, self.stream = live, stream or sys.stdout

    def step(self, event: StepEvent) -> None:
        self.stream.write(f"step {len(self.live.steps):4d}  t {event.t - self.live.t0:7.2f} s  "
                          f"L {event.length_m:4.2f} m  heading {event.heading_deg:5.1f}°  "
                          f"at ({event.x:6.1f}, {event.y:6.1f}) m\n")
        self.stream.flush()

    def close(self) -> None:
        self.stream.write(self.live.status().strip() + "\n")
        self.stream.flush()


class PngView(View):
    """The figure written to ``path`` at every frame, atomically (a viewer never sees half a file), in
    the format of its extension (PNG, or any other :func:`pdr_lib.plots.style.figure_format` accepts)."""

    def __init__(self, figure_: LiveFigure, path):
        self.figure, self.path = figure_, path

    def frame(self) -> None:
        write_figure(self.figure.draw(), self.path, tight=False)  # as png(): the whole canvas


class NotebookView(View):
    """The figure in a notebook cell, redrawn in place at every frame (PNG, works headless).

    ``keep_last=False`` replaces the last frame by a line of text when the run ends — for a cell
    that then shows (and saves) the figure itself, so it does not appear twice."""

    def __init__(self, figure_: LiveFigure, keep_last: bool = True):
        from IPython.display import Image, Markdown, display

        self.figure, self._image, self._text = figure_, Image, Markdown
        self.frames, self.keep_last = 0, keep_last
        self._handle = display(Image(data=figure_.png()), display_id=True)

    def frame(self) -> None:
        self.frames += 1
        self._handle.update(self._image(data=self.figure.png()))

    def close(self) -> None:
        if not self.keep_last:
            self._handle.update(self._text(f"*live view: {self.frames} frames drawn here; the last one "
                                           "is the figure below*"))


def show_in_notebook(live: LiveTrack, chunks, every_s: float = 10.0, keep_last: bool = True,
                     **figure_options) -> LiveFigure:
    """Run the live view in a notebook cell; returns the figure (its last frame), with ``frames``."""
    view = NotebookView(LiveFigure(live, **figure_options), keep_last)
    run(live, chunks, (view,), every_s)
    view.figure.frames = view.frames
    return view.figure


INTERACTIVE_BACKENDS = ("QtAgg", "TkAgg", "GTK4Agg", "GTK3Agg", "MacOSX", "WXAgg")


def display_available() -> bool:
    """A screen to draw on: Windows, macOS, or an X11 / Wayland display."""
    return sys.platform in ("win32", "darwin") or bool(os.environ.get("DISPLAY") or
                                                        os.environ.get("WAYLAND_DISPLAY"))


def interactive_backend() -> str | None:
    """The first interactive matplotlib backend that loads here, or None."""
    if not display_available():
        return None
    import matplotlib.pyplot as plt

    for backend in INTERACTIVE_BACKENDS:
        try:
            plt.switch_backend(backend)
            return backend
        except (ImportError, RuntimeError, ValueError):
            continue
    return None


class WindowView(View):
    """The figure in a window, refreshed at every frame (needs :func:`interactive_backend`)."""

    def __init__(self, figure_: LiveFigure):
        import matplotlib.pyplot as plt

        self.figure, self._plt = figure_, plt
        figure_.fig.show()

    def frame(self) -> None:
        self.figure.draw()
        self.figure.fig.canvas.draw_idle()
        self._plt.pause(0.001)

    def close(self) -> None:
        self.frame()
        self._plt.show()  # keep the window until the user closes it
