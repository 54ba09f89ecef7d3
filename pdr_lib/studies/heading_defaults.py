"""A study (D-4.9): which heading source should be the default, measured on stress sets as well as
on ``data/`` — the sets a default chosen on ``data/`` alone has never seen.

Units: degrees (headings clockwise from north), µT, rad/s, s, m. Every random draw comes from the
seed given (a ``numpy.random.Generator`` is made from it); the sets are built on the fly, nothing is
written to ``data/``.

The stress sets:

* **handled start** (:func:`stress_walk`): a simulated walk (:func:`pdr_lib.simulate.simulate_walk`,
  thesis route) whose sensor is a phone: a gyroscope is added (the true yaw rate about the sensed
  vertical, white noise and a constant bias), the first ``handled_s`` seconds are the phone being
  handled (bursts of rotation about the vertical up to ``burst_rad_s``, a body-fixed field that takes
  ``|B|`` over 100 µT) and strong indoor disturbances (``extra_disturbances`` anomalies of 15-40 µT)
  lie along the route. Truth: the sensor's true heading per sample.
* **ms-indoor's own streams** (:func:`ms_indoor_streams`): the shipped walks with the trace's
  ``TYPE_ROTATION_VECTOR`` azimuth as their heading column (the phone's own heading), and with
  ``TYPE_MAGNETIC_FIELD_UNCALIBRATED`` (the raw field, hard iron in) as their magnetometer, read from
  the originals in :data:`pdr_lib.paths.SHARED_DATA` (MIT) in place. Truth: the surveyed waypoints' bearings.
* **mobgap's turns** (:func:`mobgap_turns`): the shipped lower-back walks of ``data/mobgap``, scored
  per INDIP turn — the bearing change over ``Turn_Start``–``Turn_End`` against the reference's own
  yaw rate integrated, read from the originals in :data:`pdr_lib.paths.SHARED_DATA` (Apache-2.0) in
  place. Truth: the reference's turn angle (its own gyroscope, not the walk's).

Beside them, the sets as shipped: the simulator's thesis walks (belt, compass column, no gyroscope)
and ``data/ms-indoor``. :func:`heading_sets` builds every set available here,
:func:`candidate_headings` runs the candidates on one recording — the default (``pdr track``'s
``--heading auto``), the old default (:func:`old_default`), ``--heading magnetometer --calibration
none``, ``--heading gyro`` and ``--heading compass`` (the heading column).

The table (:func:`heading_table`) gives, per set and source, the median and 90th percentile of the
|heading error| and the number of walks off by more than 45° as a whole (their median |error|).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from pdr_lib.conventions import wrap_degrees
from pdr_lib.evaluation.heading import sample_errors
from pdr_lib.heading.circular import circular_mean_deg, unwrap_deg
from pdr_lib.io.recording import Recording, ensure_uniform
from pdr_lib.paths import SHARED_DATA
from pdr_lib.signal.filters import MovingSum, samples_for

#: The handled start of the issue's held-out walks: |gyro| up to 3 rad/s, |B| over 100 µT for 5 s.
HANDLED_S = 5.0
BURST_RAD_S = 3.0
HANDLED_FIELD_UT = 90.0


def rotate_about(vectors: np.ndarray, axes: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Each row of ``vectors`` turned right-handed about its unit ``axes`` row by ``angles`` [rad]
    (Rodrigues): about the body's up a positive angle turns forward towards left."""
    c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]
    dot = np.einsum("ij,ij->i", vectors, axes)[:, None]
    return vectors * c + np.cross(axes, vectors) * s + axes * dot * (1.0 - c)


def _horizontal_basis(up: np.ndarray, heading_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The map's north and east as body-frame unit vectors, from the body's up and true heading."""
    forward = np.array([1.0, 0.0, 0.0]) - up[:, :1] * up  # the forward axis levelled
    forward /= np.linalg.norm(forward, axis=1, keepdims=True)
    left = np.cross(up, forward)
    h = np.deg2rad(heading_deg)[:, None]
    north = np.cos(h) * forward + np.sin(h) * left
    east = np.sin(h) * forward - np.cos(h) * left
    return north, east


def _handling_turn(t: np.ndarray, handled_s: float, burst_rad_s: float, rng) -> np.ndarray:
    """The extra heading [rad] while the phone is handled: four bursts of rotation about the vertical
    (each a raised cosine in rate, peak ``burst_rad_s``, 0.4-0.8 s), in pairs of opposite sign, so the
    phone ends held as it started."""
    delta = np.zeros(len(t))
    slot = (handled_s - 0.4) / 4
    lengths = np.repeat(rng.uniform(0.4, min(0.8, 0.9 * slot), size=2), 2)
    signs = np.repeat(rng.choice([-1.0, 1.0], size=2), 2) * np.array([1.0, -1.0, 1.0, -1.0])
    for k, (length, sign) in enumerate(zip(lengths, signs)):
        start = 0.2 + k * slot + rng.uniform(0.0, slot - length)
        phase = np.clip((t - start) / length, 0.0, 1.0)
        # ∫ peak·(1 − cos 2πu)/2 dt = peak·length·(u − sin(2πu)/2π)/2
        delta += sign * burst_rad_s * length * (phase - np.sin(2 * np.pi * phase) / (2 * np.pi)) / 2
    return delta


def stress_walk(seed: int, rate_hz: float = 50.0, handled_s: float = HANDLED_S,
                burst_rad_s: float = BURST_RAD_S, handled_field_uT: float = HANDLED_FIELD_UT,
                gyro_bias_deg_s: float = 0.5, gyro_noise_rad_s: float = 0.01,
                extra_disturbances: int = 6, route="thesis") -> tuple[Recording, pd.DataFrame]:
    """A simulated phone walk with a handled start, indoor disturbances and a gyro bias.

    Returns ``(recording, truth)``: the recording has ``t, ax..az, gx..gz, mx..mz`` (no heading
    column: the simulator's compass does not see the handling), the sidecar's ``geomagnetic_field``
    removed (a phone does not know it); ``truth`` has ``t`` and ``heading_deg``, the sensor's true
    heading.
    """
    from pdr_lib.simulate import simulate_walk

    rng = np.random.default_rng(seed)
    walk = simulate_walk(route=route, rate_hz=rate_hz, seed=rng, standing_s=(handled_s + 3.0, 2.0))
    rec = walk.recording
    samples = rec.samples.copy()
    t = samples["t"].to_numpy(float)
    acc = samples[["ax", "ay", "az"]].to_numpy(float)
    mag = samples[["mx", "my", "mz"]].to_numpy(float)
    gravity, _ = MovingSum(samples_for(1.0, rate_hz), width=3).update(acc)
    up = gravity / np.linalg.norm(gravity, axis=1, keepdims=True)
    sensor_heading = walk.truth_path["sensor_heading_deg"].to_numpy(float)
    # Indoor disturbances: anomalies in the map frame (east, north, up), added where the walker passes.
    from pdr_lib.simulate.sensors import disturbance_field

    path = walk.truth_path
    anomalies = []
    for s in np.sort(rng.uniform(0.1, 0.9, extra_disturbances)) * float(path["distance_m"].iloc[-1]):
        k = int(np.searchsorted(path["distance_m"].to_numpy(), s))
        direction = rng.standard_normal(3)
        anomalies.append({"x": float(path["x"].iloc[k]) + rng.uniform(-1, 1),
                          "y": float(path["y"].iloc[k]) + rng.uniform(-1, 1),
                          "field_uT": list(rng.uniform(15.0, 40.0) * direction / np.linalg.norm(direction)),
                          "sigma_m": 1.5})
    extra = disturbance_field(anomalies, path["x"].to_numpy(), path["y"].to_numpy())
    north, east = _horizontal_basis(up, sensor_heading)
    mag = mag + east * extra[:, :1] + north * extra[:, 1:2] + up * extra[:, 2:3]
    # The handled start: the phone turns about its vertical by δ (heading + δ), a magnet nearby.
    delta = _handling_turn(t, handled_s, burst_rad_s, rng)
    hard = walk.hidden["hard_iron_uT"]
    mag = rotate_about(mag - hard, up, delta) + hard
    handled = t < handled_s
    # A body-fixed field (a magnet, a case) along the field's vertical part, so that |B| > 100 µT.
    vertical = np.sign(np.median(np.einsum("ij,ij->i", mag[handled], up[handled]))) * up[handled]
    magnet = vertical + 0.3 * rng.standard_normal(3)
    mag[handled] += handled_field_uT * magnet / np.linalg.norm(magnet, axis=1, keepdims=True)
    heading = unwrap_deg(sensor_heading) + np.rad2deg(delta)
    # The gyroscope: the true yaw rate about the sensed vertical (clockwise positive is −ω·up).
    yaw_rate = np.gradient(np.deg2rad(heading), t)
    bias = np.deg2rad(gyro_bias_deg_s) * np.array([0.3, -0.2, 1.0]) / np.linalg.norm([0.3, -0.2, 1.0])
    gyr = -yaw_rate[:, None] * up + bias + rng.normal(0.0, gyro_noise_rad_s, (len(t), 3))
    samples[["mx", "my", "mz"]] = mag
    samples["gx"], samples["gy"], samples["gz"] = gyr[:, 0], gyr[:, 1], gyr[:, 2]
    meta = {k: v for k, v in rec.meta.items() if k != "geomagnetic_field"}
    meta["placement"] = "phone in the hand (simulated: handled start, gyro bias, indoor disturbances)"
    meta["units"] = {**meta.get("units", {}), "gyr": "rad/s", "mag": "uT (raw: hard and soft iron)"}
    truth = pd.DataFrame({"t": t, "heading_deg": wrap_degrees(heading)})
    out = Recording(samples[["t", "ax", "ay", "az", "gx", "gy", "gz", "mx", "my", "mz"]], meta)
    return out, truth


def walk_errors(recording: Recording, truth: pd.DataFrame, heading_deg) -> np.ndarray:
    """|heading − truth| [deg] per sample while walking (the simulator's walk start to end)."""
    between = (recording.truth["walk_start"], recording.truth["walk_end"])
    return sample_errors(recording.t, heading_deg, truth["t"], truth["heading_deg"], between)


# ---------------------------------------------------------------- the ms-indoor traces' own streams

#: The originals of ``data/ms-indoor`` (MIT, read in place; the set is skipped when absent).
MS_INDOOR_ORIGINALS = SHARED_DATA / "ms-indoor-site2-f4" / "path_data_files"


def _trace_rows(path: Path, kinds) -> dict:
    """Rows ``unix_ms, v1, v2, v3, …`` of the trace's lines of each kind (the columns it holds)."""
    rows = {kind: [] for kind in kinds}
    for line in path.read_text(encoding="utf-8").splitlines():
        parts = line.split("\t")
        if len(parts) > 4 and parts[1] in rows:
            rows[parts[1]].append([float(parts[0]), *map(float, parts[2:])])
    return {kind: np.array([r[:len(min(v, key=len))] for r in v]) for kind, v in rows.items() if v}


def rotation_vector_heading(rows: np.ndarray) -> np.ndarray:
    """The phone's own heading [deg, cw from magnetic north] of its top edge (the body's forward for a
    phone held flat, top forward) from ``TYPE_ROTATION_VECTOR`` rows ``x, y, z[, w]`` (unit quaternion
    device → east-north-up): Android's ``getOrientation`` azimuth, ``atan2(R01, R11)``."""
    x, y, z = rows[:, 0], rows[:, 1], rows[:, 2]
    w = rows[:, 3] if rows.shape[1] > 3 else np.sqrt(np.clip(1.0 - x * x - y * y - z * z, 0.0, None))
    r01 = 2.0 * (x * y - z * w)
    r11 = 1.0 - 2.0 * (x * x + z * z)
    return wrap_degrees(np.rad2deg(np.arctan2(r01, r11)))


def ms_indoor_streams(recording: Recording, uncalibrated: bool, originals: Path = MS_INDOOR_ORIGINALS):
    """The shipped ms-indoor walk with the trace's own ``TYPE_ROTATION_VECTOR`` heading as its
    ``heading`` column and, with ``uncalibrated``, ``TYPE_MAGNETIC_FIELD_UNCALIBRATED`` (the raw field,
    hard iron in) instead of the calibrated magnetometer; None when the original is not there."""
    from pdr_lib.io.placement import phone_to_body

    path = originals / f"{recording.name}.txt"
    if not path.exists():
        return None
    kinds = ("TYPE_ACCELEROMETER", "TYPE_ROTATION_VECTOR", "TYPE_MAGNETIC_FIELD_UNCALIBRATED")
    rows = _trace_rows(path, kinds)
    t0 = rows["TYPE_ACCELEROMETER"][0, 0]
    t = recording.t
    samples = recording.samples.copy()
    vector = rows["TYPE_ROTATION_VECTOR"]  # unix_ms, x, y, z, accuracy: the scalar part is computed
    azimuth = unwrap_deg(rotation_vector_heading(vector[:, 1:4]))
    samples["heading"] = wrap_degrees(np.interp(t, (vector[:, 0] - t0) / 1000.0, azimuth))
    meta = dict(recording.meta)
    if uncalibrated:
        raw = rows["TYPE_MAGNETIC_FIELD_UNCALIBRATED"]
        device = np.column_stack([np.interp(t, (raw[:, 0] - t0) / 1000.0, raw[:, k]) for k in (1, 2, 3)])
        body = phone_to_body(device, "front")
        samples["mx"], samples["my"], samples["mz"] = body[:, 0], body[:, 1], body[:, 2]
        meta["units"] = {**meta.get("units", {}), "mag": "uT (raw: TYPE_MAGNETIC_FIELD_UNCALIBRATED)"}
    meta["units"] = {**meta.get("units", {}), "heading": "deg (TYPE_ROTATION_VECTOR azimuth)"}
    return Recording(samples, meta)


# ---------------------------------------------------------------- mobgap's turns

#: The originals of ``data/mobgap`` (Apache-2.0, read in place; the set is skipped when absent).
MOBGAP_ORIGINALS = SHARED_DATA / "mobgap-lab" / "example_data" / "data" / "lab"


def mobgap_turns(name: str, originals: Path = MOBGAP_ORIGINALS) -> list[tuple[float, float, float]] | None:
    """The INDIP reference's turns of the shipped mobgap walk ``name`` (``HA-001-Test11-Trial1``):
    ``(start, end, turn)`` with start and end [s from the recording's start] its ``Turn_Start`` and
    ``Turn_End``, and turn [deg, clockwise from above, the heading's sense] the reference's own yaw
    rate ``Turn_AngularVelocity`` (deg/s, counterclockwise positive about the vertical, one value per
    sample at the INDIP's rate, start and end included) integrated by the trapezoid rule. Not
    ``Turn_Angle``: that field agrees with neither the yaw rate nor the lower-back gyroscope in sign
    or size (D-4.10). None when the original is not there; [] when the walk has no turn."""
    import scipy.io

    cohort, person, test, trial = name.split("-")
    path = originals / cohort / person / "data.mat"
    if not path.exists():
        return None
    data = scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False)["data"]
    reference = getattr(getattr(data.TimeMeasure1, test), trial).Standards.INDIP
    rate = float(reference.Fs)
    turns = []
    for bout in np.atleast_1d(reference.MicroWB):
        count = int(np.sum(bout.Turn_Number)) if np.size(bout.Turn_Number) else 0
        if count == 0:
            continue
        rates = bout.Turn_AngularVelocity if count > 1 else [bout.Turn_AngularVelocity]
        ends = zip(np.atleast_1d(bout.Turn_Start), np.atleast_1d(bout.Turn_End), rates)
        for start, end, rate_deg_s in ends:
            v = np.atleast_1d(np.asarray(rate_deg_s, dtype=float))
            counterclockwise = (v.sum() - 0.5 * (v[0] + v[-1])) / rate
            turns.append((float(start), float(end), -float(counterclockwise)))
    return turns


def turn_errors(t, heading_deg, turns) -> np.ndarray:
    """|bearing change of ``heading_deg`` over each turn's start-end − the turn| [deg] (the heading
    unwrapped, read at the turn's ends by linear interpolation)."""
    unwrapped = unwrap_deg(heading_deg)
    starts, ends, angles = (np.array([turn[k] for turn in turns]) for k in range(3))
    change = np.interp(ends, t, unwrapped) - np.interp(starts, t, unwrapped)
    return np.abs(change - angles)


def turn_set_errors(recordings: dict) -> tuple[dict, dict]:
    """{source: {walk: |turn-angle error| per INDIP turn}} on the mobgap walks that have turns (the
    gyroscope alone from the magnetometer's first second: only its changes count here)."""
    errors, choices = {}, {}
    for name, rec in recordings.items():
        turns = mobgap_turns(name)
        if not turns:
            continue
        rec = ensure_uniform(rec)
        headings, choices[name] = candidate_headings(rec)
        for source, heading in headings.items():
            errors.setdefault(source, {})[name] = turn_errors(rec.t, heading, turns)
    return errors, choices


# ---------------------------------------------------------------- the candidates and the table

def old_default(recording: Recording):
    """``pdr track``'s default heading before D-4.9 (D-4.6 as it was): with a gyroscope the smoothed
    fused filter of D-4.5 (no re-alignment, its reference field the first block) with the
    self-calibration whenever it fits; without one the self-calibrated magnetometer, else the compass
    column, else the magnetometer. Returns per-sample headings [deg] of the uniform recording."""
    from pdr_lib.heading.fusion import FusedHeading
    from pdr_lib.heading.magcal import CalibrationError, self_calibration
    from pdr_lib.heading.setup import _precalibrated, setup_heading
    from pdr_lib.heading.sources import MagnetometerHeading
    from pdr_lib.track.batch import columns_of

    rec = ensure_uniform(recording)
    cols = columns_of(rec)
    setup = setup_heading(rec, "compass" if rec.has("heading") else "magnetometer", calibration="none")
    calibration = None
    if not _precalibrated(rec.meta):
        try:
            calibration = self_calibration(rec)
        except CalibrationError:
            pass
    if rec.has("gx", "gy", "gz"):
        return FusedHeading(rec.rate_hz, setup.declination_deg, calibration=calibration, field=setup.field,
                            realign_s=None).smoothed(cols)
    if calibration is not None or not rec.has("heading"):
        return MagnetometerHeading(rec.rate_hz, declination_deg=setup.declination_deg,
                                   calibration=calibration).update(cols)
    return setup.source(rec).update(cols)


def candidate_headings(recording: Recording, start_deg: float | None = None) -> dict:
    """Per-sample heading [deg] of the uniform recording for each candidate of the table: the new
    default (``setup_heading``), the old default, the tilt-compensated magnetometer uncalibrated, the
    gyroscope alone (from ``start_deg``, else the magnetometer's first second) and the heading column.
    Every one but the old default is a name ``pdr track --heading NAME`` takes."""
    from pdr_lib.heading.setup import setup_heading
    from pdr_lib.heading.sources import GyroHeading
    from pdr_lib.track.batch import columns_of

    rec = ensure_uniform(recording)
    cols = columns_of(rec)
    setup = setup_heading(rec)
    out = {"default": setup.source(rec).update(cols), "old default": old_default(rec)}
    plain = setup_heading(rec, "magnetometer", calibration="none")
    out["magnetometer, uncalibrated"] = plain.source(rec).update(cols)
    if rec.has("gx", "gy", "gz"):
        if start_deg is None:
            start_deg = circular_mean_deg(out["magnetometer, uncalibrated"][:max(1, int(rec.rate_hz))])
        out["gyro only"] = GyroHeading(rec.rate_hz, start_deg).update(cols)
    if rec.has("heading"):
        out["heading column"] = setup_heading(rec, "compass").source(rec).update(cols)
    return out, f"{setup.name}: {setup.reason}; calibration {setup.calibration_from}"


def _row(set_name, source, errors_per_walk) -> dict:
    pooled = np.concatenate(list(errors_per_walk.values()))
    return {"set": set_name, "source": source, "walks": len(errors_per_walk),
            "median_deg": float(np.median(pooled)), "p90_deg": float(np.percentile(pooled, 90)),
            "walks_off_45": int(sum(np.median(e) > 45 for e in errors_per_walk.values()))}


def stress_set_errors(seeds=range(20), rate_hz: float = 50.0) -> tuple[dict, dict]:
    """{source: {seed: per-sample |error| while walking}} on :func:`stress_walk`'s walks, and the
    default's choice per seed. The gyroscope alone starts from the true heading."""
    errors, choices = {}, {}
    for seed in seeds:
        rec, truth = stress_walk(seed, rate_hz=rate_hz)
        rec = ensure_uniform(rec)
        headings, choices[seed] = candidate_headings(rec, start_deg=float(truth["heading_deg"].iloc[0]))
        for source, heading in headings.items():
            errors.setdefault(source, {})[seed] = walk_errors(rec, truth, heading)
    return errors, choices


def simulated_set_errors(seeds=range(11, 16)) -> tuple[dict, dict]:
    """The same on the simulator's thesis walks (belt, compass column, no gyroscope; truth: the trunk's)."""
    from pdr_lib.simulate import simulate_walk

    errors, choices = {}, {}
    for seed in seeds:
        walk = simulate_walk(route="thesis", user="B", pace="normal", rate_hz=20.0, seed=seed)
        rec = walk.recording
        headings, choices[seed] = candidate_headings(rec)
        between = (rec.truth["walk_start"], rec.truth["walk_end"])
        for source, heading in headings.items():
            errors.setdefault(source, {})[seed] = sample_errors(
                rec.t, heading, walk.truth_path.t, walk.truth_path.heading_deg, between)
    return errors, choices


def segment_set_errors(recordings: dict, min_length_m: float = 4.0) -> tuple[dict, dict]:
    """{source: {walk: |bearing error| of its segments ≥ ``min_length_m``}} against the surveyed
    waypoints (the floor's rotation from the other walks, :func:`evaluate_heading.bearing_errors`)."""
    from pdr_lib.evaluation.heading import bearing_errors, segment_bearings

    tables, choices = {}, {}
    for name, rec in recordings.items():
        rec = ensure_uniform(rec)
        headings, choices[name] = candidate_headings(rec)
        for source, heading in headings.items():
            tables.setdefault(source, {})[name] = segment_bearings(rec.t, heading, rec.truth["checkpoints"],
                                                                   min_length_m)
    errors = {}
    for source, per_walk in tables.items():
        frame = bearing_errors(per_walk)
        errors[source] = {name: group.abs_error_deg.to_numpy() for name, group in frame.groupby("recording")}
    return errors, choices


def heading_sets(stress_seeds=range(20), simulated_seeds=range(11, 16)) -> dict:
    """{set name: (errors, choices)} for every set that is available here."""
    from pdr_lib.studies.heading_corrections import ms_indoor_recordings

    sets = {"stress: handled start, disturbances, gyro bias (simulated)": stress_set_errors(stress_seeds),
            "simulated thesis walks (belt, no gyroscope)": simulated_set_errors(simulated_seeds)}
    shipped = ms_indoor_recordings()
    sets["ms-indoor (data/, Android-calibrated)"] = segment_set_errors(shipped)
    with_column = {n: ms_indoor_streams(r, uncalibrated=False) for n, r in shipped.items()}
    if all(r is not None for r in with_column.values()):
        sets["ms-indoor + its rotation-vector heading"] = segment_set_errors(with_column)
        raw = {n: ms_indoor_streams(r, uncalibrated=True) for n, r in shipped.items()}
        sets["ms-indoor, TYPE_MAGNETIC_FIELD_UNCALIBRATED"] = segment_set_errors(raw)
    if MOBGAP_ORIGINALS.is_dir():
        from pdr_lib.io.recording import read_recording
        from pdr_lib.paths import DATA

        mobgap = {p.stem: read_recording(p) for p in sorted((DATA / "mobgap").glob("*.csv"))}
        sets["mobgap turns (lower back, INDIP yaw rate)"] = turn_set_errors(mobgap)
    return sets


def heading_table(sets: dict) -> pd.DataFrame:
    """One row per set and source: walks, median and 90th percentile |error| [deg] (per sample on the
    simulated sets, per surveyed segment on ms-indoor, per turn on mobgap), walks off by more than 45°
    as a whole."""
    rows = [_row(set_name, source, per_walk) for set_name, (errors, _) in sets.items()
            for source, per_walk in errors.items()]
    return pd.DataFrame(rows)
