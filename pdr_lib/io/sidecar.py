"""The JSON sidecar of a recording (``walk.csv`` → ``walk.json``): its path, reading it with every
problem named at its line and field, and writing it.

What the sidecar may hold is in :mod:`pdr_lib.io.recording`; its schema is checked by
:func:`pdr_lib.io.validate.check_sidecar`.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from pdr_lib.io.files import UnreadableFile, read_limited, write_text_atomic
from pdr_lib.io.format import RecordingError
from pdr_lib.io.json_files import parse_json
from pdr_lib.io.validate import ValidationError, check_sidecar


def sidecar_path(csv_path: Path) -> Path:
    """``walk.csv`` → ``walk.json``."""
    return Path(csv_path).with_suffix(".json")


def read_sidecar(path: Path) -> dict:
    """The sidecar's metadata ({} when there is none), checked by :func:`check_sidecar`; every problem a
    :class:`RecordingError` naming the sidecar, and its line or field."""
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


def write_sidecar(meta: dict, path) -> Path:
    """``meta`` as indented JSON, written atomically (NaN refused: the reader would refuse it)."""
    path = Path(path)
    write_text_atomic(path, json.dumps(meta, indent=1, ensure_ascii=False, allow_nan=False) + "\n")
    return path
