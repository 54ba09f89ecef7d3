"""The measurements of chapter 4 (notebook ``04_heading``): each heading correction alone and together,
on simulated walks (exact truth) and on real phone walks (surveyed segments), and the real turns.

Units: degrees (headings clockwise from north), µT (or raw counts for ``data/magcal``), m, s.
The corrections, in the thesis's order, applied to a body-worn magnetometer:

* 4.1 smoothing — circular moving average over 0.4 s (the thesis's 8 samples at 20 Hz);
* 4.2 tilt — the field levelled with gravity (accelerometer averaged over 1 s); without it the
  heading is ``atan2(my, mx)`` as if the sensor were level;
* 4.3 hard/soft iron — self-calibration from the walk (:func:`pdr_lib.heading.magcal.self_calibration`;
  without tilt compensation fitted to ``(mx, my)`` directly);
* 4.4 declination — IGRF's for the walk's place and date (the sidecar's).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from pdr_lib.conventions import wrap_degrees
from pdr_lib.evaluation.heading import bearing_errors, sample_errors, segment_bearings
from pdr_lib.heading.circular import circular_moving_average
from pdr_lib.heading.magcal import METHODS, Calibration, CalibrationError, fit_robust, heading_of
from pdr_lib.heading.setup import setup_heading
from pdr_lib.heading.tilt import horizontal_components
from pdr_lib.io.recording import ensure_uniform, read_recording
from pdr_lib.paths import DATA
from pdr_lib.signal.filters import MovingSum, samples_for
from pdr_lib.track.batch import columns_of, track
from pdr_lib.track.params import TrackerParams

#: Variants of the correction table: which of 4.1–4.4 each applies.
VARIANTS = {"none": (), "4.1 smoothing": ("4.1",), "4.2 tilt": ("4.2",), "4.3 hard/soft iron": ("4.3",),
            "4.4 declination": ("4.4",), "all (4.1–4.4)": ("4.1", "4.2", "4.3", "4.4")}


def corrected_heading(recording, corrections, declination_deg: float = 0.0) -> np.ndarray:
    """The magnetometer heading [deg] of a uniform recording with the given corrections applied."""
    mag = recording.samples[["mx", "my", "mz"]].to_numpy(float)
    if "4.2" in corrections:
        acc = recording.samples[["ax", "ay", "az"]].to_numpy(float)
        gravity, _ = MovingSum(samples_for(1.0, recording.rate_hz), width=3).update(acc)
        points = horizontal_components(mag, gravity)
    else:
        points = mag[:, :2]  # (forward, left) as if level
    if "4.3" in corrections:
        try:
            points = fit_robust(points).apply(points)
        except CalibrationError:
            pass  # the walk does not go round enough to calibrate: left as it is
    heading = heading_of(points)
    if "4.1" in corrections:
        heading = circular_moving_average(heading, samples_for(0.4, recording.rate_hz))
    if "4.4" in corrections:
        heading = wrap_degrees(heading + declination_deg)
    return heading


def simulated_walks(seeds, route: str = "thesis", user: str = "B", pace: str = "normal",
                    rate_hz: float = 20.0):
    """Simulated walks (``pdr_lib.simulate``), one per seed, as {seed: Walk}."""
    from pdr_lib.simulate import simulate_walk

    return {seed: simulate_walk(route=route, user=user, pace=pace, rate_hz=rate_hz, seed=seed)
            for seed in seeds}


def _walking(walk):
    truth = walk.recording.truth
    return truth.get("walk_start", walk.recording.t[0]), truth.get("walk_end", walk.recording.t[-1])


def simulated_correction_table(walks) -> pd.DataFrame:
    """|heading error| [deg] while walking, pooled over the walks: median and 90th percentile per
    variant; the compass column (HMR3300, its own tilt compensation) beside them."""
    pooled = {name: [] for name in (*VARIANTS, "compass column (HMR3300) + 4.1 + 4.4")}
    for walk in walks.values():
        rec, path = walk.recording, walk.truth_path
        declination = float(rec.meta["declination_deg"])
        for name, corrections in VARIANTS.items():
            h = corrected_heading(rec, corrections, declination)
            pooled[name].append(sample_errors(rec.t, h, path.t, path.heading_deg, _walking(walk)))
        compass = wrap_degrees(circular_moving_average(rec.samples["heading"].to_numpy(), 8) + declination)
        pooled["compass column (HMR3300) + 4.1 + 4.4"].append(
            sample_errors(rec.t, compass, path.t, path.heading_deg, _walking(walk)))
    rows = [{"correction": name, "median_deg": float(np.median(np.concatenate(v))),
             "p90_deg": float(np.percentile(np.concatenate(v), 90))} for name, v in pooled.items()]
    return pd.DataFrame(rows)


def final_errors(walks, step_config_for=None, step_heading: str = "sample") -> pd.DataFrame:
    """Final position error of the corrected tracker as % of the distance, per walk, for the
    default heading (``pdr track``'s ``auto``), the compass column, and the exact true heading
    (the floor that step detection and length leave). Steps are sized with K 0.95 (the library
    tracker's default), or by ``step_config_for(recording)`` (e.g.
    :func:`pdr_lib.track.step_config.default_config`, what ``pdr track`` does with no options);
    ``step_heading``: how each step takes its heading (``TrackerParams.step_heading``, DEVIATIONS D-4.8)."""
    rows = []
    for seed, walk in walks.items():
        rec = walk.recording
        cps = rec.truth["checkpoints"]
        end, distance = np.array([cps[-1]["x"], cps[-1]["y"]]), rec.truth["distance_m"]
        params = TrackerParams(start_x=cps[0]["x"], start_y=cps[0]["y"], step_heading=step_heading)
        setup = setup_heading(rec)
        sources = {"default (auto)": setup.source(rec), "compass column": None,
                   "true heading": _TruthHeading(rec.t, walk.truth_path)}
        row = {"seed": seed, "default_source": f"{setup.name}, {setup.calibration_from}"}
        for name, source in sources.items():
            if step_config_for is None:
                result = track(rec, params, heading_source=source, heading="compass")
            else:
                result = step_config_for(rec).track(rec, params, heading_source=source, heading="compass")
            row[f"{name} %"] = float(100 * np.hypot(*(result.track[-1, 1:] - end)) / distance)
            if step_config_for is not None and name == "default (auto)":
                row["distance %"] = float(100 * (result.distance_m / distance - 1))
        rows.append(row)
    return pd.DataFrame(rows)


class _TruthHeading:
    """A heading source that replays the simulator's true heading (for the error floor)."""

    def __init__(self, t, truth_path):
        unwrapped = np.rad2deg(np.unwrap(np.deg2rad(truth_path.heading_deg.to_numpy())))
        self._h = wrap_degrees(np.interp(t, truth_path.t, unwrapped))
        self._i = 0

    def reset(self):
        self._i = 0

    def update(self, chunk):
        n = len(chunk["t"])
        self._i += n
        return self._h[self._i - n:self._i]


def ms_indoor_recordings(folder=None) -> dict:
    folder = Path(folder or DATA / "ms-indoor")
    return {p.stem: ensure_uniform(read_recording(p)) for p in sorted(folder.glob("*.csv"))}


#: The two gyro + magnetometer rows of the real-walk table: the causal filter and ``pdr track``'s default.
FUSED, DEFAULT = "fused (gyro + magnetometer), causal", "fused, smoothed (pdr track's default)"


def ms_indoor_sources(recording) -> dict:
    """Heading per sample of one real phone walk, for each source compared in the notebook."""
    cols = columns_of(recording)
    out = {name: corrected_heading(recording, c) for name, c in VARIANTS.items() if "4.4" not in c}
    out[FUSED] = setup_heading(recording, "fused").source(recording).update(cols)
    out[DEFAULT] = setup_heading(recording).source(recording).update(cols)
    return out


def default_headings(recordings) -> dict:
    """``pdr track``'s default heading per sample of each real walk, by name."""
    return {name: setup_heading(rec).source(rec).update(columns_of(rec)) for name, rec in recordings.items()}


def ms_indoor_table(recordings, min_length_m: float = 4.0):
    """Segment bearing errors [deg] per source on the real walks: median and 90th percentile over
    all segments ≥ ``min_length_m``, the floor's rotation left out per recording (leave-one-out);
    returns (summary table, all segments)."""
    per_source = {}
    for name, rec in recordings.items():
        for source, heading in ms_indoor_sources(rec).items():
            table = segment_bearings(rec.t, heading, rec.truth["checkpoints"], min_length_m)
            per_source.setdefault(source, {})[name] = table
    rows, segments = [], {}
    for source, tables in per_source.items():
        errors = bearing_errors(tables)
        segments[source] = errors
        per_recording = errors.groupby("recording").abs_error_deg.median()
        rows.append({"source": source, "segments": len(errors),
                     "median_deg": float(errors.abs_error_deg.median()),
                     "p90_deg": float(errors.abs_error_deg.quantile(0.9)),
                     "best_recording_deg": float(per_recording.min()),
                     "worst_recording_deg": float(per_recording.max())})
    return pd.DataFrame(rows), segments


def magcal_turns(folder=None) -> dict:
    """The real turns of ``data/magcal/circles``: {name: (N, 2) raw counts (mag_x, mag_y)}."""
    folder = Path(folder or DATA / "magcal" / "circles")
    return {p.stem: pd.read_csv(p)[["mag_x", "mag_y"]].to_numpy(float) for p in sorted(folder.glob("*.csv"))}


def turn_table(turns, methods=("printed", "percentile", "circle", "ellipse")) -> pd.DataFrame:
    """Per 2-D calibration method on the real turns: radius spread (std/mean, %) of the corrected
    turn when fitted on itself and on the *next* turn (held out), and the heading difference to
    the ellipse fit (max over samples, median over turns)."""
    names = list(turns)
    fits = {m: {n: METHODS[m]().fit(turns[n]) for n in names} for m in methods}
    rows = []
    for method in ("none", *methods):
        own, held, diff = [], [], []
        for i, name in enumerate(names):
            points = turns[name]
            calibration = Calibration.identity(2) if method == "none" else fits[method][name]
            other = Calibration.identity(2) if method == "none" else fits[method][names[(i + 1) % len(names)]]
            for bucket, cal in ((own, calibration), (held, other)):
                r = np.linalg.norm(cal.apply(points), axis=1)
                bucket.append(100 * r.std() / r.mean())
            reference = heading_of(fits["ellipse"][name].apply(points))
            d = wrap_degrees(heading_of(calibration.apply(points)) - reference)
            diff.append(float(np.max(np.abs((d + 180) % 360 - 180))))
        rows.append({"method": method, "radius_spread_own_pct": float(np.median(own)),
                     "radius_spread_held_out_pct": float(np.median(held)),
                     "max_heading_vs_ellipse_deg": float(np.median(diff))})
    return pd.DataFrame(rows)
