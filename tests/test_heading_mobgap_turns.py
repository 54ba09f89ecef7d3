"""mobgap's INDIP turns as a heading truth (D-4.10): ``Turn_Start``/``Turn_End`` are seconds from the
recording's start and ``Turn_AngularVelocity`` the yaw rate [deg/s, counterclockwise about the
vertical]; integrated, it is the lower-back gyroscope's turn (the heading's clockwise sense flipped)."""

import numpy as np
import pytest

from pdr_lib.heading.setup import gyro_turns
from pdr_lib.io.recording import ensure_uniform, read_recording
from pdr_lib.paths import DATA
from pdr_lib.studies.heading_defaults import MOBGAP_ORIGINALS, mobgap_turns, turn_errors
from pdr_lib.track.batch import columns_of


def test_turn_errors_read_the_unwrapped_heading_at_each_turn_s_ends():
    t = np.arange(0.0, 20.0, 0.01)
    heading = (10.0 + 30.0 * np.clip(t - 5.0, 0.0, 10.0)) % 360.0  # 300° clockwise from 5 s to 15 s
    errors = turn_errors(t, heading, [(4.0, 16.0, 300.0), (5.0, 10.0, 140.0), (0.0, 3.0, -5.0)])
    assert errors == pytest.approx([0.0, 10.0, 5.0], abs=1e-6)


@pytest.mark.skipif(not MOBGAP_ORIGINALS.is_dir(), reason="the mobgap originals are not here")
def test_the_reference_turns_are_the_lower_back_gyroscope_s_turns():
    names = ["HA-001-Test11-Trial1", "HA-002-Test11-Trial1", "MS-001-Test11-Trial1"]
    gaps, tilted = [], []
    for name in names:
        turns = mobgap_turns(name)
        assert turns, name
        recording = ensure_uniform(read_recording(DATA / "mobgap" / f"{name}.csv"))
        # The body's z (the sensor's x, up) rate integrated, clockwise positive as a heading.
        gz = recording.samples["gz"].to_numpy(float)
        yaw = -np.rad2deg(np.concatenate([[0.0], np.cumsum(0.5 * (gz[1:] + gz[:-1]) * np.diff(recording.t))]))
        gap = turn_errors(recording.t, yaw, turns)
        assert (gap < np.abs([angle for _, _, angle in turns])).all()  # the same sign, every turn
        gaps.extend(gap)
        levelled = turn_errors(recording.t, gyro_turns(columns_of(recording), recording.rate_hz), turns)
        tilted.extend(levelled)
        for start, end, _ in turns:
            assert recording.t[0] <= start < end <= recording.t[-1]
    # 21 turns of 9-225°: the same sign and within 8° each (two sensors, one body).
    assert len(gaps) == 21 and max(gaps) < 8.0 and np.median(gaps) < 3.0
    # About the levelled vertical (the heading sources' gyroscope) the turns differ more.
    assert max(tilted) > 2 * max(gaps)
    assert mobgap_turns("HA-001-Test5-Trial1") == []
    assert mobgap_turns("XX-999-Test11-Trial1") is None  # no original: the set is left out
