"""pdr_lib — pedestrian dead reckoning after a 2009 thesis: read → filter → detect → length → heading → track.

Conventions (units, body and map frames, heading) are in :mod:`pdr_lib.conventions`;
the recording format in :mod:`pdr_lib.io.recording`.
"""

import importlib

__version__ = "0.1.0"
__all__ = ["Recording", "RecordingError", "read_recording", "write_recording", "__version__"]
#: Where each name of ``__all__`` lives (``__version__`` is here).
_HOMES = {"Recording": ".io.recording", "RecordingError": ".io.format", "read_recording": ".io.recording",
          "write_recording": ".io.recording"}


def __getattr__(name):
    # Loaded on first use, so that `pdr --help` starts without numpy and pandas.
    if name in _HOMES:
        return getattr(importlib.import_module(_HOMES[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
