"""Where the phone is carried: its frame, the body frame, and walking direction versus pointing.

Phone frame (Android's, used by every importer, :mod:`pdr_lib.io.importers`): x to the right of the
screen, y toward the top edge, z out of the screen; the accelerometer reads the specific force (a
phone lying flat, screen up, reads (0, 0, +g)). iOS apps that report the opposite sign are
negated by their importer.

Body frame (:mod:`pdr_lib.conventions`): x forward, y left, z up.

**Phone held in front** (placement ``"front"``: flat or tilted screen up, top edge pointing where
the walker goes — the way phone PDR data sets are recorded): the body frame is the phone's turned
by −90° about z,

    x_body = y_phone,   y_body = −x_phone,   z_body = z_phone

(:data:`PHONE_TO_BODY`, a proper rotation, determinant +1). The magnetometer heading of the body's
x axis is then the heading of the phone's top edge, i.e. the Android azimuth.

**Any other placement** (pocket, bag, armband, swinging hand, neck pouch): no fixed rotation maps
the phone to the body. The samples are kept in the phone frame (sidecar
``axis_mapping: "phone frame"``). Step detection does not need the body frame — it projects the
specific force on the gravity estimate (:mod:`pdr_lib.steps.vertical`), which is the same in every pose.
Heading does: the tracker's heading is that of the recording's x axis (compass column or
tilt-compensated magnetometer, :mod:`pdr_lib.heading.sources`), i.e. where the *device* points. In a
pocket or a swinging hand that differs from where the walker goes; :func:`walking_axis_offset`
measures by how much, from the accelerometer alone (the principal horizontal axis of the
acceleration, an estimate of the walking line), and notebook 09 reports it per placement. That
estimate is too unstable to correct the heading with (measured on hand-held walks, where the true
offset is 0°: D-9.2), so the tracker applies no correction: for tracking, hold the phone in front;
in other placements only the step count is reliable.
"""

from __future__ import annotations

import numpy as np

from pdr_lib.signal.filters import bandpass, gravity_estimate, lowpass, moving_mean_same, window_samples

#: The placements an importer knows: "front" maps the phone to the body frame, "other" keeps it.
PLACEMENTS = ("front", "other")
#: v_body = PHONE_TO_BODY @ v_phone for a phone held in front, top edge forward.
PHONE_TO_BODY = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
AXIS_MAPPING = {
    "front": "x_fwd = phone y, y_left = -phone x, z_up = phone z (phone held in front, top edge forward)",
    "other": "phone frame (x right of the screen, y top edge, z out of the screen); NOT the body frame",
}


def phone_to_body(vectors, placement: str = "front") -> np.ndarray:
    """(N, 3) phone-frame vectors in the recording's frame for ``placement`` (see module docstring)."""
    vectors = np.asarray(vectors, dtype=float)
    if placement not in PLACEMENTS:
        raise ValueError(f"placement must be one of {PLACEMENTS}, not {placement!r}")
    if placement == "other":
        return vectors.copy()
    # The rows of PHONE_TO_BODY, written out (exact: no 0·x terms, so −0.0 stays −0.0).
    return np.column_stack([vectors[:, 1], -vectors[:, 0], vectors[:, 2]])


def walking_axis_offset(acc, fs: float, window_s: float = 4.0, band_hz: float = 3.0) -> np.ndarray:
    """Per window of ``window_s``: the angle [deg, in [−90, 90)] from the sensor's x axis to the
    walking line, both projected on the horizontal plane.

    The walking line is estimated as the principal axis of the horizontal acceleration (the
    forward–backward sway of each step is the largest horizontal motion of the trunk; PCA, a
    standard estimate — its sign is ambiguous, hence the ±90° range). Gravity is the window's mean
    specific force. Returns one angle per full window; NaN where the sensor's x axis is within 20°
    of vertical (no horizontal projection to speak of).
    """
    acc = np.asarray(acc, dtype=float)
    n = int(round(window_s * fs))
    smooth = lowpass(acc, fs, min(band_hz, 0.45 * fs), zero_phase=True)
    angles = []
    for start in range(0, len(acc) - n + 1, n):
        a = smooth[start:start + n]
        up = a.mean(axis=0)
        up /= np.linalg.norm(up)
        horizontal = a - np.outer(a @ up, up)
        horizontal -= horizontal.mean(axis=0)
        _, _, vt = np.linalg.svd(horizontal, full_matrices=False)
        walk = vt[0]
        x_axis = np.array([1.0, 0.0, 0.0]) - up[0] * up
        if np.linalg.norm(x_axis) < np.sin(np.radians(20)):
            angles.append(np.nan)
            continue
        x_axis /= np.linalg.norm(x_axis)
        left = np.cross(up, x_axis)
        angle = np.degrees(np.arctan2(walk @ left, walk @ x_axis))
        angles.append((angle + 90.0) % 180.0 - 90.0)  # the walking line has no sign
    return np.asarray(angles)


def walking_direction_offset(acc, fs: float, band_hz=(1.3, 4.0), gravity_window_s: float = 1.0) -> float:
    """The signed angle [deg, (−180, 180], positive to the left, i.e. counter-clockwise seen from
    above] from the sensor's x axis to the walking direction, over one stretch of straight walking
    (a few steps at least), both projected on the horizontal plane.

    The walking line is the principal axis of the horizontal acceleration, band-passed to
    ``band_hz`` — the step frequency and its harmonics, above the sideways sway at half the step
    frequency, which otherwise tilts the axis (measured: D-9.2). PCA as in Kunze,
    Lukowicz, Partridge & Begole, "Which way am I facing: inferring horizontal device orientation
    from an accelerometer signal", ISWC 2009. The sign (PCA leaves forward and backward alike) comes
    from the inverted pendulum of walking (Kuo, Donelan & Ruina 2005): the trunk is fastest at
    double support, where the vertical acceleration peaks, so the forward acceleration goes with the
    *rate of change* of the vertical one (it leads it by a quarter step). The axis is turned so that its
    acceleration correlates positively with d(vertical)/dt. The walker's heading is then the
    device heading minus this angle (headings are clockwise). Gravity: the accelerometer averaged
    over ``gravity_window_s``. NaN when the stretch is shorter than two steps' worth of samples.
    """
    acc = np.asarray(acc, dtype=float)
    if len(acc) < max(2 * window_samples(gravity_window_s, fs), int(fs)):
        return float("nan")
    up = gravity_estimate(acc, fs, gravity_window_s)
    up /= np.linalg.norm(up, axis=1, keepdims=True)
    forward = np.array([1.0, 0.0, 0.0]) - up[:, :1] * up  # the sensor's x axis, levelled
    forward /= np.linalg.norm(forward, axis=1, keepdims=True)
    left = np.cross(up, forward)
    moving = bandpass(acc, fs, band_hz[0], min(band_hz[1], 0.45 * fs), zero_phase=True)
    horizontal = np.column_stack((np.sum(moving * forward, axis=1), np.sum(moving * left, axis=1)))
    horizontal -= horizontal.mean(axis=0)
    vertical_rate = np.gradient(np.sum(moving * up, axis=1), 1.0 / fs)
    _, vectors = np.linalg.eigh(horizontal.T @ horizontal)
    axis = vectors[:, 1]  # the largest principal axis (eigh sorts ascending)
    if np.sum((horizontal @ axis) * vertical_rate) < 0:
        axis = -axis  # forward is the way the acceleration follows the vertical's rise
    return float(np.degrees(np.arctan2(axis[1], axis[0])))


# --- where the sensor is worn, when the sidecar does not say (DEVIATIONS D-0.8) -----------------

#: The placement groups the defaults are chosen for (:mod:`pdr_lib.steps.selection`).
GROUPS = ("phones", "waist", "feet")
#: Step band [Hz] (the band-peaks detector's) and the level [m/s², RMS over 1 s] above which a
#: second counts as walking for the features below.
FEATURE_BAND_HZ = (0.6, 3.0)
WALKING_RMS_MS2 = 0.5
#: A foot: its swing turns the sensor faster than any trunk or hand does (the 99th percentile of |ω|)
#: and, without a gyroscope, its heel strikes harder than any pocket (of | |a| − g |); the values of
#: each data set, with the placement removed: D-0.8.
FOOT_GYRO_RADS = 6.0
FOOT_IMPACT_MS2 = 30.0
#: The trunk (belt, lower back): the step band moves the sensor about as much horizontally as
#: vertically (the vertical/horizontal RMS ratio), with soft impacts (99th percentile of | |a| − g |)
#: and a vertical bounce of at least 0.5 m/s² RMS; a phone in the hand is mostly vertical or barely
#: moving, a pocket or a bag strikes harder. The values of each data set, and the narrowest margins
#: (the Sensor Logger walks' bounce, the simulated fast walkers' impacts): D-0.8.
WAIST_MAX_RATIO = 1.55
WAIST_MAX_IMPACT_MS2 = 10.0
WAIST_MIN_VERTICAL_MS2 = 0.5
#: Seconds from the start of a recording that the inference reads.
INFER_SPAN_S = 300.0


class PlacementGuess:
    """A recording's placement group, whether the sidecar stated it, and why (one line for stderr)."""

    __slots__ = ("group", "stated", "reason")

    def __init__(self, group: str, stated: bool, reason: str):
        self.group, self.stated, self.reason = group, stated, reason

    def line(self) -> str | None:
        """The stderr line for an inferred placement (None when the sidecar states it)."""
        if self.stated:
            return None
        return f"placement: {self.group} (inferred: {self.reason}; state it in the sidecar to override)"

    def __repr__(self) -> str:
        return f"PlacementGuess({self.group!r}, stated={self.stated}, reason={self.reason!r})"


def placement_features(acc, fs: float, gyr=None) -> dict:
    """Frame-free features of how the sensor moves while walking (any orientation, any axes).

    Gravity is the 0.3 Hz low-pass of the specific force; the step band (:data:`FEATURE_BAND_HZ`) is
    split into its component along gravity and the rest. Over the walking seconds (step-band RMS over
    1 s above :data:`WALKING_RMS_MS2`; the whole recording if fewer than 2 s): ``vertical_ms2`` and
    ``horizontal_ms2`` (RMS), ``ratio`` (their quotient), ``impact_ms2`` (99th percentile of
    | |a| − g |), ``gyro_rads`` (99th percentile of |ω|, NaN without a gyroscope), ``walking_s``.
    """
    acc = np.asarray(acc, dtype=float)
    gravity = lowpass(acc, fs, min(0.3, 0.2 * fs), zero_phase=True)
    up = gravity / np.maximum(np.linalg.norm(gravity, axis=1, keepdims=True), 1e-9)
    band = bandpass(acc, fs, FEATURE_BAND_HZ[0], min(FEATURE_BAND_HZ[1], 0.45 * fs), zero_phase=True)
    vertical = np.sum(band * up, axis=1)
    horizontal = band - vertical[:, None] * up
    energy = moving_mean_same(vertical ** 2 + np.sum(horizontal ** 2, axis=1), window_samples(1.0, fs))
    walking = np.sqrt(energy) > WALKING_RMS_MS2
    walking_s = float(walking.sum() / fs)
    if walking.sum() < 2 * fs:
        walking = np.ones(len(acc), bool)
    v = float(np.sqrt(np.mean(vertical[walking] ** 2)))
    h = float(np.sqrt(np.mean(np.sum(horizontal[walking] ** 2, axis=1))))
    impact = float(np.percentile(np.abs(np.linalg.norm(acc[walking], axis=1) - 9.80665), 99))
    gyro = float("nan")
    if gyr is not None:
        gyro = float(np.percentile(np.linalg.norm(np.asarray(gyr, float)[walking], axis=1), 99))
    return {"vertical_ms2": v, "horizontal_ms2": h, "ratio": v / h if h > 0 else float("inf"),
            "impact_ms2": impact, "gyro_rads": gyro, "walking_s": walking_s}


def infer_placement(recording) -> PlacementGuess:
    """The placement group from the signal alone (the rule of D-0.8, thresholds above)."""
    if recording.samples is None or len(recording.samples) < 10:
        return PlacementGuess("phones", False, "too few samples to tell; taken as a phone")
    # The first INFER_SPAN_S of the recording: enough walking to tell, and cheap on a day-long file.
    samples = recording.samples.iloc[:max(10, int(INFER_SPAN_S * float(recording.rate_hz)))]
    if len(samples) < 10:
        return PlacementGuess("phones", False, "too few samples to tell; taken as a phone")
    fs = float(recording.rate_hz)
    if len(samples) < 4.0 * fs:  # the zero-phase filters need a few seconds, and so does the verdict
        return PlacementGuess("phones", False, f"{len(samples) / fs:.1f} s recorded, too short to tell;"
                                               " taken as a phone")
    acc = samples[["ax", "ay", "az"]].to_numpy(float)
    gyr = samples[["gx", "gy", "gz"]].to_numpy(float) if {"gx", "gy", "gz"} <= set(samples.columns) else None
    f = placement_features(acc, fs, gyr)
    if f["walking_s"] < 2.0:
        return PlacementGuess("phones", False, f"{f['walking_s']:.1f} s of walking, too little to tell;"
                                               " taken as a phone")
    swinging = f["gyro_rads"] >= FOOT_GYRO_RADS if gyr is not None else f["impact_ms2"] >= FOOT_IMPACT_MS2
    if swinging:
        what = (f"turn rate {f['gyro_rads']:.1f} rad/s >= {FOOT_GYRO_RADS:g}" if gyr is not None
                else f"impacts {f['impact_ms2']:.0f} m/s² >= {FOOT_IMPACT_MS2:g}")
        return PlacementGuess("feet", False, f"{what}, a foot's swing")
    summary = (f"step band vertical/horizontal {f['ratio']:.2f}, impacts {f['impact_ms2']:.1f} m/s²,"
               f" bounce {f['vertical_ms2']:.2f} m/s²")
    if (f["ratio"] <= WAIST_MAX_RATIO and f["impact_ms2"] <= WAIST_MAX_IMPACT_MS2
            and f["vertical_ms2"] >= WAIST_MIN_VERTICAL_MS2):
        return PlacementGuess("waist", False, f"{summary}: a trunk's sway")
    return PlacementGuess("phones", False, f"{summary}: not a trunk's sway")
