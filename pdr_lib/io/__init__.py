"""Getting recordings in and out (the pipeline's first box): the recording format and its sidecar,
validation, atomic files, profiles, checkpoint files, phone placement and the phone-app importers.
"""
