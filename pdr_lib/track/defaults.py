"""What ``pdr track`` uses when no option says otherwise: the step detector and the walker's height.

The tracker is a composition, step detector × step-length model × heading source
(:mod:`pdr_lib.track.tracker`). Its defaults, chosen by measurement over every recording of ``data/``
with truth (``notebooks/evidence/06_tracker_detectors.ipynb``, DEVIATIONS D-5.8):

* **detector** by the placement (:data:`TRACK_DETECTORS`, the same table as ``pdr steps --method
  auto``: one file, one count): band-peaks at the waist, zero crossing on a phone, the thesis's
  two-axis method on a foot — chosen across every data set of ``make defaults`` (D-0.8). A recording
  that states no placement has it inferred from the signal (:func:`pdr_lib.io.placement.infer_placement`),
  as ``pdr steps`` does; stderr says so. Before D-0.8: chapter6 at the waist and for an unstated
  placement, band-peaks-bouts4 on a phone (D-5.8); ``--detector chapter6`` gives the thesis's rules.
* **model** by the placement (:data:`LENGTH_DEFAULTS`, D-0.8): Zijlstra & Hof's inverted pendulum
  (:data:`pdr_lib.length.models.DEFAULT_MODEL`) at the waist and on a foot, sized by the walker's
  height: ``--height``, else the sidecar's (:func:`height_of`), else 1.70 m; a constant 0.6 m step
  on a phone (the hand does not swing like the trunk: on the hand-held walks the pendulum loses to
  the constant step). ``--model zijlstra-hof`` gives the pendulum on a phone.

The :class:`pdr_lib.track.step_config.StepConfig` these make is
:func:`pdr_lib.track.step_config.default_config` (this module builds no configuration: it is what
``step_config`` asks for the ``"auto"`` detector).

Units: m.
"""

from __future__ import annotations

from pdr_lib.steps.selection import DEFAULTS, group_of

#: Placement group (:func:`placement_group`) → the tracker's default detector: the same table as
#: ``pdr steps``' (one file, one count; D-0.8). Before: chapter6 at the waist, band-peaks-bouts4 on a
#: phone (D-5.8).
TRACK_DETECTORS = DEFAULTS


def placement_group(recording) -> str:
    """``"phones"``, ``"waist"`` or ``"feet"``: the sidecar's placement, else inferred from the signal
    (:func:`pdr_lib.steps.selection.placement_of`, the same rule as ``pdr steps``); no recording → waist."""
    if recording is None:
        return "waist"
    return group_of(recording)


def detector_for(recording) -> str:
    """The tracker's default detector for a recording (``None``: the waist's)."""
    return TRACK_DETECTORS[placement_group(recording)]


#: Placement group → the default step-length model (D-0.8): Zijlstra & Hof's pendulum at the waist
#: (and on a foot, which has no distance truth to choose by); on a phone a constant step of
#: :data:`PHONE_STEP_M` — on the hand-held ms-indoor walks no model of ``pdr_lib.length.models`` beats it.
LENGTH_DEFAULTS = {"waist": "zijlstra-hof", "feet": "zijlstra-hof", "phones": "constant"}
#: The phone's constant step [m] (not scaled by height: the baseline of ``make defaults``).
PHONE_STEP_M = 0.6


def default_model_for(recording, height_m: float | None = None):
    """The uncalibrated step-length model ``pdr track`` uses for ``recording``'s placement."""
    from pdr_lib.length.models import ConstantLength, default_model

    name = LENGTH_DEFAULTS[placement_group(recording)]
    if name == "constant":
        return ConstantLength(PHONE_STEP_M)
    return default_model(name, height_m)


def height_of(meta: dict) -> tuple[float | None, str]:
    """The walker's height [m] from a sidecar, and where it came from (``None, "none"`` if unknown).

    Read from ``height_m`` (written by ``pdr simulate``), ``participant.height_m`` (the mobgap
    converter), or — for simulated walks written before ``height_m`` was added — the simulator's
    leg length ``leg_m`` divided by its leg/height ratio.
    """
    value = meta.get("height_m")
    if _plausible(value):
        return float(value), "sidecar height_m"
    person = meta.get("participant")
    if isinstance(person, dict) and _plausible(person.get("height_m")):
        return float(person["height_m"]), "sidecar participant.height_m"
    if meta.get("source") == "simulated" and isinstance(meta.get("leg_m"), (int, float)):
        from pdr_lib.simulate.walker import LEG_PER_HEIGHT

        height = float(meta["leg_m"]) / LEG_PER_HEIGHT
        if _plausible(height):
            return height, "sidecar leg_m / 0.53"
    return None, "none"


def _plausible(value) -> bool:
    # The range --height accepts; anything else in a sidecar is ignored, not trusted.
    return isinstance(value, (int, float)) and not isinstance(value, bool) and 0.5 <= float(value) <= 2.6
