"""Hostile but realistic input: every case gives exit 0 with a right answer, or exit 2 and one line
naming the file and the line and column (or the sidecar field / option) — never a traceback, never a
silent change of units, never a half-written file.

Each case is built in ``tmp_path`` from one simulated walk (144 steps, 20 Hz) or a few lines of CSV,
and run through ``pdr_lib.cli.main.main`` in-process (a handful as real processes, where the process is
the point: argparse, start-up imports, concurrency).
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pdr_lib.cli.main import main
from pdr_lib.io.format import RecordingError
from pdr_lib.io.recording import read_recording, write_recording
from pdr_lib.simulate import simulate_walk, truth_path_file, write_walk


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    """The simulated thesis walk (seed 1) written as CSV + sidecar; steps with the sidecar: 144."""
    folder = tmp_path_factory.mktemp("walk")
    return write_walk(simulate_walk(seed=1), folder / "walk.csv")


def variant(walk, tmp_path, name="rec", samples=None, meta=None, sidecar_text=None, csv_text=None):
    """A copy of the walk with its samples or sidecar replaced; returns the CSV path."""
    path = tmp_path / f"{name}.csv"
    if csv_text is not None:
        path.write_text(csv_text, encoding="utf-8")
    else:
        frame = pd.read_csv(walk) if samples is None else samples
        frame.to_csv(path, index=False)
    if sidecar_text is not None:
        path.with_suffix(".json").write_text(sidecar_text, encoding="utf-8")
    elif meta is not None:
        path.with_suffix(".json").write_text(json.dumps(meta), encoding="utf-8")
    return path


def sidecar_of(walk):
    return json.loads(walk.with_suffix(".json").read_text(encoding="utf-8"))


def refused(capsys, *argv, words=()):
    """Run the command line; assert exit 2, nothing on stdout, one line on stderr holding ``words``."""
    try:
        code = main([str(a) for a in argv])
    except SystemExit as stop:  # argparse's own errors
        code = stop.code
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert code == 2, err
    assert out == "" and len(lines) == 1, err
    assert lines[0].startswith("pdr: error:") and "Traceback" not in err and "\x00" not in err
    for word in words:
        assert str(word) in lines[0], lines[0]
    return lines[0]


def succeeds(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert code == 0, err
    return out, err


# ------------------------------------------------------------------ the file itself

def test_a_directory_or_nothing_as_input(capsys, tmp_path):
    refused(capsys, "info", tmp_path, words=(str(tmp_path), "directory"))
    refused(capsys, "track", "", words=("no file named",))


def test_a_symlink_loop_is_named(capsys, tmp_path):
    loop = tmp_path / "loop.csv"
    os.symlink(loop, loop)
    refused(capsys, "info", loop, words=("loop.csv", "symbolic links"))


@pytest.mark.parametrize("encoding", ["utf-16-le", "utf-16"])
def test_utf16_is_named_and_no_nul_reaches_the_terminal(capsys, tmp_path, encoding):
    path = tmp_path / "u16.csv"
    path.write_bytes("t,ax,ay,az\n0,0,0,9.8\n0.05,0,0,9.8\n".encode(encoding))
    refused(capsys, "info", path, words=("u16.csv", "UTF-16"))


def test_gzip_named_csv(capsys, tmp_path):
    import gzip

    path = tmp_path / "packed.csv"
    path.write_bytes(gzip.compress(b"t,ax,ay,az\n0,0,0,9.8\n"))
    refused(capsys, "info", path, words=("packed.csv", "gzip"))


def test_parse_errors_give_line_and_column(capsys, tmp_path):
    path = tmp_path / "fields.csv"
    path.write_text("t,ax,ay,az\n0,0,0,9.8\n0.05,0,0,9.8,1,2\n0.1,0,0,9.8\n")
    refused(capsys, "info", path, words=("fields.csv, line 3", "6 fields, the header has 4"))
    # a short row has missing values (which --repair drops, and counts)
    path.write_text("t,ax,ay,az\n0,0,0,9.8\n0.05,0,0\n")
    refused(capsys, "info", path, words=("line 3", "column 'az'", "missing value"))


def test_line_numbers_are_right_after_blank_lines(capsys, tmp_path):
    rows = "".join(f"{i / 20:.2f},0.1,0.2,9.8\n" for i in range(40))
    path = tmp_path / "blank.csv"
    path.write_text("t,ax,ay,az\n\n\n" + rows + "2.00,0.1,abc,9.8\n")
    refused(capsys, "info", path, words=("line 44", "column 'ay'", "'abc'"))
    path.write_text("t,ax,ay,az\n\n" + rows.replace("0.50,0.1,0.2,9.8", "0.50,0.1,,9.8"))
    refused(capsys, "info", path, words=("line 13", "column 'ay'", "missing value"))
    path.write_text("t,ax,ay,az\n\n" + rows.replace("0.50,0.1,0.2,9.8", "0.50,0.1,1e308,9.8"))
    refused(capsys, "info", path, words=("line 13", "column 'ay'", "physical range"))
    path.write_text("t,ax,ay,az\n\n" + rows.replace("0.50,0.1,0.2,9.8", "0.50,0.1,,9.8"))
    _, err = succeeds(capsys, "info", path, "--repair")
    assert "dropped 1 rows with missing values (first at line 13)" in err


# ------------------------------------------------------------------ the sidecar

SIDECARS = {  # sidecar text → words of the one-line message
    "dir": (None, ("directory",)),
    "not utf-8": (b"{\"rate_hz\": \"\xff\xfe\"}", ("not UTF-8",)),
    "checkpoints 5": ({"truth": {"checkpoints": 5}}, ("truth.checkpoints", "list")),
    "rate string": ({"rate_hz": "20"}, ("rate_hz", "a rate in Hz")),
    "rate NaN": ('{"rate_hz": NaN}', ("NaN is not a JSON number",)),
    "rate negative": ({"rate_hz": -20}, ("rate_hz", "between")),
    "rate tiny": ({"rate_hz": 1e-300}, ("rate_hz", "between")),
    "rate 200 for 20": ({"rate_hz": 200.0}, ("rate_hz", "contradicts", "20 Hz")),
    "declination string": ({"declination_deg": "east"}, ("declination_deg",)),
    "declination NaN": ('{"declination_deg": NaN}', ("NaN",)),
    "start list": ({"start": [1, 2]}, ("start", "keys x, y")),
    "start string": ({"start": "0,0"}, ("start",)),
    "start inf": ('{"start": {"x": 1e999, "y": 0}}', ("start.x", "finite")),
    "truth list": ({"truth": [1, 2]}, ("truth", "object")),
    "bool rate": ({"rate_hz": True}, ("rate_hz",)),
    "deep": ("[" * 100_000 + "]" * 100_000, ("nested too deeply",)),
}


@pytest.mark.parametrize("case", sorted(SIDECARS))
def test_sidecar_schema(capsys, tmp_path, walk, case):
    content, words = SIDECARS[case]
    path = variant(walk, tmp_path)
    sidecar = path.with_suffix(".json")
    if content is None:
        sidecar.mkdir()
    elif isinstance(content, bytes):
        sidecar.write_bytes(content)
    elif isinstance(content, str):
        sidecar.write_text(content)
    else:
        sidecar.write_text(json.dumps({**sidecar_of(walk), **content}))
    for command in ("info", "track"):
        line = refused(capsys, command, path, "--json", words=words)
        assert "rec.json" in line


# ------------------------------------------------------------------ units and rates

@pytest.mark.parametrize("factor, unit", [(1e3, "milliseconds"), (1e6, "microseconds"), (1e9, "nanoseconds")])
def test_time_in_the_wrong_unit_is_refused_with_the_fix(capsys, tmp_path, walk, factor, unit):
    samples = pd.read_csv(walk)
    samples["t"] *= factor
    path = variant(walk, tmp_path, samples=samples, meta={})
    for argv in (["info"], ["steps"], ["track"], ["track", "--faithful"]):
        refused(capsys, *argv, path, words=(unit, "column 't'", "divide t by"))


@pytest.mark.parametrize("scale, words", [(1 / 9.80665, ("in g",)), (1000 / 9.80665, ("mg or cm/s²",)),
                                          (100.0, ("mg or cm/s²",)), (0.0, ("no gravity",))])
def test_acceleration_in_the_wrong_unit_is_refused(capsys, tmp_path, walk, scale, words):
    samples = pd.read_csv(walk)
    samples[["ax", "ay", "az"]] *= scale
    path = variant(walk, tmp_path, samples=samples)
    refused(capsys, "track", path, words=words + ("column 'ax'",))


def test_heading_in_radians_is_refused(capsys, tmp_path, walk):
    samples = pd.read_csv(walk)
    samples["heading"] = np.deg2rad(samples["heading"])
    meta = {k: v for k, v in sidecar_of(walk).items() if k != "units"}
    path = variant(walk, tmp_path, samples=samples, meta=meta)
    refused(capsys, "track", path, words=("radians", "column 'heading'"))


def test_one_huge_cell_is_refused_at_its_line(capsys, tmp_path, walk):
    samples = pd.read_csv(walk)
    samples.loc[490, "az"] = 1e308
    path = variant(walk, tmp_path, samples=samples)
    refused(capsys, "track", path, words=("line 492", "column 'az'", "physical range"))


def test_a_1_hz_recording_is_refused(capsys, tmp_path, walk):
    samples = pd.read_csv(walk).iloc[::20].reset_index(drop=True)
    path = variant(walk, tmp_path, samples=samples, meta={})
    refused(capsys, "steps", path, words=("1 Hz", "below the 5 Hz", "milliseconds (1000 Hz if so)"))
    refused(capsys, "simulate", "--rate", "1", "--out", tmp_path / "slow.csv", words=("rate",))
    assert not (tmp_path / "slow.csv").exists()


def test_the_same_csv_gives_the_same_steps_with_and_without_its_sidecar(capsys, tmp_path, walk):
    bare = variant(walk, tmp_path, name="bare")  # no sidecar: rate measured, 20.00000000000007 before
    assert read_recording(bare).rate_hz == 20.0
    # The method is pinned: `pdr steps` picks its default by the sidecar's placement (D-2.8).
    for argv in (["steps", "--method", "peak"], ["track", "--declination", "0"],
                 ["track", "--faithful", "--declination", "0"]):
        with_sidecar = json.loads(succeeds(capsys, *argv, walk, "--json")[0])
        without = json.loads(succeeds(capsys, *argv, bare, "--json")[0])
        assert with_sidecar["n_steps"] == without["n_steps"]
        if argv[0] == "steps":  # the walk has 144 true steps; the default detector finds them ±1
            assert abs(with_sidecar["n_steps"] - 144) <= 1


def test_track_reports_resampling_and_bridged_gaps(capsys, tmp_path, walk):
    samples = pd.read_csv(walk)
    samples = samples.drop(index=range(600, 700)).reset_index(drop=True)  # a 5 s gap
    samples.loc[700:, "t"] += 600.0  # and a 10-minute one
    path = variant(walk, tmp_path, samples=samples, meta={})
    for argv in (["track"], ["track", "--faithful"], ["steps"]):
        _, err = succeeds(capsys, *argv, path)
        assert "resampled" in err and "2 gaps" in err, (argv, err)


def test_resampling_a_huge_gap_is_refused_not_allocated(capsys, tmp_path, walk):
    samples = pd.read_csv(walk)
    samples.loc[800:, "t"] += 1e9  # 32 years: 2e10 samples at 20 Hz
    path = variant(walk, tmp_path, samples=samples, meta={})
    for argv in (["track"], ["track", "--faithful"], ["steps"]):
        refused(capsys, *argv, path, words=("rec.csv", "column 't'", "resampling", "huge gap"))


def test_magnetometer_heading_needs_the_magnetometer(capsys, tmp_path, walk):
    samples = pd.read_csv(walk).drop(columns=["mx", "my", "mz"])
    path = variant(walk, tmp_path, samples=samples)
    refused(capsys, "track", path, "--heading", "magnetometer", words=("mx, my, mz",))


# ------------------------------------------------------------------ options

@pytest.mark.parametrize("option", [["--K", "1e308"], ["--K", "0"], ["--K", "nan"],
                                    ["--heading-offset", "nan"], ["--heading-offset", "inf"],
                                    ["--declination", "nan"], ["--declination", "inf"],
                                    ["--declination", "-1e3"]])
@pytest.mark.parametrize("faithful", [[], ["--faithful"]])
def test_extreme_options_are_one_line(capsys, walk, option, faithful):
    with pytest.raises(SystemExit) as caught:
        main(["track", str(walk), "--json", *faithful, *option])
    assert caught.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and option[0] in err[0] and "pdr track --help" in err[0]


def test_a_negative_number_in_scientific_notation_is_a_value(capsys, walk):
    out, _ = succeeds(capsys, "track", walk, "--declination", "-1e-3", "--json")
    plain, _ = succeeds(capsys, "track", walk, "--json")
    # The walk's 144 steps, counted by band-peaks (the waist's, D-0.8) as 144 (143 before D-S.10 gave
    # the closing step its collision): the option changed nothing.
    assert json.loads(out)["n_steps"] == json.loads(plain)["n_steps"] == 144


def test_argparse_errors_are_one_line_as_a_process(tmp_path):
    for argv in (["track"], ["track", "x.csv", "--bogus"], ["frob"],
                 ["simulate", "--rate", "fast", "--out", "a.csv"], ["steps", "x.csv", "--method", "nope"]):
        result = subprocess.run([sys.executable, "-m", "pdr_lib", *argv], capture_output=True, text=True)
        lines = result.stderr.strip().splitlines()
        assert result.returncode == 2 and len(lines) == 1, result.stderr
        assert lines[0].startswith("pdr: error:")


def test_help_imports_no_numerics():
    code = "import sys; from pdr_lib.cli.main import main\ntry:\n main(['--help'])\nexcept SystemExit: " \
           "pass\n" \
           "print(sorted(m for m in ('numpy', 'pandas', 'scipy') if m in sys.modules))"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip().splitlines()[-1] == "[]"


# ------------------------------------------------------------------ bounded work and files

@pytest.mark.parametrize("argv, words", [
    (["--standing", "1e7", "0"], ("standing",)), (["--standing", "inf", "0"], ("--standing", "finite")),
    (["--route", "0,0;1e7,0"], ("10000 m",)), (["--route", "straight", "--length", "1e9"], ("10000 m",)),
    (["--rate", "1"], ("rate",)), (["--length", "nan", "--route", "straight"], ("--length",)),
])
def test_simulate_refuses_work_that_grows_with_an_option(capsys, tmp_path, argv, words):
    out = tmp_path / "never.csv"
    refused(capsys, "simulate", *argv, "--out", out, words=words)
    assert not out.exists()


def test_simulate_output_paths(capsys, tmp_path):
    (tmp_path / "W").mkdir()
    (tmp_path / "file.csv").write_text("keep")
    (tmp_path / "folder.csv").mkdir()
    for out, words in ((tmp_path / "W" / "walk.json", ("must end in .csv",)), ("", ("file name",)),
                       (tmp_path / "folder.csv", ("is a directory",)),
                       (tmp_path / "file.csv" / "under.csv", ("is a file, not a folder",)),
                       ("/dev/full", ("must end in .csv",))):
        with pytest.raises(SystemExit):
            main(["simulate", "--out", str(out)])
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and all(w in err[0] for w in words), err
    assert (tmp_path / "file.csv").read_text() == "keep" and not any((tmp_path / "W").iterdir())


def test_a_device_is_never_replaced(capsys, tmp_path):
    link = tmp_path / "full.csv"
    os.symlink("/dev/full", link)
    with pytest.raises(SystemExit):
        main(["simulate", "--out", str(link)])
    assert "not a regular file" in capsys.readouterr().err
    with pytest.raises(IsADirectoryError):
        write_recording(simulate_walk(seed=1, route="straight", length_m=5).recording, link)
    assert os.path.islink(link)


def test_written_files_keep_the_usual_mode(tmp_path):
    path = write_recording(simulate_walk(seed=1, route="straight", length_m=5).recording, tmp_path / "m.csv")
    mask = os.umask(0)
    os.umask(mask)
    assert (path.stat().st_mode & 0o777) == (0o666 & ~mask)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary left


def test_two_concurrent_simulations_of_one_file_never_splice(tmp_path):
    out = tmp_path / "same.csv"
    argv = [sys.executable, "-m", "pdr_lib", "simulate", "--route", "straight", "--length", "40",
            "--out", str(out)]
    runs = [subprocess.Popen(argv + ["--seed", str(seed)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            for seed in (1, 2)]
    assert all(run.wait() == 0 for run in runs)
    seed = json.loads(out.with_suffix(".json").read_text())["seed"]
    expected = tmp_path / "expected" / "same.csv"
    write_walk(simulate_walk(route="straight", length_m=40, seed=seed), expected)
    for name in (out, truth_path_file(out)):
        assert name.read_bytes() == (expected.parent / name.name).read_bytes(), name
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_recording_error_for_a_file_that_vanishes(tmp_path):
    with pytest.raises(RecordingError, match="no such file"):
        read_recording(tmp_path / "gone.csv")


def test_batch_tracking_in_chunks_equals_one_update(monkeypatch, walk):
    """track() feeds the tracker in BATCH_CHUNK pieces to bound memory; the steps are the same bits."""
    from pdr_lib.track import batch
    from pdr_lib.track.events import events_frame

    recording = read_recording(walk)
    one = batch.make_tracker(recording)
    whole = events_frame(one.update(batch.columns_of(recording)) + one.flush())
    monkeypatch.setattr(batch, "BATCH_CHUNK", 37)
    chunked = batch.track(recording).steps
    assert len(whole) == 145 and chunked.equals(whole)  # 144 → 145: chapter6 counts one after D-S.10's stop


GALLERY = {  # tests/bad_files/ added with the validation layer → (line, column, words)
    "time_in_ms.csv": (None, "t", "milliseconds (20 Hz if so)"),
    "acc_in_mg.csv": (None, "ax", "mg or cm/s²"),
    "no_gravity.csv": (None, "ax", "no gravity"),
    "heading_in_radians.csv": (None, "heading", "looks like radians"),
    "rate_1hz.csv": (None, "t", "below the 5 Hz"),
    "huge_cell.csv": (32, "ay", "outside the physical range"),
    "utf16_no_bom.csv": (1, None, "UTF-16 without a byte-order mark"),
    "sidecar_rate_wrong.csv": (None, "rate_hz", "contradicts the timestamps' 20 Hz"),
}


@pytest.mark.parametrize("name", sorted(GALLERY))
def test_gallery_files_name_line_and_column(bad_file, name):
    line, column, words = GALLERY[name]
    with pytest.raises(RecordingError) as caught:
        read_recording(bad_file(name))
    assert words in str(caught.value)
    assert (caught.value.line, caught.value.column) == (line, column)


def test_track_output_files_that_cannot_be_written(capsys, tmp_path, walk):
    for option, target, words in (("--csv", "", "expected a file name"),
                                  ("--csv", tmp_path, "is a directory"),
                                  ("--csv", "/dev/full", "not a regular file"),
                                  ("--plot", tmp_path, "is a directory")):
        refused(capsys, "track", walk, option, target, words=(words,))


# ------------------------------------------------------------------ every subcommand, a newcomer's bad input

SAMPLES = Path(__file__).parent / "samples"


def _bad_inputs(walk, folder):
    """A newcomer's files: name → path (each a recording CSV by its name, and none readable as one)."""
    lines = walk.read_text(encoding="utf-8").splitlines()
    nan_row = ",".join(["nan"] * len(lines[0].split(",")))
    made = {"empty": b"", "header only": (lines[0] + "\n").encode(), "binary junk": bytes(range(256)) * 20,
            "NaN rows": ("\n".join(lines[:5] + [nan_row] * 3 + lines[5:]) + "\n").encode(),
            "not UTF-8": ("\n".join(lines[:3]) + "\n0.2,caf\xe9,1,2\n").encode("latin-1")}
    paths = {}
    for name, data in made.items():
        paths[name] = folder / (name.replace(" ", "_") + ".csv")
        paths[name].write_bytes(data)
    paths["a directory"] = folder / "folder.csv"
    paths["a directory"].mkdir()
    meta = sidecar_of(walk)
    meta["truth"]["checkpoints"] = [{"t": 1.0, "x": 0.0}]  # a sidecar field missing: y
    paths["sidecar field missing"] = variant(walk, folder, "missing_y", meta=meta)
    return paths


def _reading_commands(path, tmp_path):
    return {"info": ["info", path], "steps": ["steps", path], "track": ["track", path],
            "evaluate": ["evaluate", path], "import": ["import", path, "--out", tmp_path / "imported.csv"],
            "calibrate steps": ["calibrate", "steps", path, "--distance", "20",
                                "--profile", tmp_path / "p.json"],
            "calibrate compass": ["calibrate", "compass", path, "--profile", tmp_path / "p.json"],
            "emulate": ["emulate", path, "--wait", "1"],
            "live": ["live", "--replay", path, "--view", "terminal", "--speed", "max"],
            "track --profile": ["track", walk_of(tmp_path), "--profile", path],
            "track --fixes": ["track", walk_of(tmp_path), "--fixes", path],
            "evaluate --checkpoints": ["evaluate", walk_of(tmp_path), "--checkpoints", path]}


def walk_of(tmp_path):
    return tmp_path / "walk" / "walk.csv"


def test_every_subcommand_refuses_a_newcomers_bad_files_in_one_line(capsys, tmp_path, walk):
    """Empty, header only, binary, a directory, NaN rows, not UTF-8, a sidecar field missing — as the
    recording, the export, the profile, the fixes or the checkpoints of every subcommand that reads
    one: exit 2 and one line naming the file; nothing written."""
    (tmp_path / "walk").mkdir()
    write_walk(simulate_walk(seed=1), walk_of(tmp_path))
    bad = _bad_inputs(walk, tmp_path)
    for kind, path in bad.items():
        for command, argv in _reading_commands(path, tmp_path).items():
            if kind == "sidecar field missing" and command.startswith(("import", "track --", "evaluate --")):
                continue  # a recording's sidecar: those read other formats
            line = refused(capsys, *argv)
            assert path.name in line or path.stem in line, (kind, command, line)
    assert not (tmp_path / "imported.csv").exists() and not (tmp_path / "p.json").exists()


def test_output_folders_that_do_not_exist_or_are_directories(capsys, tmp_path, walk):
    """Before: `evaluate --plot DIR` wrote DIR.png and said it wrote DIR; `record --out DIR` left
    DIR.json behind; `live --png missing/x.png` named a temporary file."""
    folder = tmp_path / "a folder"
    folder.mkdir()
    for target, words in ((tmp_path / "missing" / "out", "does not exist"), (folder, "is a directory")):
        png, csv = (folder, folder) if target == folder else (f"{target}.png", f"{target}.csv")
        for argv in (["steps", walk, "--plot", png], ["track", walk, "--plot", png],
                     ["track", walk, "--csv", csv],
                     ["evaluate", walk, "--plot", png],
                     ["live", "--replay", walk, "--view", "terminal", "--png", png],
                     ["record", "--accel", tmp_path / "no-port", "--out", csv, "--duration", "0.1"],
                     ["live", "--accel", tmp_path / "no-port", "--compass", tmp_path / "no-port",
                      "--out", csv]):
            refused(capsys, *argv, words=(words,))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a folder"] and not any(folder.iterdir())
    # A recording's writers (pdr import, pdr simulate) make its folder, as docs/input-validation.md says.
    export = next((SAMPLES / "getsensordata").glob("*.txt"))
    succeeds(capsys, "import", export, "--out", tmp_path / "new" / "imported.csv")
    assert (tmp_path / "new" / "imported.json").exists()
    refused(capsys, "import", export, "--out", folder, words=("must name a .csv file",))


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder")
def test_a_read_only_output_folder_is_one_line(capsys, tmp_path, walk):
    folder = tmp_path / "read-only"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        for argv in (["steps", walk, "--plot", folder / "s.png"],
                     ["track", walk, "--csv", folder / "t.csv"],
                     ["evaluate", walk, "--plot", folder / "e.png"], ["simulate", "--out", folder / "w.csv"],
                     ["calibrate", "steps", walk, "--distance", "99.42", "--profile", folder / "p.json"],
                     ["live", "--replay", walk, "--view", "terminal", "--speed", "max",
                      "--png", folder / "l.png"]):
            refused(capsys, *argv)
    finally:
        folder.chmod(0o755)
    assert not any(folder.iterdir())


@pytest.mark.parametrize("record, column", [("MAGN;0.0870;65093.6202;-2.4;-34.5;nan;3", "MAGN.z"),
                                            ("POSI;0.5;1;nan;-3.7;0;0", "POSI.latitude"),
                                            ("POSI;0.5;1;40.3;-3.7;nan;0", "POSI.floor")])
def test_a_non_finite_value_in_a_phone_log_is_refused_at_its_line(capsys, tmp_path, record, column):
    """Before: NaN in a GetSensorData record reached the written CSV (GYRO, MAGN) or ended in a traceback
    (POSI: JSON NaN in the sidecar, int(NaN) for the floor)."""
    sample = next((SAMPLES / "getsensordata").glob("*.txt"))
    text = sample.read_text(encoding="utf-8").splitlines()
    log = tmp_path / "log.txt"
    log.write_text("\n".join(text[:60] + [record] + text[60:]) + "\n", encoding="utf-8")
    refused(capsys, "import", log, "--out", tmp_path / "out.csv",
            words=("log.txt, line 61", column, "finite"))
    trace = next((SAMPLES / "ms_indoor").glob("*.txt")).read_text(encoding="utf-8")
    lines = trace.splitlines()
    n = next(i for i, line in enumerate(lines) if "\tTYPE_GYROSCOPE\t" in line)
    parts = lines[n].split("\t")
    lines[n] = "\t".join(parts[:2] + ["nan"] + parts[3:])
    (tmp_path / "trace.txt").write_text("\n".join(lines) + "\n", encoding="utf-8")
    refused(capsys, "import", tmp_path / "trace.txt", "--out", tmp_path / "out.csv",
            words=(f"trace.txt, line {n + 1}", "not finite"))
    assert not (tmp_path / "out.csv").exists()
