"""Validation shared by every entry point: sidecar schema, time units and rates, physical ranges, options.

What a recording must satisfy beyond being a CSV of numbers (the format is in
:mod:`pdr_lib.recording`, which calls these checks while reading) and what the command line's
options must satisfy. Every refusal names the file, and the line and column or sidecar field, and
says what to change; nothing here guesses a unit or silently changes one. The rules and the
measurements behind each bound are in ``docs/input-validation.md``.

Units: s, Hz, m/s², rad/s, µT, degrees (headings, declination). Nothing is converted here.
"""

from __future__ import annotations

import argparse
import math
import re
from numbers import Real
from pathlib import Path

import numpy as np

#: A step-detecting recording must be sampled at least this fast: steps come at up to ~3 Hz, and
#: at 1 Hz the detectors count noise (8–20 "steps" on a 1 Hz file of a 144-step walk).
MIN_RATE_HZ = 5.0
#: Faster than this is no body-worn IMU on record; such a rate means ``t`` is not in seconds.
MAX_RATE_HZ = 10_000.0
#: A sidecar ``rate_hz`` must match the timestamps' median interval within this relative
#: tolerance (the shipped data sets agree within 4e-5).
RATE_TOLERANCE = 0.01
#: Measured rates are rounded to this many significant digits, so that 1 / median(Δt) of a
#: 20 Hz file (20.00000000000007) is 20.0 with or without a sidecar.
RATE_DIGITS = 9
#: Median |a| of a recording in m/s², which is specific force with gravity: the shipped data sets
#: span 7.25–11.22; in g it would be ≈ 1, in mg or cm/s² ≈ 1000, without gravity ≈ 0.
GRAVITY_MEDIAN_RANGE = (4.0, 20.0)
#: Physical bounds of each column's absolute value (saturation of the widest sensors made, with
#: margin): 50 g, 50 rad/s (2900 °/s), 5000 µT (the shipped data reach 158 m/s² on one axis,
#: 12.6 rad/s, 208 µT).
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
        _finite_number(value[key], f"{field}.{key}")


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
        _finite_number(truth["distance_m"], "truth.distance_m", 0.0)
    if "checkpoints" in truth:
        if not isinstance(truth["checkpoints"], list):
            raise ValidationError(f"must be a list of {{t, x, y}}, got {_show(truth['checkpoints'])}",
                                  "truth.checkpoints")
        for i, checkpoint in enumerate(truth["checkpoints"]):
            _point(checkpoint, f"truth.checkpoints[{i}]", ("t", "x", "y"))
    return meta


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
    if "heading" in columns:
        check_heading(columns["heading"], meta or {})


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


# ---------------------------------------------------------------- options (argparse types)

def finite_float(text: str) -> float:
    """argparse type: a finite number (``nan``, ``inf`` and ``1e999`` refused)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def float_in(low: float, high: float, *, low_open: bool = False, unit: str = ""):
    """argparse type factory: a finite number in [low, high] (or (low, high] with ``low_open``)."""
    def parse(text: str) -> float:
        value = finite_float(text)
        if value < low or value > high or (low_open and value == low):
            bracket = "(" if low_open else "["
            raise argparse.ArgumentTypeError(
                f"expected a number in {bracket}{low:g}, {high:g}]{unit}, got {text!r}")
        return value
    parse.__name__ = "number"  # argparse names the type in its messages
    return parse


def output_csv_path(text: str) -> Path:
    """argparse type for an output recording: a ``.csv`` path whose folder exists or can be made,
    that is not a directory or a device (``/dev/full`` would be replaced by the rename)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a file name, got ''")
    path = Path(text)
    if path.suffix.lower() != ".csv":
        raise argparse.ArgumentTypeError(f"{text!r} must end in .csv (the .json sidecar and .truth.csv "
                                         "are written beside it)")
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a directory")
    if path.exists() and not path.is_file():
        raise argparse.ArgumentTypeError(f"{text!r} exists and is not a regular file")
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise argparse.ArgumentTypeError(f"{text!r}: {str(parent)!r} is a file, not a folder")
            break
    return path


def check_work(n_samples: float, what: str, field: str) -> int:
    """Refuse work whose size follows from an option: more than :data:`MAX_SAMPLES` samples."""
    if not math.isfinite(n_samples) or n_samples > MAX_SAMPLES:
        raise ValidationError(f"{what} would need {n_samples:.3g} samples, more than the {MAX_SAMPLES:,} "
                              "this command makes in one run", field)
    return int(n_samples)


# ---------------------------------------------------------------- messages

_UNPRINTABLE = re.compile(r"[\x00-\x08\x0b-\x1f\x7f]")


def printable(text, limit: int = 80) -> str:
    """Text safe for a one-line message: control bytes (a UTF-16 file's NULs) escaped, length capped."""
    text = _UNPRINTABLE.sub(lambda m: f"\\x{ord(m.group()):02x}", str(text)).replace("\n", "\\n")
    return text if len(text) <= limit else text[:limit - 1] + "…"


def _show(value) -> str:
    return printable(repr(value), 40)
