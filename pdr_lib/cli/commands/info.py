"""``pdr info REC.csv``: duration, rate, columns, gaps and ground truth of a recording."""

from __future__ import annotations

from pdr_lib.cli.main import print_json, report_repairs
from pdr_lib.io.recording import ensure_uniform, read_recording
from pdr_lib.steps.selection import placement_of

NAME = "info"
HELP = "Describe a recording: duration, rate, columns, gaps, ground truth present."


def add_arguments(parser):
    parser.add_argument("recording", help="a recording CSV (with its optional .json sidecar)")
    parser.add_argument("--repair", action="store_true",
                        help="drop rows with missing values or repeated times")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of text")


def describe(recording) -> dict:
    timing = recording.timing()
    truth = recording.truth
    # The group every default is chosen by (D-0.8): stated in the sidecar, else inferred from the signal,
    # on the resampled copy the commands use, so `pdr info` says what `pdr steps`/`pdr track` will do.
    guess = placement_of(ensure_uniform(recording) if len(recording.t) >= 10 else recording)
    return {
        "file": str(recording.path),
        "samples": len(recording.samples),
        "duration_s": round(recording.duration, 6),
        "rate_hz": round(recording.rate_hz, 6),
        "measured_rate_hz": round(timing["measured_rate_hz"], 6),
        "jitter": round(timing["jitter"], 6),
        "regular": timing["regular"],
        "timing_anomaly": timing["anomaly"],
        "gaps": [{"t": round(t, 6), "length_s": round(d, 6)} for t, d in timing["gaps"]],
        "columns": list(recording.samples.columns),
        "truth": sorted(truth),
        "n_true_steps": len(truth["step_times"]) if "step_times" in truth else None,
        "source": recording.meta.get("source"),
        "placement": recording.meta.get("placement"),
        "placement_group": guess.group,
        "placement_inferred": None if guess.stated else guess.reason,
        "repairs": recording.repairs,
    }


def run(args) -> int:
    recording = read_recording(args.recording, repair=args.repair)
    report_repairs(recording)
    summary = describe(recording)
    if args.json:
        print_json(summary)
        return 0
    print(f"{summary['file']}: {summary['samples']} samples, {summary['duration_s']:.2f} s")
    print(f"  rate      {summary['rate_hz']:.3f} Hz "
          f"(1 / median interval {summary['measured_rate_hz']:.3f} Hz, "
          f"jitter {summary['jitter']:.2%}, {'regular' if summary['regular'] else 'IRREGULAR'})")
    if summary["timing_anomaly"]:
        print(f"  timing    {summary['timing_anomaly']}: resampled before use")
    print(f"  columns   {', '.join(summary['columns'])}")
    gaps = summary["gaps"]
    print(f"  gaps      {len(gaps)}" + "".join(f"\n            at {g['t']:.3f} s, {g['length_s']:.3f} s long"
                                               for g in gaps[:5]))
    if summary["source"]:
        print(f"  source    {summary['source']}")
    if summary["placement_inferred"] is None:
        print(f"  placement {summary['placement']} (the {summary['placement_group']} defaults)")
    else:
        print(f"  placement {summary['placement_group']}, inferred: {summary['placement_inferred']}")
    truth = ", ".join(summary["truth"]) or "none"
    print(f"  truth     {truth}" + (f" ({summary['n_true_steps']} steps)" if summary["n_true_steps"] else ""))
    return 0
