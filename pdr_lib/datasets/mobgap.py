"""mobgap lab recordings (Mobilise-D): lower-back IMU with INDIP reference steps per walking bout.

Source: github mobilise-d/mobgap, folder ``example_data/`` (Apache-2.0). Each ``data.mat`` holds
``TimeMeasure1.<Test5|Test11>.<TrialN>``: ``SU.LowerBack.{Acc [g], Gyr [deg/s], Mag, Fs}`` and
``Standards.INDIP.MicroWB`` — one struct per walking bout with ``InitialContact_Event`` [s from the
recording's start], ``InitialContact_LeftRight``, ``Stride_Length`` [m], ``Length`` [m].

Axis mapping (mobgap's coordinate-system guide): sensor x → inferior-superior (up), y →
medio-lateral (right, for a right-handed frame), z → posterior-anterior (forward). Into the
project's body frame: ``x_fwd = z``, ``y_left = −y``, ``z_up = x`` (a proper rotation, det +1).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import scipy.io

from pdr_lib.conventions import STANDARD_GRAVITY
from pdr_lib.datasets import write_set
from pdr_lib.io.recording import Recording

SOURCE = "mobilise-d/mobgap example_data (commit 34aa8aebe62649609679bb450996b8427e3638e6)"
ATTRIBUTION = ("Mobilise-D consortium / MaD Lab FAU, mobgap example data, Apache License 2.0; "
               "converted to the pdr_lib recording format (axes remapped, units to SI).")
AXIS_MAPPING = "x_fwd = sensor z (PA), y_left = -sensor y (ML), z_up = sensor x (IS)"


def _to_body(sensor: np.ndarray) -> np.ndarray:
    return np.column_stack([sensor[:, 2], -sensor[:, 1], sensor[:, 0]])


def _bouts(trial) -> list[dict]:
    micro = trial.Standards.INDIP.MicroWB
    structs = list(micro) if isinstance(micro, np.ndarray) else [micro]
    bouts = []
    for wb in structs:
        step_times = np.atleast_1d(np.asarray(wb.InitialContact_Event, dtype=float))
        sides = [str(s) for s in np.atleast_1d(wb.InitialContact_LeftRight)]
        strides = np.atleast_1d(np.asarray(wb.Stride_Length, dtype=float))
        keep = np.isfinite(step_times)
        bouts.append({
            "start": round(float(wb.Start), 4),
            "end": round(float(wb.End), 4),
            "step_times": [round(float(t), 4) for t in step_times[keep]],
            "left_right": [s for s, k in zip(sides, keep) if k],
            # NaN marks a stride the reference could not measure; JSON has no NaN, so null.
            "stride_lengths": [round(float(s), 4) if np.isfinite(s) else None for s in strides],
            "length_m": round(float(wb.Length), 4),
        })
    return bouts


def convert_trial(trial, participant: dict, name: str) -> Recording | None:
    """One trial as a Recording, or None when the reference has no walking bout in it."""
    bouts = _bouts(trial)
    if not bouts:
        return None
    sensor = trial.SU.LowerBack
    rate_hz = float(sensor.Fs.Acc)
    acc = _to_body(np.asarray(sensor.Acc, dtype=float)) * STANDARD_GRAVITY
    gyr = np.deg2rad(_to_body(np.asarray(sensor.Gyr, dtype=float)))
    mag = _to_body(np.asarray(sensor.Mag, dtype=float))
    t = np.arange(len(acc)) / rate_hz
    samples = pd.DataFrame({"t": t, "ax": acc[:, 0], "ay": acc[:, 1], "az": acc[:, 2],
                            "gx": gyr[:, 0], "gy": gyr[:, 1], "gz": gyr[:, 2],
                            "mx": mag[:, 0], "my": mag[:, 1], "mz": mag[:, 2]})
    meta = {
        "name": name,
        "source": SOURCE,
        "licence": "Apache-2.0",
        "attribution": ATTRIBUTION,
        "placement": "lower back (waist belt), sensor upright",
        "device": "McRoberts MM+ (Mobilise-D standardised unit)",
        "rate_hz": rate_hz,
        "units": {"acc": "m/s^2", "gyr": "rad/s", "mag": "as recorded (uncalibrated, nominally uT)"},
        "axis_mapping": AXIS_MAPPING,
        "start_time": str(trial.StartDateTime),
        "participant": participant,
        "truth": {
            "reference": "INDIP multi-sensor system, MicroWB walking bouts",
            "step_times": [t for bout in bouts for t in bout["step_times"]],
            "distance_m": round(sum(bout["length_m"] for bout in bouts), 4),
            "walking_bouts": bouts,
        },
    }
    return Recording(samples, meta)


def convert(source: Path, out: Path) -> list[Path]:
    root = Path(source) / "mobgap-lab" / "example_data"
    participants = json.loads((root / "data_csv" / "participant_metadata.json").read_text())
    recordings, names = [], []
    for mat in sorted((root / "data" / "lab").glob("*/*/data.mat")):
        cohort, subject = mat.parent.parent.name, mat.parent.name
        data = scipy.io.loadmat(mat, squeeze_me=True, struct_as_record=False)["data"].TimeMeasure1
        for test in data._fieldnames:
            for trial_name in getattr(data, test)._fieldnames:
                name = f"{cohort}-{subject}-{test}-{trial_name}"
                recording = convert_trial(getattr(getattr(data, test), trial_name),
                                          participants[cohort][subject], name)
                if recording is not None:
                    recordings.append(recording)
                    names.append(name)
    licences = [Path(source) / "mobgap-lab" / "LICENSE", Path(source) / "mobgap-lab" / "NOTICE"]
    return write_set(Path(out) / "mobgap", recordings, names, DATACARD, licences)


DATACARD = f"""# mobgap lab recordings — data card

- **Source:** {SOURCE}, folder `example_data/data/lab/<cohort>/<id>/data.mat`.
- **Licence:** Apache License 2.0 (`LICENSE`, `NOTICE` beside this file). Attribution: {ATTRIBUTION}
- **Sensor and placement:** one IMU (McRoberts MM+) at the lower back — the thesis's waist placement.
- **Rate:** 100 Hz, uniform. **Units here:** acc m/s² (from g × 9.80665), gyr rad/s (from deg/s),
  mag as recorded (uncalibrated; the three subjects' field magnitudes differ: ~21, ~67, ~255).
- **Axis mapping:** {AXIS_MAPPING}. Standing still before the first bout, az = +9.40 to +9.59 m/s²
  (measured: median over the samples before each trial's first bout minus 0.5 s); the belt leans
  a little, so the horizontal axes carry up to 1.5 m/s² of gravity. HA-002's Test11 includes
  sitting: its whole-trial median az is 7.48 m/s².
- **Participants:** HA-001, HA-002 (healthy adults), MS-001 (multiple sclerosis); height, sensor
  height, weight and foot length are in each sidecar's `participant`.
- **Tests:** Test5 = straight walk of ~5 m (2 trials); Test11 = a simulated daily-living course with
  turns (138–227 s). HA-002's two Test5 trials have no reference walking bout and are not shipped.
- **Ground truth** (`truth` in each sidecar): the INDIP reference system's walking bouts
  (`walking_bouts`: start, end [s], initial contacts = heel strikes [s] with left/right, stride
  lengths [m] — null where the reference has none — and the bout's walked length [m]);
  `step_times` = all bouts' initial contacts; `distance_m` = the sum of the bouts' lengths.
  Reference steps exist only inside bouts: evaluate detectors there.
- **Time:** `t = sample index / 100 s`, the convention of the reference events (seconds from the
  recording's start); the 1-based/0-based ambiguity of the original is at most one sample (10 ms).
- **Rebuild:** `make data` (reads the original files; deterministic).
"""
