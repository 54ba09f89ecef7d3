"""Step-detector throughput (thesis ch. 2): batch and streaming samples/s per detector, one core.

Input: the vertical acceleration of a real recording (mobgap HA-001 Test11, lower back, 100 Hz)
repeated to BATCH_SAMPLES; the foot detector gets its (forward, vertical) pair from gaitmap's left
foot. Batch = ``detect(signal, fs)``; streaming = ``stream.update`` on chunks of CHUNK samples
(1 s at 100 Hz), vertical input, and again from raw (n, 3) accelerations with the gravity projection
in the stream (``stream(fs, vertical="auto")``); the target applies to both.
Each figure is the median of REPEATS runs, for every method of ``METHODS`` (the thesis's five and
band-peaks). Targets: batch ≥ 5 M samples/s for peak and zero crossing, streaming ≥ 200 k
samples/s for every detector. Exit status 1 if a target is missed.
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np

from pdr_lib.io.recording import read_recording
from pdr_lib.paths import DATA
from pdr_lib.steps import METHODS
from pdr_lib.steps.vertical import vertical_acceleration

BATCH_SAMPLES = 2_000_000
STREAM_SAMPLES = 300_000
CHUNK = 100
REPEATS = 5
BATCH_TARGET = {"peak": 5e6, "zero-crossing": 5e6}
STREAM_TARGET = 2e5


def tiled(x, n):
    reps = int(np.ceil(n / len(x)))
    return np.concatenate([x] * reps)[:n]


def median_rate(run, n):
    times = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return n / float(np.median(times))


def main() -> int:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core
    waist = read_recording(DATA / "mobgap" / "HA-001-Test11-Trial1.csv")
    foot = read_recording(DATA / "gaitmap" / "left_foot.csv")
    inputs = {}
    v = vertical_acceleration(waist.acc, waist.rate_hz)
    inputs["vertical"] = (tiled(v, BATCH_SAMPLES), waist.rate_hz)
    fv = vertical_acceleration(foot.acc, foot.rate_hz)
    pair = np.column_stack([foot.acc[:, 0], fv])
    repeats = int(np.ceil(BATCH_SAMPLES / len(pair)))
    inputs["foot"] = (np.vstack([pair] * repeats)[:BATCH_SAMPLES], foot.rate_hz)
    missed = []
    raw = {kind: np.vstack([rec.acc] * int(np.ceil(STREAM_SAMPLES / len(rec.acc))))[:STREAM_SAMPLES]
           for kind, rec in (("vertical", waist), ("foot", foot))}
    print(f"{'detector':14s} {'batch samples/s':>16s} {'stream samples/s':>17s} {'stream from raw':>16s}"
          f"  (chunks of {CHUNK})")
    for name, cls in METHODS.items():
        detector = cls()
        x, fs = inputs[detector.input_kind]
        batch = median_rate(lambda detector=detector, x=x, fs=fs: detector.detect(x, fs), len(x))
        part = x[:STREAM_SAMPLES]

        def stream_all(part=part, detector=detector, fs=fs):
            stream = detector.stream(fs)
            for i in range(0, len(part), CHUNK):
                stream.update(part[i:i + CHUNK])
            stream.flush()

        streaming = median_rate(stream_all, len(part))

        def stream_raw(acc=raw[detector.input_kind], detector=detector, fs=fs):
            stream = detector.stream(fs, vertical="auto")
            for i in range(0, len(acc), CHUNK):
                stream.update(acc[i:i + CHUNK])
            stream.flush()

        from_raw = median_rate(stream_raw, STREAM_SAMPLES)
        flags = []
        if batch < BATCH_TARGET.get(name, 0):
            flags.append(f"batch < {BATCH_TARGET[name]:.0e}")
        if min(streaming, from_raw) < STREAM_TARGET:
            flags.append(f"stream < {STREAM_TARGET:.0e}")
        missed += [f"{name}: {f}" for f in flags]
        verdict = "MISSED " + "; ".join(flags) if flags else "ok"
        print(f"{name:14s} {batch:16,.0f} {streaming:17,.0f} {from_raw:16,.0f}  {verdict}")
    acc = np.vstack([waist.acc] * int(np.ceil(BATCH_SAMPLES / len(waist.acc))))[:BATCH_SAMPLES]
    projection = median_rate(lambda: vertical_acceleration(acc, waist.rate_hz), len(acc))
    print(f"{'gravity projection (3 axes, batch)':36s} {projection:14,.0f} samples/s (not a target)")
    if missed:
        print("targets missed: " + ", ".join(missed))
        return 1
    print("all targets met")
    return 0


if __name__ == "__main__":
    sys.exit(main())
