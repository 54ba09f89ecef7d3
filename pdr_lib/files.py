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
    if path.exists() and not path.is_file():  # a directory, or a device such as /dev/full: never replace
        raise IsADirectoryError(21, "is a directory" if path.is_dir() else "not a regular file", str(path))
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or ".")
    try:
        os.chmod(temporary, 0o666 & ~_umask())  # mkstemp makes 0600; a written file gets the usual mode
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


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def directory_lock(folder):
    """An exclusive advisory lock on ``folder`` (POSIX ``flock``) while a group of files is written,
    so that concurrent writers of the same group (a walk's CSV, sidecar and truth) do not interleave."""
    try:
        import fcntl
    except ImportError:  # not POSIX: each file is still atomic on its own
        yield
        return
    descriptor = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX)
        yield
    finally:
        os.close(descriptor)  # closing releases the lock


def write_text_atomic(path, text: str) -> None:
    with atomic_write(path) as stream:
        stream.write(text)
