"""Hostile input, round 3 (D-0.9): no hang, bounded memory, and the reader's own messages.

Every input is generated here, in ``tmp_path``; each case finishes well under 10 s. A case that
could hang runs with a deadline (a thread joined with a timeout, or a process with ``timeout=``), and
a case about memory runs as its own process whose peak is read with ``os.wait4`` or bounded with
``RLIMIT_AS``, so that a regression fails the test instead of the machine.
"""

import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from test_hostile import refused  # the one-line-refusal check the hostile tests share

from pdr_lib.cli.main import main
from pdr_lib.io import csv_parser

ROOT = Path(__file__).resolve().parents[1]


def good_rows(n=400, rate=20.0):
    return ["t,ax,ay,az"] + [f"{i / rate:.2f},0.1,0.2,9.8" for i in range(n)]


def write_rows(path, rows, encoding="utf-8"):
    path.write_text("\n".join(rows) + "\n", encoding=encoding)
    return path


def environment():
    return {**os.environ, "PYTHONPATH": str(ROOT)}


def run_measured(argv, limit_as=None, timeout=60):
    """(exit status, stderr, peak RSS in MB) of the command line ``pdr ARGV`` as its own process.

    The peak is the child's own VmHWM, written as it ends: ``ru_maxrss`` would count the pages of
    the (large) test process it was forked from. ``limit_as`` bounds its address space."""
    peak_file = Path(tempfile.mkstemp(prefix="peak.", suffix=".txt")[1])
    script = ("import resource, sys\n"
              f"limit = {limit_as if limit_as is not None else -1}\n"
              "if limit > 0:\n"
              "    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))\n"
              "from pdr_lib.cli.main import main\n"
              "try:\n"
              "    status = main(sys.argv[1:])\n"
              "finally:\n"
              "    peak = [line.split()[1] for line in open('/proc/self/status')\n"
              "            if line.startswith('VmHWM')]\n"
              f"    open({str(peak_file)!r}, 'w').write(peak[0])\n"
              "sys.exit(status)\n")
    try:
        result = subprocess.run([sys.executable, "-c", script, *map(str, argv)], stdout=subprocess.DEVNULL,
                                stderr=subprocess.PIPE, env=environment(), timeout=timeout)
        peak_kb = int(peak_file.read_text() or 0)
    except subprocess.TimeoutExpired:
        pytest.fail(f"pdr {' '.join(map(str, argv))} ran for more than {timeout} s")
    finally:
        peak_file.unlink(missing_ok=True)
    return result.returncode, result.stderr.decode("utf-8", "replace"), peak_kb / 1024


def finishes(function, seconds=10.0):
    """Run ``function`` in a thread; fail if it has not returned within ``seconds``. Its result or error."""
    outcome = {}

    def target():
        try:
            outcome["value"] = function()
        except BaseException as error:  # handed to the test
            outcome["error"] = error

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(seconds)
    assert not thread.is_alive(), f"still running after {seconds} s"
    return outcome


# ------------------------------------------------------------------ the header and the split point

def test_a_header_of_100000_names_is_checked_in_linear_time(capsys, tmp_path):
    names = ["t", "ax", "ay", "az"] + [f"c{i}" for i in range(100_000)]
    path = tmp_path / "wide.csv"
    path.write_text(",".join(names + ["c99999"]) + "\n", encoding="utf-8")
    start = time.perf_counter()
    refused(capsys, "info", path, words=("line 1", "column 'c99999'", "named twice"))
    path.write_text(",".join(names) + "\n" + ",".join(["0"] * len(names)) + "\n", encoding="utf-8")
    refused(capsys, "info", path, words=("line 1", "100,004 columns", "1,000"))
    assert time.perf_counter() - start < 10.0


def test_the_split_point_search_stops_at_the_end_of_a_file_that_shrinks(tmp_path, monkeypatch):
    path = write_rows(tmp_path / "big.csv", good_rows(10))
    real_open = open

    class Shrunk:
        """The file as seen after it was truncated behind the reader: every read() is at its end."""

        def __init__(self, *args, **kwargs):
            self._file = real_open(*args, **kwargs)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self._file.close()

        def readline(self, *args):
            return self._file.readline(*args)

        def tell(self):
            return self._file.tell()

        def seek(self, *args):
            return self._file.seek(*args)

        def read(self, *args):
            return b""

    monkeypatch.setattr(csv_parser, "open", Shrunk, raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    size = path.stat().st_size
    monkeypatch.setattr(csv_parser, "_PARALLEL_BYTES", 0)
    outcome = finishes(lambda: csv_parser._split_point(path, size), seconds=5.0)
    assert outcome == {"value": None}


# ------------------------------------------------------------------ the reader's own messages

def test_a_cell_over_131072_characters_is_named_at_its_line(capsys, tmp_path):
    rows = good_rows()
    rows[12] = "0.55,0.1,0.2," + "9" * 140_000
    refused(capsys, "info", write_rows(tmp_path / "huge.csv", rows), words=("line 13", "column 'az'"))
    rows[12] = "0.55,0.1,0.2," + "x" * 140_000
    refused(capsys, "track", write_rows(tmp_path / "text.csv", rows),
            words=("line 13", "column 'az'", "not a number"))


@pytest.mark.parametrize("rows", [400, 600_000])  # the small file parsed once, the large one in two halves
def test_a_byte_that_is_not_utf8_is_named_at_its_line_and_column(capsys, tmp_path, rows):
    lines = good_rows(rows)
    line = rows * 3 // 4
    before, after = "\n".join(lines[:line]).encode(), "\n".join(lines[line + 1:]).encode()
    data = before + b"\n100.0,0.1,0.\xce2,9.8\n" + after
    path = tmp_path / "latin.csv"
    path.write_bytes(data + b"\n")
    refused(capsys, "info", path, words=(f"line {line + 1}", "column 'ay'", "0xCE", "UTF-8"))


def test_a_last_time_of_1e308_is_one_line_on_track(capsys, tmp_path):
    rows = good_rows()
    rows[-1] = "1e308,0.1,0.2,9.8"
    path = write_rows(tmp_path / "far.csv", rows)
    for command in ("track", "steps"):
        refused(capsys, command, path, words=("column 't'", "huge gap"))


def test_an_empty_cell_is_named_at_its_line_and_column(capsys, tmp_path):
    rows = good_rows()
    rows[12] = "0.55,0.1,,9.8"
    refused(capsys, "track", write_rows(tmp_path / "hole.csv", rows),
            words=("line 13", "column 'ay'", "missing value"))


@pytest.mark.parametrize("cell, words", [
    ("\u0660.\u0662", ("non-ASCII digit", "U+0660", "ARABIC-INDIC DIGIT ZERO")),
    ("\uff10.\uff12", ("non-ASCII digit", "U+FF10", "FULLWIDTH DIGIT ZERO")),
    ("\u00a00.2", ("non-ASCII space", "U+00A0", "NO-BREAK SPACE")),
    ("0.2\u202f", ("non-ASCII space", "U+202F")),
])
def test_digits_and_spaces_outside_ascii_are_named_with_line_and_column(capsys, tmp_path, cell, words):
    rows = good_rows()
    rows[11] = f"0.50,0.1,{cell},9.8"
    refused(capsys, "info", write_rows(tmp_path / "digits.csv", rows),
            words=("line 12", "column 'ay'") + words)


def test_a_leading_blank_line_is_named_not_called_empty(capsys, tmp_path):
    path = tmp_path / "blank.csv"
    path.write_text("\n" + "\n".join(good_rows()) + "\n", encoding="utf-8")
    message = refused(capsys, "info", path, words=("line 1", "blank", "header"))
    assert "empty" not in message
    path.write_text("", encoding="utf-8")
    refused(capsys, "info", path, words=("the file is empty",))


@pytest.mark.parametrize("encoding, words", [
    ("utf-32", ("UTF-32",)), ("utf-32-le", ("UTF-32",)), ("utf-32-be", ("UTF-32",)),
    ("utf-16", ("UTF-16",)), ("utf-16-le", ("UTF-16",)),
])
def test_utf32_is_named_utf32(capsys, tmp_path, encoding, words):
    message = refused(capsys, "info", write_rows(tmp_path / "wide.csv", good_rows(), encoding=encoding),
                      words=words)
    if encoding.startswith("utf-32"):
        assert "UTF-16" not in message


# ------------------------------------------------------------------ memory

def test_a_2_gb_sparse_file_of_nul_bytes_is_refused_at_its_offset_in_little_memory(tmp_path):
    path = write_rows(tmp_path / "sparse.csv", good_rows())
    good_size = path.stat().st_size
    subprocess.run(["truncate", "-s", "2G", str(path)], check=True)  # a hole: no disk used
    # bounded at 2 GB of address space, so the old reader fails the test instead of the machine
    status, error, peak_mb = run_measured(["info", path], limit_as=2 << 30, timeout=30)
    lines = error.strip().splitlines()
    assert status == 2 and len(lines) == 1, error
    assert "NUL byte" in lines[0] and f"byte {good_size:,}" in lines[0] and "line 402" in lines[0]
    assert peak_mb < 300, peak_mb


def test_the_reader_reserves_address_space_for_the_rows_not_for_the_bytes(tmp_path):
    """A 59 MB file of 10 columns (600,000 rows, 48 MB of floats) read within its own size plus
    96 MB of address space beyond what the imports take (the old reader reserved 3× the file)."""
    rng = np.random.default_rng(0)
    values = rng.normal(0, 1, (1000, 9)) + [0, 0, 9.8, 0, 0, 0, 20, 0, -40]  # a field in µT (D-0.7)
    rest = [",".join(f"{v:.7g}" for v in row) for row in values]
    path = tmp_path / "wide.csv"
    with open(path, "w", encoding="utf-8") as stream:
        stream.write("t,ax,ay,az,gx,gy,gz,mx,my,mz\n")
        stream.write("".join(f"{i / 100:.2f},{rest[i % 1000]}\n" for i in range(600_000)))
    script = (
        "import ctypes, resource, sys\n"
        "ctypes.CDLL(None).mallopt(-8, 1)\n"  # as the command line runs (one malloc arena)
        "from pdr_lib.io.recording import read_recording\n"
        "import pandas, numpy\n"
        "size = int(open('/proc/self/statm').read().split()[0]) * resource.getpagesize()\n"
        f"limit = size + {path.stat().st_size} + (96 << 20)\n"
        "resource.setrlimit(resource.RLIMIT_AS, (limit, limit))\n"
        f"print(len(read_recording({str(path)!r}).samples))\n"
    )
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=environment(),
                            timeout=60)
    assert result.returncode == 0, result.stderr[-500:]
    assert result.stdout.strip() == "600000"


# ------------------------------------------------------------------ small files: FIFOs, devices, size

@pytest.fixture
def walk_file(tmp_path):
    """A 20 s recording at 20 Hz (CSV only), for the commands that take a sidecar, profile, fixes or
    checkpoints beside it."""
    rng = np.random.default_rng(3)
    vertical = 9.8 + 2 * np.sin(2 * np.pi * 1.8 * np.arange(400) / 20)
    rows = ["t,ax,ay,az,heading"] + [f"{i / 20:.2f},{rng.normal(0, 1):.4f},{rng.normal(0, 1):.4f},"
                                     f"{vertical[i]:.4f},10.0" for i in range(400)]
    return write_rows(tmp_path / "walk.csv", rows)


def _small_file_cases(walk, target):
    return {
        "sidecar": (["info", walk], walk.with_suffix(".json"), "sidecar"),
        "profile": (["track", walk, "--profile", target], target, "profile"),
        "fixes": (["track", walk, "--fixes", target], target, "fixes file"),
        "checkpoints": (["evaluate", walk, "--checkpoints", target], target, "checkpoints file"),
    }


@pytest.mark.parametrize("kind", ["sidecar", "profile", "fixes", "checkpoints"])
def test_a_fifo_as_a_small_file_is_refused_not_waited_for(capsys, tmp_path, walk_file, kind):
    argv, fifo, what = _small_file_cases(walk_file, tmp_path / "small.json")[kind]
    os.mkfifo(fifo)
    outcome = finishes(lambda: refused(capsys, *argv, words=(str(fifo), what, "FIFO", "not a regular file")),
                       seconds=10.0)
    if "error" in outcome:
        raise outcome["error"]
    if fifo.exists():  # unblock a reader that did open it (the old code): the test then fails above
        fifo.unlink()


@pytest.mark.parametrize("kind", ["sidecar", "profile", "fixes", "checkpoints"])
def test_dev_zero_as_a_small_file_is_refused_not_read_until_memory_runs_out(capsys, walk_file, kind):
    argv, target, what = _small_file_cases(walk_file, Path("/dev/zero"))[kind]
    if kind == "sidecar":
        target.symlink_to("/dev/zero")
    # in a thread with a deadline: the old reader would fill the memory reading /dev/zero
    outcome = finishes(lambda: refused(capsys, *argv, words=(what, "device", "not a regular file")),
                       seconds=10.0)
    if "error" in outcome:
        raise outcome["error"]


@pytest.mark.parametrize("kind", ["sidecar", "profile", "fixes", "checkpoints"])
def test_a_small_file_over_16_mb_is_refused_with_the_limit(capsys, tmp_path, walk_file, kind):
    argv, target, what = _small_file_cases(walk_file, tmp_path / "big.json")[kind]
    with open(target, "wb") as stream:
        stream.truncate((16 << 20) + 1)  # sparse: the size is what is refused
    refused(capsys, *argv, words=(str(target), what, "16,777,217 bytes", "16 MB"))


def test_a_fifo_as_taps_is_refused(capsys, tmp_path, walk_file):
    route = tmp_path / "route.json"
    route.write_text(json.dumps([{"name": "a", "x": 0, "y": 0}, {"name": "b", "x": 0, "y": 10}]))
    taps = tmp_path / "taps.txt"
    os.mkfifo(taps)
    outcome = finishes(lambda: refused(capsys, "evaluate", walk_file, "--checkpoints", route, "--taps", taps,
                                       words=("taps file", "FIFO")), seconds=10.0)
    if "error" in outcome:
        raise outcome["error"]


# ------------------------------------------------------------------ zip entries

def _sensor_logger_tables(rows=400, rate=50.0):
    t = np.arange(rows) / rate
    acc = "time,seconds_elapsed,z,y,x\n" + "".join(f"{int(1e18 + s * 1e9)},{s:.4f},9.81,0.1,0.2\n" for s in t)
    meta = "version,device name,recording time,platform,appVersion\n1,Pixel,2024-01-01,android,1.0\n"
    return {"Metadata.csv": meta, "TotalAcceleration.csv": acc}


def _zip(path, tables, compression=None):
    import zipfile

    method = compression if compression is not None else zipfile.ZIP_DEFLATED
    with zipfile.ZipFile(path, "w", method) as archive:
        for name, text in tables.items():
            archive.writestr(name, text)
    return path


def _damaged(path, source, offset):
    """A copy of ``source`` with the byte at ``offset`` of TotalAcceleration.csv's data inverted."""
    import zipfile

    data = bytearray(source.read_bytes())
    with zipfile.ZipFile(source) as archive:
        info = archive.getinfo("TotalAcceleration.csv")
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    data[start + (offset if offset >= 0 else info.compress_size // 2)] ^= 0xFF
    path.write_bytes(bytes(data))
    return path


@pytest.mark.parametrize("compression, offset, words", [
    ("stored", -1, ("Bad CRC-32",)),         # a flipped byte in a stored entry: the CRC disagrees
    ("deflated", 1, ("decompressing",)),     # a corrupt deflate stream
])
def test_a_damaged_zip_entry_is_one_line_naming_archive_and_entry(capsys, tmp_path, compression, offset,
                                                                   words):
    import zipfile

    method = zipfile.ZIP_STORED if compression == "stored" else zipfile.ZIP_DEFLATED
    good = _zip(tmp_path / "good.zip", _sensor_logger_tables(), method)
    out = tmp_path / "out.csv"
    assert main(["import", str(good), "--out", str(out)]) == 0
    capsys.readouterr()
    bad = _damaged(tmp_path / "bad.zip", good, offset)
    refused(capsys, "import", bad, "--out", tmp_path / "again.csv",
            words=(f"{bad}:TotalAcceleration.csv", "damaged zip entry") + words)


def test_a_zip_bomb_entry_is_refused_by_its_size_in_little_memory(tmp_path):
    import zipfile

    bomb = tmp_path / "bomb.zip"
    with zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("Metadata.csv", _sensor_logger_tables()["Metadata.csv"])
        with archive.open("TotalAcceleration.csv", "w", force_zip64=True) as entry:
            block = b"0" * (1 << 20)
            for _ in range(200):  # 200 MB inflated, 200 KB in the archive
                entry.write(block)
    status, error, peak_mb = run_measured(["import", bomb, "--out", tmp_path / "out.csv"], limit_as=2 << 30)
    lines = error.strip().splitlines()
    assert status == 2 and len(lines) == 1, error
    for words in (f"{bomb}:TotalAcceleration.csv", "209,715,200 bytes", "128 MB"):
        assert words in lines[0], lines[0]
    assert peak_mb < 200, peak_mb


def test_an_empty_seconds_elapsed_cell_is_named_at_its_line(capsys, tmp_path):
    tables = _sensor_logger_tables()
    lines = tables["TotalAcceleration.csv"].split("\n")
    cells = lines[5].split(",")
    cells[1] = ""
    lines[5] = ",".join(cells)
    tables["TotalAcceleration.csv"] = "\n".join(lines)
    export = _zip(tmp_path / "export.zip", tables)
    refused(capsys, "import", export, "--out", tmp_path / "out.csv",
            words=("TotalAcceleration.csv", "line 6", "column 'seconds_elapsed'"))


def test_a_fifo_as_the_export_is_refused(capsys, tmp_path):
    fifo = tmp_path / "export.zip"
    os.mkfifo(fifo)
    outcome = finishes(lambda: refused(capsys, "import", fifo, "--out", tmp_path / "out.csv",
                                       words=(str(fifo), "FIFO")), seconds=10.0)
    if "error" in outcome:
        raise outcome["error"]


# ------------------------------------------------------------------ emulate: every wait sees its stop flag

@pytest.mark.parametrize("option, value", [
    ("--wait", "nan"), ("--wait", "inf"), ("--wait", "0"), ("--wait", "-1"),
    ("--speed", "1e-9"), ("--speed", "nan"), ("--speed", "1e300"),
    ("--repeat", "0"), ("--repeat", "10000000"),
])
def test_emulate_refuses_options_that_would_wait_for_ever(capsys, walk_file, option, value):
    outcome = finishes(lambda: refused(capsys, "emulate", walk_file, option, value, words=(option,)),
                       seconds=10.0)
    if "error" in outcome:
        raise outcome["error"]


def test_emulate_at_its_slowest_speed_stops_on_sigterm_within_a_second(tmp_path):
    """At --speed 0.01 a 5 Hz file's next sample is 12.5 s away (the compass ticks at 8 Hz): the
    replay's wait must end on SIGTERM, not at that sample."""
    import signal

    rows = ["t,ax,ay,az,heading"] + [f"{i / 5:.2f},0.1,0.2,9.8,10.0" for i in range(50)]
    path = write_rows(tmp_path / "slow.csv", rows)
    argv = [sys.executable, "-m", "pdr_lib", "emulate", str(path), "--speed", "0.01", "--wait", "20"]
    process = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=environment())
    try:
        ports = json.loads(process.stdout.readline())
        flags = os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK
        readers = [os.open(ports[name], flags) for name in ("compass", "accel")]
        time.sleep(1.0)  # streaming has started: the emulator now waits for the next sample
        assert process.poll() is None
        process.send_signal(signal.SIGTERM)
        start = time.monotonic()
        for reader in readers:
            os.close(reader)
        process.wait(timeout=10)
        assert time.monotonic() - start < 3.0
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
        process.stdout.close()
        process.stderr.close()


# ------------------------------------------------------------------ simulate --route: linear in the waypoints

def _zigzag(n, step_m=0.1):
    points = [(0.0, 0.0)]
    for i in range(n - 1):
        points.append((points[-1][0] + (step_m if i % 2 else -step_m), points[-1][1] + step_m))
    return points


def test_route_simulation_work_is_linear_in_the_waypoints(monkeypatch):
    """The corners' heading blends touch their own windows only: of the smoothstep evaluations, only
    the step envelope's two cover the whole internal grid, where the old loop evaluated the whole
    grid twice per corner (7,996 times here)."""
    from pdr_lib.simulate import core, simulate_walk

    evaluated = []
    real = core.smoothstep
    monkeypatch.setattr(core, "smoothstep", lambda x: evaluated.append(np.size(x)) or real(x))
    simulate_walk(route=_zigzag(4000), seed=1)
    grid = max(evaluated)
    assert evaluated.count(grid) == 2, evaluated.count(grid)
    assert len(evaluated) == 2 + 2 * 3998  # both profiles (course and trunk), each corner once
    assert max(n for n in evaluated if n != grid) < grid / 100


def test_simulate_with_4000_waypoints_finishes_in_seconds(capsys, tmp_path):
    route = ";".join(f"{x:.2f},{y:.2f}" for x, y in _zigzag(4000))
    start = time.perf_counter()
    assert main(["simulate", "--route", route, "--out", str(tmp_path / "zigzag.csv")]) == 0
    assert time.perf_counter() - start < 10.0
    assert "zigzag.csv" in capsys.readouterr().out


# ------------------------------------------------------------------ pdr steps: the detectors in chunks

@pytest.mark.parametrize("method", ["peak", "zero-crossing", "band-peaks-bouts", "combined"])
def test_detect_in_chunks_gives_the_steps_of_one_chunk(monkeypatch, method):
    """``detect`` streams a recording in chunks of DETECT_CHUNK samples (memory bounded by the chunk):
    the events are those of the stream fed the whole projected signal at once, bit for bit."""
    from pdr_lib.simulate import simulate_walk
    from pdr_lib.steps import METHODS, base
    from pdr_lib.steps.base import StepEvents
    from pdr_lib.steps.vertical import vertical_acceleration

    walk = simulate_walk(seed=2, rate_hz=50.0).recording
    detector = METHODS[method]()
    fs = walk.rate_hz
    vertical = vertical_acceleration(walk.acc, fs, "auto")
    signal = np.column_stack([walk.acc[:, 0], vertical]) if detector.input_kind == "foot" else vertical
    stream = detector.stream(fs)
    whole = StepEvents.from_steps(stream.update(signal) + stream.flush()).at_times(walk.t)
    monkeypatch.setattr(base, "DETECT_CHUNK", 777)  # many chunks, none a multiple of anything
    chunked = detector.detect(walk)
    assert len(chunked) == len(whole) > 50
    for name in ("times", "index", "a_max", "a_min", "duration"):
        np.testing.assert_array_equal(getattr(chunked, name), getattr(whole, name))


# ------------------------------------------------------------------ RuntimeWarning: one line or none

def test_fixes_at_1e308_are_one_line_not_warnings_and_a_traceback(capsys, tmp_path, walk_file):
    fixes = tmp_path / "fixes.json"
    fixes.write_text(json.dumps([{"t": 10.0, "x": 1e308, "y": 0.0}]))
    refused(capsys, "track", walk_file, "--fixes", fixes, words=(str(fixes), "fix 1", "field 'x'", "1e+308"))


def test_a_route_at_1e308_is_one_line_without_warnings(capsys, tmp_path):
    refused(capsys, "simulate", "--route", "1e308,0;-1e308,0", "--out", tmp_path / "far.csv",
            words=("route waypoints", "1e+07 m"))


def test_an_overflow_inside_a_command_is_one_error_line(capsys, tmp_path, walk_file):
    """A step-length profile of K = 1e308 overflowed the distance (warnings, then a traceback or an
    infinite answer): it is one error line (exit 2) — since D-0.7 the profile's range check names it
    before any arithmetic; any RuntimeWarning left inside a command is turned into one line too."""
    profile = tmp_path / "me.json"
    section = {"model": "weinberg", "params": {"K": 1e308}}
    profile.write_text(json.dumps({"version": 1, "step_length": section}))
    refused(capsys, "track", walk_file, "--profile", profile, words=("K", "1e+308"))


def test_a_runtime_warning_inside_a_command_is_one_error_line(capsys, monkeypatch, walk_file):
    import pdr_lib.cli.commands.info as info

    def overflowing(args):
        return int(np.float64(1e308) * 10 > 0)  # numpy warns: overflow in multiply

    monkeypatch.setattr(info, "run", overflowing)
    refused(capsys, "info", walk_file, words=("too large",))


def test_a_start_at_1e308_prints_no_runtime_warning(capsys, tmp_path, walk_file):
    """The rounding of the text answer handles 1e308 itself (``round`` for the values numpy cannot):
    the warnings it raised on the way are silenced, the answer is unchanged."""
    import warnings

    walk_file.with_suffix(".json").write_text(json.dumps({"start": {"x": 1e308, "y": 0.0}}))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        code = main(["track", str(walk_file)])
    out, err = capsys.readouterr()
    # refused by the sidecar's coordinate range since D-0.7, before any arithmetic warns
    assert code == 2 and "start.x" in err and "Traceback" not in err, err
    assert not [w for w in caught if issubclass(w.category, RuntimeWarning)], [str(w.message) for w in caught]
    from pdr_lib.cli.main import round_like_python

    values = np.array([[1e308, -1e308, 1.23456789]])
    np.testing.assert_array_equal(round_like_python(values, 4), [[1e308, -1e308, 1.2346]])
