"""Choosing a recording's heading source, calibration and declination (thesis ch. 4): the one rule
that ``pdr track``, ``pdr evaluate`` and the library's ``track(recording)`` all use.

Units: degrees (declination east positive), µT, s. Each choice says where it came from and why, so
the command line can report it (one stderr line, and ``--json``):

* **magnetometer fault** (:func:`magnetometer_fault`): a dead (|B| ≈ 0 or not finite), constant or
  saturated magnetometer is left out of every source, and the reason is reported;
* **calibration** (``calibration="auto"``): the profile's ``compass`` section when given, else a
  self-calibration from the walk (:func:`pdr_lib.heading.magcal.self_calibration`; a walk of more than
  262,144 samples from an evenly spaced subset of at most 65,536, docs/deviations/ch6.md D-6.19) unless the
  sidecar says the magnetometer is already calibrated (phones) — and a self-calibration is *kept only
  when it earns its place on the walk* (:func:`calibration_test`): the levelled field's magnitude
  spread must shrink and, with a gyroscope, the heading's changes over 5 s and the heading over the
  whole walk (the gyroscope's start and bias removed) must both agree better with the gyroscope's,
  and without one the walk must dwell in enough directions to determine the fit (no arc of
  :data:`MAX_EMPTY_ARC_DEG` unsampled, D-4.11: a walk there and back does not); otherwise it is
  refused and the reason is reported (``calibration="self"`` too: it fits the walk even when the
  sidecar says the magnetometer is calibrated, and the test still decides);
* **source** (``heading="auto"``): :data:`pdr_lib.heading.sources.AUTO_ORDER`, moved by the evidence in the
  recording (:func:`choose_source`, docs/deviations/ch4.md D-4.6, D-4.9): with a gyroscope and a magnetometer,
  the recording's own heading column when the magnetometer's heading changes disagree with the
  gyroscope's turns more than twice as much as the column's (the magnetometer is suspect: an
  uncorrected hard iron), else gyro + magnetometer smoothed forward and backward (``fused-smoothed``:
  a recording is a finished walk) when it lies within 30° of the magnetometer over the walk, else the
  magnetometer; without a gyroscope the calibrated magnetometer, else the compass column, else the
  uncalibrated magnetometer; with no usable magnetometer the compass column, else the gyroscope alone
  relative to the start (``gyro``);
* **declination**: an explicit value, else IGRF at ``lat, lon, date`` (options or the sidecar's
  ``place``), else the sidecar's ``declination_deg``, else 0;
* **field** (for the fused source's disturbance test before it has learned the walk's): IGRF at the
  place when known, else the sidecar's ``geomagnetic_field`` (simulated walks), else the walk's first.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from dataclasses import field as dataclass_field

import numpy as np

from pdr_lib.conventions import wrap_degrees_signed
from pdr_lib.heading.circular import circular_mean_deg, unwrap_deg
from pdr_lib.heading.fusion import SmoothedFusedHeading
from pdr_lib.heading.geomag import Field, field_at, place_of
from pdr_lib.heading.magcal import (
    DWELL_S,
    SECTOR_DEG,
    Calibration,
    CalibrationError,
    dwelt_coverage,
    heading_of,
    self_calibration,
    subsample_stride,
    walk_points,
)
from pdr_lib.heading.sources import (
    BATCH_ONLY,
    THESIS_WINDOW_S,
    CompassHeading,
    GyroHeading,
    MagnetometerHeading,
    check_source_columns,
    source_for,
)
from pdr_lib.io.recording import Recording, ensure_uniform

#: A candidate is refused when it lies farther than this from the magnetometer over the walk [deg]
#: (the circular median of the difference): another frame, or a filter gone wrong.
MAX_OFFSET_DEG = 30.0
#: Heading changes are compared with the gyroscope's turns over windows of this length [s].
TURN_WINDOW_S = 5.0
#: The magnetometer is suspect (an uncorrected hard iron, a disturbed walk) when both its heading
#: changes (:func:`turn_disagreement`) and its heading over the walk (:func:`drift_disagreement`)
#: disagree with the gyroscope's more than this many times as much as the heading column's.
SUSPECT_FACTOR = 2.0
#: A self-calibration must shrink the levelled field's magnitude spread (std/mean) by this fraction:
#: any shrinking (on the simulated walks the spread is mostly disturbances, and a calibration that
#: helps the heading by 2.5° shrinks it by 2-4 %, D-4.9).
MIN_SPREAD_GAIN = 0.0
#: Without a gyroscope a self-calibration is refused when the calibrated field's azimuth leaves an
#: arc this wide or wider with no sector the walk dwells in (:func:`pdr_lib.heading.magcal.dwelt_coverage`):
#: a third of the circle unsampled — a walk there and back samples two opposite arcs, and any circle
#: (ellipse) through them fits, so the spread test, judged on the points the fit minimised, cannot
#: refuse it (D-4.11).
MAX_EMPTY_ARC_DEG = 120.0
#: Whether the coverage test also applies with a gyroscope (whose turn tests judge the fit already).
COVERAGE_WITH_GYRO = False


@dataclass
class HeadingSetup:
    name: str
    declination_deg: float
    declination_from: str
    calibration: Calibration | None = None
    calibration_from: str = "none"
    field: Field | None = None
    field_from: str = "learned from the walk"
    #: Why this source (one line for stderr), and the evidence weighed (for ``--json``).
    reason: str = "asked for"
    evidence: dict = dataclass_field(default_factory=dict)
    start_deg: float = 0.0
    _fitted: object = dataclass_field(default=None, repr=False)

    def source(self, recording: Recording, window_s=None):
        """The chosen source for ``recording`` (a batch-only one fitted on it, made uniform as the
        tracker makes it: the same samples in the same order)."""
        if self._fitted is not None and window_s is None:  # the one the evidence was weighed on
            source, self._fitted = self._fitted, None
            source.reset()
            return source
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
                          prefer=self.name, calibration=calibration, field=field, start_deg=self.start_deg,
                          **options)

    def summary(self) -> dict:
        return {"source": self.name, "declination_deg": round(self.declination_deg, 4),
                "declination_from": self.declination_from, "calibration": self.calibration_from,
                "field": self.field_from, "reason": self.reason,
                "evidence": {k: round(v, 3) if isinstance(v, float) else v for k, v in self.evidence.items()}}


def magnetometer_fault(samples) -> str | None:
    """Why the magnetometer ``mx, my, mz`` of ``samples`` (a DataFrame or mapping) cannot give a
    heading, or None: *dead* — not finite, or |B| below 1 µT at the median (the Earth's field is
    22-67 µT); *constant* — no axis moves by 0.1 µT over the recording (a sensor that does not update);
    *saturated* — one axis sits at its extreme value in 5 % of the samples or more (clipped)."""
    mag = np.column_stack([np.asarray(samples[c], dtype=float) for c in ("mx", "my", "mz")])
    if len(mag) == 0:
        return "dead (no samples)"
    finite = np.isfinite(mag).all(axis=1)
    if finite.mean() < 0.5:
        return f"dead ({100 * (1 - finite.mean()):.0f} % of its samples are not numbers)"
    mag = mag[finite]
    magnitude = float(np.median(np.linalg.norm(mag, axis=1)))
    if magnitude < 1.0:
        return f"dead (median |B| {magnitude:.2g} µT; the Earth's field is 22-67 µT)"
    span = np.ptp(mag, axis=0)
    if len(mag) > 1 and span.max() < 0.1:
        return f"constant (no axis changes by 0.1 µT over {len(mag)} samples)"
    for axis, name in enumerate(("mx", "my", "mz")):
        values = mag[:, axis]
        for extreme in (values.max(), values.min()):
            share = float(np.mean(values == extreme))
            if share >= 0.05 and len(values) >= 20:
                return f"saturated ({name} sits at {extreme:g} in {100 * share:.0f} % of the samples)"
    return None


def gyro_turns(columns, rate_hz: float) -> np.ndarray:
    """The gyroscope's integrated turn [deg, clockwise from above, unwrapped] at each sample."""
    return unwrap_deg(GyroHeading(rate_hz).update(columns))


def turn_disagreement(heading_deg, turns_deg, rate_hz: float, window_s: float = TURN_WINDOW_S) -> float:
    """The median |change of ``heading_deg`` − change of the gyroscope's ``turns_deg``| [deg] over
    consecutive windows of ``window_s``: how well a heading's turns agree with the gyroscope's (a
    disturbance, a wrong calibration, a heading in another frame all disagree; a gyro bias adds the
    same to every candidate)."""
    step = max(1, int(round(window_s * rate_hz)))
    h = unwrap_deg(heading_deg)
    ends = np.arange(0, len(h), step)
    if len(ends) < 2:
        return float("nan")
    return float(np.median(np.abs(np.diff(h[ends]) - np.diff(np.asarray(turns_deg)[ends]))))


def drift_disagreement(heading_deg, turns_deg, t) -> float:
    """The median |``heading_deg`` − gyroscope's ``turns_deg`` − a line in time ``t``| [deg]: how well
    a heading agrees with the gyroscope's over the whole walk, the gyroscope's unknown start and
    constant bias removed by the line (least squares on the unwrapped difference; the residual
    wrapped to ±180°). A calibration's error depends on the heading itself (once per turn for a hard
    iron, twice for a soft one), so it shows over the walk's turns and not in the changes over a few
    seconds of straight walking that :func:`turn_disagreement` weighs."""
    difference = unwrap_deg(np.asarray(heading_deg, dtype=float) - np.asarray(turns_deg))
    t = np.asarray(t, dtype=float)
    if len(t) < 3 or not np.ptp(t) > 0:
        return float("nan")
    design = np.column_stack([np.ones_like(t), t - t[0]])
    line, *_ = np.linalg.lstsq(design, difference, rcond=None)
    return float(np.median(np.abs(wrap_degrees_signed(difference - design @ line))))


def offset_deg(heading_deg, reference_deg) -> float:
    """|circular median of ``heading − reference``| [deg]: how far apart two headings lie over a walk."""
    difference = wrap_degrees_signed(np.asarray(heading_deg) - np.asarray(reference_deg))
    mean = circular_mean_deg(difference)
    # The median of the differences around their circular mean (robust to a disturbed stretch).
    around = wrap_degrees_signed(difference - mean)
    return abs(float(wrap_degrees_signed(mean + np.median(around))))


def _spread(points) -> float:
    radius = np.linalg.norm(points, axis=1)
    return float(radius.std() / radius.mean())


def calibration_test(recording: Recording, calibration: Calibration, columns=None, turns=None):
    """Whether a self-calibration earns its place on the walk: ``(kept, reason, evidence)``.

    The levelled field's magnitude spread (std/mean) must shrink by :data:`MIN_SPREAD_GAIN`, and with
    a gyroscope (``turns``, :func:`gyro_turns`) the calibrated heading must agree better with the
    gyroscope than the uncalibrated heading does, both in its changes over :data:`TURN_WINDOW_S`
    windows (:func:`turn_disagreement`) and over the whole walk (:func:`drift_disagreement`: the
    heading-dependent error a wrong fit leaves, D-4.9); without a gyroscope (or with
    :data:`COVERAGE_WITH_GYRO`) the calibrated field must leave no arc of :data:`MAX_EMPTY_ARC_DEG`
    of azimuth without a sector the walk dwells in (:func:`pdr_lib.heading.magcal.dwelt_coverage`,
    D-4.11). A long walk is judged on the evenly spaced
    samples its self-calibration was fitted on (D-6.19)."""
    stride = subsample_stride(len(recording.samples))
    points = walk_points(recording, stride=stride)
    corrected = calibration.apply(points) if calibration.dims == 2 else None
    if corrected is None:
        return True, "", {}
    before, after = _spread(points), _spread(corrected)
    evidence = {"spread_before_pct": 100 * before, "spread_after_pct": 100 * after}
    if not after < (1.0 - MIN_SPREAD_GAIN) * before:
        return False, (f"refused: the field's magnitude spread {100 * before:.1f} % -> {100 * after:.1f} % "
                       "does not shrink"), evidence
    if turns is None or COVERAGE_WITH_GYRO:
        sectors, empty = dwelt_coverage(corrected, recording.rate_hz / stride)
        evidence.update(coverage_sectors=sectors, empty_arc_deg=empty)
        if empty >= MAX_EMPTY_ARC_DEG:
            return False, (f"refused: the walk's field leaves {empty:.0f}° of azimuth unsampled "
                           f"({sectors} of {360 / SECTOR_DEG:.0f} sectors held for {DWELL_S:g} s; "
                           f"needs less than {MAX_EMPTY_ARC_DEG:g}°): the fit is not determined"), evidence
    if turns is not None:
        turns, rate = np.asarray(turns)[::stride], recording.rate_hz / stride
        plain_heading, calibrated_heading = heading_of(points), heading_of(corrected)
        plain = turn_disagreement(plain_heading, turns, rate)
        calibrated = turn_disagreement(calibrated_heading, turns, rate)
        evidence.update(turns_before_deg=plain, turns_after_deg=calibrated)
        if calibrated >= plain:  # NaN (a walk shorter than two windows): no turns to judge by
            return False, (f"refused: its heading changes agree worse with the gyroscope's turns "
                           f"({plain:.1f}° -> {calibrated:.1f}° per {TURN_WINDOW_S:g} s)"), evidence
        t = np.asarray(recording.t, dtype=float)[::stride]
        plain = drift_disagreement(plain_heading, turns, t)
        calibrated = drift_disagreement(calibrated_heading, turns, t)
        evidence.update(gyro_before_deg=plain, gyro_after_deg=calibrated)
        if not calibrated < plain:
            return False, (f"refused: its heading agrees worse with the gyroscope's over the walk "
                           f"({plain:.1f}° -> {calibrated:.1f}°, the gyroscope's start and bias "
                           "removed)"), evidence
    return True, f"spread {100 * before:.1f} % -> {100 * after:.1f} %", evidence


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
    has_gyro = {"ax", "ay", "az", "gx", "gy", "gz"} <= columns
    fault = magnetometer_fault(recording.samples) if has_mag else None
    if heading != "auto":
        check_source_columns(heading, columns)
    uses_mag = heading in ("auto", "fused", "fused-smoothed", "magnetometer")
    needs_mag = has_mag and uses_mag and (fault is None or heading != "auto")
    uniform = ensure_uniform(recording) if needs_mag else None
    cols = None if uniform is None else {c: uniform.samples[c].to_numpy(float) for c in uniform.samples}
    turns = gyro_turns(cols, uniform.rate_hz) if cols is not None and has_gyro else None
    if uniform is not None and calibration != "none":
        section = (profile or {}).get("compass")
        if section and calibration in ("auto", "profile"):
            setup.calibration, setup.calibration_from = Calibration.from_dict(section), "profile"
        elif calibration == "self" or (calibration == "auto" and not _precalibrated(meta)):
            try:
                fitted = self_calibration(uniform)
            except CalibrationError as error:
                setup.calibration_from = f"none (self-calibration: {error})"
                setup.evidence["calibration_refused"] = f"self-calibration: {error}"
            else:
                kept, why, evidence = calibration_test(uniform, fitted, cols, turns)
                setup.evidence.update(evidence)
                if kept:  # --calibration self too: asked for, and still tested (D-4.9)
                    setup.calibration = fitted
                    setup.calibration_from = f"self ({fitted.method} fit of the walk)"
                else:
                    setup.calibration_from = f"none (self-calibration {why})"
                    setup.evidence["calibration_refused"] = f"self-calibration {why}"
        elif calibration == "auto":
            setup.calibration_from = "none (sidecar: magnetometer already calibrated)"
    if heading != "auto":
        setup.name = heading
        if fault is not None and heading in ("fused", "fused-smoothed", "magnetometer"):
            setup.reason = f"asked for, although the magnetometer is {fault}"
    else:
        choose_source(setup, uniform, cols, turns, columns, fault)
    if setup.name in ("compass", "gyro"):  # neither reads the magnetometer: nothing to calibrate
        refused = setup.evidence.get("calibration_refused")
        setup.calibration = None
        setup.calibration_from = "none (compass column)" if setup.name == "compass" else "none (gyroscope)"
        if refused:
            setup.calibration_from = setup.calibration_from[:-1] + f"; {refused})"
    if setup.name == "gyro":
        setup.start_deg = float((meta.get("start") or {}).get("heading_deg", 0.0))
    return setup


def choose_source(setup: HeadingSetup, uniform, cols, turns, columns, fault) -> None:
    """The automatic choice (the module docstring's **source**), with its reason and evidence."""
    has_compass = "heading" in columns
    has_gyro = turns is not None or {"ax", "ay", "az", "gx", "gy", "gz"} <= columns
    if not {"mx", "my", "mz"} <= columns or fault is not None:
        lead = "no magnetometer" if fault is None else f"the magnetometer is {fault}"
        if has_compass:
            setup.name, setup.reason = "compass", f"{lead}: the recording's heading column"
        elif has_gyro:
            setup.name = "gyro"
            setup.reason = f"{lead}: the gyroscope alone, relative to the start (it drifts with its bias)"
        else:
            raise ValueError(f"no heading: {lead}, and the recording has no 'heading' column and no "
                             "gyroscope")
        return
    rate, declination = uniform.rate_hz, setup.declination_deg
    window = THESIS_WINDOW_S
    if turns is None:  # no gyroscope to judge by: D-4.6's order
        if setup.calibration is not None:
            setup.name, setup.reason = "magnetometer", "no gyroscope: the calibrated magnetometer"
        elif has_compass:
            setup.name = "compass"
            setup.reason = "no gyroscope and no calibration: the recording's heading column"
        else:
            setup.name, setup.reason = "magnetometer", "no gyroscope and no heading column"
        return
    magnetometer = MagnetometerHeading(rate, window, declination_deg=declination,
                                       calibration=setup.calibration).update(cols)
    evidence = setup.evidence
    evidence["magnetometer_turns_deg"] = turn_disagreement(magnetometer, turns, rate)
    if has_compass:
        compass = CompassHeading(rate, window, declination).update(cols)
        evidence["compass_turns_deg"] = turn_disagreement(compass, turns, rate)
        evidence["compass_offset_deg"] = offset_deg(compass, magnetometer)
        # The fused filter takes its turns from the gyroscope: a magnetometer whose 5 s changes
        # wobble is not suspect for it unless its heading over the walk (a hard iron's
        # heading-dependent error) disagrees too, D-4.9.
        t = np.asarray(uniform.t, dtype=float)
        evidence["magnetometer_gyro_deg"] = drift_disagreement(magnetometer, turns, t)
        evidence["compass_gyro_deg"] = drift_disagreement(compass, turns, t)
        if (evidence["magnetometer_turns_deg"] > SUSPECT_FACTOR * evidence["compass_turns_deg"]
                and evidence["magnetometer_gyro_deg"] > SUSPECT_FACTOR * evidence["compass_gyro_deg"]):
            setup.name = "compass"
            setup.reason = (f"the magnetometer disagrees with the gyroscope more than {SUSPECT_FACTOR:g} × "
                            f"the recording's heading column, in its heading changes "
                            f"({evidence['magnetometer_turns_deg']:.1f}° against "
                            f"{evidence['compass_turns_deg']:.1f}° per {TURN_WINDOW_S:g} s) and over the "
                            f"walk ({evidence['magnetometer_gyro_deg']:.1f}° against "
                            f"{evidence['compass_gyro_deg']:.1f}°, the gyroscope's start and bias removed): "
                            "the heading column")
            return
    fused = SmoothedFusedHeading(rate, declination, calibration=setup.calibration, field=setup.field)
    fused.fit(cols)
    evidence["fused_offset_deg"] = offset_deg(fused.update(cols), magnetometer)
    if evidence["fused_offset_deg"] <= MAX_OFFSET_DEG:
        setup.name, setup._fitted = "fused-smoothed", fused
        setup.reason = (f"gyroscope + magnetometer, smoothed; {evidence['fused_offset_deg']:.0f}° from the "
                        "magnetometer over the walk")
        if has_compass:
            setup.reason += (f"; the heading column passed over (off the gyroscope's over the walk by "
                             f"{evidence['compass_gyro_deg']:.1f}°, the magnetometer by "
                             f"{evidence['magnetometer_gyro_deg']:.1f}°)")
        return
    setup.name = "magnetometer"
    setup.reason = (f"the fused heading lies {evidence['fused_offset_deg']:.0f}° from the magnetometer "
                    f"over the walk (more than {MAX_OFFSET_DEG:g}°): the magnetometer alone")
