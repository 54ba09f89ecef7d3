"""A generic phone CSV: one table with a time column and three acceleration columns (comma or semicolon).

For a student's own logger, or any app not listed. The columns are found by their header names
(:data:`NAMES`: ``t``/``time``/``timestamp``, ``ax``/``acc_x``/``accX``/``Acceleration x`` …, and the
same for the gyroscope ``gx``/``gyro_x`` … and magnetometer ``mx``/``mag_x`` …; case, spaces, ``_``
and units in brackets are ignored), or named with ``pdr import FILE --columns t=Time,ax=AccX,...``.
Units come from ``--units`` (``t=ms,acc=g,gyr=deg/s,mag=uT``), else from the header's brackets
(``"AccX (g)"``, ``"t [ms]"``), else from the magnitudes (:mod:`pdr_lib.io.importers._common`: m/s² vs g
by the median |a|, s vs ms vs µs vs ns by the median interval, rad/s vs deg/s, µT vs gauss/mG) —
every conversion stated in the sidecar's ``import_repairs``. The frame is taken to be Android's
phone frame (x right, y top, z out of the screen, specific force: flat reads +9.81 on z); a file
with iOS's opposite sign (flat reads −9.81) is refused by the frame check (``pdr info`` would read
the walk upside down), with the fix named.
"""

from __future__ import annotations

import re

import numpy as np

from pdr_lib.io.format import RecordingError
from pdr_lib.io.importers._common import Export, Streams, check_time_axis, seconds_from
from pdr_lib.io.importers._table import read_table, sniff_delimiter

NAME = "generic-csv"
#: Header names (lower case, letters and digits only) per recording column.
NAMES = {
    "t": ("t", "time", "times", "timestamp", "timestamps", "seconds", "secondselapsed", "elapsed",
          "elapsedtime", "times", "timesec", "ts"),
    **{f"a{a}": (f"a{a}", f"acc{a}", f"accel{a}", f"acceleration{a}", f"accelerometer{a}", f"acce{a}",
                 f"accelerationwithg{a}", f"{a}acc", f"{a}") for a in "xyz"},
    **{f"g{a}": (f"g{a}", f"gyr{a}", f"gyro{a}", f"gyroscope{a}", f"w{a}", f"omega{a}", f"rot{a}",
                 f"rotationrate{a}", f"angularvelocity{a}") for a in "xyz"},
    **{f"m{a}": (f"m{a}", f"mag{a}", f"magn{a}", f"magnetometer{a}", f"magneticfield{a}", f"b{a}")
       for a in "xyz"},
}
#: Unit words in a header's brackets → the unit names of ``--units``.
HEADER_UNITS = {"s": "s", "sec": "s", "ms": "ms", "us": "us", "µs": "us", "ns": "ns",
                "m/s^2": "m/s2", "m/s2": "m/s2", "m/s²": "m/s2", "ms^-2": "m/s2", "g": "g", "mg": "mg",
                "rad/s": "rad/s", "deg/s": "deg/s", "°/s": "deg/s", "dps": "deg/s",
                "ut": "uT", "µt": "uT", "gauss": "gauss", "nt": "nT"}
UNIT_CHOICES = {"t": ("s", "ms", "us", "ns"), "acc": ("m/s2", "g", "mg"), "gyr": ("rad/s", "deg/s"),
                "mag": ("uT", "gauss", "mG", "nT")}
_BRACKETS = re.compile(r"[\(\[]([^\)\]]*)[\)\]]")


def key(name: str) -> str:
    """A header cell as matched: units in brackets dropped, lower case, letters and digits only."""
    return re.sub(r"[^0-9a-zµ]", "", _BRACKETS.sub("", name).lower())


def header_unit(name: str, kind: str) -> str | None:
    """The unit in a header's brackets, as a ``--units`` choice of ``kind`` (None if there is none)."""
    found = _BRACKETS.search(name)
    if not found:
        return None
    word = found.group(1).strip()
    if kind == "mag" and word.lower() in ("mg", "g"):  # a field's mG / G, not milli-g / g
        return "mG" if word.lower() == "mg" else "gauss"
    unit = HEADER_UNITS.get(word.lower())
    return unit if unit in UNIT_CHOICES[kind] else None


def match_columns(header: list[str]) -> dict[str, str]:
    """Recording column → header name, for the names of :data:`NAMES` present (first match wins)."""
    keys = [key(h) for h in header]
    found = {}
    for column, names in NAMES.items():
        for name in names:
            if name in keys and header[keys.index(name)] not in found.values():
                found[column] = header[keys.index(name)]
                break
    # a bare x, y, z means acceleration only when no gyro/magnetometer naming claims the table
    return found


def looks_like(export: Export, first_text: str | None) -> bool:
    if not export.is_single_file or not first_text:
        return False
    line = first_text.lstrip().splitlines()[0] if first_text.strip() else ""
    header = [c.strip().strip('"') for c in line.split(sniff_delimiter(line))]
    found = match_columns(header)
    return {"t", "ax", "ay", "az"} <= set(found) and len(first_text.splitlines()) > 1


def parse_columns(text: str) -> dict[str, str]:
    """``--columns t=Time,ax=AccX,…`` → ``{"t": "Time", "ax": "AccX", …}``; one line when malformed."""
    mapping = {}
    for part in text.split(","):
        name, sep, header = part.partition("=")
        name = name.strip()
        if not sep or name not in NAMES or not header.strip():
            raise ValueError(f"--columns: expected NAME=HEADER pairs with NAME one of {', '.join(NAMES)}, "
                             f"got {part.strip()!r}")
        mapping[name] = header.strip()
    missing = [c for c in ("t", "ax", "ay", "az") if c not in mapping]
    if missing:
        raise ValueError(f"--columns: needs t, ax, ay and az (missing {', '.join(missing)})")
    return mapping


def parse_units(text: str) -> dict[str, str]:
    """``--units t=ms,acc=g,gyr=deg/s,mag=uT`` → ``{"t": "ms", "acc": "g", …}``."""
    units = {}
    for part in text.split(","):
        name, sep, unit = (s.strip() for s in part.partition("="))
        if not sep or name not in UNIT_CHOICES or unit not in UNIT_CHOICES[name]:
            choices = "; ".join(f"{k}={'|'.join(v)}" for k, v in UNIT_CHOICES.items())
            raise ValueError(f"--units: expected pairs such as t=ms,acc=g ({choices}), got {part.strip()!r}")
        units[name] = unit
    return units


def read(export: Export, columns: dict[str, str] | None = None,
         units: dict[str, str] | None = None) -> Streams:
    name = export.names[0]
    where = export.where(name)
    header, rows = read_table(export.read_text(name), where)
    found = match_columns(header) if columns is None else {}
    if columns is not None:
        for column, wanted in columns.items():
            if wanted not in header:
                raise RecordingError(where, f"--columns {column}={wanted}: no such column (header is "
                                            f"{', '.join(header)})", line=1)
            found[column] = wanted
    for needed in ("t", "ax", "ay", "az"):
        if needed not in found:
            raise RecordingError(where, f"no {needed} column found (header is {', '.join(header)}): name the "
                                        "columns with --columns t=...,ax=...,ay=...,az=...", line=1)
    units = dict(units or {})
    for kind, first in (("t", "t"), ("acc", "ax"), ("gyr", "gx"), ("mag", "mx")):
        if kind not in units and first in found and header_unit(found[first], kind):
            units[kind] = header_unit(found[first], kind)
    get = {c: rows[:, header.index(h)] for c, h in found.items()}
    repairs = []
    t, note = seconds_from(get["t"], where, found["t"], units.get("t"))
    if note:
        repairs.append(note)
    t = check_time_axis(t, where, found["t"])
    streams = {}
    for kind, prefix in (("acc", "a"), ("gyr", "g"), ("mag", "m")):
        if all(f"{prefix}{a}" in get for a in "xyz"):
            values = np.column_stack([get[f"{prefix}{a}"] for a in "xyz"])
            bad = np.flatnonzero(~np.isfinite(values).all(axis=1))
            if len(bad):
                i = int(bad[0])
                col = next(found[f"{prefix}{a}"] for a in "xyz" if not np.isfinite(get[f"{prefix}{a}"][i]))
                raise RecordingError(where, "empty or non-numeric value", line=i + 2, column=col)
            streams[kind] = (t, values)
    stated = {k: units[k] for k in ("acc", "gyr", "mag") if k in units}
    meta = {"source_format": "generic phone CSV",
            "columns_from": {c: h for c, h in found.items()},
            "units": {"acc": "m/s^2", "gyr": "rad/s", "mag": "uT"},
            "gravity_hint": "export the acceleration with gravity (total acceleration, 'with g'), not the "
                            "linear acceleration"}
    return Streams(acc=streams["acc"], gyr=streams.get("gyr"), mag=streams.get("mag"), meta=meta,
                   repairs=repairs, sources={k: where for k in streams}, stated_units=stated)
