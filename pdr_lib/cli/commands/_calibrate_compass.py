"""``pdr calibrate compass TURN.csv --profile me.json``: hard/soft iron from a turn in place (ch. 4.3).

Turn slowly through at least one full circle holding the device as it will be carried. The field is
levelled with gravity from the accelerometer (:func:`pdr_lib.heading.magcal.walk_points`) and a 2-D
calibration fitted (``--method``: ``auto`` = ellipse when the turn goes ≥ 300° round, else circle;
or ``ellipse``, ``circle``, ``percentile`` (4.3 corrected), ``printed`` (4.3 as printed)), or a
3-D one on the body-frame field (``ellipsoid``, ``sphere``; needs tilted turns). The result is the
``compass`` section of the profile, which ``pdr track --profile`` applies.
"""

from __future__ import annotations

import numpy as np

from pdr_lib.cli.main import InputError, check_outputs, print_json, recording_inputs, report_repairs
from pdr_lib.heading.magcal import METHODS, CalibrationError, fit_robust, heading_of, walk_points
from pdr_lib.io.profile import update_profile
from pdr_lib.io.recording import ensure_uniform, read_recording

HELP = "Fit hard/soft-iron correction from a turn in place (ch. 4.3)."
#: A 3-D fit needs the field's smallest spread to be at least this share of its largest.
THREE_D_FLATNESS = 0.3


def add_arguments(parser):
    parser.add_argument("recordings", nargs="+", help="recording CSV files with ax..az and mx..mz")
    parser.add_argument("--profile", required=True, help="profile JSON to write or update")
    parser.add_argument("--method", choices=("auto", *METHODS), default="auto",
                        help="calibration fit (default auto: ellipse for a full turn, else circle)")
    parser.add_argument("--json", action="store_true", help="print the fitted section as JSON")


def run(args) -> int:
    check_outputs([("--profile", args.profile)], recording_inputs(*args.recordings))
    two_d, three_d, names = [], [], []
    for path in args.recordings:
        recording = read_recording(path)
        report_repairs(recording)
        missing = [c for c in ("mx", "my", "mz") if not recording.has(c)]
        if missing:
            raise InputError(f"{recording.path}: compass calibration needs the column(s) "
                             f"{', '.join(missing)}")
        recording = ensure_uniform(recording)
        two_d.append(walk_points(recording))
        three_d.append(recording.samples[["mx", "my", "mz"]].to_numpy(float))
        names.append(str(recording.path))
    points = np.concatenate(three_d if args.method in ("ellipsoid", "sphere") else two_d)
    if points.shape[1] == 3:
        # A turn kept level spans a circle, not a sphere: the vertical offset is then unobservable.
        spread = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)
        if spread[-1] < THREE_D_FLATNESS * spread[0]:
            raise InputError(f"{', '.join(names)}: a 3-D fit needs the device turned through tilts too "
                             f"(the field spans {100 * spread[-1] / spread[0]:.0f} % as much vertically as "
                             "horizontally); use the 2-D default")
    try:
        calibration = fit_robust(points, args.method)
    except CalibrationError as error:
        raise InputError(f"{', '.join(names)}: {error}") from None
    section = {**calibration.to_dict(), "frame": "3-D body field" if calibration.dims == 3
               else "2-D levelled field (forward, left)", "fitted_on": names}
    if calibration.dims == 2:
        corrected = calibration.apply(np.concatenate(two_d))
        radius = np.linalg.norm(corrected, axis=1)
        section["radius_uT"] = round(float(np.median(radius)), 4)
        section["radius_spread_pct"] = round(float(100 * np.std(radius) / np.mean(radius)), 3)
        section["turn_coverage_deg"] = round(float(np.ptp(np.unwrap(np.deg2rad(heading_of(corrected))))
                                                   * 180 / np.pi), 1)
    update_profile(args.profile, "compass", section)
    if args.json:
        print_json(section)
    else:
        offset = ", ".join(f"{v:.2f}" for v in calibration.offset)
        spread = (f", corrected radius spread {section['radius_spread_pct']:.2f} %"
                  if calibration.dims == 2 else "")
        print(f"{args.profile}: compass calibration ({calibration.method}) offset [{offset}] µT{spread}")
    return 0
