"""The recording format: one CSV of samples plus an optional JSON sidecar of metadata and truth.

CSV, header row, one row per sample (units in :mod:`pdr_lib.conventions`):

=========================  ========  ====================================================
column                     unit      meaning
=========================  ========  ====================================================
``t``                      s         sample time, strictly increasing
``ax, ay, az``             m/s²      specific force, body frame x forward, y left, z up
``gx, gy, gz`` (optional)  rad/s     angular rate, same frame
``mx, my, mz`` (optional)  µT        magnetic field, same frame
``heading`` (optional)     deg       compass output, clockwise from magnetic north
``pitch, roll`` (optional) deg       compass tilt output
=========================  ========  ====================================================

Other numeric columns are kept (e.g. a counter's cumulative steps) and reported by ``pdr info``.

Sidecar ``<name>.json`` (optional): free metadata (``source``, ``licence``, ``placement``,
``device``, ``rate_hz``, ``axis_mapping``, ``declination_deg`` …) and ground truth under ``truth``:
``step_times`` [s], ``step_lengths`` / ``stride_lengths`` [m], ``distance_m``, ``checkpoints``
(list of ``{"t", "x", "y"}``, x east, y north, m).

Reading validates and explains. Every problem raises :class:`RecordingError` naming the file, the
line (1 = header) and the column. Two repairs exist and are never silent — each is counted in
``Recording.repairs`` and printed by the command line:

* ``repair=True`` drops rows holding NaN/empty cells and rows whose time repeats the previous one;
* :func:`resample_uniform` puts an irregularly sampled recording (phones) on a uniform grid.
Time going backwards and acceleration apparently in g are always errors: no repair is safe.

Beyond the format, :mod:`pdr_lib.io.validate` checks the sidecar's schema, that ``t`` is in seconds
at a plausible rate agreeing with ``rate_hz``, and each column's physical range; a unit that looks
wrong is refused with the fix named, never converted (``docs/input-validation.md``).

Where the parts are: this module holds the data model (:class:`Recording`, :func:`from_arrays`),
the entry points (:func:`read_recording`, :func:`write_recording`) and the resampling repair;
:mod:`pdr_lib.io.csv_parser` reads the cells (pandas' C parser, in chunks, into one float64 array;
only a file it refuses is re-read line by line, to name the line and column);
:mod:`pdr_lib.io.sidecar` reads and writes the JSON sidecar; :mod:`pdr_lib.io.format` holds the
column names and :class:`~pdr_lib.io.format.RecordingError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from pdr_lib.conventions import heading_from_east_north
from pdr_lib.io.csv_parser import read_samples
from pdr_lib.io.files import atomic_write
from pdr_lib.io.format import KNOWN_COLUMNS, RecordingError
from pdr_lib.io.sidecar import read_sidecar, sidecar_path, write_sidecar
from pdr_lib.io.validate import (
    ValidationError,
    check_columns,
    check_rate,
    check_resample_size,
    check_time_by_cadence,
    check_truth_times,
    measured_rate,
)

#: A rate is irregular when the sample intervals' relative spread (MAD/median) exceeds this.
IRREGULAR_JITTER = 0.05
#: An interval longer than this many median intervals counts as a gap.
GAP_FACTOR = 3.0
#: A regular recording is used as it is, sample i at t[0] + i / (mean rate): when some sample's own
#: time lies further than this from that, the index misplaces it (a rate change, a burst of dropped
#: samples) and the recording is resampled instead. 0.2 s is the step-scoring tolerance; how far the
#: shipped regular recordings drift: D-0.7.
MAX_INDEX_DRIFT_S = 0.2
#: An interval this far from the median (relative) is off the rate; a stretch where most intervals
#: of :data:`_STRETCH` in a row are off is where the rate changed or samples were dropped.
OFF_RATE = 0.25
_STRETCH = 20


@dataclass
class Recording:
    """Samples (a DataFrame whose first column is ``t``), metadata, and what reading repaired."""

    samples: pd.DataFrame
    meta: dict = field(default_factory=dict)
    path: Path | None = None
    repairs: list[str] = field(default_factory=list)
    _timing: tuple | None = field(default=None, init=False, repr=False, compare=False)

    @property
    def t(self) -> np.ndarray:
        return self.samples["t"].to_numpy()

    @property
    def acc(self) -> np.ndarray:
        """Specific force, shape (N, 3), m/s², body frame."""
        return self.samples[["ax", "ay", "az"]].to_numpy()

    @property
    def truth(self) -> dict:
        return self.meta.get("truth", {})

    @property
    def name(self) -> str:
        return self.path.stem if self.path is not None else self.meta.get("name", "recording")

    def has(self, *columns: str) -> bool:
        return all(c in self.samples.columns for c in columns)

    def column(self, name: str) -> np.ndarray:
        if name not in self.samples.columns:
            raise RecordingError(self.path, "this recording has no such column", column=name)
        return self.samples[name].to_numpy()

    @property
    def duration(self) -> float:
        t = self.t
        return float(t[-1] - t[0]) if len(t) > 1 else 0.0

    @property
    def rate_hz(self) -> float:
        """The sampling rate: the sidecar's nominal ``rate_hz`` if given; else, for a regular recording
        (used as it is, sample i standing for ``t[0] + i / rate``), the mean rate — samples per second
        over the whole recording, which keeps that true to within the jitter from start to end —
        and for an irregular one (resampled before use, :func:`ensure_uniform`) 1 / median interval.

        The two differ when the intervals are rounded: timestamps in whole milliseconds of a 50.5 Hz
        clock are 20 ms apart in the median and 19 ms now and then, so the median says 50 Hz and the
        samples' indices drift 1 % (0.6 s a minute) from their times (D-6.20)."""
        nominal = self.meta.get("rate_hz")
        if nominal:
            return float(nominal)
        timing = self.timing()
        if timing["regular"] and self.duration > 0:
            return measured_rate(self.duration / (len(self.samples) - 1))
        return timing["measured_rate_hz"]

    def timing(self) -> dict:
        """Interval statistics: median interval, jitter (MAD/median), gaps, regularity.

        Computed once per ``t`` column (``pdr track`` asks three times; what that saved: D-6.19): a
        new ``samples`` frame or a reassigned ``t`` column is measured afresh."""
        t = self.t
        key = (id(self.samples), t.__array_interface__["data"][0], t.shape, t.strides)
        if self._timing is None or self._timing[0] != key:
            self._timing = (key, _timing_of(t))
        timing = self._timing[1]
        return {**timing, "gaps": list(timing["gaps"])}


def _timing_of(t: np.ndarray) -> dict:
    dt = np.diff(t)
    median = float(np.median(dt))
    jitter = float(np.median(np.abs(dt - median)) / median)
    gap_index = np.flatnonzero(dt > GAP_FACTOR * median)
    drift = index_drift_s(t)
    spread_ok = jitter <= IRREGULAR_JITTER and len(gap_index) == 0
    return {
        "median_interval_s": median,
        "measured_rate_hz": measured_rate(median),
        "jitter": jitter,
        "drift_s": drift,
        # judged on the whole time axis: the intervals' spread (jitter), gaps, and where the samples
        # lie against their indices (a rate change or a burst keeps most intervals at the median)
        "regular": spread_ok and drift <= MAX_INDEX_DRIFT_S,
        "gaps": [(float(t[i]), float(dt[i])) for i in gap_index],
        # said only when it is why the recording counts as irregular (jitter and gaps are said anyway)
        "anomaly": off_rate_stretches(t, median) if spread_ok and drift > MAX_INDEX_DRIFT_S else None,
    }


def index_drift_s(t: np.ndarray, block: int = 1 << 20) -> float:
    """The largest |t[i] − (t[0] + i·mean interval)| [s]: how far the index misplaces a sample
    when the recording is used as uniformly sampled. In blocks: no day-sized temporaries."""
    n = len(t)
    if n < 3:
        return 0.0
    step = (float(t[-1]) - float(t[0])) / (n - 1)
    worst = 0.0
    for first in range(0, n, block):
        part = t[first:first + block] - (float(t[0]) + step * np.arange(first, min(first + block, n)))
        worst = max(worst, float(np.max(np.abs(part))))
    return worst


def off_rate_stretches(t: np.ndarray, median: float) -> str:
    """Where a recording's rate departs from its median interval, in words: a rate change (the two
    rates and the time), a burst of dropped samples (where and about how many), else the drift."""
    dt = np.diff(t)
    window = min(_STRETCH, len(dt))
    off = np.abs(dt - median) > OFF_RATE * median
    counts = np.concatenate(([0], np.cumsum(off, dtype=np.int64)))
    dense = (counts[window:] - counts[:-window]) * 2 > window  # window j covers intervals j … j+window−1
    edges = np.flatnonzero(np.diff(np.concatenate(([0], dense.astype(np.int8), [0]))))
    stretches = [(int(a), min(int(b) - 1 + window, len(dt))) for a, b in zip(edges[::2], edges[1::2])]
    if not stretches:
        return (f"sample times drift up to {index_drift_s(t):.2f} s from a uniform rate "
                f"({measured_rate(median):g} Hz by the median interval)")
    first, last = stretches[0]
    inside = np.flatnonzero(off[first:last])  # the stretch from its first to its last off interval
    first, last = first + int(inside[0]), first + int(inside[-1]) + 1
    local = float(np.median(dt[first:last]))
    more = f" (and {len(stretches) - 1} more such stretches)" if len(stretches) > 1 else ""
    if last >= len(dt) - 1 or first == 0:  # reaches an end of the file: the rate changed
        before, after, at = (median, local, t[first]) if first > 0 else (local, median, t[last])
        return (f"the rate changes from {measured_rate(before):g} Hz to {measured_rate(after):g} Hz "
                f"at t = {float(at):g} s (sample {first if first > 0 else last}){more}")
    missing = int(round((float(t[last]) - float(t[first])) / median)) - (last - first)
    what = f"about {missing} samples missing" if missing > 0 else f"{-missing} samples too many"
    return (f"a burst of off-rate samples at t = {float(t[first]):g}–{float(t[last]):g} s "
            f"(samples {first}–{last}): {what}{more}")


def truth_path_file(csv_path) -> Path:
    """``walk.csv`` → ``walk.truth.csv`` (the per-sample truth ``pdr simulate`` writes beside a walk)."""
    csv_path = Path(csv_path)
    return csv_path.with_name(csv_path.stem + ".truth.csv")


def read_recording(path, *, repair: bool = False) -> Recording:
    """Read and validate ``path`` (CSV) and its sidecar; see the module docstring for the rules."""
    path = _existing_file(path)
    meta = read_sidecar(sidecar_path(path))
    samples = read_samples(path, repair)
    recording = Recording(samples=samples.frame, meta=meta, path=path, repairs=samples.repairs)
    _check_units(recording, samples.lines)
    try:  # truth that does not fit the samples would be scored as if it did
        check_truth_times(meta, float(recording.t[0]), float(recording.t[-1]))
    except ValidationError as error:
        raise RecordingError(sidecar_path(path), str(error), column=error.field) from None
    return recording


def _existing_file(path) -> Path:
    """The path of a readable regular file, or a one-line :class:`RecordingError` saying why not."""
    if str(path).strip() == "":
        raise RecordingError("''", "no file named: give the path of a recording CSV")
    path = Path(path)
    try:
        path.stat()
    except OSError as error:  # ELOOP (symlink loop), ENOTDIR, ENAMETOOLONG, EACCES …
        if isinstance(error, FileNotFoundError):
            raise RecordingError(path, "no such file") from None
        raise RecordingError(path, f"cannot open: {error.strerror}") from None
    if path.is_dir():
        raise RecordingError(path, "is a directory, not a recording CSV")
    if not path.is_file():
        raise RecordingError(path, "is not a regular file")
    return path


def _check_units(recording: Recording, lines=None) -> None:
    """Time in seconds at a plausible rate that agrees with the sidecar; physical units per column."""
    try:  # the median interval of timing(), which is then kept for the readers that ask for it
        check_rate(recording.timing()["median_interval_s"], recording.meta.get("rate_hz"))
    except ValidationError as error:
        where = sidecar_path(recording.path) if error.field == "rate_hz" else recording.path
        raise RecordingError(where, str(error), column=error.field) from None
    columns = {name: recording.samples[name].to_numpy() for name in recording.samples.columns}
    try:
        check_columns(columns, recording.meta)
        check_time_by_cadence(recording.t, columns, recording.meta)
    except ValidationError as error:
        line = lines(error.line) if (error.line is not None and lines is not None) else None
        raise RecordingError(recording.path, str(error), line=line, column=error.field) from None


def resample_uniform(recording: Recording, rate_hz: float | None = None) -> Recording:
    """Linear interpolation onto a uniform grid at ``rate_hz`` (default: the measured rate).

    Circular columns (heading) are interpolated on the unit circle. The repair is appended to
    ``repairs``; gaps longer than ``GAP_FACTOR`` intervals are bridged and reported.
    """
    timing = recording.timing()
    rate_hz = float(rate_hz or round(timing["measured_rate_hz"], 6))
    t = recording.t
    span_samples = float(t[-1] - t[0]) * rate_hz  # inf (no warning) when t reaches 1e308: refused below
    n_grid = math.floor(span_samples + 1e-9) + 1 if math.isfinite(span_samples) else math.inf
    try:  # the grid's size follows from the timestamps: bound it before allocating
        check_resample_size(len(t), n_grid, rate_hz, float(t[-1] - t[0]))
    except ValidationError as error:
        raise RecordingError(recording.path, str(error), column=error.field) from None
    grid = t[0] + np.arange(n_grid) / rate_hz
    columns = {"t": grid}
    for name in recording.samples.columns:
        if name == "t":
            continue
        values = recording.samples[name].to_numpy()
        if name == "heading":
            radians = np.deg2rad(values)
            east = np.interp(grid, t, np.sin(radians))
            north = np.interp(grid, t, np.cos(radians))
            columns[name] = heading_from_east_north(east, north)
        else:
            columns[name] = np.interp(grid, t, values)
    why = f"; {timing['anomaly']}" if timing.get("anomaly") else ""
    note = (f"resampled {len(t)} irregular samples (jitter {timing['jitter']:.1%}, "
            f"{len(timing['gaps'])} gaps{why}) to {len(grid)} at a uniform {rate_hz:g} Hz")
    meta = dict(recording.meta, rate_hz=rate_hz)
    return Recording(pd.DataFrame(columns), meta, recording.path, recording.repairs + [note])


def ensure_uniform(recording: Recording) -> Recording:
    """The recording itself if its rate is regular, else :func:`resample_uniform` of it."""
    return recording if recording.timing()["regular"] else resample_uniform(recording)


def write_recording(recording: Recording, path, exact: bool = False) -> Path:
    """Write CSV and (if there is metadata) the sidecar, byte-stable for the same input.

    ``exact=True`` writes every value as its shortest round-trip decimal (Python's ``repr``), so
    reading the file back gives the same floats bit for bit (the simulator's files: a tool run on the
    file and a notebook run on the walk in memory then agree); otherwise 7 significant digits.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    columns = list(recording.samples.columns)
    ordered = [c for c in KNOWN_COLUMNS if c in columns] + [c for c in columns if c not in KNOWN_COLUMNS]
    values = recording.samples[ordered].to_numpy(dtype=float)
    # atomic_write: a reader (or a second writer) never sees half a file
    if exact:
        from pdr_lib.progress import bar

        if not np.isfinite(values).all():
            raise ValueError(f"{path}: non-finite values cannot be written exactly")
        rows = 50_000  # written in blocks, so a long file shows progress
        with atomic_write(path, newline="") as stream, \
                bar(total=len(values), desc=f"writing {path.name}", unit="rows") as progress:
            stream.write(",".join(ordered) + "\n")
            for first in range(0, len(values), rows):
                block = values[first:first + rows].tolist()
                # repr: the shortest decimal that reads back as the same float (Python ≥ 3.1).
                stream.write("".join(",".join(map(repr, row)) + "\n" for row in block))
                progress.update(len(block))
    else:
        formats = ["%.6f" if c == "t" else "%.7g" for c in ordered]
        with atomic_write(path) as stream:
            np.savetxt(stream, values, fmt=formats, delimiter=",", header=",".join(ordered), comments="")
    if recording.meta:
        write_sidecar(recording.meta, sidecar_path(path))
    return path


def from_arrays(t, acc, meta=None, **columns) -> Recording:
    """Build a recording in memory: ``acc`` is (N, 3) in m/s²; extra columns by name."""
    acc = np.asarray(acc, dtype=float)
    data = {"t": np.asarray(t, dtype=float), "ax": acc[:, 0], "ay": acc[:, 1], "az": acc[:, 2]}
    data.update({k: np.asarray(v, dtype=float) for k, v in columns.items()})
    return Recording(pd.DataFrame(data), dict(meta or {}))
