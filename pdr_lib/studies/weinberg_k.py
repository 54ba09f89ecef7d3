"""Weinberg's K measured (thesis ch. 5.2): what (A_max − A_min) is depends on units, sample rate and
filter, and the thesis's Tables 5.2.1 (K per user) and 5.2.2 (75 m at three paces) reproduced.

K is fitted as ``pdr calibrate`` fits it (:func:`pdr_lib.length.models.fit_weinberg_K`: the walk's
length over the sum of ΔA^¼) under each setup of :data:`K_SETUPS`, on simulated users (true step
times and lengths) and on mobgap's reference strides. Units: m, s, m/s², Hz.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pdr_lib.io.recording import Recording
from pdr_lib.length import models as length_models
from pdr_lib.signal.filters import moving_average_causal
from pdr_lib.steps.vertical import vertical_acceleration
from pdr_lib.studies.step_length import ALL_FEATURES, Walk, fit_on, walk_length

# --- the K puzzle: what (A_max − A_min) is depends on units, sample rate and filter -------------

#: The setups K is measured under: name → (rate [Hz] or None for the native rate, smoothing [samples]).
K_SETUPS = {"native rate, raw": (None, 1), "native rate, 0.4 s average": (None, "0.4s"),
            "20 Hz, raw": (20.0, 1), "20 Hz, 8-sample average": (20.0, 8)}


def delta_a_per_step(t, vertical, step_times, rate_hz: float | None, window) -> np.ndarray:
    """(A_max − A_min) [m/s²] of each step (between consecutive ``step_times``) under one setup.

    ``rate_hz``: resample linearly to it first (a slow poll of the sensor, as the thesis's 20 Hz
    timer read the H48C); ``window``: trailing moving average in samples, or ``"0.4s"``.
    """
    t = np.asarray(t, float)
    v = np.asarray(vertical, float)
    if rate_hz is not None:
        grid = np.arange(t[0], t[-1], 1.0 / rate_hz)
        v, t = np.interp(grid, t, v), grid
    fs = 1.0 / np.median(np.diff(t))
    n = int(round(0.4 * fs)) if window == "0.4s" else int(window)
    if n > 1:
        v = moving_average_causal(v, n)
        v[: n - 1] = np.nan  # not yet a full window
    out = []
    for start, end in zip(step_times[:-1], step_times[1:]):
        inside = (t >= start) & (t <= end)
        segment = v[inside]
        segment = segment[np.isfinite(segment)]
        out.append(np.ptp(segment) if segment.size >= 2 else np.nan)
    return np.array(out)


def k_by_setup(recording: Recording, step_times, step_lengths) -> dict:
    """Weinberg's K (Σ L / Σ ΔA^¼, :func:`step_length.fit_weinberg_K`, for ΔA in g and in m/s²) of
    one walk under every setup of :data:`K_SETUPS`. ``step_lengths[i]`` is the step from
    ``step_times[i]`` to ``step_times[i + 1]``."""
    vertical = vertical_acceleration(recording.acc, recording.rate_hz, "auto")
    lengths = np.asarray(step_lengths, float)
    row = {}
    for name, (rate, window) in K_SETUPS.items():
        delta = delta_a_per_step(recording.t, vertical, np.asarray(step_times, float), rate, window)
        ok = np.isfinite(delta) & np.isfinite(lengths)
        for units in ("g", "m/s2"):
            row[(name, units)] = length_models.fit_weinberg_K(delta[ok], lengths[ok].sum(), units)
    return row


def simulated_k_rows(users, paces=("normal",), rates=(20.0, 100.0), seed: int = 1) -> list[dict]:
    """:func:`k_by_setup` on simulated straight 75 m walks (true step times and lengths)."""
    from pdr_lib.simulate import simulate_walk

    rows = []
    for user in users:
        for pace in paces:
            for rate in rates:
                rec = simulate_walk(route="straight", user=user, pace=pace, rate_hz=rate, seed=seed).recording
                times, lengths = np.asarray(rec.truth["step_times"]), np.asarray(rec.truth["step_lengths"])
                # step_lengths[i] ends at step_times[i]: the step between times i and i + 1 is i + 1.
                k = k_by_setup(rec, times, lengths[1:len(times)])
                rows.append({"data": f"simulated {user}", "pace": pace, "recorded at Hz": rate, **k})
    return rows


def mobgap_k_rows(recordings, straight_only: bool = True) -> list[dict]:
    """:func:`k_by_setup` on mobgap bouts: step length = half the reference stride it ends."""
    rows = []
    for rec in recordings:
        if straight_only and "Test5" not in rec.name:
            continue
        for bout in rec.truth["walking_bouts"]:
            heel = np.asarray(bout["step_times"], float)
            halves = np.array([np.nan if s is None else s / 2 for s in bout["stride_lengths"]], float)
            halves = np.concatenate((halves, np.full(max(len(heel) - len(halves), 0), np.nan)))
            # Step i (heel i → i + 1) lies in strides i − 1 and i (each heel i → i + 2): their mean half.
            pair = np.vstack((np.concatenate(([np.nan], halves[:len(heel) - 2])), halves[:len(heel) - 1]))
            known = np.isfinite(pair).sum(axis=0)
            lengths = np.where(known > 0, np.nansum(pair, axis=0) / np.maximum(known, 1), np.nan)
            rows.append({"data": rec.name, "pace": "own", "recorded at Hz": rec.rate_hz,
                         **k_by_setup(rec, heel, lengths)})
    return rows


# --- Table 5.2.2: 75 m at three paces by three users ----------------------------------------------

#: The thesis's Table 5.2.2 [m estimated of 75 m]: user → (normal, slow, fast).
THESIS_TABLE_5_2_2 = {"A": {"normal": 75.3, "slow": 74.2, "fast": 73.5},
                      "B": {"normal": 75.5, "slow": 74.6, "fast": 73.3},
                      "C": {"normal": 74.9, "slow": 76.0, "fast": 72.8}}


def simulated_walk_features(user: str, pace: str, seed: int, detector: str = "chapter6",
                            length_m: float = 75.0) -> Walk:
    """A simulated straight walk, tracked (its detected steps' features), as a :class:`Walk`."""
    from pdr_lib.simulate import USERS, simulate_walk
    from pdr_lib.track.step_config import StepConfig, features_of

    walker = USERS[user]
    recording = simulate_walk(route="straight", user=user, pace=pace, rate_hz=20.0, seed=seed,
                              length_m=length_m).recording
    result = StepConfig(length_models.default_model(), detector, None).track(recording, ALL_FEATURES)
    features, turn = features_of(result)
    return Walk(f"sim {user} {pace} seed {seed}", user, float(walker.height), float(length_m), features,
                turn, True)


def table_5_2_2(users=("A", "B", "C"), paces=("normal", "slow", "fast"), seed: int = 1,
                calibration_seed: int = 100, models=None) -> pd.DataFrame:
    """Distance [m] each model gives for 75 m walked at each pace, calibrated on the user's own
    normal-pace 75 m walk (another seed), and uncalibrated (height only) — beside the thesis's."""
    rows = []
    for user in users:
        calibration = simulated_walk_features(user, "normal", calibration_seed)
        for k, pace in enumerate(paces):
            walk = simulated_walk_features(user, pace, seed + k)
            row = {"user": user, "pace": pace, "thesis (Weinberg, own K)": THESIS_TABLE_5_2_2[user][pace]}
            for name in models or length_models.MODELS:
                base = length_models.default_model(name, walk.height_m)
                row[f"{name} calibrated"] = walk_length(fit_on(base, [calibration]), walk)
                if name == length_models.DEFAULT_MODEL:
                    row[f"{name} uncalibrated"] = walk_length(base, walk)
            rows.append(row)
    return pd.DataFrame(rows)


# --- Table 5.2.1: K per user ------------------------------------------------------------------------

#: The thesis's Table 5.2.1: user → (leg length [m], K).
THESIS_TABLE_5_2_1 = {"A": (0.94, 0.50), "B": (1.06, 0.55), "C": (1.08, 0.57)}
#: The two setups of Table 5.2.1: the thesis's exact one, and the one its printed K fit.
EXACT_SETUP = ("20 Hz, raw", "g")
TABLE_SETUP = ("20 Hz, 8-sample average", "m/s2")


def table_5_2_1(recordings, seed: int = 1) -> pd.DataFrame:
    """K per simulated user (Table 5.2.1's leg lengths) and per real person, in the two setups."""
    from pdr_lib.simulate import USERS

    rows = []
    for row in simulated_k_rows(list(THESIS_TABLE_5_2_1), rates=(20.0,), seed=seed):
        user = row["data"].split()[-1]
        leg, k_thesis = THESIS_TABLE_5_2_1[user]
        rows.append({"who": f"simulated {user}", "leg_m": leg, "height_m": round(USERS[user].height, 3),
                     "walks": "75 m straight, normal", "K thesis setup (g)": row[EXACT_SETUP],
                     "K smoothed (m/s²)": row[TABLE_SETUP], "thesis K (Table 5.2.1)": k_thesis})
    by_person: dict[str, list] = {}
    for rec in recordings:
        by_person.setdefault(rec.name.split("-Test")[0], []).append(rec)
    for person, recs in sorted(by_person.items()):
        straight = [r for r in recs if "Test5" in r.name]
        k_rows = mobgap_k_rows(straight or recs, straight_only=bool(straight))
        meta = recs[0].meta["participant"]
        rows.append({"who": f"real {person}", "leg_m": np.nan, "height_m": meta["height_m"],
                     "walks": f"{len(k_rows)} {'straight walks' if straight else 'daily-living bouts'}",
                     "K thesis setup (g)": float(np.mean([r[EXACT_SETUP] for r in k_rows])),
                     "K smoothed (m/s²)": float(np.mean([r[TABLE_SETUP] for r in k_rows])),
                     "thesis K (Table 5.2.1)": np.nan})
    return pd.DataFrame(rows).set_index("who")
