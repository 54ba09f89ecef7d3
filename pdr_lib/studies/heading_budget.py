"""What the heading error of the real hand-held phone walks is made of (notebook 04 §7,
``notebooks/evidence/10_walks_error_budget.ipynb`` §1).

The measure is :mod:`pdr_lib.evaluation.heading`'s: the bearing of each surveyed segment ≥ 4 m
(circular mean of the heading between two waypoint times) against the direction between the two
waypoints, the floor plan's rotation estimated from the other walks. Each candidate cause is put to
a test that could show it:

* **tap times** — every waypoint time shifted by ±0.25…2 s, or each segment's ends trimmed (the
  turns at its ends left out): if the times were off, some shift or trim would lower the error;
* **device pointing vs walking direction** — the walking direction from the acceleration
  (:func:`pdr_lib.io.placement.walking_direction_offset`) compared with where the phone pointed on
  each segment: if the phone was turned against the walking direction, the offset would explain the
  error (correlate) and the walking direction would beat the pointing;
* **magnetic disturbance** — each segment's mean field intensity and dip against the floor's median
  (the place, hence IGRF, is not given): if the steel did it, the error would grow with the
  departure; and the gyroscope, which sees no field, would disagree with the compass
  (:func:`pdr_lib.evaluation.walks.leg_deviations`);
* **the truth itself** — the error by segment length: a waypoint placed ``σ`` metres off turns a
  segment of length ``L`` by about ``σ/L`` rad, so that part shrinks on long segments, and the
  first segment of each walk (the start, before the filter has a history) alone.

And for whole walks (no fixes): the tracker's steps with the true bearing of their leg, or the
true length (the leg's length over its steps), or both, so that the heading's and the step
length's shares of the checkpoint error are each measured.

Units: degrees (clockwise from north), m, s, µT.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pdr_lib.conventions import wrap_degrees_signed
from pdr_lib.evaluation.heading import bearing_errors, segment_bearings, within_walk_errors
from pdr_lib.heading.circular import circular_mean_deg
from pdr_lib.heading.tilt import dip_deg
from pdr_lib.io.placement import walking_direction_offset
from pdr_lib.signal.filters import gravity_estimate


def segment_errors(recordings: dict, headings: dict, min_length_m: float = 4.0, shift_s: float = 0.0,
                   trim_s: float = 0.0) -> pd.DataFrame:
    """All segments of all walks (:func:`~pdr_lib.evaluation.heading.bearing_errors`), the waypoint
    times shifted by ``shift_s`` and each segment's ends trimmed by ``trim_s`` (a segment left
    with < 0.5 s is kept whole); ``signed_deg`` is the error after the floor's rotation."""
    tables = {}
    for name, recording in recordings.items():
        checkpoints = [dict(c, t=c["t"] + shift_s) for c in recording.truth["checkpoints"]]
        table = segment_bearings(recording.t, headings[name], checkpoints, min_length_m)
        if trim_s and len(table):
            for i, row in table.iterrows():
                t0, t1 = row.t0 + trim_s, row.t1 - trim_s
                if t1 - t0 >= 0.5:
                    inside = (recording.t >= t0) & (recording.t <= t1)
                    table.loc[i, "estimated_deg"] = circular_mean_deg(headings[name][inside]) % 360.0
            table["error_deg"] = wrap_degrees_signed(table["estimated_deg"] - table["true_deg"])
        tables[name] = table
    errors = bearing_errors({k: v for k, v in tables.items() if len(v)})
    errors["signed_deg"] = wrap_degrees_signed(errors["error_deg"] - errors["rotation_deg"])
    return errors


def _corr(a, b) -> float:
    return float(np.corrcoef(np.asarray(a, dtype=float), np.asarray(b, dtype=float))[0, 1])


def _summary(errors: pd.DataFrame) -> dict:
    oracle = within_walk_errors(errors)
    return {"segments": int(len(errors)), "median_deg": float(errors["abs_error_deg"].median()),
            "oracle_median_deg": float(np.median(oracle)) if len(oracle) else float("nan")}


def tap_time_table(recordings, headings, shifts=(-2.0, -1.0, -0.5, -0.25, 0.25, 0.5, 1.0, 2.0),
                   trims=(0.5, 1.0), min_length_m: float = 4.0) -> pd.DataFrame:
    """Median segment error (and with each walk's own median removed, the oracle) as the waypoint
    times are shifted or each segment's ends trimmed; the first row is the data as given."""
    rows = [{"variant": "waypoint times as given", **_summary(segment_errors(recordings, headings,
                                                                               min_length_m))}]
    for shift in shifts:
        errors = segment_errors(recordings, headings, min_length_m, shift_s=shift)
        rows.append({"variant": f"times shifted {shift:+g} s", **_summary(errors)})
    for trim in trims:
        errors = segment_errors(recordings, headings, min_length_m, trim_s=trim)
        rows.append({"variant": f"ends trimmed {trim:g} s", **_summary(errors)})
    return pd.DataFrame(rows)


def _samples_of(recording, row):
    return (recording.t >= row.t0) & (recording.t <= row.t1)


def walking_direction_table(recordings, segments: pd.DataFrame) -> pd.DataFrame:
    """Per segment: the device heading's error, the walking direction's offset from the device's x
    axis estimated from the acceleration (positive to the left), and the error of the walking
    direction so estimated (device heading − offset)."""
    rows = []
    for row in segments.itertuples():
        recording = recordings[row.recording]
        offset = walking_direction_offset(recording.acc[_samples_of(recording, row)], recording.rate_hz)
        rows.append({"recording": row.recording, "length_m": row.length_m, "device_error_deg": row.signed_deg,
                     "offset_deg": offset,
                     "walking_error_deg": float(wrap_degrees_signed(row.signed_deg - offset))})
    return pd.DataFrame(rows)


def field_table(recordings, segments: pd.DataFrame, gravity_window_s: float = 1.0) -> pd.DataFrame:
    """Per segment: the mean field intensity [µT] and dip [deg] (gravity from the accelerometer)
    and their departures from the median over all segments (the floor's field)."""
    rows = []
    for row in segments.itertuples():
        recording = recordings[row.recording]
        inside = _samples_of(recording, row)
        mag = recording.samples[["mx", "my", "mz"]].to_numpy(float)
        up = gravity_estimate(recording.acc, recording.rate_hz, gravity_window_s)
        rows.append({"recording": row.recording, "abs_error_deg": row.abs_error_deg,
                     "intensity_uT": float(np.linalg.norm(mag[inside], axis=1).mean()),
                     "dip_deg": float(dip_deg(mag[inside], up[inside]).mean())})
    table = pd.DataFrame(rows)
    table["d_intensity_uT"] = table["intensity_uT"] - table["intensity_uT"].median()
    table["d_dip_deg"] = table["dip_deg"] - table["dip_deg"].median()
    return table


def length_table(recordings, headings, min_lengths=(4.0, 6.0, 8.0, 10.0)) -> pd.DataFrame:
    """Median segment error and the per-walk oracle for segments of at least each length."""
    return pd.DataFrame([{"min_length_m": m, **_summary(segment_errors(recordings, headings, m))}
                         for m in min_lengths])


def is_first_segment(recordings, segments: pd.DataFrame) -> pd.Series:
    """Whether each segment starts at its walk's first waypoint."""
    starts = {name: rec.truth["checkpoints"][0]["t"] for name, rec in recordings.items()}
    return segments["t0"] == segments["recording"].map(starts)


def heading_error_budget(recordings, headings, min_length_m: float = 4.0) -> tuple[pd.DataFrame, dict]:
    """The error budget: one row per candidate cause with its test and what it measured, and the
    figures themselves (a dict, for the notebook's checks)."""
    segments = segment_errors(recordings, headings, min_length_m)
    taps = tap_time_table(recordings, headings, min_length_m=min_length_m)
    shifted = taps[taps["variant"].str.startswith("times shifted")]
    trimmed = taps[taps["variant"].str.startswith("ends trimmed")]
    walking = walking_direction_table(recordings, segments)
    field = field_table(recordings, segments)
    quiet = (field["d_intensity_uT"].abs() < 5.0) & (field["d_dip_deg"].abs() < 5.0)
    lengths = length_table(recordings, headings, (min_length_m, 6.0, 10.0))
    first = is_first_segment(recordings, segments)
    n = {
        "median": float(segments["abs_error_deg"].median()),
        "oracle": float(np.median(within_walk_errors(segments))),
        "best_shift_median": float(shifted["median_deg"].min()),
        "best_shift": shifted.loc[shifted["median_deg"].idxmin(), "variant"],
        "shift_2s_median": float(shifted["median_deg"].iloc[[0, -1]].min()),
        "trim_oracle": float(trimmed["oracle_median_deg"].min()),
        "walking_median": float(walking["walking_error_deg"].abs().median()),
        "walking_corr": _corr(walking["device_error_deg"], -walking["offset_deg"]),
        "field_corr_intensity": _corr(field["abs_error_deg"], field["d_intensity_uT"].abs()),
        "field_corr_dip": _corr(field["abs_error_deg"], field["d_dip_deg"].abs()),
        "quiet_segments": int(quiet.sum()),
        "quiet_median": float(field.loc[quiet, "abs_error_deg"].median()),
        "disturbed_median": float(field.loc[~quiet, "abs_error_deg"].median()),
        "long6_segments": int(lengths.iloc[1].segments), "long6_median": float(lengths.iloc[1].median_deg),
        "long6_oracle": float(lengths.iloc[1].oracle_median_deg),
        "long10_segments": int(lengths.iloc[2].segments), "long10_median": float(lengths.iloc[2].median_deg),
        "short_segments": int((segments["length_m"] < 6.0).sum()),
        "short_median": float(segments.loc[segments["length_m"] < 6.0, "abs_error_deg"].median()),
        "first_segments": int(first.sum()),
        "first_median": float(segments.loc[first, "abs_error_deg"].median()),
        "other_median": float(segments.loc[~first, "abs_error_deg"].median()),
    }
    rows = [
        ("none removed", f"all {len(segments)} segments ≥ {min_length_m:g} m",
         f"median {n['median']:.2f}°; each walk's own median removed (oracle): {n['oracle']:.2f}°"),
        ("tap times", "every waypoint time shifted by ±0.25–2 s",
         f"best ({n['best_shift']}) {n['best_shift_median']:.2f}°; ±2 s: ≥ {n['shift_2s_median']:.1f}°"),
        ("turns at the segment ends", "each segment's ends trimmed by 0.5 or 1 s",
         f"oracle {n['oracle']:.2f}° → {n['trim_oracle']:.2f}°"),
        ("phone pointing vs walking direction",
         "walking direction from the acceleration (PCA, sign from the vertical's phase)",
         f"its median error {n['walking_median']:.1f}°; its offset's correlation with the heading error "
         f"{n['walking_corr']:+.2f}"),
        ("magnetic disturbance", "segment's field intensity ΔF and dip ΔI against the floor's median",
         f"correlation of |error| with |ΔF| {n['field_corr_intensity']:+.2f}, "
         f"|ΔI| {n['field_corr_dip']:+.2f}; "
         f"median {n['quiet_median']:.1f}° where |ΔF| < 5 µT and |ΔI| < 5° ({n['quiet_segments']} segments), "
         f"{n['disturbed_median']:.1f}° elsewhere"),
        ("waypoint positions (short segments)", "segments < 6 m; ≥ 6 m; ≥ 10 m",
         f"< 6 m: median {n['short_median']:.2f}° ({n['short_segments']}); ≥ 6 m: {n['long6_median']:.2f}°, "
         f"oracle {n['long6_oracle']:.2f}° ({n['long6_segments']}); ≥ 10 m: {n['long10_median']:.2f}° "
         f"({n['long10_segments']})"),
        ("the start of each walk", "each walk's first segment vs the others",
         f"{n['first_median']:.1f}° ({n['first_segments']} segments) vs {n['other_median']:.1f}°"),
    ]
    return pd.DataFrame(rows, columns=["cause", "test", "measured"]), n


def no_fix_budget(walks, rotation: dict, step_length_m: float | None = None,
                  min_route_m: float = 50.0) -> pd.DataFrame:
    """The checkpoint error of whole walks (dead reckoning from the first checkpoint, no fixes) with
    the steps' measured or true heading × measured or true length: the 75th percentile over every
    checkpoint and over the walks of at least ``min_route_m``.

    Measured: the tracker's heading and lengths (or the constant ``step_length_m``); true heading:
    each step takes the bearing of the leg it ends on (in the map frame: no rotation); true length:
    each step is its leg's length over the leg's number of steps. ``rotation``: the map rotation per
    walk for the measured heading (e.g. :func:`pdr_lib.evaluation.walks.leave_one_out_rotation`)."""
    from pdr_lib.evaluation.walks import TrackedWalk, error_spread, score_walks

    def variant(walk, true_heading, true_length):
        steps = walk.steps.copy()
        if step_length_m is not None:
            steps["length_m"] = float(step_length_m)
        times = [c["t"] for c in walk.checkpoints]
        leg = np.searchsorted(times, steps["t"].to_numpy(float)) - 1  # the leg each step ends on
        for i, (a, b) in enumerate(zip(walk.checkpoints[:-1], walk.checkpoints[1:], strict=True)):
            on_leg = leg == i
            dx, dy = b["x"] - a["x"], b["y"] - a["y"]
            if true_heading:
                steps.loc[on_leg, "heading_deg"] = np.degrees(np.arctan2(dx, dy)) % 360.0
            if true_length and on_leg.any():
                steps.loc[on_leg, "length_m"] = np.hypot(dx, dy) / on_leg.sum()
        return TrackedWalk(walk.name, walk.checkpoints, steps, walk.start_t)

    measured_length = "measured" if step_length_m is None else f"constant {step_length_m:g} m"
    rows = []
    for true_heading in (False, True):
        for true_length in (False, True):
            tracked = [variant(w, true_heading, true_length) for w in walks]
            errors = score_walks(tracked, heading_offsets=None if true_heading else rotation)
            rows.append({"heading": "true (leg bearing)" if true_heading else "measured",
                         "step length": "true (leg / steps)" if true_length else measured_length,
                         "p75_m": error_spread(errors)["p75_m"],
                         "long p75_m": error_spread(errors, min_route_m)["p75_m"]})
    return pd.DataFrame(rows)


def step_heading_table(recordings, modes=("sample", "step", "stride"),
                       detectors=("chapter6", "auto", "band-peaks"), fix_every: int = 3,
                       min_route_m: float = 50.0, step_length_m: float = 0.7) -> pd.DataFrame:
    """How each step takes its heading (:data:`pdr_lib.track.params.STEP_HEADINGS`) against the walks'
    checkpoints: per detector × mode, the 75th percentile without fixes on the walks of at least
    ``min_route_m`` (the model's lengths, and ``step_length_m`` constant steps) and with a fix at every
    ``fix_every``-th checkpoint (smoothed). Heading and model: ``pdr track``'s for each recording
    (:func:`pdr_lib.heading.setup.setup_heading`, the default step-length model, height unknown)."""
    from pdr_lib.evaluation.walks import error_spread, score_walks, track_walks
    from pdr_lib.heading.setup import setup_heading
    from pdr_lib.length import models as length_models
    from pdr_lib.track.params import TrackerParams
    from pdr_lib.track.step_config import StepConfig

    rows = []
    for detector in detectors:
        config = StepConfig(length_models.default_model(length_models.DEFAULT_MODEL, None), detector)
        for mode in modes:
            walks = track_walks(recordings, TrackerParams(step_heading=mode),
                                heading_source_for=lambda r: setup_heading(r).source(r), step_config=config)
            rows.append({"detector": detector, "step_heading": mode,
                         "no-fix long p75_m": error_spread(score_walks(walks), min_route_m)["p75_m"],
                         "constant steps, no-fix long p75_m": error_spread(
                             score_walks(walks, step_length_m=step_length_m), min_route_m)["p75_m"],
                         "fix p75_m": error_spread(
                             score_walks(walks, fix_every=fix_every, method="smooth"))["p75_m"]})
    return pd.DataFrame(rows)
