"""How good was the answer? Accuracy of ``pdr steps`` and ``pdr track`` whenever a recording carries truth.

Units: s, m, %; map x east, y north. The scoring itself lives in :mod:`pdr_lib.evaluation.steps` (steps:
lag removed, one-to-one matching within 0.2 s, F1; in each recording's reference scope) and
:mod:`pdr_lib.evaluation.track` (checkpoint errors of thesis Table 6.3.3, distance inside walking
bouts); this module only decides which of them a recording's sidecar allows and words the result.

Placement: the four waist methods (thesis 2.1–2.4) expect the vertical bounce of the trunk, the
combined 2-axis method (2.5) the swing and impact of a foot. Used off its placement a method still
runs, and says so; how far off it is on the shipped recordings (the step-detector comparison of
notebook 02) is D-6.11.
"""

from __future__ import annotations

import numpy as np

#: Where each detector is meant to be worn (thesis ch. 2).
METHOD_PLACEMENT = {"peak": "waist", "zero-crossing": "waist", "pan-tompkins": "waist",
                    "template": "waist", "combined": "foot",
                    # the modern detectors (not in the thesis) also count the trunk's bounce
                    "band-peaks": "waist", "band-peaks-bouts": "waist", "band-peaks-bouts4": "waist"}
#: Words of the sidecar's ``placement`` that mean the sensor is on a foot.
FOOT_WORDS = ("foot", "shoe", "ankle")
#: A track "starts at checkpoint 1" when its start is within this distance of it [m].
START_TOLERANCE_M = 1.0

SCOPE_WORDS = {"bouts": "inside the reference walking bouts", "span": "from the first to the last "
               "reference step", "file": "over the whole file"}


def worn_on(meta: dict) -> str | None:
    """``"foot"``, ``"body"`` (waist, pocket, hand…) or ``None`` when the sidecar does not say."""
    placement = str(meta.get("placement", "")).lower()
    if not placement:
        return None
    return "foot" if any(word in placement for word in FOOT_WORDS) else "body"


def placement_warning(method: str, meta: dict) -> str | None:
    """One line when ``method`` runs on a recording worn where the method is not meant to be."""
    worn, meant = worn_on(meta), METHOD_PLACEMENT.get(method)
    if worn is None or meant is None:
        return None
    if meant == "waist" and worn == "foot":
        return (f"{method} is a waist method and this sensor is on a foot ({meta['placement']}); "
                "--method combined is the foot method (thesis 2.5)")
    if meant == "foot" and worn == "body":
        return (f"combined is a foot method and this sensor is not on a foot ({meta['placement']}); "
                "the waist methods (peak, zero-crossing, pan-tompkins, template) fit it")
    return None


def track_placement_warning(meta: dict) -> str | None:
    """The tracker finds steps like the waist methods: say so on a foot recording."""
    if worn_on(meta) != "foot":
        return None
    return (f"the tracker detects steps at the waist (the vertical bounce of the trunk) and this sensor is "
            f"on a foot ({meta['placement']}); its steps and lengths do not mean what they mean at the waist")


def phone_step_length_caveat(recording, sizing: dict | None) -> str | None:
    """One line when an uncalibrated model sized the steps of a phone (hand, pocket, bag…): the
    models describe the trunk's bounce at the waist (ch. 5), which a hand or a pocket passes on
    damped or amplified. Measured on the hand-held ms-indoor walks (the only phone walks with a
    length truth), a scale fitted on the others barely improves a held-out walk, so no separate
    phone model is used (the numbers: D-9.6)."""
    from pdr_lib.track.defaults import placement_group

    if sizing is None or placement_group(recording) != "phones":
        return None
    if sizing["model"] == "constant":  # the phone's default since D-0.8: no model, one length
        length = sizing.get("params", {}).get("length_m", 0.6)
        return (f"step lengths: one {length:g} m a step, uncalibrated, on a phone "
                f"({recording.meta.get('placement')}): on the 13 hand-held ms-indoor walks it was 15.4 % "
                "off (the waist's pendulum model 18.2 %, D-0.8); pdr calibrate steps fits it to this person "
                "and phone")
    return (f"step lengths by {sizing['model']}, a model of the trunk's bounce at the waist, uncalibrated "
            f"on a phone ({recording.meta.get('placement')}): on 13 hand-held walks it was +9 % (−24…+38 % "
            "per walk); pdr calibrate steps fits it to this person and phone")


def steps_accuracy(times, recording) -> dict | None:
    """Reference count, detected count, count error, precision/recall/F1 and lag; ``None`` without truth."""
    if not recording.truth.get("step_times"):
        return None
    from pdr_lib.evaluation.steps import (  # imported when needed: pdr --help stays light
        reference_scope,
        score_in_bouts,
    )

    scope, bouts = reference_scope(recording)
    match = score_in_bouts(np.asarray(times, float), bouts)
    return {"scope": scope, "reference_steps": match.n_reference, "detected_in_scope": match.n_detected,
            "count_error": match.n_detected - match.n_reference,
            "count_error_pct": _round(match.count_error_percent, 2), "precision": _round(match.precision, 4),
            "recall": _round(match.recall, 4), "f1": _round(match.f1, 4), "lag_s": _round(match.lag_s, 4)}


def steps_lines(accuracy: dict) -> list[str]:
    a = accuracy
    count = (f"  reference: {a['reference_steps']} steps {SCOPE_WORDS[a['scope']]}; detected there "
             f"{a['detected_in_scope']} ({a['count_error']:+d}, {_pct(a['count_error_pct'])})")
    if not a["detected_in_scope"]:  # precision is 0 / 0: say why instead of a number
        return [count, f"  F1 {_three(a['f1'])}: no step detected there (precision undefined, recall "
                       f"{_three(a['recall'])})"]
    scores = f"precision {_three(a['precision'])}, recall {_three(a['recall'])}"
    return [count, f"  F1 {_three(a['f1'])} ({scores}; matched within 0.2 s after removing the method's lag"
                   f" of {a['lag_s']:+.3f} s)"]


def _three(value) -> str:
    """A score to three decimals; "undefined" where it is 0 / 0 (None in ``--json``)."""
    return "undefined" if value is None else f"{value:.3f}"


def _pct(value) -> str:
    """A signed percentage to one decimal; "undefined" where there is none."""
    return "undefined" if value is None else f"{value:+.1f} %"


def track_accuracy(result, recording) -> dict | None:
    """Reference steps and the count error; true distance and its error; checkpoint errors (Table
    6.3.3); ``None`` when there is no truth."""
    from pdr_lib.evaluation.track import bout_distances, checkpoint_errors, distance_error

    truth = recording.truth
    report: dict = {}
    times = result.steps["t"].to_numpy(float) if "t" in result.steps else np.empty(0)
    steps = steps_accuracy(times, recording)
    if steps is not None:  # the same scoring as ``pdr steps``: the tracker's steps against the reference
        report["steps"] = steps
    bouts = [b for b in truth.get("walking_bouts", []) if "length_m" in b]
    if bouts:
        inside = bout_distances(result.steps, bouts)
        report["bouts"] = {"n": len(bouts), **_rounded(distance_error(inside.estimated_m.sum(),
                                                                      inside.true_m.sum()))}
    elif "distance_m" in truth:
        report["distance"] = _rounded(distance_error(result.distance_m, truth["distance_m"]))
    checkpoints = truth.get("checkpoints") or []
    if checkpoints:
        first = checkpoints[0]
        track, moved_m, offset = scored_track(result.track, checkpoints)
        if track is not None:
            table = checkpoint_errors(track, checkpoints)
            if moved_m > START_TOLERANCE_M:
                report["scored_from"] = {"point": 1, "t": _round(first["t"], 3),
                                         "moved_m": _round(moved_m, 3)}
            report["checkpoints"] = [
                {"point": int(r.point), "t": _round(r.t, 3),
                 "true": [_round(r.true_x, 3), _round(r.true_y, 3)],
                 "estimate": [_round(r.est_x, 3), _round(r.est_y, 3)], "error_m": _round(r.error_m, 3),
                 "error_pct": _round(r.error_pct, 2)} for r in table.itertuples()]
        else:
            report["checkpoints_skipped"] = {"n": len(checkpoints), "first": [first["x"], first["y"]],
                                             "start_offset_m": _round(offset, 3)}
    return report or None


def scored_track(track, checkpoints) -> tuple[np.ndarray | None, float, float]:
    """The track the accuracy report scores, how far it was moved [m], and the start's offset [m].

    Accuracy starts where the truth starts (:func:`pdr_lib.evaluation.walks.from_the_truth_start`, as ``pdr
    evaluate``): a first checkpoint passed after the track's start moves the track onto it at its
    time. A first checkpoint at (or before) the start that lies more than :data:`START_TOLERANCE_M`
    from the start is not scored (``None``): the start is the user's (``--start``) and it is wrong."""
    from pdr_lib.evaluation.walks import from_the_truth_start

    track = np.asarray(track, float)
    moved, moved_m = from_the_truth_start(track, checkpoints)
    first = checkpoints[0]
    offset = float(np.hypot(track[0, 1] - first["x"], track[0, 2] - first["y"]))
    if moved_m <= START_TOLERANCE_M:
        return track, 0.0, offset
    if first["t"] > track[0, 0]:
        return moved, moved_m, offset
    return None, moved_m, offset


def track_lines(accuracy: dict) -> list[str]:
    lines = steps_lines(accuracy["steps"])[:1] if "steps" in accuracy else []
    if "distance" in accuracy:
        d = accuracy["distance"]
        lines.append(f"  true distance {d['true_m']:.2f} m: estimated {d['estimated_m']:.2f} m "
                     f"({d['error_m']:+.2f} m, {_pct(d['error_pct'])})")
    if "bouts" in accuracy:
        b = accuracy["bouts"]
        lines.append(f"  inside the {b['n']} reference walking bouts: {b['estimated_m']:.2f} m for "
                     f"{b['true_m']:.2f} m ({b['error_m']:+.2f} m, {_pct(b['error_pct'])})")
    if "checkpoints" in accuracy:
        lines.append("  checkpoint errors (estimate after the last step completed when the walker passed):")
        if "scored_from" in accuracy:
            s = accuracy["scored_from"]
            lines.append(f"    scored from checkpoint 1, passed at t = {s['t']:.2f} s: the track moved "
                         f"{s['moved_m']:.2f} m onto it there, as pdr evaluate does")
        for c in accuracy["checkpoints"]:
            # no share where nothing was walked yet (a point passed again at once): undefined, not 0 / 0
            share = "" if c["point"] == 1 or c["error_pct"] is None else \
                f", {c['error_pct']:.1f} % of the distance walked"
            lines.append(f"    {c['point']}: t = {c['t']:7.2f} s  "
                         f"true ({c['true'][0]:.2f}, {c['true'][1]:.2f})"
                         f"  estimate ({c['estimate'][0]:.2f}, {c['estimate'][1]:.2f})  error "
                         f"{c['error_m']:.2f} m{share}")
    if "checkpoints_skipped" in accuracy:
        s = accuracy["checkpoints_skipped"]
        lines.append(f"  {s['n']} checkpoints in the truth, not scored: the track starts "
                     f"{s['start_offset_m']:.1f} m "
                     f"from checkpoint 1; --start {s['first'][0]},{s['first'][1]} scores them")
    return lines


def _round(value, digits):
    value = float(value)
    return None if not np.isfinite(value) else round(value, digits)


def _rounded(values: dict, digits: int = 4) -> dict:
    return {k: _round(v, digits) for k, v in values.items()}
