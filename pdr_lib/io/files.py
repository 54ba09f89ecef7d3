"""Writing files so that a reader never sees half of one: a temporary file beside it, then a rename.

Two writers of the same path each write their own temporary file; the last rename wins whole, so
the result is one writer's file, never a splice. Used for every file the command line writes
(recordings, sidecars, profiles, figures of ``--plot``). A write that fails (a full disk, a
read-only folder) raises :class:`WriteError` naming the user's path, never the temporary file.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from pathlib import Path


class WriteError(OSError):
    """Writing a file failed; ``filename`` is the path the user named (``cannot write OUT.csv: No space
    left on device``), whatever temporary file the failure happened in."""

    def __str__(self) -> str:
        return f"cannot write {self.filename}: {self.strerror}"


@contextlib.contextmanager
def atomic_write(path, mode: str = "w", encoding: str | None = "utf-8", newline: str | None = None):
    """``with atomic_write(p) as f: f.write(...)`` — p appears complete or not at all.

    An OSError of the write itself (none or the temporary named, as a full disk's) is raised as
    :class:`WriteError` naming ``p``; one naming another file (the caller read something) passes."""
    path = Path(path)
    if path.exists() and not path.is_file():  # a directory, or a device such as /dev/full: never replace
        raise IsADirectoryError(21, "is a directory" if path.is_dir() else "not a regular file", str(path))
    try:
        handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or ".")
    except OSError as error:
        raise WriteError(error.errno, error.strerror or str(error), str(path)) from None
    try:
        os.chmod(temporary, 0o666 & ~_umask())  # mkstemp makes 0600; a written file gets the usual mode
        binary = "b" in mode
        with os.fdopen(handle, mode, encoding=None if binary else encoding,
                       newline=None if binary else newline) as stream:
            yield stream
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException as error:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temporary)
        if isinstance(error, OSError) and not isinstance(error, WriteError) \
                and error.filename in (None, temporary):
            raise WriteError(error.errno, error.strerror or str(error), str(path)) from None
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


@contextlib.contextmanager
def lock_beside(path):
    """An exclusive advisory lock (POSIX ``flock``) for a read-modify-write of ``path``, held on the
    lock file ``.NAME.lock`` beside it: the file itself is replaced by each write (a new inode), so
    a lock on it would not exclude the next writer. The lock file is left in place (removing it
    would let a third writer lock a new one while the second still holds the old)."""
    try:
        import fcntl
    except ImportError:  # not POSIX: each write is still atomic on its own
        yield
        return
    path = Path(path)
    lock = path.with_name(f".{path.name}.lock")
    try:
        descriptor = os.open(lock, os.O_RDWR | os.O_CREAT, 0o666)  # the umask applies
    except OSError as error:
        raise WriteError(error.errno, error.strerror or str(error), str(path)) from None
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX)
        yield
    finally:
        os.close(descriptor)  # closing releases the lock


def write_text_atomic(path, text: str) -> None:
    with atomic_write(path) as stream:
        stream.write(text)


#: The most a small input file may hold — a sidecar, a profile, a fixes, checkpoints or taps file:
#: 16 MB, far above the largest the project writes (a 10 km simulated walk's sidecar); what the
#: largest the project writes holds, and what a 16 MB sidecar costs ``pdr info``: D-0.9.
SMALL_FILE_LIMIT = 16 << 20


class UnreadableFile(ValueError):
    """A file argument that is not a regular file of a readable size. ``reason`` says why, without
    the path, for the callers that put the path in their own form; ``str()`` is
    ``path: the WHAT reason`` ("w.json: the sidecar is a FIFO, not a regular file")."""

    def __init__(self, path, reason: str, what: str = "file"):
        self.path, self.reason, self.what = path, reason, what
        super().__init__(f"{path}: the {what} {reason}")


def open_regular(path, what: str = "file"):
    """``path`` opened for reading in binary, if it is a regular file; else :class:`UnreadableFile`.

    Opened without blocking (a FIFO's open waits for a writer), then checked on the open
    descriptor: a FIFO, a socket or a device (``/dev/zero``, ``/dev/stdin``) is refused instead of
    read for ever, and so is a directory. ``FileNotFoundError`` and ``PermissionError`` pass
    through, for the caller's usual message."""
    try:
        descriptor = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except IsADirectoryError:
        raise UnreadableFile(path, "is a directory, not a regular file", what) from None
    mode = os.fstat(descriptor).st_mode
    if not stat.S_ISREG(mode):
        os.close(descriptor)
        kind = ("a directory" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode)
                else "a socket" if stat.S_ISSOCK(mode) else "a device")
        raise UnreadableFile(path, f"is {kind}, not a regular file", what)
    return os.fdopen(descriptor, "rb")


def read_limited(path, limit: int = SMALL_FILE_LIMIT, what: str = "file") -> bytes:
    """The bytes of the regular file ``path`` (:func:`open_regular`), at most ``limit`` of them:
    a larger file, or one that grows past the limit while read, is :class:`UnreadableFile` instead
    of held in memory. Every small input (sidecar, profile, fixes, checkpoints, taps) is read so."""
    with open_regular(path, what) as stream:
        size = os.fstat(stream.fileno()).st_size
        data = stream.read(limit + 1) if size <= limit else b""
    if size > limit or len(data) > limit:
        held = max(size, len(data))
        raise UnreadableFile(path, f"holds {held:,} bytes, more than the {limit / 2**20:g} MB it may hold",
                             what)
    return data
