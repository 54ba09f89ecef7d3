"""A person's profile: what calibration learned about them and their devices, in one JSON file.

``pdr calibrate steps …`` fills the ``step_length`` section and ``pdr calibrate compass …`` the
``compass`` section of the same file; ``pdr track --profile me.json`` reads both. The file is
versioned and human-readable (indented JSON, SI units, each section saying what it was fitted on)::

    {"version": 1,
     "person": {"height_m": 1.78},
     "step_length": {"model": "...", "params": {...}, "fitted_on": [...]},
     "compass": {"offset_uT": [...], "soft_iron": [[...]], "fitted_on": [...]}}

Sections are written by their own calibrations and left alone by the others. Every write is atomic
(:mod:`pdr_lib.io.files`), so a crash never leaves half a profile, and every update (read, change one
section, write) holds an exclusive lock on ``.NAME.lock`` beside the profile, so two calibrations of
one profile at once (``pdr calibrate steps`` and ``pdr calibrate compass``) both keep their section.
"""

from __future__ import annotations

import json
from pathlib import Path

from pdr_lib.io.files import lock_beside, write_text_atomic
from pdr_lib.io.json_files import load_json, located
from pdr_lib.io.validate import (
    MAX_SOFT_IRON_CONDITION,
    MAX_SOFT_IRON_ENTRY,
    ValidationError,
    check_parameter,
    printable,
)

VERSION = 1


class ProfileError(ValueError):
    """A profile file that cannot be used (the message names the file and the field)."""


def load_profile(path, must_exist: bool = True) -> dict:
    """The profile at ``path``; an empty one when it does not exist and ``must_exist`` is False."""
    path = Path(path)
    if not path.exists():
        if must_exist:
            raise ProfileError(f"{path}: no such profile")
        return {"version": VERSION}
    try:
        profile = load_json(path, what="profile")
    except ValidationError as error:
        raise ProfileError(located(path, error)) from None
    if not isinstance(profile, dict):
        raise ProfileError(f"{path}: a profile is a JSON object, got {type(profile).__name__}")
    version = profile.get("version")
    if version != VERSION:
        raise ProfileError(f"{path}: field 'version': expected {VERSION}, got {version!r}")
    for name, section in profile.items():
        if name != "version" and not isinstance(section, dict):
            raise ProfileError(f"{path}: field {name!r}: expected an object, got {type(section).__name__}")
    if "height_m" in (profile.get("person") or {}):  # the range of --height
        try:
            check_parameter("height_m", profile["person"]["height_m"], "person.height_m")
        except ValidationError as error:
            raise ProfileError(f"{path}: field '{error.field}': {error}") from None
    if profile.get("compass"):  # an empty section is no section (pdr track says so)
        check_compass_section(profile["compass"], path)
    return profile


def check_compass_section(section: dict, path) -> None:
    """The ``compass`` section's numbers: ``offset_uT`` 2 or 3 numbers each within the magnetometer
    columns' range, ``soft_iron`` the matching square matrix, finite, not singular or mirrored
    (:data:`pdr_lib.io.validate.MAX_SOFT_IRON_CONDITION`); :class:`ProfileError` naming the field."""
    import numpy as np

    where = f"{path}: field 'compass"
    offset = section.get("offset_uT")
    if not isinstance(offset, list) or len(offset) not in (2, 3):
        raise ProfileError(f"{where}.offset_uT': expected a list of 2 or 3 numbers [µT], got "
                           f"{printable(repr(offset), 40)}")
    for i, value in enumerate(offset):
        try:
            check_parameter("offset_uT", value, f"compass.offset_uT[{i}]")
        except ValidationError as error:
            raise ProfileError(f"{path}: field '{error.field}': {error}") from None
    n = len(offset)
    matrix = section.get("soft_iron", np.eye(n).tolist())
    if not (isinstance(matrix, list) and len(matrix) == n
            and all(isinstance(row, list) and len(row) == n for row in matrix)
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for row in matrix for v in row)):
        raise ProfileError(f"{where}.soft_iron': expected a {n}×{n} list of numbers (one row per "
                           f"offset component), got {printable(repr(matrix), 40)}")
    values = np.asarray(matrix, dtype=float)
    if not np.all(np.isfinite(values)) or np.abs(values).max() > MAX_SOFT_IRON_ENTRY:
        raise ProfileError(f"{where}.soft_iron': entries must be finite and at most {MAX_SOFT_IRON_ENTRY:g}"
                           " in size")
    singular = np.linalg.svd(values, compute_uv=False)
    if singular[-1] <= 0 or singular[0] / singular[-1] > MAX_SOFT_IRON_CONDITION \
            or np.linalg.det(values) <= 0:
        raise ProfileError(f"{where}.soft_iron': the matrix is singular, mirrored or stretches one axis "
                           f"more than {MAX_SOFT_IRON_CONDITION:g}× another: not a soft-iron correction "
                           "(run pdr calibrate compass again)")


def profile_lock(path):
    """``with profile_lock(p):`` — no other update of the profile ``p`` runs meanwhile (a file lock,
    across processes). Hold it from the read a section is computed from to the write of that section;
    it is not re-entrant: inside it, call :func:`update_profile` with ``locked=True``."""
    return lock_beside(path)


def update_profile(path, section: str, values: dict, person: dict | None = None, *,
                   locked: bool = False) -> dict:
    """Replace one section of the profile at ``path`` (created when missing); returns the profile.

    The read and the write happen under :func:`profile_lock` (taken here unless ``locked``: the
    caller holds it), so a section another process writes meanwhile is kept, not lost."""
    if not locked:
        with profile_lock(path):
            return update_profile(path, section, values, person, locked=True)
    profile = load_profile(path, must_exist=False)
    profile[section] = values
    if person:
        profile["person"] = {**profile.get("person", {}), **person}
    text = json.dumps(profile, indent=2, sort_keys=True, allow_nan=False) + "\n"
    write_text_atomic(path, text)
    return profile
