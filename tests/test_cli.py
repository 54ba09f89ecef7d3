"""The command line: `pdr info` on every shipped recording; bad input exits 2 with one line."""

import json
import subprocess
import sys

import pytest
from conftest import BAD_FILES, shipped_recordings

from pdr_lib.cli.main import main


def run_pdr(*args):
    return subprocess.run([sys.executable, "-m", "pdr_lib", *args], capture_output=True, text=True)


@pytest.mark.parametrize("path", shipped_recordings(), ids=lambda p: f"{p.parent.name}/{p.name}")
def test_info_on_every_shipped_recording(path, capsys):
    assert main(["info", str(path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["samples"] > 300 and summary["duration_s"] > 5
    assert summary["truth"], "every shipped recording carries ground truth"
    # reference steps, or (ms-indoor) surveyed positions
    assert (summary["n_true_steps"] or 0) > 5 or "checkpoints" in summary["truth"]


def test_there_are_shipped_recordings():
    names = {p.parent.name for p in shipped_recordings()}
    assert names == {"mobgap", "oxford", "gaitmap", "ms-indoor"}


FAILING = sorted(p.name for p in BAD_FILES.glob("*.csv") if p.stem != "irregular_rate")


@pytest.mark.parametrize("name", FAILING)
def test_bad_input_exits_2_with_one_line_and_no_traceback(name):
    result = run_pdr("info", str(BAD_FILES / name))
    assert result.returncode == 2
    assert result.stdout == ""
    assert len(result.stderr.strip().splitlines()) == 1
    assert "Traceback" not in result.stderr and name.split(".")[0] in result.stderr


def test_repair_is_reported_on_stderr():
    result = run_pdr("info", str(BAD_FILES / "nan_value.csv"), "--repair")
    assert result.returncode == 0
    assert "repaired" in result.stderr and "dropped 1 rows" in result.stderr


def test_every_subcommand_has_help():
    top = run_pdr("--help")
    assert top.returncode == 0
    commands = [line.split()[0] for line in top.stdout.split("COMMAND\n", 2)[-1].splitlines()
                if line.startswith("    ") and not line.startswith("     ")]
    assert "info" in commands
    for command in commands:
        assert run_pdr(command, "--help").returncode == 0


def test_missing_file_exits_2():
    result = run_pdr("info", "no/such/file.csv")
    assert result.returncode == 2 and "no such file" in result.stderr


def test_info_names_the_placement_group_the_defaults_use(tmp_path, capsys):
    """A sidecar without a placement: `pdr info` says the inferred group and why, the same group
    `pdr steps` picks its detector by; a stated placement is shown with its group."""
    from pdr_lib.steps.selection import placement_of

    source = next(p for p in shipped_recordings() if p.parent.name == "mobgap")
    assert main(["info", str(source), "--json"]) == 0
    stated = json.loads(capsys.readouterr().out)
    assert stated["placement"] and stated["placement_group"] == "waist"
    assert stated["placement_inferred"] is None

    copy = tmp_path / "walk.csv"
    copy.write_bytes(source.read_bytes())
    meta = json.loads(source.with_suffix(".json").read_text())
    meta.pop("placement")
    copy.with_suffix(".json").write_text(json.dumps(meta))
    assert main(["info", str(copy), "--json"]) == 0
    inferred = json.loads(capsys.readouterr().out)
    assert inferred["placement"] is None
    from pdr_lib.io.recording import ensure_uniform, read_recording

    assert inferred["placement_group"] == placement_of(ensure_uniform(read_recording(copy))).group
    assert inferred["placement_inferred"]
    assert main(["info", str(copy)]) == 0
    assert f"placement {inferred['placement_group']}, inferred: " in capsys.readouterr().out
