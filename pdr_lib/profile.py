"""A person's profile: what calibration learned about them and their devices, in one JSON file.

``pdr calibrate steps …`` fills the ``step_length`` section and ``pdr calibrate compass …`` the
``compass`` section of the same file; ``pdr track --profile me.json`` reads both. The file is
versioned and human-readable (indented JSON, SI units, each section saying what it was fitted on)::

    {"version": 1,
     "person": {"height_m": 1.78},
     "step_length": {"model": "...", "params": {...}, "fitted_on": [...]},
     "compass": {"offset_uT": [...], "soft_iron": [[...]], "fitted_on": [...]}}

Sections are written by their own calibrations and left alone by the others. Every write is atomic
(:mod:`pdr_lib.files`), so a crash never leaves half a profile.
"""

from __future__ import annotations

import json
from pathlib import Path

from .files import UnreadableFile, read_limited, write_text_atomic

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
    if path.is_dir():
        raise ProfileError(f"{path}: is a directory, not a profile file")
    try:
        profile = json.loads(read_limited(path, what="profile").decode("utf-8"))
    except UnreadableFile as error:
        raise ProfileError(str(error)) from None
    except UnicodeDecodeError:
        raise ProfileError(f"{path}: not a UTF-8 text file") from None
    except json.JSONDecodeError as error:
        raise ProfileError(f"{path}: line {error.lineno}, column {error.colno}: not valid JSON"
                           f" ({error.msg})") from None
    if not isinstance(profile, dict):
        raise ProfileError(f"{path}: a profile is a JSON object, got {type(profile).__name__}")
    version = profile.get("version")
    if version != VERSION:
        raise ProfileError(f"{path}: field 'version': expected {VERSION}, got {version!r}")
    for name, section in profile.items():
        if name != "version" and not isinstance(section, dict):
            raise ProfileError(f"{path}: field {name!r}: expected an object, got {type(section).__name__}")
    return profile


def update_profile(path, section: str, values: dict, person: dict | None = None) -> dict:
    """Replace one section of the profile at ``path`` (created when missing); returns the profile."""
    profile = load_profile(path, must_exist=False)
    profile[section] = values
    if person:
        profile["person"] = {**profile.get("person", {}), **person}
    text = json.dumps(profile, indent=2, sort_keys=True, allow_nan=False) + "\n"
    write_text_atomic(path, text)
    return profile
