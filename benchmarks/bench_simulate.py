"""Speed and memory of the walking simulator: a 100 s walk must take well under 1 s (target 0.5 s).

The chapter-6 notebook runs a 200-walk Monte Carlo, so one walk has to be cheap. Prints the
median of 5 runs for a 20 Hz and a 100 Hz walk of about 100 s; then long walks at 100 Hz: the
time must grow linearly with the walk (1200 m may take at most 1.5 × four times 300 m) and run at
≥ 200 × real time (CPU time of one process); and ``pdr simulate --length 3000 --rate 100`` end to
end, writing included (wall clock, informative).
Exits 1 if a target is missed.
"""

from __future__ import annotations

import sys
import time
import tracemalloc

import numpy as np

from pdr_lib.simulate import simulate_walk

TARGET_S = 0.5
#: Long walks at 100 Hz: simulated seconds per wall-clock second, and the allowed super-linearity.
TARGET_REAL_TIME = 200.0
TARGET_LINEARITY = 1.5
#: Peak Python memory of one 100 s walk at 20 Hz (the 400 Hz internal grid dominates).
TARGET_MB = 150.0


def main() -> int:
    failed = False
    for rate in (20.0, 100.0):
        times = []
        for seed in range(5):
            start = time.perf_counter()
            walk = simulate_walk(route="straight", length_m=130.0, rate_hz=rate, seed=seed)
            times.append(time.perf_counter() - start)
        duration = walk.recording.duration
        per_100s = float(np.median(times)) * 100.0 / duration
        samples_per_s = len(walk.recording.samples) / float(np.median(times))
        ok = per_100s < TARGET_S
        failed |= not ok
        print(f"{rate:5.0f} Hz: {duration:.1f} s walk in {np.median(times):.3f} s (median of 5) → "
              f"{per_100s:.3f} s per 100 s walked, {samples_per_s:,.0f} output samples/s "
              f"[target < {TARGET_S} s per 100 s: {'ok' if ok else 'MISSED'}]")
    failed |= long_walks()
    tracemalloc.start()
    walk = simulate_walk(route="straight", length_m=120.0, rate_hz=20.0, seed=0)
    peak_mb = tracemalloc.get_traced_memory()[1] / 1e6
    tracemalloc.stop()
    ok = peak_mb < TARGET_MB
    failed |= not ok
    print(f"memory: {walk.recording.duration:.1f} s walk, peak {peak_mb:.1f} MB traced "
          f"[target < {TARGET_MB:.0f} MB: {'ok' if ok else 'MISSED'}]")
    return 1 if failed else 0


def _timed_walk(length_m: float) -> tuple[float, float]:
    """(best of 5 CPU seconds of this process, walk duration [s]) of a straight walk at 100 Hz.

    CPU time, not wall-clock: on a shared machine other processes' load does not enter it, so the
    linearity check compares the simulator with itself."""
    times = []
    for _ in range(5):
        start = time.process_time()
        walk = simulate_walk(route="straight", length_m=length_m, rate_hz=100.0, seed=1)
        times.append(time.process_time() - start)
    return min(times), walk.recording.duration


def long_walks() -> bool:
    """Linearity and real-time factor at 100 Hz; then the command line end to end. True if missed."""
    import subprocess
    import tempfile
    from pathlib import Path

    (short_s, short_walk), (long_s, long_walk) = _timed_walk(300.0), _timed_walk(1200.0)
    growth = (long_s / short_s) / (long_walk / short_walk)
    factor = long_walk / long_s
    ok_linear, ok_fast = growth <= TARGET_LINEARITY, factor >= TARGET_REAL_TIME
    print(f"100 Hz, 300 m: {short_s:.2f} s for {short_walk:.0f} s walked; 1200 m: {long_s:.2f} s for "
          f"{long_walk:.0f} s → growth {growth:.2f} × linear [target ≤ {TARGET_LINEARITY}: "
          f"{'ok' if ok_linear else 'MISSED'}], {factor:.0f} × real time [target ≥ {TARGET_REAL_TIME:.0f}: "
          f"{'ok' if ok_fast else 'MISSED'}] (CPU time, best of 5)")
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "walk.csv"
        import resource

        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        command = ["simulate", "--route", "straight", "--length", "3000", "--rate", "100", "--out", str(out)]
        subprocess.run([sys.executable, "-m", "pdr_lib", *command], check=True, capture_output=True)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        size_mb = out.stat().st_size / 1e6
    print(f"pdr simulate --length 3000 --rate 100 (2407 s walked, writing {size_mb:.0f} MB exactly): "
          f"{cpu:.1f} s CPU ({2407.5 / cpu:.0f} × real time), {wall:.1f} s wall clock (informative)")
    return not (ok_linear and ok_fast)


if __name__ == "__main__":
    sys.exit(main())
