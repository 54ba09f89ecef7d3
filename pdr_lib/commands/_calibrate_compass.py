"""``pdr calibrate compass``: placeholder hook, filled in by the chapter's work (not yet available)."""

from __future__ import annotations

from ..cli import InputError

HELP = "Fit hard/soft-iron correction from a turn in place (ch. 4.3)."


def add_arguments(parser):
    parser.add_argument("recordings", nargs="+", help="recording CSV files")
    parser.add_argument("--profile", required=True, help="profile JSON to write or update")


def run(args) -> int:
    raise InputError("pdr calibrate compass is not implemented yet")
