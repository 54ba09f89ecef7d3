"""Step length models of thesis ch. 5.1 (constant) and 5.2 (Weinberg).

Weinberg: ``L = K · (A_max − A_min)^(1/4)`` with A the vertical acceleration over one step.
Units: A in m/s² inside the library; K is *dimensioned* — its value depends on the unit ΔA is
expressed in, so every K here travels with its unit, ``"m/s2"`` or ``"g"``:
``K_(m/s²) = K_g / g^(1/4)`` (g^(1/4) = 1.7696 for g = 9.80665 m/s²). Length in m.

The thesis prints K ≈ 0.55 (Table 5.2.1, ch. 5.2) and codes K = 0.95 (appendix P2); which unit each
goes with is decided by measurement in DEVIATIONS.md (D-5.1).

Reference: H. Weinberg, "Using the ADXL202 in pedometer and personal navigation applications",
Analog Devices AN-602, 2002.
"""

from __future__ import annotations

import numpy as np

from .conventions import STANDARD_GRAVITY

UNITS = ("m/s2", "g")
#: The constant the thesis's code uses (appendix P2) and its table's typical value (ch. 5.2).
K_CODE = 0.95
K_TABLE = 0.55


def _check_units(units: str) -> None:
    if units not in UNITS:
        raise ValueError(f"K units must be one of {UNITS}, got {units!r}")


def convert_K(K: float, from_units: str, to_units: str) -> float:
    """The same Weinberg constant for ΔA expressed in another unit."""
    _check_units(from_units)
    _check_units(to_units)
    if from_units == to_units:
        return float(K)
    factor = STANDARD_GRAVITY ** 0.25
    return float(K / factor) if from_units == "g" else float(K * factor)


def weinberg(delta_a, K: float = K_CODE, units: str = "g"):
    """Step length [m] from the vertical acceleration range ``delta_a`` [m/s²] of each step.

    ``units`` says which unit ``K`` belongs to; ``delta_a`` is always given in m/s².
    """
    _check_units(units)
    delta = np.maximum(np.asarray(delta_a, dtype=float), 0.0)
    if units == "g":
        delta = delta / STANDARD_GRAVITY
    return K * np.power(delta, 0.25)


def fit_weinberg_K(delta_a, true_lengths, units: str = "g") -> float:
    """Least-squares K making :func:`weinberg` match ``true_lengths`` [m] (one value per step)."""
    root = weinberg(delta_a, 1.0, units)
    true_lengths = np.asarray(true_lengths, dtype=float)
    return float(np.dot(root, true_lengths) / np.dot(root, root))


def constant(n_steps: int, length_m: float = 0.5) -> np.ndarray:
    """Ch. 5.1: every step the same length (the thesis's example 0.5 m)."""
    return np.full(int(n_steps), float(length_m))
