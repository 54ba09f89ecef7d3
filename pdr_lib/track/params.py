"""The tracker's settings (:class:`TrackerParams`): physical units, defaults the thesis's constants
converted.

Units: s, Hz, m/s², m, degrees (headings, cw from north); map x east, y north. Parameters are in
physical units so the tracker works at any rate. The step rules' fields (``smoothing_s`` through
``min_horizontal_range``) configure the chapter-6 detector the tracker uses when it is given none
(:meth:`TrackerParams.chapter6_detector`, :mod:`pdr_lib.steps.chapter6`). Weinberg's K = 0.95 is for
ΔA in g (= 0.537 for ΔA in m/s², D-5.1).
"""

from __future__ import annotations

from dataclasses import dataclass

from pdr_lib.heading.sources import THESIS_WINDOW_S
from pdr_lib.steps.chapter6 import Chapter6Detector

#: The ways a step takes its heading from the heading source's samples (``TrackerParams.step_heading``).
STEP_HEADINGS = ("sample", "step", "stride")


@dataclass(frozen=True)
class TrackerParams:
    """Tracker settings, physical units; defaults are the thesis's constants converted."""

    rate_hz: float = 20.0
    smoothing_s: float = THESIS_WINDOW_S
    min_step_interval_s: float = 0.30  # s; steps come at most ~3 Hz (ch. 2)
    min_swing: float = 0.3  # m/s², fall and rise of the smoothed a_z around a step's minimum (D-6.8)
    min_vertical_range: float = 0.20  # m/s² (D-6.5)
    min_horizontal_range: float = 0.15  # m/s² (D-6.5)
    K: float = 0.95
    K_units: str = "g"
    start_x: float = 0.0
    start_y: float = 0.0
    heading_offset_deg: float = 0.0
    #: Heading change [deg] that halves a step (None: no turn shortening; the thesis had none).
    turn_half_deg: float | None = None
    #: Step features to compute: "model" (those the step-length model reads) or "all" (for refitting
    #: other models on the same steps); the others are NaN in the step events.
    step_features: str = "model"
    #: Each step's heading (:data:`STEP_HEADINGS`): "sample" — the heading source's at the step's
    #: sample; "step" — the circular mean over the step (from the previous step's sample through
    #: its own); "stride" — over the stride ending at it (the two steps' samples).
    step_heading: str = "sample"

    def with_rate(self, rate_hz: float) -> TrackerParams:
        return TrackerParams(**{**self.__dict__, "rate_hz": float(rate_hz)})

    def chapter6_detector(self) -> Chapter6Detector:
        """The chapter-6 step rules with these settings (the tracker's detector when given none)."""
        return Chapter6Detector(self.smoothing_s, self.min_step_interval_s, self.min_swing,
                                self.min_vertical_range, self.min_horizontal_range)
