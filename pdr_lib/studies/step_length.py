"""Measuring the step-length models (thesis ch. 5) on real walks and simulated users.

Walks of known length become :class:`Walk` records — the per-step features of
:mod:`pdr_lib.length.models`, each step's heading change, the walked distance, who walked it — from:

* mobgap's INDIP walking bouts (:func:`mobgap_walks`): the reference heel strikes are the steps,
  the bout's reference length the distance, so the models are judged on step *length* alone; the
  heading change per step is the yaw rate (gyroscope projected on the gravity estimate) integrated
  over the step;
* any recording run through the tracker (:func:`tracked_walks`): detected steps, end to end.

:func:`evaluate` then gives each model's distance error per walk, uncalibrated (only the person's
height) and calibrated on one walk of the same person (the others judged); the turning steps
(:func:`stride_turn_table`, :func:`fit_turn_half_deg`), the end-to-end error split into count and
length (:func:`distance_error_budget`), leave one person out, and where along the strides the default
model's error sits (:func:`stride_model_table`, :func:`fitted_models_lopo`). Units: m, s, m/s², deg.

Weinberg's K and the thesis's Tables 5.2.1–5.2.2 are measured in :mod:`pdr_lib.studies.weinberg_k`,
the tracker's default detector per placement in :mod:`pdr_lib.studies.detector_choice`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd
from scipy import signal

from pdr_lib.io.recording import Recording
from pdr_lib.length import models as length_models
from pdr_lib.signal.yaw import yaw_about_up_deg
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
    features: length_models.StepFeatures
    turn_deg: np.ndarray
    straight: bool

    @property
    def n_steps(self) -> int:
        return len(self.features)


def yaw_deg(recording: Recording) -> np.ndarray:
    """Heading change [deg, cumulative, clockwise positive] from the gyroscope about the vertical
    (gravity: the accelerometer low-passed at :data:`GRAVITY_LOWPASS_HZ`, zero phase), by the
    rectangle rule of :func:`pdr_lib.signal.yaw.yaw_about_up_deg`."""
    fs = recording.rate_hz
    sos = signal.butter(2, GRAVITY_LOWPASS_HZ, fs=fs, output="sos")
    up = signal.sosfiltfilt(sos, recording.acc, axis=0)
    up /= np.linalg.norm(up, axis=1, keepdims=True)
    return yaw_about_up_deg(recording.samples[["gx", "gy", "gz"]].to_numpy(), up, rule="rectangle", fs=fs)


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
            features = length_models.features_from_signal(vertical, fs, index).select(slice(1, None))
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


def walk_length(model: length_models.StepLengthModel, walk: Walk,
                turn_half_deg: float | None = None) -> float:
    """The walk's distance [m] under ``model``; turning steps shortened when ``turn_half_deg`` is set."""
    lengths = model.lengths(walk.features)
    if turn_half_deg is not None:
        lengths = lengths * length_models.turn_factor(walk.turn_deg, turn_half_deg)
    return float(lengths.sum())




def fit_on(model: length_models.StepLengthModel, walks,
           turn_half_deg: float | None = None) -> length_models.StepLengthModel:
    """:func:`step_length.fit_model_from_sums` on walks, turning steps shortened
    (:meth:`~pdr_lib.length.models.StepLengthModel.walk_sums`), as ``pdr calibrate`` fits."""
    sums = [model.walk_sums(walk.features, walk.turn_deg, turn_half_deg) for walk in walks]
    distances = np.array([walk.distance_m for walk in walks])
    return length_models.fit_model_from_sums(model, np.array(sums), distances)


def evaluate(walks: list[Walk], models=None, turn_half_deg: float | None = None,
             calibration: str = "longest") -> pd.DataFrame:
    """Signed distance error [%] of every model on every walk, uncalibrated and calibrated.

    Uncalibrated: :func:`step_length.default_model` with the person's height. Calibrated: that
    model fitted on one walk of the same person (``calibration``: ``"longest"`` walk, or
    ``"straight"`` — their first straight walk, else their longest) and judged on their other walks.
    """
    rows = []
    for name in models or length_models.MODELS:
        for person in sorted({w.person for w in walks}):
            mine = [w for w in walks if w.person == person]
            base = length_models.default_model(name, mine[0].height_m)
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


def model_error_summary(errors: pd.DataFrame) -> pd.DataFrame:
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
            delta_a = length_models.features_from_signal(vertical, fs, index).delta_a
            root = length_models.weinberg(delta_a, 1.0, "g")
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


# --- the end-to-end distance error, count × length ---------------------------------------------

def distance_error_budget(recordings, config_for,
                          turn_half_deg: float | None = length_models.TURN_HALF_DEG) -> pd.DataFrame:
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
        model = length_models.default_model(length_models.DEFAULT_MODEL, walk.height_m)
        estimate = walk_length(model, walk, turn_half_deg)
        with_reference = sum(walk_length(model, r, turn_half_deg) for r in mine)
        mean_step = estimate / max(walk.n_steps, 1)
        rows.append({"recording": name, "person": walk.person, "reference steps": n_ref,
                     "counted": walk.n_steps, "count %": 100 * (walk.n_steps / n_ref - 1),
                     "length/step %": 100 * (mean_step / (walk.distance_m / n_ref) - 1),
                     "total %": 100 * (estimate / walk.distance_m - 1),
                     "reference steps %": 100 * (with_reference / walk.distance_m - 1)})
    return pd.DataFrame(rows)


def leave_one_person_out(recordings, detector: str = "chapter6",
                         calibration: str = "straight") -> pd.DataFrame:
    """The default model end to end on mobgap with its two constants fitted on the *other* people.

    The sensor-height ratio (:data:`step_length.SENSOR_HEIGHT_PER_HEIGHT`) and the turn constant
    (:data:`step_length.TURN_HALF_DEG`) were read off these same three people; here each person
    is judged with the ratio of the other two's sidecars and a ``half`` fitted on the other two's
    strides (:func:`fit_turn_half_deg`). One row per walk: the constants used, the signed distance
    error uncalibrated and calibrated on one walk of the same person (``calibration``).
    """
    from pdr_lib.track.step_config import StepConfig

    walks = tracked_walks(recordings, lambda r: StepConfig(length_models.default_model(), detector))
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
        model = length_models.ZijlstraHof(sensor_height_m=r_out * mine[0].height_m)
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
                 length_models.StepFeatures.concat(b.features for b in bouts),
                 np.concatenate([b.turn_deg for b in bouts]), bouts[0].straight)
            for name, bouts in by_recording.items()]


#: Which column of :func:`detector_grid` decides each placement group's default detector: the waist


# --- along the strides: where the default model's error sits -----------------------------------

DURATION_BINS = (0.0, 0.55, 0.65, 0.8, 3.0)
STRIDE_BINS = (0.0, 0.6, 0.8, 1.0, 2.0)


def stride_model_table(recordings, turn_half_deg: float | None = length_models.TURN_HALF_DEG) -> pd.DataFrame:
    """Per reference stride of mobgap: its length [m], the default model's two steps (person's
    height, uncalibrated, turning steps shortened as the tracker does) [m], their ratio, the mean
    step duration [s], the heading change per step [deg] and the two steps' mean vertical range
    [m/s²] and variance [(m/s²)²] — where the model's length error sits."""
    rows = []
    for recording in recordings:
        fs = recording.rate_hz
        vertical = vertical_acceleration(recording.acc, fs, "auto")
        yaw = yaw_deg(recording)
        height_m = float(recording.meta["participant"]["height_m"])
        model = length_models.default_model(length_models.DEFAULT_MODEL, height_m)
        for bout in recording.truth["walking_bouts"]:
            heel = np.asarray(bout["step_times"], float)
            index = np.round((heel - recording.t[0]) * fs).astype(int)
            features = length_models.features_from_signal(vertical, fs, index)
            lengths = model.lengths(features)
            if turn_half_deg is not None:
                lengths = lengths * length_models.turn_factor(stride_turn_deg(yaw[index]), turn_half_deg)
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
                       turn_half_deg: float | None = length_models.TURN_HALF_DEG) -> pd.DataFrame:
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
            else length_models.turn_factor(table.turn_per_step_deg.to_numpy(), turn_half_deg))
    frequency = 1.0 / np.clip(table.step_duration_s.to_numpy(), 1.0 / length_models.MAX_STEP_HZ,
                              1.0 / length_models.MIN_STEP_HZ)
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
