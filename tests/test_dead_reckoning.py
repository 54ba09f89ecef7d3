"""The step-by-step loop: conventions on synthetic headings, and the tracker's own positions."""

import numpy as np

from pdr_lib.io.recording import read_recording
from pdr_lib.paths import DATA
from pdr_lib.track.batch import track
from pdr_lib.track.dead_reckoning import step_by_step
from pdr_lib.track.params import TrackerParams


def test_headings_move_north_east_south_west():
    path = step_by_step([1.0, 1.0, 1.0, 1.0], [0.0, 90.0, 180.0, 270.0], start=(10.0, 20.0))
    assert np.allclose(path[["x", "y"]].to_numpy(), [[10, 21], [11, 21], [11, 20], [10, 20]], atol=1e-12)


def test_loop_equals_the_tracker_on_a_real_walk():
    recording = read_recording(DATA / "mobgap" / "HA-001-Test11-Trial1.csv")
    steps = track(recording, TrackerParams(start_x=3.0, start_y=-2.0), heading="magnetometer").steps
    path = step_by_step(steps.length_m, steps.heading_deg, start=(3.0, -2.0))
    assert len(path) == len(steps) > 50
    assert np.allclose(path.x, steps.x, atol=1e-9) and np.allclose(path.y, steps.y, atol=1e-9)
