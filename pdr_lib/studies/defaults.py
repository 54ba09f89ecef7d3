"""The table behind the defaults: every candidate on every data set, beside the plain baselines.

``make defaults`` (``benchmarks/defaults.py``) prints one table. Its rows are the candidates of each
kind of default, each beside the plain baseline of its kind:

* **steps** — every detector ``pdr steps`` or ``pdr track`` offers (:data:`pdr_lib.steps.METHODS`,
  :data:`pdr_lib.steps.TRACKER_METHODS`, the tracker's ``chapter6`` rules) against scipy's
  ``find_peaks`` with fixed parameters (:func:`find_peaks_steps`); cell: mean |count error| [%];
* **length** — every step-length model of :data:`pdr_lib.length.models.MODELS`, uncalibrated and sized
  by the walker's height when the sidecar gives one (else 1.70 m), on the steps of the default
  detector, against a constant 0.6 m step (not height-scaled); cell: mean |distance error| [%],
  chosen per placement group (the trunk's pendulum is not the hand's);
* **heading** — every source of :data:`pdr_lib.heading.sources.SOURCES` (by name: a source added there is
  a row here on the next run) with and without self-calibration, against the tilt-compensated
  magnetometer, uncalibrated; cell: median |bearing error| [deg] of the surveyed segments ≥ 4 m;
* **position** — the whole pipeline ``pdr track`` runs with no options (:data:`DEFAULT_PIPELINE`:
  :func:`pdr_lib.track.step_config.default_config`, heading ``auto``) against find_peaks steps of a
  constant 0.6 m along the uncalibrated tilt-compensated magnetometer, and along the recording's own
  heading column where it has one (:data:`MORE_BASELINES`: a default loses where *any* baseline beats
  it); cell: 75th percentile of the checkpoint errors [m] without fixes, pooled over a set's walks
  (:func:`position_errors`; on a floor map each walk turned by the map's rotation from the set's
  other walks). Its sets are :func:`position_sets` (ms-indoor, the simulator's thesis walks, the
  heading stress walks, ms-indoor with its rotation-vector heading); two more rows
  (:data:`POSITION_PARTS`) swap one part each between default and baseline, to say where a
  difference comes from, and are not candidates.

The length rows also have :data:`SHORTENED_CONSTANT`, the constant step as the tracker sizes it
(shortened at turns), and :func:`length_tables` gives their signed means beside the |error|.

Its columns are the data sets (:func:`load_sets`): ``data/`` (mobgap, oxford, gaitmap, ms-indoor),
the simulator, the Sensor Logger exports in ``app-exports/`` of :data:`pdr_lib.paths.SHARED_DATA`
(no licence: read in place, never copied; skipped with a line when absent) and simulated stress sets
for the steps (another cadence, a slow walker, 50 and 100 Hz, a 10 m – U-turn – 10 m walk and a
25 m – U-turn – 25 m walk at 50 Hz, six seeds each). A
recording's placement is *not* read from its sidecar: every set is run as a file without one would
be (the rule of D-0.8 infers it).

:func:`choose` is the rule of D-0.8 (the candidates losing to the baseline on the fewest sets, of
them the smallest mean, the simulated sets pooled into one source; the baseline itself where it pools
better); :func:`leave_one_set_out` applies it with each set left out and says whether the choice loses
on that set; :func:`choices` does so for every default (the position rows over their own sets).
Nothing is cached: every run tracks every recording again (the script prints its time). Sets are
added through :data:`EXTRA_SETS`.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from pdr_lib.io.recording import Recording, ensure_uniform
from pdr_lib.length import models as length_models
from pdr_lib.paths import DATA
from pdr_lib.studies.defaults_sets import (
    APP_EXPORTS,
    Case,
    StudySet,
    load_sets,
    simulated_case,
    without_placement,
)

#: scipy ``find_peaks`` baseline, fixed for every set (not tuned per set): the gravity-projected
#: vertical acceleration, a 4th-order 3 Hz Butterworth low-pass run forward and back, peaks at least
#: 0.3 s apart with a prominence of at least 0.5 m/s².
FIND_PEAKS = {"lowpass_hz": 3.0, "distance_s": 0.3, "prominence_ms2": 0.5}
#: The constant step of the length baseline [m] (not height-scaled).
CONSTANT_STEP_M = 0.6
BASELINE = {"steps": "find_peaks (scipy)", "length": f"constant {CONSTANT_STEP_M} m",
            "heading": "magnetometer, calibration none",
            "position": f"find_peaks + {CONSTANT_STEP_M} m + magnetometer, calibration none"}
#: Further plain baselines of a kind, each where a set allows it: a default loses on a set if it is
#: worse than any baseline there; the first one (:data:`BASELINE`) is the one the rule may fall back to.
MORE_BASELINES = {"position": (f"find_peaks + {CONSTANT_STEP_M} m + heading column",)}
#: The length row of the constant step shortened at turns as the tracker shortens every model's
#: step (``turn_half_deg``): what ``pdr track`` sizes a phone's steps with.
SHORTENED_CONSTANT = f"constant {CONSTANT_STEP_M} m, turns shortened (pdr track, phone)"
#: Placement groups whose recordings share a step default (D-0.8): the trunk and the phone.
TRUNK_AND_PHONE = ("waist", "phones")


# --- steps --------------------------------------------------------------------------------------

def find_peaks_steps(recording: Recording) -> np.ndarray:
    """The baseline: scipy ``find_peaks`` with :data:`FIND_PEAKS` on the vertical acceleration."""
    from scipy.signal import butter, find_peaks, sosfiltfilt

    from pdr_lib.steps.vertical import vertical_acceleration

    fs = float(recording.rate_hz)
    vertical = vertical_acceleration(recording.acc, fs, "auto")
    sos = butter(4, min(FIND_PEAKS["lowpass_hz"], 0.45 * fs), fs=fs, output="sos")
    distance = max(1, int(round(FIND_PEAKS["distance_s"] * fs)))
    smooth = sosfiltfilt(sos, vertical)
    peaks, _ = find_peaks(smooth, distance=distance, prominence=FIND_PEAKS["prominence_ms2"])
    return recording.t[peaks]


def detector_names() -> list[str]:
    from pdr_lib.steps import METHODS, TRACKER_METHODS

    return ["chapter6", *METHODS, *TRACKER_METHODS]


def tracked(case: Case, detector: str):
    """The recording tracked as ``pdr track`` would with ``detector`` (default heading, every step
    feature kept so that any model can size the steps afterwards)."""
    from pdr_lib.heading.setup import setup_heading
    from pdr_lib.studies.step_length import ALL_FEATURES
    from pdr_lib.track.batch import has_heading
    from pdr_lib.track.step_config import StepConfig

    config = StepConfig(length_models.default_model(height_m=case.height_m), detector)
    rec = case.recording
    source = setup_heading(rec).source(rec) if has_heading(rec) else None
    if source is None:
        return config.track(rec, ALL_FEATURES)
    return config.track(rec, ALL_FEATURES, heading_source=source)


def step_rows(sets: list[StudySet], detectors=None) -> tuple[pd.DataFrame, dict]:
    """Mean |count error| [%] per detector (and the baseline) per set; also the tracked results
    (``{(set, case, detector): TrackResult}``) for the length rows."""
    detectors = detectors or detector_names()
    cells, results = {}, {}
    for s in sets:
        for case in s.cases:
            errors = {BASELINE["steps"]: case.count_error_pct(find_peaks_steps(case.recording))}
            for name in detectors:
                result = tracked(case, name)
                results[(s.name, case.name, name)] = result
                errors[name] = case.count_error_pct(result.steps["t"].to_numpy(float))
            for name, error in errors.items():
                if error is not None:
                    cells.setdefault((name, s.name), []).append(abs(error))
    table = _table(cells, "steps")
    return table, results


# --- step length --------------------------------------------------------------------------------

def step_lengths(model, result, turn_half_deg=length_models.TURN_HALF_DEG) -> np.ndarray:
    from pdr_lib.track.step_config import features_of

    f, turn = features_of(result)
    lengths = model.lengths_of(f.delta_a, f.duration, f.variance, f.excursion)
    if turn_half_deg is not None and len(lengths):
        lengths = lengths * length_models.turn_factor(turn, turn_half_deg)
    return lengths


def length_rows(sets: list[StudySet], results: dict, detector_for) -> pd.DataFrame:
    """Mean |distance error| [%] per model (uncalibrated, the walker's height) on the steps of
    ``detector_for(case) -> name`` (the default detector), and of the constant step."""
    return length_tables(sets, results, detector_for)[0]


def length_tables(sets: list[StudySet], results: dict, detector_for) -> tuple[pd.DataFrame, pd.DataFrame]:
    """:func:`length_rows`' table, and the same cells as the signed mean distance error [%] (over-
    or underestimating: the mean |error| alone does not say which)."""
    cells, signed = {}, {}
    for s in sets:
        for case in s.cases:
            if case.distance is None:
                continue
            result = results.get((s.name, case.name, detector_for(case)))
            if result is None:
                continue
            t = result.steps["t"].to_numpy(float)
            rows = {BASELINE["length"]: np.full(len(t), CONSTANT_STEP_M)}
            for name in length_models.MODELS:
                rows[name] = step_lengths(length_models.default_model(name, case.height_m), result)
            rows[SHORTENED_CONSTANT] = step_lengths(length_models.ConstantLength(CONSTANT_STEP_M), result)
            for name, lengths in rows.items():
                error = case.distance_error_pct(t, lengths)
                cells.setdefault((name, s.name), []).append(abs(error))
                signed.setdefault((name, s.name), []).append(error)
    return _table(cells, "length"), _table(signed, "length")


# --- heading ------------------------------------------------------------------------------------

def heading_rows(sets: list[StudySet], calibrations=("none", "self")) -> pd.DataFrame:
    """Median |bearing error| [deg] of the surveyed segments ≥ 4 m per source × calibration (the
    floor's rotation removed per set, each recording's left out of its own, as notebook 04 does)."""
    from pdr_lib.evaluation.heading import bearing_errors, segment_bearings
    from pdr_lib.heading.setup import setup_heading
    from pdr_lib.heading.sources import SOURCES
    from pdr_lib.track.batch import columns_of

    cells = {}
    for s in sets:
        tables: dict[str, dict] = {}
        kept: set[str] = set()  # the "self" rows kept on a walk; a walk that refused it runs uncalibrated
        for case in s.cases:
            if not case.checkpoints:
                continue
            rec = case.recording
            for source in SOURCES:
                for calibration in calibrations:
                    try:
                        setup = setup_heading(rec, source, calibration)
                        heading = setup.source(rec).update(columns_of(rec))
                    except ValueError:  # the recording lacks the source's columns
                        continue
                    name = f"{source}, calibration {calibration}"
                    if calibration == "self" and setup.calibration is not None:
                        kept.add(name)
                    table = segment_bearings(rec.t, heading, case.checkpoints, 4.0)
                    if len(table):
                        tables.setdefault(name, {})[case.name] = table
        for name, per_case in tables.items():
            if name.endswith("calibration self") and name not in kept:
                continue  # refused (or not applicable) on every walk of the set: "none"'s row
            rotate = s.name == "ms-indoor"  # the floor map's axes are not north (D-6.12)
            errors = bearing_errors(per_case, map_rotation=rotate)
            column = "abs_error_deg" if "abs_error_deg" in errors else "error_deg"
            cells[(name, s.name)] = [float(np.median(np.abs(errors[column])))]
    return _table(cells, "heading")


# --- position: the whole pipeline at checkpoints -------------------------------------------------

#: The position row's candidate: ``pdr track`` with no options (the placement's detector and
#: uncalibrated model, :func:`pdr_lib.track.step_config.default_config`; heading ``auto``).
DEFAULT_PIPELINE = "pdr track (defaults)"
#: Rows that split the default's difference from the baseline into its parts (not candidates): the
#: default's steps and lengths with the baseline's heading, the baseline's steps and lengths with
#: the default's heading.
POSITION_PARTS = ("parts: default steps + length, magnetometer (none)",
                  f"parts: find_peaks + {CONSTANT_STEP_M} m, default heading")
#: Seeds of the simulated position sets (the thesis route; the heading stress walk).
POSITION_SEEDS = (11, 12, 13, 14)
STRESS_SEEDS = (0, 1, 2, 3)
STRESS_SET = "stress: handled start, disturbances, gyro bias"
RV_SET = "ms-indoor + rotation-vector heading"


def _position_case(name: str, recording: Recording) -> Case:
    from pdr_lib.io.checkpoints import from_sidecar

    return Case(name, recording, checkpoints=from_sidecar(recording.truth))


def position_sets(sets: list[StudySet], seeds=POSITION_SEEDS, stress_seeds=STRESS_SEEDS,
                  small: bool = False) -> list[StudySet]:
    """The sets of the position row: ``sets``' ms-indoor (hand-held, surveyed checkpoints in the floor
    map's axes), the simulator's thesis walks (``seeds``; the route's corners at the times the
    walker passed them), the heading stress walks
    (:func:`pdr_lib.studies.heading_defaults.stress_walk`, ``stress_seeds``) and, where the originals
    are there, ms-indoor with its rotation-vector heading column
    (:func:`~pdr_lib.studies.heading_defaults.ms_indoor_streams`). Every recording without its
    placement, as the other rows. ``small``: two walks, one seed."""
    from pdr_lib.studies import heading_defaults

    seeds, stress_seeds = (seeds[:1], stress_seeds[:1]) if small else (seeds, stress_seeds)
    out = []
    indoor = next((s for s in sets if s.name == "ms-indoor" and s.cases), None)
    walks = [c for c in indoor.cases if c.checkpoints] if indoor else []
    walks = walks[:2] if small else walks
    if walks:
        out.append(StudySet("ms-indoor", [_position_case(c.name, c.recording) for c in walks],
                            group="phones", map_frame=True))
    out.append(StudySet("simulator", [_position_case(f"seed {s}", simulated_case("", seed=s).recording)
                                      for s in seeds], simulated=True))
    stress = [_position_case(f"seed {s}", without_placement(heading_defaults.stress_walk(s)[0]))
              for s in stress_seeds]
    out.append(StudySet(STRESS_SET, stress, simulated=True))
    if walks:
        streams = [heading_defaults.ms_indoor_streams(c.recording, uncalibrated=False) for c in walks]
        rv = StudySet(RV_SET, group="phones", map_frame=True)
        if any(r is None for r in streams):
            rv.note = f"skipped: the originals are absent ({heading_defaults.MS_INDOOR_ORIGINALS})"
        else:
            rv.cases = [_position_case(c.name, ensure_uniform(r))
                        for c, r in zip(walks, streams, strict=True)]
        out.append(rv)
    return out


def _peak_walk(case: Case, heading_deg: np.ndarray):
    """The baseline's walk: find_peaks steps of :data:`CONSTANT_STEP_M`, each along ``heading_deg``
    at its sample."""
    from pdr_lib.evaluation.walks import TrackedWalk

    rec = case.recording
    index = np.searchsorted(rec.t, find_peaks_steps(rec))
    steps = pd.DataFrame({"t": rec.t[index], "length_m": CONSTANT_STEP_M,
                          "heading_deg": np.mod(np.asarray(heading_deg, float)[index], 360.0)})
    return TrackedWalk(case.name, case.checkpoints, steps, float(rec.t[0]))


def position_walks(case: Case) -> dict:
    """{row: :class:`~pdr_lib.evaluation.walks.TrackedWalk`} of one recording: the default pipeline,
    the baselines (the heading column's where the recording has one) and :data:`POSITION_PARTS`."""
    from pdr_lib.evaluation.walks import TrackedWalk
    from pdr_lib.heading.setup import setup_heading
    from pdr_lib.track.batch import columns_of
    from pdr_lib.track.step_config import default_config

    rec = case.recording
    columns = columns_of(rec)
    config = default_config(rec)
    plain = setup_heading(rec, "magnetometer", "none")
    out = {}
    result = config.track(rec)
    out[DEFAULT_PIPELINE] = TrackedWalk(case.name, case.checkpoints, result.steps, result.start_t)
    out[BASELINE["position"]] = _peak_walk(case, plain.source(rec).update(columns))
    if rec.has("heading"):
        column = setup_heading(rec, "compass").source(rec).update(columns)
        out[MORE_BASELINES["position"][0]] = _peak_walk(case, column)
    result = config.track(rec, heading_source=plain.source(rec))
    out[POSITION_PARTS[0]] = TrackedWalk(case.name, case.checkpoints, result.steps, result.start_t)
    out[POSITION_PARTS[1]] = _peak_walk(case, setup_heading(rec).source(rec).update(columns))
    return out


def position_errors(sets: list[StudySet]) -> pd.DataFrame:
    """Every scored checkpoint of every row on every set, without fixes (the track starts at the
    first checkpoint at the time it was passed, :func:`pdr_lib.evaluation.walks.score_walks`); on a
    set in a floor map's axes each walk turned by the map's rotation from the *other* walks of the
    set on the same row's steps (:func:`~pdr_lib.evaluation.walks.leave_one_out_rotation`, as
    notebook 10). Columns: set, row, walk, point, error_m."""
    from pdr_lib.evaluation.walks import leave_one_out_rotation, score_walks

    frames = []
    for s in sets:
        per_row: dict[str, list] = {}
        for case in s.cases:
            for name, walk in position_walks(case).items():
                per_row.setdefault(name, []).append(walk)
        for name, walks in per_row.items():
            if len(walks) < len(s.cases):
                continue  # a baseline some of the set's walks do not allow (no heading column)
            offsets = leave_one_out_rotation(walks) if s.map_frame and len(walks) > 1 else None
            errors = score_walks(walks, heading_offsets=offsets)
            frames.append(errors.assign(set=s.name, row=name)[["set", "row", "walk", "point", "error_m"]])
    return pd.concat(frames, ignore_index=True)


def position_rows(errors: pd.DataFrame) -> pd.DataFrame:
    """75th percentile of the checkpoint errors [m] per row and set (pooled over the set's walks)."""
    cells = {}
    for (set_name, name), group in errors.groupby(["set", "row"], sort=False):
        cells[(name, set_name)] = [float(group["error_m"].quantile(0.75))]
    table = _table(cells, "position")
    order = [*baselines("position"), DEFAULT_PIPELINE, *POSITION_PARTS]
    return table.loc[[n for n in order if n in table.index]]


def walks_behind(errors: pd.DataFrame, row: str = DEFAULT_PIPELINE) -> pd.DataFrame:
    """Per set: of its walks, how many have a larger 75th percentile with ``row`` than with the
    baseline, and which (with both numbers) — where a loss, or a near one, comes from."""
    per_walk = errors.groupby(["set", "row", "walk"], sort=False)["error_m"].quantile(0.75).unstack("row")
    rows = []
    for set_name, walks in per_walk.groupby(level="set", sort=False):
        behind = walks[walks[row] > walks[BASELINE["position"]]]
        rows.append({"set": set_name, "walks": len(walks), "behind the baseline": len(behind),
                     "which (default / baseline, m)": ", ".join(
                         f"{w[-1][:8]} {r[row]:.1f}/{r[BASELINE['position']]:.1f}"
                         for w, r in behind.iterrows())})
    return pd.DataFrame(rows)


# --- the table and the rule ---------------------------------------------------------------------

def _table(cells: dict, kind: str) -> pd.DataFrame:
    rows = {}
    for (name, set_name), values in cells.items():
        rows.setdefault(name, {})[set_name] = float(np.mean(values))
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.index.name = "candidate"
    table.insert(0, "kind", kind)
    first = baselines(kind)
    order = first + [n for n in table.index if n not in first]
    return table.loc[[n for n in order if n in table.index]]


def baselines(kind: str) -> list[str]:
    """The plain baselines of ``kind``: :data:`BASELINE`'s first, then :data:`MORE_BASELINES`'."""
    return [BASELINE[kind], *MORE_BASELINES.get(kind, ())]


def best_baseline(table: pd.DataFrame, set_name: str) -> float:
    """The smallest error of the kind's baselines on ``set_name`` (NaN where none has a number)."""
    values = [table.loc[b, set_name] for b in baselines(table["kind"].iloc[0])
              if b in table.index and set_name in table.columns and pd.notna(table.loc[b, set_name])]
    return float(min(values)) if values else float("nan")


def loses(table: pd.DataFrame, candidate: str, sets) -> list[str]:
    """The sets of ``sets`` on which ``candidate`` is worse than any of its kind's baselines with a
    number there (NaN: no say)."""
    row = table.loc[candidate]
    return [s for s in sets if s in table.columns and pd.notna(row[s]) and pd.notna(best_baseline(table, s))
            and row[s] > best_baseline(table, s)]


def pooled_mean(row: pd.Series, sets, simulated=()) -> float:
    """Mean error over ``sets``, the simulated ones averaged first into one source (five variants of
    one simulator are not five pieces of evidence)."""
    real = [row[s] for s in sets if s not in simulated and pd.notna(row[s])]
    sim = [row[s] for s in sets if s in simulated and pd.notna(row[s])]
    values = real + ([float(np.mean(sim))] if sim else [])
    return float(np.mean(values)) if values else float("nan")


def choose(table: pd.DataFrame, sets, simulated=(), candidates=None) -> tuple[str, list[str]]:
    """The rule of D-0.8 on ``sets``: among the candidates with an error on every set, those that lose
    to the baseline on the fewest sets (ideally none); of them the smallest :func:`pooled_mean`. If
    that one still loses somewhere and the baseline's pooled mean is smaller, the baseline itself is
    the choice. Returns the choice and the sets it loses on."""
    kind = table["kind"].iloc[0]
    baseline = BASELINE[kind]
    sets = [s for s in sets if s in table.columns and pd.notna(table.loc[baseline, s])]
    names = [n for n in (candidates or table.index) if n not in baselines(kind) and n in table.index
             and table.loc[n, sets].notna().all()]
    if not names or not sets:
        raise ValueError("no candidate has an error on every set")
    fewest = min(len(loses(table, n, sets)) for n in names)
    kept = [n for n in names if len(loses(table, n, sets)) == fewest]
    chosen = min(kept, key=lambda n: pooled_mean(table.loc[n], sets, simulated))
    lost = loses(table, chosen, sets)
    pooled = {n: pooled_mean(table.loc[n], sets, simulated) for n in (baseline, chosen)}
    if lost and pooled[baseline] < pooled[chosen]:
        return baseline, []
    return chosen, lost


def leave_one_set_out(table: pd.DataFrame, sets, simulated=(), label: str = "",
                      candidates=None) -> pd.DataFrame:
    """For each set left out: the :func:`choose` of the other sets (among ``candidates``, default
    every row), and whether it loses there ("baseline there": the best of the kind's baselines)."""
    kind = table["kind"].iloc[0]
    baseline = BASELINE[kind]
    sets = [s for s in sets if s in table.columns and pd.notna(table.loc[baseline, s])]
    rows = []
    for left_out in sets:
        others = [s for s in sets if s != left_out]
        if not others:
            continue
        chosen, _ = choose(table, others, simulated, candidates)
        rows.append({"default": label or kind, "left out": left_out, "chosen on the others": chosen,
                     "error there": table.loc[chosen, left_out],
                     "baseline there": best_baseline(table, left_out),
                     "loses there": bool(loses(table, chosen, [left_out]))})
    chosen, lost = choose(table, sets, simulated, candidates)
    rows.append({"default": label or kind, "left out": "(none: all sets)", "chosen on the others": chosen,
                 "error there": float("nan"), "baseline there": float("nan"),
                 "loses there": f"on {', '.join(lost)}" if lost else False})
    return pd.DataFrame(rows)


def choices(table: pd.DataFrame, sets: list[StudySet], position: list[StudySet] = ()) -> pd.DataFrame:
    """Leave one set out for each default: the step detector per placement group (on that group's
    sets; the feet have one set, so theirs is :func:`choose` alone), one length model and one heading
    source over every set with that truth; the whole pipeline (:data:`DEFAULT_PIPELINE`, the one
    candidate of the position rows: :data:`POSITION_PARTS` explain, they are not chosen) over the
    ``position`` sets."""
    simulated = [s.name for s in [*sets, *position] if s.simulated]
    parts = []
    steps = table[table.kind == "steps"]
    for group in ("waist", "phones", "feet"):
        names = [s.name for s in sets if s.group == group and s.cases]
        if names:
            parts.append(leave_one_set_out(steps, names, simulated, f"steps, {group}"))
    lengths = table[table.kind == "length"]
    for group in ("waist", "phones"):
        names = [s.name for s in sets if s.group == group and s.name in _columns_with_values(lengths)]
        if names:
            parts.append(leave_one_set_out(lengths, names, simulated, f"length, {group}"))
    headings = table[table.kind == "heading"]
    # A source needs its columns (no gyroscope on the simulated belt): judge the sets by what they allow.
    by_sources: dict[frozenset, list[str]] = {}
    for column in _columns_with_values(headings):
        by_sources.setdefault(frozenset(headings.index[headings[column].notna()]), []).append(column)
    for sources, columns in by_sources.items():
        part = headings.loc[[n for n in headings.index if n in sources]]
        parts.append(leave_one_set_out(part, columns, simulated, f"heading ({len(sources)} sources)"))
    positions = table[table.kind == "position"]
    if len(positions) and DEFAULT_PIPELINE in positions.index:
        names = [s.name for s in position if s.name in _columns_with_values(positions)]
        parts.append(leave_one_set_out(positions, names, simulated, "position (whole pipeline)",
                                       candidates=[DEFAULT_PIPELINE]))
    return pd.concat(parts, ignore_index=True)


def signed_lengths(signed: pd.DataFrame, chosen: pd.DataFrame, sets: list[StudySet]) -> pd.DataFrame:
    """Each placement group's chosen length default (``chosen``, from :func:`choices`) on each of
    that group's sets: the mean |distance error| and the signed mean [%] (``signed``, from
    :func:`length_tables`)."""
    rows = []
    for _, pick in chosen[chosen["left out"] == "(none: all sets)"].iterrows():
        if not pick["default"].startswith("length, "):
            continue
        group = pick["default"].removeprefix("length, ")
        name = pick["chosen on the others"]
        for s in sets:
            if s.group == group and s.name in signed.columns and pd.notna(signed.loc[name, s.name]):
                rows.append({"default": pick["default"], "model": name, "set": s.name,
                             "signed mean %": float(signed.loc[name, s.name])})
    return pd.DataFrame(rows, columns=["default", "model", "set", "signed mean %"])


def _columns_with_values(part: pd.DataFrame) -> list[str]:
    return [c for c in part.columns if c != "kind" and part[c].notna().any()]


def run(small: bool = False, stream=None, data: Path = DATA, exports: Path = APP_EXPORTS) -> dict:
    """Build the sets, every row, the leave-one-set-out choices; print them to ``stream``."""
    stream = stream or sys.stdout
    start = time.perf_counter()
    sets = load_sets(data, exports, small=small)
    for s in sets:
        if s.note:
            print(f"{s.name}: {s.note}", file=stream)
    from pdr_lib.steps.selection import DEFAULTS, placement_of

    steps, results = step_rows(sets)
    lengths, signed = length_tables(sets, results, lambda case: DEFAULTS[placement_of(case.recording).group])
    headings = heading_rows(sets)
    position = position_sets(sets, small=small)
    for s in position:
        if s.note:
            print(f"{s.name} (position): {s.note}", file=stream)
    errors = position_errors([s for s in position if s.cases])
    table = pd.concat([steps, lengths, headings, position_rows(errors)])
    chosen = choices(table, sets, position)
    signs = signed_lengths(signed, chosen, sets)
    for s in signs.itertuples():
        signs.loc[s.Index, "mean |error| %"] = table.loc[s.model, s.set]
    with pd.option_context("display.max_rows", 200, "display.max_columns", 40, "display.width", 250,
                           "display.float_format", "{:.2f}".format):
        print(table.to_string(), file=stream)
        print("\nleave one set out (the steps per placement group, on that group's sets):", file=stream)
        print(chosen.to_string(index=False), file=stream)
        print("\nthe length defaults chosen, signed (+: the walk comes out long):", file=stream)
        print(signs.to_string(index=False), file=stream)
        print("\nposition, per walk: the default's 75th percentile above the baseline's", file=stream)
        print(walks_behind(errors).to_string(index=False), file=stream)
    elapsed = time.perf_counter() - start
    more = sum(len(s.cases) for s in position)
    print(f"\n{sum(len(s.cases) for s in sets)} recordings in {len(sets)} sets; the position rows "
          f"{more} walks in {sum(bool(s.cases) for s in position)} sets; {elapsed:.0f} s", file=stream)
    return {"table": table, "choices": chosen, "sets": sets, "position_sets": position,
            "position_errors": errors, "signed_lengths": signs, "seconds": elapsed}
