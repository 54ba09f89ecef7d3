"""Benchmark of the corrected streaming tracker (thesis ch. 6): throughput and memory.

1. Throughput: a simulated 24-hour recording at 20 Hz (1,728,000 samples), generated chunk by chunk
   and fed to :class:`pdr_lib.track.tracker.Tracker`; only the time inside ``update`` counts.
   Target: at least 200,000 samples/s on one core.
2. Memory: two such days under ``tracemalloc``, the last hour of each the same stored hour of walking
   (the same samples, 24 h apart), so that the two hours differ only in how long the tracker has run: the
   memory allocated from inside ``pdr_lib`` and still held after the chunk and its events are
   dropped (the tracker's own state), and the working memory of the hour: the peak of all traced
   memory during it (chunk and temporaries included) above what is still traced after it. Target:
   flat — the second day's last hour within 1 KiB of the first day's (state) and within 10 % (working
   memory).
   numpy's allocator keeps freed small blocks for reuse (data blocks under 1 KiB, up to 7 of each
   size, and small bookkeeping objects made inside numpy's own functions); the per-chunk arrays of
   the steps, whose sizes vary with the steps in a chunk, fill those bounded caches over the first
   day (+7 KiB in 24 h, +0.3 KiB from 48 h to 72 h, measured), which is why the first day is the
   warm-up and the comparison starts at its end. The state counts numpy data blocks of 1 KiB or
   more and the Python objects allocated by ``pdr_lib``'s own lines: a growing array or a growing
   number of Python objects in the tracker is still counted.

Prints the figures; exits 1 when a target is missed. Run: ``make bench`` or
``.venv/bin/python benchmarks/bench_tracker.py [--hours H] [--chunk N]``.
"""

from __future__ import annotations

import argparse
import gc
import itertools
import sys
import time
import tracemalloc

import numpy as np

from pdr_lib.conventions import STANDARD_GRAVITY
from pdr_lib.heading.sources import CompassHeading
from pdr_lib.track.params import TrackerParams
from pdr_lib.track.tracker import Tracker

RATE_HZ = 20.0
TARGET_SAMPLES_PER_S = 200_000


def day_of_walking(hours: float, chunk: int, seed: int = 0):
    """Chunks of a synthetic day: bouts of walking (cadence 1.6–2.0 Hz, turning) and standing."""
    rng = np.random.default_rng(seed)
    n_total = int(hours * 3600 * RATE_HZ)
    phase = 0.0
    heading = 0.0
    cadence = 1.8
    walking = True
    for start in range(0, n_total, chunk):
        m = min(chunk, n_total - start)
        if rng.random() < 0.05:  # a new activity bout now and then
            walking = rng.random() < 0.7
            cadence = rng.uniform(1.6, 2.0)
        t = (start + np.arange(m)) / RATE_HZ
        phases = phase + 2 * np.pi * cadence * np.arange(1, m + 1) / RATE_HZ
        phase = float(phases[-1] % (2 * np.pi))
        amp = 3.0 if walking else 0.0
        turn = heading + np.cumsum(rng.normal(0.0, 0.5, m))
        heading = float(turn[-1])
        yield {"t": t,
               "ax": amp * 0.6 * np.sin(phases + 1.0) + rng.normal(0, 0.1, m),
               "ay": amp * 0.2 * np.sin(phases / 2) + rng.normal(0, 0.1, m),
               "az": STANDARD_GRAVITY + amp * np.sin(phases) + rng.normal(0, 0.1, m),
               "heading": np.mod(turn, 360.0)}


def new_tracker() -> Tracker:
    return Tracker(TrackerParams(rate_hz=RATE_HZ), CompassHeading(RATE_HZ))


def throughput(hours: float, chunk: int) -> tuple[float, int, int]:
    tracker = new_tracker()
    busy = 0.0
    n = 0
    for columns in day_of_walking(hours, chunk):
        begin = time.perf_counter()
        tracker.update(columns)
        busy += time.perf_counter() - begin
        n += len(columns["t"])
    return n / busy, n, tracker.n_steps


#: numpy caches freed data blocks smaller than this for reuse (its allocator's small-size buckets).
NUMPY_CACHED_BYTES = 1024


def _held_by_tracker(snapshot) -> int:
    """Bytes still allocated from inside pdr_lib (the tracker's state), not by the generator, and not
    in numpy's caches of small freed blocks: numpy data blocks of 1 KiB or more, and Python objects
    whose allocating line is in pdr_lib."""
    mine = snapshot.filter_traces([tracemalloc.Filter(True, "*/pdr_lib/*", all_frames=True)])
    held = 0
    for trace in mine.traces:
        if trace.domain == np.lib.tracemalloc_domain:
            held += trace.size if trace.size >= NUMPY_CACHED_BYTES else 0
        elif "/pdr_lib/" in trace.traceback[-1].filename.replace("\\", "/"):
            held += trace.size
    return held


def two_days_ending_in(stored_hour: list, chunks, hours: float, chunk: int):
    """Two days: ``chunks`` for all but the last hour of each, ``stored_hour`` as the last hour of
    each; every chunk's times restamped from one running sample count (a clock that never jumps)."""
    per_hour = int(3600 * RATE_HZ / chunk)
    n_hours = int(round(hours))
    seen = 0
    for _ in (1, 2):
        for columns in itertools.chain(itertools.islice(chunks, per_hour * (n_hours - 1)), stored_hour):
            m = len(columns["t"])
            yield {**columns, "t": (seen + np.arange(m)) / RATE_HZ}
            seen += m


def memory(hours: float, chunk: int) -> list[tuple[int, int, int]]:
    """Per hour: (hour, bytes the tracker holds after the hour, working bytes during the hour).

    The working memory is the peak of traced memory during the hour above the traced memory after
    it: the chunk being processed and its temporaries (the generator's too).
    """
    per_hour = int(3600 * RATE_HZ / chunk)
    n_hours = int(round(hours))
    chunks = day_of_walking(2 * n_hours, chunk)
    stored_hour = list(itertools.islice(chunks, per_hour))  # made before tracing: held in both hours
    gc.collect()
    tracemalloc.start(12)
    tracker = new_tracker()
    rows = []
    for i, columns in enumerate(two_days_ending_in(stored_hour, chunks, hours, chunk)):
        if i % per_hour == 0:
            tracemalloc.reset_peak()
        events = tracker.update(columns)
        del columns, events
        hour = (i + 1) // per_hour
        if (i + 1) % per_hour == 0 and hour in (n_hours, 2 * n_hours):
            peak = tracemalloc.get_traced_memory()[1]
            gc.collect()
            working = peak - tracemalloc.get_traced_memory()[0]
            rows.append((hour, _held_by_tracker(tracemalloc.take_snapshot()), working))
    tracemalloc.stop()
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=24.0)
    parser.add_argument("--chunk", type=int, default=1200, help="samples per update (1200 = 1 min)")
    args = parser.parse_args(argv)
    rate, n, steps = throughput(args.hours, args.chunk)
    hours = n / RATE_HZ / 3600
    print(f"throughput: {rate:,.0f} samples/s over {n:,} samples ({hours:.1f} h at {RATE_HZ:g} Hz, "
          f"{steps:,} steps, chunks of {args.chunk}); target >= {TARGET_SAMPLES_PER_S:,}")
    rows = memory(args.hours, args.chunk)
    first, last = rows[0], rows[-1]
    for hour, held, peak in (first, last):
        print(f"memory hour {hour:2d}: tracker state {held / 1024:8.1f} KiB held, "
              f"working {peak / 1024:8.1f} KiB")
    growth_held = last[1] - first[1]
    growth_peak = (last[2] - first[2]) / first[2]
    print(f"memory growth hour {first[0]} -> {last[0]} (the same samples): tracker state {growth_held:+d} B, "
          f"working {growth_peak:+.1%}")
    ok = True
    if rate < TARGET_SAMPLES_PER_S:
        print(f"MISS: throughput {rate:,.0f} < {TARGET_SAMPLES_PER_S:,} samples/s")
        ok = False
    if abs(growth_held) > 1024 or growth_peak > 0.10:
        print("MISS: memory is not flat")
        ok = False
    print("bench_tracker: " + ("all targets met" if ok else "targets missed"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
