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
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .conventions import STANDARD_GRAVITY, heading_from_east_north

REQUIRED_COLUMNS = ("t", "ax", "ay", "az")
OPTIONAL_COLUMNS = ("gx", "gy", "gz", "mx", "my", "mz", "heading", "pitch", "roll")
KNOWN_COLUMNS = REQUIRED_COLUMNS + OPTIONAL_COLUMNS
#: A rate is irregular when the sample intervals' relative spread (MAD/median) exceeds this.
IRREGULAR_JITTER = 0.05
#: An interval longer than this many median intervals counts as a gap.
GAP_FACTOR = 3.0


class RecordingError(ValueError):
    """A recording that cannot be read as it is; the message names file, line and column."""

    def __init__(self, path, message, line=None, column=None):
        self.path, self.line, self.column = path, line, column
        where = str(path) if path is not None else "<recording>"
        if line is not None:
            where += f", line {line}"
        if column is not None:
            where += f", column '{column}'"
        super().__init__(f"{where}: {message}")


@dataclass
class Recording:
    """Samples (a DataFrame whose first column is ``t``), metadata, and what reading repaired."""

    samples: pd.DataFrame
    meta: dict = field(default_factory=dict)
    path: Path | None = None
    repairs: list[str] = field(default_factory=list)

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
        """The sampling rate: the sidecar's nominal ``rate_hz`` if given, else 1 / median interval."""
        nominal = self.meta.get("rate_hz")
        if nominal:
            return float(nominal)
        return 1.0 / float(np.median(np.diff(self.t)))

    def timing(self) -> dict:
        """Interval statistics: median interval, jitter (MAD/median), gaps, regularity."""
        dt = np.diff(self.t)
        median = float(np.median(dt))
        jitter = float(np.median(np.abs(dt - median)) / median)
        gap_index = np.flatnonzero(dt > GAP_FACTOR * median)
        return {
            "median_interval_s": median,
            "measured_rate_hz": 1.0 / median,
            "jitter": jitter,
            "regular": jitter <= IRREGULAR_JITTER and len(gap_index) == 0,
            "gaps": [(float(self.t[i]), float(dt[i])) for i in gap_index],
        }


def sidecar_path(csv_path: Path) -> Path:
    return Path(csv_path).with_suffix(".json")


def read_recording(path, *, repair: bool = False) -> Recording:
    """Read and validate ``path`` (CSV) and its sidecar; see the module docstring for the rules."""
    path = Path(path)
    if not path.exists():
        raise RecordingError(path, "no such file")
    samples = _read_samples(path, repair)
    meta = _read_sidecar(sidecar_path(path))
    recording = Recording(samples=samples.frame, meta=meta, path=path, repairs=samples.repairs)
    _check_units(recording)
    return recording


@dataclass
class _Samples:
    frame: pd.DataFrame
    repairs: list[str]


def _read_samples(path: Path, repair: bool) -> _Samples:
    try:
        with open(path, newline="", encoding="utf-8-sig") as handle:
            header = next(csv.reader(handle), None)
    except UnicodeDecodeError as error:
        raise RecordingError(path, f"not a text CSV file ({error.reason})") from None
    if not header:
        raise RecordingError(path, "the file is empty: expected a header row 't,ax,ay,az,...'", line=1)
    header = [name.strip() for name in header]
    for name in REQUIRED_COLUMNS:
        if name not in header:
            raise RecordingError(path, f"missing required column (header is {','.join(header)})",
                                 line=1, column=name)
    duplicates = sorted({n for n in header if header.count(n) > 1})
    if duplicates:
        raise RecordingError(path, "column named twice in the header", line=1, column=duplicates[0])
    try:
        raw = pd.read_csv(path, dtype=str, keep_default_na=False, skipinitialspace=True,
                          encoding="utf-8-sig")
    except pd.errors.ParserError as error:
        raise RecordingError(path, f"malformed CSV: {error}") from None
    raw.columns = header
    if len(raw) == 0:
        raise RecordingError(path, "no samples after the header", line=2)
    frame = pd.DataFrame(index=raw.index)
    bad_rows = np.zeros(len(raw), dtype=bool)
    for name in header:
        text = raw[name].str.strip()
        values = pd.to_numeric(text, errors="coerce")
        empty = text.eq("") | text.str.lower().isin(["nan", "na", "null"])
        not_numeric = values.isna() & ~empty
        if not_numeric.any():
            row = int(np.flatnonzero(not_numeric.to_numpy())[0])
            raise RecordingError(path, f"not a number: {raw[name].iloc[row]!r}", line=row + 2, column=name)
        infinite = np.isinf(values.to_numpy())
        if infinite.any():
            row = int(np.flatnonzero(infinite)[0])
            raise RecordingError(path, "infinite value", line=row + 2, column=name)
        if empty.any():
            if not repair or name == "t":
                row = int(np.flatnonzero(empty.to_numpy())[0])
                hint = "" if name == "t" else " (read with repair=True / --repair to drop such rows)"
                raise RecordingError(path, f"missing value (NaN or empty){hint}", line=row + 2, column=name)
            bad_rows |= empty.to_numpy()
        frame[name] = values.astype(float)
    repairs = []
    lines = np.arange(len(frame)) + 2  # file line of each row, for messages after dropping rows
    if bad_rows.any():
        repairs.append(f"dropped {int(bad_rows.sum())} rows with missing values "
                       f"(first at line {int(lines[bad_rows][0])})")
        frame, lines = frame[~bad_rows].reset_index(drop=True), lines[~bad_rows]
    t = frame["t"].to_numpy()
    dt = np.diff(t)
    backwards = np.flatnonzero(dt < 0)
    if len(backwards):
        i = int(backwards[0])
        raise RecordingError(path, f"time goes backwards: {float(t[i + 1]):g} s after {float(t[i]):g} s",
                             line=int(lines[i + 1]), column="t")
    repeated = np.flatnonzero(dt == 0)
    if len(repeated):
        if not repair:
            i = int(repeated[0])
            message = (f"duplicated timestamp {float(t[i]):g} s ({len(repeated)} in the file; "
                       "--repair keeps the first of each)")
            raise RecordingError(path, message, line=int(lines[i + 1]), column="t")
        keep = np.ones(len(frame), dtype=bool)
        keep[repeated + 1] = False
        repairs.append(f"dropped {len(repeated)} rows repeating the previous timestamp "
                       f"(first at line {int(lines[repeated[0] + 1])})")
        frame = frame[keep].reset_index(drop=True)
    if len(frame) < 2:
        raise RecordingError(path, "fewer than two samples: no rate can be measured")
    return _Samples(frame, repairs)


def _read_sidecar(path: Path) -> dict:
    if not path.exists():
        return {}
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as error:
        raise RecordingError(path, f"malformed JSON: {error.msg}", line=error.lineno) from None
    if not isinstance(meta, dict):
        raise RecordingError(path, "the sidecar must hold a JSON object")
    truth = meta.get("truth", {})
    if not isinstance(truth, dict):
        raise RecordingError(path, "'truth' must be an object", column="truth")
    for key in ("step_times", "step_lengths", "stride_lengths"):
        if key in truth:
            values = truth[key]
            if not isinstance(values, list) or not all(isinstance(v, (int, float)) for v in values):
                raise RecordingError(path, "must be a list of numbers", column=f"truth.{key}")
    for i, checkpoint in enumerate(truth.get("checkpoints", [])):
        if not isinstance(checkpoint, dict) or not {"t", "x", "y"} <= checkpoint.keys():
            raise RecordingError(path, f"checkpoint {i} needs keys t, x, y", column="truth.checkpoints")
    return meta


def _check_units(recording: Recording) -> None:
    """Acceleration plainly in g (|a| ≈ 1 instead of ≈ 9.81) is an error, not a guess."""
    magnitude = np.linalg.norm(recording.acc, axis=1)
    median = float(np.median(magnitude))
    if 0.3 < median < 3.0:
        raise RecordingError(
            recording.path,
            f"median |a| is {median:.2f}: the acceleration looks like it is in g, but the format "
            f"wants m/s² (multiply ax, ay, az by {STANDARD_GRAVITY})", column="ax")
    if "heading" in recording.samples:
        heading = recording.samples["heading"].to_numpy()
        outside = np.flatnonzero((heading < -360) | (heading > 720))
        if len(outside):
            raise RecordingError(recording.path, f"heading {heading[outside[0]]} is not in degrees",
                                 line=int(outside[0]) + 2, column="heading")


def resample_uniform(recording: Recording, rate_hz: float | None = None) -> Recording:
    """Linear interpolation onto a uniform grid at ``rate_hz`` (default: the measured rate).

    Circular columns (heading) are interpolated on the unit circle. The repair is appended to
    ``repairs``; gaps longer than ``GAP_FACTOR`` intervals are bridged and reported.
    """
    timing = recording.timing()
    rate_hz = float(rate_hz or round(timing["measured_rate_hz"], 6))
    t = recording.t
    grid = t[0] + np.arange(int(math.floor((t[-1] - t[0]) * rate_hz + 1e-9)) + 1) / rate_hz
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
    note = (f"resampled {len(t)} irregular samples (jitter {timing['jitter']:.1%}, "
            f"{len(timing['gaps'])} gaps) to {len(grid)} at a uniform {rate_hz:g} Hz")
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
    if exact:
        from .progress import bar

        values = recording.samples[ordered].to_numpy(dtype=float)
        if not np.isfinite(values).all():
            raise ValueError(f"{path}: non-finite values cannot be written exactly")
        rows = 50_000  # written in blocks, so a long file shows progress
        with open(path, "w", encoding="utf-8", newline="") as stream, \
                bar(total=len(values), desc=f"writing {path.name}", unit="rows") as progress:
            stream.write(",".join(ordered) + "\n")
            for first in range(0, len(values), rows):
                block = values[first:first + rows].tolist()
                # repr: the shortest decimal that reads back as the same float (Python ≥ 3.1).
                stream.write("".join(",".join(map(repr, row)) + "\n" for row in block))
                progress.update(len(block))
    else:
        formats = ["%.6f" if c == "t" else "%.7g" for c in ordered]
        values = recording.samples[ordered].to_numpy(dtype=float)
        np.savetxt(path, values, fmt=formats, delimiter=",", header=",".join(ordered), comments="")
    if recording.meta:
        write_sidecar(recording.meta, sidecar_path(path))
    return path


def write_sidecar(meta: dict, path) -> Path:
    path = Path(path)
    path.write_text(json.dumps(meta, indent=1, ensure_ascii=False, allow_nan=False) + "\n", encoding="utf-8")
    return path


def from_arrays(t, acc, meta=None, **columns) -> Recording:
    """Build a recording in memory: ``acc`` is (N, 3) in m/s²; extra columns by name."""
    acc = np.asarray(acc, dtype=float)
    data = {"t": np.asarray(t, dtype=float), "ax": acc[:, 0], "ay": acc[:, 1], "az": acc[:, 2]}
    data.update({k: np.asarray(v, dtype=float) for k, v in columns.items()})
    return Recording(pd.DataFrame(data), dict(meta or {}))
