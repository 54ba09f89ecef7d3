"""Per-user step-length calibration (thesis ch. 5.4) and its section of a person's profile.

The protocol: walk a measured distance (the thesis: 20 m straight at slow, normal and fast pace),
run the tracker over it, and fit the step-length model so the walk comes out that long. Every model
of :mod:`pdr_lib.length.models` is linear in its parameters, so a walk is summarised by the sums of
the model's basis terms over its steps; the profile stores these per walk, and a later calibration
walk (another pace, another day) is added to them and the model refitted on all.

Profile section ``step_length`` (:mod:`pdr_lib.io.profile`; SI units)::

    {"model": "zijlstra-hof", "params": {"c": 1.21, "sensor_height_m": 1.07},
     "detector": "chapter6", "turn_half_deg": 31.0,
     "fitted_on": [{"file": "walk.csv", "distance_m": 20.0, "pace": "normal", "n_steps": 29,
                    "estimated_m": 19.9, "basis_sums": [16.3]}]}

``detector`` is the step detector the walks were counted with (``"chapter6"``: the tracker's own
rules; else a name of :data:`pdr_lib.steps.METHODS`, the thesis's five and band-peaks, or of
:data:`pdr_lib.steps.TRACKER_METHODS`): a profile is used with the same detector. ``"auto"`` picks
the detector by the recording's placement (:func:`pdr_lib.track.defaults.detector_for`: the
sidecar's, else inferred from the signal; band-peaks at the waist, zero crossing on a phone, combined
on a foot, D-0.8); a profile stores the detector it resolved to.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pdr_lib.io.profile import ProfileError
from pdr_lib.io.recording import Recording
from pdr_lib.io.validate import ValidationError, check_parameter
from pdr_lib.length import models as length_models
from pdr_lib.steps import METHODS, TRACKER_METHODS, StepDetector
from pdr_lib.track import defaults as track_defaults
from pdr_lib.track.batch import has_heading, track
from pdr_lib.track.events import TrackResult
from pdr_lib.track.params import TrackerParams

#: The tracker's own step rules (ch. 6), "auto" (by placement), the five detectors of ch. 2 and
#: the modern band-peaks (with walking bouts of 8 or 4 steps, or none).
DETECTOR_NAMES = ("chapter6", "auto", *METHODS, *TRACKER_METHODS)
#: Fewer steps than this on a calibration walk cannot size a step reliably.
MIN_CALIBRATION_STEPS = 8
#: A calibration walk's mean step (distance / steps) must lie in this range [m] (D-5.5): adults'
#: steps run from ~0.3 m (slow, short people) to ~1.0 m (fast running is ~1.5 m); outside it the
#: distance is wrong or the recording holds more (or less) than the measured walk.
PLAUSIBLE_STEP_M = (0.25, 1.5)
PACES = ("slow", "normal", "fast")


@dataclass(frozen=True)
class StepConfig:
    """What the tracker needs to size steps: a model, the detector it was fitted with, turns."""

    model: length_models.StepLengthModel
    detector_name: str = "chapter6"
    turn_half_deg: float | None = length_models.TURN_HALF_DEG

    def detector_for(self, recording: Recording | None = None) -> str:
        """The detector's name for ``recording`` (``"auto"`` resolved by its placement)."""
        if self.detector_name != "auto":
            return self.detector_name
        return track_defaults.detector_for(recording)

    def detector(self, recording: Recording | None = None) -> StepDetector | None:
        name = self.detector_for(recording)
        return None if name == "chapter6" else {**METHODS, **TRACKER_METHODS}[name]()

    def track(self, recording: Recording, params: TrackerParams | None = None, **options) -> TrackResult:
        """:func:`pdr_lib.track.batch.track` with this model, detector and turn shortening.

        Without a heading source the walk is tracked along one direction (``heading="none"``).
        """
        params = params or TrackerParams()
        params = TrackerParams(**{**params.__dict__, "turn_half_deg": self.turn_half_deg})
        if not has_heading(recording):
            options["heading"] = "none"
        return track(recording, params, detector=self.detector(recording), model=self.model, **options)


def default_config(recording: Recording, height_m: float | None = None) -> StepConfig:
    """The :class:`StepConfig` ``pdr track`` uses with no step options: the placement's detector and
    uncalibrated model (:mod:`pdr_lib.track.defaults`), the walker's height from ``height_m``, else
    the sidecar's."""
    height = height_m if height_m is not None else track_defaults.height_of(recording.meta)[0]
    model = track_defaults.default_model_for(recording, height)
    return StepConfig(model, track_defaults.detector_for(recording))


def features_of(result: TrackResult) -> tuple[length_models.StepFeatures, np.ndarray]:
    """Per-step features and heading change [deg] of a tracked walk."""
    s = result.steps
    columns = ("vertical_range", "duration", "variance", "excursion")
    features = length_models.StepFeatures(*(s[c].to_numpy(float) for c in columns))
    return features, s["turn_deg"].to_numpy(float)


def basis_sums(config: StepConfig, result: TrackResult) -> np.ndarray:
    """Sums over the walk's steps of the model's basis terms (turning steps shortened)."""
    features, turn = features_of(result)
    return config.model.walk_sums(features, turn, config.turn_half_deg)


def calibrate(config: StepConfig, recordings, distances, paces=None, previous: list[dict] | None = None):
    """Fit ``config.model`` on walks of known length; returns ``(fitted StepConfig, fitted_on)``.

    ``previous``: the ``fitted_on`` list of an existing profile with the same model and detector;
    its walks are kept (a walk of the same file and pace is replaced) and the fit uses them all.
    Raises ``ValueError`` naming the file when a walk has fewer than :data:`MIN_CALIBRATION_STEPS`
    steps, or when its mean step (distance / detected steps) is outside :data:`PLAUSIBLE_STEP_M`.
    """
    recordings = list(recordings)
    paces = list(paces) if paces is not None else [None] * len(recordings)
    walks = []
    for recording, distance, pace in zip(recordings, distances, paces, strict=True):
        result = config.track(recording)
        n = len(result.steps)
        if n < MIN_CALIBRATION_STEPS:
            raise ValueError(f"{recording.path or recording.name}: {n} steps detected; calibrating needs"
                             f" at least {MIN_CALIBRATION_STEPS} (walk further, or check the recording)")
        mean_step = float(distance) / n
        if not PLAUSIBLE_STEP_M[0] <= mean_step <= PLAUSIBLE_STEP_M[1]:
            low, high = PLAUSIBLE_STEP_M
            raise ValueError(f"{recording.path or recording.name}: {float(distance):g} m over {n} detected"
                             f" steps is {mean_step:.2f} m a step, outside the plausible {low}–{high} m"
                             " (check --distance, or crop the recording to the measured walk)")
        walks.append({"file": Path(str(recording.path or recording.name)).name, "distance_m": float(distance),
                      "pace": pace, "n_steps": n, "basis_sums": basis_sums(config, result).tolist()})
    new = {(w["file"], w["pace"]) for w in walks}
    kept = [w for w in previous or [] if (w.get("file"), w.get("pace")) not in new]
    everything = kept + walks
    sums = np.array([w["basis_sums"] for w in everything], float)
    model = length_models.fit_model_from_sums(config.model, sums, [w["distance_m"] for w in everything])
    # A profile records the detector its walks were counted with ("auto" resolved).
    fitted = StepConfig(model, config.detector_for(recordings[0]) if recordings else config.detector_name,
                        config.turn_half_deg)
    for walk, row in zip(everything, sums):
        walk["estimated_m"] = round(float(row @ model.theta()), 4)
        walk["basis_sums"] = [round(float(v), 6) for v in row]
    return fitted, everything


def section(config: StepConfig, fitted_on: list[dict]) -> dict:
    """The profile's ``step_length`` section for a fitted configuration."""
    return {"model": config.model.name, "params": config.model.params(), "detector": config.detector_name,
            "turn_half_deg": config.turn_half_deg, "fitted_on": fitted_on}


def from_section(values: dict, path="profile") -> StepConfig:
    """A :class:`StepConfig` from a profile's ``step_length`` section (:class:`ProfileError` if bad)."""
    where = f"{path}: field 'step_length'"
    model_name, params = values.get("model"), values.get("params")
    if not isinstance(params, dict):
        raise ProfileError(f"{where}.params: expected an object, got {type(params).__name__}")
    try:
        model = length_models.model_from_params(model_name, params)
    except (TypeError, ValueError) as error:
        raise ProfileError(f"{where}: {error}") from None
    detector = values.get("detector", "chapter6")
    if detector not in DETECTOR_NAMES:
        raise ProfileError(f"{where}.detector: expected one of {', '.join(DETECTOR_NAMES)}, got {detector!r}")
    turn = values.get("turn_half_deg", length_models.TURN_HALF_DEG)
    if turn is not None:
        try:  # the same range as every other turn_half_deg (validate.PARAMETER_RANGES)
            check_parameter("turn_half_deg", turn)
        except ValidationError as error:
            raise ProfileError(f"{where}.turn_half_deg: {error} (or null: no turn shortening)") from None
    return StepConfig(model, detector, None if turn is None else float(turn))
