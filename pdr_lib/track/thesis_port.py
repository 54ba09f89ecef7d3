"""A faithful port of the thesis's appendix code P2–P5 (ch. 6.2), with printed/intended switches.

What is kept exactly: the constants of P2; the buffers of P3–P5 (raw and filtered lists, the
8-element store kept across clean-ups); the moving average over the *previous* samples — the loop
of P3 visits indices ``Count−2 … Count−8``, i.e. 7 samples, and tops the sum up to 8 from the store
(newest first), which after the first step always holds a stale sample; the heading unwrapped
against the first value met in the window (±180° test); the re-scan of the buffer from its start
at every step check, with its local state; the raw max/min of z, x and y since the buffer start;
the extremum spacing of 4 samples; the clean-up that drops the first 50 elements when a buffer
exceeds 200; the acceptance tests of P5; Weinberg on the raw range; ``X += L·sin``, ``Y += L·cos``.

The three threads become a fixed schedule at the 50 ms sampling tick (docs/deviations/ch6.md D-6.6): a
sample is collected every tick; every 4th tick (200 ms) the step check scans and then cleans up,
which is the order of its loop; the main loop (P5) runs every 4th tick too, ``main_phase`` ticks
later. Input at another rate is resampled to 20 Hz first.

Where the printed code is wrong or ambiguous, :class:`ThesisOptions` offers both readings
(``"printed"`` and ``"intended"``); docs/deviations/ch6.md D-6.1–D-6.3 and D-6.5 give the measured effect
of each:

* ``inputs`` — P3 copies ``Z, X, Z`` (the *position* globals) into the new sample; ``"printed"``
  does that (the vertical input is then always 0 and no step is ever found), ``"y_from_z"`` reads
  the acceleration globals but keeps the third line's ``Z`` for y, ``"intended"`` reads a_z, a_x, a_y.
* ``labels`` — P4 calls a ``'-'→'+'`` sign change a maximum; it is a minimum.
* ``else_binding`` — in the printed layout the "minimum" ``else`` belongs to the outer test
  (sign change and spacing), so it runs on every sample *without* a sign change; the comment says
  it belongs to the inner sign test.
* ``acc_units`` — the comments give ``min_acc_diff`` in m/s², the H48C delivers g (docs/devices.md);
  the constants (and K) are applied to the acceleration in the unit chosen here.

Units: the port's input is a :class:`~pdr_lib.io.recording.Recording` (SI, body frame FLU, compass
``heading`` in degrees); internally accelerations are in ``acc_units``; positions in m, x east,
y north.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pandas as pd

from pdr_lib.conventions import STANDARD_GRAVITY, wrap_degrees
from pdr_lib.io.recording import Recording, resample_uniform
from pdr_lib.signal.filters import csharp_window_sum
from pdr_lib.track.events import TrackResult

#: Appendix P2.
MIN_ACC_DIFF = 0.20
MIN_HOR_ACC_DIFF = 0.15
MOVING_AVERAGE_ELEMENTS = 8
EXTREMA_DETECTION_MINIMUM_TIME = 4
COLLECT_DELAY_MS = 50
STRIDE_CHECK_DELAY_MS = 200
K = 0.95
#: Appendix P4: the clean-up threshold and how much it drops.
CLEANUP_ABOVE = 200
CLEANUP_DROP = 50
RATE_HZ = 1000.0 / COLLECT_DELAY_MS

CHOICES = {
    "inputs": ("printed", "y_from_z", "intended"),
    "labels": ("printed", "intended"),
    "else_binding": ("printed", "intended"),
    "acc_units": ("g", "m/s2"),
}


@dataclass(frozen=True)
class ThesisOptions:
    """Which reading of each doubtful line to run; the defaults are the intended program."""

    inputs: str = "intended"
    labels: str = "intended"
    else_binding: str = "intended"
    acc_units: str = "g"
    K: float = K
    min_acc_diff: float = MIN_ACC_DIFF
    min_hor_acc_diff: float = MIN_HOR_ACC_DIFF
    main_phase: int = 2
    start_x: float = 0.0
    start_y: float = 0.0
    heading_offset_deg: float = 0.0

    def __post_init__(self):
        for name, allowed in CHOICES.items():
            if getattr(self, name) not in allowed:
                value = getattr(self, name)
                raise ValueError(f"ThesisOptions.{name} must be one of {allowed}, got {value!r}")

    def replace(self, **changes) -> ThesisOptions:
        return ThesisOptions(**{**self.__dict__, **changes})


#: Every doubtful line as printed.
PRINTED = ThesisOptions(inputs="printed", labels="printed", else_binding="printed")


@dataclass
class _Buffers:
    """The lists of P1 (plus the sample times, kept only to report when a step happened)."""

    t: list = field(default_factory=list)
    raw: dict = field(default_factory=lambda: {k: [] for k in "zxyd"})
    filtered: dict = field(default_factory=lambda: {k: [] for k in "zxyd"})
    storage: dict = field(default_factory=lambda: {k: [] for k in "zxyd"})

    def drop_front(self, n: int) -> None:
        del self.t[:n]
        for lists in (self.raw, self.filtered):
            for values in lists.values():
                del values[:n]


def _patched(value: float, first: float | None) -> tuple[float, float]:
    """P3's heading patch: shift ``value`` by ±360 when it is over 180° from the window's first."""
    if first is None:
        return value, value
    if value - first > 180:
        return value - 360, first
    if value - first < -180:
        return value + 360, first
    return value, first


class ThesisPort:
    """The appendix program, one 50 ms tick at a time."""

    def __init__(self, options: ThesisOptions = ThesisOptions()):
        self.o = options
        self.b = _Buffers()
        self.X, self.Y, self.Z = options.start_x, options.start_y, 0.0
        self.stride = False
        self.last_stride_element = 0
        self.step_heading = 0.0
        self.stride_t = 0.0
        self.ranges = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # z max, z min, x max, x min, y max, y min
        self.tick = 0
        self.steps: list[dict] = []
        self.rejected = 0

    # P3 -------------------------------------------------------------------------------------
    def collect(self, t: float, acc_z: float, acc_x: float, acc_y: float, degrees: float) -> None:
        inputs = self.o.inputs
        if inputs == "printed":
            new = {"z": self.Z, "x": self.X, "y": self.Z}
        elif inputs == "y_from_z":
            new = {"z": acc_z, "x": acc_x, "y": acc_z}
        else:
            new = {"z": acc_z, "x": acc_x, "y": acc_y}
        new["d"] = degrees
        b = self.b
        b.t.append(t)
        if not b.raw["z"]:
            for k in "zxyd":
                b.raw[k].append(new[k])
                b.filtered[k].append(new[k])
            return
        for k in "zxyd":
            b.raw[k].append(new[k])
        for k in "zxyd":  # P3's two loops: 7 previous samples, then the store (D-6.7)
            total, found = csharp_window_sum(b.raw[k], b.storage[k], MOVING_AVERAGE_ELEMENTS,
                                             _patched if k == "d" else None)
            b.filtered[k].append(total / found)

    # P4 -------------------------------------------------------------------------------------
    def stride_check(self) -> None:
        b = self.b
        if b.raw["z"] and b.filtered["z"] and b.filtered["d"] and not self.stride:
            self._scan()
        if len(b.raw["z"]) - 1 > CLEANUP_ABOVE:  # the loop's next turn starts with the clean-up
            b.drop_front(CLEANUP_DROP)

    def _scan(self) -> None:
        b, o = self.b, self.o
        fz, fd = b.filtered["z"], b.filtered["d"]
        rz, rx, ry = b.raw["z"], b.raw["x"], b.raw["y"]
        maximum_turn = "-+" if o.labels == "printed" else "+-"
        last_element = 0
        last_type = "minimum"
        current_sign, last_sign = "+", "-"
        last_value = fz[0]
        z_max = z_min = rz[0]
        x_max = x_min = rx[0]
        y_max = y_min = ry[0]
        for x in range(1, min(len(rz), len(fz), len(fd))):
            current = fz[x]
            z_max, z_min = max(z_max, rz[x]), min(z_min, rz[x])
            x_max, x_min = max(x_max, rx[x]), min(x_min, rx[x])
            y_max, y_min = max(y_max, ry[x]), min(y_min, ry[x])
            self.ranges = (z_max, z_min, x_max, x_min, y_max, y_min)
            current_sign = "+" if current - last_value >= 0 else "-"
            turn = current_sign != last_sign and x >= last_element + EXTREMA_DETECTION_MINIMUM_TIME
            is_maximum_turn = last_sign + current_sign == maximum_turn
            if o.else_binding == "printed":
                examine_maximum = turn and is_maximum_turn
                examine_minimum = not turn
            else:
                examine_maximum = turn and is_maximum_turn
                examine_minimum = turn and not is_maximum_turn
            if examine_maximum and last_type != "maximum":
                last_element, last_type = x, "maximum"
            elif examine_minimum and last_type != "minimum":
                last_type = "minimum"
                if z_max - z_min >= o.min_acc_diff:
                    last_element = x
                    self.last_stride_element = x
                    self.step_heading = fd[x]
                    self.stride_t = b.t[x]
                    self.stride = True
                    return
            last_sign = current_sign
            last_value = current

    # P5 -------------------------------------------------------------------------------------
    def main_loop(self) -> None:
        if not self.stride:
            return
        b, o = self.b, self.o
        count = len(b.filtered["z"])
        for k in "zxyd":
            newest_first = range(count - 1, max(-1, count - MOVING_AVERAGE_ELEMENTS - 1), -1)
            b.storage[k] = [b.raw[k][x] for x in newest_first]
        b.drop_front(self.last_stride_element + 1)  # C# would throw if a clean-up shortened the lists
        z_max, z_min, x_max, x_min, y_max, y_min = self.ranges
        if z_max - z_min >= o.min_acc_diff:
            if x_max - x_min >= o.min_hor_acc_diff or y_max - y_min >= o.min_hor_acc_diff:
                length = math.pow(z_max - z_min, 0.25) * o.K
                radians = self.step_heading * math.pi / 180
                self.X += length * math.sin(radians)
                self.Y += length * math.cos(radians)
                self.steps.append({"t": self.stride_t, "length_m": length, "heading_deg": self.step_heading,
                                   "x": self.X, "y": self.Y, "vertical_range": z_max - z_min})
            else:
                self.rejected += 1
        self.stride = False

    def step_tick(self, t, acc_z, acc_x, acc_y, degrees) -> None:
        """One 50 ms tick: collect; the step check and the main loop on their 200 ms cadence."""
        self.collect(t, acc_z, acc_x, acc_y, degrees)
        self.tick += 1
        period = STRIDE_CHECK_DELAY_MS // COLLECT_DELAY_MS
        if self.tick % period == 0:
            self.stride_check()
        if self.tick % period == self.o.main_phase % period:
            self.main_loop()


@dataclass
class PortResult(TrackResult):
    """The tracker's result shape, plus the number of steps the main loop's checks rejected."""

    rejected: int = 0


def run_port(recording: Recording, options: ThesisOptions = ThesisOptions()) -> PortResult:
    """Run the appendix program over a recording (resampled to its 20 Hz if need be)."""
    if not recording.has("heading"):
        raise ValueError("the thesis's program needs the compass 'heading' column")
    if abs(recording.rate_hz - RATE_HZ) > 1e-6 or not recording.timing()["regular"]:
        recording = resample_uniform(recording, RATE_HZ)
    scale = 1.0 / STANDARD_GRAVITY if options.acc_units == "g" else 1.0
    acc = recording.acc * scale
    degrees = wrap_degrees(recording.column("heading") + options.heading_offset_deg)
    port = ThesisPort(options)
    t = recording.t
    from pdr_lib.progress import bar

    block = 20_000  # ticks between progress updates (a 24 h recording has 1.7 M)
    with bar(total=len(t), desc="faithful port", unit="tick") as progress:
        for first in range(0, len(t), block):
            for i in range(first, min(first + block, len(t))):
                port.step_tick(float(t[i]), float(acc[i, 2]), float(acc[i, 0]), float(acc[i, 1]),
                               float(degrees[i]))
            progress.update(min(block, len(t) - first))
    columns = ["t", "length_m", "heading_deg", "x", "y", "vertical_range"]
    steps = pd.DataFrame(port.steps, columns=columns)
    return PortResult(steps, float(t[0]), (options.start_x, options.start_y), port.rejected)


#: The switches one at a time (and all together), as the notebook and DEVIATIONS.md show them.
VARIANTS = {
    "intended (default)": ThesisOptions(),
    "inputs as printed: Z, X, Z position globals": ThesisOptions(inputs="printed"),
    "y input reads Z (third line as printed)": ThesisOptions(inputs="y_from_z"),
    "extremum labels as printed": ThesisOptions(labels="printed"),
    "dangling else as printed": ThesisOptions(else_binding="printed"),
    "constants in m/s² (as the comments say)": ThesisOptions(acc_units="m/s2"),
    "everything as printed": PRINTED,
}
