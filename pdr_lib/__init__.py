"""pdr_lib — pedestrian dead reckoning after a 2009 thesis: read → filter → detect → length → heading → track.

Conventions (units, body and map frames, heading) are in :mod:`pdr_lib.conventions`;
the recording format in :mod:`pdr_lib.io.recording`.
"""

import importlib

__version__ = "0.1.0"
__all__ = ["Recording", "RecordingError", "read_recording", "write_recording", "__version__"]


def __getattr__(name):
    # Loaded on first use, so that `pdr --help` starts without numpy and pandas.
    if name in __all__:
        return getattr(importlib.import_module(".io.recording", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
