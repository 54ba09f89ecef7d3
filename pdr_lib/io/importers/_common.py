"""Shared steps of the importers: put every sensor on the accelerometer's clock, map the frame.

Each importer reads its app's files into :class:`Streams` — per sensor, times [s] on one common
clock and values in the app's phone frame (Android convention, :mod:`pdr_lib.io.placement`) — and
:func:`to_recording` turns them into a :class:`~pdr_lib.io.recording.Recording`:

* the accelerometer's own timestamps become ``t`` (irregular phone timestamps are kept, as the
  recording format allows; the methods that need a uniform rate resample and say so);
* rows repeating the previous accelerometer timestamp are dropped and counted;
* gyroscope, magnetometer and the app's orientation are linearly interpolated onto those times
  (the heading on the unit circle); samples outside the span every imported sensor covers are cut,
  and counted — a sensor that starts late is never extrapolated;
* the phone frame is mapped to the body frame for a phone held in front, or kept
  (``placement``, :func:`pdr_lib.io.placement.phone_to_body`).

Every table's time axis and units are checked before that (:func:`check_time_axis`,
:func:`seconds_from`, :func:`checked_units`): a time that is empty, not finite, going backwards or
jumping by more than :data:`MAX_GAP_S` is refused naming the file, line and column; a unit that the
magnitudes give away (g or mg instead of m/s², ms/µs/ns instead of s, deg/s instead of rad/s,
gauss/mG/nT instead of µT) is converted and the conversion stated; acceleration without gravity is
refused with its name (:class:`GravityFreeError`), never "multiply by 9.80665". So ``pdr import``
never writes what ``pdr`` would refuse (:func:`check_importable` is the last check).

Every repair is written to the sidecar's ``import_repairs`` list, so nothing is silent.
"""

from __future__ import annotations

import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from pdr_lib.conventions import heading_from_east_north, heading_from_magnetometer, wrap_degrees
from pdr_lib.io.files import UnreadableFile, open_regular, read_limited
from pdr_lib.io.format import RecordingError
from pdr_lib.io.placement import AXIS_MAPPING, phone_to_body
from pdr_lib.io.recording import Recording
from pdr_lib.io.validate import printable
from pdr_lib.signal.filters import gravity_estimate

#: Standard gravity [m/s²] (the apps' own "g").
G = 9.80665
#: A table whose time jumps forward by more than this [s] between two samples is refused: a broken
#: timestamp (one 1e300 among a magnetometer's rows) would otherwise stretch the interpolation.
MAX_GAP_S = 10.0
#: Time units told apart by the median sample interval: a phone sensor runs at 5 Hz to 2 kHz, so its
#: interval lies in [0.5 ms, 0.5 s] and each unit's range is a factor 1000 from the next.
TIME_UNITS = (("s", 1.0), ("ms", 1e-3), ("µs", 1e-6), ("ns", 1e-9))
TIME_INTERVAL_S = (0.5e-3, 0.5)
#: Median |a| ranges [unit's own numbers] of acceleration with gravity, per unit, and the factor to m/s².
ACC_UNITS = (("m/s²", (4.0, 20.0), 1.0), ("g", (0.4, 2.0), G), ("mg", (400.0, 2000.0), G / 1000.0))
#: Gravity-free when the mean vector is below this share of the median magnitude (with gravity the
#: mean vector of a walk stays near g, measured on the real exports: DEVIATIONS D-9.4).
GRAVITY_FREE_SHARE = 0.3
#: A 99th percentile of |ω| above this [rad/s] is not a walk in rad/s (1150°/s): the rates are deg/s.
#: What data/'s recordings with a gyroscope give, in rad/s and in deg/s: D-9.4. (A phone lying still
#: is not told apart: its rates are small in either unit.)
MAX_WALK_RATE = 20.0
#: Median |B| ranges [unit's own numbers] of the Earth's field (25-65 µT, indoors 5-200), per unit.
MAG_UNITS = (("µT", (5.0, 200.0), 1.0), ("gauss", (0.05, 2.0), 100.0), ("mG", (200.0, 2000.0), 0.1),
             ("nT", (5000.0, 200000.0), 1e-3))


#: The app's heading further than this from the magnetometer's [deg] is not used: above the largest
#: offset seen on a real export, below the iOS yaw read in the wrong frame (D-9.3).
MAX_APP_HEADING_DIFF_DEG = 45.0


class GravityFreeError(RecordingError):
    """Acceleration with gravity removed ("linear acceleration"): the vertical cannot be found."""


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
    #: Where each sensor came from (``"acc"`` → ``"export.zip:Accelerometer.csv"``), for messages.
    sources: dict = field(default_factory=dict)
    #: Units the user stated (``--units``): ``{"acc": "g", "gyr": "deg/s", "mag": "uT"}``.
    stated_units: dict = field(default_factory=dict)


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
    streams = checked_units(streams, path, repairs)
    t_acc, acc = (np.asarray(a, float) for a in streams.acc)
    keep = np.concatenate([[True], np.diff(t_acc) > 0])
    if not keep.all():
        repairs.append(f"dropped {int((~keep).sum())} accelerometer samples repeating the previous timestamp")
        t_acc, acc = t_acc[keep], acc[keep]
    if len(t_acc) < 2:
        raise RecordingError(streams.sources.get("acc", path), "fewer than two accelerometer samples with "
                                                               "distinct times")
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
    if "heading" in columns and "mx" in columns:
        _check_app_heading(columns, meta_out := {}, repairs, placement)
    else:
        meta_out = {}
    for name in others:
        n = len(others[name][0])
        repairs.append(f"interpolated {n} {name} samples onto the {len(t_acc)} accelerometer times")
    meta = dict(streams.meta)
    meta.pop("gravity_hint", None)
    meta.update(meta_out)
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


def check_time_axis(t, where, column: str, lines=None) -> np.ndarray:
    """``t`` [s] of one table, refused (file, line, column) when a cell is empty or not finite, when it
    goes backwards or when it jumps forward by more than :data:`MAX_GAP_S`; ``lines[i]`` is the file
    line of ``t[i]`` (default: the header, then one line a sample)."""
    t = np.asarray(t, float)
    lines = np.arange(len(t)) + 2 if lines is None else np.asarray(lines)
    bad = np.flatnonzero(~np.isfinite(t))
    if len(bad):
        raise RecordingError(where, "empty or non-numeric time", line=int(lines[bad[0]]), column=column)
    if len(t) < 2:
        raise RecordingError(where, f"fewer than two samples ({len(t)})")
    dt = np.diff(t)
    jumps = np.flatnonzero(dt > MAX_GAP_S)
    backwards = np.flatnonzero(dt < 0)
    if len(jumps) and (not len(backwards) or jumps[0] < backwards[0]):
        i = int(jumps[0])
        raise RecordingError(where, f"time jumps by {dt[i]:.6g} s (from {t[i]:.6g} to {t[i + 1]:.6g}), more "
                                    f"than {MAX_GAP_S:g} s: a broken timestamp or a paused recording",
                             line=int(lines[i + 1]), column=column)
    if len(backwards):
        i = int(backwards[0])
        raise RecordingError(where, f"time goes backwards ({t[i + 1]:.6g} after {t[i]:.6g})",
                             line=int(lines[i + 1]), column=column)
    return t


def time_unit(t, where, column: str) -> str:
    """The unit ("s", "ms", "µs", "ns") whose median sample interval lies in :data:`TIME_INTERVAL_S`
    (a phone at 5 Hz to 2 kHz); "s" when every time is equal (refused later by the time-axis check)."""
    steps = np.diff(np.asarray(t, float))
    steps = steps[steps > 0]
    if not len(steps):
        return "s"
    median = float(np.median(steps))
    low, high = TIME_INTERVAL_S
    found = [unit for unit, f in TIME_UNITS if low <= median * f <= high]
    if not found:
        raise RecordingError(where, f"median interval {median:g} between samples fits no time unit "
                                    "(s, ms, µs or ns) of a phone sensor at 5 Hz to 2 kHz", column=column)
    return found[0]


def seconds_from(t, where, column: str, stated: str | None = None) -> tuple[np.ndarray, str | None]:
    """Times in seconds and the repair that converted them (``None`` if they were seconds).

    ``stated`` ("s", "ms", "us"/"µs", "ns") is used as given (an export's other tables take the
    accelerometer's unit: a 1 Hz sensor's spacing alone would read as ms); otherwise
    :func:`time_unit`."""
    t = np.asarray(t, float)
    bad = np.flatnonzero(~np.isfinite(t))
    if len(bad):
        raise RecordingError(where, "empty or non-numeric time", line=int(bad[0]) + 2, column=column)
    unit = time_unit(t, where, column) if stated is None else stated.replace("us", "µs")
    factor = dict(TIME_UNITS)[unit]
    if factor == 1.0:
        return t, None
    return t * factor, f"{where}: column '{column}' read as {unit} and converted to s"


def _median_norm(values: np.ndarray) -> tuple[float, float]:
    """Median |v| and |mean vector| of (n, 3) values."""
    return float(np.median(np.linalg.norm(values, axis=1))), float(np.linalg.norm(values.mean(axis=0)))


def acceleration_in_ms2(values, where, stated: str | None = None,
                        hint: str = "") -> tuple[np.ndarray, str | None]:
    """Specific force in m/s² and the repair that converted it; g and mg recognised by the median |a|.

    Refused: gravity-free acceleration (:class:`GravityFreeError`, ``hint`` says where the table
    with gravity is) and magnitudes that fit no unit."""
    values = np.asarray(values, float)
    if stated is not None:
        factor = {"m/s2": 1.0, "m/s^2": 1.0, "m/s²": 1.0, "g": G, "mg": G / 1000.0}[stated]
        values = values * factor
    median, mean = _median_norm(values)
    if mean < GRAVITY_FREE_SHARE * max(median, 1e-12):
        advice = f": {hint}" if hint else ""
        raise GravityFreeError(where, f"gravity-free (linear) acceleration: its mean vector is {mean:.3g}, "
                                      f"its median |a| {median:.3g} (with gravity both are ≈ 9.81 m/s² or "
                                      f"1 g); pdr needs the acceleration with gravity{advice}")
    if stated is not None:
        return values, (f"{where}: acceleration converted from {stated} to m/s² as stated"
                        if factor != 1 else None)
    converted = _by_median_norm(values, median, ACC_UNITS, where, "acceleration", "|a|", "m/s²")
    if converted is not None:
        return converted
    raise RecordingError(where, f"median |a| is {median:.3g}: neither m/s² (≈ 9.81), g (≈ 1) nor mg (≈ 1000) "
                                "of an acceleration with gravity")


def _by_median_norm(values, median, units, where, quantity, symbol, target):
    """``(values in the target unit, repair or None)`` by the first unit of ``units`` (name, (low, high),
    factor) whose range holds the median norm; None when none does."""
    for unit, (low, high), factor in units:
        if low <= median <= high:
            if factor == 1.0:
                return values, None
            return values * factor, (f"{where}: {quantity} read as {unit} (median {symbol} {median:.3g}) and "
                                     f"converted to {target} (×{factor:g})")
    return None


def rate_in_rad_s(values, where, stated: str | None = None) -> tuple[np.ndarray, str | None]:
    """Angular rate in rad/s and the repair that converted it (deg/s when |ω| is beyond a walk's)."""
    values = np.asarray(values, float)
    if stated is not None:
        factor = {"rad/s": 1.0, "deg/s": np.pi / 180.0, "°/s": np.pi / 180.0}[stated]
        return values * factor, (f"{where}: angular rate converted from {stated} to rad/s as stated"
                                 if factor != 1 else None)
    p99 = float(np.percentile(np.linalg.norm(values, axis=1), 99))
    if p99 <= MAX_WALK_RATE:
        return values, None
    return np.radians(values), (f"{where}: angular rate read as deg/s (99th percentile |ω| {p99:.3g}, beyond "
                                f"{MAX_WALK_RATE:g} rad/s) and converted to rad/s")


def field_in_ut(values, where, stated: str | None = None) -> tuple[np.ndarray, str | None]:
    """Magnetic field in µT and the repair that converted it (gauss, mG, nT by the median |B|)."""
    values = np.asarray(values, float)
    if stated is not None:
        factor = {"uT": 1.0, "µT": 1.0, "gauss": 100.0, "G": 100.0, "mG": 0.1, "nT": 1e-3}[stated]
        return values * factor, (f"{where}: magnetic field converted from {stated} to µT as stated"
                                 if factor != 1 else None)
    median = _median_norm(values)[0]
    converted = _by_median_norm(values, median, MAG_UNITS, where, "magnetic field", "|B|", "µT")
    if converted is not None:
        return converted
    raise RecordingError(where, f"median |B| is {median:.3g}: not the Earth's field in µT (25-65), gauss "
                                "(0.25-0.65), mG or nT")


def checked_units(streams: Streams, path, repairs: list[str]) -> Streams:
    """``streams`` with each sensor's units checked and converted (repairs appended); see the module."""
    where = {k: streams.sources.get(k, str(path)) for k in ("acc", "gyr", "mag")}
    stated = streams.stated_units
    t, acc = streams.acc
    acc, note = acceleration_in_ms2(acc, where["acc"], stated.get("acc"),
                                    streams.meta.get("gravity_hint", ""))
    out = Streams(acc=(t, acc), gyr=streams.gyr, mag=streams.mag, orientation=streams.orientation,
                  meta=streams.meta, checkpoints=streams.checkpoints, repairs=streams.repairs,
                  sources=streams.sources, stated_units=stated)
    notes = [note]
    if streams.gyr is not None:
        values, note = rate_in_rad_s(streams.gyr[1], where["gyr"], stated.get("gyr"))
        out.gyr = (streams.gyr[0], values)
        notes.append(note)
    if streams.mag is not None:
        values, note = field_in_ut(streams.mag[1], where["mag"], stated.get("mag"))
        out.mag = (streams.mag[0], values)
        notes.append(note)
    repairs.extend(n for n in notes if n)
    return out


def check_importable(recording: Recording, path) -> None:
    """Refuse (one line naming the export) a converted recording that ``pdr`` itself would refuse:
    the checks :func:`pdr_lib.io.recording.read_recording` makes of a file, made before it is written."""
    from pdr_lib.io.validate import ValidationError, check_columns, check_rate, check_sidecar

    samples = recording.samples
    values = samples.to_numpy(dtype=float)
    if not np.isfinite(values).all():
        row, col = np.argwhere(~np.isfinite(values))[0]
        raise RecordingError(path, f"the converted recording would hold a non-finite {samples.columns[col]}"
                                   f" at sample {row + 1}")
    try:
        check_sidecar(recording.meta)
        check_rate(recording.timing()["median_interval_s"], recording.meta.get("rate_hz"))
        check_columns({name: samples[name].to_numpy() for name in samples.columns}, recording.meta)
    except ValidationError as error:
        where = f", column '{error.field}'" if error.field else ""
        raise RecordingError(path, f"the converted recording would be refused by pdr{where}: "
                                   f"{error}") from None
    if not np.all(np.diff(recording.t) > 0):
        raise RecordingError(path, "the converted recording's time is not strictly increasing")


def _check_app_heading(columns: dict, meta: dict, repairs: list[str], placement: str) -> None:
    """The app's heading against the tilt-compensated magnetometer of the same export: the median
    difference goes to the sidecar; beyond :data:`MAX_APP_HEADING_DIFF_DEG` the app's column is
    dropped (said), so the tracker uses the magnetometer instead of a rotated compass."""
    acc = np.column_stack([columns[a] for a in ("ax", "ay", "az")])
    mag = np.column_stack([columns[m] for m in ("mx", "my", "mz")])
    if placement != "front":  # the app's heading is the top edge's: compare with the top edge's
        acc, mag = phone_to_body(acc, "front"), phone_to_body(mag, "front")
    fs = 1.0 / max(np.median(np.diff(columns["t"])), 1e-3)
    gravity = gravity_estimate(acc, fs, 1.0)  # a 1 s moving mean of the specific force
    difference = np.radians(columns["heading"] - heading_from_magnetometer(mag, gravity))
    median = float(np.degrees(np.angle(np.median(np.cos(difference)) + 1j * np.median(np.sin(difference)))))
    meta["app_heading_minus_magnetometer_deg"] = round(median, 1)
    if abs(median) > MAX_APP_HEADING_DIFF_DEG:
        for name in ("heading", "pitch", "roll"):
            columns.pop(name, None)
        repairs.append(f"dropped the app's heading, pitch and roll: its heading is {median:+.0f}° from the "
                       "magnetometer's (a frame this importer does not know); the magnetometer gives the "
                       "heading")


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
    through a regular-file check and :data:`EXPORT_FILE_LIMIT` (:func:`pdr_lib.io.files.read_limited`;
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
