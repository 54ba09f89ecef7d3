"""Shared steps of the importers: put every sensor on the accelerometer's clock, map the frame.

Each importer reads its app's files into :class:`Streams` — per sensor, times [s] on one common
clock and values in the app's phone frame (Android convention, :mod:`pdr_lib.placement`) — and
:func:`to_recording` turns them into a :class:`~pdr_lib.recording.Recording`:

* the accelerometer's own timestamps become ``t`` (irregular phone timestamps are kept, as the
  recording format allows; the methods that need a uniform rate resample and say so);
* rows repeating the previous accelerometer timestamp are dropped and counted;
* gyroscope, magnetometer and the app's orientation are linearly interpolated onto those times
  (the heading on the unit circle); samples outside the span every imported sensor covers are cut,
  and counted — a sensor that starts late is never extrapolated;
* the phone frame is mapped to the body frame for a phone held in front, or kept
  (``placement``, :func:`pdr_lib.placement.phone_to_body`).

Every repair is written to the sidecar's ``import_repairs`` list, so nothing is silent.
"""

from __future__ import annotations

import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..conventions import heading_from_east_north, wrap_degrees
from ..files import UnreadableFile, open_regular, read_limited
from ..placement import AXIS_MAPPING, phone_to_body
from ..recording import Recording, RecordingError
from ..validate import printable


@dataclass
class Streams:
    """One app export: per-sensor ``(t [s], values (n, k))`` in the phone frame, plus metadata."""

    acc: tuple[np.ndarray, np.ndarray]
    gyr: tuple[np.ndarray, np.ndarray] | None = None
    mag: tuple[np.ndarray, np.ndarray] | None = None
    #: The app's own orientation: (t, columns heading, pitch, roll [deg]).
    orientation: tuple[np.ndarray, np.ndarray] | None = None
    meta: dict = field(default_factory=dict)
    checkpoints: list[dict] = field(default_factory=list)
    repairs: list[str] = field(default_factory=list)


def to_recording(streams: Streams, path: Path, placement: str = "front") -> Recording:
    """The recording of ``streams`` (see the module docstring); ``path`` names the source in errors."""
    t_acc, acc = (np.asarray(a, float) for a in streams.acc)
    if len(t_acc) < 2:
        raise RecordingError(path, "fewer than two accelerometer samples")
    order_ok = np.all(np.diff(t_acc) >= 0)
    if not order_ok:
        i = int(np.flatnonzero(np.diff(t_acc) < 0)[0])
        raise RecordingError(path, f"accelerometer time goes backwards at sample {i + 2} "
                                   f"({t_acc[i + 1]:g} s after {t_acc[i]:g} s)")
    repairs = list(streams.repairs)
    keep = np.concatenate([[True], np.diff(t_acc) > 0])
    if not keep.all():
        repairs.append(f"dropped {int((~keep).sum())} accelerometer samples repeating the previous timestamp")
        t_acc, acc = t_acc[keep], acc[keep]
    candidates = (("gyr", streams.gyr), ("mag", streams.mag), ("orientation", streams.orientation))
    others = {name: s for name, s in candidates if s is not None and len(s[0]) >= 2}
    lo = max([t_acc[0]] + [s[0][0] for s in others.values()])
    hi = min([t_acc[-1]] + [s[0][-1] for s in others.values()])
    inside = (t_acc >= lo) & (t_acc <= hi)
    if inside.sum() < 2:
        raise RecordingError(path, "the accelerometer and the other sensors do not overlap in time")
    if not inside.all():
        repairs.append(f"cut {int((~inside).sum())} accelerometer samples outside the span all sensors cover "
                       f"({lo - t_acc[0]:.3f} s at the start, {t_acc[-1] - hi:.3f} s at the end)")
        t_acc, acc = t_acc[inside], acc[inside]
    t0 = float(t_acc[0])
    columns = {"t": t_acc - t0}
    body = phone_to_body(acc, placement)
    columns.update(ax=body[:, 0], ay=body[:, 1], az=body[:, 2])
    for name, prefix in (("gyr", "g"), ("mag", "m")):
        if name in others:
            values = phone_to_body(_interp(t_acc, *others[name]), placement)
            columns.update({f"{prefix}{axis}": values[:, i] for i, axis in enumerate("xyz")})
    if "orientation" in others:
        t_o, o = others["orientation"]
        radians = np.radians(o[:, 0])
        east, north = (np.interp(t_acc, t_o, f(radians)) for f in (np.sin, np.cos))
        columns["heading"] = heading_from_east_north(east, north)
        columns["pitch"] = np.interp(t_acc, t_o, o[:, 1])
        columns["roll"] = np.interp(t_acc, t_o, o[:, 2])
    for name in others:
        n = len(others[name][0])
        repairs.append(f"interpolated {n} {name} samples onto the {len(t_acc)} accelerometer times")
    meta = dict(streams.meta)
    meta["axis_mapping"] = AXIS_MAPPING[placement]
    meta["placement"] = meta.get("placement") or ("phone held in front, top edge forward"
                                                    if placement == "front" else "unknown (phone frame kept)")
    meta["t0_source_clock_s"] = round(t0, 6)  # t = 0 here, on the export's own clock
    meta["import_repairs"] = repairs
    if streams.checkpoints:
        truth = dict(meta.get("truth", {}))
        truth["checkpoints"] = [dict(c, t=round(float(c["t"]) - t0, 4)) for c in streams.checkpoints]
        meta["truth"] = truth
    return Recording(pd.DataFrame(columns), meta, None, [])


def _interp(t: np.ndarray, t_src: np.ndarray, values: np.ndarray) -> np.ndarray:
    values = np.asarray(values, float).reshape(len(t_src), -1)
    keep = np.concatenate([[True], np.diff(t_src) > 0])  # np.interp needs increasing times
    return np.column_stack([np.interp(t, t_src[keep], values[keep, i]) for i in range(values.shape[1])])


def wrap_heading(degrees) -> np.ndarray:
    return wrap_degrees(np.asarray(degrees, float))


#: The most bytes one file of an export may hold (a zip entry once inflated, or a file of a folder):
#: 128 MB, over a day of one sensor at 100 Hz in Sensor Logger's CSV; the importers hold a table
#: as text and rows while they read it, so a zip bomb's 3 GB entry is refused, never inflated.
EXPORT_FILE_LIMIT = 128 << 20
#: Errors a damaged zip raises while an entry is read: bad CRC, a corrupt deflate stream, a
#: truncated archive, an unsupported or encrypted entry.
_ZIP_ERRORS = (zipfile.BadZipFile, zlib.error, EOFError, NotImplementedError, RuntimeError, OSError)


class Export:
    """The files of an export given as a folder, a zip archive, or one file; names relative to it.

    A zip whose entries all sit in one top folder is read as that folder. Every file is read
    through a regular-file check and :data:`EXPORT_FILE_LIMIT` (:func:`pdr_lib.files.read_limited`;
    a zip entry by its inflated size, then read no further than the limit).
    """

    def __init__(self, path):
        self.path = Path(path)
        if not self.path.exists():
            raise RecordingError(self.path, "no such file or folder")
        self._zip = None
        if self.path.is_dir():
            self.names = sorted(str(p.relative_to(self.path)).replace("\\", "/")
                                for p in self.path.rglob("*") if p.is_file())
            self._prefix = ""
            return
        try:  # a FIFO or a device is refused before zipfile opens it (a FIFO would block)
            open_regular(self.path, "export").close()
        except UnreadableFile as error:
            raise RecordingError(self.path, f"the {error.what} {error.reason}") from None
        if zipfile.is_zipfile(self.path):
            try:
                self._zip = zipfile.ZipFile(self.path)
            except _ZIP_ERRORS as error:
                raise RecordingError(self.path, f"a damaged zip archive ({error})") from None
            entries = [n for n in self._zip.namelist() if not n.endswith("/")]
            tops = {n.split("/", 1)[0] for n in entries}
            self._prefix = next(iter(tops)) + "/" if len(tops) == 1 and all("/" in n for n in entries) else ""
            self.names = sorted(n[len(self._prefix):] for n in entries)
        else:
            self.names = [self.path.name]
            self._prefix = None

    @property
    def is_single_file(self) -> bool:
        return self._prefix is None

    def read_text(self, name: str) -> str:
        try:
            if self._prefix is None:
                data = read_limited(self.path, EXPORT_FILE_LIMIT, "export file")
            elif self._zip is not None:
                data = self._read_entry(self._prefix + name)
            else:
                data = read_limited(self.path / name, EXPORT_FILE_LIMIT, "export file")
        except (KeyError, FileNotFoundError):
            raise RecordingError(self.path, f"the export has no file {name!r}") from None
        except UnreadableFile as error:
            raise RecordingError(self.where(name), f"the {error.what} {error.reason}") from None
        try:
            return data.decode("utf-8-sig")
        except UnicodeDecodeError:
            raise RecordingError(self.where(name), "not a UTF-8 text file") from None

    def _read_entry(self, entry: str) -> bytes:
        """One zip entry, inflated no further than :data:`EXPORT_FILE_LIMIT`; a damaged one is one line."""
        info = self._zip.getinfo(entry)  # KeyError: no such entry
        where = f"{self.path}:{entry}"
        if info.file_size > EXPORT_FILE_LIMIT:
            raise RecordingError(where, f"the zip entry inflates to {info.file_size:,} bytes, more than the "
                                        f"{EXPORT_FILE_LIMIT >> 20} MB an export file may hold")
        try:
            with self._zip.open(info) as stream:
                data = stream.read(EXPORT_FILE_LIMIT + 1)
        except _ZIP_ERRORS as error:
            raise RecordingError(where, f"a damaged zip entry ({printable(str(error), 120)})") from None
        if len(data) > EXPORT_FILE_LIMIT:  # a header that understates the size
            raise RecordingError(where, f"the zip entry inflates to more than the {EXPORT_FILE_LIMIT >> 20} "
                                        "MB an export file may hold")
        return data

    def where(self, name: str) -> str:
        return str(self.path) if self._prefix is None else f"{self.path}:{name}"

    def find(self, *candidates: str) -> str | None:
        """The first of ``candidates`` present (matched case-insensitively), else None."""
        lower = {n.lower(): n for n in self.names}
        for name in candidates:
            if name.lower() in lower:
                return lower[name.lower()]
        return None
