"""pdr_lib — pedestrian dead reckoning after a 2009 thesis: read → filter → detect → length → heading → track.

Conventions (units, body and map frames, heading) are in :mod:`pdr_lib.conventions`;
the recording format in :mod:`pdr_lib.recording`.
"""

from .recording import Recording, RecordingError, read_recording, write_recording

__version__ = "0.1.0"
__all__ = ["Recording", "RecordingError", "read_recording", "write_recording", "__version__"]
