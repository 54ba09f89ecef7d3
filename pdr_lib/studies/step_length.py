"""Measuring the step-length models (thesis ch. 5) on real walks and simulated users.

Walks of known length become :class:`Walk` records — the per-step features of
:mod:`pdr_lib.length.models`, each step's heading change, the walked distance, who walked it — from:

* mobgap's INDIP walking bouts (:func:`mobgap_walks`): the reference heel strikes are the steps,
  the bout's reference length the distance, so the models are judged on step *length* alone; the
  heading change per step is the yaw rate (gyroscope projected on the gravity estimate) integrated
  over the step;
* any recording run through the tracker (:func:`tracked_walk`): detected steps, end to end.

:func:`evaluate` then gives each model's distance error per walk, uncalibrated (only the person's
height) and calibrated on one walk of the same person (the others judged). Units: m, s, m/s², deg.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd
from scipy import signal

from pdr_lib.io.recording import Recording
from pdr_lib.length import models as sl
from pdr_lib.signal.filters import moving_average_causal
from pdr_lib.steps.vertical import vertical_acceleration
from pdr_lib.track.params import TrackerParams

#: Tracker settings that keep every step feature, so every model can be fitted on the same steps.
ALL_FEATURES = TrackerParams(step_features="all")
#: Gravity estimate for the yaw rate: zero-phase low-pass at this cut-off [Hz].
GRAVITY_LOWPASS_HZ = 0.2


@dataclass
class Walk:
    """One walk of known length: features per step, heading change per step [deg], distance [m]."""

    name: str
    person: str
    height_m: float
    distance_m: float
    features: sl.StepFeatures
    turn_deg: np.ndarray
    straight: bool

    @property
    def n_steps(self) -> int:
        return len(self.features)


def yaw_deg(recording: Recording) -> np.ndarray:
    """Heading change [deg, cumulative, clockwise positive] from the gyroscope about the vertical."""
    fs = recording.rate_hz
    sos = signal.butter(2, GRAVITY_LOWPASS_HZ, fs=fs, output="sos")
    up = signal.sosfiltfilt(sos, recording.acc, axis=0)
    up /= np.linalg.norm(up, axis=1, keepdims=True)
    rate = (recording.samples[["gx", "gy", "gz"]].to_numpy() * up).sum(axis=1)  # rad/s about up
    return -np.rad2deg(np.cumsum(rate) / fs)  # counter-clockwise about up is a heading decrease


def mobgap_walks(recordings, min_steps: int = 4) -> list[Walk]:
    """Every INDIP walking bout with at least ``min_steps`` heel strikes, as a :class:`Walk`.

    The bout's n heel strikes make n − 1 steps (each from one heel strike to the next), which cover
    the bout's reference length.
    """
    walks = []
    for recording in recordings:
        fs = recording.rate_hz
        vertical = vertical_acceleration(recording.acc, fs, "auto")
        yaw = yaw_deg(recording)
        person = recording.meta["participant"]
        for k, bout in enumerate(recording.truth["walking_bouts"]):
            heel = np.asarray(bout["step_times"], float)
            if len(heel) < min_steps:
                continue
            index = np.round((heel - recording.t[0]) * fs).astype(int)
            features = sl.features_from_signal(vertical, fs, index).select(slice(1, None))
            turn = stride_turn_deg(yaw[index])[1:]
            walks.append(Walk(f"{recording.name} bout {k + 1}", recording.name.split("-Test")[0],
                              float(person["height_m"]), float(bout["length_m"]), features, turn,
                              "Test5" in recording.name))
    return walks


def stride_turn_deg(heading_at_steps) -> np.ndarray:
    """Heading change per step [deg]: half the change over the stride ending at it (two steps), so
    the trunk's left-right yaw within a stride (±4°) cancels; the first two steps use what there is."""
    h = np.unwrap(np.deg2rad(np.asarray(heading_at_steps, dtype=float)))
    back2 = np.concatenate((h[:1], h[:1], h[:-2]))[: len(h)]
    span = np.minimum(np.arange(len(h)), 2)
    return np.rad2deg(np.abs(h - back2)) / np.maximum(span, 1)


def crop(recording: Recording, t0: float, t1: float) -> Recording:
    """The part of a recording between ``t0`` and ``t1`` [s] (e.g. one walk of known length)."""
    inside = (recording.samples["t"] >= t0) & (recording.samples["t"] <= t1)
    return replace(recording, samples=recording.samples[inside].reset_index(drop=True))


def walk_length(model: sl.StepLengthModel, walk: Walk, turn_half_deg: float | None = None) -> float:
    """The walk's distance [m] under ``model``; turning steps shortened when ``turn_half_deg`` is set."""
    lengths = model.lengths(walk.features)
    if turn_half_deg is not None:
        lengths = lengths * sl.turn_factor(walk.turn_deg, turn_half_deg)
    return float(lengths.sum())




def fit_on(model: sl.StepLengthModel, walks, turn_half_deg: float | None = None) -> sl.StepLengthModel:
    """:func:`step_length.fit_model` on walks, with turning steps' basis terms shortened too."""
    sums, distances = [], []
    for walk in walks:
        basis = model.basis(walk.features)
        if turn_half_deg is not None:
            basis = basis * sl.turn_factor(walk.turn_deg, turn_half_deg)[:, None]
        sums.append(basis.sum(axis=0))
        distances.append(walk.distance_m)
    return sl.fit_model_from_sums(model, np.array(sums), np.array(distances))


def evaluate(walks: list[Walk], models=None, turn_half_deg: float | None = None,
             calibration: str = "longest") -> pd.DataFrame:
    """Signed distance error [%] of every model on every walk, uncalibrated and calibrated.

    Uncalibrated: :func:`step_length.default_model` with the person's height. Calibrated: that
    model fitted on one walk of the same person (``calibration``: ``"longest"`` walk, or
    ``"straight"`` — their first straight walk, else their longest) and judged on their other walks.
    """
    rows = []
    for name in models or sl.MODELS:
        for person in sorted({w.person for w in walks}):
            mine = [w for w in walks if w.person == person]
            base = sl.default_model(name, mine[0].height_m)
            pick = _calibration_walk(mine, calibration)
            calibrated = fit_on(base, [pick], turn_half_deg)
            for walk in mine:
                row = {"model": name, "person": person, "walk": walk.name, "straight": walk.straight,
                       "distance_m": walk.distance_m, "n_steps": walk.n_steps,
                       "uncalibrated_%": 100 * (walk_length(base, walk, turn_half_deg) / walk.distance_m - 1)}
                if walk is not pick:
                    estimate = walk_length(calibrated, walk, turn_half_deg)
                    row["calibrated_%"] = 100 * (estimate / walk.distance_m - 1)
                rows.append(row)
    return pd.DataFrame(rows)


def _calibration_walk(walks: list[Walk], how: str) -> Walk:
    if how == "straight":
        straight = [w for w in walks if w.straight]
        if straight:
            return straight[0]
    return max(walks, key=lambda w: w.distance_m)


def summary(errors: pd.DataFrame) -> pd.DataFrame:
    """Mean |error| [%] per model (over walks), and its spread over people (min–max of their means)."""
    out = []
    for model, group in errors.groupby("model", sort=False):
        row = {"model": model}
        for column in ("uncalibrated_%", "calibrated_%"):
            per_person = group.groupby("person")[column].apply(lambda e: e.abs().mean())
            row[f"{column[:-2]} mean |err| %"] = group[column].abs().mean()
            row[f"{column[:-2]} per person %"] = f"{per_person.min():.1f}–{per_person.max():.1f}"
        out.append(row)
    return pd.DataFrame(out).set_index("model")


def with_gyro_heading(recording: Recording) -> Recording:
    """The recording with a ``heading`` column from the integrated yaw rate (for turn shortening only:
    the heading *changes* are what matter, and a gyroscope gives them where an uncalibrated
    magnetometer does not)."""
    samples = recording.samples.copy()
    samples["heading"] = np.mod(yaw_deg(recording), 360.0)
    return replace(recording, samples=samples)


def tracked_walks(recordings, config_for, params: TrackerParams = ALL_FEATURES) -> list[Walk]:
    """End to end: each recording tracked (``config_for(recording) -> StepConfig``), one :class:`Walk`
    per recording from the steps inside its reference walking bouts (distance: the bouts' lengths).
    ``params``: the tracker's settings (every step feature kept; e.g. another ``min_swing``)."""
    walks = []
    for recording in recordings:
        bouts = recording.truth["walking_bouts"]
        result = config_for(recording).track(with_gyro_heading(recording), params, declination_deg=0.0)
        t = result.steps["t"].to_numpy()
        inside = np.zeros(len(t), bool)
        for bout in bouts:
            inside |= (t >= bout["start"]) & (t <= bout["end"])
        from pdr_lib.track.step_config import features_of

        features, turn = features_of(result)
        person = recording.meta["participant"]
        walks.append(Walk(recording.name, recording.name.split("-Test")[0], float(person["height_m"]),
                          float(sum(b["length_m"] for b in bouts)), features.select(inside), turn[inside],
                          "Test5" in recording.name))
    return walks


# --- the K puzzle: what (A_max − A_min) is depends on units, sample rate and filter -------------

#: The setups K is measured under: name → (rate [Hz] or None for the native rate, smoothing [samples]).
K_SETUPS = {"native rate, raw": (None, 1), "native rate, 0.4 s average": (None, "0.4s"),
            "20 Hz, raw": (20.0, 1), "20 Hz, 8-sample average": (20.0, 8)}


def delta_a_per_step(t, vertical, step_times, rate_hz: float | None, window) -> np.ndarray:
    """(A_max − A_min) [m/s²] of each step (between consecutive ``step_times``) under one setup.

    ``rate_hz``: resample linearly to it first (a slow poll of the sensor, as the thesis's 20 Hz
    timer read the H48C); ``window``: trailing moving average in samples, or ``"0.4s"``.
    """
    t = np.asarray(t, float)
    v = np.asarray(vertical, float)
    if rate_hz is not None:
        grid = np.arange(t[0], t[-1], 1.0 / rate_hz)
        v, t = np.interp(grid, t, v), grid
    fs = 1.0 / np.median(np.diff(t))
    n = int(round(0.4 * fs)) if window == "0.4s" else int(window)
    if n > 1:
        v = moving_average_causal(v, n)
        v[: n - 1] = np.nan  # not yet a full window
    out = []
    for start, end in zip(step_times[:-1], step_times[1:]):
        inside = (t >= start) & (t <= end)
        segment = v[inside]
        segment = segment[np.isfinite(segment)]
        out.append(np.ptp(segment) if segment.size >= 2 else np.nan)
    return np.array(out)


def k_by_setup(recording: Recording, step_times, step_lengths) -> dict:
    """Weinberg's K (Σ L / Σ ΔA^¼, for ΔA in g and in m/s²) of one walk under every setup of
    :data:`K_SETUPS`. ``step_lengths[i]`` is the step from ``step_times[i]`` to ``step_times[i + 1]``."""
    vertical = vertical_acceleration(recording.acc, recording.rate_hz, "auto")
    lengths = np.asarray(step_lengths, float)
    row = {}
    for name, (rate, window) in K_SETUPS.items():
        delta = delta_a_per_step(recording.t, vertical, np.asarray(step_times, float), rate, window)
        ok = np.isfinite(delta) & np.isfinite(lengths)
        for units in ("g", "m/s2"):
            row[(name, units)] = float(lengths[ok].sum() / sl.weinberg(delta[ok], 1.0, units).sum())
    return row


def simulated_k_rows(users, paces=("normal",), rates=(20.0, 100.0), seed: int = 1) -> list[dict]:
    """:func:`k_by_setup` on simulated straight 75 m walks (true step times and lengths)."""
    from pdr_lib.simulate import simulate_walk

    rows = []
    for user in users:
        for pace in paces:
            for rate in rates:
                rec = simulate_walk(route="straight", user=user, pace=pace, rate_hz=rate, seed=seed).recording
                times, lengths = np.asarray(rec.truth["step_times"]), np.asarray(rec.truth["step_lengths"])
                # step_lengths[i] ends at step_times[i]: the step between times i and i + 1 is i + 1.
                k = k_by_setup(rec, times, lengths[1:len(times)])
                rows.append({"data": f"simulated {user}", "pace": pace, "recorded at Hz": rate, **k})
    return rows


def mobgap_k_rows(recordings, straight_only: bool = True) -> list[dict]:
    """:func:`k_by_setup` on mobgap bouts: step length = half the reference stride it ends."""
    rows = []
    for rec in recordings:
        if straight_only and "Test5" not in rec.name:
            continue
        for bout in rec.truth["walking_bouts"]:
            heel = np.asarray(bout["step_times"], float)
            halves = np.array([np.nan if s is None else s / 2 for s in bout["stride_lengths"]], float)
            halves = np.concatenate((halves, np.full(max(len(heel) - len(halves), 0), np.nan)))
            # Step i (heel i → i + 1) lies in strides i − 1 and i (each heel i → i + 2): their mean half.
            pair = np.vstack((np.concatenate(([np.nan], halves[:len(heel) - 2])), halves[:len(heel) - 1]))
            known = np.isfinite(pair).sum(axis=0)
            lengths = np.where(known > 0, np.nansum(pair, axis=0) / np.maximum(known, 1), np.nan)
            rows.append({"data": rec.name, "pace": "own", "recorded at Hz": rec.rate_hz,
                         **k_by_setup(rec, heel, lengths)})
    return rows


# --- turning steps --------------------------------------------------------------------------------


def stride_turn_table(recordings) -> pd.DataFrame:
    """Per reference stride of mobgap: its length [m], Weinberg's two steps with K = 1 (ΔA in g),
    and the heading change per step (half the stride's yaw change) [deg]."""
    rows = []
    for recording in recordings:
        fs = recording.rate_hz
        vertical = vertical_acceleration(recording.acc, fs, "auto")
        yaw = yaw_deg(recording)
        for bout in recording.truth["walking_bouts"]:
            heel = np.asarray(bout["step_times"], float)
            index = np.round((heel - recording.t[0]) * fs).astype(int)
            root = sl.weinberg(sl.features_from_signal(vertical, fs, index).delta_a, 1.0, "g")
            for i, stride in enumerate(bout["stride_lengths"]):
                if stride is None or i + 2 >= len(index):
                    continue
                rows.append({"recording": recording.name, "stride_m": stride,
                             "weinberg_K1_m": float(root[i + 1] + root[i + 2]),
                             "turn_per_step_deg": abs(float(yaw[index[i + 2]] - yaw[index[i]])) / 2})
    table = pd.DataFrame(rows)
    table["K"] = table.stride_m / table.weinberg_K1_m
    return table


#: Heading-change bins [deg per step] for the turn table.
TURN_BINS = (0.0, 5.0, 15.0, 30.0, 45.0, 200.0)


def turn_bins(table: pd.DataFrame) -> pd.DataFrame:
    """Median K (stride / Weinberg's with K = 1) per bin of heading change per step."""
    labels = [f"{a:g}–{b:g}°" for a, b in zip(TURN_BINS[:-1], TURN_BINS[1:])]
    binned = pd.cut(table.turn_per_step_deg, TURN_BINS, labels=labels, right=False)
    out = table.groupby(binned, observed=False).agg(
        strides=("K", "size"), median_turn_deg=("turn_per_step_deg", "median"), median_K=("K", "median"))
    out["relative to straight"] = out.median_K / out.median_K.iloc[0]
    return out


def fit_turn_half_deg(table: pd.DataFrame, straight_deg: float = 5.0) -> float:
    """The ``half`` of :func:`step_length.turn_factor` that best fits K(Δh) = K₀ / (1 + Δh/half).

    K₀ is the median K of the strides turning less than ``straight_deg`` per step; then least
    squares on ``K₀/K − 1 = Δh / half`` over all strides (a line through the origin).
    """
    k0 = float(table.K[table.turn_per_step_deg < straight_deg].median())
    y = k0 / table.K.to_numpy() - 1.0
    x = table.turn_per_step_deg.to_numpy()
    return float(np.dot(x, x) / np.dot(x, y))


# --- Table 5.2.2: 75 m at three paces by three users ----------------------------------------------

#: The thesis's Table 5.2.2 [m estimated of 75 m]: user → (normal, slow, fast).
THESIS_TABLE_5_2_2 = {"A": {"normal": 75.3, "slow": 74.2, "fast": 73.5},
                      "B": {"normal": 75.5, "slow": 74.6, "fast": 73.3},
                      "C": {"normal": 74.9, "slow": 76.0, "fast": 72.8}}


def simulated_walk_features(user: str, pace: str, seed: int, detector: str = "chapter6",
                            length_m: float = 75.0) -> Walk:
    """A simulated straight walk, tracked (its detected steps' features), as a :class:`Walk`."""
    from pdr_lib.simulate import USERS, simulate_walk
    from pdr_lib.track.step_config import StepConfig, features_of

    walker = USERS[user]
    recording = simulate_walk(route="straight", user=user, pace=pace, rate_hz=20.0, seed=seed,
                              length_m=length_m).recording
    result = StepConfig(sl.default_model(), detector, None).track(recording, ALL_FEATURES)
    features, turn = features_of(result)
    return Walk(f"sim {user} {pace} seed {seed}", user, float(walker.height), float(length_m), features,
                turn, True)


def table_5_2_2(users=("A", "B", "C"), paces=("normal", "slow", "fast"), seed: int = 1,
                calibration_seed: int = 100, models=None) -> pd.DataFrame:
    """Distance [m] each model gives for 75 m walked at each pace, calibrated on the user's own
    normal-pace 75 m walk (another seed), and uncalibrated (height only) — beside the thesis's."""
    rows = []
    for user in users:
        calibration = simulated_walk_features(user, "normal", calibration_seed)
        for k, pace in enumerate(paces):
            walk = simulated_walk_features(user, pace, seed + k)
            row = {"user": user, "pace": pace, "thesis (Weinberg, own K)": THESIS_TABLE_5_2_2[user][pace]}
            for name in models or sl.MODELS:
                base = sl.default_model(name, walk.height_m)
                row[f"{name} calibrated"] = walk_length(fit_on(base, [calibration]), walk)
                if name == sl.DEFAULT_MODEL:
                    row[f"{name} uncalibrated"] = walk_length(base, walk)
            rows.append(row)
    return pd.DataFrame(rows)


# --- Table 5.2.1: K per user ------------------------------------------------------------------------

#: The thesis's Table 5.2.1: user → (leg length [m], K).
THESIS_TABLE_5_2_1 = {"A": (0.94, 0.50), "B": (1.06, 0.55), "C": (1.08, 0.57)}
#: The two setups of Table 5.2.1: the thesis's exact one, and the one its printed K fit.
EXACT_SETUP = ("20 Hz, raw", "g")
TABLE_SETUP = ("20 Hz, 8-sample average", "m/s2")


def table_5_2_1(recordings, seed: int = 1) -> pd.DataFrame:
    """K per simulated user (Table 5.2.1's leg lengths) and per real person, in the two setups."""
    from pdr_lib.simulate import USERS

    rows = []
    for row in simulated_k_rows(list(THESIS_TABLE_5_2_1), rates=(20.0,), seed=seed):
        user = row["data"].split()[-1]
        leg, k_thesis = THESIS_TABLE_5_2_1[user]
        rows.append({"who": f"simulated {user}", "leg_m": leg, "height_m": round(USERS[user].height, 3),
                     "walks": "75 m straight, normal", "K thesis setup (g)": row[EXACT_SETUP],
                     "K smoothed (m/s²)": row[TABLE_SETUP], "thesis K (Table 5.2.1)": k_thesis})
    by_person: dict[str, list] = {}
    for rec in recordings:
        by_person.setdefault(rec.name.split("-Test")[0], []).append(rec)
    for person, recs in sorted(by_person.items()):
        straight = [r for r in recs if "Test5" in r.name]
        k_rows = mobgap_k_rows(straight or recs, straight_only=bool(straight))
        meta = recs[0].meta["participant"]
        rows.append({"who": f"real {person}", "leg_m": np.nan, "height_m": meta["height_m"],
                     "walks": f"{len(k_rows)} {'straight walks' if straight else 'daily-living bouts'}",
                     "K thesis setup (g)": float(np.mean([r[EXACT_SETUP] for r in k_rows])),
                     "K smoothed (m/s²)": float(np.mean([r[TABLE_SETUP] for r in k_rows])),
                     "thesis K (Table 5.2.1)": np.nan})
    return pd.DataFrame(rows).set_index("who")


# --- the tracker's defaults: which detector × model, measured over all of data/ (D-5.8) ---------


def error_budget(recordings, config_for, turn_half_deg: float | None = sl.TURN_HALF_DEG) -> pd.DataFrame:
    """Per mobgap recording, the end-to-end distance error split into count and length.

    ``count %``: steps the tracker counts inside the reference bouts against the reference steps
    (n − 1 per bout of n heel strikes); ``length/step %``: its mean step against the true mean step;
    ``total %`` = (1 + count)(1 + length) − 1. ``reference steps %``: the same model (person's
    height, uncalibrated) on the reference heel strikes — the error length alone leaves.
    """
    tracked = {w.name: w for w in tracked_walks(recordings, config_for)}
    reference = mobgap_walks(recordings, min_steps=2)
    rows = []
    for name, walk in tracked.items():
        mine = [r for r in reference if r.name.startswith(name + " bout")]
        n_ref = sum(r.n_steps for r in mine)
        model = sl.default_model(sl.DEFAULT_MODEL, walk.height_m)
        estimate = walk_length(model, walk, turn_half_deg)
        with_reference = sum(walk_length(model, r, turn_half_deg) for r in mine)
        mean_step = estimate / max(walk.n_steps, 1)
        rows.append({"recording": name, "person": walk.person, "reference steps": n_ref,
                     "counted": walk.n_steps, "count %": 100 * (walk.n_steps / n_ref - 1),
                     "length/step %": 100 * (mean_step / (walk.distance_m / n_ref) - 1),
                     "total %": 100 * (estimate / walk.distance_m - 1),
                     "reference steps %": 100 * (with_reference / walk.distance_m - 1)})
    return pd.DataFrame(rows)


def tracked_counts(recordings, detector: str) -> pd.DataFrame:
    """The tracker's step count (``detector``) against each recording's reference steps."""
    from pdr_lib.evaluation.accuracy import steps_accuracy
    from pdr_lib.io.recording import ensure_uniform
    from pdr_lib.track.step_config import StepConfig

    rows = []
    for recording in recordings:
        result = StepConfig(sl.default_model(), detector).track(ensure_uniform(recording))
        score = steps_accuracy(result.steps["t"].to_numpy(), recording)
        rows.append({"recording": recording.name, "placement": recording.meta.get("placement", ""),
                     "reference": score["reference_steps"], "counted": score["detected_in_scope"],
                     "count %": score["count_error_pct"], "f1": score["f1"]})
    return pd.DataFrame(rows)


def stepped_distance(recordings, detector: str, height_m: float | None = None) -> pd.DataFrame:
    """Per walk with surveyed checkpoints: the distance stepped from the first checkpoint to the last
    (default model, ``height_m`` or 1.70 m) against the route through them by straight legs."""
    from pdr_lib.evaluation.walks import track_walks
    from pdr_lib.track.step_config import StepConfig

    walks = track_walks(recordings, step_config=StepConfig(sl.default_model(height_m=height_m), detector))
    rows = []
    for walk in walks:
        first, last = walk.checkpoints[0]["t"], walk.checkpoints[-1]["t"]
        inside = (walk.steps.t > first) & (walk.steps.t <= last)
        stepped = float(walk.steps.length_m[inside].sum())
        rows.append({"recording": walk.name, "route_m": walk.route_m, "stepped_m": stepped,
                     "steps": int(inside.sum()), "distance %": 100 * (stepped / walk.route_m - 1)})
    return pd.DataFrame(rows)


def simulated_route_runs(walks, detector: str, models=None) -> pd.DataFrame:
    """Simulated walks (``{seed: simulate.Walk}``) tracked as ``pdr track`` does — default heading,
    the walker's height from the sidecar — with ``detector``: per walk the step count against the
    truth, and per model the distance error [%] and, for the default model, the final error as %
    of the distance (the route's end point against the estimate after the last step)."""
    from pdr_lib.heading.setup import setup_heading
    from pdr_lib.track.defaults import height_of
    from pdr_lib.track.step_config import StepConfig, features_of

    rows = []
    for seed, walk in walks.items():
        rec = walk.recording
        checkpoints, distance = rec.truth["checkpoints"], rec.truth["distance_m"]
        end = np.array([checkpoints[-1]["x"], checkpoints[-1]["y"]])
        height = height_of(rec.meta)[0]
        params = replace(ALL_FEATURES, start_x=checkpoints[0]["x"], start_y=checkpoints[0]["y"])
        config = StepConfig(sl.default_model(height_m=height), detector)
        result = config.track(rec, params, heading_source=setup_heading(rec).source(rec))
        features, turn = features_of(result)
        walk_ = Walk(str(seed), rec.meta.get("user", ""), height, distance, features, turn, False)
        row = {"seed": seed, "true steps": len(rec.truth["step_times"]), "counted": len(result.steps),
               "final %": float(100 * np.hypot(*(result.track[-1, 1:] - end)) / distance)}
        for name in models or sl.MODELS:
            length = walk_length(sl.default_model(name, height), walk_, config.turn_half_deg)
            row[f"{name} distance %"] = 100 * (length / distance - 1)
        rows.append(row)
    return pd.DataFrame(rows)


def indoor_positions(recordings, detector: str, heading_sources=None, fix_every: int = 3,
                     min_route_m: float = 50.0) -> dict:
    """The walks with surveyed points (``data/ms-indoor``) tracked as ``pdr track`` does — its heading
    (:func:`pdr_lib.heading.setup.setup_heading`), the default model (1.70 m) — with ``detector``.

    Returns the steps, the legs between surveyed points without a step, the 75th percentile of the
    checkpoint errors [m] with a fix at every ``fix_every``-th point (smoothed, the fix filter's
    defaults; scored at the others) and without fixes on the walks of ≥ ``min_route_m``.
    ``heading_sources``: recording name → heading source (built once for many detectors).
    """
    from pdr_lib.evaluation.walks import score_walks, spread, track_walks
    from pdr_lib.heading.setup import setup_heading
    from pdr_lib.track.fixes import FixFilterParams
    from pdr_lib.track.step_config import StepConfig

    sources = heading_sources or {r.name: setup_heading(r).source(r) for r in recordings}
    walks = track_walks(recordings, heading_source_for=lambda r: sources[r.name],
                        step_config=StepConfig(sl.default_model(), detector))
    empty = 0
    for walk in walks:
        t = walk.steps["t"].to_numpy(float)
        empty += sum(not ((t > a["t"]) & (t <= b["t"])).any()
                     for a, b in zip(walk.checkpoints[:-1], walk.checkpoints[1:], strict=True))
    fixed = score_walks(walks, fix_every=fix_every, method="smooth", params=FixFilterParams())
    return {"steps": int(sum(len(w.steps) for w in walks)), "empty legs": int(empty),
            "fix p75 m": spread(fixed)["p75_m"],
            "no-fix long p75 m": spread(score_walks(walks), min_route_m)["p75_m"]}


def detector_grid(sets: dict, detectors, calibration: str = "straight",
                  turn_half_deg: float | None = sl.TURN_HALF_DEG) -> pd.DataFrame:
    """Every detector × the default model on every kind of truth in ``data/`` and the simulator.

    ``sets``: ``mobgap``, ``oxford``, ``gaitmap``, ``ms-indoor`` (lists of recordings) and
    ``simulated`` (``{seed: simulate.Walk}``). One row per detector: mean |error| [%] of the
    distance on mobgap (uncalibrated, calibrated on one walk of the same person), of the count on
    oxford and gaitmap, of the distance stepped between checkpoints on ms-indoor, the ms-indoor
    positions (:func:`indoor_positions`: legs without a step, 75th percentile with a fix at every
    3rd point and without fixes on the long walks), and of the count, the distance and the final
    position (median) on the simulated route.
    """
    from pdr_lib.heading.setup import setup_heading
    from pdr_lib.track.step_config import StepConfig

    sources = {r.name: setup_heading(r).source(r) for r in sets["ms-indoor"]}
    rows = []
    for detector in detectors:
        walks = tracked_walks(sets["mobgap"],
                              lambda r, d=detector: StepConfig(sl.default_model(), d, turn_half_deg))
        mobgap = summary(evaluate(walks, [sl.DEFAULT_MODEL], turn_half_deg, calibration)).iloc[0]
        counts = {name: tracked_counts(sets[name], detector)["count %"].abs()
                  for name in ("oxford", "gaitmap")}
        indoor = stepped_distance(sets["ms-indoor"], detector)["distance %"].abs()
        positions = indoor_positions(sets["ms-indoor"], detector, sources)
        route = simulated_route_runs(sets["simulated"], detector, [sl.DEFAULT_MODEL])
        rows.append({"detector": detector,
                     "mobgap steps": sum(w.n_steps for w in walks),
                     "mobgap uncalibrated %": mobgap["uncalibrated mean |err| %"],
                     "mobgap calibrated %": mobgap["calibrated mean |err| %"],
                     "oxford count %": counts["oxford"].mean(), "oxford worst %": counts["oxford"].max(),
                     "gaitmap count %": counts["gaitmap"].mean(),
                     "ms-indoor distance %": indoor.mean(), "ms-indoor worst %": indoor.max(),
                     "ms-indoor steps": positions["steps"], "ms-indoor empty legs": positions["empty legs"],
                     "ms-indoor fix/3 p75 m": positions["fix p75 m"],
                     "ms-indoor no-fix long p75 m": positions["no-fix long p75 m"],
                     "simulated count %": (100 * (route["counted"] / route["true steps"] - 1)).abs().mean(),
                     "simulated distance %": route[f"{sl.DEFAULT_MODEL} distance %"].abs().mean(),
                     "simulated final % (median)": route["final %"].median()})
    return pd.DataFrame(rows).set_index("detector")


def leave_one_person_out(recordings, detector: str = "chapter6",
                         calibration: str = "straight") -> pd.DataFrame:
    """The default model end to end on mobgap with its two constants fitted on the *other* people.

    The sensor-height ratio (:data:`step_length.SENSOR_HEIGHT_PER_HEIGHT`, 0.60) and the turn constant
    (:data:`step_length.TURN_HALF_DEG`, 31°) were read off these same three people; here each person
    is judged with the ratio of the other two's sidecars and a ``half`` fitted on the other two's
    strides (:func:`fit_turn_half_deg`). One row per walk: the constants used, the signed distance
    error uncalibrated and calibrated on one walk of the same person (``calibration``).
    """
    from pdr_lib.track.step_config import StepConfig

    walks = tracked_walks(recordings, lambda r: StepConfig(sl.default_model(), detector))
    strides = stride_turn_table(recordings)
    strides["person"] = strides.recording.str.split("-Test").str[0]
    ratio = {}
    for rec in recordings:
        p = rec.meta["participant"]
        ratio[rec.name.split("-Test")[0]] = p["sensor_height_m"] / p["height_m"]
    rows = []
    for person in sorted({w.person for w in walks}):
        others = [r for name, r in ratio.items() if name != person]
        r_out = float(np.mean(others))
        half = fit_turn_half_deg(strides[strides.person != person])
        mine = [w for w in walks if w.person == person]
        model = sl.ZijlstraHof(sensor_height_m=r_out * mine[0].height_m)
        pick = _calibration_walk(mine, calibration)
        calibrated = fit_on(model, [pick], half)
        for walk in mine:
            row = {"person": person, "walk": walk.name, "sensor ratio": r_out, "turn_half_deg": half,
                   "uncalibrated_%": 100 * (walk_length(model, walk, half) / walk.distance_m - 1)}
            if walk is not pick:
                row["calibrated_%"] = 100 * (walk_length(calibrated, walk, half) / walk.distance_m - 1)
            rows.append(row)
    return pd.DataFrame(rows)


def reference_recording_walks(recordings) -> list[Walk]:
    """One :class:`Walk` per mobgap recording from its reference heel strikes (all bouts joined):
    what a perfect step detector would give the length models, on the end-to-end walks' footing."""
    by_recording: dict[str, list[Walk]] = {}
    for bout in mobgap_walks(recordings, min_steps=2):
        by_recording.setdefault(bout.name.split(" bout")[0], []).append(bout)
    return [Walk(name, bouts[0].person, bouts[0].height_m, float(sum(b.distance_m for b in bouts)),
                 sl.StepFeatures.concat(b.features for b in bouts),
                 np.concatenate([b.turn_deg for b in bouts]), bouts[0].straight)
            for name, bouts in by_recording.items()]


#: Which column of :func:`detector_grid` decides each placement group's default detector: the waist
#: by the real walks' distance (mean of uncalibrated and calibrated), the feet by the count (they have
#: no distance truth). Phones: :data:`PHONE_COUNT_TARGET_PCT` first, then the positions.
GROUP_CRITERIA = {"waist": ("mobgap uncalibrated %", "mobgap calibrated %"),
                  "phones": ("oxford count %", "ms-indoor fix/3 p75 m"), "feet": ("gaitmap count %",)}
#: The project's step-count target for phones [%]: a phone's detector must count the Oxford phones
#: within it (mean |error|) before the hand-held walks' positions decide (D-5.8).
PHONE_COUNT_TARGET_PCT = 1.0


def choose_track_detectors(grid: pd.DataFrame) -> dict[str, str]:
    """Per placement group, the detector of ``grid`` (not ``auto``) with the smallest criterion.

    Phones are judged by both of their columns in turn: among the detectors that count the Oxford
    phones within :data:`PHONE_COUNT_TARGET_PCT`, the one with the smallest 75th percentile at the
    ms-indoor checkpoints (a fix at every 3rd point) — a phone's track is judged where it goes, not
    only by how many steps it takes; if none meets the target, the best count.
    """
    named = grid.drop(index=[d for d in grid.index if d == "auto"])
    chosen = {}
    for group, columns in GROUP_CRITERIA.items():
        if group == "phones":
            count, position = columns
            meeting = named[named[count] <= PHONE_COUNT_TARGET_PCT]
            chosen[group] = str(meeting[position].idxmin() if len(meeting) else named[count].idxmin())
        else:
            chosen[group] = str(named[list(columns)].mean(axis=1).idxmin())
    return chosen


def simulated_route_spread(users=("A", "B", "C"), paces=("slow", "normal", "fast"), seeds=range(11, 16),
                           detector: str = "auto") -> pd.DataFrame:
    """:func:`simulated_route_runs` for every simulated user and pace on the thesis route: per
    user × pace the mean |count error|, the median distance error and the median / worst final
    error [%] over ``seeds``."""
    from pdr_lib.simulate import simulate_walk

    rows = []
    for user in users:
        for pace in paces:
            walks = {s: simulate_walk(route="thesis", user=user, pace=pace, rate_hz=20.0, seed=s)
                     for s in seeds}
            runs = simulated_route_runs(walks, detector, [sl.DEFAULT_MODEL])
            rows.append({"user": user, "pace": pace,
                         "count %": float((100 * (runs["counted"] / runs["true steps"] - 1)).abs().mean()),
                         "distance % (median)": float(runs[f"{sl.DEFAULT_MODEL} distance %"].median()),
                         "final % (median)": float(runs["final %"].median()),
                         "final % (worst)": float(runs["final %"].max())})
    return pd.DataFrame(rows)


#: Bins of step duration [s] and of stride length [m] for :func:`ratio_by`.
DURATION_BINS = (0.0, 0.55, 0.65, 0.8, 3.0)
STRIDE_BINS = (0.0, 0.6, 0.8, 1.0, 2.0)


def stride_model_table(recordings, turn_half_deg: float | None = sl.TURN_HALF_DEG) -> pd.DataFrame:
    """Per reference stride of mobgap: its length [m], the default model's two steps (person's
    height, uncalibrated, turning steps shortened as the tracker does) [m], their ratio, the mean
    step duration [s], the heading change per step [deg] and the two steps' mean vertical range
    [m/s²] and variance [(m/s²)²] — where the model's length error sits."""
    rows = []
    for recording in recordings:
        fs = recording.rate_hz
        vertical = vertical_acceleration(recording.acc, fs, "auto")
        yaw = yaw_deg(recording)
        model = sl.default_model(sl.DEFAULT_MODEL, float(recording.meta["participant"]["height_m"]))
        for bout in recording.truth["walking_bouts"]:
            heel = np.asarray(bout["step_times"], float)
            index = np.round((heel - recording.t[0]) * fs).astype(int)
            features = sl.features_from_signal(vertical, fs, index)
            lengths = model.lengths(features)
            if turn_half_deg is not None:
                lengths = lengths * sl.turn_factor(stride_turn_deg(yaw[index]), turn_half_deg)
            for i, stride in enumerate(bout["stride_lengths"]):
                if stride is None or i + 2 >= len(index):
                    continue
                two = [i + 1, i + 2]  # the stride's two steps
                rows.append({"recording": recording.name, "stride_m": stride,
                             "model_m": float(lengths[i + 1] + lengths[i + 2]),
                             "step_duration_s": float(heel[i + 2] - heel[i]) / 2,
                             "turn_per_step_deg": abs(float(yaw[index[i + 2]] - yaw[index[i]])) / 2,
                             "delta_a": float(np.mean(features.delta_a[two])),
                             "variance": float(np.mean(features.variance[two]))})
    table = pd.DataFrame(rows)
    table["ratio"] = table.model_m / table.stride_m
    return table


def ratio_by(table: pd.DataFrame, column: str, bins) -> pd.DataFrame:
    """Strides, their share of the distance and the median model / true ratio per bin of ``column``."""
    binned = pd.cut(table[column], bins, right=False)
    out = table.groupby(binned, observed=False).agg(strides=("ratio", "size"), true_m=("stride_m", "sum"),
                                                    model_m=("model_m", "sum"),
                                                    median_ratio=("ratio", "median"))
    out["share of distance"] = out.true_m / out.true_m.sum()
    out["sum ratio"] = out.model_m / out.true_m
    return out.drop(columns=["true_m", "model_m"])


#: The model families of :func:`fitted_models_lopo`: the columns of their least-squares basis.
FITTED_FAMILIES = {
    "default × scale": ("default",),
    "frequency (5.3)": ("H", "H·f"),
    "Weinberg (5.2)": ("H·Δa^¼",),
    "Weinberg + constant": ("H", "H·Δa^¼"),
    "variance": ("H", "H·√var"),
    "frequency + Weinberg": ("H", "H·f", "H·Δa^¼"),
    "frequency + variance (Ladetto-like)": ("H", "H·f", "H·√var"),
}


def fitted_models_lopo(per_stride: pd.DataFrame, heights: dict[str, float],
                       turn_half_deg: float | None = sl.TURN_HALF_DEG) -> pd.DataFrame:
    """Could a model fitted on these people size a new person's walk? Leave one person out.

    On the reference strides of :func:`stride_model_table` (the reference heel strikes as steps: no
    detector error), each family of :data:`FITTED_FAMILIES` is fitted on the *other* two people's
    recordings — least squares on each recording's summed length over its true summed length, the
    quantity that is judged — and judged on the third person's recordings. Every basis column is
    scaled by the person's height ``heights[recording]`` [m] (as the uncalibrated default is) and by
    the tracker's turn factor (none when ``turn_half_deg`` is None); ``default`` is the default model's
    own stride, as :func:`stride_model_table` sized it. One row per family: the mean |error| per
    recording [%] and the signed errors. The first row is the default, not fitted.
    """
    table = per_stride.assign(person=per_stride.recording.str.split("-Test").str[0])
    height = table.recording.map(heights).to_numpy(dtype=float)
    turn = (np.ones(len(table)) if turn_half_deg is None
            else sl.turn_factor(table.turn_per_step_deg.to_numpy(), turn_half_deg))
    frequency = 1.0 / np.clip(table.step_duration_s.to_numpy(), 1.0 / sl.MAX_STEP_HZ, 1.0 / sl.MIN_STEP_HZ)
    columns = {"default": table.model_m.to_numpy(), "H": height * turn, "H·f": height * frequency * turn,
               "H·Δa^¼": height * table.delta_a.to_numpy() ** 0.25 * turn,
               "H·√var": height * np.sqrt(table.variance.to_numpy()) * turn}
    recordings = table.recording.to_numpy()
    names = sorted(set(recordings))

    def errors(predicted, judged) -> list[float]:
        return [100 * (predicted[recordings == r].sum() / table.stride_m[recordings == r].sum() - 1)
                for r in names if r in judged]

    rows = [{"family": "default (not fitted)", "fitted on": "—",
             "errors_%": errors(columns["default"], names)}]
    for family, used in FITTED_FAMILIES.items():
        basis = np.column_stack([columns[c] for c in used])
        found = []
        for person in sorted(set(table.person)):
            train = sorted(set(recordings[table.person != person]))
            sums = np.array([basis[recordings == r].sum(axis=0) for r in train])
            truth = np.array([table.stride_m[recordings == r].sum() for r in train])
            coef, *_ = np.linalg.lstsq(sums / truth[:, None], np.ones(len(train)), rcond=None)
            found += errors(basis @ coef, set(recordings[table.person == person]))
        rows.append({"family": family, "fitted on": "the other two people", "errors_%": found})
    out = pd.DataFrame(rows)
    out.insert(2, "mean |error| %", [float(np.mean(np.abs(e))) for e in out["errors_%"]])
    out["errors_%"] = [" ".join(f"{e:+.1f}" for e in errs) for errs in out["errors_%"]]
    return out
