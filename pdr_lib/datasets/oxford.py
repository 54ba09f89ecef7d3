"""Oxford step-counter validation set: phone accelerometer in six placements, with three step counts.

Source: github Oxford-step-counter/DataSet, folder ``validation/`` (CC BY 4.0). Each CSV, no
header: ``t_ns`` (ns since boot), ``ax, ay, az`` [m/s², phone frame], then three cumulative step
counts: the authors' algorithm, a foot-switch ground-truth device, the phone's hardware counter
(Samsung S6; zero throughout in user1's files, which therefore carry no hardware count).

A step time is the sample at which a cumulative count increments (one sample ≈ 10 ms late at most).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd

from pdr_lib.datasets import write_set
from pdr_lib.io.recording import Recording

SOURCE = "Oxford-step-counter/DataSet, validation/ (commit 922cc0d8511a7189f7a667d173c21e9472729603)"
ATTRIBUTION = ("Oxford Step Counter DataSet (Salvi, Orphanidou et al., University of Oxford), "
               "CC BY 4.0; converted to the pdr_lib recording format (time in s from the first sample).")
PLACEMENTS = {"armband": "armband (upper arm)", "backpocket": "trouser back pocket",
              "frontpocket": "trouser front pocket", "bag": "bag", "hand": "held in the hand",
              "neckpouch": "pouch hanging from the neck"}


def _increment_times(t: np.ndarray, cumulative: np.ndarray) -> list[float]:
    """One time per counted step: a count rising by k at a sample gives k steps at that time."""
    rises = np.diff(cumulative, prepend=cumulative[0]).astype(int)
    return [round(float(time), 4) for time, k in zip(t, rises) for _ in range(max(k, 0))]


def convert_file(path: Path) -> tuple[Recording, str]:
    raw = np.loadtxt(path, delimiter=",")
    user, placement, _ = path.stem.split("_")
    t = (raw[:, 0] - raw[0, 0]) / 1e9
    # Rows repeating the previous timestamp (1-2 per file in 2 files) are dropped: counted below.
    keep = np.concatenate([[True], np.diff(raw[:, 0]) > 0])
    repeated = int((~keep).sum())
    t, raw = t[keep], raw[keep]
    counts = {"authors_algorithm": raw[:, 4], "foot_switch": raw[:, 5], "phone_hardware": raw[:, 6]}
    counters = {}
    for key in ("authors_algorithm", "phone_hardware"):
        if counts[key][-1] > 0:
            times = _increment_times(t, counts[key])
            counters[key] = {"n_steps": len(times), "step_times": times}
    truth_times = _increment_times(t, counts["foot_switch"])
    samples = pd.DataFrame({"t": t, "ax": raw[:, 1], "ay": raw[:, 2], "az": raw[:, 3]})
    name = f"{user}_{placement}"
    meta = {
        "name": name,
        "source": f"{SOURCE}, file {path.name}",
        "licence": "CC-BY-4.0",
        "attribution": ATTRIBUTION,
        "placement": PLACEMENTS[placement],
        "device": "Samsung Galaxy S6 (Android)",
        "units": {"acc": "m/s^2"},
        "axis_mapping": "phone frame as recorded; NOT the body frame (the phone is not upright)",
        "conversion_repairs": [f"dropped {repeated} rows repeating the previous timestamp"] * bool(repeated),
        "counters": counters,
        "truth": {"reference": "foot-switch step-counting device (cumulative count increments)",
                  "n_steps": len(truth_times), "step_times": truth_times},
    }
    return Recording(samples, meta), name


def convert(source: Path, out: Path) -> list[Path]:
    root = Path(source) / "oxford-step-validation"
    converted = [convert_file(p) for p in sorted((root / "validation").glob("*.csv"))]
    recordings, names = [r for r, _ in converted], [n for _, n in converted]
    target = Path(out) / "oxford"
    written = write_set(target, recordings, names, DATACARD, [])
    # The set's licence is stated in its README; shipped under a name that says what it is.
    shutil.copyfile(root / "validation" / "README.md", target / "oxford-LICENSE.md")
    return written


DATACARD = f"""# Oxford step-counter validation recordings — data card

- **Source:** {SOURCE}.
- **Licence:** Creative Commons Attribution 4.0 (CC BY 4.0); the original README with the licence
  text is `oxford-LICENSE.md` beside this file. Attribution: {ATTRIBUTION}
- **Sensor and placement:** the accelerometer of a Samsung Galaxy S6 phone, two people (user1,
  user2) × six placements (armband, back pocket, front pocket, bag, hand, neck pouch). The phone's
  axes are NOT aligned with the body: detectors must estimate the vertical (gravity projection).
- **Rate:** about 100 Hz, irregular (Android sensor events): intervals 1–220 ms, median 9.3–10 ms.
  Timestamps are kept as recorded, so readers see the jitter; resampling is the reader's documented
  repair. Two files had 1–2 rows repeating the previous timestamp: dropped, counted in the sidecar
  (`conversion_repairs`).
- **Units:** m/s², phone frame, including gravity. **Time:** s from the first sample.
- **Ground truth:** a foot-switch step-counting device's cumulative count; `truth.step_times` are
  the times at which the count rises (one entry per step), `truth.n_steps` the total.
- **Two other counters** (sidecar `counters`, not truth): `authors_algorithm` — the step counter of
  the app that recorded the data; `phone_hardware` — the phone's built-in step counter (user2's files
  only: it reads 0 throughout user1's).
- **Rebuild:** `make data` (reads the original files; deterministic).
"""
