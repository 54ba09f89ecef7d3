"""The live view: the streaming tracker fed like a live device gives the batch result; the views
draw (terminal lines, PNG frames) and ``pdr live`` runs headless on a replay and on emulators."""

import threading

import numpy as np
import pytest

from pdr_lib.cli.main import main
from pdr_lib.devices.emulator import Emulator
from pdr_lib.devices.live import (
    LiveFigure,
    LiveTrack,
    PngView,
    TerminalView,
    View,
    chunk_of,
    replay_chunks,
    run,
)
from pdr_lib.io.recording import write_recording
from pdr_lib.simulate import simulate_walk
from pdr_lib.track.batch import track
from pdr_lib.track.params import TrackerParams
from pdr_lib.track.step_config import default_config


@pytest.fixture(scope="module")
def walk():
    return simulate_walk(route="straight", length_m=12.0, standing_s=(1.0, 1.0), seed=5).recording


class Frames(View):
    def __init__(self, live):
        self.live, self.times, self.steps = live, [], 0

    def step(self, event):
        self.steps += 1

    def frame(self):
        self.times.append(self.live.t)


@pytest.mark.parametrize("chunk_s", [0.05, 0.25, 3.0])
def test_live_track_equals_the_batch_tracker(walk, chunk_s):
    live = LiveTrack.for_recording(walk)
    frames = Frames(live)
    run(live, replay_chunks(walk, chunk_s=chunk_s), (frames,), every_s=2.0)
    start = walk.meta["start"]
    batch = track(walk, TrackerParams(start_x=start["x"], start_y=start["y"]))
    assert len(live.steps) == len(batch.steps) == frames.steps > 10
    assert np.allclose(live.track, batch.track[:, 1:])
    # Frames every 2 s of data time (and one at the end), whatever the chunking.
    assert len(frames.times) == int(walk.duration // 2.0) + 1 or chunk_s > 2.0
    # The arrow shows the compass heading (declination added) of the latest samples.
    assert live.heading_deg == pytest.approx((walk.samples["heading"].iloc[-8:].mean() + 3.61) % 360, abs=1.0)


def test_rows_from_the_recorder_become_chunks():
    chunk = chunk_of(("t", "ax", "ay", "az", "heading"), [(0.0, 1, 2, 3, 90.0), (0.05, 1, 2, 3, 91.0)])
    assert list(chunk) == ["t", "ax", "ay", "az", "heading"] and chunk["heading"].tolist() == [90.0, 91.0]


def test_terminal_and_png_views(walk, tmp_path):
    import io

    live = LiveTrack.for_recording(walk)
    text = io.StringIO()
    png = tmp_path / "live.png"
    run(live, replay_chunks(walk), (TerminalView(live, text), PngView(LiveFigure(live), png)), every_s=5.0)
    lines = text.getvalue().splitlines()
    assert len(lines) == len(live.steps) + 1 and lines[0].startswith("step    1")
    assert f"steps {len(live.steps):4d}" in lines[-1]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # The same state draws the same bytes (byte-stable frames).
    assert LiveFigure(live).png() == LiveFigure(live).png()


@pytest.fixture
def headless(monkeypatch):
    """No screen, and SIGTERM's handler given back after `pdr live` installed its own."""
    import signal

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    sigterm = signal.getsignal(signal.SIGTERM)
    yield
    signal.signal(signal.SIGTERM, sigterm)


def test_pdr_live_replay_headless(walk, tmp_path, headless, capsys):
    source = write_recording(walk, tmp_path / "walk.csv")
    assert main(["live", "--replay", str(source), "--speed", "max", "--every", "5", "--png",
                 str(tmp_path / "f.png")]) == 0
    steps = [line for line in capsys.readouterr().out.splitlines() if line.startswith("step")]
    # The steps pdr track counts (its detector for the belt: band-peaks since D-0.8, not track()'s chapter6).
    assert len(steps) == len(default_config(walk).track(walk).steps) and (tmp_path / "f.png").exists()
    assert main(["live", "--replay", str(source), "--view", "window"]) == 2
    error = capsys.readouterr().err
    assert len(error.strip().splitlines()) == 1 and "no screen" in error


def test_pdr_live_from_emulated_devices(walk, tmp_path, headless, capsys):
    emulator = Emulator(walk, speed=3.0)
    thread = threading.Thread(target=emulator.run, daemon=True)
    thread.start()
    try:
        ports = emulator.paths()
        status = main(["live", "--compass", ports["compass"], "--accel", ports["accel"], "--idle", "1",
                       "--out", str(tmp_path / "r.csv")])
    finally:
        emulator.stop()
        thread.join(5)
    captured = capsys.readouterr()
    assert status == 0, captured.err
    steps = [line for line in captured.out.splitlines() if line.startswith("step")]
    # The tracker counts in samples (--rate 20, the device's own rate), so 3× speed finds the same
    # steps (±1); only the printed times are 3× shorter.
    assert abs(len(steps) - len(track(walk).steps)) <= 1
    assert (tmp_path / "r.json").exists()
