"""magcal-bugplus: raw 3-axis magnetometer counts from near-level full turns (hard/soft iron, ch. 4.3).

Source: github bugplus/magnetic-tools (MIT), ``application/calib_*/raw.csv``: columns ``mag_x,
mag_y, mag_z`` (raw counts of an unnamed sensor) and ``pitch, roll`` (degrees). These are not
walking recordings (no time, no acceleration), so they are shipped as they are, one CSV per turn,
under ``data/magcal/circles/`` — outside the ``data/<set>/<recording>.csv`` pattern of recordings.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from pdr_lib.datasets import write_set

SOURCE = ("bugplus/magnetic-tools, application/calib_*/raw.csv "
          "(commit 0c957a524be1440fcd181ebfdcb47002feda6b4c)")
ATTRIBUTION = ("bugplus, magnetic-tools calibration recordings, MIT licence; "
               "copied unchanged, one file per turn.")


def convert(source: Path, out: Path) -> list[Path]:
    root = Path(source) / "magcal-bugplus"
    target = Path(out) / "magcal"
    write_set(target, [], [], DATACARD, [root / "LICENSE"])
    circles = target / "circles"
    circles.mkdir()
    written = []
    for raw in sorted((root / "application").glob("calib_*/raw.csv")):
        written.append(circles / f"{raw.parent.name}.csv")
        shutil.copyfile(raw, written[-1])
    return written


DATACARD = f"""# magcal-bugplus magnetometer turns — data card

- **Source:** {SOURCE}.
- **Licence:** MIT (`LICENSE` beside this file). Attribution: {ATTRIBUTION}
- **What:** a raw 3-axis magnetometer board turned through full circles, held near level; one
  file per turn in `circles/`, columns `mag_x, mag_y, mag_z` (raw ADC counts, sensor unknown, so
  no µT scale) and `pitch, roll` (degrees). No time column, no accelerometer: not a walking
  recording, so `pdr info` does not read these.
- **Ground truth:** none. (The original repository's `params.json` is its author's own ellipse
  fit, not truth, and is not shipped.)
- **Good for:** the ellipse of Fig 4.3.1 and the hard/soft-iron size used by the simulator.
- **Rebuild:** `make data`.
"""
