"""``pdr track --fixes``: the tracker's steps fused with landmark fixes (a helper of commands/track.py)."""

from __future__ import annotations

import numpy as np

from pdr_lib.cli.main import InputError
from pdr_lib.evaluation.walks import steps_track
from pdr_lib.track.fixes import FixesError, apply_fixes, check_fixes_within, read_fixes
from pdr_lib.track.positions import position_at


def track_with_fixes(result, path, method: str = "smooth", span=None) -> np.ndarray:
    """Rows t, x, y of ``result`` (a TrackResult) corrected by the fixes in ``path``, in their frame;
    ``span`` (start, end) [s] of the recording, which every fix must fall within."""
    try:
        fixes = read_fixes(path)
        if span is not None:
            check_fixes_within(fixes, span[0], span[1], str(path))
    except FixesError as error:
        raise InputError(str(error)) from None
    if not fixes:
        raise InputError(f"{path}: no fixes in the list")
    if method == "snap":
        from pdr_lib.track.fixes import snap_to_fixes

        return snap_to_fixes(steps_track(result.steps, result.start_t, result.start), fixes)
    return apply_fixes(result.steps, fixes, start_t=result.start_t, start=result.start,
                       smooth=method == "smooth").track


def steps_on_track(steps, positions):
    """The steps with ``x, y`` taken from the fused track at each step's time (for ``--csv``)."""
    at = position_at(positions, steps["t"].to_numpy(float))
    return steps.assign(x=at[:, 0], y=at[:, 1])
