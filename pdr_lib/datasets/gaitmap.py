"""gaitmap example data: IMUs on both feet during a 2 × 20 m walk, with motion-capture gait events.

Source: github mad-lab-fau/gaitmap, folder ``example_data/`` (MIT for files outside
``gaitmap_mad``). ``imu_sample.csv``: two header rows (sensor, axis), index column, acc [m/s²] and
gyr [deg/s] for ``left_sensor`` and ``right_sensor`` at 204.8 Hz, already in gaitmap's sensor frame
(x toward the toes, y left, z up — the project's body frame for a level foot).
``stride_events_sample.csv``: per stride ``foot``, ``ic`` (initial contact) … in sample indices.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from pdr_lib.datasets import write_set
from pdr_lib.io.recording import Recording

SOURCE = "mad-lab-fau/gaitmap example_data (commit 05ad9716161cdfeb4ba9fcb28eb796df0420e48d)"
ATTRIBUTION = ("MaD Lab FAU, gaitmap example data (imu_sample.csv, stride_events_sample.csv), MIT "
               "licence; converted to the pdr_lib recording format (gyr deg/s → rad/s, one file per foot).")
RATE_HZ = 204.8


def convert(source: Path, out: Path) -> list[Path]:
    root = Path(source) / "gaitmap-foot" / "example_data"
    imu = pd.read_csv(root / "imu_sample.csv", header=[0, 1], index_col=0)
    events = pd.read_csv(root / "stride_events_sample.csv")
    t = np.arange(len(imu)) / RATE_HZ
    contacts = {foot: sorted(round(float(i) / RATE_HZ, 4) for i in events.loc[events["foot"] == foot, "ic"])
                for foot in ("left", "right")}
    recordings, names = [], []
    for foot, other in (("left", "right"), ("right", "left")):
        sensor = imu[f"{foot}_sensor"]
        columns = {"t": t}
        columns.update({a: sensor[f"acc_{a[1]}"].to_numpy() for a in ("ax", "ay", "az")})
        columns.update({g: np.deg2rad(sensor[f"gyr_{g[1]}"].to_numpy()) for g in ("gx", "gy", "gz")})
        samples = pd.DataFrame(columns)
        meta = {
            "name": f"{foot}_foot",
            "source": f"{SOURCE}, imu_sample.csv ({foot}_sensor)",
            "licence": "MIT",
            "attribution": ATTRIBUTION,
            "placement": f"{foot} foot (shoe-mounted)",
            "device": "NilsPod IMU",
            "rate_hz": RATE_HZ,
            "units": {"acc": "m/s^2", "gyr": "rad/s"},
            "axis_mapping": "gaitmap sensor frame as shipped: x toward the toes, y left, z up",
            "truth": {"reference": "motion-capture initial contacts (stride_events_sample.csv, column ic)",
                      "step_times": contacts[foot], "other_foot_step_times": contacts[other]},
        }
        recordings.append(Recording(samples, meta))
        names.append(f"{foot}_foot")
    return write_set(Path(out) / "gaitmap", recordings, names, DATACARD, [root.parent / "LICENSE"])


DATACARD = f"""# gaitmap foot-mounted recordings — data card

- **Source:** {SOURCE}: `imu_sample.csv` and `stride_events_sample.csv`.
- **Licence:** MIT for the example data (`LICENSE` beside this file; its AGPL part covers only the
  `gaitmap_mad` package, not these files). Attribution: {ATTRIBUTION}
- **Sensor and placement:** one IMU on each shoe (the thesis's foot placement, ch. 2, Fig 2.4 and
  method 2.5). One healthy subject, a 2 × 20 m gait test with a turn.
- **Rate:** 204.8 Hz, uniform. **Units:** acc m/s², gyr rad/s (from deg/s).
- **Axis mapping:** gaitmap's sensor frame, as shipped: x toward the toes, y left, z up.
- **Ground truth:** motion-capture initial contacts of that foot (`truth.step_times`, s) and of the
  other foot (`truth.other_foot_step_times`); together they are every step of the walk.
- **Rebuild:** `make data`.
"""
