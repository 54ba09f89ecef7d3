"""The environment files agree: the lock satisfies pyproject's ranges; environment.yml uses the lock."""

import re
from pathlib import Path

from packaging.requirements import Requirement

REPO = Path(__file__).resolve().parent.parent


def locked():
    pins = {}
    for line in (REPO / "requirements.lock").read_text().splitlines():
        if line and not line.startswith("#"):
            name, version = line.split("==")
            pins[re.sub(r"[-_.]+", "-", name).lower()] = version
    return pins


def test_lock_satisfies_the_loose_ranges():
    import tomllib

    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    pins = locked()
    wanted = project["dependencies"] + project["optional-dependencies"]["dev"]
    for spec in map(Requirement, wanted):
        name = re.sub(r"[-_.]+", "-", spec.name).lower()
        assert name in pins, f"{spec.name} is not in requirements.lock"
        assert spec.specifier.contains(pins[name]), f"{spec.name}=={pins[name]} is outside {spec}"


def test_everything_named_by_the_guide_is_locked():
    pins = locked()
    named = ("numpy", "scipy", "pandas", "matplotlib", "jupyterlab", "nbval", "pyserial", "pytest", "ruff")
    for name in named:
        assert name in pins


def test_environment_yml_installs_the_lock():
    text = (REPO / "environment.yml").read_text()
    assert "-r requirements.lock" in text and "python=3.11" in text
