"""Which step detector ``pdr steps`` uses by default, decided by measurement over all of ``data/``.

Every method of :data:`pdr_lib.steps.METHODS` is run on every recording with reference steps and
summarised per *placement group* (the measurement is :mod:`pdr_lib.evaluation.detectors`; this
module keeps what it decided):

* ``phones`` — data/oxford, a phone in six placements, two people;
* ``waist`` — data/mobgap, a lower-back IMU, three people (walking bouts);
* ``feet`` — data/gaitmap, shoe-mounted IMUs (the reference is that foot's own steps).

:func:`pdr_lib.evaluation.detectors.group_spread` gives, per group and method, the mean, median and
largest |count error| [%] and the mean F1 — the spread, not just the best figure.
:func:`pdr_lib.evaluation.detectors.choose` applies notebook 09's rule: in each group, the method
with the smallest mean |count error| on ``data/``. No method is best in every
group (a phone is pocketed and taken out again; a waist recording of daily life has short bouts; a
foot sensor sees both feet), so the default depends on the placement (:func:`placement_of`: the
sidecar's, else inferred from the signal). :data:`DEFAULTS` is chosen across more sets than ``data/``
(``make defaults``, D-0.8): on a phone it is not notebook 09's pick (bouts of 8 count the Oxford
phones closest, but 9 of the 20 steps of a real Sensor Logger walk).
"""

from __future__ import annotations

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
