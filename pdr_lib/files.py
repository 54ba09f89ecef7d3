"""Writing files so that a reader never sees half of one: a temporary file beside it, then a rename.

Two writers of the same path each write their own temporary file; the last rename wins whole, so
the result is one writer's file, never a splice. Used for every file the command line writes
(recordings, sidecars, profiles, figures of ``--plot``).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


@contextlib.contextmanager
def atomic_write(path, mode: str = "w", encoding: str | None = "utf-8", newline: str | None = None):
    """``with atomic_write(p) as f: f.write(...)`` — p appears complete or not at all."""
    path = Path(path)
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or ".")
    try:
        binary = "b" in mode
        with os.fdopen(handle, mode, encoding=None if binary else encoding,
                       newline=None if binary else newline) as stream:
            yield stream
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temporary)
        raise


def write_text_atomic(path, text: str) -> None:
    with atomic_write(path) as stream:
        stream.write(text)
