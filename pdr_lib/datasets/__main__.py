"""``python -m pdr_lib.datasets [--source DIR] [--out DIR] [SET ...]``: rebuild data/ from the originals."""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

from pdr_lib.datasets import CONVERTERS
from pdr_lib.paths import DATA, SHARED_DATA


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pdr_lib.datasets", description=__doc__)
    parser.add_argument("sets", nargs="*", help=f"which sets, of {', '.join(CONVERTERS)} (default: all)")
    parser.add_argument("--source", type=Path, default=SHARED_DATA, help="folder of the original data sets")
    parser.add_argument("--out", type=Path, default=DATA, help="output folder (data/)")
    args = parser.parse_args(argv)
    unknown = sorted(set(args.sets) - set(CONVERTERS))
    if unknown:
        parser.error(f"unknown set {unknown[0]!r}; choose from {', '.join(CONVERTERS)}")
    for name in args.sets or CONVERTERS:
        module = importlib.import_module(f"{__package__}.{name}")
        written = module.convert(args.source, args.out)
        folder = written[0].parent if written else args.out
        print(f"{name}: {len(written)} files → {folder}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
