"""``pdr calibrate``: learn a person's step length (ch. 5.4) or a compass's hard/soft iron (ch. 4.3).

    pdr calibrate steps WALK.csv [WALK2.csv …] --distance M --profile me.json
    pdr calibrate WALK.csv --distance M --profile me.json          (the same: steps is the default)
    pdr calibrate compass TURN.csv --profile me.json

Each writes its section of the profile (:mod:`pdr_lib.io.profile`); ``pdr track --profile`` reads it.
The two calibrations live in their own modules (``_calibrate_steps``, ``_calibrate_compass``).
"""

from __future__ import annotations

import importlib

NAME = "calibrate"
HELP = "Calibrate step length (default: steps WALK.csv --distance M) or a compass (compass TURN.csv)."
KINDS = {"steps": "_calibrate_steps", "compass": "_calibrate_compass"}


def _module(kind):
    return importlib.import_module(f"{__package__}.{KINDS[kind]}")


def add_arguments(parser):
    sub = parser.add_subparsers(dest="kind", metavar="{steps,compass}")
    for kind in KINDS:
        module = _module(kind)
        command = sub.add_parser(kind, help=module.HELP, description=module.HELP,
                                 formatter_class=parser.formatter_class)
        module.add_arguments(command)
        command.set_defaults(run=module.run)


def normalise_argv(argv: list[str]) -> list[str]:
    """``calibrate WALK.csv …`` → ``calibrate steps WALK.csv …`` (the short form of ch. 5.4)."""
    if "calibrate" in argv:
        i = argv.index("calibrate")
        rest = argv[i + 1:]
        if rest and rest[0] not in KINDS and rest[0] not in ("-h", "--help"):
            return argv[:i + 1] + ["steps"] + rest
    return argv


def run(args) -> int:
    raise SystemExit("pdr calibrate: say what to calibrate: steps or compass (see pdr calibrate --help)")
