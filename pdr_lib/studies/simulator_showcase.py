"""What notebook 07 and its evidence measure of the simulator, effect by effect.

Kept here so the notebook holds only the idea: :func:`effect_table` switches each sensor effect on
alone and measures what it does; the notebook's figures are drawn by :mod:`pdr_lib.plots.simulator`.
Units: m/s², µT, degrees, Hz.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pdr_lib.conventions import wrap_degrees_signed
from pdr_lib.simulate import sensors
from pdr_lib.simulate.core import simulate_walk

#: Every switchable effect off: the baseline of :func:`effect_table`.
ALL_OFF = {name: False for name in sensors.DEFAULT_EFFECTS}


def heading_error(walk) -> np.ndarray:
    """Compass column minus the true magnetic heading of the sensor's x axis, while walking [deg]."""
    rec, path = walk.recording, walk.truth_path
    walking = (rec.t > rec.truth["walk_start"]) & (rec.t < rec.truth["walk_end"])
    magnetic = path["sensor_heading_deg"].to_numpy() - rec.meta["declination_deg"]
    return wrap_degrees_signed(rec.column("heading") - magnetic)[walking]


def effect_table(route="thesis", user="B", seed=1, rate_hz=20.0) -> pd.DataFrame:
    """Each effect alone on top of :data:`ALL_OFF`: its change of az and of |m|, and the compass error."""
    base = simulate_walk(route=route, user=user, seed=seed, rate_hz=rate_hz, effects=ALL_OFF)
    rows = [_effect_row("none (baseline)", base, base)]
    for name in sensors.DEFAULT_EFFECTS:
        if name in ("jitter", "drops"):
            continue  # they change the sample times; shown apart in the notebook
        alone = dict(ALL_OFF, **{name: True})
        walk = simulate_walk(route=route, user=user, seed=seed, rate_hz=rate_hz, effects=alone)
        rows.append(_effect_row(name, walk, base))
    return pd.DataFrame(rows)


def _effect_row(name, walk, base) -> dict:
    rec, ref = walk.recording, base.recording
    error = heading_error(walk)
    columns = ["mx", "my", "mz"]
    mag_change = rec.samples[columns].to_numpy() - ref.samples[columns].to_numpy()
    return {
        "effect": name,
        "az_rms_change_ms2": float(np.sqrt(np.mean((rec.column("az") - ref.column("az")) ** 2))),
        "mag_rms_change_uT": float(np.sqrt(np.mean(np.sum(mag_change**2, axis=1)))),
        "heading_rms_error_deg": float(np.sqrt(np.mean(error**2))),
        "heading_max_error_deg": float(np.max(np.abs(error))),
    }
