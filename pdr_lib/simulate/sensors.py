"""Sensor models: the H48C accelerometer, a 3-axis magnetometer, the HMR3300 compass, and timing.

Everything is computed on the simulator's internal grid (≥ 400 Hz), then filtered and sampled at
the output rate. Units: m/s², µT, degrees at the compass output; sensor frame FLU (x forward,
y left, z up); map frame ENU. Randomness only from the caller's ``numpy.random.Generator``.

Sources of the numbers (the notebook ``07_simulator`` shows each effect alone):

* H48C (Parallax #28026 module, docs/devices.md): ±3 g range, 12-bit MCP3204, 0.0022 g per count;
* geomagnetic field at Athens (37.98° N, 23.73° E), mid-2009, IGRF-14 (computed with ``ppigrf``
  2.1.0): F = 45.71 µT, inclination +54.50° (down), declination +3.61° (east);
* HMR3300 (Honeywell datasheet, docs/devices.md): 8 Hz heading output, 0.1° resolution, 1° RMS level
  and 3° RMS within ±30° tilt; tilt from its own accelerometer (ADXL213);
* wearer distortion and local disturbances: sizes measured on real data in the notebook (the
  body-worn ellipse of ch. 4.3, an indoor phone magnetometer along a surveyed path).
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from pdr_lib.conventions import STANDARD_GRAVITY

#: H48C: counts per g and full scale (docs/devices.md; Parallax's (axis − vRef)/4095 · 3.3/0.3663).
H48C_G_PER_COUNT = 0.0022
H48C_RANGE_G = 3.0
#: Athens, 2009-06-01, IGRF-14 (ppigrf 2.1.0): total intensity µT, inclination and declination deg.
ATHENS_FIELD = {"intensity_uT": 45.71, "inclination_deg": 54.50, "declination_deg": 3.61,
                "place": "Athens 37.98 N 23.73 E", "date": "2009-06-01", "model": "IGRF-14"}
#: HMR3300 output: update rate, resolution, and its own (level) heading error.
HMR3300_RATE_HZ = 8.0
HMR3300_RESOLUTION_DEG = 0.1
HMR3300_LEVEL_ERROR_DEG = 1.0

#: Every switchable sensor effect: (on by default?, what it is). Timing faults are off by default.
EFFECTS = {
    "antialias": (True, "low-pass before sampling (off: samples picked from the 400 Hz signal)"),
    "noise": (True, "white noise on accelerometer and magnetometer"),
    "bias": (True, "constant accelerometer bias per axis"),
    "quantisation": (True, "H48C counts (0.0022 g) and ±3 g clipping"),
    "tilt": (True, "the belt's mounting tilt"),
    "hard_iron": (True, "wearer's (and carried devices') constant field"),
    "soft_iron": (True, "wearer's field-dependent distortion"),
    "disturbances": (True, "steel, lifts: local magnetic anomalies along the route"),
    "compass_error": (True, "HMR3300's own heading error and 0.1° resolution"),
    "compass_hold": (True, "HMR3300 updates at 8 Hz, held between updates"),
    "jitter": (False, "timestamp jitter"),
    "drops": (False, "dropped samples"),
}
DEFAULT_EFFECTS = {name: on for name, (on, _) in EFFECTS.items()}

#: Sizes of the effects (all switchable above); the notebook gives each its source or measurement.
ACC_NOISE_MS2 = 0.02         # white noise σ per sample, m/s² (≈ 1 count)
ACC_BIAS_MS2 = 0.1           # bias σ per axis, m/s²
MOUNT_PITCH_DEG = 10.0       # σ of the belt's pitch, degrees (sized on mobgap standing: D-S.4)
MOUNT_ROLL_DEG = 4.0         # σ of the belt's roll, degrees (sized on mobgap standing: D-S.4)
MAG_NOISE_UT = 0.05          # white noise σ, µT
HARD_IRON_UT = 3.0           # σ per axis, µT
SOFT_IRON = 0.05             # σ of the symmetric distortion matrix's entries (I + E)
DISTURBANCE_EVERY_M = 20.0   # one anomaly per this many metres of route, on average
DISTURBANCE_UT = (5.0, 20.0)  # peak size range, µT
DISTURBANCE_SIGMA_M = 1.5    # spatial extent (Gaussian σ), m
COMPASS_TILT_TAU_S = 0.5     # HMR3300's tilt from its accelerometer, low-passed with this τ
JITTER_S = 0.002             # σ of timestamp jitter, s
DROP_PROBABILITY = 0.01      # chance that a sample is lost


def effects_with(overrides: dict | None) -> dict:
    """The default effects with ``overrides``; unknown names are an error."""
    effects = dict(DEFAULT_EFFECTS)
    for name, value in (overrides or {}).items():
        if name not in effects:
            raise ValueError(f"unknown sensor effect {name!r}: known are {', '.join(effects)}")
        effects[name] = bool(value)
    return effects


def earth_field_enu(intensity_uT: float, inclination_deg: float, declination_deg: float) -> np.ndarray:
    """The geomagnetic field (east, north, up) in µT; positive inclination points down."""
    inc, dec = np.deg2rad([inclination_deg, declination_deg])
    horizontal = intensity_uT * np.cos(inc)
    return np.array([horizontal * np.sin(dec), horizontal * np.cos(dec), -intensity_uT * np.sin(inc)])


def rotations(heading_deg, pitch_deg, roll_deg) -> np.ndarray:
    """(N, 3, 3) body→map rotations, the vectorised :func:`pdr_lib.conventions.rotation_body_to_map`."""
    angles = (heading_deg, pitch_deg, roll_deg)
    h, p, r = (np.atleast_1d(np.deg2rad(np.asarray(a, dtype=float))) for a in angles)
    n = max(len(h), len(p), len(r))
    h, p, r = (np.broadcast_to(a, (n,)) for a in (h, p, r))
    zero, one = np.zeros(n), np.ones(n)

    def stack(rows):
        return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)

    # The same factors, in the same order, as conventions.rotation_body_to_map.
    level = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    turn = stack([[np.cos(h), np.sin(h), zero], [-np.sin(h), np.cos(h), zero], [zero, zero, one]])
    pitch = stack([[np.cos(p), zero, -np.sin(p)], [zero, one, zero], [np.sin(p), zero, np.cos(p)]])
    roll = stack([[one, zero, zero], [zero, np.cos(r), -np.sin(r)], [zero, np.sin(r), np.cos(r)]])
    return turn @ level @ pitch @ roll


def to_body(rot: np.ndarray, vectors_map: np.ndarray) -> np.ndarray:
    """Map-frame vectors (N, 3) or (3,) expressed in the body frames ``rot`` (N, 3, 3)."""
    return np.einsum("nji,nj->ni", rot, np.broadcast_to(vectors_map, (len(rot), 3)))


def mounting(rng, on: bool) -> np.ndarray:
    """A fixed belt tilt as a body→sensor-mount rotation (3, 3): pitch and roll ~ N(0, σ)."""
    if not on:
        return np.eye(3)
    pitch, roll = rng.normal(0.0, [MOUNT_PITCH_DEG, MOUNT_ROLL_DEG])
    # Body-to-mount = pitch @ roll in FLU: strip the map's 'level' factor off a heading-0 rotation.
    return rotations([0.0], [0.0], [0.0])[0].T @ rotations([0.0], [pitch], [roll])[0]


def antialias_sos(rate_hz: float, internal_hz: float):
    """4th-order Butterworth low-pass at 0.4 × the output rate (causal, as an analogue filter is)."""
    return signal.butter(4, 0.4 * rate_hz, btype="low", fs=internal_hz, output="sos")


def lowpass_causal(sos, x: np.ndarray) -> np.ndarray:
    """Causal filtering along axis 0, started in its steady state for the first sample."""
    zi = signal.sosfilt_zi(sos)[:, :, None] * x[0][None, None, :]
    return signal.sosfilt(sos, x, axis=0, zi=zi)[0]


def accelerometer(specific_force: np.ndarray, rng, effects: dict) -> np.ndarray:
    """H48C output in m/s² from the true specific force (N, 3) at the output rate."""
    out = specific_force.copy()
    if effects["bias"]:
        out = out + rng.normal(0.0, ACC_BIAS_MS2, 3)
    if effects["noise"]:
        out = out + rng.normal(0.0, ACC_NOISE_MS2, out.shape)
    if effects["quantisation"]:
        step = H48C_G_PER_COUNT * STANDARD_GRAVITY
        full = H48C_RANGE_G * STANDARD_GRAVITY
        out = np.round(np.clip(out, -full, full) / step) * step
    return out


def wearer_distortion(rng, effects: dict) -> tuple[np.ndarray, np.ndarray]:
    """(soft-iron matrix (3, 3), hard-iron vector (3,) µT) of the wearer, in the sensor frame."""
    soft = np.eye(3)
    if effects["soft_iron"]:
        e = rng.normal(0.0, SOFT_IRON, (3, 3))
        soft = soft + (e + e.T) / 2
    hard = rng.normal(0.0, HARD_IRON_UT, 3) if effects["hard_iron"] else np.zeros(3)
    return soft, hard


def place_disturbances(route_points: np.ndarray, length_m: float, rng, on: bool) -> list[dict]:
    """Local anomalies near the route: centre (x, y) m, field (e, n, u) µT at the centre, extent m."""
    if not on:
        return []
    count = max(1, int(round(length_m / DISTURBANCE_EVERY_M)))
    seg = np.diff(route_points, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    cumulative = np.concatenate([[0.0], np.cumsum(seg_len)])
    found = []
    for where in np.sort(rng.uniform(0.0, length_m, count)):
        k = min(int(np.searchsorted(cumulative, where, side="right") - 1), len(seg) - 1)
        along = seg[k] / seg_len[k]
        base = route_points[k] + along * (where - cumulative[k])
        side = rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 2.0)
        centre = base + side * np.array([-along[1], along[0]])
        direction = rng.standard_normal(3)
        size = rng.uniform(*DISTURBANCE_UT)
        found.append({"x": float(centre[0]), "y": float(centre[1]),
                      "field_uT": [float(v) for v in size * direction / np.linalg.norm(direction)],
                      "sigma_m": DISTURBANCE_SIGMA_M})
    return found


#: Beyond this many σ an anomaly's weight exp(−d²/2σ²) is exactly 0.0 in float64 (exp(−800)).
_CUTOFF_SIGMAS = 40.0
#: Cell keys ix·stride + iy: floor positions stay far below ±stride/2 cells.
_CELL_STRIDE = 1 << 32


def disturbance_field(disturbances: list[dict], x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Sum of the anomalies' fields (N, 3) µT (east, north, up) at floor positions (x, y)."""
    total = np.zeros((len(x), 3))
    if not disturbances or len(x) == 0:
        return total
    # Linear in the walk: each anomaly is evaluated only on the floor cells around it. Farther than
    # _CUTOFF_SIGMAS·σ its Gaussian weight underflows to exactly 0.0, so the sum is bit-identical to
    # evaluating every anomaly everywhere.
    reach = _CUTOFF_SIGMAS * max(d["sigma_m"] for d in disturbances)
    cells = np.floor(np.column_stack([x, y]) / reach).astype(np.int64)
    keys = cells[:, 0] * _CELL_STRIDE + cells[:, 1]
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]
    for d in disturbances:
        cx, cy = int(np.floor(d["x"] / reach)), int(np.floor(d["y"] / reach))
        near = []
        for ix in (cx - 1, cx, cx + 1):  # the 3 × 3 cells around the anomaly, one column at a time
            lo = np.searchsorted(sorted_keys, ix * _CELL_STRIDE + cy - 1, side="left")
            hi = np.searchsorted(sorted_keys, ix * _CELL_STRIDE + cy + 1, side="right")
            near.append(order[lo:hi])
        rows = np.sort(np.concatenate(near))
        weight = np.exp(-((x[rows] - d["x"]) ** 2 + (y[rows] - d["y"]) ** 2) / (2 * d["sigma_m"] ** 2))
        total[rows] += weight[:, None] * np.asarray(d["field_uT"])[None, :]
    return total


def tilt_from_specific_force(f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(pitch, roll) [deg] of a sensor whose specific force (FLU) is ``f`` (N, 3)."""
    pitch = np.degrees(np.arctan2(f[:, 0], np.hypot(f[:, 1], f[:, 2])))
    roll = np.degrees(np.arctan2(f[:, 1], f[:, 2]))
    return pitch, roll


def tilt_compensated_heading(mag: np.ndarray, pitch_deg, roll_deg) -> np.ndarray:
    """Heading [deg, cw from the field's north] of the x axis, the field levelled by pitch and roll."""
    p, r = np.deg2rad(pitch_deg), np.deg2rad(roll_deg)
    mx, my, mz = mag[:, 0], mag[:, 1], mag[:, 2]
    # Level frame = pitch @ roll applied to the sensor vector (see conventions.rotation_body_to_map).
    left_r = np.cos(r) * my - np.sin(r) * mz
    up_r = np.sin(r) * my + np.cos(r) * mz
    forward = np.cos(p) * mx - np.sin(p) * up_r
    return np.mod(np.degrees(np.arctan2(left_r, forward)), 360.0)


def hmr3300(mag_internal, force_internal, internal_hz, out_t, t_internal, rng, effects):
    """HMR3300 heading, pitch, roll [deg] at times ``out_t``: tilt-compensated, 8 Hz, 0.1°, held.

    The compass levels its field with a tilt from its own accelerometer, low-passed (τ =
    ``COMPASS_TILT_TAU_S``) — so walking accelerations leak into its heading, as they do in a real
    one. Its own error (``HMR3300_LEVEL_ERROR_DEG`` RMS, correlated over ~2 s) is added.
    """
    b, a = signal.butter(1, 1.0 / (2 * np.pi * COMPASS_TILT_TAU_S), fs=internal_hz)
    zi = signal.lfilter_zi(b, a)[:, None] * force_internal[0][None, :]
    smooth = signal.lfilter(b, a, force_internal, axis=0, zi=zi)[0]
    if effects["compass_hold"]:
        phase = rng.uniform(0.0, 1.0 / HMR3300_RATE_HZ)
        updates = np.arange(t_internal[0] + phase, t_internal[-1], 1.0 / HMR3300_RATE_HZ)
    else:
        updates = np.asarray(out_t)
    idx = np.clip(np.round((updates - t_internal[0]) * internal_hz).astype(int), 0, len(t_internal) - 1)
    pitch, roll = tilt_from_specific_force(smooth[idx])
    heading = tilt_compensated_heading(mag_internal[idx], pitch, roll)
    if effects["compass_error"]:
        # AR(1) error with ~2 s correlation, stationary σ = the datasheet's level accuracy.
        phi = np.exp(-1.0 / (HMR3300_RATE_HZ * 2.0))
        e = signal.lfilter([np.sqrt(1 - phi**2)], [1, -phi], rng.standard_normal(len(updates)))
        heading = heading + HMR3300_LEVEL_ERROR_DEG * e
        res = HMR3300_RESOLUTION_DEG
        heading, pitch, roll = (np.round(v / res) * res for v in (heading, pitch, roll))
    heading = np.mod(heading, 360.0)
    if effects["compass_hold"]:
        # Each output sample shows the latest update (the first update is shown until then).
        k = np.clip(np.searchsorted(updates, out_t, side="right") - 1, 0, len(updates) - 1)
        return heading[k], pitch[k], roll[k]
    return heading, pitch, roll


def sample_times(duration_s: float, rate_hz: float, rng, effects: dict) -> np.ndarray:
    """Output sample times: a uniform grid, optionally jittered and with dropped samples."""
    t = np.arange(int(np.floor(duration_s * rate_hz)) + 1) / rate_hz
    if effects["jitter"]:
        t = t + rng.normal(0.0, JITTER_S, len(t))
        t = np.maximum.accumulate(np.maximum(t, 0.0))
        t = t + np.arange(len(t)) * 1e-6  # strictly increasing after clipping
    if effects["drops"]:
        keep = rng.random(len(t)) >= DROP_PROBABILITY
        keep[0] = keep[-1] = True
        t = t[keep]
    return t
