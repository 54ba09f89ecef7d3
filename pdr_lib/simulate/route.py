"""Routes for the walking simulator: polylines of waypoints on the floor.

Map frame (see :mod:`pdr_lib.conventions`): x east, y north, metres; headings in degrees clockwise
from north. Built in:

* ``"thesis"`` — the five checkpoints of Table 6.3.1 (ch. 6.3), walked 1 → 2 → 3 → 4 → 5;
  the segments are 25.37 + 22.76 + 28.53 + 22.76 = 99.42 m (the thesis prints 99.41 m);
* ``"straight"`` — from (0, 0) due north for ``length_m`` (75 m by default, Table 5.2.2).

Any other route is a list of (x, y) waypoints. The walker's centre of mass follows the polyline
exactly, so the walked length is the polyline's length and every waypoint is passed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pdr_lib.conventions import heading_from_east_north, wrap_degrees_signed

#: Table 6.3.1: true coordinates [m] of the five checkpoints of the evaluation route.
THESIS_CHECKPOINTS = [(49.09, 21.14), (49.09, 46.51), (71.85, 46.51), (71.85, 17.98), (49.09, 17.98)]
#: The largest waypoint coordinate [m]: a quarter of the Earth's circumference (routes are at most
#: 10 km long anyway).
MAX_COORDINATE_M = 1e7
#: Table 5.2.2: the straight walk's length [m].
STRAIGHT_LENGTH_M = 75.0


def route_polyline(route="thesis", length_m: float = STRAIGHT_LENGTH_M) -> np.ndarray:
    """Waypoints (K, 2) [m] of ``"thesis"``, ``"straight"`` (north, ``length_m``) or a list of (x, y)."""
    if isinstance(route, str):
        if route == "thesis":
            return np.array(THESIS_CHECKPOINTS, dtype=float)
        if route == "straight":
            if not np.isfinite(length_m) or length_m <= 0:
                raise ValueError(f"straight route length must be positive, got {length_m!r} m")
            return np.array([(0.0, 0.0), (0.0, float(length_m))])
        raise ValueError(f"unknown route {route!r}: use 'thesis', 'straight' or a list of (x, y) waypoints")
    points = np.asarray(route, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) < 2:
        raise ValueError("a route needs at least two (x, y) waypoints")
    if not np.all(np.isfinite(points)):
        raise ValueError("route waypoints must be finite numbers")
    if np.max(np.abs(points)) > MAX_COORDINATE_M:  # their differences would overflow (1e308 - -1e308)
        raise ValueError(f"route waypoints must lie within ±{MAX_COORDINATE_M:g} m, got "
                         f"{np.max(np.abs(points)):g}")
    if np.any(np.hypot(*np.diff(points, axis=0).T) < 0.01):
        raise ValueError("two consecutive route waypoints coincide (segments must be at least 1 cm)")
    return points


def parse_route_text(text: str) -> list[tuple[float, float]]:
    """``"x1,y1;x2,y2;..."`` → waypoints; raises ValueError naming the bad item."""
    points = []
    for i, item in enumerate(text.split(";")):
        parts = item.split(",")
        try:
            if len(parts) != 2:
                raise ValueError
            points.append((float(parts[0]), float(parts[1])))
        except ValueError:
            raise ValueError(f"route waypoint {i + 1} {item.strip()!r} is not 'x,y' in metres") from None
    return points


@dataclass
class Polyline:
    """A route with arc-length bookkeeping: position and direction at any distance along it."""

    points: np.ndarray

    def __post_init__(self):
        self.points = np.asarray(self.points, dtype=float)
        delta = np.diff(self.points, axis=0)
        self.segment_lengths = np.hypot(delta[:, 0], delta[:, 1])
        #: Distance along the route of each waypoint [m].
        self.vertex_s = np.concatenate([[0.0], np.cumsum(self.segment_lengths)])
        #: Heading of each segment [deg, cw from north].
        self.segment_headings = heading_from_east_north(delta[:, 0], delta[:, 1])

    @property
    def length(self) -> float:
        return float(self.vertex_s[-1])

    @property
    def turns(self) -> list[tuple[float, float]]:
        """(distance along the route [m], signed heading change [deg, + = clockwise]) per corner."""
        change = wrap_degrees_signed(np.diff(self.segment_headings))
        return [(float(s), float(d)) for s, d in zip(self.vertex_s[1:-1], change) if abs(d) > 1e-9]

    def position(self, s) -> tuple[np.ndarray, np.ndarray]:
        """East, north [m] of the points at distances ``s`` along the route (clipped to its ends)."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        x = np.interp(s, self.vertex_s, self.points[:, 0])
        y = np.interp(s, self.vertex_s, self.points[:, 1])
        return x, y
