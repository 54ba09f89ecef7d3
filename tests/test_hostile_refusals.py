"""Issue 23, part C: a broken input gives a refusal (one line, exit 2) or a stated repair, never a number.

Every case is generated here from the simulated thesis walk and each defect case failed
on the code before it: a confident answer from a broken input, or a traceback. The helpers
(``refused``: exit 2 and one ``pdr: error:`` line) are those of ``tests/test_hostile.py``.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from test_hostile import sidecar_of, succeeds, variant

from pdr_lib.simulate import simulate_walk, write_walk


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    """The simulated thesis walk (seed 1, 20 Hz, 144 steps, 99.42 m) as CSV + sidecar."""
    return write_walk(simulate_walk(seed=1), tmp_path_factory.mktemp("walk") / "walk.csv")


def _without_rate(walk):
    meta = sidecar_of(walk)
    meta.pop("rate_hz", None)
    return meta


# ------------------------------------------------------------------ regularity on the whole time axis

def test_a_rate_change_inside_the_file_is_found_and_resampled(capsys, tmp_path, walk):
    samples = pd.read_csv(walk)
    change = int(len(samples) * 0.55)  # 20 Hz for 55 % of the walk, then every other sample: 10 Hz
    path = variant(walk, tmp_path, samples=pd.concat([samples.iloc[:change], samples.iloc[change::2]]),
                   meta=_without_rate(walk))
    out, _ = succeeds(capsys, "info", path, "--json")
    info = json.loads(out)
    assert info["regular"] is False
    at = samples["t"].iloc[change - 1]
    assert "from 20 Hz to 10 Hz" in info["timing_anomaly"] and f"{at:g}" in info["timing_anomaly"]
    out, err = succeeds(capsys, "track", path, "--json")
    assert "resampled" in err and "the rate changes from 20 Hz to 10 Hz" in err
    true_m = sidecar_of(walk)["truth"]["distance_m"]
    assert abs(json.loads(out)["distance_m"] - true_m) < 0.05 * true_m  # used as 20 Hz: 8.6 % short


def test_a_burst_of_dropped_samples_is_found_and_resampled(capsys, tmp_path, walk):
    samples = pd.read_csv(walk)
    keep = np.ones(len(samples), dtype=bool)
    keep[1000:1400:2] = False  # 200 samples lost in 20 s: every interval there is twice the median
    path = variant(walk, tmp_path, samples=samples[keep], meta=_without_rate(walk))
    out, _ = succeeds(capsys, "info", path, "--json")
    info = json.loads(out)
    assert info["regular"] is False and info["gaps"] == []
    assert "burst" in info["timing_anomaly"] and "about 200 samples missing" in info["timing_anomaly"]
    out, err = succeeds(capsys, "track", path, "--json")
    assert "about 200 samples missing" in err
    assert json.loads(out)["n_steps"] == 144  # as the walk itself (139 when used as uniformly sampled)


def test_jitter_without_drift_stays_regular(capsys, tmp_path, walk):
    samples = pd.read_csv(walk)
    rng = np.random.default_rng(3)
    samples["t"] += rng.uniform(-0.004, 0.004, len(samples))  # ±8 % of an interval, no drift
    path = variant(walk, tmp_path, samples=samples, meta=_without_rate(walk))
    out, _ = succeeds(capsys, "info", path, "--json")
    assert json.loads(out)["regular"] is True and json.loads(out)["timing_anomaly"] is None
