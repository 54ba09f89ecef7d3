"""Step detection: one interface (:mod:`pdr_lib.steps.base`), five methods of thesis ch. 2.

``DETECTORS`` maps the command-line names to the detector classes; each is built with its
defaults by ``DETECTORS[name]()`` and configured in physical units (s, Hz, m/s²)::

    from pdr_lib.steps import DETECTORS
    events = DETECTORS["peak"]().detect(recording)          # StepEvents: times [s], a_max, a_min, duration
    stream = DETECTORS["peak"]().stream(fs=100.0, vertical="auto")
    for chunk in chunks: steps = stream.update(chunk)      # chunk: (n, 3) raw accelerations
"""

from __future__ import annotations

from pdr_lib.steps.band_peaks import BandPeakBoutDetector, BandPeakDetector, BandPeakShortBoutDetector
from pdr_lib.steps.base import Step, StepDetector, StepEvents, StepStream
from pdr_lib.steps.chapter6 import Chapter6Detector
from pdr_lib.steps.combined import CombinedDetector
from pdr_lib.steps.pan_tompkins import PanTompkinsDetector
from pdr_lib.steps.peak import PeakDetector
from pdr_lib.steps.template import TemplateDetector
from pdr_lib.steps.zero_crossing import ZeroCrossingDetector

#: Command-line name → detector class (thesis sections 2.1–2.5, in order).
DETECTORS: dict[str, type[StepDetector]] = {
    "peak": PeakDetector,
    "zero-crossing": ZeroCrossingDetector,
    "pan-tompkins": PanTompkinsDetector,
    "template": TemplateDetector,
    "combined": CombinedDetector,
}
#: The thesis section of each method.
SECTIONS = {"peak": "2.1", "zero-crossing": "2.2", "pan-tompkins": "2.3", "template": "2.4",
            "combined": "2.5"}
#: Every method ``pdr steps`` offers: the thesis's five and a modern one (not in the thesis).
METHODS: dict[str, type[StepDetector]] = {**DETECTORS, "band-peaks": BandPeakDetector,
                                          "band-peaks-bouts": BandPeakBoutDetector}
#: Where each method comes from.
ORIGINS = {**{name: f"thesis {section}" for name, section in SECTIONS.items()},
           "band-peaks": "modern baseline, not in the thesis",
           "band-peaks-bouts": "band-peaks inside walking bouts of >= 8 steps, not in the thesis"}
#: Detectors only the tracker offers (``pdr track --detector``, besides its chapter-6 rules): not
#: among ``pdr steps``' methods, which are judged on the count alone (D-2.8, D-5.8).
TRACKER_METHODS: dict[str, type[StepDetector]] = {"band-peaks-bouts4": BandPeakShortBoutDetector}
ORIGINS["band-peaks-bouts4"] = "band-peaks inside walking bouts of >= 4 steps, not in the thesis"
#: The tracker's own rules (``pdr track --detector chapter6``, its default before D-0.8), built by the
#: tracker from its settings (:meth:`pdr_lib.track.params.TrackerParams.chapter6_detector`).
ORIGINS[Chapter6Detector.name] = "thesis 6.2, the tracker's step rules (corrected, D-6.1-D-6.8)"

__all__ = ["DETECTORS", "METHODS", "ORIGINS", "SECTIONS", "TRACKER_METHODS", "BandPeakBoutDetector",
           "BandPeakDetector", "BandPeakShortBoutDetector", "Chapter6Detector",
           "Step", "StepDetector", "StepEvents", "StepStream", "CombinedDetector", "PanTompkinsDetector",
           "PeakDetector", "TemplateDetector", "ZeroCrossingDetector"]
