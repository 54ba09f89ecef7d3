"""Which step detector ``pdr steps`` uses by default, decided by measurement over all of ``data/``.

Every method of :data:`pdr_lib.steps.METHODS` is run on every recording with reference steps
(:func:`pdr_lib.steps.compare.compare`) and summarised per *placement group*:

* ``phones`` — data/oxford, a phone in six placements, two people;
* ``waist`` — data/mobgap, a lower-back IMU, three people (walking bouts);
* ``feet`` — data/gaitmap, shoe-mounted IMUs (the reference is that foot's own steps).

:func:`spread` gives, per group and method, the mean, median and largest |count error| [%] and
the mean F1 — the spread, not just the best figure. :func:`choose` applies notebook 09's rule: in
each group, the method with the smallest mean |count error| on ``data/``. No method is best in every
group (a phone is pocketed and taken out again; a waist recording of daily life has short bouts; a
foot sensor sees both feet), so the default depends on the placement (:func:`placement_of`: the
sidecar's, else inferred from the signal). :data:`DEFAULTS` is chosen across more sets than ``data/``
(``make defaults``, D-0.8): on a phone it is not notebook 09's pick (bouts of 8 count the Oxford
phones closest, but 9 of the 20 steps of a real Sensor Logger walk).
"""

from __future__ import annotations

import pandas as pd

from pdr_lib.steps import METHODS
from pdr_lib.steps.compare import compare

#: The default detector per placement group, of ``pdr steps`` and ``pdr track`` alike (one file, one
#: count): chosen by leave-one-data-set-out over every set of ``make defaults``, never losing to scipy's
#: ``find_peaks`` on a phone set (DEVIATIONS D-0.8; :mod:`pdr_lib.studies.defaults`). Before: band-peaks-bouts
#: (bouts of 8) on a phone for ``pdr steps`` and band-peaks-bouts4 for ``pdr track`` (D-2.8, D-5.8).
DEFAULTS = {"phones": "zero-crossing", "waist": "band-peaks", "feet": "combined"}
GROUPS = {"oxford": "phones", "mobgap": "waist", "gaitmap": "feet"}
#: Words of a sidecar's ``placement`` that put a recording in the waist or feet group.
WAIST_WORDS = ("waist", "lower back", "belt", "pelvis", "sacrum")
FEET_WORDS = ("foot", "shoe", "ankle")


def placement_of(recording):
    """The recording's :class:`~pdr_lib.io.placement.PlacementGuess`: from the sidecar's ``placement``
    (foot words → feet, waist words → waist, any other stated placement → phones), else inferred from
    the signal (:func:`pdr_lib.io.placement.infer_placement`) — the one rule of every command and of
    :func:`pdr_lib.track.step_config.default_config` (D-0.8)."""
    from pdr_lib.io.placement import PlacementGuess, infer_placement

    stated = str(recording.meta.get("placement", "") or "").strip()
    if not stated:
        return infer_placement(recording)
    placement = stated.lower()
    if any(word in placement for word in FEET_WORDS):
        return PlacementGuess("feet", True, stated)
    if any(word in placement for word in WAIST_WORDS):
        return PlacementGuess("waist", True, stated)
    return PlacementGuess("phones", True, stated)


def group_of(recording) -> str:
    """The placement group of a recording (:func:`placement_of`)."""
    return placement_of(recording).group


def method_for(recording) -> str:
    """The default detector for a recording (:data:`DEFAULTS` of its :func:`group_of`)."""
    return DEFAULTS[group_of(recording)]


def comparison(recordings, detectors=None) -> pd.DataFrame:
    """:func:`compare` over every method, with the group and placement of each recording."""
    detectors = detectors or {name: cls() for name, cls in METHODS.items()}
    table = compare(recordings, detectors)
    placements = {r.name: str(r.meta.get("placement", "")) for r in recordings}
    return table.assign(group=table["set"].map(GROUPS), placement=table["recording"].map(placements))


def spread(table: pd.DataFrame, by: str = "group") -> pd.DataFrame:
    """Per ``by`` and method: n, mean / median / max |count error| [%], signed min / max, mean F1."""
    t = table.assign(abs_error_pct=table["count_error_pct"].abs())
    grouped = t.groupby([by, "method"], sort=False)
    return grouped.agg(n=("recording", "size"), mean_abs_error_pct=("abs_error_pct", "mean"),
                       median_abs_error_pct=("abs_error_pct", "median"),
                       max_abs_error_pct=("abs_error_pct", "max"), min_error_pct=("count_error_pct", "min"),
                       max_error_pct=("count_error_pct", "max"), mean_f1=("f1", "mean")).reset_index()


def choose(spread_by_group: pd.DataFrame) -> dict[str, str]:
    """Per group, the method with the smallest mean |count error|."""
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
    wide = spread(table).pivot(index="method", columns="group", values="mean_abs_error_pct")
    wide = wide.loc[list(detectors), list(groups)].reset_index().rename(columns={"method": "variant"})
    wide["worst_pct"] = wide[list(groups)].max(axis=1)
    return wide
