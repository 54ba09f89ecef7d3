"""Every detector on every recording with reference steps: the comparison the thesis never made.

For each (recording, detector): steps detected in the recording's reference scope
(:func:`pdr_lib.evaluation.steps.reference_scope`: mobgap inside walking bouts, gaitmap between the first
and last reference step, Oxford the whole file), the signed step-count error [%], precision, recall
and F1 of one-to-one matching within :data:`pdr_lib.evaluation.steps.TOLERANCE_S` after removing the
detector's constant lag, the lag [s], and the detection time [s] (wall clock, this machine; it varies
between runs and is left out of the saved tables).
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd

from pdr_lib.evaluation.steps import count_error_percent, match_steps, score_recording
from pdr_lib.io.recording import ensure_uniform
from pdr_lib.steps import DETECTORS


def compare(recordings, detectors=None) -> pd.DataFrame:
    """One row per (recording, detector); ``detectors`` maps names to detector instances."""
    detectors = detectors or {name: cls() for name, cls in DETECTORS.items()}
    rows = []
    for recording in recordings:
        uniform = ensure_uniform(recording)
        for name, detector in detectors.items():
            start = time.perf_counter()
            events = detector.detect(uniform)
            elapsed = time.perf_counter() - start
            match = score_recording(events.times, uniform)
            source = recording.path.parent.name if recording.path else ""
            rows.append({"set": source, "recording": recording.name, "method": name,
                         "n_detected": match.n_detected, "n_reference": match.n_reference,
                         "count_error_pct": match.count_error_percent, "precision": match.precision,
                         "recall": match.recall, "f1": match.f1, "lag_s": match.lag_s, "time_s": elapsed})
    return pd.DataFrame(rows)


def summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per set and method: mean |count error| [%], mean F1, total detection time [s]."""
    with_abs = table.assign(abs_error_pct=table["count_error_pct"].abs())
    grouped = with_abs.groupby(["set", "method"], sort=False)
    return grouped.agg(mean_abs_count_error_pct=("abs_error_pct", "mean"), mean_f1=("f1", "mean"),
                       time_s=("time_s", "sum")).reset_index()


def with_counters(table: pd.DataFrame, recordings) -> pd.DataFrame:
    """Oxford rows side by side with the two counters the files carry (authors' app, phone hardware).

    The counters' F1 uses their own step times against the foot-switch, matched like the detectors.
    """
    rows = []
    for recording in recordings:
        counters = recording.meta.get("counters", {})
        reference = recording.truth.get("step_times", [])
        for name in ("authors_algorithm", "phone_hardware"):
            counter = counters.get(name)
            if not counter or counter.get("n_steps", 0) == 0:  # user1's phone counter stayed at 0
                continue
            match = match_steps(counter.get("step_times", []), reference)
            rows.append({"set": "oxford", "recording": recording.name, "method": name,
                         "n_detected": counter["n_steps"], "n_reference": len(reference),
                         "count_error_pct": count_error_percent(counter["n_steps"], len(reference)),
                         "precision": match.precision, "recall": match.recall, "f1": match.f1,
                         "lag_s": match.lag_s, "time_s": np.nan})
    return pd.concat([table, pd.DataFrame(rows)], ignore_index=True)
