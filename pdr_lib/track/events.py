"""What the tracker emits: one :class:`StepEvent` per step, as objects or as columns, and the
:class:`TrackResult` of a whole recording.

A :class:`StepEvent` carries what later stages need — time ``t`` [s], ``length_m``, ``heading_deg``
[deg, cw from north] and the position after it [m, x east, y north] — so a landmark or map stage can
consume the stream of events without knowing which detector, model or source made them. The batch
path keeps the steps as columns (name → array, :data:`STEP_COLUMNS`), without one Python object per
step.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

#: The columns of a step (the fields of :class:`StepEvent`), in order.
STEP_COLUMNS = ("t", "index", "length_m", "heading_deg", "x", "y", "vertical_range", "duration", "variance",
                "excursion", "turn_deg")


@dataclass(frozen=True)
class StepEvent:
    """One accepted step: time [s], sample index, length [m], heading [deg], position after it [m]."""

    t: float
    index: int
    length_m: float
    heading_deg: float
    x: float
    y: float
    vertical_range: float  # raw a_z max − min over the step [m/s²]
    duration: float = float("nan")  # s since the previous step (NaN: first step or after a pause)
    variance: float = float("nan")  # of the vertical acceleration over the step [(m/s²)²]
    excursion: float = float("nan")  # vertical excursion over the step [m]
    turn_deg: float = float("nan")  # heading change per step (half the stride's) [deg]


def no_steps() -> dict[str, np.ndarray]:
    """Step columns with no rows."""
    return {name: np.empty(0, dtype=np.int64 if name == "index" else float) for name in STEP_COLUMNS}


def events_of(columns: Mapping[str, np.ndarray]) -> list[StepEvent]:
    """One :class:`StepEvent` per row of step columns."""
    rows = zip(*(columns[name].tolist() for name in STEP_COLUMNS))
    return [StepEvent(*row) for row in rows]


def events_frame(events: list[StepEvent]) -> pd.DataFrame:
    return pd.DataFrame([e.__dict__ for e in events], columns=list(STEP_COLUMNS))


def steps_frame(columns: list[Mapping[str, np.ndarray]]) -> pd.DataFrame:
    """One DataFrame of the step columns of several chunks
    (:meth:`pdr_lib.track.tracker.Tracker.update_columns`)."""
    columns = list(columns) or [no_steps()]
    return pd.DataFrame({name: np.concatenate([c[name] for c in columns]) for name in STEP_COLUMNS})


@dataclass
class TrackResult:
    """Steps (one row per step) and the track: the start point then the position after each step."""

    steps: pd.DataFrame
    start_t: float
    start: tuple[float, float]

    @property
    def track(self) -> np.ndarray:
        """Array (n_steps + 1, 3) of ``t, x, y``."""
        head = np.array([[self.start_t, *self.start]])
        return np.vstack((head, self.steps[["t", "x", "y"]].to_numpy())) if len(self.steps) else head

    @property
    def distance_m(self) -> float:
        return float(self.steps["length_m"].sum()) if len(self.steps) else 0.0
