"""The device parsers (HMR3300 compass, H48C accelerometer line): values, settings, and fuzzing.

The parsers must never raise on input and must count what they drop; cutting a byte stream at
arbitrary places must not change what they read (hypothesis draws the bytes and the cuts).
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pdr_lib.conventions import STANDARD_GRAVITY
from pdr_lib.devices.h48c import G_PER_COUNT, AccelFormat, H48CParser, accel_sentence, counts_of
from pdr_lib.devices.hmr3300 import (
    CompassFormat,
    CompassReading,
    HMR3300Parser,
    MagnetometerReading,
    heading_sentence,
    magnetometer_sentence,
)
from pdr_lib.devices.lines import LineAssembler

SYNC = b"\r\n"  # a leading terminator: the parser drops everything before the first one


def test_heading_sentence_is_parsed_in_degrees():
    parser = HMR3300Parser()
    readings = parser.feed(SYNC + b"123.4, 18.6, -0.5\r\n", t=2.5)
    assert readings == [CompassReading(2.5, 123.4, 18.6, -0.5)]
    assert parser.counts["heading"] == 1


def test_field_order_is_a_setting():
    parser = HMR3300Parser(CompassFormat(order=("heading", "roll", "pitch")))
    (reading,) = parser.feed(SYNC + b"123.4, 18.6, -0.5\r\n", t=0.0)
    assert (reading.pitch, reading.roll) == (-0.5, 18.6)
    with pytest.raises(ValueError):
        CompassFormat(order=("heading", "heading", "roll"))


def test_magnetometer_mode_counts_become_microtesla():
    parser = HMR3300Parser(CompassFormat(mode="magnetometer", counts_per_uT=10.0))
    readings = parser.feed(SYNC + b"1256, -234, -1894\r\n" + b"123.4, 18.6, -0.5\r\n", t=1.0)
    assert readings == [MagnetometerReading(1.0, 125.6, -23.4, -189.4)]
    assert parser.counts["other_mode"] == 1  # a heading sentence while expecting the field


def test_replies_banners_and_garbage_are_counted_not_read():
    parser = HMR3300Parser()
    stream = (SYNC + b"#I\r\n#Baud=19200\r\nHoneywell HMR3300 v1.2\r\n\r\n\xff\xfe\r\n1,2\r\n"
              b"400.0, 0.0, 0.0\r\n")
    assert parser.feed(stream, t=0.0) == []
    counts = parser.counts
    assert (counts["invalid_command"], counts["reply"], counts["text"], counts["empty"],
            counts["not_ascii"], counts["malformed"], counts["out_of_range"]) == (1, 1, 1, 1, 1, 1, 1)
    assert list(parser.messages) == ["#I", "#Baud=19200", "Honeywell HMR3300 v1.2"]


def test_the_first_fragment_after_opening_is_dropped():
    """A port opened mid-line shows the tail of a sentence, which may look like a valid one."""
    parser = HMR3300Parser()
    readings = parser.feed(b"3.4, 18.6, -0.5\r\n200.0, 1.0, 2.0\r\n", t=0.0)
    assert [r.heading for r in readings] == [200.0]
    assert parser.counts["partial_first"] == 1
    parser.resync()  # reopened
    assert parser.feed(b"0.0, 1.0, 2.0\r\n", t=1.0) == []


def test_sentences_round_trip_through_the_parser():
    fmt = CompassFormat(order=("heading", "roll", "pitch"))
    parser = HMR3300Parser(fmt)
    (reading,) = parser.feed(SYNC + heading_sentence(359.97, -12.34, 45.0, fmt), t=0.0)
    assert (reading.heading, reading.pitch, reading.roll) == (0.0, -12.3, 45.0)  # 0.1° resolution, wrapped
    mag = CompassFormat(mode="magnetometer")
    (field,) = HMR3300Parser(mag).feed(SYNC + magnetometer_sentence(25.04, -3.0, -40.0, mag), t=0.0)
    assert (field.mx, field.my, field.mz) == (25.0, -3.0, -40.0)


def test_accelerometer_counts_to_metres_per_second_squared():
    parser = H48CParser()
    (reading,) = parser.feed(SYNC + b"2048,2048,2503,2048\r\n", t=0.5)
    assert (reading.ax, reading.ay) == (0.0, 0.0)
    assert reading.az == pytest.approx(455 * G_PER_COUNT * STANDARD_GRAVITY)
    assert reading.az == pytest.approx(9.8155, abs=1e-3)  # ≈ 1 g: 455 counts


def test_accelerometer_checksum_catches_a_garbled_digit():
    line = accel_sentence((0.5, -0.2, 9.81))
    assert b"*" in line
    good = H48CParser().feed(SYNC + line, t=0.0)
    garbled = line.replace(line[:1], b"3" if line[:1] != b"3" else b"4", 1)
    parser = H48CParser()
    assert parser.feed(SYNC + garbled, t=0.0) == [] and parser.counts["checksum"] == 1
    assert good[0].az == pytest.approx(9.81, abs=G_PER_COUNT * STANDARD_GRAVITY / 2 + 1e-9)


def test_accelerometer_axes_map_onto_the_body_frame():
    fmt = AccelFormat(axes=("-y", "x", "z"))  # module y points backwards, module x to the left
    body = (1.0, 2.0, 9.8)
    (reading,) = H48CParser(fmt).feed(SYNC + accel_sentence(body, fmt=fmt), t=0.0)
    step = G_PER_COUNT * STANDARD_GRAVITY
    assert np.allclose((reading.ax, reading.ay, reading.az), body, atol=step / 2 + 1e-9)
    assert counts_of(body, fmt=fmt)[1] < 2048  # forward is the module's −y


def test_accelerometer_out_of_range_and_malformed_lines_are_counted():
    parser = H48CParser()
    assert parser.feed(SYNC + b"2048,2048,4095,2048\r\n5000,1,1,1\r\n1,2,3\r\nabc\r\n", t=0.0) == []
    assert parser.counts["out_of_range"] == 2 and parser.counts["malformed"] == 2


def test_overlong_runs_without_a_terminator_are_dropped():
    lines = LineAssembler(max_line=20, synced=True)
    assert lines.feed(b"x" * 50) == []
    assert lines.feed(b"yyy\r\nok\r\n") == [b"ok"]  # the rest of the long run goes too
    assert lines.counts["overlong"] == 1


def valid_stream(rng, n):
    """n compass and n accelerometer sentences of random values."""
    compass = [heading_sentence(h, p, r) for h, p, r in
               zip(rng.uniform(0, 360, n), rng.uniform(-80, 80, n), rng.uniform(-170, 170, n))]
    accel = [accel_sentence(a) for a in rng.normal(0, 8, (n, 3))]
    return compass, accel


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=600), st.lists(st.integers(0, 600), max_size=12))
def test_fuzz_random_bytes_never_raise(data, cuts):
    for parser in (HMR3300Parser(), HMR3300Parser(CompassFormat(mode="magnetometer")), H48CParser()):
        bounds = sorted({0, len(data), *(c for c in cuts if c <= len(data))})
        readings = []
        for a, b in zip(bounds[:-1], bounds[1:]):
            readings += parser.feed(data[a:b], t=float(a))
        terminators = data.count(b"\n")
        counts = parser.counts
        # Each reading is counted once; no more lines are accounted for than were terminated.
        assert len(readings) == counts["heading"] + counts["magnetometer"] + counts["accel"]
        assert sum(counts.values()) - counts["overlong"] <= terminators
        for r in readings:
            assert all(math.isfinite(v) for v in r.__dict__.values())


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 2**32 - 1), st.lists(st.integers(0, 5000), max_size=30),
       st.binary(max_size=40), st.integers(0, 30))
def test_fuzz_random_cuts_and_garbage_between_lines(seed, cuts, garbage, where):
    """Valid lines survive any chunking and a garbage line between them; nothing is invented."""
    rng = np.random.default_rng(seed)
    compass, accel = valid_stream(rng, 30)
    garbage_line = garbage.replace(b"\n", b"") + b"\r\n"
    for sentences, make in ((compass, HMR3300Parser), (accel, H48CParser)):
        lines = list(sentences)
        lines.insert(min(where, len(lines)), garbage_line)
        stream = SYNC + b"".join(lines)
        whole = make().feed(stream, t=0.0)
        parser = make()
        bounds = sorted({0, len(stream), *(c for c in cuts if c <= len(stream))})
        pieces = [r for a, b in zip(bounds[:-1], bounds[1:]) for r in parser.feed(stream[a:b], t=0.0)]
        assert pieces == whole
        # All 30 valid sentences read, plus at most the garbage line if it happens to be valid.
        assert 30 <= len(whole) <= 31
        assert sum(parser.counts.values()) == len(lines)


def test_the_documented_examples_hold():
    """docs/devices.md and the module docstrings quote these lines: they must parse as stated."""
    assert accel_sentence((0.0, 0.0, STANDARD_GRAVITY)) == b"2048,2048,2503,2048*26\r\n"
    (sample,) = H48CParser().feed(SYNC + b"2051,2040,2501,2048*24\r\n", t=0.0)
    assert sample.ax == pytest.approx(3 * G_PER_COUNT * STANDARD_GRAVITY)


@pytest.mark.parametrize("heading_deg, pitch_deg, roll_deg",
                         [(0.0, 0.0, 0.0), (90.0, 0.0, 0.0), (225.0, 20.0, -10.0), (359.0, -15.0, 25.0)])
def test_emulated_compass_from_a_magnetometer_follows_the_conventions(heading_deg, pitch_deg, roll_deg):
    """A sensor turned to ``heading_deg`` (clockwise from north) and tilted, in a field pointing north
    and down: without a heading column the emulated compass derives the heading from mx, my, mz
    (tilt-compensated with gravity from ax, ay, az), and its sentence reads back as that heading."""
    from pdr_lib.conventions import rotation_body_to_map
    from pdr_lib.devices.emulator import compass_values
    from pdr_lib.io.recording import from_arrays

    field_map = np.array([0.0, 25.0, -40.0])  # east, north, up [µT]
    rotation = rotation_body_to_map(heading_deg, pitch_deg, roll_deg)
    field_body = rotation.T @ field_map
    up_body = rotation.T @ np.array([0.0, 0.0, STANDARD_GRAVITY])  # a still sensor reads +g up
    n = 40
    mag = {name: np.full(n, value) for name, value in zip(("mx", "my", "mz"), field_body)}
    rec = from_arrays(np.arange(n) / 20.0, np.tile(up_body, (n, 1)), {"rate_hz": 20.0}, **mag)
    values = compass_values(rec)
    assert np.allclose((values["heading"] - heading_deg + 180) % 360 - 180, 0.0, atol=1e-6)
    (reading,) = HMR3300Parser().feed(SYNC + heading_sentence(values["heading"][0], 0.0, 0.0), t=0.0)
    assert abs((reading.heading - heading_deg + 180) % 360 - 180) <= 0.05


def test_the_emulated_module_saturates_at_three_g_and_the_parser_reads_it():
    (sample,) = H48CParser().feed(SYNC + accel_sentence((40.0, -40.0, 9.8)), t=0.0)
    full_scale = 1363 * G_PER_COUNT * STANDARD_GRAVITY  # 3 g in whole counts
    assert (sample.ax, sample.ay) == pytest.approx((full_scale, -full_scale))
