"""The README's "Use it on a recording" commands run as written and print what their comments say.

Each line of the README's command block that needs nothing outside the repository (no hardware, no
file of your own, no window) is run in a fresh folder, in the README's order — the simulated walk
written by one line is what the next lines read — with the JSON keys and values its comment names.
"""

from __future__ import annotations

import json
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
#: Lines that need what a student brings: their own export or walk, a turn, ports, a window.
NEEDS_YOURS = ("my_", "my.csv", "TURN.csv", "/dev/pts", "pdr emulate", "pdr live", "fixes.json")


def readme_commands() -> list[tuple[str, str]]:
    """(command, comment) of each `.venv/bin/pdr …` line of the README's first command block."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    block = text.split("## Use it on a recording", 1)[1].split("```", 2)[1]
    lines = []
    for line in block.splitlines():
        if not line.startswith(".venv/bin/pdr"):
            continue
        command, _, comment = line.partition("#")
        lines.append((command.strip(), comment.strip()))
    return lines


def test_the_readme_lists_the_commands():
    commands = [c for c, _ in readme_commands()]
    assert len(commands) >= 15
    assert any(c.startswith(".venv/bin/pdr simulate") for c in commands)


def test_every_readme_command_that_needs_nothing_of_yours_runs_as_documented(tmp_path):
    ran = 0
    for command, comment in readme_commands():
        if any(mark in command for mark in NEEDS_YOURS):
            continue
        argv = shlex.split(command)[1:]
        argv = [str(REPO / a) if a.startswith("data/") else a for a in argv]
        done = subprocess.run([sys.executable, "-m", "pdr_lib", *argv], cwd=tmp_path, capture_output=True,
                              text=True, timeout=120)
        assert done.returncode == 0, f"{command}\n{done.stderr}"
        assert "Traceback" not in done.stderr, command
        ran += 1
        if "--json" in argv:
            result = json.loads(done.stdout)
            # the comment's {"key", …} names keys of the output; [...] and … stand for values
            for key in re.findall(r'"([a-z_]+)"', comment.split("(")[0]):
                assert key in result, f"{command}: no {key!r} in its JSON"
            for key, value in re.findall(r'"([a-z_]+)": (-?\d+\.\d+)', comment):
                assert result[key] == pytest.approx(float(value), abs=0.005), command
    assert ran >= 10
    for written in ("walk.csv", "walk.json", "me.json", "walk.png"):
        assert (tmp_path / written).is_file(), written
