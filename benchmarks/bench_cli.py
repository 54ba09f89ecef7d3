"""End-to-end speed of the command line: ``pdr track`` as a process.

Input: a synthetic 24-hour recording at 20 Hz (1,728,000 samples; walking bouts at 1.6–2.0 Hz and
standing, the day of ``bench_tracker.py``) with the columns of a simulated walk (t, ax..az,
mx..mz, heading, pitch, roll), written by :func:`pdr_lib.io.recording.write_recording` into a
temporary folder (147 MB). ``pdr track FILE --json`` runs as its own process (start-up, imports,
reading, validation, tracking and JSON output all count), REPEATS times; the figure is the median
wall time, and the peak resident memory of the process from ``os.wait4``. Also timed: ``pdr --help``
(start-up) and ``pdr info FILE`` (reading and validation alone). The CPU time (user + sys, median)
is printed beside the wall time: on a shared machine the wall time also counts the waiting for a
core, the CPU time does not (a large file is read on two threads, so CPU time can exceed wall time).

Targets: ``pdr track`` ≥ 1,000,000 samples/s and < 300 MB peak. Exits 1 when one is missed.
Run: ``make bench`` or ``.venv/bin/python benchmarks/bench_cli.py [--hours H] [--repeats N]``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

RATE_HZ = 20.0
TARGET_SAMPLES_PER_S = 1_000_000
TARGET_PEAK_MB = 300.0


def write_day(path: Path, hours: float) -> int:
    # Imported here, in the child that writes: a parent holding the library would be counted in
    # each measured child's peak (ru_maxrss includes the pages of the fork before exec).
    sys.path.insert(0, str(Path(__file__).parent))
    from bench_tracker import day_of_walking  # the same synthetic day

    from pdr_lib.io.recording import from_arrays, write_recording

    chunks = list(day_of_walking(hours, 72_000))
    columns = {k: np.concatenate([c[k] for c in chunks]) for k in chunks[0]}
    n = len(columns["t"])
    rng = np.random.default_rng(1)
    heading = np.deg2rad(columns["heading"])
    acc = np.column_stack([columns["ax"], columns["ay"], columns["az"]])
    recording = from_arrays(columns["t"], acc, {"rate_hz": RATE_HZ},
                            mx=20.0 * np.cos(heading), my=-20.0 * np.sin(heading),
                            mz=-37.0 + rng.normal(0, 0.1, n), heading=np.round(columns["heading"], 1),
                            pitch=np.round(rng.normal(0, 2, n), 1), roll=np.round(rng.normal(0, 2, n), 1))
    write_recording(recording, path)
    return n


def run_process(argv) -> tuple[float, float, int, float]:
    """Wall time [s], peak RSS [MB], exit status and CPU time (user + sys) [s] of one ``python -m pdr_lib``
    process."""
    start = time.perf_counter()
    process = subprocess.Popen([sys.executable, "-m", "pdr_lib", *argv], stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE)
    _, status, usage = os.wait4(process.pid, 0)
    elapsed = time.perf_counter() - start
    process.returncode = os.waitstatus_to_exitcode(status)
    if process.returncode != 0:
        sys.stderr.write(process.stderr.read().decode())
    process.stderr.close()
    cpu = usage.ru_utime + usage.ru_stime
    return elapsed, usage.ru_maxrss / 1024.0, process.returncode, cpu  # ru_maxrss is in KiB on Linux


def median_run(argv, repeats):
    runs = [run_process(argv) for _ in range(repeats)]
    if any(r[2] != 0 for r in runs):
        raise SystemExit(f"pdr {' '.join(argv)} failed")
    wall, cpu = (float(np.median([r[k] for r in runs])) for k in (0, 3))
    return wall, max(r[1] for r in runs), cpu


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=24.0)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--write", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.write:
        write_day(args.write, args.hours)
        return 0
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "day.csv"
        # Written by a child process: a child forked from a big parent would report the parent's pages.
        subprocess.run([sys.executable, __file__, "--hours", str(args.hours), "--write", str(path)],
                       check=True)
        n = int(round(args.hours * 3600 * RATE_HZ))
        size_mb = path.stat().st_size / 1e6
        print(f"input: {n:,} samples ({args.hours:g} h at {RATE_HZ:g} Hz), {size_mb:.0f} MB CSV")
        help_s, help_mb, help_cpu = median_run(["--help"], args.repeats)
        info_s, info_mb, info_cpu = median_run(["info", str(path)], args.repeats)
        track_s, track_mb, track_cpu = median_run(["track", str(path), "--json"], args.repeats)
    rate = n / track_s
    load = os.getloadavg()[0]
    print(f"machine: {os.cpu_count()} CPUs, load average {load:.2f} (1 min) at the end")
    print(f"{'pdr --help':18s} {help_s:6.2f} s  cpu {help_cpu:5.2f} s  peak {help_mb:6.0f} MB")
    print(f"{'pdr info':18s} {info_s:6.2f} s  cpu {info_cpu:5.2f} s  peak {info_mb:6.0f} MB  "
          f"({n / info_s:,.0f} samples/s, not a target)")
    print(f"{'pdr track --json':18s} {track_s:6.2f} s  cpu {track_cpu:5.2f} s  peak {track_mb:6.0f} MB  "
          f"({rate:,.0f} samples/s; {n / track_cpu:,.0f} per CPU second)")
    missed = []
    if rate < TARGET_SAMPLES_PER_S:
        missed.append(f"track {rate:,.0f} samples/s < {TARGET_SAMPLES_PER_S:,}")
    if track_mb >= TARGET_PEAK_MB:
        missed.append(f"track peak {track_mb:.0f} MB ≥ {TARGET_PEAK_MB:.0f} MB")
    if missed:
        print("targets missed: " + "; ".join(missed))
        return 1
    print("all targets met")
    return 0


if __name__ == "__main__":
    sys.exit(main())
