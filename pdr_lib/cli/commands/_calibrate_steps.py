"""``pdr calibrate steps``: fit a person's step-length model from walks of known length (ch. 5.4).

    pdr calibrate steps WALK.csv [WALK2.csv …] --distance M [M …] [--pace slow|normal|fast]
                        --profile me.json [--model NAME] [--height M] [--detector NAME]

One ``--distance`` for all walks, or one per walk. The walks are tracked with the chosen detector
and model, the model's parameters fitted so the walks come out their length
(:mod:`pdr_lib.track.step_config`), and the profile's ``step_length`` section written. Walks already in
the profile for the same model and detector are kept and fitted together with the new ones (a walk
of the same file and pace is replaced), so slow, normal and fast walks can be added one by one.
The detector defaults to ``auto``, the one ``pdr track`` would use for the walk's placement
(:mod:`pdr_lib.track.defaults`); the profile stores the detector it resolved to. The height
defaults to the profile's, else the first walk's sidecar. A walk whose mean step (distance /
detected steps) is outside 0.25–1.5 m is refused (exit 2): its distance or its extent is wrong.
"""

from __future__ import annotations

import math
import sys

from pdr_lib.cli.main import InputError, check_outputs, recording_inputs, report_repairs
from pdr_lib.io.option_types import option_in
from pdr_lib.io.profile import load_profile, profile_lock, update_profile
from pdr_lib.io.recording import read_recording
from pdr_lib.length import models as length_models
from pdr_lib.track import defaults as track_defaults
from pdr_lib.track import step_config

HELP = "Fit a person's step-length model from walks of known length (ch. 5.4)."


def add_arguments(parser):
    parser.add_argument("recordings", nargs="+", help="recording CSV files of walks of known length")
    parser.add_argument("--distance", type=float, nargs="+", required=True, metavar="M",
                        help="walked distance [m]: one for all walks, or one per walk")
    parser.add_argument("--pace", choices=step_config.PACES,
                        help="the pace of these walks (recorded in the profile)")
    parser.add_argument("--profile", required=True, help="profile JSON to write or update")
    parser.add_argument("--model", choices=length_models.MODELS, default=length_models.DEFAULT_MODEL,
                        help=f"step-length model to fit (default {length_models.DEFAULT_MODEL})")
    parser.add_argument("--height", type=option_in("height_m"), metavar="M",
                        help="the person's height [m] (default: the profile's, else 1.70)")
    parser.add_argument("--detector", choices=step_config.DETECTOR_NAMES, default="auto",
                        help="step detector (default auto: pdr track's for the walk's placement — "
                             "chapter6 at the waist, band-peaks-bouts4 for a phone, combined on a foot)")
    parser.add_argument("--repair", action="store_true",
                        help="drop rows with missing values or repeated times")


def run(args) -> int:
    distances = list(args.distance)
    if len(distances) == 1:
        distances *= len(args.recordings)
    if len(distances) != len(args.recordings):
        raise InputError(f"--distance: give one distance for all walks or one per walk"
                         f" ({len(args.recordings)} walks, {len(distances)} distances)")
    for d in distances:
        if not (math.isfinite(d) and d > 0):
            raise InputError(f"--distance must be a positive number of metres, got {d}")
    check_outputs([("--profile", args.profile)], recording_inputs(*args.recordings))
    # Locked from the read of the walks already fitted to the write: a walk another run adds meanwhile
    # is kept (and `pdr calibrate compass` on the same profile keeps its section).
    with profile_lock(args.profile):
        return _fit(args, distances)


def _fit(args, distances) -> int:
    profile = load_profile(args.profile, must_exist=False)
    recordings = []
    for path in args.recordings:
        recording = read_recording(path, repair=args.repair)
        report_repairs(recording)
        recordings.append(recording)
    height = args.height if args.height is not None else (profile.get("person") or {}).get("height_m")
    if height is None:
        height = track_defaults.height_of(recordings[0].meta)[0]
    default = step_config.StepConfig(length_models.default_model(), args.detector)
    detector = default.detector_for(recordings[0])
    try:
        model = length_models.default_model(args.model, height)
    except ValueError as error:
        raise InputError(f"--height: {error}") from None
    previous = profile.get("step_length")
    kept = None
    if previous:
        config = step_config.from_section(previous, args.profile)
        if config.model.name == args.model and config.detector_name == detector:
            kept = previous.get("fitted_on") or []
        else:
            print(f"pdr: {args.profile}: replacing the {config.model.name}/{config.detector_name} step-length"
                  f" section by {args.model}/{detector}", file=sys.stderr)
    config = step_config.StepConfig(model, detector)
    try:
        fitted, fitted_on = step_config.calibrate(config, recordings, distances,
                                                   [args.pace] * len(recordings), kept)
    except ValueError as error:
        raise InputError(str(error)) from None
    person = {"height_m": float(height)} if height is not None else None
    update_profile(args.profile, "step_length", step_config.section(fitted, fitted_on), person=person,
                   locked=True)
    params = ", ".join(f"{k} {v}" for k, v in fitted.model.params().items())
    print(f"{args.profile}: {fitted.model.name} ({params}) fitted on {len(fitted_on)} walk(s):")
    for walk in fitted_on:
        error = 100 * (walk["estimated_m"] / walk["distance_m"] - 1)
        print(f"  {walk['file']}: {walk['n_steps']} steps, {walk['estimated_m']:.2f} m of"
              f" {walk['distance_m']:.2f} m ({error:+.1f} %)")
    return 0
