"""Microsoft indoor-location competition 2020, site 2 floor 4: a phone carried along surveyed paths.

Source: github location-competition/indoor-location-competition-20 (MIT), 13 path files of
``site2/F4``. Each file: tab-separated ``unix_ms  TYPE_*  values``; we keep
``TYPE_ACCELEROMETER`` [m/s²], ``TYPE_GYROSCOPE`` [rad/s], ``TYPE_MAGNETIC_FIELD`` (calibrated, µT)
and the ground-truth ``TYPE_WAYPOINT`` x, y [m] on the floor map. The trace format is read by
:mod:`pdr_lib.io.importers.ms_indoor` (the same reader ``pdr import`` uses); this module adds the data
set's provenance and checks that the three sensors line up row by row.

Axis mapping: Android's device frame (x right, y toward the top of the screen, z out of the
screen) for a phone held flat in front of the body, top forward: ``x_fwd = y``, ``y_left = −x``,
``z_up = z`` (a proper rotation). The floor map's x, y are the map's own axes, not east/north.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from pdr_lib.datasets import write_set
from pdr_lib.io.importers.ms_indoor import parse_trace
from pdr_lib.io.placement import phone_to_body
from pdr_lib.io.recording import Recording

SOURCE = ("location-competition/indoor-location-competition-20, site2/F4 path_data_files "
          "(commit 8ab177cd7be2700442714b7d13fa452bedc685f5)")
ATTRIBUTION = ("Microsoft Research / indoor location competition 2020 sample data, MIT licence; "
               "converted to the pdr_lib recording format (axes remapped, waypoints as checkpoints).")
SENSORS = {"TYPE_ACCELEROMETER": ("ax", "ay", "az"), "TYPE_GYROSCOPE": ("gx", "gy", "gz"),
           "TYPE_MAGNETIC_FIELD": ("mx", "my", "mz")}


def convert_file(path: Path) -> Recording:
    events, waypoints = parse_trace(path)
    stamps = events["TYPE_ACCELEROMETER"][:, 0]
    for kind, rows in events.items():
        # The three sensors are logged together: one row each per timestamp, in the same order.
        if len(rows) != len(stamps) or not np.array_equal(rows[:, 0], stamps):
            raise ValueError(f"{path.name}: {kind} events do not line up with the accelerometer's")
    keep = np.concatenate([[True], np.diff(stamps) > 0])
    t0 = stamps[0]
    columns = {"t": (stamps[keep] - t0) / 1000.0}
    for kind, names in SENSORS.items():
        device = events[kind][keep, 1:4]
        body = phone_to_body(device, "front")
        columns.update({name: body[:, i] for i, name in enumerate(names)})
    checkpoints = [{"t": round((w[0] - t0) / 1000.0, 3), "x": round(w[1], 4), "y": round(w[2], 4)}
                   for w in waypoints]
    meta = {
        "name": path.stem,
        "source": f"{SOURCE}, file {path.name}",
        "licence": "MIT",
        "attribution": ATTRIBUTION,
        "placement": "phone held flat in front of the body",
        "device": "OPPO PBCM10 (BMI160 accelerometer and gyroscope, AK09911 magnetometer)",
        "units": {"acc": "m/s^2", "gyr": "rad/s", "mag": "uT (Android-calibrated)"},
        "axis_mapping": "x_fwd = device y, y_left = -device x, z_up = device z (phone flat, top forward)",
        "map_frame": "floor-map metres of site2/F4; the map's axes, not east/north",
        "conversion_repairs": [f"dropped {int((~keep).sum())} rows repeating the previous timestamp"]
        * bool((~keep).sum()),
        "truth": {"reference": "surveyed waypoints (TYPE_WAYPOINT) on the floor map",
                  "checkpoints": checkpoints},
    }
    return Recording(pd.DataFrame(columns), meta)


def convert(source: Path, out: Path) -> list[Path]:
    root = Path(source) / "ms-indoor-site2-f4"
    paths = sorted((root / "path_data_files").glob("*.txt"))
    recordings = [convert_file(p) for p in paths]
    return write_set(Path(out) / "ms-indoor", recordings, [p.stem for p in paths], datacard(recordings),
                     [root / "LICENSE"])


def timing_summary(recordings) -> str:
    """What the files hold, in time: rows, durations, each file's mean rate and every interval
    that occurs (the phone's own millisecond stamps, kept as they are: nothing is resampled)."""
    rows = [len(r.t) for r in recordings]
    durations = [float(r.t[-1] - r.t[0]) for r in recordings]
    rates = [(n - 1) / d for n, d in zip(rows, durations)]
    intervals = np.round(np.concatenate([np.diff(r.t) for r in recordings]) * 1000.0).astype(int)
    values, counts = np.unique(intervals, return_counts=True)
    shares = ", ".join(f"{v} ms {100.0 * c / len(intervals):.1f} %" for v, c in zip(values, counts))
    return (f"{len(recordings)} files, {min(rows)}–{max(rows)} rows ({sum(rows)} in all), "
            f"{min(durations):.1f}–{max(durations):.1f} s ({sum(durations):.0f} s in all); each file's "
            f"mean rate {min(rates):.2f}–{max(rates):.2f} Hz; the intervals between rows: {shares} "
            f"(of {len(intervals)})")


def datacard(recordings) -> str:
    return DATACARD.format(timing=timing_summary(recordings))


DATACARD = f"""# Microsoft indoor-location sample (site 2, floor 4) — data card

- **Source:** {SOURCE}: 13 of the floor's 26 path files.
- **Licence:** MIT (`LICENSE` beside this file). Attribution: {ATTRIBUTION}
- **Sensor and placement:** an OPPO PBCM10 phone held flat in front of the walker; accelerometer,
  gyroscope and Android-calibrated magnetometer, logged together at about 50 Hz.
- **Timing:** the phone's own timestamps (ms), kept as they are — nothing is resampled or
  filled in. Measured on these files: {{timing}}. No gaps; the rate is not exactly 50 Hz, so
  use `t`, not the row number × 0.02 s (the library reads each file at its mean rate, DEVIATIONS
  D-6.20; 1 / median interval would say 50 Hz).
- **Units:** m/s², rad/s, µT. **Time:** s from the file's first sensor row.
- **Axis mapping:** x_fwd = device y, y_left = −device x, z_up = device z — right for a phone held
  flat with its top pointing forward, which is how the data set describes it.
- **Ground truth:** surveyed waypoints `truth.checkpoints` (`t`, `x`, `y`): positions in metres on
  the floor map, whose axes are the map's own (their angle to north is not given). No step times.
- **Good for:** whole-path dead reckoning against known positions, and how much an indoor magnetic
  field strays (steel, lifts) — the simulator's disturbance sizes.
- **Rebuild:** `make data`.
"""
