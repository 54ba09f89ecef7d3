"""The recording format's vocabulary, shared by its parser, sidecar reader, reader and writer: the
column names (their units and meaning are the table of :mod:`pdr_lib.io.recording`) and
:class:`RecordingError`, the one error of a recording that cannot be read as it is.
"""

from __future__ import annotations

REQUIRED_COLUMNS = ("t", "ax", "ay", "az")
OPTIONAL_COLUMNS = ("gx", "gy", "gz", "mx", "my", "mz", "heading", "pitch", "roll")
KNOWN_COLUMNS = REQUIRED_COLUMNS + OPTIONAL_COLUMNS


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

