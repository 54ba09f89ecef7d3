"""The ``pdr`` command line (also ``python -m pdr_lib``).

Bad input exits with status 2 and one line on stderr saying what is wrong and where — never a
traceback. Repairs made while reading (see :mod:`pdr_lib.recording`) are reported on stderr.
"""

from __future__ import annotations

import argparse
import importlib
import json
import pkgutil
import sys

from . import __version__, commands
from .profile import ProfileError
from .recording import RecordingError


class InputError(Exception):
    """A user-facing problem with the input or options (exit status 2)."""


class DefaultsHelpFormatter(argparse.HelpFormatter):
    """Every option's help ends with its default, unless it has none or already states it."""

    def _get_help_string(self, action):
        text = action.help or ""
        if (not action.option_strings or action.nargs == 0  # flags: on when given
                or action.default in (None, argparse.SUPPRESS) or "default" in text.lower()):
            return text
        default = action.default
        shown = " ".join(str(v) for v in default) if isinstance(default, (list, tuple)) else "%(default)s"
        return f"{text} (default: {shown})"


def check_output_path(path, option: str) -> None:
    """An output file's directory must exist (one clear line instead of a failed write later)."""
    if path is None:
        return
    from pathlib import Path

    parent = Path(path).parent
    if not parent.is_dir():
        raise InputError(f"{option} {path}: directory {parent} does not exist")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pdr", description="Pedestrian dead reckoning after a 2009 thesis.")
    parser.add_argument("--version", action="version", version=f"pdr {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):  # helpers of a command, not commands
            continue
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        command = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP,
                                 formatter_class=DefaultsHelpFormatter)
        module.add_arguments(command)
        command.set_defaults(run=module.run)
    return parser


def report_repairs(recording) -> None:
    for repair in recording.repairs:
        print(f"pdr: repaired {recording.path}: {repair}", file=sys.stderr)


def print_json(obj) -> None:
    json.dump(obj, sys.stdout, indent=None, allow_nan=False)
    sys.stdout.write("\n")


def main(argv=None) -> int:
    parser = build_parser()
    from .commands.calibrate import normalise_argv

    argv = normalise_argv(list(sys.argv[1:] if argv is None else argv))
    args = parser.parse_args(argv)
    if not getattr(args, "run", None):
        parser.print_help()
        return 0
    try:
        return int(args.run(args) or 0)
    except (RecordingError, InputError, ProfileError) as error:
        print(f"pdr: error: {error}", file=sys.stderr)
        return 2
    except FileNotFoundError as error:
        print(f"pdr: error: {error.filename}: no such file", file=sys.stderr)
        return 2
    except PermissionError as error:
        print(f"pdr: error: {error.filename}: permission denied", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return 0
