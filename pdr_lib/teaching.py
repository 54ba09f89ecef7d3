"""Notebook parameters and result checks that hold at the defaults and relax when a knob is turned.

Every chapter notebook starts with a parameters cell (tagged ``parameters``)::

    seed = 1              # which simulated walk
    smoothing_s = 0.2     # peak detector's smoothing window [s]
    check = teaching.Checks(globals(), seed=1, smoothing_s=0.2)   # ← the defaults

The keyword arguments are the defaults; the current values are read from the notebook's globals by
name. Result cells then check their numbers through ``check``::

    check.close("F1 on HA-001", f1, 0.95, tol=0.02)

At the defaults that is a silent ``assert`` (a failure stops ``make test``; a pass prints nothing,
so a reader sees the results, not the receipts); with any parameter changed
it prints the value beside the default-run expectation and asserts nothing, so a student's
experiment runs end to end and says plainly which checks it skipped. Checks that hold for any
parameters (a count is not negative, F1 lies in [0, 1]) stay plain ``assert`` statements.
"""

from __future__ import annotations

import math
import os

#: ``PDR_REMEASURE=1``: a failed check at the defaults prints ``FAIL …`` and the notebook runs on, so
#: one run lists every number a deliberate change moved (a maintainer's tool; CI never sets it).
REMEASURE_ENV = "PDR_REMEASURE"


class Checks:
    """Result checks of one notebook run: asserted at the defaults, reported otherwise."""

    def __init__(self, namespace: dict, **defaults):
        missing = [name for name in defaults if name not in namespace]
        if missing:
            raise NameError(f"parameters cell: {', '.join(missing)} not defined before Checks(...)")
        self.defaults = dict(defaults)
        self.values = {name: namespace[name] for name in defaults}
        self.changed = {name: value for name, value in self.values.items() if value != defaults[name]}
        self.skipped = 0
        print(self.status())

    @property
    def at_defaults(self) -> bool:
        return not self.changed

    def status(self) -> str:
        if self.at_defaults:
            return "parameters at their defaults: the result cells assert their numbers"
        turned = ", ".join(
            f"{name}={value!r} (default {self.defaults[name]!r})" for name, value in self.changed.items()
        )
        return f"parameters changed: {turned}; the result cells report their numbers and assert nothing"

    def close(self, what: str, value: float, expected: float, tol: float, unit: str = "") -> bool:
        """``|value − expected| ≤ tol`` at the defaults; returns whether it held."""
        held = bool(abs(float(value) - float(expected)) <= tol) and not math.isnan(float(value))
        unit = f" {unit}" if unit else ""
        expectation = f"{_fmt(expected)} ± {_fmt(tol)}{unit}"
        return self._report(held, f"{what} = {_fmt(value)}{unit} (defaults: {expectation})")

    def allclose(self, what: str, values, expected, atol: float, unit: str = "") -> bool:
        """Every ``|values[i] − expected[i]| ≤ atol`` at the defaults (a row of a table)."""
        values = [float(v) for v in values]
        held = len(values) == len(expected) and all(
            abs(v - float(e)) <= atol and not math.isnan(v) for v, e in zip(values, expected, strict=False))
        unit = f" {unit}" if unit else ""
        shown = "/".join(_fmt(round(v, 2)) for v in values)
        wanted = "/".join(_fmt(float(e)) for e in expected)
        return self._report(held, f"{what} = {shown}{unit} (defaults: {wanted} ± {_fmt(atol)}{unit})")

    def equal(self, what: str, value, expected) -> bool:
        """``value == expected`` at the defaults (counts, labels)."""
        return self._report(bool(value == expected), f"{what} = {_fmt(value)} (defaults: {_fmt(expected)})")

    def between(self, what: str, value: float, low: float, high: float, unit: str = "") -> bool:
        """``low ≤ value ≤ high`` at the defaults."""
        held = bool(low <= float(value) <= high)
        unit = f" {unit}" if unit else ""
        expectation = f"within {_fmt(low)}–{_fmt(high)}{unit}"
        return self._report(held, f"{what} = {_fmt(value)}{unit} (defaults: {expectation})")

    def holds(self, what: str, condition: bool) -> bool:
        """A statement about the results (e.g. "the tracker beats the port") at the defaults."""
        return self._report(bool(condition), what)

    def _report(self, held: bool, line: str) -> bool:
        if self.at_defaults:
            if not held and os.environ.get(REMEASURE_ENV, "") not in ("", "0"):
                print(f"FAIL {line}")  # re-measuring after a deliberate change: list every check, raise none
                return held
            assert held, f"at the defaults, expected: {line}"
        else:
            self.skipped += 1
            print(f"{'same' if held else 'DIFF'} {line} — not asserted")
        return held


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)
