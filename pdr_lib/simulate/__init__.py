"""The walking simulator: waist-worn accelerometer and compass recordings with exact ground truth.

``simulate_walk(route, user, pace, rate_hz, seed, length_m, standing_s, effects)`` returns a
:class:`Walk` with

* ``recording`` — a :class:`pdr_lib.io.recording.Recording`: ``t`` [s], ``ax, ay, az`` [m/s², sensor
  frame FLU], ``mx, my, mz`` [µT], ``heading`` (HMR3300: *magnetic* heading, true − declination,
  with its errors, held at 8 Hz), ``pitch, roll`` [deg]; sidecar metadata and ``truth``
  (``step_times`` = heel strikes, ``step_lengths``, ``step_feet``, ``checkpoints``, ``distance_m``);
* ``truth_path`` — per sample ``t, x, y`` [m, x east, y north] and ``heading_deg`` (true heading of
  the walker's trunk), plus ``sensor_heading_deg`` (of the sensor's x axis, with the pelvis's
  rotation), ``course_deg`` (direction of travel) and ``distance_m`` along the route.

``write_walk(walk, "walk.csv")`` writes walk.csv, walk.json and walk.truth.csv; ``read_walk`` reads
them back. The modules:
:mod:`.route` (waypoints), :mod:`.walker` (gait model), :mod:`.sensors` (H48C, field, HMR3300,
timing), :mod:`.core` (the pipeline), :mod:`.realism` (comparison with real recordings).
"""

from pdr_lib.simulate.core import Walk, read_walk, simulate_walk, truth_path_file, write_walk
from pdr_lib.simulate.route import THESIS_CHECKPOINTS, Polyline, parse_route_text, route_polyline
from pdr_lib.simulate.sensors import ATHENS_FIELD, DEFAULT_EFFECTS
from pdr_lib.simulate.walker import USERS, Walker, nominal_pace

__all__ = [
    "ATHENS_FIELD", "DEFAULT_EFFECTS", "THESIS_CHECKPOINTS", "USERS", "Polyline", "Walk", "Walker",
    "nominal_pace", "parse_route_text", "read_walk", "route_polyline", "simulate_walk", "truth_path_file",
    "write_walk",
]
