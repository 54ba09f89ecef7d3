"""Profiles: sections written independently, versioned, bad files named; writes are atomic."""

import json

import pytest

from pdr_lib.io.files import atomic_write
from pdr_lib.io.profile import ProfileError, load_profile, update_profile


def test_sections_are_kept_apart(tmp_path):
    path = tmp_path / "me.json"
    update_profile(path, "step_length", {"model": "weinberg", "params": {"K": 0.5}}, person={"height_m": 1.8})
    update_profile(path, "compass", {"offset_uT": [1, 2, 3]})
    profile = load_profile(path)
    assert profile["step_length"]["params"]["K"] == 0.5
    assert profile["compass"]["offset_uT"] == [1, 2, 3]
    assert profile["person"]["height_m"] == 1.8 and profile["version"] == 1


@pytest.mark.parametrize("text, field", [("{", "line 1"), ("[]", "JSON object"),
                                         ('{"version": 2}', "'version'"),
                                         ('{"version": 1, "compass": 5}', "'compass'")])
def test_bad_profiles_are_named(tmp_path, text, field):
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(ProfileError, match=field) as error:
        load_profile(path)
    assert str(path) in str(error.value)


def test_atomic_write_leaves_old_file_on_failure(tmp_path):
    path = tmp_path / "f.json"
    path.write_text(json.dumps({"old": True}))
    with pytest.raises(RuntimeError), atomic_write(path) as stream:
        stream.write("half")
        raise RuntimeError("crash")
    assert json.loads(path.read_text()) == {"old": True}
    assert [p.name for p in tmp_path.iterdir()] == ["f.json"]


def test_atomic_write_gives_the_usual_file_mode(tmp_path):
    import os

    path = tmp_path / "f.txt"
    with atomic_write(path) as stream:
        stream.write("x")
    mask = os.umask(0)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask
