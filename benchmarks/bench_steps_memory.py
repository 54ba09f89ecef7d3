"""Peak memory of ``pdr steps`` against ``pdr info`` and ``pdr track`` on the same long recording.

Input: the synthetic day of ``bench_cli.py`` (24 h at 20 Hz, 1,728,000 samples of 10 columns,
147 MB), written by that script in a child process into a temporary folder. ``pdr info FILE``,
``pdr track FILE --json`` and ``pdr steps FILE --json`` each run as their own process; the figure
is the peak resident memory from ``os.wait4`` (the largest of REPEATS runs) and the memory per
sample above ``pdr info``'s (reading and checking alone).

``pdr steps`` used to hand the whole recording to its detector in one chunk (~250 bytes a sample of
temporaries: 717 MB on this day, 2.9 GB on 10 M rows); it now streams it in chunks of
``pdr_lib.steps.base.DETECT_CHUNK`` samples. It loads ``scipy.signal`` (its Butterworth filters),
which ``pdr track`` does not: 71 MB of resident memory on this machine (measured as
``import scipy.signal`` after numpy and pandas, 72 → 143 MB).

Target: ``pdr steps`` peak ≤ ``pdr track`` peak + SCIPY_ALLOWANCE_MB. Exits 1 when missed.
Run: ``.venv/bin/python benchmarks/bench_steps_memory.py [--hours H] [--repeats N]`` (and ``make bench``).

Measured (2 cores, load ≈ 5, 2026-12-23): info 248 MB, track 267 MB, steps 304 MB (+34 bytes a
sample above info); before the chunked detection steps peaked at 717 MB (``/usr/bin/time``).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from bench_cli import RATE_HZ, run_process  # noqa: E402  (the same process runner and day)

#: What ``pdr steps`` may use beyond ``pdr track``: scipy.signal's import (71 MB measured) and margin.
SCIPY_ALLOWANCE_MB = 80.0


def peak_mb(argv, repeats: int) -> float:
    runs = [run_process(argv) for _ in range(repeats)]
    if any(r[2] != 0 for r in runs):
        raise SystemExit(f"pdr {' '.join(argv)} failed")
    return max(r[1] for r in runs)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=24.0)
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "day.csv"
        # Written by a child process: a child forked from a big parent would report the parent's pages.
        subprocess.run([sys.executable, str(Path(__file__).with_name("bench_cli.py")), "--hours",
                        str(args.hours), "--write", str(path)], check=True)
        n = int(round(args.hours * 3600 * RATE_HZ))
        size_mb = path.stat().st_size / 1e6
        print(f"input: {n:,} samples ({args.hours:g} h at {RATE_HZ:g} Hz), {size_mb:.0f} MB CSV")
        peaks = {name: peak_mb([name, str(path), *extra], args.repeats)
                 for name, extra in (("info", []), ("track", ["--json"]), ("steps", ["--json"]))}
    for name, mb in peaks.items():
        above = (mb - peaks["info"]) * 2**20 / n
        print(f"pdr {name:6s} peak {mb:6.0f} MB  ({above:+6.1f} bytes a sample above pdr info)")
    limit = peaks["track"] + SCIPY_ALLOWANCE_MB
    if peaks["steps"] > limit:
        print(f"target missed: steps peak {peaks['steps']:.0f} MB > track's + {SCIPY_ALLOWANCE_MB:g} MB "
              f"({limit:.0f} MB)")
        return 1
    print(f"target met: steps peak {peaks['steps']:.0f} MB ≤ track's + {SCIPY_ALLOWANCE_MB:g} MB "
          f"({limit:.0f} MB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
