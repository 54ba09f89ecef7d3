"""Choosing a recording's heading source, calibration and declination (thesis ch. 4, for ``pdr track``).

Units: degrees (declination east positive), µT. Each choice says where it came from, so the command
line can report it (stderr and ``--json``):

* **source** (``heading="auto"``): gyro + magnetometer, smoothed forward and backward
  (``fused-smoothed``: a recording is a finished walk) when the recording has ``gx..gz`` and
  ``mx..mz``; else the magnetometer when a hard/soft-iron calibration is available
  for it; else the compass column; else the uncalibrated magnetometer (DEVIATIONS.md D-4.6 gives
  the measurements behind this order);
* **calibration** (``calibration="auto"``): the profile's ``compass`` section when given, else a
  self-calibration from the walk (:func:`pdr_lib.magcal.self_calibration`; a walk of more than
  262,144 samples from an evenly spaced subset of at most 65,536, DEVIATIONS.md D-6.19) unless the
  sidecar says the magnetometer is already calibrated (phones), else none;
* **declination**: an explicit value, else IGRF at ``lat, lon, date`` (options or the sidecar's
  ``place``), else the sidecar's ``declination_deg``, else 0;
* **field** (for the fused source's disturbance test): IGRF at the place when known, else the
  sidecar's ``geomagnetic_field`` (simulated walks), else learned from the walk.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from .geomag import Field, field_at, place_of
from .heading import BATCH_ONLY, SOURCES, source_for
from .magcal import Calibration, CalibrationError, self_calibration
from .recording import Recording, ensure_uniform


@dataclass
class HeadingSetup:
    name: str
    declination_deg: float
    declination_from: str
    calibration: Calibration | None = None
    calibration_from: str = "none"
    field: Field | None = None
    field_from: str = "learned from the walk"

    def source(self, recording: Recording, window_s=None):
        """The chosen source for ``recording`` (a batch-only one fitted on it, made uniform as the
        tracker makes it: the same samples in the same order)."""
        options = {} if window_s is None else {"window_s": window_s}
        calibration = self.calibration if self.name in ("fused", "fused-smoothed", "magnetometer") else None
        field = self.field if self.name in ("fused", "fused-smoothed") else None
        if self.name in BATCH_ONLY:
            uniform = ensure_uniform(recording)
            samples = {c: uniform.samples[c].to_numpy(float) for c in uniform.samples.columns}
            return source_for(uniform.samples.columns, uniform.rate_hz, self.declination_deg,
                              prefer=self.name, calibration=calibration, field=field, samples=samples,
                              **options)
        return source_for(recording.samples.columns, recording.rate_hz, self.declination_deg,
                          prefer=self.name, calibration=calibration, field=field, **options)

    def summary(self) -> dict:
        return {"source": self.name, "declination_deg": round(self.declination_deg, 4),
                "declination_from": self.declination_from, "calibration": self.calibration_from,
                "field": self.field_from}


def _precalibrated(meta: dict) -> bool:
    """The sidecar's ``units.mag`` says the magnetometer is calibrated ("uT (Android-calibrated)"),
    and not that it is not ("as recorded (uncalibrated, …)", "not calibrated", "raw")."""
    units = meta.get("units", {})
    text = str(units.get("mag", "")).lower() if isinstance(units, dict) else ""
    if re.search(r"uncalibrated|un-calibrated|not calibrated|non-calibrated|\braw\b", text):
        return False
    return "calibrated" in text


def setup_heading(recording: Recording, heading: str = "auto", calibration: str = "auto",
                  profile: dict | None = None, place: tuple | None = None,
                  declination_deg: float | None = None) -> HeadingSetup:
    """The heading choices for ``recording`` (see the module docstring); ``place`` is (lat, lon, date).

    Raises ValueError when ``heading`` names a source whose columns the recording lacks."""
    meta = recording.meta
    columns = set(recording.samples.columns)
    place = place or place_of(meta)
    model = field_at(*place) if place else None
    if declination_deg is not None:
        declination, declination_from = float(declination_deg), "option"
    elif model is not None:
        declination, declination_from = model.declination_deg, f"IGRF at {place[0]}, {place[1]} on {place[2]}"
    elif "declination_deg" in meta:
        declination, declination_from = float(meta["declination_deg"]), "sidecar"
    else:
        declination, declination_from = 0.0, "not known, 0 assumed: give --declination or --lat/--lon/--date"
    setup = HeadingSetup("compass", declination, declination_from)
    if model is not None:
        setup.field, setup.field_from = model, "IGRF"
    elif isinstance(meta.get("geomagnetic_field"), dict):
        g = meta["geomagnetic_field"]
        setup.field = Field(float(g.get("declination_deg", declination)), float(g["inclination_deg"]),
                            float(g["intensity_uT"]), 0.0)
        setup.field_from = "sidecar"
    has_mag = {"mx", "my", "mz"} <= columns
    if has_mag and calibration != "none":
        section = (profile or {}).get("compass")
        if section and calibration in ("auto", "profile"):
            setup.calibration, setup.calibration_from = Calibration.from_dict(section), "profile"
        elif calibration == "self" or (calibration == "auto" and not _precalibrated(meta)):
            try:
                setup.calibration = self_calibration(recording)
                setup.calibration_from = f"self ({setup.calibration.method} fit of the walk)"
            except CalibrationError as error:
                setup.calibration_from = f"none (self-calibration: {error})"
        elif calibration == "auto":
            setup.calibration_from = "none (sidecar: magnetometer already calibrated)"
    if heading != "auto":
        if heading not in SOURCES:
            raise ValueError(f"heading source must be one of auto, {', '.join(SOURCES)}; got {heading!r}")
        missing = [c for c in SOURCES[heading] if c not in columns]
        if missing:
            raise ValueError(f"--heading {heading} needs the column(s) {', '.join(missing)}, "
                             "which the recording lacks")
        setup.name = heading
    elif has_mag and {"gx", "gy", "gz"} <= columns:
        setup.name = "fused-smoothed"  # a finished recording: smoothed beats causal (D-4.7)
    elif has_mag and (setup.calibration is not None or "heading" not in columns):
        setup.name = "magnetometer"
    elif "heading" in columns:
        setup.name = "compass"
    else:
        raise ValueError("no heading: the recording has neither a 'heading' column nor 'mx, my, mz'")
    if setup.name == "compass":  # the compass column is the device's own heading: nothing to calibrate
        setup.calibration, setup.calibration_from = None, "none (compass column)"
    return setup
