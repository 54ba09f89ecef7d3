"""The position rows of ``make defaults`` (D-0.8): the whole default pipeline at surveyed checkpoints,
without fixes, beside find_peaks + a constant step + the uncalibrated magnetometer (and the heading
column where a recording has one)."""

import numpy as np
import pandas as pd
import pytest

from pdr_lib.io.recording import read_recording
from pdr_lib.paths import DATA
from pdr_lib.studies import defaults as ds
from pdr_lib.studies import defaults_sets

#: Two short hand-held walks of data/ms-indoor (8.6 m and 18.2 m, three surveyed points each).
WALKS = ("5dd5205350e04e0006f5645c", "5dd3a34c44333f00067aa5c0")


@pytest.fixture(scope="module")
def two_walks():
    recordings = {name: read_recording(DATA / "ms-indoor" / f"{name}.csv") for name in WALKS}
    cases = [ds._position_case(name, defaults_sets.without_placement(recording))
             for name, recording in recordings.items()]
    indoor = defaults_sets.StudySet("ms-indoor", cases, group="phones", map_frame=True)
    errors = ds.position_errors([indoor])
    return indoor, errors, ds.position_rows(errors)


def test_the_position_rows_on_two_walks(two_walks):
    indoor, errors, table = two_walks
    # The baseline first, then the one candidate, then the rows that split it into its parts; no
    # heading-column baseline: these walks have no heading column.
    assert list(table.index) == [ds.BASELINE["position"], ds.DEFAULT_PIPELINE, *ds.POSITION_PARTS]
    assert set(table["kind"]) == {"position"} and list(table.columns) == ["kind", "ms-indoor"]
    # Every row scores the same checkpoints: the points after the first of each walk (2 + 2).
    assert errors.groupby("row").size().eq(4).all()
    assert set(errors["walk"]) == set(WALKS)
    # A cell is the 75th percentile of the set's pooled checkpoint errors.
    default = errors.loc[errors["row"] == ds.DEFAULT_PIPELINE, "error_m"]
    assert table.loc[ds.DEFAULT_PIPELINE, "ms-indoor"] == pytest.approx(np.percentile(default, 75))
    # Measured when this test was written (zero crossing, 0.6 m steps shortened at turns, the smoothed
    # gyro + magnetometer, the map's rotation from the other walk).
    assert table.loc[ds.DEFAULT_PIPELINE, "ms-indoor"] == pytest.approx(4.60, abs=0.1)
    behind = ds.walks_behind(errors)
    assert list(behind["walks"]) == [2]


def test_the_position_choice_falls_back_to_the_baseline_where_the_default_loses(two_walks):
    indoor, _, table = two_walks
    chosen = ds.choices(table, [], [indoor])
    assert list(chosen["default"]) == ["position (whole pipeline)"]  # one set: nothing to leave out
    expected = (ds.BASELINE["position"] if table.loc[ds.DEFAULT_PIPELINE, "ms-indoor"]
                > table.loc[ds.BASELINE["position"], "ms-indoor"] else ds.DEFAULT_PIPELINE)
    assert chosen["chosen on the others"].iloc[0] == expected
    # The parts rows are never chosen, even where one is best.
    assert not chosen["chosen on the others"].isin(ds.POSITION_PARTS).any()


def test_a_default_loses_where_any_baseline_beats_it():
    first, column = ds.baselines("position")
    table = pd.DataFrame.from_dict({first: {"a": 8.0, "b": 5.0}, column: {"a": 6.0, "b": np.nan},
                                    ds.DEFAULT_PIPELINE: {"a": 7.0, "b": 4.0}}, orient="index")
    table.insert(0, "kind", "position")
    # Better than the magnetometer on a, worse than the heading column there; b has no column.
    assert ds.loses(table, ds.DEFAULT_PIPELINE, ["a", "b"]) == ["a"]
    assert ds.best_baseline(table, "a") == 6.0 and ds.best_baseline(table, "b") == 5.0
    out = ds.leave_one_set_out(table, ["a", "b"], candidates=[ds.DEFAULT_PIPELINE]).set_index("left out")
    assert bool(out.loc["a", "loses there"]) and out.loc["a", "baseline there"] == 6.0
    assert not bool(out.loc["b", "loses there"])
