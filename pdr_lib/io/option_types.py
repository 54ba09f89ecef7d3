"""argparse types of the command line's options: finite numbers, numbers in a range (the range of a
parameter from :data:`pdr_lib.io.validate.PARAMETER_RANGES`, the same row that checks a file's
value), and the path of a recording to write. Each refusal is argparse's one line naming the option.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from pdr_lib.io.validate import PARAMETER_RANGES


def finite_float(text: str) -> float:
    """argparse type: a finite number (``nan``, ``inf`` and ``1e999`` refused)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def float_in(low: float, high: float, *, low_open: bool = False, unit: str = ""):
    """argparse type factory: a finite number in [low, high] (or (low, high] with ``low_open``)."""
    def parse(text: str) -> float:
        value = finite_float(text)
        if value < low or value > high or (low_open and value == low):
            bracket = "(" if low_open else "["
            raise argparse.ArgumentTypeError(
                f"expected a number in {bracket}{low:g}, {high:g}]{unit}, got {text!r}")
        return value
    parse.__name__ = "number"  # argparse names the type in its messages
    return parse


def output_csv_path(text: str) -> Path:
    """argparse type for an output recording: a ``.csv`` path whose folder exists or can be made,
    that is not a directory or a device (``/dev/full`` would be replaced by the rename)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a file name, got ''")
    path = Path(text)
    if path.suffix.lower() != ".csv":
        raise argparse.ArgumentTypeError(f"{text!r} must end in .csv (the .json sidecar and .truth.csv "
                                         "are written beside it)")
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a directory")
    if path.exists() and not path.is_file():
        raise argparse.ArgumentTypeError(f"{text!r} exists and is not a regular file")
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise argparse.ArgumentTypeError(f"{text!r}: {str(parent)!r} is a file, not a folder")
            break
    return path


def option_in(name: str):
    """argparse type for the option whose range is
    :data:`pdr_lib.io.validate.PARAMETER_RANGES` ``[name]``."""
    low, high, low_open, unit = PARAMETER_RANGES[name]
    return float_in(low, high, low_open=low_open, unit=unit)
