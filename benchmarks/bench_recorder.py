"""Benchmark of the recorder (devices issue): a 24-hour replay at full speed keeps memory flat.

A simulated walk of the thesis's route is replayed back to back by ``pdr emulate --speed max
--repeat N`` (a separate process, on pseudo-terminals) until 24 h of 20 Hz rows have been sent,
and recorded by :func:`pdr_lib.devices.recorder.record_to_file` in this process. At every recorded
hour the recorder's memory is sampled: Python's allocated blocks (``sys.getallocatedblocks``)
and the process's resident size. Target: flat — the trend (least-squares line over the hours)
grows the blocks by less than 1 % and the resident size by less than 5 MiB over the day. Also
printed: rows per second of wall time, and rows recorded of rows sent.

Run: ``make bench`` or ``.venv/bin/python benchmarks/bench_recorder.py [--hours H]``.
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import psutil

from pdr_lib.devices.h48c import AccelFormat
from pdr_lib.devices.hmr3300 import CompassFormat
from pdr_lib.devices.recorder import DeviceSpec, record_to_file
from pdr_lib.io.recording import write_recording
from pdr_lib.simulate import simulate_walk

RATE_HZ = 20.0
BLOCKS_TOLERANCE = 0.01
RSS_TOLERANCE = 5 * 2**20


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=24.0)
    args = parser.parse_args(argv)
    walk = simulate_walk(route="thesis", user="B", pace="normal", rate_hz=RATE_HZ, seed=1).recording
    period_s = walk.duration + 1.0 / RATE_HZ
    repeat = math.ceil(args.hours * 3600 / period_s)
    rows_per_hour = int(3600 * RATE_HZ)
    process = psutil.Process()
    samples = []
    state = {"rows": 0}

    def watch(rows):
        before = state["rows"]
        state["rows"] += len(rows)
        if state["rows"] // rows_per_hour > before // rows_per_hour:
            gc.collect()
            hour = state["rows"] // rows_per_hour
            samples.append((hour, sys.getallocatedblocks(), process.memory_info().rss))

    with tempfile.TemporaryDirectory() as folder:
        source = write_recording(walk, Path(folder) / "walk.csv")
        command = [sys.executable, "-m", "pdr_lib", "emulate", str(source), "--speed", "max",
                   "--repeat", str(repeat)]
        emulator = subprocess.Popen(command, stdout=subprocess.PIPE, text=True)
        try:
            ports = json.loads(emulator.stdout.readline())
            began = time.perf_counter()
            result = record_to_file(Path(folder) / "day.csv", DeviceSpec(ports["accel"], AccelFormat()),
                                    DeviceSpec(ports["compass"], CompassFormat()), idle_s=3.0,
                                    extra_sinks=(watch,))
            wall = time.perf_counter() - began
            size = (Path(folder) / "day.csv").stat().st_size
        finally:
            emulator.wait(timeout=30)
    sent = repeat * len(walk.samples)
    print(f"replayed {sent:,} rows ({sent / RATE_HZ / 3600:.1f} h at {RATE_HZ:g} Hz) at full speed: "
          f"recorded {result.rows:,} ({result.rows / sent:.4%}) in {wall:.0f} s "
          f"= {result.rows / wall:,.0f} rows/s; "
          f"file {size / 2**20:.0f} MiB; stop: {result.stop}")
    print(f"counts: {result.counts}")
    if len(samples) < 2:
        print("MISS: fewer than two hours recorded")
        return 1
    first, last = samples[0], samples[-1]
    for hour, blocks, rss in (first, last):
        print(f"memory hour {hour:2d}: {blocks:,} Python blocks, resident {rss / 2**20:.1f} MiB")
    hours, blocks, rss = (np.array(column, dtype=float) for column in zip(*samples))
    print(f"memory over hours {first[0]}-{last[0]}: blocks {blocks.min():,.0f}-{blocks.max():,.0f} "
          f"(the queue of readings fills and empties), "
          f"resident {rss.min() / 2**20:.1f}-{rss.max() / 2**20:.1f} MiB")
    # Growth as the trend over the day (a least-squares line), not two noisy samples.
    span = hours[-1] - hours[0]
    growth_blocks = np.polyfit(hours, blocks, 1)[0] * span / blocks.mean()
    growth_rss = np.polyfit(hours, rss, 1)[0] * span
    print(f"memory trend hour {first[0]} -> {last[0]}: blocks {growth_blocks:+.2%}, "
          f"resident {growth_rss / 2**20:+.1f} MiB")
    ok = result.stop == "idle" and result.rows >= 0.999 * sent
    if not ok:
        print("MISS: rows lost at full speed")
    if growth_blocks > BLOCKS_TOLERANCE or growth_rss > RSS_TOLERANCE:
        print("MISS: memory is not flat")
        ok = False
    print("bench_recorder: " + ("all targets met" if ok else "targets missed"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
