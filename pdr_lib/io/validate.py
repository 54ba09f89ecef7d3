"""Validation shared by every entry point: sidecar schema, parameter ranges, time units and rates,
times against the recording, physical ranges.

What a recording must satisfy beyond being a CSV of numbers (the format is in
:mod:`pdr_lib.io.recording`, which calls these checks while reading), and the one table of the
ranges of every parameter a user can give. Every refusal names the file, and the line and column or
sidecar field, and says what to change; nothing here guesses a unit or silently changes one. The
rules and the measurements behind each bound are in ``docs/input-validation.md``. Reading a JSON
file is :mod:`pdr_lib.io.json_files`; the command line's argparse types (the same ranges) are
:mod:`pdr_lib.io.option_types`.

Units: s, Hz, m/s², rad/s, µT, degrees (headings, declination). Nothing is converted here.
"""

from __future__ import annotations

import math
import re
from numbers import Real

import numpy as np

#: A step-detecting recording must be sampled at least this fast: steps come at up to ~3 Hz, and
#: at 1 Hz the detectors count noise (measured: DEVIATIONS D-0.5).
MIN_RATE_HZ = 5.0
#: Faster than this is no body-worn IMU on record; such a rate means ``t`` is not in seconds.
MAX_RATE_HZ = 10_000.0
#: A sidecar ``rate_hz`` must match the timestamps' median interval within this relative
#: tolerance (how closely the shipped data sets agree: D-0.5).
RATE_TOLERANCE = 0.01
#: Measured rates are rounded to this many significant digits, so that 1 / median(Δt) of a
#: 20 Hz file (20.00000000000007) is 20.0 with or without a sidecar.
RATE_DIGITS = 9
#: Median |a| of a recording in m/s², which is specific force with gravity (the span of the shipped
#: data sets: D-0.5); in g it would be ≈ 1, in mg or cm/s² ≈ 1000, without gravity ≈ 0.
GRAVITY_MEDIAN_RANGE = (4.0, 20.0)
#: Physical bounds of each column's absolute value (saturation of the widest sensors made, with
#: margin): 50 g, 50 rad/s (2900 °/s), 5000 µT (what the shipped data reach: D-0.5).
COLUMN_LIMITS = {"ax": 490.0, "ay": 490.0, "az": 490.0, "gx": 50.0, "gy": 50.0, "gz": 50.0,
                 "mx": 5000.0, "my": 5000.0, "mz": 5000.0, "pitch": 360.0, "roll": 360.0}
#: Compass heading: degrees in [-360, 720] (wrapped or not).
HEADING_RANGE_DEG = (-360.0, 720.0)
#: Resampling may add points to bridge gaps, but never more than this many times the samples read
#: plus one hour at 20 Hz: the size of the work must follow from the data, not from one timestamp.
RESAMPLE_GROWTH = 4
RESAMPLE_SLACK = 72_000
#: Simulated or resampled sample counts above this are refused (a 24 h walk at 100 Hz is 8.6 M).
MAX_SAMPLES = 20_000_000
#: Earth's field is 25–65 µT; a magnetometer column whose median |m| is below this is not in µT
#: (gauss reads 0.25–0.65) or holds no field (the shipped data's medians: D-0.5).
MIN_FIELD_UT = 2.0
#: Below this median |m| [µT] the magnetometer is off (reads 0), not in gauss: not a unit to refuse.
DEAD_FIELD_UT = 0.1
#: Above this median |m| [µT] the field looks like mG (Earth's 250–650 mG) unless the sidecar states
#: ``"units": {"mag": "uT"}``: an uncalibrated µT sensor of the shipped data comes close (D-0.7).
MAX_FIELD_UT = 300.0

#: Map coordinates [m] (start, checkpoints, fixes) must lie within this of the origin: 10,000 km
#: holds any floor plan or local frame, and sums of such numbers stay finite (1e308 overflowed).
MAX_COORDINATE_M = 1e7

#: One table of ranges for every parameter a user can give, on the command line or in a file: name →
#: (low, high, low_open, unit). ``--K`` and a profile's ``K`` are checked by the same row.
PARAMETER_RANGES = {
    "K": (0.0, 10.0, True, ""),  # Weinberg's constant (the thesis's 0.95 for ΔA in g)
    "height_m": (0.5, 2.6, False, " m"),  # the walker's height
    "sensor_height_m": (0.3, 1.56, False, " m"),  # 0.60 × the height range (step_length.py)
    "length_m": (0.0, 3.0, True, " m"),  # a constant step length
    "c": (0.0, 10.0, True, ""),  # the inverted pendulum's scale (uncalibrated 1.25)
    "turn_half_deg": (0.0, 180.0, True, "°"),  # the turn shortening's half angle
    "heading_offset_deg": (-360.0, 360.0, False, "°"),  # added to every heading
    "declination_deg": (-180.0, 180.0, False, "°"),  # east positive
    "offset_uT": (-5000.0, 5000.0, False, " µT"),  # a hard-iron offset: the magnetometer columns' range
}
#: A model read from a file must give each typical walking step a length in (0, this] m: linear
#: coefficients (a, b, A, B, C) have no range of their own, but what they give does (a fit is kept
#: only when it gives the typical steps positive lengths, step_length.fit_model_from_sums).
MAX_TYPICAL_STEP_M = 3.0
#: A soft-iron matrix must be finite, entries at most this large, and no more ill-conditioned than
#: :data:`MAX_SOFT_IRON_CONDITION` (what every method's fit on the data/magcal turns and the
#: self-calibration of every shipped walk with a magnetometer reach: D-0.5).
MAX_SOFT_IRON_ENTRY = 100.0
MAX_SOFT_IRON_CONDITION = 20.0


class ValidationError(ValueError):
    """A value that breaks a rule; ``field`` names the sidecar key or option, ``line`` the CSV line."""

    def __init__(self, message, field=None, line=None):
        self.field, self.line = field, line
        super().__init__(message)


# ---------------------------------------------------------------- sidecar schema

def _is_number(value) -> bool:
    return isinstance(value, Real) and not isinstance(value, bool)


def parses_as_number(text: str) -> bool:
    """Whether a text cell reads as a float (``float()`` accepts it)."""
    try:
        float(text)
    except ValueError:
        return False
    return True


def _finite_number(value, field, low=-math.inf, high=math.inf, what="a number") -> float:
    if not _is_number(value):
        raise ValidationError(f"must be {what}, got {_show(value)}", field)
    value = float(value)
    if not math.isfinite(value):
        raise ValidationError(f"must be a finite number, got {value}", field)
    if not low <= value <= high:
        raise ValidationError(f"must be between {low:g} and {high:g}, got {value:g}", field)
    return value


def _number_list(values, field, low=-math.inf):
    if not isinstance(values, list):
        raise ValidationError(f"must be a list of numbers, got {_show(values)}", field)
    for i, value in enumerate(values):
        if not _is_number(value) or not math.isfinite(float(value)) or value < low:
            bound = f" ≥ {low:g}" if low > -math.inf else ""
            raise ValidationError(f"must be a list of numbers (finite{bound}): item {i} is {_show(value)}",
                                  field)


def _point(value, field, keys):
    if not isinstance(value, dict) or not set(keys) <= value.keys():
        raise ValidationError(f"must be an object with keys {', '.join(keys)}, got {_show(value)}", field)
    for key in keys:
        if key in ("x", "y"):
            check_coordinate(value[key], f"{field}.{key}")
        else:
            _finite_number(value[key], f"{field}.{key}")


def check_coordinate(value, field) -> float:
    """A map coordinate [m]: finite and within ±:data:`MAX_COORDINATE_M`."""
    return _finite_number(value, field, -MAX_COORDINATE_M, MAX_COORDINATE_M, "a coordinate in m")


def check_sidecar(meta) -> dict:
    """Types and ranges of the sidecar fields the library reads; raises :class:`ValidationError`."""
    if not isinstance(meta, dict):
        raise ValidationError(f"the sidecar must hold a JSON object, got {_show(meta)}")
    if "rate_hz" in meta:
        _finite_number(meta["rate_hz"], "rate_hz", MIN_RATE_HZ, MAX_RATE_HZ, "a rate in Hz")
    if "declination_deg" in meta:
        _finite_number(meta["declination_deg"], "declination_deg", -180.0, 180.0, "degrees, east positive")
    if "start" in meta:
        _point(meta["start"], "start", ("x", "y"))
    for key in ("name", "source", "placement", "device"):
        if key in meta and not isinstance(meta[key], str):
            raise ValidationError(f"must be text, got {_show(meta[key])}", key)
    truth = meta.get("truth", {})
    if not isinstance(truth, dict):
        raise ValidationError(f"must be an object, got {_show(truth)}", "truth")
    if "step_times" in truth:
        _number_list(truth["step_times"], "truth.step_times")
    for key in ("step_lengths", "stride_lengths"):
        if key in truth:
            _number_list(truth[key], f"truth.{key}", low=0.0)
    if "distance_m" in truth:
        if _finite_number(truth["distance_m"], "truth.distance_m", 0.0) == 0:
            raise ValidationError("must be a distance walked > 0 m (an error in % of 0 m is no score)",
                                  "truth.distance_m")
    if "checkpoints" in truth:
        if not isinstance(truth["checkpoints"], list):
            raise ValidationError(f"must be a list of {{t, x, y}}, got {_show(truth['checkpoints'])}",
                                  "truth.checkpoints")
        for i, checkpoint in enumerate(truth["checkpoints"]):
            _point(checkpoint, f"truth.checkpoints[{i}]", ("t", "x", "y"))
        check_places(truth["checkpoints"], "truth.checkpoints")
    if "walking_bouts" in truth:
        _walking_bouts(truth["walking_bouts"])
    if "geomagnetic_field" in meta:
        _geomagnetic_field(meta["geomagnetic_field"])
    if "units" in meta and not isinstance(meta["units"], dict):
        raise ValidationError(f"must be an object of column → unit, got {_show(meta['units'])}", "units")
    return meta


def check_places(points, field: str) -> None:
    """Checkpoints must mark at least two places: all at one point, no distance is walked between
    them and no error can be said as a share of it."""
    if len(points) >= 2 and len({(float(p["x"]), float(p["y"])) for p in points}) == 1:
        x, y = float(points[0]["x"]), float(points[0]["y"])
        raise ValidationError(f"all {len(points)} checkpoints are at one point ({x:g}, {y:g}): a walk is "
                              "scored between at least two places", field)


def _walking_bouts(bouts) -> None:
    """mobgap's reference bouts: objects with finite ``start`` ≤ ``end`` and a list of ``step_times``;
    ``length_m`` a finite number ≥ 0 and ``stride_lengths`` numbers ≥ 0 or null, when given."""
    if not isinstance(bouts, list):
        raise ValidationError(f"must be a list of {{start, end, step_times}}, got {_show(bouts)}",
                              "truth.walking_bouts")
    for i, bout in enumerate(bouts):
        field = f"truth.walking_bouts[{i}]"
        if not isinstance(bout, dict) or not {"start", "end", "step_times"} <= bout.keys():
            raise ValidationError(f"must be an object with keys start, end, step_times, got {_show(bout)}",
                                  field)
        start = _finite_number(bout["start"], f"{field}.start")
        end = _finite_number(bout["end"], f"{field}.end")
        if end < start:
            raise ValidationError(f"ends ({end:g} s) before it starts ({start:g} s)", f"{field}.end")
        _number_list(bout["step_times"], f"{field}.step_times")
        if "length_m" in bout:
            _finite_number(bout["length_m"], f"{field}.length_m", 0.0)
        if "stride_lengths" in bout:
            strides = bout["stride_lengths"]
            _number_list([0.0 if s is None else s for s in strides] if isinstance(strides, list) else strides,
                         f"{field}.stride_lengths", low=0.0)


def _geomagnetic_field(field) -> None:
    """The simulator's field: ``inclination_deg`` in −90…90 and ``intensity_uT`` in 1…200 µT
    (Earth's is 25–65), ``declination_deg`` in −180…180 when given."""
    if not isinstance(field, dict):
        raise ValidationError(f"must be an object, got {_show(field)}", "geomagnetic_field")
    for key, low, high in (("inclination_deg", -90.0, 90.0), ("intensity_uT", 1.0, 200.0)):
        if key not in field:
            raise ValidationError("is missing", f"geomagnetic_field.{key}")
        _finite_number(field[key], f"geomagnetic_field.{key}", low, high)
    if "declination_deg" in field:
        _finite_number(field["declination_deg"], "geomagnetic_field.declination_deg", -180.0, 180.0)


def check_parameter(name: str, value, field: str | None = None) -> float:
    """``value`` checked against :data:`PARAMETER_RANGES` ``[name]`` (a file's value; the command line
    uses :func:`pdr_lib.io.option_types.option_in` of the same row); raises :class:`ValidationError`
    naming ``field``."""
    low, high, low_open, unit = PARAMETER_RANGES[name]
    field = field or name
    if not _is_number(value):
        raise ValidationError(f"must be a number, got {_show(value)}", field)
    value = float(value)
    if not math.isfinite(value) or value < low or value > high or (low_open and value == low):
        raise ValidationError(f"must be in {'(' if low_open else '['}{low:g}, {high:g}]{unit}, "
                              f"got {value:g}", field)
    return value


# ---------------------------------------------------------------- times against the recording

#: A checkpoint, fix or reference step may lie this far outside the recording's first and last
#: sample [s] (a tap just before the start; how far the shipped ones lie: DEVIATIONS D-0.7).
SPAN_SLACK_S = 1.0


def check_passings(times, t_start: float, t_end: float, field: str, what: str = "checkpoint",
                   ordered: bool = True, slack_s: float = SPAN_SLACK_S) -> None:
    """Times of passings (checkpoints, taps, fixes, reference steps) against a recording: each within
    its span ± ``slack_s`` and, when ``ordered``, each after the one before (a time shared
    by two passings is refused too). The one check every command uses; raises :class:`ValidationError`
    with ``field`` ``FIELD[i]`` (0-based, as in the sidecar) and ``line`` = i + 1 (1-based)."""
    previous = -math.inf
    for i, t in enumerate(times):
        t = float(t)
        reason = None
        if not t_start - slack_s <= t <= t_end + slack_s:
            reason = f"is outside the recording ({t_start:.2f}–{t_end:.2f} s): it cannot be scored"
        elif ordered and t <= previous:
            reason = (f"is not after {what} {i} ({previous:g} s): passings must be in time order, each "
                      "at its own time")
        if reason:
            error = ValidationError(f"{what} {i + 1} at t = {t:g} s {reason}", f"{field}[{i}]", line=i + 1)
            error.reason = reason  # for a caller that names the passing its own way
            raise error
        previous = t


def check_truth_times(meta: dict, t_start: float, t_end: float) -> None:
    """A sidecar's truth against its recording: checkpoints in order within the span, reference steps
    and walking bouts within it (reference steps may be listed bout by bout, so not in order)."""
    truth = meta.get("truth") or {}
    if truth.get("checkpoints"):
        check_passings([c["t"] for c in truth["checkpoints"]], t_start, t_end, "truth.checkpoints")
    if truth.get("step_times"):
        check_passings(truth["step_times"], t_start, t_end, "truth.step_times", "reference step",
                       ordered=False)
    for i, bout in enumerate(truth.get("walking_bouts") or []):
        check_passings([bout["start"], bout["end"]], t_start, t_end, f"truth.walking_bouts[{i}]",
                       "bout edge", ordered=False)


# ---------------------------------------------------------------- time and rate

_UNITS = ((1e3, "milliseconds", "divide t by 1000"), (1e6, "microseconds", "divide t by 1e6"),
          (1e9, "nanoseconds", "divide t by 1e9"))


def measured_rate(median_interval_s: float) -> float:
    """1 / median interval, rounded to :data:`RATE_DIGITS` significant digits."""
    return float(f"{1.0 / median_interval_s:.{RATE_DIGITS}g}")


def check_rate(median_interval_s: float, nominal=None) -> float:
    """The rate the timestamps give, refused when implausible or when it contradicts ``nominal``.

    Raises :class:`ValidationError` (field ``t`` or ``rate_hz``) naming the likely unit of ``t``.
    """
    rate = measured_rate(median_interval_s)
    if rate < MIN_RATE_HZ:
        slow = (f"median interval {median_interval_s:g} gives {rate:g} Hz, below the {MIN_RATE_HZ:g} Hz that "
                "step detection needs")
        for factor, unit, fix in _UNITS:
            if MIN_RATE_HZ <= rate * factor <= MAX_RATE_HZ:
                raise ValidationError(f"{slow}: t looks like it is in {unit} ({rate * factor:g} Hz if so), "
                                      f"the format wants seconds ({fix})", "t")
        raise ValidationError(f"{slow} (is t in seconds?)", "t")
    if rate > MAX_RATE_HZ:
        raise ValidationError(f"median interval {median_interval_s:g} s gives {rate:g} Hz, above any "
                              f"body-worn sensor's {MAX_RATE_HZ:g} Hz: t must be in seconds", "t")
    if nominal is not None and not rates_match(float(nominal), rate):
        raise ValidationError(f"sidecar rate_hz {float(nominal):g} Hz contradicts the timestamps' "
                              f"{rate:g} Hz (median interval {median_interval_s:g} s): correct rate_hz "
                              "or remove it", "rate_hz")
    return rate


#: Time in minutes makes a walk look 60× faster: a 20 Hz walk reads as 1200 Hz and its steps as
#: ~110 Hz. Checked when the rate is at least this (5 Hz × 60) and the file shorter than
#: :data:`MINUTES_MAX_SPAN` "seconds" (2 h in minutes), and no sidecar ``rate_hz`` confirms seconds.
MINUTES_MIN_RATE_HZ = 300.0
MINUTES_MAX_SPAN = 120.0
#: No one steps faster than this [Hz] (sprinting ≈ 4.5); a stronger rhythm of |a| above it, which in
#: minutes would be a step rhythm (0.5–4 Hz), says the clock runs 60× fast.
MAX_STEP_HZ = 6.0


def check_time_by_cadence(t, columns: dict, meta: dict) -> None:
    """Refuse time in minutes: the acceleration's strongest rhythm is a step rhythm only once t is
    multiplied by 60 (``field`` ``t``). A true 300 Hz+ recording of a walk keeps its 1.5–2.5 Hz steps."""
    n = len(t)
    span = float(t[-1] - t[0]) if n > 1 else 0.0
    if meta.get("rate_hz") is not None or n < 64 or not 0 < span < MINUTES_MAX_SPAN:
        return
    rate = (n - 1) / span
    if rate < MINUTES_MIN_RATE_HZ:
        return
    magnitude = np.hypot(np.hypot(columns["ax"], columns["ay"]), columns["az"])
    power = np.abs(np.fft.rfft(magnitude - magnitude.mean())) ** 2
    frequency = np.fft.rfftfreq(n, 1.0 / rate)
    band = frequency >= 0.3
    if not band.any():
        return
    peak = int(np.argmax(np.where(band, power, -1.0)))
    strong = power[peak] > 20.0 * float(np.median(power[band]))
    if strong and frequency[peak] > MAX_STEP_HZ and 0.5 <= frequency[peak] / 60.0 <= 4.0:
        raise ValidationError(f"the acceleration's strongest rhythm is {frequency[peak]:.0f} Hz over "
                              f"{span:g} s at {rate:.0f} Hz — too fast for steps: t looks like it is in "
                              f"minutes ({frequency[peak] / 60:.2f} Hz steps over {span * 60:g} s at "
                              f"{rate / 60:g} Hz if so), the format wants seconds (multiply t by 60; if t "
                              "is in seconds, state rate_hz in the sidecar)", "t")


def rates_match(a: float, b: float, tolerance: float = RATE_TOLERANCE) -> bool:
    """Two rates in Hz equal within a relative ``tolerance`` — never compare rates with ``==``."""
    return abs(a - b) <= tolerance * max(abs(a), abs(b))


def check_resample_size(n_samples: int, n_grid: int, rate_hz: float, span_s: float) -> None:
    """Refuse a resampling grid that is not proportional to the data (a huge gap, a wrong unit)."""
    limit = min(RESAMPLE_GROWTH * n_samples + RESAMPLE_SLACK, MAX_SAMPLES)
    if n_grid > limit:
        raise ValidationError(f"resampling {n_samples} samples spanning {span_s:g} s at {rate_hz:g} Hz would "
                              f"make {n_grid} samples (limit {limit}): the time column has a huge gap or "
                              "is not in seconds; split the recording", "t")


# ---------------------------------------------------------------- physical ranges

def check_columns(columns: dict, meta: dict | None = None) -> None:
    """Per-column physical plausibility; raises :class:`ValidationError` with ``field`` and ``line``
    (the 0-based sample index, which the reader turns into a file line)."""
    ax, ay, az = (columns[c] for c in ("ax", "ay", "az"))
    if max(max(-float(np.min(c)), float(np.max(c))) for c in (ax, ay, az)) < 1e150:  # squares stay finite
        magnitude = ax * ax  # in place below: two temporaries, not five
        magnitude += ay * ay
        magnitude += az * az
        np.sqrt(magnitude, out=magnitude)
    else:  # hypot cannot overflow at 1e308
        magnitude = np.hypot(np.hypot(ax, ay), az)
    median = float(np.median(magnitude))
    low, high = GRAVITY_MEDIAN_RANGE
    with np.errstate(over="ignore", invalid="ignore"):  # a 1e308 cell is refused below, by its range
        mean = float(np.hypot(np.hypot(np.mean(ax), np.mean(ay)), np.mean(az))) if median < high else median
    if mean < 0.3 * median:  # gravity, in any unit, keeps the mean vector near |a|
        raise ValidationError(f"median |a| is {median:.3g} but the mean vector only {mean:.3g}: gravity-free "
                              "(linear) acceleration; the format wants specific force including gravity "
                              "(≈ 9.81 m/s² at rest): export the acceleration with g", "ax")
    if 0.3 < median < 3.0:
        raise ValidationError(f"median |a| is {median:.2f}: the acceleration looks like it is in g, but the "
                              "format wants m/s² (multiply ax, ay, az by 9.80665)", "ax")
    if 300.0 < median < 3000.0:
        raise ValidationError(f"median |a| is {median:.0f}: the acceleration looks like it is in mg or "
                              "cm/s², but the format wants m/s² (multiply ax, ay, az by 0.00980665 or 0.01)",
                              "ax")
    if median <= 0.3:
        raise ValidationError(f"median |a| is {median:.3g} m/s²: no gravity in the acceleration; the format "
                              "wants specific force including gravity (≈ 9.81 m/s² at rest)", "ax")
    if not low <= median <= high:
        raise ValidationError(f"median |a| is {median:.3g}, not ≈ 9.81 m/s² (gravity): the acceleration is "
                              f"not in m/s² or not specific force (expected {low:g}–{high:g})", "ax")
    for name, limit in COLUMN_LIMITS.items():
        if name in columns:
            values = columns[name]
            outside = np.flatnonzero(np.abs(values) > limit)
            if len(outside):
                i = int(outside[0])
                raise ValidationError(f"{values[i]:g} is outside the physical range ±{limit:g} "
                                      f"({len(outside)} cells out of range)", name, line=i)
    if {"mx", "my", "mz"} <= columns.keys():
        check_field_unit(columns["mx"], columns["my"], columns["mz"], meta or {})
    if "heading" in columns:
        check_heading(columns["heading"], meta or {})


def check_field_unit(mx, my, mz, meta: dict) -> None:
    """Microtesla, not gauss or milligauss: Earth's field is 25–65 µT, 0.25–0.65 G, 250–650 mG. A
    median |m| below :data:`MIN_FIELD_UT` is refused as gauss, unless it is under
    :data:`DEAD_FIELD_UT` (a magnetometer that is off: the heading names it); above
    :data:`MAX_FIELD_UT` it is refused as mG unless the sidecar states ``"units": {"mag": "uT"}``."""
    magnitude = mx * mx  # in place: one temporary (the columns are within ±5000 µT by now)
    magnitude += my * my
    magnitude += mz * mz
    median = math.sqrt(float(np.median(magnitude, overwrite_input=True)))
    units = meta.get("units") if isinstance(meta.get("units"), dict) else {}
    stated = str(units.get("mag", "")).strip().lower()
    if median < DEAD_FIELD_UT:
        return  # a magnetometer that is off reads 0: the heading says so and follows the gyroscope (D-4.9)
    if median < MIN_FIELD_UT:
        raise ValidationError(f"median |m| is {median:.3g}, but Earth's field is 25–65 µT and the format "
                              "wants µT: it looks like gauss (multiply mx, my, mz by 100)", "mx")
    if median > MAX_FIELD_UT and not stated.startswith(("ut", "µt", "microtesla")):
        raise ValidationError(f"median |m| is {median:.0f}, but Earth's field is 25–65 µT: it looks like "
                              "milligauss (multiply mx, my, mz by 0.1); if it is µT (a large hard-iron "
                              "offset), state \"units\": {\"mag\": \"uT\"} in the sidecar", "mx")


def check_heading(heading: np.ndarray, meta: dict) -> None:
    """Degrees, not radians: a heading column confined to ±2π that still turns by more than π is
    radians (degrees confined to 6.3° cannot turn 180°) unless the sidecar states degrees."""
    low, high = HEADING_RANGE_DEG
    outside = np.flatnonzero((heading < low) | (heading > high))
    if len(outside):
        i = int(outside[0])
        raise ValidationError(f"heading {heading[i]:g} is not in degrees", "heading", line=i)
    stated = str((meta.get("units") or {}).get("heading", "")) if isinstance(meta.get("units"), dict) else ""
    if stated.startswith("deg") or len(heading) < 2:
        return
    top, bottom = float(np.max(heading)), float(np.min(heading))
    if max(abs(top), abs(bottom)) <= 2 * math.pi + 1e-9 and top - bottom > math.pi:
        raise ValidationError(f"heading spans {bottom:.3g}…{top:.3g}: it looks like radians, the format "
                              "wants degrees (multiply by 57.2958; or state \"units\": {\"heading\": "
                              "\"deg\"} in the sidecar)", "heading")


# ---------------------------------------------------------------- messages

_UNPRINTABLE = re.compile(r"[\x00-\x08\x0b-\x1f\x7f]")


def printable(text, limit: int = 80) -> str:
    """Text safe for a one-line message: control bytes (a UTF-16 file's NULs) escaped, length capped."""
    text = _UNPRINTABLE.sub(lambda m: f"\\x{ord(m.group()):02x}", str(text)).replace("\n", "\\n")
    return text if len(text) <= limit else text[:limit - 1] + "…"


def _show(value) -> str:
    return printable(repr(value), 40)
