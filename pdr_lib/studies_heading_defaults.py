"""A study (issue 21): which heading source should be the default, measured on stress sets as well as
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

The table (:func:`heading_table`) gives, per set and source, the median and 90th percentile of the
|heading error| and the number of walks off by more than 45° as a whole (their median |error|).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .conventions import wrap_degrees
from .evaluate_heading import sample_errors
from .filters import MovingSum, samples_for
from .recording import Recording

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
    from .simulate import simulate_walk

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
    from .simulate.sensors import disturbance_field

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
    heading = np.rad2deg(np.unwrap(np.deg2rad(sensor_heading))) + np.rad2deg(delta)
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
