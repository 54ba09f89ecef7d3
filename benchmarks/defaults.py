"""``make defaults``: every candidate default on every data set, beside the plain baselines, and the
leave-one-data-set-out choice (:mod:`pdr_lib.studies.defaults`, DEVIATIONS D-0.8).

Reads ``data/``, the simulator and the app exports of ``PDR_SHARED_DATA`` in place (a line says when they are
absent); caches nothing; prints the time it took. The position rows (the whole ``pdr track`` pipeline at
checkpoints) also read the ms-indoor originals there for their rotation-vector heading. ``--small``: two
recordings a set, one seed.
"""

from __future__ import annotations

import argparse
import sys

from pdr_lib.studies import defaults as defaults_study


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--small", action="store_true", help="two recordings a set, one seed (a quick look)")
    args = parser.parse_args(argv)
    defaults_study.run(small=args.small, stream=sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
