"""Shared fixtures: paths to the shipped data and the bad-file gallery."""

from pathlib import Path

import pytest

from pdr_lib.paths import DATA

BAD_FILES = Path(__file__).parent / "bad_files"


@pytest.fixture
def bad_file():
    return lambda name: BAD_FILES / name


def shipped_recordings():
    return sorted(DATA.glob("*/*.csv"))
