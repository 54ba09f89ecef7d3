"""Reader, recorder and emulators together, on pseudo-terminals and pyserial URLs (no hardware).

Real-time tests are a few seconds each; every wait has a timeout. The targets of the devices
issue: a simulated walk replayed and recorded in real time keeps its step count (±1) and ≥ 95 %
of its rows; an emulator killed mid-walk stops the recorder with one line, exit 1, and a file
holding every row read up to the kill.
"""

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import serial

from pdr_lib.cli.main import main
from pdr_lib.conventions import STANDARD_GRAVITY
from pdr_lib.devices.emulator import Emulator, FaultError, parse_fault
from pdr_lib.devices.h48c import G_PER_COUNT, AccelFormat, AccelReading, H48CParser, accel_sentence, counts_of
from pdr_lib.devices.hmr3300 import CompassFormat, CompassReading
from pdr_lib.devices.reader import DevicePort, RowMerger, pty_identity
from pdr_lib.devices.recorder import DeviceSpec, record, record_to_file
from pdr_lib.io.recording import read_recording, write_recording
from pdr_lib.simulate import simulate_walk
from pdr_lib.track.batch import track

PDR = [sys.executable, "-m", "pdr_lib"]


@pytest.fixture(scope="module")
def short_walk():
    """A 7 s simulated walk (6 m north, 1 s standing before and after), 144 rows at 20 Hz."""
    return simulate_walk(route="straight", length_m=6.0, standing_s=(1.0, 1.0), seed=3).recording


def start(emulator):
    thread = threading.Thread(target=emulator.run, daemon=True)
    thread.start()
    return thread


def specs(paths):
    return DeviceSpec(paths["accel"], AccelFormat()), DeviceSpec(paths["compass"], CompassFormat())


def source_index(recorded, source):
    """For each recorded row, the source row whose quantised acceleration it carries (−1: none).

    Rows are matched in order, so a row that repeats an earlier one (standing still) maps forward."""
    step = G_PER_COUNT * STANDARD_GRAVITY
    quantised = (np.array([counts_of(a) for a in source.acc]) - 2048) * step
    index, last = [], -1
    for row in recorded.acc:  # in order: the next source row that matches (still rows repeat)
        match = np.flatnonzero(np.all(np.abs(quantised[last + 1:] - row) < 1e-4, axis=1))
        last = last + 1 + int(match[0]) if len(match) else len(source.acc)
        index.append(last if len(match) else -1)
    return np.array(index)


def test_merger_holds_the_compass_and_invents_no_rows():
    merger = RowMerger(t0=10.0)
    rows = merger.add([AccelReading(10.00, 0, 0, 9.8)])  # before any compass reading: not written
    rows += merger.add([CompassReading(10.02, 90.0, 1.0, 2.0)])
    rows += merger.add([AccelReading(10.05, 0, 0, 9.8), AccelReading(10.10, 0, 0, 9.7)])
    rows += merger.add([CompassReading(10.145, 91.0, 1.0, 2.0), AccelReading(10.15, 0, 0, 9.6),
                        AccelReading(10.15, 0, 0, 9.5)])
    assert [r[0] for r in rows] == pytest.approx([0.05, 0.10, 0.15, 0.150001])
    assert [r[4] for r in rows] == [90.0, 90.0, 91.0, 91.0]  # held, not interpolated
    assert merger.counts == {"before_compass": 1, "rows": 4, "time_nudged": 1}
    thinned = RowMerger(t0=0.0, compass_mode=None, rate_hz=20.0)
    kept = thinned.add([AccelReading(t, 0, 0, 9.8) for t in np.arange(1000) / 100])  # 10 s at 100 Hz
    assert abs(len(kept) - 200) <= 1 and thinned.counts["thinned"] == 1000 - len(kept)
    assert np.median(np.diff([r[0] for r in kept])) == pytest.approx(0.05)


def test_reader_on_a_pyserial_url():
    """loop:// echoes what is written: lines written in pieces come back as readings."""
    import queue

    port = serial.serial_for_url("loop://", timeout=0.05)
    events = queue.Queue()
    reader = DevicePort("accel", port, H48CParser(), events).start()
    try:
        data = b"noise\r\n" + b"".join(accel_sentence((0.1 * i, 0.0, 9.8)) for i in range(5))
        for i in range(0, len(data), 7):
            port.write(data[i:i + 7])
        readings, deadline = [], time.monotonic() + 5
        while len(readings) < 5 and time.monotonic() < deadline:
            try:
                event = events.get(timeout=0.2)
            except queue.Empty:
                continue
            readings += list(event.readings)
        assert [round(r.ax, 1) for r in readings] == [0.0, 0.1, 0.2, 0.3, 0.4]
        assert reader.parser.counts["partial_first"] == 1  # "noise" before the first terminator
    finally:
        reader.stop()
        port.close()


def test_socket_url_device_that_reconnects():
    """A device behind socket:// drops the connection once and comes back: one reconnect, no stop."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(2)
    host, tcp_port = server.getsockname()

    def device():
        for connection_number in range(2):
            connection, _ = server.accept()
            with connection:
                for i in range(15):
                    connection.sendall(accel_sentence((0.0, 0.0, 9.8 + 0.01 * i)))
                    time.sleep(0.02)
                if connection_number == 1:  # then at rest, connected, until the reader hangs up
                    connection.settimeout(10)
                    connection.recv(1)
        server.close()

    threading.Thread(target=device, daemon=True).start()
    events = []
    result = record(DeviceSpec(f"socket://{host}:{tcp_port}", AccelFormat()), None, idle_s=1.0,
                    reconnect_s=3.0, on_event=lambda e, t: events.append(e.kind), sinks=())
    assert result.stop == "idle"
    assert result.reconnects["accel"] == 1 and "lost" in events and "back" in events
    assert 20 <= result.rows <= 30  # 2 × 15 lines, less a cut first line after each opening


def test_replayed_walk_recorded_in_real_time_keeps_steps_and_rows(short_walk, tmp_path):
    emulator = Emulator(short_walk, speed=1.0)
    thread = start(emulator)
    out = tmp_path / "recorded.csv"
    try:
        began = time.monotonic()
        result = record_to_file(out, *specs(emulator.paths()), idle_s=1.0)
        elapsed = time.monotonic() - began
    finally:
        emulator.stop()
        thread.join(5)
    recorded = read_recording(out)
    assert result.stop == "idle" and len(recorded.samples) == result.rows
    assert result.rows >= 0.95 * len(short_walk.samples)
    # Honest time: the recorded span is the walk's (real time), within the clock's jitter.
    assert recorded.duration == pytest.approx(short_walk.duration, abs=0.3)
    assert elapsed >= short_walk.duration
    # Regular intervals; a loaded machine may stamp rows up to the 0.3 s above late, which makes the
    # file irregular by the index drift (then resampled and said) but is no fault of the recorder.
    timing = recorded.timing()
    assert timing["jitter"] <= 0.05 and not timing["gaps"] and timing["drift_s"] <= 0.3
    assert abs(len(track(recorded).steps) - len(track(short_walk).steps)) <= 1
    index = source_index(recorded, short_walk)
    assert (index >= 0).all() and (np.diff(index) == 1).all()  # no row lost in between, none invented
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["recorder"]["stop"] == "idle" and meta["recorder"]["rows"] == result.rows


def test_emulator_killed_mid_walk_stops_the_recorder_with_one_line(short_walk, tmp_path, capsys):
    """The emulator is a process, killed with SIGKILL; the recorder is `pdr record` (in this process)."""
    source = tmp_path / "walk.csv"
    write_recording(short_walk, source)
    emulator = subprocess.Popen([*PDR, "emulate", str(source)], stdout=subprocess.PIPE, text=True)
    out = tmp_path / "out.csv"

    def kill_mid_walk():
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:  # until 1.5 s of rows are in
            if out.exists() and len(out.read_bytes().splitlines()) > 30:
                break
            time.sleep(0.05)
        emulator.send_signal(signal.SIGKILL)  # mid-walk: the walk lasts 7 s

    sigterm = signal.getsignal(signal.SIGTERM)
    try:
        ports = json.loads(emulator.stdout.readline())
        threading.Thread(target=kill_mid_walk, daemon=True).start()
        status = main(["record", "--compass", ports["compass"], "--accel", ports["accel"], "--out", str(out),
                       "--reconnect", "1", "--quiet"])
    finally:
        emulator.kill()
        emulator.wait(10)
        signal.signal(signal.SIGTERM, sigterm)
    stderr = capsys.readouterr().err
    assert status == 1, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in stderr
    assert "lost at t = " in lines[0] and ("accel" in lines[0] or "compass" in lines[0])
    recorded = read_recording(out)  # valid
    held = int(lines[0].rsplit(" holds ", 1)[1].split()[0])
    assert len(recorded.samples) == held >= 30
    index = source_index(recorded, short_walk)
    assert (index >= 0).all() and (np.diff(index) == 1).all()  # every row up to the kill
    assert recorded.t[-1] < short_walk.duration - 1.0


def test_faults_are_counted_and_a_short_pause_does_not_end_the_recording(short_walk, tmp_path):
    faults = (*parse_fault("accel.drop:0.1"), *parse_fault("compass.garble:0.3"),
              *parse_fault("pause:2+0.5"))
    emulator = Emulator(short_walk, speed=2.0, faults=faults, seed=4)
    thread = start(emulator)
    try:
        result = record_to_file(tmp_path / "faulty.csv", *specs(emulator.paths()), idle_s=1.0)
    finally:
        emulator.stop()
        thread.join(5)
    assert result.stop == "idle"  # the pause (0.25 s of wall time at speed 2) is shorter than idle
    accel, compass, merger = result.counts["accel"], result.counts["compass"], result.counts["merger"]
    assert accel["accel"] == emulator.sent["accel"] - accel.get("partial_first", 0)
    assert emulator.dropped["accel"] > 10  # 10 % drops and a 0.5 s pause
    assert result.rows == accel["accel"] - merger.get("before_compass", 0)
    garbled = sum(compass.get(k, 0) for k in ("malformed", "not_ascii", "out_of_range", "text", "overlong"))
    assert garbled > 0 and compass["heading"] + garbled <= emulator.sent["compass"]
    recorded = read_recording(tmp_path / "faulty.csv")
    assert len(recorded.timing()["gaps"]) >= 1  # the pause is a gap in t, not invented rows


def test_a_device_that_disconnects_and_comes_back_is_reopened(short_walk, tmp_path):
    links = tmp_path / "links"
    links.mkdir()
    emulator = Emulator(short_walk, speed=2.0, faults=tuple(parse_fault("accel.disconnect:2+0.6")),
                        link_dir=links)
    thread = start(emulator)
    events = []
    try:
        result = record_to_file(tmp_path / "r.csv", *specs(emulator.paths()), idle_s=1.0, reconnect_s=3.0,
                                on_event=lambda e, t: events.append((e.kind, e.device)))
    finally:
        emulator.stop()
        thread.join(5)
    assert emulator.paths()["accel"] == str(links / "accel")
    assert ("lost", "accel") in events and ("back", "accel") in events
    assert result.stop == "idle" and result.reconnects == {"accel": 1, "compass": 0}
    assert 0.6 * len(short_walk.samples) < result.rows < len(short_walk.samples)


def _pty(link=None):
    """A pty as the emulator makes one: (master fd, slave name), the slave closed, raw."""
    import tty

    master, slave = os.openpty()
    tty.setraw(slave)
    name = os.ttyname(slave)
    os.close(slave)
    if link is not None:
        temporary = link.with_name(link.name + ".new")
        temporary.symlink_to(name)
        os.replace(temporary, link)
    return master, name


def _squat(name, timeout=3.0):
    """Open ptys until one gets ``name`` (the system hands out the lowest free number): another
    program's terminal under the number of one that closed. Returns its master fd, or None."""
    held, deadline = [], time.monotonic() + timeout
    try:
        while time.monotonic() < deadline:
            master, got = _pty()
            if got == name:
                return master
            held.append(master)
            if len(held) > 50:
                os.close(held.pop(0))
            time.sleep(0.01)
        return None
    finally:
        for master in held:
            os.close(master)


@pytest.mark.parametrize("through_link", [False, True])
def test_a_lost_pty_is_not_reopened_when_its_number_goes_to_another_program(tmp_path, through_link):
    """The race behind a flaky "unmatched row after the kill": the emulator is killed, its
    /dev/pts/N is freed, another program's new terminal gets N, and the reader reopened N and
    recorded that program's lines. A lost pty comes back only through a link replaced since."""
    import queue as queue_module

    link = tmp_path / "accel" if through_link else None
    master, name = _pty(link)
    events = queue_module.Queue()
    port = DevicePort("accel", str(link or name), H48CParser(), events, reconnect_s=1.0, retry_s=0.05)
    port.start()
    squatter = None
    try:
        assert events.get(timeout=5).kind == "open"
        time.sleep(0.2)
        os.write(master, accel_sentence((0.0, 0.0, 9.8)) * 3)
        assert events.get(timeout=5).kind == "data"
        os.close(master)  # the device vanishes (an emulator killed)
        assert events.get(timeout=5).kind == "lost"
        squatter = _squat(name)
        if squatter is None:
            pytest.skip(f"another process took {name} first")
        foreign = accel_sentence((1.234, -2.345, 3.456))
        kinds, deadline = [], time.monotonic() + 3.0
        while "gone" not in kinds and time.monotonic() < deadline:
            os.write(squatter, foreign)  # valid lines, someone else's
            try:
                kinds.append(events.get(timeout=0.05).kind)
            except queue_module.Empty:
                pass
        assert kinds == ["gone"], kinds  # no "back", no foreign "data"
    finally:
        port.stop()
        if squatter is not None:
            os.close(squatter)
    if through_link:  # the emulator's way back: a new port behind a replaced link is reopened
        master, _ = _pty(link)
        events = queue_module.Queue()
        port = DevicePort("accel", str(link), H48CParser(), events, reconnect_s=1.0, retry_s=0.05)
        try:
            port.start()
            assert events.get(timeout=5).kind == "open"
            before = pty_identity(str(link))
            os.close(master)
            assert events.get(timeout=5).kind == "lost"
            master, _ = _pty(link)
            assert pty_identity(str(link)) != before
            assert events.get(timeout=5).kind == "back"
        finally:
            port.stop()
            os.close(master)


def test_the_emulated_compass_answers_commands(short_walk):
    emulator = Emulator(short_walk, speed=1.0)
    thread = start(emulator)
    compass = serial.Serial(emulator.paths()["compass"], 19200, timeout=0.3)
    accel = serial.Serial(emulator.paths()["accel"], 19200, timeout=0.3)
    try:
        time.sleep(0.5)
        compass.write(b"*S\r\n")  # output off
        time.sleep(0.3)
        compass.reset_input_buffer()
        time.sleep(0.4)
        assert compass.read(compass.in_waiting or 1) == b""  # silent
        compass.write(b"*Q\r\n*X\r\n")
        time.sleep(0.3)
        reply = compass.read(200).split(b"\r\n")
        assert len(reply[0].split(b",")) == 3 and reply[1] == b"#I"
    finally:
        emulator.stop()
        compass.close()
        accel.close()
        thread.join(5)


def test_bad_faults_and_ports_exit_2_with_one_line(tmp_path, short_walk, capsys):
    with pytest.raises(FaultError):
        parse_fault("explode:1")
    source = tmp_path / "walk.csv"
    write_recording(short_walk, source)
    for fault in ("drop:2", "pause:3", "accel.disconnect:x", "wobble:1"):
        assert main(["emulate", str(source), "--fault", fault]) == 2
        captured = capsys.readouterr()
        assert captured.out == "" and len(captured.err.strip().splitlines()) == 1, captured.err
        assert fault in captured.err
    result = subprocess.run([*PDR, "record", "--accel", str(tmp_path / "no-such-port"), "--out",
                             str(tmp_path / "x.csv"), "--reconnect", "0.3"], capture_output=True, text=True,
                            timeout=30)
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert "no-such-port" in result.stderr and "Traceback" not in result.stderr
    assert os.path.exists(tmp_path / "x.json")  # the sidecar came first; the file is valid but empty


@pytest.mark.parametrize("command,stop", [("record", ["--duration", "1"]), ("record", ["--duration", "0.01"]),
                                          ("live", ["--view", "terminal", "--compass", "/dev/no-such-port"])])
def test_a_port_that_cannot_be_opened_exits_2_whatever_stops_the_session(tmp_path, capsys, command, stop):
    """Before the fix, ``--duration 1`` (shorter than --reconnect) ended "0 rows" with exit 0."""
    out = tmp_path / "x.csv"
    arguments = [command, "--accel", str(tmp_path / "no-such-port"), "--out", str(out), *stop]
    started = time.monotonic()
    assert main(arguments) == 2
    captured = capsys.readouterr()  # (pdr live's terminal view prints its final status on stdout)
    assert captured.out == "" or command == "live"
    assert len(captured.err.strip().splitlines()) == 1, captured.err
    assert f"accel: cannot open {tmp_path / 'no-such-port'} ([Errno 2]" in captured.err
    if command == "record":
        assert time.monotonic() - started < 3.0  # the duration's time, not the 3 s of --reconnect
    else:  # both ports wrong: both named, in a fixed order (before, whichever gave up first)
        assert captured.err.index("accel: cannot open") < captured.err.index("compass: cannot open")


def test_live_from_an_accelerometer_alone_is_refused_in_one_line(tmp_path, capsys):
    """Before: a traceback from the heading source (no heading column in the rows)."""
    assert main(["live", "--accel", str(tmp_path / "no-such-port"), "--view", "terminal"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and len(captured.err.strip().splitlines()) == 1, captured.err
    assert "--compass" in captured.err and "Traceback" not in captured.err


def test_magnetometer_mode_is_asked_for_and_recorded_in_microtesla(short_walk, tmp_path):
    """The recorder sends *M; the emulated compass switches and sends counts; rows carry µT."""
    emulator = Emulator(short_walk, speed=4.0)
    thread = start(emulator)
    try:
        accel = DeviceSpec(emulator.paths()["accel"], AccelFormat())
        compass = DeviceSpec(emulator.paths()["compass"], CompassFormat(mode="magnetometer"))
        result = record_to_file(tmp_path / "mag.csv", accel, compass, idle_s=1.0)
    finally:
        emulator.stop()
        thread.join(5)
    recorded = read_recording(tmp_path / "mag.csv")
    assert list(recorded.samples.columns) == ["t", "ax", "ay", "az", "mx", "my", "mz"]
    assert result.counts["compass"]["magnetometer"] > 10
    # Every recorded field is one the walk had (counts of 0.1 µT), held between 8 Hz readings.
    walk_field = short_walk.samples[["mx", "my", "mz"]].to_numpy()
    for row in recorded.samples[["mx", "my", "mz"]].to_numpy()[::10]:
        assert np.min(np.max(np.abs(walk_field - row), axis=1)) <= 0.05 + 1e-9


def test_a_stopped_session_closes_its_file_with_the_reason(short_walk, tmp_path):
    emulator = Emulator(short_walk, speed=1.0)
    thread = start(emulator)
    stop = threading.Event()
    threading.Timer(2.5, stop.set).start()
    try:
        result = record_to_file(tmp_path / "r.csv", *specs(emulator.paths()), stop_event=stop)
    finally:
        emulator.stop()
        thread.join(5)
    meta = json.loads((tmp_path / "r.json").read_text())
    assert result.stop == "interrupted" and meta["recorder"]["stop"] == "interrupted"
    assert len(read_recording(tmp_path / "r.csv").samples) == result.rows > 20


def test_pdr_emulate_contract_json_first_then_exit_0_when_the_reader_is_done(short_walk, tmp_path):
    source = tmp_path / "walk.csv"
    write_recording(short_walk, source)
    emulator = subprocess.Popen([*PDR, "emulate", str(source), "--speed", "4"], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
    try:
        first = emulator.stdout.readline()
        ports = json.loads(first)
        assert set(ports) == {"compass", "accel"} and all(p.startswith("/dev/") for p in ports.values())
        result = record_to_file(tmp_path / "r.csv", DeviceSpec(ports["accel"], AccelFormat()),
                                DeviceSpec(ports["compass"], CompassFormat()), idle_s=1.0)
        rest, errors = emulator.communicate(timeout=15)  # the reader closed both ports: it ends
    finally:
        emulator.kill()
    assert emulator.returncode == 0 and rest == "" and errors == ""
    assert result.stop == "idle" and result.rows >= 0.95 * len(short_walk.samples)
