"""``simulate_walk``: a walker on a route, seen by the thesis's belt sensors, with exact truth.

Pipeline (each stage a function of :mod:`.walker`, :mod:`.sensors`): plan heel strikes along the
route → CoM motion on an internal grid of ≥ 400 Hz (distance along the route, pendulum vertical
velocity, sway, pelvis angles, heading through turns, trunk vibration) → specific force and field
in the sensor frame → anti-aliasing and sampling at ``rate_hz`` → H48C, magnetometer and HMR3300.

Units: s, m, m/s², µT; headings in degrees clockwise from north (true north in the truth, magnetic
north in the compass column); map x east, y north; sensor frame FLU.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from pdr_lib.conventions import STANDARD_GRAVITY, wrap_degrees
from pdr_lib.io.files import atomic_write, directory_lock
from pdr_lib.io.format import RecordingError
from pdr_lib.io.recording import Recording, read_recording, truth_path_file, write_recording
from pdr_lib.io.validate import MIN_RATE_HZ
from pdr_lib.simulate import sensors
from pdr_lib.simulate.route import Polyline, route_polyline
from pdr_lib.simulate.walker import (
    USERS,
    Walker,
    com_vertical_velocity,
    distance_along,
    plan_steps,
    smoothstep,
    step_phase,
    wobble,
)

#: The internal grid is an integer multiple of the output rate, at least this fast.
INTERNAL_MIN_HZ = 400.0
#: Bounds of one run (the work and memory grow with them): a 10 km route, an hour standing.
MAX_ROUTE_M = 10_000.0
MAX_STANDING_S = 3600.0


@dataclass
class Walk:
    """A simulated recording, its per-sample truth, and the hidden parameters that made it."""

    recording: Recording
    truth_path: pd.DataFrame
    hidden: dict = field(default_factory=dict)


def _generator(seed) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.default_rng(seed)


def _walker(user) -> Walker:
    if isinstance(user, Walker):
        return user
    if user not in USERS:
        raise ValueError(f"unknown user {user!r}: use one of {', '.join(USERS)} or a Walker")
    return USERS[user]


def _turn_profile(t, s, turns, window_s, lead):
    """Cumulative heading change [deg] at ``t`` for corners passed at distances ``turns``.

    Each corner's blend touches only its own window (two samples wider, where the smoothstep is
    exactly 0 before and 1 after); the whole angle is added after it through one cumulative sum,
    so the work is linear in corners plus samples (4,000 waypoints took 119 s over the whole grid
    per corner). Where windows do not overlap, the sums are the same floats, added in the same order."""
    change = np.zeros(len(t))
    passed_whole = np.zeros(len(t) + 1)
    for where, angle in turns:
        passed = t[np.searchsorted(s, where)]
        width = window_s * max(abs(angle) / 90.0, 1.0 / 3.0)
        begin = np.searchsorted(t, passed - (lead + 0.5) * width, side="left") - 2
        end = np.searchsorted(t, passed + (0.5 - lead) * width, side="right") + 2
        begin, end = max(begin, 0), min(end, len(t))
        change[begin:end] += angle * smoothstep((t[begin:end] - passed + lead * width) / width + 0.5)
        passed_whole[end] += angle
    change += np.cumsum(passed_whole[:-1])
    return change


def body_motion(walker: Walker, pace: str, plan, route: Polyline, t: np.ndarray, rng) -> dict:
    """CoM and pelvis motion on the grid ``t``: specific force in the map frame, body angles, truth."""
    dt = t[1] - t[0]
    s = distance_along(plan, t, walker.speed_swing)
    speed = np.gradient(s, dt)
    vz = com_vertical_velocity(walker, plan, t, s, speed)
    p = step_phase(plan, t)
    n = len(plan.times) - 1
    envelope = smoothstep(p) * smoothstep(n - p)
    side = 1.0 if plan.feet[0] == "R" else -1.0  # first stance foot is the left when the right swings
    sway = walker.sway_m * side * envelope * np.sin(np.pi * p)
    step_s = float(np.median(np.diff(plan.times)))
    start_heading = float(route.segment_headings[0])
    course = start_heading + _turn_profile(t, s, route.turns, walker.turn_steps * step_s, 0.0)
    trunk = start_heading + _turn_profile(t, s, route.turns, walker.turn_steps * step_s, walker.turn_lead)
    yaw = trunk + walker.pelvis_yaw_deg * side * envelope * np.cos(np.pi * p)
    roll = walker.pelvis_roll_deg * side * envelope * np.sin(np.pi * (p + walker.pelvis_roll_lead))
    pitch = walker.pelvis_pitch_deg * envelope * np.cos(2 * np.pi * p)
    c = np.deg2rad(course)
    sway_speed = np.gradient(sway, dt)
    # Horizontal velocity: along the course, plus the sway to the left of it.
    ve = speed * np.sin(c) - sway_speed * np.cos(c)
    vn = speed * np.cos(c) + sway_speed * np.sin(c)
    acc = np.stack([np.gradient(ve, dt), np.gradient(vn, dt), np.gradient(vz, dt)], axis=1)
    # Heel-strike transients: a damped oscillation at each initial contact, ∝ speed², braking forward.
    # Each transient touches only its own few samples: the range found by bisection (then the exact
    # test on it) keeps this linear in the walk instead of scanning the whole grid for every step.
    duration = 8 * walker.heel_strike_tau_s
    firsts = np.searchsorted(t, plan.times[1:], side="left")
    lasts = np.searchsorted(t, plan.times[1:] + duration + 2 * dt, side="right")
    for k, (hs, foot) in enumerate(zip(plan.times[1:], plan.feet), start=1):
        window = np.arange(firsts[k - 1], lasts[k - 1])
        since = t[window] - hs
        inside = (since >= 0) & (since < duration)
        on, since = window[inside], since[inside]
        v = plan.lengths[k - 1] / (plan.times[k] - plan.times[k - 1])
        pulse = (walker.heel_strike_ms2 * (v / 1.25) ** 2 * np.exp(-since / walker.heel_strike_tau_s)
                 * np.sin(2 * np.pi * walker.heel_strike_hz * since))
        lateral = 0.3 if foot == "L" else -0.3  # the jolt pushes toward the landing foot's side
        acc[on, 0] += pulse * (-0.5 * np.sin(c[on]) - lateral * np.cos(c[on]))
        acc[on, 1] += pulse * (-0.5 * np.cos(c[on]) + lateral * np.sin(c[on]))
        acc[on, 2] += pulse
    # Trunk vibration, given along the course (forward, left) and up.
    vib = wobble(walker, plan, t, rng)
    acc[:, 0] += vib[:, 0] * np.sin(c) - vib[:, 1] * np.cos(c)
    acc[:, 1] += vib[:, 0] * np.cos(c) + vib[:, 1] * np.sin(c)
    acc[:, 2] += vib[:, 2]
    force = acc + np.array([0.0, 0.0, STANDARD_GRAVITY])
    x, y = route.position(s)
    return {"s": s, "x": x, "y": y, "course": course, "trunk": trunk, "yaw": yaw, "pitch": pitch,
            "roll": roll, "force_map": force, "vertical_speed": vz}


def simulate_walk(route="thesis", user="B", pace="normal", rate_hz: float = 20.0, seed=1,
                  length_m: float = 75.0, standing_s=(2.0, 2.0), effects: dict | None = None) -> Walk:
    """Simulate one walk along ``route`` and what the thesis's belt sensors record of it.

    ``route``: ``"thesis"`` (Table 6.3.1), ``"straight"`` (north, ``length_m``) or a list of (x, y)
    waypoints [m, x east, y north]. ``user``: ``"A" | "B" | "C"`` (Table 5.2.1) or a
    :class:`~pdr_lib.simulate.walker.Walker`. ``pace``: ``"slow" | "normal" | "fast"``.
    ``rate_hz``: output rate (the internal grid is an integer multiple ≥ 400 Hz). ``seed``: an int
    or a ``numpy.random.Generator`` — the only source of randomness. ``standing_s``: seconds still
    before and after walking. ``effects``: switches of :data:`~pdr_lib.simulate.sensors.DEFAULT_EFFECTS`.

    Returns a :class:`Walk`: ``recording`` (samples, sidecar metadata and ``truth``),
    ``truth_path`` (per-sample true position and headings) and ``hidden`` (the drawn mounting
    rotation, wearer distortion, anomalies and step plan — for teaching, not for estimators).
    """
    if not (np.isfinite(rate_hz) and MIN_RATE_HZ <= rate_hz <= 1000.0):
        raise ValueError(f"rate must be between {MIN_RATE_HZ:g} and 1000 Hz (slower, no step can be "
                         f"detected), got {rate_hz!r}")
    if len(standing_s) != 2 or not all(np.isfinite(s) and 0 <= s <= MAX_STANDING_S for s in standing_s):
        raise ValueError(f"standing_s must be two durations between 0 and {MAX_STANDING_S:g} s "
                         f"(before, after), got {tuple(standing_s)!r}")
    rng = _generator(seed)
    walker = _walker(user)
    effects = sensors.effects_with(effects)
    polyline = Polyline(route_polyline(route, length_m))
    if polyline.length > MAX_ROUTE_M:  # the work grows with the route: bound it before planning
        raise ValueError(f"the route is {polyline.length:.4g} m long; the simulator walks at most "
                         f"{MAX_ROUTE_M:g} m in one run")
    plan = plan_steps(walker, pace, polyline, float(standing_s[0]), rng)
    # ``standing_s[1]`` counts from the last heel strike (the stop after it included, where it fits).
    duration = float(plan.times[-1] + max(standing_s[1], plan.settle_s))
    factor = int(np.ceil(INTERNAL_MIN_HZ / rate_hz))
    internal_hz = rate_hz * factor
    t_int = np.arange(int(np.ceil((duration + 1.0) * internal_hz)) + 1) / internal_hz
    motion = body_motion(walker, pace, plan, polyline, t_int, rng)

    mount = sensors.mounting(rng, effects["tilt"])
    body = sensors.rotations(motion["yaw"], motion["pitch"], motion["roll"])
    sensor_rot = body @ mount
    force = sensors.to_body(sensor_rot, motion["force_map"])
    field = sensors.earth_field_enu(sensors.ATHENS_FIELD["intensity_uT"],
                                    sensors.ATHENS_FIELD["inclination_deg"],
                                    sensors.ATHENS_FIELD["declination_deg"])
    disturbances = sensors.place_disturbances(polyline.points, polyline.length, rng, effects["disturbances"])
    field_map = field[None, :] + sensors.disturbance_field(disturbances, motion["x"], motion["y"])
    soft, hard = sensors.wearer_distortion(rng, effects)
    mag = sensors.to_body(sensor_rot, field_map) @ soft.T + hard

    out_t = sensors.sample_times(duration, rate_hz, rng, effects)
    if effects["antialias"]:
        sos = sensors.antialias_sos(rate_hz, internal_hz)
        force_f, mag_f = sensors.lowpass_causal(sos, force), sensors.lowpass_causal(sos, mag)
    else:
        force_f, mag_f = force, mag
    pick = np.interp(out_t, t_int, np.arange(len(t_int)))  # fractional index: jittered times interpolate

    def at_out(values):
        index = np.arange(len(t_int))
        return np.stack([np.interp(pick, index, values[:, i]) for i in range(values.shape[1])], axis=1)

    acc_out = sensors.accelerometer(at_out(force_f), rng, effects)
    mag_out = at_out(mag_f)
    if effects["noise"]:
        mag_out = mag_out + rng.normal(0.0, sensors.MAG_NOISE_UT, mag_out.shape)
    heading, pitch, roll = sensors.hmr3300(mag, force, internal_hz, out_t, t_int, rng, effects)

    def truth_at(name):
        return np.interp(out_t, t_int, motion[name])

    sensor_heading = wrap_degrees(truth_at("yaw") + np.degrees(np.arctan2(mount[1, 0], mount[0, 0])))
    truth_path = pd.DataFrame({
        "t": out_t, "x": truth_at("x"), "y": truth_at("y"),
        "heading_deg": wrap_degrees(truth_at("trunk")),
        "sensor_heading_deg": sensor_heading,
        "course_deg": wrap_degrees(truth_at("course")),
        "distance_m": truth_at("s"),
    })
    samples = pd.DataFrame({"t": out_t, "ax": acc_out[:, 0], "ay": acc_out[:, 1], "az": acc_out[:, 2],
                            "mx": mag_out[:, 0], "my": mag_out[:, 1], "mz": mag_out[:, 2],
                            "heading": heading, "pitch": pitch, "roll": roll})
    meta = _sidecar(walker, pace, route, rate_hz, seed, effects, plan, polyline, motion, t_int)
    hidden = {"mount": mount, "soft_iron": soft, "hard_iron_uT": hard, "disturbances": disturbances,
              "internal_hz": internal_hz, "plan": plan, "walker": walker}
    return Walk(Recording(samples, meta), truth_path, hidden)


def _sidecar(walker, pace, route, rate_hz, seed, effects, plan, polyline, motion, t_int) -> dict:
    field = sensors.ATHENS_FIELD
    # While walking the distance along the route rises strictly, so it can be inverted.
    walking = (t_int > plan.times[0]) & (t_int < plan.end)
    inner = np.interp(polyline.vertex_s[1:-1], motion["s"][walking], t_int[walking])
    passes = [float(plan.times[0]), *map(float, inner), plan.end]
    checkpoints = [{"t": round(float(t), 6), "x": float(x), "y": float(y)}
                   for t, (x, y) in zip(passes, polyline.points)]
    return {
        "name": "simulated walk",
        "source": "simulated",
        "simulator": "pdr_lib.simulate (inverted-pendulum gait model; see notebooks/07_simulator.ipynb)",
        "placement": "waist belt (simulated H48C accelerometer and HMR3300 compass)",
        "rate_hz": float(rate_hz),
        "units": {"t": "s", "acc": "m/s^2", "mag": "uT", "heading": "deg (magnetic, cw from north)",
                  "pitch": "deg", "roll": "deg"},
        "declination_deg": field["declination_deg"],
        "geomagnetic_field": field,
        "seed": seed if isinstance(seed, int) else None,
        "user": walker.name, "leg_m": walker.leg_m, "height_m": round(float(walker.height), 4), "pace": pace,
        "route": route if isinstance(route, str) else [[float(x), float(y)] for x, y in route],
        "effects": effects,
        "start": {"x": float(polyline.points[0, 0]), "y": float(polyline.points[0, 1]),
                  "heading_deg": float(polyline.segment_headings[0])},
        "truth": {
            "step_times": [round(float(v), 6) for v in plan.times[1:]],
            "step_lengths": [round(float(v), 6) for v in plan.lengths],
            "step_feet": list(plan.feet),
            "checkpoints": checkpoints,
            "distance_m": round(float(polyline.length), 6),
            "walk_start": round(float(plan.times[0]), 6),
            "walk_end": round(plan.end, 6),
        },
    }


def write_walk(walk: Walk, path) -> Path:
    """Write the recording (CSV + JSON sidecar) and ``<name>.truth.csv``; byte-identical per seed.

    The samples are written exactly (shortest round-trip decimals): read back, they are the walk in
    memory bit for bit, so ``pdr track`` on the file and a notebook on ``simulate_walk`` agree.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    truth = walk.truth_path
    formats = ["%.6f" if c == "t" else "%.5f" for c in truth.columns]
    # Each file is replaced whole (atomic_write); the folder lock keeps two runs writing the same
    # walk from leaving one's CSV beside the other's truth.
    with directory_lock(path.parent):
        path = write_recording(walk.recording, path, exact=True)
        with atomic_write(truth_path_file(path)) as stream:
            np.savetxt(stream, truth.to_numpy(dtype=float), fmt=formats, delimiter=",",
                       header=",".join(truth.columns), comments="")
    return path


def read_walk(path) -> Walk:
    """Read back what :func:`write_walk` wrote (recording, sidecar and per-sample truth)."""
    recording = read_recording(path)
    truth_file = truth_path_file(path)
    if not truth_file.exists():
        raise RecordingError(truth_file, "no per-sample truth beside the recording (<name>.truth.csv)")
    truth_path = pd.read_csv(truth_file)
    missing = [c for c in ("t", "x", "y", "heading_deg") if c not in truth_path.columns]
    if missing:
        raise RecordingError(truth_file, "missing truth column", line=1, column=missing[0])
    if len(truth_path) != len(recording.samples):
        raise RecordingError(truth_file, f"{len(truth_path)} truth rows for {len(recording.samples)} samples")
    return Walk(recording, truth_path)
