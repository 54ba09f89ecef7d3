"""``pdr simulate``: write a simulated waist-belt walk (CSV + sidecar + per-sample truth)."""

from __future__ import annotations

import numpy as np

from pdr_lib.cli.main import InputError, check_outputs, print_json, recording_outputs
from pdr_lib.io.option_types import finite_float, output_csv_path
from pdr_lib.simulate import (
    DEFAULT_EFFECTS,
    USERS,
    parse_route_text,
    simulate_walk,
    truth_path_file,
    write_walk,
)
from pdr_lib.simulate.sensors import EFFECTS
from pdr_lib.simulate.walker import PACE_FROUDE

NAME = "simulate"
HELP = "Simulate a walk along a route: accelerometer, magnetometer and HMR3300 compass, with exact truth."


def add_arguments(parser):
    parser.add_argument("--route", default="thesis", help="'thesis' (Table 6.3.1, 99.41 m), 'straight', "
                        "or waypoints 'x1,y1;x2,y2;...' [m, x east, y north]")
    parser.add_argument("--length", type=finite_float, default=75.0, help="length of the straight route [m]")
    parser.add_argument("--user", default="B", choices=sorted(USERS),
                        help="Table 5.2.1 user (leg 0.94/1.06/1.08 m)")
    parser.add_argument("--pace", default="normal", choices=list(PACE_FROUDE),
                        help="walking speed, as a Froude number of the leg: "
                             + ", ".join(f"{name} {froude:g}" for name, froude in PACE_FROUDE.items()))
    parser.add_argument("--rate", type=finite_float, default=20.0,
                        help="output sampling rate [Hz] (the thesis: 20)")
    parser.add_argument("--seed", type=int, default=1,
                        help="random seed: the same seed gives identical files")
    parser.add_argument("--standing", type=finite_float, nargs=2, default=(2.0, 2.0),
                        metavar=("BEFORE", "AFTER"),
                        help="seconds standing still before and after walking")
    parser.add_argument("--out", required=True, type=output_csv_path,
                        help="output CSV; the .json sidecar and .truth.csv go beside it")
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    for name, (on, what) in EFFECTS.items():
        flag = name.replace("_", "-")
        if on:
            parser.add_argument(f"--no-{flag}", dest=f"effect_{name}", action="store_false", default=True,
                                help=f"switch off: {what}")
        else:
            parser.add_argument(f"--{flag}", dest=f"effect_{name}", action="store_true", default=False,
                                help=f"switch on: {what}")


def run(args) -> int:
    check_outputs(recording_outputs("--out", args.out, truth=True), make_folders=True)  # reads no file
    route = args.route
    if route not in ("thesis", "straight"):
        try:
            route = parse_route_text(route)
        except ValueError as error:
            raise InputError(f"--route: {error}") from None
    effects = {name: getattr(args, f"effect_{name}") for name in DEFAULT_EFFECTS}
    if not np.isfinite(args.length) or args.length <= 0:
        raise InputError(f"--length must be a positive number of metres, got {args.length}")
    from pdr_lib.progress import bar

    try:
        with bar(total=1, desc="simulating", unit="walk") as progress:  # one vectorised pass, then writing
            walk = simulate_walk(route=route, user=args.user, pace=args.pace, rate_hz=args.rate,
                                 seed=args.seed, length_m=args.length, standing_s=tuple(args.standing),
                                 effects=effects)
            progress.update(1)
    except ValueError as error:
        raise InputError(str(error)) from None
    path = write_walk(walk, args.out)
    truth = walk.recording.truth
    summary = {
        "file": str(path), "sidecar": str(path.with_suffix(".json")),
        "truth_path": str(truth_path_file(path)),
        "samples": len(walk.recording.samples), "duration_s": round(walk.recording.duration, 3),
        "steps": len(truth["step_times"]), "distance_m": truth["distance_m"],
        "checkpoints": truth["checkpoints"],
    }
    if args.json:
        print_json(summary)
        return 0
    print(f"{summary['file']}: {summary['samples']} samples, {summary['duration_s']:.1f} s, "
          f"{summary['steps']} steps, {summary['distance_m']:.2f} m "
          f"(user {args.user}, {args.pace}, seed {args.seed})")
    for i, c in enumerate(truth["checkpoints"], start=1):
        print(f"  checkpoint {i}: t = {c['t']:7.2f} s  at ({c['x']:.2f}, {c['y']:.2f}) m")
    print(f"  truth per sample: {summary['truth_path']}")
    return 0
