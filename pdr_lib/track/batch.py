"""Tracking a whole recording: :func:`track` (the batch form of :class:`pdr_lib.track.tracker.Tracker`),
the tracker set up for a recording (:func:`make_tracker`) and Weinberg's K from a walk of known
length (:func:`calibrate_K`).

:func:`track` feeds the streaming tracker in chunks of :data:`BATCH_CHUNK` samples and gives the
steps of one update, bit for bit; from :data:`PREPARE_AHEAD_SAMPLES` samples it prepares the chunks
(headings, the detector's input and preparation) on a second thread (D-6.19).

Units: s, Hz, m/s², m, degrees (headings, cw from north); map x east, y north.
"""

from __future__ import annotations

import itertools
import queue as queue_module
from collections.abc import Iterator, Mapping

import numpy as np

from pdr_lib.heading.sources import BATCH_ONLY, HeadingSource, source_for
from pdr_lib.io.recording import Recording, ensure_uniform
from pdr_lib.length.models import StepLengthModel, Weinberg, fit_weinberg_K
from pdr_lib.steps.base import StepDetector
from pdr_lib.track.events import TrackResult, steps_frame
from pdr_lib.track.params import TrackerParams
from pdr_lib.track.tracker import FixedHeading, Prepared, Tracker

#: Samples per update in the batch form :func:`track`.
BATCH_CHUNK = 65_536
#: From this many samples :func:`track` prepares the chunks (headings, smoothing, extrema) on a
#: second thread, at most :data:`PREPARE_AHEAD_CHUNKS` ahead of the step rules.
PREPARE_AHEAD_SAMPLES = 262_144
PREPARE_AHEAD_CHUNKS = 2


def columns_of(recording: Recording) -> dict[str, np.ndarray]:
    return {name: recording.samples[name].to_numpy() for name in recording.samples.columns}


def has_heading(recording: Recording) -> bool:
    """Whether the recording has a heading source (a compass column or a magnetometer)."""
    return recording.has("heading") or all(recording.has(c) for c in ("mx", "my", "mz"))


def make_tracker(recording: Recording, params: TrackerParams | None = None,
                 heading_source: HeadingSource | None = None, declination_deg: float | None = None,
                 heading: str = "auto", detector: StepDetector | None = None,
                 model: StepLengthModel | None = None, **heading_options) -> Tracker:
    """A tracker set up for a recording's rate, with the heading source ``heading`` for its columns.

    ``auto`` (the default) is ``pdr track``'s choice, the one rule of
    :func:`pdr_lib.heading.setup.setup_heading` (evidence, calibration test, declination from the
    sidecar's place or ``declination_deg``); ``compass`` falls back to the magnetometer when there is
    no compass column (the thesis's system); the other names are :func:`pdr_lib.heading.sources.source_for`'s
    (which takes ``heading_options``). ``heading="none"`` tracks without a heading
    (:class:`pdr_lib.track.tracker.FixedHeading` along the sidecar's start heading, else north): the
    distance and step count hold, the direction does not.
    """
    params = (params or TrackerParams()).with_rate(recording.rate_hz)
    if heading_source is None and heading == "auto" and not heading_options and recording.has("t"):
        from pdr_lib.heading.setup import setup_heading  # it imports this module's neighbours, not this one

        if has_heading(recording):  # as pdr track: else along one direction (heading "none")
            setup = setup_heading(recording, declination_deg=declination_deg)
            return Tracker(params, setup.source(recording), detector, model)
        heading = "none"
    if declination_deg is None:
        declination_deg = float(recording.meta.get("declination_deg", 0.0))
    if heading_source is None and heading == "none":
        heading_source = FixedHeading(float((recording.meta.get("start") or {}).get("heading_deg", 0.0)))
    if heading_source is None:
        columns = recording.samples.columns
        if heading == "compass" and "heading" not in columns:
            heading = "magnetometer"
        if heading in BATCH_ONLY:  # fitted on the whole recording, then replayed chunk by chunk
            heading_options = {**heading_options, "samples": columns_of(ensure_uniform(recording))}
        heading_source = source_for(columns, params.rate_hz, declination_deg, prefer=heading,
                                    **heading_options)
    return Tracker(params, heading_source, detector, model)


def track(recording: Recording, params: TrackerParams | None = None,
          heading_source: HeadingSource | None = None, declination_deg: float | None = None,
          heading: str = "auto", detector: StepDetector | None = None,
          model: StepLengthModel | None = None, **heading_options) -> TrackResult:
    """Batch tracking of a whole recording (made uniform first if its sampling is irregular)."""
    recording = ensure_uniform(recording)
    tracker = make_tracker(recording, params, heading_source, declination_deg, heading, detector, model,
                           **heading_options)
    # Fed in chunks (bit-identical to one update, see the streaming tests), each chunk's events made
    # a frame at once: temporaries and event objects stay the size of a chunk, not of a day.
    chunks = iter_chunks(columns_of(recording), itertools.repeat(BATCH_CHUNK))
    if len(recording.samples) >= PREPARE_AHEAD_SAMPLES:  # a long walk: prepare on a second thread
        parts = [*map(tracker.consume, _prepared_ahead(tracker, chunks)), tracker.flush_columns()]
    else:
        parts = [*map(tracker.update_columns, chunks), tracker.flush_columns()]
    steps = steps_frame(parts)
    start = (tracker.params.start_x, tracker.params.start_y)
    return TrackResult(steps, float(recording.t[0]), start)


def iter_chunks(columns: Mapping[str, np.ndarray], sizes) -> Iterator[dict[str, np.ndarray]]:
    """Split column arrays into consecutive chunks of the given sizes (the last takes the rest)."""
    n = len(next(iter(columns.values())))
    start = 0
    for size in sizes:
        if start >= n:
            return
        yield {k: v[start:start + int(size)] for k, v in columns.items()}
        start += int(size)
    if start < n:
        yield {k: v[start:] for k, v in columns.items()}


def _prepared_ahead(tracker: Tracker, chunks) -> Iterator[Prepared]:
    """``tracker.prepare`` of each chunk, computed on a worker thread at most
    :data:`PREPARE_AHEAD_CHUNKS` ahead of the caller; an error there is raised here, in order."""
    import threading

    results: queue_module.Queue = queue_module.Queue(maxsize=PREPARE_AHEAD_CHUNKS)
    stop = threading.Event()
    done = object()

    def put(item) -> bool:
        while not stop.is_set():
            try:
                results.put(item, timeout=0.1)
                return True
            except queue_module.Full:
                continue
        return False

    def work() -> None:
        try:
            for chunk in chunks:
                prepared = tracker.prepare(chunk)
                if prepared is not None and not put(prepared):
                    return
            put(done)
        except BaseException as error:  # raised in the caller's thread
            put(error)

    worker = threading.Thread(target=work, name="tracker-prepare", daemon=True)
    worker.start()
    try:
        while True:
            item = results.get()
            if item is done:
                return
            if isinstance(item, BaseException):
                raise item
            yield item
    finally:
        stop.set()
        worker.join()


def calibrate_K(recording: Recording, distance_m: float, params: TrackerParams | None = None,
                **track_options) -> float:
    """Weinberg's K (in ``params.K_units``) that makes a known walk come out ``distance_m`` long.

    The per-user calibration of ch. 5.2/5.4: walk a measured distance, count and size the steps,
    scale K. Steps do not depend on K: one run gives each step's ΔA and turn, and
    :func:`pdr_lib.length.models.fit_weinberg_K` (the one K fit) scales K on them, shortening each
    step by its turn as the tracker does when ``params.turn_half_deg`` is set. ``track_options`` are
    :func:`track`'s (heading source, detector); a ``model`` other than Weinberg is refused.
    """
    params = params or TrackerParams()
    model = track_options.get("model")
    if model is not None and not isinstance(model, Weinberg):
        raise ValueError(f"calibrate_K fits Weinberg's K; the {model.name!r} model is fitted by "
                         "pdr_lib.track.step_config")
    steps = track(recording, params, **track_options).steps
    if len(steps) == 0:
        raise ValueError("no steps detected: cannot calibrate K on this walk")
    units = model.units if model is not None else params.K_units
    turn = steps["turn_deg"].to_numpy() if params.turn_half_deg is not None else None
    return fit_weinberg_K(steps["vertical_range"].to_numpy(), distance_m, units, turn, params.turn_half_deg)
