"""Speed and memory of the walking simulator: a 100 s walk must take well under 1 s (target 0.5 s).

The chapter-6 notebook runs a 200-walk Monte Carlo, so one walk has to be cheap. Prints the
median of 5 runs for a 20 Hz and a 100 Hz walk of about 100 s; exits 1 if a target is missed.
"""

from __future__ import annotations

import sys
import time
import tracemalloc

import numpy as np

from pdr_lib.simulate import simulate_walk

TARGET_S = 0.5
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
    tracemalloc.start()
    walk = simulate_walk(route="straight", length_m=120.0, rate_hz=20.0, seed=0)
    peak_mb = tracemalloc.get_traced_memory()[1] / 1e6
    tracemalloc.stop()
    ok = peak_mb < TARGET_MB
    failed |= not ok
    print(f"memory: {walk.recording.duration:.1f} s walk, peak {peak_mb:.1f} MB traced "
          f"[target < {TARGET_MB:.0f} MB: {'ok' if ok else 'MISSED'}]")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
