"""Benchmark of the streaming gyro + magnetometer heading (thesis ch. 4): samples per second.

A real phone recording (``data/ms-indoor``, 50 Hz after resampling, accelerometer, gyroscope and
magnetometer) repeated to ``--samples`` samples is fed to :class:`pdr_lib.heading.fusion.FusedHeading`
in chunks of ``--chunk`` samples (100 = 2 s, as a live reader would deliver them) and once whole
(batch). Only the time inside ``update`` counts; the best of ``--runs`` runs is the figure (the
machine is shared). The streamed headings must equal the batch ones bit for bit. The smoothed form
(:meth:`FusedHeading.smoothed`, forward and backward, batch only) is timed on the whole, informative.
Target: streaming ≥ 200,000 samples/s on one core. Exits 1 when missed.
Run: ``make bench`` or ``.venv/bin/python benchmarks/bench_heading.py``.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from pdr_lib.heading.fusion import FusedHeading
from pdr_lib.io.recording import ensure_uniform, read_recording
from pdr_lib.paths import DATA
from pdr_lib.track.batch import columns_of

TARGET_SAMPLES_PER_S = 200_000
RECORDING = "ms-indoor/5dd3ac0427889b0006b76db6.csv"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=1_000_000)
    parser.add_argument("--chunk", type=int, default=100)
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args(argv)
    recording = ensure_uniform(read_recording(DATA / RECORDING))
    base = columns_of(recording)
    repeats = -(-args.samples // len(base["t"]))
    columns = {k: np.tile(v, repeats)[:args.samples] for k, v in base.items()}
    n = len(columns["t"])
    chunks = [{k: v[i:i + args.chunk] for k, v in columns.items()} for i in range(0, n, args.chunk)]
    stream_rates, batch_rates = [], []
    for _ in range(args.runs):
        source = FusedHeading(recording.rate_hz)
        elapsed, parts = 0.0, []
        for chunk in chunks:
            start = time.perf_counter()
            parts.append(source.update(chunk))
            elapsed += time.perf_counter() - start
        stream_rates.append(n / elapsed)
        streamed = np.concatenate(parts)
        batch_source = FusedHeading(recording.rate_hz)
        start = time.perf_counter()
        batch = batch_source.update(columns)
        batch_rates.append(n / (time.perf_counter() - start))
        if not np.array_equal(streamed, batch):
            print("bench_heading: streamed headings differ from the batch", file=sys.stderr)
            return 1
    best = max(stream_rates)
    print(f"fused heading, {n:,} samples at {recording.rate_hz:.0f} Hz ({RECORDING}, repeated):")
    print(f"  streaming, chunks of {args.chunk}: best {best:,.0f} samples/s "
          f"(runs: {', '.join(f'{r:,.0f}' for r in stream_rates)}); target {TARGET_SAMPLES_PER_S:,}")
    print(f"  batch: best {max(batch_rates):,.0f} samples/s; streamed = batch bit for bit")
    smoothed_rates = []
    for _ in range(args.runs):
        start = time.perf_counter()
        FusedHeading(recording.rate_hz).smoothed(columns)
        smoothed_rates.append(n / (time.perf_counter() - start))
    print(f"  smoothed (forward + backward pass, batch only): best {max(smoothed_rates):,.0f} samples/s "
          "(informative: pdr track's default on a file)")
    return 0 if best >= TARGET_SAMPLES_PER_S else 1


if __name__ == "__main__":
    sys.exit(main())
