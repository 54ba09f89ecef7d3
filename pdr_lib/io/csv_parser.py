"""The CSV parser of a recording: every cell as float64, fast, and every refusal at its line and column.

The cells are parsed by pandas' C parser in chunks into one float64 array (a file of 8 MB or more,
on a machine of two CPUs or more, in two halves on two threads: :func:`_split_point`); only a file it
refuses is re-read line by line (the :mod:`csv` module), to name the line and column. The header must
hold the required columns (:data:`pdr_lib.io.format.REQUIRED_COLUMNS`), each once. Rows holding
missing values (:data:`MISSING_TEXT`) and rows repeating the previous timestamp are refused, or
dropped and counted with ``repair=True``; time going backwards is always refused. The units of what
is read are checked afterwards, by :mod:`pdr_lib.io.validate` (called from
:func:`pdr_lib.io.recording.read_recording`).
"""

from __future__ import annotations

import codecs
import contextlib
import csv
import io
import os
import re
import unicodedata
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from pdr_lib.io.format import REQUIRED_COLUMNS, RecordingError
from pdr_lib.io.validate import printable

#: The most columns a recording may have (the format names 13; a phone export with every sensor
#: has under 100): pandas takes minutes over a header of 100,000 names.
MAX_COLUMNS = 1000


@dataclass
class Samples:
    """What :func:`read_samples` read: the samples, the rows it dropped (in words), and their lines."""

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

    Every block is checked as it passes to the parser (numpy's minimum; its cost: D-0.9):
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
    from that bound alone (which reserved several times the file's size in address space: D-0.9)."""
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

    First parsed without skipping the spaces after each comma (less CPU on a 24 h file: D-6.19): a
    number's own spaces are skipped by the float conversion, so where this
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
    arenas keep it otherwise (what that costs a 24 h file's peak memory: D-6.19). Elsewhere a no-op."""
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


def read_samples(path: Path, repair: bool) -> Samples:
    """The cells of the CSV ``path`` as one float64 frame (header names as columns), refused with a
    :class:`RecordingError` at its line and column, or (``repair``) with bad rows dropped and said."""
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
    return Samples(frame, repairs, lines)

