"""What ``pdr track`` uses when no option says otherwise: the step detector and the walker's height.

The tracker is a composition, step detector × step-length model × heading source
(:mod:`pdr_lib.tracker`). Its defaults, chosen by measurement over every recording of ``data/``
with truth (``notebooks/05_step_length.ipynb`` §5, DEVIATIONS D-5.8):

* **detector** by the placement the sidecar states (:data:`TRACK_DETECTORS`): the tracker's own
  chapter-6 rules at the waist (best distance end to end on the real mobgap walks and on the
  simulated route), band-peaks inside walking bouts of ≥ 4 steps for a phone (``band-peaks-bouts4``:
  of the detectors counting the Oxford phones within 1 %, the best positions on the hand-held
  ms-indoor walks; bouts of 8 count closer but drop the short walks between pauses), the thesis's
  two-axis method on a foot (the only one counting a foot's steps). A recording that states no
  placement is taken as the thesis's belt (``pdr record`` writes none), so it gets the chapter-6
  rules. This table differs from ``pdr steps --method auto``'s (:mod:`pdr_lib.steps.selection`):
  at the waist band-peaks counts closest, but its steps give worse distances; on a phone bouts of
  8 count closest, but leave short legs between pauses without a step (D-5.8).
* **model** Zijlstra & Hof's inverted pendulum (:data:`pdr_lib.step_length.DEFAULT_MODEL`), sized
  by the walker's height: ``--height``, else the sidecar's (:func:`height_of`), else 1.70 m.

Units: m.
"""

from __future__ import annotations

from .steps.selection import group_of

#: Placement group (:func:`placement_group`) → the tracker's default detector (measured, D-5.8).
TRACK_DETECTORS = {"phones": "band-peaks-bouts4", "waist": "chapter6", "feet": "combined"}


def placement_group(recording) -> str:
    """``"phones"``, ``"waist"`` or ``"feet"`` from the sidecar's placement; none stated → waist."""
    if recording is None or not str(recording.meta.get("placement", "")).strip():
        return "waist"
    return group_of(recording)


def detector_for(recording) -> str:
    """The tracker's default detector for a recording (``None``: the thesis's belt, chapter6)."""
    return TRACK_DETECTORS[placement_group(recording)]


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
        from .simulate.walker import LEG_PER_HEIGHT

        height = float(meta["leg_m"]) / LEG_PER_HEIGHT
        if _plausible(height):
            return height, "sidecar leg_m / 0.53"
    return None, "none"


def _plausible(value) -> bool:
    # The range --height accepts; anything else in a sidecar is ignored, not trusted.
    return isinstance(value, (int, float)) and not isinstance(value, bool) and 0.5 <= float(value) <= 2.6


def default_config(recording, height_m: float | None = None):
    """The :class:`pdr_lib.step_profile.StepConfig` ``pdr track`` uses with no step options."""
    from .step_length import DEFAULT_MODEL, default_model
    from .step_profile import StepConfig

    height = height_m if height_m is not None else height_of(recording.meta)[0]
    return StepConfig(default_model(DEFAULT_MODEL, height), detector_for(recording))
