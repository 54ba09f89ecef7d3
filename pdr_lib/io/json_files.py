"""JSON files, read one way: every JSON file the library reads (sidecar, profile, checkpoints, taps,
fixes) is parsed by :func:`parse_json`, which refuses what a float cannot hold and says where, and a
problem is said by :func:`located` as ``PATH: line N: field 'F': message``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from pdr_lib.io.files import UnreadableFile, read_limited
from pdr_lib.io.validate import ValidationError, printable

#: A JSON integer with more digits is refused as it is read: past 308 digits no float holds it, and
#: Python's own int-string limit (4,300 digits) would stop the reader with a traceback.
MAX_JSON_INT_DIGITS = 300


class _Unheld:
    """A JSON number no float holds (1e400, an integer of 5,000 digits, NaN), kept until its field is
    known."""

    def __init__(self, literal: str, message: str):
        self.literal, self.message = literal, message


def parse_json(text: str):
    """The JSON value of ``text``, or :class:`ValidationError` (with ``line``, and ``field`` when a
    value is at fault) for every problem: bad syntax, ``NaN``/``Infinity``, a number no float holds,
    an integer past :data:`MAX_JSON_INT_DIGITS` digits, nesting too deep for the parser. Every JSON
    file the library reads (sidecar, profile, checkpoints, taps, fixes) goes through here."""
    def line_of(literal: str):
        at = text.find(literal)
        return text.count("\n", 0, at) + 1 if at >= 0 else None

    def integer(literal: str):
        digits = len(literal.lstrip("-"))
        if digits > MAX_JSON_INT_DIGITS:
            return _Unheld(literal[:40], f"must be a finite number, got an integer of {digits} digits")
        return int(literal)

    def number(literal: str):
        value = float(literal)
        if not math.isfinite(value):
            shown = printable(literal, 30)
            return _Unheld(literal, f"must be a finite number, got {shown} (beyond ±1.8e308)")
        return value

    def constant(name: str):
        return _Unheld(name, f"{name} is not a JSON number (NaN and Infinity are not allowed)")

    try:
        value = json.loads(text, parse_int=integer, parse_float=number, parse_constant=constant)
    except json.JSONDecodeError as error:
        raise ValidationError(f"not valid JSON ({error.msg})", line=error.lineno) from None
    except RecursionError:
        raise ValidationError("not valid JSON (nested too deeply)") from None
    unheld = _first_unheld(value)
    if unheld is not None:
        field, bad = unheld
        raise ValidationError(bad.message, field or None, line=line_of(bad.literal))
    return value


def _first_unheld(value):
    """(field path, :class:`_Unheld`) of the first number no float holds, or None; without recursion."""
    stack = [("", value)]
    while stack:
        field, item = stack.pop()
        if isinstance(item, _Unheld):
            return field, item
        if isinstance(item, dict):
            stack.extend((f"{field}.{key}" if field else str(key), v) for key, v in reversed(item.items()))
        elif isinstance(item, list):
            stack.extend((f"{field}[{i}]", v) for i, v in reversed(list(enumerate(item))))
    return None


def load_json(path, what: str = "JSON file"):
    """:func:`parse_json` of the UTF-8 file ``path`` (at most :data:`pdr_lib.io.files.SMALL_FILE_LIMIT`
    bytes, a regular file); a file that cannot be read is a
    :class:`ValidationError` too ("no such file", "is a directory", "not UTF-8 text")."""
    path = Path(path)
    try:  # a regular file of a bounded size: a FIFO or /dev/zero is refused, never read for ever
        text = read_limited(path, what=what).decode("utf-8-sig")
    except UnreadableFile as error:
        raise ValidationError(error.reason.replace("is ", f"the {what} is ", 1)
                              if error.reason.startswith("is ") else f"the {what} {error.reason}") from None
    except FileNotFoundError:
        raise ValidationError("no such file") from None
    except IsADirectoryError:
        raise ValidationError("is a directory, not a JSON file") from None
    except UnicodeDecodeError as error:
        raise ValidationError(f"not UTF-8 text ({error.reason})") from None
    except OSError as error:
        raise ValidationError(f"cannot read: {error.strerror or error}") from None
    return parse_json(text)


def located(path, error: ValidationError) -> str:
    """``"PATH: line N: field 'F': message"`` (the parts known) — how a JSON file's problem is said."""
    where = str(path)
    if error.line is not None:
        where += f": line {error.line}"
    if error.field:
        where += f": field '{error.field}'"
    return f"{where}: {error}"

