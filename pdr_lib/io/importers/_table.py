"""A small, strict reader of the delimited tables app exports write (comma, semicolon or tab).

``read_table(text, where)`` returns the header (quotes stripped) and a float array, and raises a
:class:`~pdr_lib.io.format.RecordingError` naming the file, the line (1 = header) and the column
for the first cell that is not a number. A decimal comma is accepted when the delimiter is not a
comma (phyphox's "semicolon, decimal comma" export). Empty trailing lines are ignored.
"""

from __future__ import annotations

import numpy as np

from pdr_lib.io.format import RecordingError


def sniff_delimiter(header_line: str) -> str:
    counts = {d: header_line.count(d) for d in (",", ";", "\t")}
    return max(counts, key=counts.get) if max(counts.values()) else ","


def read_table(text: str, where: str, skip_columns: tuple[str, ...] = ()) -> tuple[list[str], np.ndarray]:
    lines = text.splitlines()
    while lines and not lines[-1].strip():
        lines.pop()
    if not lines:
        raise RecordingError(where, "the file is empty", line=1)
    delimiter = sniff_delimiter(lines[0])
    header = [h.strip().strip('"').strip() for h in lines[0].split(delimiter)]
    if len(lines) < 2:
        raise RecordingError(where, "no samples after the header", line=2)
    numeric = [i for i, name in enumerate(header) if name not in skip_columns]
    rows = np.empty((len(lines) - 1, len(numeric)))
    for n, line in enumerate(lines[1:], start=2):
        cells = [c.strip().strip('"') for c in line.split(delimiter)]
        if len(cells) != len(header):
            raise RecordingError(where, f"{len(cells)} fields where the header has {len(header)}", line=n)
        for j, i in enumerate(numeric):
            cell = cells[i]
            if delimiter != ",":
                cell = cell.replace(",", ".")
            try:
                rows[n - 2, j] = float(cell) if cell else np.nan
            except ValueError:
                raise RecordingError(where, f"not a number: {cells[i]!r}", line=n, column=header[i]) from None
    return [header[i] for i in numeric], rows


def column(header: list[str], rows: np.ndarray, where: str, *names: str) -> np.ndarray:
    """The first column of ``names`` present (case-insensitive match)."""
    lower = [h.lower() for h in header]
    for name in names:
        if name.lower() in lower:
            return rows[:, lower.index(name.lower())]
    raise RecordingError(where, f"missing column (header is {', '.join(header)})", line=1, column=names[0])
