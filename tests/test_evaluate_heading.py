"""Scoring headings against surveyed segments (evaluate_heading): bearings, floor rotation, oracle."""

import numpy as np
import pandas as pd
import pytest

from pdr_lib.evaluation.heading import (
    bearing_errors,
    floor_bearing_error,
    segment_bearings,
    within_walk_errors,
)
from pdr_lib.heading.circular import circular_median_deg

#: A square walked clockwise from the origin: north, east, south, west; 10 m legs, 10 s each.
CHECKPOINTS = [{"t": t, "x": x, "y": y} for t, x, y in
               ((0.0, 0.0, 0.0), (10.0, 0.0, 10.0), (20.0, 10.0, 10.0), (30.0, 10.0, 0.0), (40.0, 0.0, 0.0),
                (41.0, 0.0, 1.0))]


def _headings(offset=0.0):
    t = np.arange(0, 41, 0.1)
    return t, (np.array([0.0, 90.0, 180.0, 270.0, 0.0])[np.minimum((t // 10).astype(int), 4)] + offset) % 360


def test_segment_bearings_are_clockwise_from_north_and_short_ones_are_dropped():
    t, h = _headings()
    table = segment_bearings(t, h, CHECKPOINTS, min_length_m=4.0)
    assert table.true_deg.tolist() == pytest.approx([0.0, 90.0, 180.0, 270.0])  # the 1 m leg is dropped
    # The samples at each leg's ends belong to both legs: the mean is off by < 3° here, not more.
    assert np.all(np.abs(table.error_deg) < 3.0)


def test_floor_bearing_error_is_learned_from_the_other_walks_only():
    t, h = _headings()
    tables = {name: segment_bearings(t, (h + offset) % 360, CHECKPOINTS)
              for name, offset in (("a", 20.0), ("b", 20.0), ("c", 50.0))}
    assert floor_bearing_error(tables, leave_out="c") == pytest.approx(20.0, abs=3.0)
    errors = bearing_errors(tables)
    c = errors[errors.recording == "c"]
    assert np.all(np.abs(c.abs_error_deg - 30.0) < 3.0)  # c's own 30° extra is not absorbed
    assert np.all(errors[errors.recording == "a"].abs_error_deg < 3.0)


def test_the_oracle_removes_a_walk_offset_but_not_segment_to_segment_errors():
    segments = pd.DataFrame({"recording": ["a"] * 4 + ["b"], "error_deg": [30.0, 32.0, 28.0, 40.0, 5.0]})
    oracle = within_walk_errors(segments)
    assert len(oracle) == 4  # walk b has one segment: left out
    assert sorted(oracle.tolist()) == pytest.approx([0.0, 2.0, 2.0, 10.0])
    assert circular_median_deg([359.0, 1.0, 3.0]) == pytest.approx(1.0)
