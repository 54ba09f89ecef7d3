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
wrong is refused with the fix named, never converted (``docs/input-validation.md``). The cells are
parsed by pandas' C parser in chunks into one float64 array; only a file it refuses is re-read line
by line, to name the line and column.
"""

from __future__ import annotations

import codecs
import contextlib
import csv
import io
import json
import math
import os
import re
import unicodedata
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from pdr_lib.conventions import heading_from_east_north
from pdr_lib.io.files import UnreadableFile, atomic_write, read_limited, write_text_atomic
from pdr_lib.io.validate import (
    ValidationError,
    check_columns,
    check_rate,
    check_resample_size,
    check_sidecar,
    check_time_by_cadence,
    check_truth_times,
    measured_rate,
    parse_json,
    printable,
)

REQUIRED_COLUMNS = ("t", "ax", "ay", "az")
OPTIONAL_COLUMNS = ("gx", "gy", "gz", "mx", "my", "mz", "heading", "pitch", "roll")
KNOWN_COLUMNS = REQUIRED_COLUMNS + OPTIONAL_COLUMNS
#: The most columns a recording may have (the format names 13; a phone export with every sensor
#: has under 100): pandas takes minutes over a header of 100,000 names.
MAX_COLUMNS = 1000
#: A rate is irregular when the sample intervals' relative spread (MAD/median) exceeds this.
IRREGULAR_JITTER = 0.05
#: An interval longer than this many median intervals counts as a gap.
GAP_FACTOR = 3.0
#: A regular recording is used as it is, sample i at t[0] + i / (mean rate): when some sample's own
#: time lies further than this from that, the index misplaces it (a rate change, a burst of dropped
#: samples) and the recording is resampled instead. 0.2 s is the step-scoring tolerance; the shipped
#: regular recordings stay within 0.14 s (oxford user1_frontpocket, measured).
MAX_INDEX_DRIFT_S = 0.2
#: An interval this far from the median (relative) is off the rate; a stretch where most intervals
#: of :data:`_STRETCH` in a row are off is where the rate changed or samples were dropped.
OFF_RATE = 0.25
_STRETCH = 20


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

        Computed once per ``t`` column (``pdr track`` asks three times; a day's two medians cost
        30 ms): a new ``samples`` frame or a reassigned ``t`` column is measured afresh."""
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


def sidecar_path(csv_path: Path) -> Path:
    return Path(csv_path).with_suffix(".json")


def truth_path_file(csv_path) -> Path:
    """``walk.csv`` → ``walk.truth.csv`` (the per-sample truth ``pdr simulate`` writes beside a walk)."""
    csv_path = Path(csv_path)
    return csv_path.with_name(csv_path.stem + ".truth.csv")


def read_recording(path, *, repair: bool = False) -> Recording:
    """Read and validate ``path`` (CSV) and its sidecar; see the module docstring for the rules."""
    path = _existing_file(path)
    meta = _read_sidecar(sidecar_path(path))
    samples = _read_samples(path, repair)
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


@dataclass
class _Samples:
    frame: pd.DataFrame
    repairs: list[str]
    lines: object  # sample index -> file line (callable), for messages after validation


#: Cell texts read as a missing value (repairable with ``repair=True``).
MISSING_TEXT = ("", "nan", "NaN", "NAN", "na", "NA", "null", "NULL", "Null")
#: Rows parsed per chunk by the C parser: bounds its buffers (≈ 10 MB at 10 columns).
_CHUNK_ROWS = 65_536
_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?|[+-]?(inf|infinity)", re.IGNORECASE | re.ASCII)


#: Byte-order marks of the encodings a CSV is refused in, longest first (UTF-32's starts like UTF-16's).
_BYTE_ORDER_MARKS = ((b"\xff\xfe\x00\x00", "UTF-32"), (b"\x00\x00\xfe\xff", "UTF-32"),
                     (b"\xff\xfe", "UTF-16"), (b"\xfe\xff", "UTF-16"))


def _read_header(path: Path) -> list[str]:
    with open(path, "rb") as handle:
        head = handle.read(4096)
    for mark, encoding in _BYTE_ORDER_MARKS:
        if head.startswith(mark):
            raise RecordingError(path, f"the file is {encoding} text: save it as UTF-8 (or ASCII) CSV")
    if b"\x00" in head:
        raise RecordingError(path, f"not a text CSV file (NUL bytes: {_nul_guess(head)}): save it as "
                                   "UTF-8 CSV", line=head[:head.index(b"\x00")].count(b"\n") + 1)
    if head.startswith(b"\x1f\x8b"):
        raise RecordingError(path, "the file is gzip-compressed: decompress it first (gunzip)")
    try:
        with open(path, newline="", encoding="utf-8-sig") as handle, _wide_csv_fields():
            header = next(csv.reader(handle), None)
    except UnicodeDecodeError:  # the header, or a later line in the first block decoded
        first_line = head.split(b"\n", 1)[0].removeprefix(codecs.BOM_UTF8)
        names = first_line.decode("utf-8", "replace").strip().split(",")
        raise _locate_undecodable(path, [name.strip() for name in names]) from None
    except csv.Error as error:
        raise RecordingError(path, f"malformed CSV header: {error}", line=1) from None
    if not header and head.strip():  # pandas would skip the blank line; line numbers would then be off
        raise RecordingError(path, "the first line is blank: the header row 't,ax,ay,az,...' must be line 1 "
                                   "(delete the blank lines above it)", line=1)
    if not header:
        raise RecordingError(path, "the file is empty: expected a header row 't,ax,ay,az,...'", line=1)
    header = [name.strip() for name in header]
    for name in REQUIRED_COLUMNS:
        if name not in header:
            shown = printable(",".join(header), 60)
            raise RecordingError(path, f"missing required column (header is {shown})", line=1, column=name)
    if len(set(header)) < len(header):  # linear: a header of 100,000 names is checked in milliseconds
        seen = set()
        first = next(name for name in header if name in seen or seen.add(name))
        raise RecordingError(path, "column named twice in the header", line=1, column=printable(first))
    if len(header) > MAX_COLUMNS:  # the parser's work grows faster than the columns (100,000: minutes)
        raise RecordingError(path, f"{len(header):,} columns in the header, more than the {MAX_COLUMNS:,} a "
                                   "recording may have", line=1)
    return header


def _nul_guess(head: bytes) -> str:
    """What a file holding NUL bytes probably is: UTF-32 or UTF-16 without a byte-order mark, or binary."""
    if len(head) >= 8 and head[1:4] == b"\x00\x00\x00" or head[:3] == b"\x00\x00\x00":
        return "UTF-32 without a byte-order mark, or binary"
    return "UTF-16 without a byte-order mark, or binary"


@contextlib.contextmanager
def _wide_csv_fields():
    """The csv module without its 131,072-character field limit, for the time of one read: a huge
    cell is then refused by the number rules, at its line, instead of stopping the line count."""
    limit = csv.field_size_limit()
    csv.field_size_limit(2**31 - 1)
    try:
        yield
    finally:
        csv.field_size_limit(limit)


#: Files at least this large are parsed in two halves on two threads (the C parser releases the GIL).
_PARALLEL_BYTES = 8_000_000


def _reader_options(header: list[str], chunk_rows: int = _CHUNK_ROWS, skip_spaces: bool = True) -> dict:
    return dict(names=header, dtype=np.float64, engine="c", skipinitialspace=skip_spaces,
                na_values=list(MISSING_TEXT), keep_default_na=False, chunksize=chunk_rows, index_col=False)


def _fill(reader, values: np.ndarray, first: int, stop: int | None) -> tuple[int, bool, np.ndarray]:
    """Parse ``reader``'s chunks into ``values[:, first:stop]``; rows parsed, whether all are finite,
    and the array (a larger copy when ``stop`` is None and the rows outgrew it).

    Raises :class:`_Overflow` when the rows do not fit below ``stop`` (the caller then parses the
    file in one go)."""
    n, finite = first, True
    with reader:
        for chunk in reader:
            m = len(chunk)
            if stop is not None and n + m > stop:
                raise _Overflow
            if n + m > values.shape[1]:  # the estimate of the rows was short: grow by half, once in a while
                grown = np.empty((values.shape[0], max(n + m, values.shape[1] * 3 // 2)))
                grown[:, :n] = values[:, :n]
                values = grown
            for j, name in enumerate(chunk.columns):
                column = chunk[name].to_numpy(dtype=np.float64)
                finite = finite and bool(np.isfinite(column).all())  # per chunk: no full-size masks
                values[j, n:n + m] = column
            n += m
    return n - first, finite, values


class _Overflow(Exception):
    """More rows than the space set aside for them."""


class _NulByte(Exception):
    """A NUL byte in the file at byte ``offset`` (binary data, or a sparse file's hole)."""

    def __init__(self, offset: int):
        super().__init__(offset)
        self.offset = offset


class _Range(io.RawIOBase):
    """The bytes ``[start, stop)`` of a file, as a readable stream that refuses NUL bytes.

    Every block is checked as it passes to the parser (a SIMD minimum, ~9 ms over a 147 MB file):
    a NUL anywhere raises :class:`_NulByte` at once, so a file of zeros after its first rows (a
    sparse file, a disk image) is never tokenised into a line of gigabytes."""

    def __init__(self, path: Path, start: int, stop: int):
        self._file = open(path, "rb")
        self._file.seek(start)
        self._offset, self._left = start, stop - start

    def readable(self) -> bool:
        return True

    def readinto(self, buffer) -> int:
        size = min(len(buffer), self._left)
        if size <= 0:
            return 0
        view = memoryview(buffer).cast("B")[:size]
        got = self._file.readinto(view)
        if got and np.frombuffer(view, np.uint8, got).min() == 0:
            raise _NulByte(self._offset + int(np.argmin(np.frombuffer(view, np.uint8, got))))
        self._offset += got
        self._left -= got
        return got

    def close(self) -> None:
        self._file.close()
        super().close()


def _stream(path: Path, start: int, stop: int) -> io.BufferedReader:
    return io.BufferedReader(_Range(path, start, stop), 1 << 20)


#: A line this long where the file would be split means no split (a header is read as far as this).
_LONGEST_SPLIT_LINE = 1 << 20


def _split_point(path: Path, size: int) -> tuple[int, int, int] | None:
    """(start of the data, start of its second half, newlines in the first half) for a parse on two
    threads, or None: a small file, one CPU, or a file a split could cut wrongly (quotes, bare CR)."""
    if size < _PARALLEL_BYTES or (os.cpu_count() or 1) < 2:
        return None
    with open(path, "rb") as handle:
        if not handle.readline(_LONGEST_SPLIT_LINE).endswith(b"\n"):  # a header over a MB: one parse
            return None
        data = handle.tell()
        handle.seek(data + (size - data) // 2)
        # bounded: a file without newlines (zeros, one huge line) is never read whole into one line
        if not handle.readline(_LONGEST_SPLIT_LINE).endswith(b"\n"):
            return None
        middle = handle.tell()
        if middle >= size:
            return None
        handle.seek(data)
        newlines, left = 0, middle - data
        while left > 0:  # counted by blocks: the first half never held in memory at once
            block = handle.read(min(left, 1 << 24))
            if not block:  # the file shrank while read: no split (the one parse reads what is there)
                return None
            nul = block.find(b"\x00")
            if nul >= 0:
                raise _NulByte(middle - left + nul)
            if b'"' in block or (b"\r" in block and b"\r" in block.replace(b"\r\n", b"")):
                return None
            newlines += block.count(b"\n")
            left -= len(block)
    return data, middle, newlines


def _estimated_rows(path: Path, size: int, width: int, sample_bytes: int = 1 << 20) -> int:
    """Rows of the file, estimated from the newlines of its first MB with a quarter's margin, and
    never more than its bytes can hold (two bytes a field): the array is sized from the data, not
    from that bound alone (which reserved 4–17× the file's size in address space)."""
    with open(path, "rb") as handle:
        sample = handle.read(sample_bytes)
    newlines = sample.count(b"\n")
    most = size // (2 * width) + 1
    if len(sample) >= size:
        return max(16, min(newlines + 1, most))
    return max(16, min(int(size * max(newlines, 1) / max(len(sample), 1) * 1.25) + 1024, most))


#: What a parse that does not skip spaces may raise; the parse that skips them is then the answer.
_PARSE_ERRORS = (ValueError, pd.errors.ParserError, pd.errors.ParserWarning)


def _parse_floats(path: Path, header: list[str]) -> tuple[np.ndarray, bool]:
    """All cells as float64 (missing text as NaN) in one array filled chunk by chunk, and whether
    every cell is finite.

    First parsed without skipping the spaces after each comma (a fifth less CPU on a 24 h file,
    measured, D-6.19): a number's own spaces are skipped by the float conversion, so where this
    parse succeeds its floats are those of the parse that skips them. Any cell it cannot read
    (`` nan``, a line of spaces, a quoted field after a space) makes the file parse again with
    ``skipinitialspace``, which is what the errors and line numbers of a bad file come from.
    """
    try:
        return _parse_floats_with(path, header, skip_spaces=False)
    except _PARSE_ERRORS:
        pass  # outside the except block: the first parse's array is freed before the second is made
    return _parse_floats_with(path, header, skip_spaces=True)


def _parse_floats_with(path: Path, header: list[str], skip_spaces: bool) -> tuple[np.ndarray, bool]:
    """:func:`_parse_floats` with or without pandas' ``skipinitialspace``.

    The array is sized from the rows: exactly for the first half of a large file (its newlines are
    counted for the split), from the first half's bytes per row for the second, from the first MB
    for a file parsed in one go (grown by half when that was short). Rows are at most the
    newlines, so the floats take at most their own size plus a quarter. A large file is parsed in
    two halves at once, each into its own part of the array; the floats are the same as from one
    parse.
    """
    size = os.path.getsize(path)
    split = _split_point(path, size)
    with warnings.catch_warnings():
        # pandas only warns when the first row is wider than the header, and drops the extra cells
        warnings.simplefilter("error", pd.errors.ParserWarning)
        if split is not None:
            try:
                return _parse_halves(path, header, size, *split, skip_spaces=skip_spaces)
            except _Overflow:
                pass
        # column-major: each column one contiguous array
        values = np.empty((len(header), _estimated_rows(path, size, len(header))))
        options = _reader_options(header, skip_spaces=skip_spaces)
        with _stream(path, 0, size) as stream:
            reader = pd.read_csv(stream, header=0, encoding="utf-8-sig", **options)
            n, finite, values = _fill(reader, values, 0, None)
    return values[:, :n].T, finite  # (rows, columns) view; DataFrame(values) keeps the columns contiguous


def _parse_halves(path: Path, header: list[str], size: int, data: int, middle: int, newlines: int,
                  skip_spaces: bool = True):
    from concurrent.futures import ThreadPoolExecutor

    # the second half at the first half's bytes per row, with a quarter's margin (else: one parse)
    second_capacity = min(int((size - middle) * max(newlines, 1) / max(middle - data, 1) * 1.25) + 1024,
                          (size - middle) // (2 * len(header)) + 1)
    values = np.empty((len(header), newlines + second_capacity))
    # two parsers' buffers at once: smaller chunks
    options = _reader_options(header, _CHUNK_ROWS // 4, skip_spaces)
    streams = [_stream(path, start, stop) for start, stop in ((data, middle), (middle, size))]
    try:
        first_half, second_half = (pd.read_csv(stream, header=None, encoding="utf-8", **options)
                                   for stream in streams)
        with ThreadPoolExecutor(max_workers=2) as pool:
            first = pool.submit(_fill, first_half, values, 0, newlines)
            second = pool.submit(_fill, second_half, values, newlines, values.shape[1])
            (n1, finite1, _), (n2, finite2, _) = first.result(), second.result()
    finally:
        for stream in streams:  # pandas leaves a stream it was given open
            stream.close()
    if n1 < newlines:  # blank lines in the first half: close the gap
        values[:, n1:n1 + n2] = values[:, newlines:newlines + n2].copy()
    _release_free_memory()
    return values[:, :n1 + n2].T, finite1 and finite2


def _release_free_memory() -> None:
    """Give the parser threads' freed heap back to the system (glibc's ``malloc_trim``): their malloc
    arenas keep it otherwise, ~20 MB of a 24 h file's peak memory. Elsewhere a no-op."""
    import ctypes

    try:
        ctypes.CDLL(None).malloc_trim(0)
    except (OSError, AttributeError):
        pass


def _locate_unreadable(path: Path, header: list[str], parser_message: str) -> RecordingError:
    """Why the C parser refused the file, with the line and column: re-read it line by line."""
    width = len(header)
    with open(path, newline="", encoding="utf-8-sig") as handle, _wide_csv_fields():
        reader = csv.reader(handle, skipinitialspace=True)
        try:
            next(reader)
            for row in reader:
                if not row or (len(row) == 1 and not row[0].strip()):
                    continue  # blank line
                line = reader.line_num
                if len(row) != width:
                    return RecordingError(path, f"malformed CSV: {len(row)} fields, the header has {width}",
                                          line=line)
                for name, cell in zip(header, row):
                    if not cell.isascii():
                        return RecordingError(path, _non_ascii(cell), line=line, column=name)
                    text = cell.strip()
                    if text not in MISSING_TEXT and not _NUMBER.fullmatch(text):
                        return RecordingError(path, f"not a number: {printable(repr(cell), 40)}", line=line,
                                              column=name)
        except csv.Error as error:
            return RecordingError(path, f"malformed CSV: {error}", line=reader.line_num)
    first = printable(parser_message.strip().splitlines()[-1] if parser_message.strip() else "unknown", 100)
    return RecordingError(path, f"malformed CSV: {first}")


def _non_ascii(cell: str) -> str:
    """The message for a number cell holding a character outside ASCII (refused, never converted:
    an Arabic-Indic or full-width digit, a no-break space from a spreadsheet)."""
    char = next(c for c in cell if not c.isascii())
    kind = "digit" if char.isdigit() else "space" if char.isspace() else "character"
    name = unicodedata.name(char, "")
    return (f"non-ASCII {kind} U+{ord(char):04X}{' ' + name if name else ''} in {printable(repr(cell), 40)}: "
            "a number is written with the ASCII digits 0-9, '.', '-', 'e' and plain spaces")


def _locate_undecodable(path: Path, header: list[str]) -> RecordingError:
    """The line and column of the first byte that is not UTF-8, read a MB of a line at a time."""
    decoder = codecs.getincrementaldecoder("utf-8")()
    line, commas = 1, 0
    with open(path, "rb") as handle:
        if handle.read(3) != codecs.BOM_UTF8:
            handle.seek(0)
        while piece := handle.readline(1 << 20):
            ends = piece.endswith(b"\n")
            try:
                decoder.decode(piece, final=ends)
            except UnicodeDecodeError as error:
                start = max(0, min(error.start, len(piece) - 1))
                commas += piece.count(b",", 0, start)
                column = header[commas] if line > 1 and commas < len(header) else None
                return RecordingError(path, f"byte 0x{piece[start]:02X} is not UTF-8 text ({error.reason}): "
                                            "save the file as UTF-8", line=line, column=column)
            if ends:
                line, commas = line + 1, 0
                decoder.reset()
            else:
                commas += piece.count(b",")
    return RecordingError(path, "not a text CSV file: save it as UTF-8")


def _nul_error(path: Path, offset: int, header: list[str]) -> RecordingError:
    """The refusal of a NUL byte at ``offset``, with its line and column (counted in 16 MB blocks)."""
    line, commas, done = 1, 0, 0
    with open(path, "rb") as handle:
        while done < offset:
            block = handle.read(min(1 << 24, offset - done))
            if not block:
                break
            newlines = block.count(b"\n")
            if newlines:
                line += newlines
                commas = block.count(b",", block.rindex(b"\n"))
            else:
                commas += block.count(b",")
            done += len(block)
    column = header[commas] if line > 1 and commas < len(header) else None
    return RecordingError(path, f"NUL byte at byte {offset:,}: not a text CSV file (binary data, or zeros "
                                "where a copy or a download stopped): save it as UTF-8 CSV", line=line,
                          column=column)


def _data_line_numbers(path: Path, rows) -> dict[int, int]:
    """File line (1 = header) of the given 0-based data rows, counting blank lines as pandas skips them."""
    wanted, found, row = set(int(r) for r in rows), {}, -1
    with open(path, newline="", encoding="utf-8-sig") as handle, _wide_csv_fields():
        reader = csv.reader(handle)
        next(reader, None)
        for fields in reader:
            if not fields or (len(fields) == 1 and not fields[0].strip()):
                continue
            row += 1
            if row in wanted:
                found[row] = reader.line_num
                if len(found) == len(wanted):
                    break
    return found


class _Lines:
    """Sample index → file line, after rows were dropped; computed on demand (only for messages)."""

    def __init__(self, path: Path, kept: np.ndarray | None = None):
        self.path, self.kept = path, kept

    def __call__(self, index: int) -> int:
        row = int(self.kept[index]) if self.kept is not None else int(index)
        return _data_line_numbers(self.path, [row]).get(row, row + 2)

    def keep(self, mask: np.ndarray) -> _Lines:
        rows = self.kept if self.kept is not None else np.arange(len(mask))
        return _Lines(self.path, rows[mask])


def _read_samples(path: Path, repair: bool) -> _Samples:
    header = _read_header(path)
    try:
        values, finite = _parse_floats(path, header)
    except _NulByte as nul:
        raise _nul_error(path, nul.offset, header) from None
    except UnicodeDecodeError:  # before ValueError, which it is
        raise _locate_undecodable(path, header) from None
    except (ValueError, pd.errors.ParserError, pd.errors.ParserWarning, csv.Error) as error:
        raise _locate_unreadable(path, header, str(error)) from None
    if len(values) == 0:
        raise RecordingError(path, "no samples after the header", line=2)
    lines = _Lines(path)
    missing = np.isnan(values) if not finite else None
    if not finite and np.isinf(values).any():
        row, col = np.argwhere(np.isinf(values))[0]
        raise RecordingError(path, "infinite value", line=lines(row), column=header[col])
    repairs = []
    if not finite and missing.any():
        t_missing = missing[:, header.index("t")]
        if not repair or t_missing.any():
            row, col = (np.flatnonzero(t_missing)[0], header.index("t")) if t_missing.any() \
                else np.argwhere(missing)[0]
            hint = "" if header[col] == "t" else " (read with repair=True / --repair to drop such rows)"
            raise RecordingError(path, f"missing value (NaN or empty){hint}", line=lines(row),
                                 column=header[col])
        bad_rows = missing.any(axis=1)
        repairs.append(f"dropped {int(bad_rows.sum())} rows with missing values "
                       f"(first at line {lines(np.flatnonzero(bad_rows)[0])})")
        values, lines = values[~bad_rows], lines.keep(~bad_rows)
    t = values[:, header.index("t")]
    dt = np.diff(t)
    backwards = np.flatnonzero(dt < 0)
    if len(backwards):
        i = int(backwards[0])
        raise RecordingError(path, f"time goes backwards: {float(t[i + 1]):g} s after {float(t[i]):g} s",
                             line=lines(i + 1), column="t")
    repeated = np.flatnonzero(dt == 0)
    if len(repeated):
        if not repair:
            i = int(repeated[0])
            message = (f"duplicated timestamp {float(t[i]):g} s ({len(repeated)} in the file; "
                       "--repair keeps the first of each)")
            raise RecordingError(path, message, line=lines(i + 1), column="t")
        keep = np.ones(len(values), dtype=bool)
        keep[repeated + 1] = False
        repairs.append(f"dropped {len(repeated)} rows repeating the previous timestamp "
                       f"(first at line {lines(repeated[0] + 1)})")
        values, lines = values[keep], lines.keep(keep)
    if len(values) < 2:
        raise RecordingError(path, "fewer than two samples: no rate can be measured")
    # One float64 block, no copy: the columns are views of ``values``.
    frame = pd.DataFrame(values, columns=header, copy=False)
    return _Samples(frame, repairs, lines)


def _read_sidecar(path: Path) -> dict:
    if not os.path.lexists(path):
        return {}
    if path.is_dir():
        raise RecordingError(path, "the sidecar is a directory, not a JSON file")
    try:
        text = read_limited(path, what="sidecar").decode("utf-8-sig")
    except UnreadableFile as error:
        raise RecordingError(path, f"the {error.what} {error.reason}") from None
    except UnicodeDecodeError as error:
        raise RecordingError(path, f"the sidecar is not UTF-8 text ({error.reason})") from None
    except OSError as error:
        raise RecordingError(path, f"cannot read the sidecar: {error.strerror}") from None
    try:
        meta = parse_json(text)
    except ValidationError as error:
        raise RecordingError(path, str(error), line=error.line, column=error.field) from None
    try:
        check_sidecar(meta)
    except ValidationError as error:
        raise RecordingError(path, str(error), column=error.field) from None
    return meta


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


def write_sidecar(meta: dict, path) -> Path:
    path = Path(path)
    write_text_atomic(path, json.dumps(meta, indent=1, ensure_ascii=False, allow_nan=False) + "\n")
    return path


def from_arrays(t, acc, meta=None, **columns) -> Recording:
    """Build a recording in memory: ``acc`` is (N, 3) in m/s²; extra columns by name."""
    acc = np.asarray(acc, dtype=float)
    data = {"t": np.asarray(t, dtype=float), "ax": acc[:, 0], "ay": acc[:, 1], "az": acc[:, 2]}
    data.update({k: np.asarray(v, dtype=float) for k, v in columns.items()})
    return Recording(pd.DataFrame(data), dict(meta or {}))
