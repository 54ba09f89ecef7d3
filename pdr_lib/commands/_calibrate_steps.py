"""``pdr calibrate steps``: placeholder hook, filled in by the chapter's work (not yet available)."""

from __future__ import annotations

from ..cli import InputError

HELP = "Fit a person's step-length model from walks of known length (ch. 5.4)."


def add_arguments(parser):
    parser.add_argument("recordings", nargs="+", help="recording CSV files")
    parser.add_argument("--profile", required=True, help="profile JSON to write or update")


def run(args) -> int:
    raise InputError("pdr calibrate steps is not implemented yet")
