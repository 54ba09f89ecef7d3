"""Microsoft indoor-location competition 2020 path traces (one ``.txt`` per walked path).

Tab-separated lines ``unix_time_ms  TYPE_*  values…``; lines starting with ``#`` are metadata
(``#\\tSiteID:…``, ``#\\tFloorName:…``, ``#\\tstartTime:…``). Used here: ``TYPE_ACCELEROMETER``
[m/s²], ``TYPE_GYROSCOPE`` [rad/s], ``TYPE_MAGNETIC_FIELD`` (calibrated, µT), each ``x y z``
(+ accuracy) in Android's phone frame, and ``TYPE_WAYPOINT`` ``x y`` [m] — the surveyed positions on
the floor map, which become ``truth.checkpoints`` (the map's own axes, not east/north). Wi-Fi,
beacons and the uncalibrated/rotation-vector sensors are skipped.

The data set's phones were held flat in front of the walker, top edge forward
(:data:`pdr_lib.io.placement.PHONE_TO_BODY`). The app logs the three inertial sensors together, one
row each per timestamp; when they line up, they are used as they are (no interpolation).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pdr_lib.io.format import RecordingError
from pdr_lib.io.importers._common import Export, Streams

NAME = "ms-indoor"
SENSORS = {"TYPE_ACCELEROMETER": "acc", "TYPE_GYROSCOPE": "gyr", "TYPE_MAGNETIC_FIELD": "mag"}


def looks_like(export: Export, first_text: str | None) -> bool:
    if not export.is_single_file or first_text is None:
        return False
    lines = first_text.splitlines()
    return any(line.startswith("#\tSiteID") for line in lines[:3]) or \
        any("\tTYPE_ACCELEROMETER\t" in line or "\tTYPE_WAYPOINT\t" in line for line in lines)


def parse_trace(path, text: str | None = None) -> tuple[dict[str, np.ndarray], list[list[float]]]:
    """Per sensor kind ``(n, 4)`` rows ``unix_ms, x, y, z`` (phone frame) and the waypoints ``[ms, x, y]``."""
    path = Path(path)
    events = {kind: [] for kind in SENSORS}
    waypoints = []
    lines = text.splitlines() if text is not None else path.read_text(encoding="utf-8").splitlines()
    for n, line in enumerate(lines, start=1):
        parts = line.rstrip("\n").split("\t")
        if len(parts) < 4 or line.startswith("#"):
            continue
        try:
            if parts[1] in events:
                values = [float(v) for v in parts[:1] + parts[2:5]]
                events[parts[1]].append(values)
            elif parts[1] == "TYPE_WAYPOINT":
                values = [float(v) for v in parts[:1] + parts[2:4]]
                waypoints.append(values)
            else:
                continue
        except ValueError:
            raise RecordingError(path, f"{parts[1]} line holds a value that is not a number",
                                 line=n) from None
        if not np.isfinite(values).all():  # 'nan' parses, and would be written as it is
            raise RecordingError(path, f"{parts[1]} line holds a value that is not finite", line=n)
    return {kind: np.array(rows).reshape(-1, 4) for kind, rows in events.items()}, waypoints


def read(export: Export) -> Streams:
    name = export.names[0]
    events, waypoints = parse_trace(export.where(name), export.read_text(name))
    acc = events["TYPE_ACCELEROMETER"]
    if len(acc) < 2:
        raise RecordingError(export.where(name), "fewer than two TYPE_ACCELEROMETER lines")
    streams = {SENSORS[kind]: (rows[:, 0] / 1000.0, rows[:, 1:4])
               for kind, rows in events.items() if len(rows) >= 2}
    checkpoints = [{"t": w[0] / 1000.0, "x": round(w[1], 4), "y": round(w[2], 4)} for w in waypoints]
    meta = {"source_format": "Microsoft indoor-location 2020 path trace",
            "units": {"acc": "m/s^2", "gyr": "rad/s", "mag": "uT (Android-calibrated)"},
            "map_frame": "floor-map metres; the map's axes, not east/north"}
    if checkpoints:
        meta["truth"] = {"reference": "surveyed waypoints (TYPE_WAYPOINT) on the floor map"}
    return Streams(acc=streams["acc"], gyr=streams.get("gyr"), mag=streams.get("mag"), meta=meta,
                   checkpoints=checkpoints)
