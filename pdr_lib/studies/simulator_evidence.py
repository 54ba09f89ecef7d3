"""Measurements on real data that size the simulator's effects (evidence notebook 07).

* :func:`belt_lean` — the mounting tilt of a real lower-back sensor (mobgap, standing still);
* :func:`still_noise` — the sample-to-sample noise of a real accelerometer standing still;
* :func:`ellipse_distortions` — hard/soft-iron size of a raw magnetometer board turned in circles
  (magcal-bugplus; ch. 4.3's percentile method: centre offset / radius and axis ratio);
* :func:`indoor_field_deviations` — how far an indoor field's magnitude strays from its median
  along surveyed paths (the Microsoft indoor-location sample, phone magnetometer, µT).

Units: degrees, m/s², µT, ratios. The two magnetometer sets are read from their shipped copies in
``data/magcal/circles/`` and ``data/ms-indoor/`` (converted by ``python -m pdr_lib.datasets``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from pdr_lib.io.recording import read_recording
from pdr_lib.paths import DATA


def _standing(recording) -> np.ndarray:
    """Samples before the first reference bout, less half a second (the datacard's 'standing')."""
    first = min(b["start"] for b in recording.truth["walking_bouts"])
    return recording.acc[recording.t < first - 0.5]


def belt_lean(recording) -> tuple[float, float]:
    """(pitch, roll) [deg] of the sensor standing still, from the mean specific force."""
    f = _standing(recording).mean(axis=0)
    return (float(np.degrees(np.arctan2(f[0], np.hypot(f[1], f[2])))),
            float(np.degrees(np.arctan2(f[1], f[2]))))


def still_noise(recording) -> float:
    """White-noise σ [m/s²] standing still: std of first differences / √2, vertical axis (an upper
    bound: body sway is in it too)."""
    az = _standing(recording)[:, 2]
    return float(np.std(np.diff(az)) / np.sqrt(2))


def ellipse_distortions(folder: Path | None = None) -> pd.DataFrame:
    """Per calibration circle: samples, centre offset / mean radius, x/y axis ratio (5–95 % extents)."""
    folder = Path(folder or DATA / "magcal" / "circles")
    rows = []
    for raw in sorted(folder.glob("calib_*.csv")):
        data = pd.read_csv(raw)
        lo_x, hi_x = np.percentile(data["mag_x"], [5, 95])
        lo_y, hi_y = np.percentile(data["mag_y"], [5, 95])
        radius_x, radius_y = (hi_x - lo_x) / 2, (hi_y - lo_y) / 2
        offset = np.hypot((hi_x + lo_x) / 2, (hi_y + lo_y) / 2)
        rows.append({"circle": raw.stem, "samples": len(data),
                     "offset_per_radius": offset / ((radius_x + radius_y) / 2),
                     "axis_ratio": max(radius_x, radius_y) / min(radius_x, radius_y)})
    return pd.DataFrame(rows)


def indoor_field_deviations(folder: Path | None = None) -> pd.DataFrame:
    """Per indoor path: median |B| [µT] and the largest deviation of |B| from it [µT]."""
    folder = Path(folder or DATA / "ms-indoor")
    rows = []
    for path in sorted(folder.glob("*.csv")):
        magnitude = np.linalg.norm(read_recording(path).samples[["mx", "my", "mz"]].to_numpy(), axis=1)
        median = float(np.median(magnitude))
        rows.append({"path": path.stem, "samples": len(magnitude), "median_uT": median,
                     "max_deviation_uT": float(np.max(np.abs(magnitude - median)))})
    return pd.DataFrame(rows)
