"""Every detector on every recording with reference steps: the comparison the thesis never made.

:func:`compare` scores each detector; :func:`comparison` adds each recording's placement group
(:data:`pdr_lib.steps.selection.GROUPS`), :func:`group_spread` summarises per group and
:func:`choose` picks each group's method (notebook 09; the shipped choice is
:data:`pdr_lib.steps.selection.DEFAULTS`, D-0.8); :func:`sensitivity` varies one parameter at a time.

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
from pdr_lib.steps import DETECTORS, METHODS
from pdr_lib.steps.selection import GROUPS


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


def method_summary(table: pd.DataFrame) -> pd.DataFrame:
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


def comparison(recordings, detectors=None) -> pd.DataFrame:
    """:func:`compare` over every method, with the group and placement of each recording."""
    detectors = detectors or {name: cls() for name, cls in METHODS.items()}
    table = compare(recordings, detectors)
    placements = {r.name: str(r.meta.get("placement", "")) for r in recordings}
    return table.assign(group=table["set"].map(GROUPS), placement=table["recording"].map(placements))


def group_spread(table: pd.DataFrame, by: str = "group") -> pd.DataFrame:
    """Per ``by`` and method: n, mean / median / max |count error| [%], signed min / max, mean F1."""
    t = table.assign(abs_error_pct=table["count_error_pct"].abs())
    grouped = t.groupby([by, "method"], sort=False)
    return grouped.agg(n=("recording", "size"), mean_abs_error_pct=("abs_error_pct", "mean"),
                       median_abs_error_pct=("abs_error_pct", "median"),
                       max_abs_error_pct=("abs_error_pct", "max"), min_error_pct=("count_error_pct", "min"),
                       max_error_pct=("count_error_pct", "max"), mean_f1=("f1", "mean")).reset_index()


def choose(spread_by_group: pd.DataFrame) -> dict[str, str]:
    """Per group, the method with the smallest mean |count error| (of :func:`group_spread`)."""
    wide = spread_by_group.pivot(index="method", columns="group", values="mean_abs_error_pct")
    return {group: str(wide[group].idxmin()) for group in wide.columns}


#: One-at-a-time variations of the band-peaks parameters around their defaults (notebook 09).
BAND_PEAK_VARIATIONS = {
    "relative_prominence": (0.8, 1.2), "peak_window_s": (0.25, 0.35), "prominence_window_s": (0.4, 0.6),
    "min_prominence": (0.2, 0.4), "adapt_window_s": (3.0, 5.0),
    "band_hz": ((0.5, 3.0), (0.7, 3.0), (0.6, 2.5), (0.6, 3.5)),
}
#: One-at-a-time variations of the bout rule (band-peaks-bouts) around its defaults.
BOUT_VARIATIONS = {"min_bout_steps": (6, 10), "max_bout_gap_s": (1.2, 2.0)}


def sensitivity(recordings, detector_class, variations, groups=("phones", "waist")) -> pd.DataFrame:
    """Mean |count error| per group for the defaults and each one-at-a-time variation of them."""
    detectors = {"defaults": detector_class()}
    for name, values in variations.items():
        for value in values:
            detectors[f"{name}={value}"] = detector_class(**{name: value})
    table = comparison(recordings, detectors)
    wide = group_spread(table).pivot(index="method", columns="group", values="mean_abs_error_pct")
    wide = wide.loc[list(detectors), list(groups)].reset_index().rename(columns={"method": "variant"})
    wide["worst_pct"] = wide[list(groups)].max(axis=1)
    return wide
