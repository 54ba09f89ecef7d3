"""No file of the user's destroyed (D-0.6): an output never replaces an input, every write
is atomic (figures in any format matplotlib writes), a profile is updated under a file lock, and a
failed write names the user's path.

Every case builds its files in ``tmp_path`` (one simulated walk, a few copied or written files) and
runs ``pdr_lib.cli.main.main`` in-process; a full disk is simulated by file objects that take a few KB and
then fail with ENOSPC, as a full disk does.
"""

import builtins
import errno
import hashlib
import io
import json
import os
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from test_hostile import refused, succeeds  # the one-line-refusal check the hostile tests share

from pdr_lib.cli.main import main
from pdr_lib.io import files, profile
from pdr_lib.plots import style as plotting
from pdr_lib.simulate import simulate_walk, write_walk

SAMPLES = Path(__file__).parent / "samples"


@pytest.fixture(scope="module")
def walk_folder(tmp_path_factory):
    """A short simulated walk (CSV, sidecar, truth) written once; each test copies it."""
    folder = tmp_path_factory.mktemp("walk")
    write_walk(simulate_walk(seed=1, route="straight", length_m=20), folder / "w.csv")
    return folder


@pytest.fixture
def walk(walk_folder, tmp_path):
    """``tmp_path/w.csv`` with its ``w.json`` and ``w.truth.csv``."""
    for name in ("w.csv", "w.json", "w.truth.csv"):
        shutil.copy(walk_folder / name, tmp_path / name)
    return tmp_path / "w.csv"


def fingerprints(folder: Path) -> dict:
    """Every file under ``folder`` (symlinks as their target text) → its SHA-256 or link."""
    out = {}
    for path in sorted(folder.rglob("*")):
        if path.is_symlink():
            out[str(path)] = "-> " + os.readlink(path)
        elif path.is_file():
            out[str(path)] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


# ------------------------------------------------------------------ 1. an output never replaces an input

@pytest.mark.parametrize("argv, words", [
    (["track", "{w}", "--csv", "{w}"], ("--csv", "is the recording")),
    (["track", "{w}", "--csv", "{d}/w.json"], ("--csv", "is the sidecar of")),
    (["track", "{w}", "--csv", "{d}/w.truth.csv"], ("--csv", "is the truth of")),
    (["track", "{w}", "--plot", "{w}"], ("--plot", "is the recording")),
    (["track", "{w}", "--plot", "{d}/w.json"], ("--plot", "is the sidecar of")),
    (["steps", "{w}", "--plot", "{w}"], ("--plot", "is the recording")),
    (["evaluate", "{w}", "--plot", "{d}/w.json"], ("--plot", "is the sidecar of")),
    (["calibrate", "steps", "{w}", "--distance", "20", "--profile", "{d}/w.json"], ("--profile", "sidecar")),
    (["calibrate", "compass", "{w}", "--profile", "{w}"], ("--profile", "is the recording")),
    (["track", "{w}", "--profile", "{d}/p.json", "--csv", "{d}/p.json"], ("--csv", "the --profile file")),
    (["track", "{w}", "--fixes", "{d}/f.json", "--plot", "{d}/f.json"], ("--plot", "the --fixes file")),
    (["evaluate", "{w}", "--checkpoints", "{d}/c.csv", "--plot", "{d}/c.csv"], ("the --checkpoints file",)),
    (["evaluate", "{w}", "--fixes", "{d}/f.json", "--plot", "{d}/f.json"], ("the --fixes file",)),
    (["live", "--replay", "{w}", "--view", "terminal", "--png", "{d}/w.json"], ("--png", "sidecar")),
    (["emulate", "{d}/compass", "--link", "{d}"], ("--link", "is the recording")),
])
def test_an_output_that_is_an_input_is_refused_and_nothing_changes(capsys, walk, argv, words):
    """Before: `track w.csv --csv w.csv` replaced the recording by the step table (exit 0), `--csv
    w.json` the sidecar, `--plot w.csv` drew a PNG over it; the others likewise."""
    folder = walk.parent
    (folder / "p.json").write_text('{"version": 1, "step_length": {}}\n')
    (folder / "f.json").write_text('[{"t": 2.0, "x": 0.0, "y": 0.0}]\n')
    (folder / "c.csv").write_text("name,x,y,t\nA,0,0,2\nB,0,20,20\n")
    shutil.copy(walk, folder / "compass")  # a recording named like a link `emulate --link` makes
    before = fingerprints(folder)
    line = refused(capsys, *[a.format(w=walk, d=folder) for a in argv],
                   words=(*words, "an output never replaces an input"))
    assert "Traceback" not in line
    assert fingerprints(folder) == before


def test_through_a_symlink_or_a_hard_link_it_is_still_the_input(capsys, walk):
    folder = walk.parent
    (folder / "soft.csv").symlink_to(walk)
    os.link(walk, folder / "hard.csv")
    (folder / "sub").symlink_to(folder, target_is_directory=True)
    before = fingerprints(folder)
    for out in (folder / "soft.csv", folder / "hard.csv", folder / "sub" / "w.json"):
        refused(capsys, "track", walk, "--csv", out, words=(str(out), "an output never replaces an input"))
    assert fingerprints(folder) == before


def test_two_outputs_of_one_command_are_two_files(capsys, walk):
    refused(capsys, "track", walk, "--csv", walk.parent / "a.png", "--plot", walk.parent / "a.png",
            words=("--csv", "--plot", "the same file"))
    assert not (walk.parent / "a.png").exists()


def test_an_output_inside_an_export_is_refused(capsys, tmp_path):
    """Before: `pdr import FOLDER --out FOLDER/Metadata.csv` replaced the export's own file."""
    export = tmp_path / "export"
    shutil.copytree(SAMPLES / "sensor_logger" / "inhand-20-steps", export)
    before = fingerprints(tmp_path)
    for out in (export / "Metadata.csv", export / "Accelerometer.csv", export / "new.csv"):
        refused(capsys, "import", export, "--out", out, words=("inside the export", str(export)))
    os.link(export / "Gravity.csv", tmp_path / "gravity.csv")  # the same file by another name
    before = fingerprints(tmp_path)
    refused(capsys, "import", export, "--out", tmp_path / "gravity.csv", words=("inside the export",))
    assert fingerprints(tmp_path) == before
    log = tmp_path / "log.csv"  # an export that is one file: its own --out
    shutil.copy(next((SAMPLES / "getsensordata").glob("*.txt")), log)
    refused(capsys, "import", log, "--out", log, words=("is the export",))
    succeeds(capsys, "import", export, "--out", tmp_path / "imported.csv")  # beside it: fine
    assert (tmp_path / "imported.json").exists()


def test_record_never_writes_its_sidecar_over_its_csv(capsys, tmp_path):
    """Before: `pdr record --out x.json` reported its rows, then its sidecar (x.json too) replaced
    them. A recording is NAME.csv with NAME.json beside it."""
    for out in (tmp_path / "x.json", tmp_path / "x.txt", tmp_path / "x"):
        refused(capsys, "record", "--accel", tmp_path / "no-port", "--out", out, "--duration", "0.01",
                words=("--out", "must name a .csv file"))
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("command", ["record", "live"])
def test_an_existing_recording_is_replaced_only_with_force(capsys, walk, command):
    """Before: `pdr record --out w.csv` replaced an existing recording and its truth in the sidecar,
    even when no row arrived (here: no device at all)."""
    folder = walk.parent
    extra = ["--compass", folder / "no-port", "--view", "terminal"] if command == "live" else ["--duration",
                                                                                                "0.01"]
    before = fingerprints(folder)
    refused(capsys, command, "--accel", folder / "no-port", "--out", walk, *extra,
            words=("--out", "exists", "--force"))
    (folder / "me.json").write_text('{"version": 1}\n')  # a profile where the sidecar would go
    refused(capsys, command, "--accel", folder / "no-port", "--out", folder / "me.csv", *extra,
            words=("me.json exists", "--force"))
    before[str(folder / "me.json")] = fingerprints(folder)[str(folder / "me.json")]
    assert fingerprints(folder) == before
    # With --force the check is passed: the session starts (and stops at the missing port; pdr live
    # prints its final status on stdout).
    argv = (command, "--accel", folder / "no-port", "--out", walk, "--force", *extra)
    assert main([str(a) for a in argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "accel: cannot open" in err[0], err


def test_simulate_and_import_still_write_their_files(capsys, tmp_path):
    """The check lets a command's ordinary outputs through (and makes no file of its own but the
    profile's lock)."""
    succeeds(capsys, "simulate", "--route", "straight", "--length", "10", "--out", tmp_path / "s.csv")
    succeeds(capsys, "track", tmp_path / "s.csv", "--csv", tmp_path / "steps.csv",
             "--plot", tmp_path / "t.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.csv", "s.json", "s.truth.csv", "steps.csv",
                                                          "t.png"]


# ------------------------------------------------------------------ 2. every figure atomic, any format

MAGIC = {"png": b"\x89PNG", "svg": b"<?xml", "pdf": b"%PDF", "jpg": b"\xff\xd8\xff", "eps": b"%!PS",
         "tif": b"II*\x00", "webp": b"RIFF"}


@pytest.mark.parametrize("fmt", sorted(MAGIC))
def test_evaluate_plot_writes_every_format_matplotlib_writes(capsys, walk, fmt):
    """Before: `evaluate --plot x.svg` and `x.jpg` ended in a traceback (PNG metadata passed to
    their writers)."""
    out = walk.parent / f"fig.{fmt}"
    succeeds(capsys, "evaluate", walk, "--plot", out)
    assert out.read_bytes().startswith(MAGIC[fmt])
    assert not [p for p in walk.parent.iterdir() if p.name.startswith(".")]  # no temporary left


def test_steps_track_and_live_figures_take_the_extension_s_format(capsys, walk):
    folder = walk.parent
    succeeds(capsys, "steps", walk, "--plot", folder / "s.svg")
    succeeds(capsys, "track", walk, "--plot", folder / "t.pdf")
    succeeds(capsys, "live", "--replay", walk, "--view", "terminal", "--speed", "max",
             "--png", folder / "l.svg")
    assert (folder / "s.svg").read_bytes().startswith(b"<?xml")
    assert (folder / "t.pdf").read_bytes().startswith(b"%PDF")
    assert (folder / "l.svg").read_bytes().startswith(b"<?xml")  # before: PNG bytes in a .svg


def test_svg_and_pdf_are_byte_stable(capsys, walk):
    """No date in the file: the same command gives the same bytes (and the same figure drawn twice)."""
    folder = walk.parent
    for name in ("a.svg", "b.svg"):
        succeeds(capsys, "steps", walk, "--plot", folder / name)
    assert (folder / "a.svg").read_bytes() == (folder / "b.svg").read_bytes()
    for name in ("a.pdf", "b.pdf"):
        fig, ax = plotting.figure()
        ax.plot([0, 1], [1, 0])
        plotting.write_figure(fig, folder / name)
        plotting.plt.close(fig)
    assert (folder / "a.pdf").read_bytes() == (folder / "b.pdf").read_bytes()
    assert b"CreationDate" not in (folder / "a.pdf").read_bytes()


@pytest.mark.parametrize("command", ["evaluate", "track", "steps"])
@pytest.mark.parametrize("name", ["x.txt", "x.json", "x.csv", "x.tar.gz"])
def test_a_format_matplotlib_cannot_write_is_refused_before_any_work(capsys, tmp_path, command, name):
    """Before: `evaluate --plot x.txt|.json` ended in a traceback after the whole evaluation. The
    recording here does not exist: the --plot refusal comes first."""
    refused(capsys, command, tmp_path / "missing.csv", "--plot", tmp_path / name,
            words=("--plot", name, "cannot draw", ".png", ".svg"))
    assert not any(tmp_path.iterdir())


def test_a_format_without_its_library_is_refused(capsys, tmp_path, monkeypatch):
    """.jpg, .webp, .tif need Pillow; .pgf needs the LaTeX of rcParams['pgf.texsystem']."""
    monkeypatch.setitem(sys.modules, "PIL", None)  # as if Pillow were not installed
    for name in ("x.jpg", "x.webp", "x.tiff"):
        refused(capsys, "evaluate", tmp_path / "missing.csv", "--plot", tmp_path / name,
                words=("cannot draw", name.split(".")[1], ".png"))
    monkeypatch.setattr(shutil, "which", lambda name: None)
    refused(capsys, "steps", tmp_path / "missing.csv", "--plot", tmp_path / "x.pgf",
            words=("cannot draw a .pgf",))
    assert not any(tmp_path.iterdir())


class FullDisk:
    """A file object that takes ``room`` bytes, then fails as a full disk does (ENOSPC).

    ``fileno`` is hidden when ``hide_fileno``: Pillow writes through a file's descriptor when it has
    one, past any wrapper; without it Pillow writes through ``write`` like everyone else."""

    def __init__(self, stream, room: int, hide_fileno: bool):
        self._stream, self._room, self._hide = stream, room, hide_fileno

    def write(self, data):
        if len(data) > self._room:
            self._stream.write(data[:self._room])
            self._room = 0
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self._room -= len(data)
        return self._stream.write(data)

    def fileno(self):
        if self._hide:
            raise io.UnsupportedOperation("fileno")
        return self._stream.fileno()

    def __getattr__(self, name):
        return getattr(self._stream, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._stream.close()

    def __iter__(self):
        return iter(self._stream)


@pytest.fixture
def full_disk(monkeypatch, tmp_path):
    """After ``full_disk()``, files opened for writing under ``tmp_path`` take 4 KB, then ENOSPC."""
    def fill(room: int = 4096):
        real_open, real_fdopen = builtins.open, os.fdopen

        def limited_open(file, mode="r", *args, **kwargs):
            stream = real_open(file, mode, *args, **kwargs)
            writes = any(c in mode for c in "wax+")
            inside = isinstance(file, (str, os.PathLike)) and os.path.abspath(file).startswith(str(tmp_path))
            return FullDisk(stream, room, hide_fileno=True) if writes and inside else stream

        def limited_fdopen(fd, mode="r", *args, **kwargs):
            stream = real_fdopen(fd, mode, *args, **kwargs)
            return FullDisk(stream, room, hide_fileno=False) if any(c in mode for c in "wax+") else stream

        monkeypatch.setattr(builtins, "open", limited_open)
        monkeypatch.setattr(os, "fdopen", limited_fdopen)
    return fill


@pytest.mark.parametrize("name", ["fig.png", "fig.svg"])
def test_a_full_disk_leaves_no_part_of_a_figure(capsys, walk, full_disk, name):
    """Before: `evaluate --plot` on a full disk left a truncated PNG (32 KB of it; here 4 KB) and, for
    .svg, a fragment and a traceback; an older file of that name was lost."""
    out = walk.parent / name
    out.write_bytes(b"an older figure")
    full_disk()
    code = main(["evaluate", str(walk), "--plot", str(out)])
    assert out.read_bytes() == b"an older figure"  # not 4 KB of a new one
    assert not [p for p in walk.parent.iterdir() if p.name.startswith(".")]
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and err == [f"pdr: error: cannot write {out}: No space left on device"], err


# ------------------------------------------------------------------ 3. profile updates under a lock

def test_two_updates_of_one_profile_at_once_keep_both_sections(tmp_path, monkeypatch):
    """Before: `calibrate steps` and `calibrate compass` on one --profile at once lost a section in
    4 of 8 tries (read, change, write, no lock). Here the window between the read and the write is
    widened to 50 ms, so without the lock every round loses one."""
    real_write = profile.write_text_atomic

    def slow_write(path, text):
        time.sleep(0.05)  # between this update's read and its write
        real_write(path, text)

    monkeypatch.setattr(profile, "write_text_atomic", slow_write)
    for round_ in range(6):
        path = tmp_path / f"me{round_}.json"
        start = threading.Barrier(2)

        def update(section, path=path, start=start):
            start.wait()
            values = {"fitted_on": [section]} | ({"offset_uT": [1.0, 2.0]} if section == "compass" else {})
            profile.update_profile(path, section, values)  # a compass section must be one (D-0.7)

        threads = [threading.Thread(target=update, args=(s,)) for s in ("step_length", "compass")]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join(10)
        saved = json.loads(path.read_text())
        assert {"step_length", "compass"} <= saved.keys(), (round_, sorted(saved))


def test_the_lock_holds_across_processes(tmp_path):
    """A process that updates the profile waits while another holds its lock, then keeps its section."""
    path = tmp_path / "me.json"
    profile.update_profile(path, "compass", {"offset_uT": [1.0, 2.0]})
    code = ("import sys; from pdr_lib.io.profile import update_profile; "
            "update_profile(sys.argv[1], 'step_length', {'model': 'x'})")
    with profile.profile_lock(path):
        child = subprocess.Popen([sys.executable, "-c", code, str(path)], env={**os.environ})
        time.sleep(1.0)
        assert child.poll() is None  # still waiting for the lock
        assert "step_length" not in json.loads(path.read_text())
        saved = json.loads(path.read_text())
        saved["person"] = {"height_m": 1.8}  # this holder's own update, written while it holds the lock
        files.write_text_atomic(path, json.dumps(saved))
    assert child.wait(20) == 0
    assert set(json.loads(path.read_text())) == {"version", "compass", "person", "step_length"}
    assert (tmp_path / ".me.json.lock").exists()  # the lock file stays beside the profile


# ------------------------------------------------------------------ 4. errors name the user's path

def test_a_full_disk_names_the_file_the_user_asked_for(capsys, walk, full_disk):
    """Before: `pdr: error: : No space left on device` (no name at all)."""
    folder = walk.parent
    full_disk(room=100)
    for argv, out in ((["track", walk, "--csv", folder / "steps.csv"], folder / "steps.csv"),
                      (["simulate", "--route", "straight", "--length", "5", "--out", folder / "s.csv"],
                       folder / "s.csv"),
                      (["steps", walk, "--plot", folder / "s.png"], folder / "s.png")):
        line = refused(capsys, *argv, words=(f"cannot write {out}: No space left on device",))
        assert ".tmp" not in line
        assert not out.exists()
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]


def test_a_profile_write_on_a_full_disk_names_the_profile(capsys, tmp_path, full_disk):
    path = tmp_path / "me.json"
    full_disk(room=10)
    with pytest.raises(files.WriteError) as raised:
        profile.update_profile(path, "compass", {"offset_uT": [0.0, 0.0]})
    assert str(raised.value) == f"cannot write {path}: No space left on device"
    assert not path.exists()


def test_an_error_in_the_temporary_file_names_the_user_s_path(capsys, walk, monkeypatch):
    """A folder that refuses new files (mkstemp fails naming the temporary) or a rename that fails:
    the line names OUT.csv, never `.OUT.csv.abc123.tmp`."""
    out = walk.parent / "steps.csv"
    real_mkstemp = files.tempfile.mkstemp

    def refusing_mkstemp(*args, **kwargs):
        raise PermissionError(errno.EACCES, "Permission denied", str(walk.parent / ".steps.csv.x1y2.tmp"))

    monkeypatch.setattr(files.tempfile, "mkstemp", refusing_mkstemp)
    line = refused(capsys, "track", walk, "--csv", out, words=(f"cannot write {out}: Permission denied",))
    assert ".tmp" not in line
    monkeypatch.setattr(files.tempfile, "mkstemp", real_mkstemp)

    def failing_replace(source, target):
        raise OSError(errno.EXDEV, "Invalid cross-device link", str(source), str(target))

    monkeypatch.setattr(files.os, "replace", failing_replace)
    line = refused(capsys, "track", walk, "--csv", out, words=(f"cannot write {out}: Invalid cross-device",))
    assert ".tmp" not in line and not out.exists()
    assert not [p for p in walk.parent.iterdir() if p.name.startswith(".")]


def test_an_os_error_without_a_file_name_has_no_empty_name(capsys, walk, monkeypatch):
    from pdr_lib.cli.commands import info

    def failing(recording):
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(info, "describe", failing)
    line = refused(capsys, "info", walk)
    assert line == "pdr: error: Input/output error"


def test_an_error_about_another_file_inside_a_write_keeps_its_name(tmp_path):
    """Only the write's own failures become "cannot write OUT": a caller's read inside the block
    keeps the file it names."""
    with pytest.raises(FileNotFoundError) as raised:
        with files.atomic_write(tmp_path / "out.txt") as stream:
            stream.write("x")
            open(tmp_path / "missing.txt").read()
    assert raised.value.filename == str(tmp_path / "missing.txt")
    assert not any(tmp_path.iterdir())


def test_figure_format_names_what_it_writes():
    assert plotting.figure_format("a.PNG") == "png" and plotting.figure_format("noext") == "png"
    assert plotting.figure_format("a.svg") == "svg"
    with pytest.raises(ValueError, match=r"cannot draw a \.txt figure.*\.png"):
        plotting.figure_format("a.txt")
