"""Phone exports as the apps really write them (docs/phone-formats.md) and their hostile variants.

Synthetic exports are generated here from one known walk — a phone held flat in front, top edge at a
known heading, stepping at 2 Hz, turning 90° to the right half way — written in each app's documented
frame, units and layout (``docs/phone-formats.md``): Sensor Logger Android and iOS (with and without
``standardisation``, Metadata versions 2 and 3, ``AccelerometerUncalibrated.csv`` in g), phyphox
(standard, custom experiment, renamed tables, linear acceleration, Excel), generic CSVs. Every
export ``pdr import`` accepts is then read by ``pdr info`` and ``pdr track`` (exit 0): the importer
never writes a file ``pdr`` refuses. The three real Sensor Logger exports of
``../shared/data/app-exports`` are read in place (never copied) and skipped where absent.
"""

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

from pdr_lib.cli.main import main
from pdr_lib.conventions import heading_from_magnetometer
from pdr_lib.io.importers import detect_format, import_path
from pdr_lib.io.recording import read_recording

G = 9.80665
RATE = 100.0
DURATION = 20.0
STEP_HZ = 2.0
#: The walk's heading of the phone's top edge [deg, clockwise from north]: 30°, then 120° after 10-11 s.
HEADING_BEFORE, HEADING_AFTER = 30.0, 120.0
#: The Earth's field in east, north, up [µT] (inclination about 53° down).
FIELD_ENU = np.array([0.0, 30.0, -40.0])
APP_EXPORTS = Path(__file__).resolve().parents[2] / "shared" / "data" / "app-exports"
REAL = {"android": "inhand-20-steps-Zyf.zip", "ios": "inhand-20-steps-Cxh.zip",
        "ios-2021": "inhand-28-steps-Ido.zip"}
TRUE_STEPS = {"android": 20, "ios": 20, "ios-2021": 28}


def walk(rate=RATE, duration=DURATION):
    """Times [s], heading [deg], and the phone-frame (Android convention) gravity, user acceleration,
    angular rate [rad/s] and field [µT] of the known walk."""
    t = np.arange(0.0, duration, 1.0 / rate)
    heading = np.interp(t, [0, 10, 11, duration],
                        [HEADING_BEFORE, HEADING_BEFORE, HEADING_AFTER, HEADING_AFTER])
    psi = np.radians(heading)
    gravity = np.tile([0.0, 0.0, G], (len(t), 1))  # flat, screen up: specific force up
    bounce = 2.0 * np.sin(2 * np.pi * STEP_HZ * t)
    sway = 0.6 * np.sin(np.pi * STEP_HZ * t)
    user = np.column_stack([sway, 0.8 * np.cos(2 * np.pi * STEP_HZ * t), bounce])
    rate_z = -np.gradient(psi, t)  # a clockwise turn is a negative rotation about up
    gyro = np.column_stack([0.02 * np.sin(t), 0.02 * np.cos(t), rate_z])
    # phone x (right) = (cos ψ, −sin ψ, 0) and y (top) = (sin ψ, cos ψ, 0) in east, north, up
    x_axis = np.column_stack([np.cos(psi), -np.sin(psi), np.zeros_like(t)])
    y_axis = np.column_stack([np.sin(psi), np.cos(psi), np.zeros_like(t)])
    field = np.column_stack([x_axis @ FIELD_ENU, y_axis @ FIELD_ENU, np.full_like(t, FIELD_ENU[2])])
    return t, heading, gravity, user, gyro, field


def _table(path: Path, header: list[str], columns: list[np.ndarray]):
    """A CSV; integer columns (nanosecond epochs) written exactly, floats to 9 digits."""
    texts = [c.astype(str) if c.dtype.kind == "i" else np.char.mod("%.9g", c)
             for c in map(np.asarray, columns)]
    lines = [",".join(header)] + [",".join(row) for row in zip(*texts)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def sensor_logger(folder: Path, platform="android", standardised=None, version=3, acc="split",
                  magnetometer=True, orientation=True, mutate=None) -> Path:
    """A Sensor Logger export of the known walk as the app documents it (see the module docstring).

    ``acc``: "split" (Accelerometer.csv + Gravity.csv), "total" (TotalAcceleration.csv, Android) or
    "uncalibrated" (AccelerometerUncalibrated.csv; in g on iOS without standardisation).
    ``mutate(name, header, columns)`` may change a table before it is written."""
    folder.mkdir(parents=True)
    t, heading, gravity, user, gyro, field = walk()
    ios = platform == "ios"
    sign = -1.0 if ios and not standardised else 1.0
    epoch_ns = 1_700_000_000_000_000_000 + 123_456_789
    ns = epoch_ns + np.round(t * 1e9).astype(np.int64)

    def write(name, values, names=("z", "y", "x")):
        order = {"x": 0, "y": 1, "z": 2}
        header, columns = ["time"], [ns]
        if version >= 3:
            header.append("seconds_elapsed")
            columns.append(t + 0.05)
        for n in names:
            header.append(n)
            columns.append(values[:, order[n]] if n in order else values[n])
        if mutate is not None:
            mutate(name, header, columns)
        _table(folder / name, header, columns)

    if acc == "split":
        write("Accelerometer.csv", sign * user)
        write("Gravity.csv", sign * gravity)
    elif acc == "total":
        write("TotalAcceleration.csv", user + gravity)
    else:
        in_g = ios and not standardised
        write("AccelerometerUncalibrated.csv", sign * (user + gravity) / (G if in_g else 1.0))
    write("Gyroscope.csv", gyro)
    if magnetometer:
        write("Magnetometer.csv", field)
    if orientation:
        if not ios:
            yaw = heading  # top edge, clockwise
        elif standardised:
            yaw = heading + 90.0  # x axis, clockwise
        else:
            yaw = -(heading + 90.0)  # x axis, counter-clockwise
        yaw = np.radians((yaw + 180.0) % 360.0 - 180.0)
        zeros = np.zeros_like(t)
        order = {"yaw": yaw, "qx": zeros, "qz": zeros, "roll": zeros, "qw": zeros + 1, "qy": zeros,
                 "pitch": zeros}
        write("Orientation.csv", order, names=("yaw", "qx", "qz", "roll", "qw", "qy", "pitch"))
    if version >= 3:
        keys = ["version", "device name", "recording epoch time", "platform", "appVersion"]
        values = ["3", "Test phone", str(epoch_ns // 1_000_000), platform, "1.31.2"]
        if standardised is not None:
            keys.append("standardisation")
            values.append("true" if standardised else "false")
    else:
        keys = ["version", "device name", "recording time", "platform"]
        values = ["2", "iPhone", "2021-00-12", platform]
    (folder / "Metadata.csv").write_text(",".join(keys) + "\n" + ",".join(values), encoding="utf-8")
    return folder


def imported(export, tmp_path, capsys, *extra) -> tuple[dict, str, Path]:
    """``pdr import`` (exit 0), then ``pdr info`` and ``pdr track`` on what it wrote (exit 0 both):
    the summary, stderr of the import and the recording's path."""
    out = tmp_path / "imported.csv"
    assert main(["import", str(export), "--out", str(out), "--json", *extra]) == 0, capsys.readouterr().err
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert main(["info", str(out)]) == 0, capsys.readouterr().err
    capsys.readouterr()
    assert main(["track", str(out), "--json"]) == 0, capsys.readouterr().err
    capsys.readouterr()
    return summary, captured.err, out


def refused(export, tmp_path, capsys, *extra) -> str:
    """``pdr import`` exits 2 with one line, no traceback, nothing written; the line."""
    out = tmp_path / "never.csv"
    assert main(["import", str(export), "--out", str(out), *extra]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert captured.out == "" and len(lines) == 1 and lines[0].startswith("pdr: error: "), captured.err
    assert "Traceback" not in captured.err and not out.exists()
    return lines[0]


def circular_diff(a, b) -> np.ndarray:
    return (np.asarray(a) - np.asarray(b) + 180.0) % 360.0 - 180.0


def magnetometer_heading(recording) -> np.ndarray:
    acc = recording.acc
    gravity = np.column_stack([np.convolve(acc[:, i], np.ones(100) / 100, mode="same") for i in range(3)])
    return heading_from_magnetometer(recording.samples[["mx", "my", "mz"]].to_numpy(), gravity)


# ---------------------------------------------------------------- Sensor Logger, every variant


@pytest.mark.parametrize(("platform", "standardised", "version", "acc"), [
    ("android", None, 3, "split"), ("android", None, 3, "total"), ("android", None, 3, "uncalibrated"),
    ("ios", None, 3, "split"), ("ios", False, 3, "split"), ("ios", True, 3, "split"),
    ("ios", False, 3, "uncalibrated"), ("ios", True, 3, "uncalibrated"), ("ios", None, 2, "split"),
    ("android", None, 2, "split")])
def test_sensor_logger_variants_give_the_walk(tmp_path, capsys, platform, standardised, version, acc):
    export = sensor_logger(tmp_path / "export", platform, standardised, version, acc)
    summary, err, out = imported(export, tmp_path, capsys)
    rec = read_recording(out)
    assert summary["format"] == "sensor-logger"
    assert np.median(rec.samples["az"]) == pytest.approx(G, abs=0.05)  # up, in m/s², whatever the platform
    assert rec.duration == pytest.approx(DURATION - 0.01, abs=0.02)
    _, heading, *_ = walk()
    app = rec.samples["heading"].to_numpy()
    assert np.abs(circular_diff(app, heading[:len(app)])).max() < 1.0  # the app's frame mapped right
    assert np.median(np.abs(circular_diff(app, magnetometer_heading(rec)))) < 1.0
    assert abs(rec.meta["app_heading_minus_magnetometer_deg"]) < 1.0
    if acc == "uncalibrated" and platform == "ios" and not standardised:
        assert "read as g" in err and "×9.80665" in err  # the conversion is said
    else:
        assert "read as g" not in err


def test_ios_and_android_exports_of_one_walk_give_one_track(tmp_path, capsys):
    tracks = {}
    for platform in ("android", "ios"):
        export = sensor_logger(tmp_path / platform / "export", platform)
        _, _, out = imported(export, tmp_path / platform, capsys)
        for source in ("compass", "magnetometer"):
            assert main(["track", str(out), "--json", "--heading", source]) == 0
            tracks[platform, source] = np.array(json.loads(capsys.readouterr().out)["track"])
    for source in ("compass", "magnetometer"):
        a, b = tracks["android", source], tracks["ios", source]
        assert a.shape == b.shape and np.abs(a - b).max() < 0.05  # the same track, to centimetres
    end = tracks["ios", "compass"][-1]
    assert np.hypot(*(end[1:] - tracks["ios", "magnetometer"][-1][1:])) < 0.2


@pytest.mark.parametrize(("change", "message"), [
    ("yaw in degrees", None), ("mag in gauss", "read as gauss"), ("mag in mG", "read as mG"),
    ("gyro in deg/s", "read as deg/s"), ("acc in g", "read as g"), ("time in ms", "read as ms")])
def test_sensor_logger_units_are_converted_and_said(tmp_path, capsys, change, message):
    def mutate(name, header, columns):
        axes = [i for i, h in enumerate(header) if h in ("x", "y", "z")]
        if change == "yaw in degrees" and name == "Orientation.csv":
            for i, h in enumerate(header):
                if h in ("yaw", "pitch", "roll"):
                    columns[i] = np.degrees(columns[i])
        if change == "time in ms":
            columns[header.index("seconds_elapsed")] = columns[header.index("seconds_elapsed")] * 1000.0
        factor = {("mag in gauss", "Magnetometer.csv"): 0.01, ("mag in mG", "Magnetometer.csv"): 10.0,
                  ("gyro in deg/s", "Gyroscope.csv"): 180 / np.pi, ("acc in g", "Accelerometer.csv"): 1 / G,
                  ("acc in g", "Gravity.csv"): 1 / G}.get((change, name))
        for i in axes if factor else ():
            columns[i] = columns[i] * factor

    export = sensor_logger(tmp_path / "export", "ios", mutate=mutate)
    _, err, out = imported(export, tmp_path, capsys)
    rec = read_recording(out)
    assert np.median(rec.samples["az"]) == pytest.approx(G, abs=0.05)
    assert rec.duration == pytest.approx(DURATION - 0.01, abs=0.02)
    assert np.median(np.linalg.norm(rec.samples[["mx", "my", "mz"]], axis=1)) == pytest.approx(50.0, abs=0.5)
    assert np.abs(rec.samples["gz"]).max() < 2.0  # rad/s: the 90° turn in 1 s is 1.57 rad/s
    _, heading, *_ = walk()
    assert np.abs(circular_diff(rec.samples["heading"], heading[:len(rec.t)])).max() < 1.0
    assert (message or "read as degrees") in err


def test_one_bad_timestamp_is_refused_with_its_line(tmp_path, capsys):
    """One magnetometer time of 1e300 once mis-interpolated 1,459 of 1,672 rows, silently."""
    def mutate(name, header, columns):
        if name == "Magnetometer.csv":
            columns[header.index("seconds_elapsed")][500] = 1e300

    export = sensor_logger(tmp_path / "export", "android", mutate=mutate)
    line = refused(export, tmp_path, capsys)
    assert "Magnetometer.csv, line 502, column 'seconds_elapsed'" in line and "jumps" in line


def test_an_empty_seconds_elapsed_cell_is_one_line(tmp_path, capsys):
    export = sensor_logger(tmp_path / "export", "android")
    path = export / "Accelerometer.csv"
    lines = path.read_text(encoding="utf-8").splitlines()
    cells = lines[7].split(",")
    cells[1] = ""
    lines[7] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    line = refused(export, tmp_path, capsys)
    assert "Accelerometer.csv, line 8, column 'seconds_elapsed': empty or non-numeric time" in line


def test_seconds_elapsed_going_backwards_is_refused(tmp_path, capsys):
    def mutate(name, header, columns):
        if name == "Gyroscope.csv":
            columns[header.index("seconds_elapsed")][300] -= 1.0

    line = refused(sensor_logger(tmp_path / "export", "android", mutate=mutate), tmp_path, capsys)
    assert "Gyroscope.csv, line 302" in line and "backwards" in line


def test_ios_without_gravity_but_with_uncalibrated_acceleration(tmp_path, capsys):
    export = sensor_logger(tmp_path / "export", "ios", acc="split")
    (export / "Gravity.csv").unlink()
    _, heading, gravity, user, *_ = walk()
    t = np.arange(0.0, DURATION, 1.0 / RATE)
    _table(export / "AccelerometerUncalibrated.csv", ["time", "seconds_elapsed", "z", "y", "x"],
           [np.round(t * 1e9).astype(np.int64), t + 0.05, *(-(user + gravity)[:, i] / G for i in (2, 1, 0))])
    summary, err, out = imported(export, tmp_path, capsys)
    rec = read_recording(out)
    assert rec.meta["acceleration_from"] == "AccelerometerUncalibrated.csv" and "read as g" in err
    assert np.median(rec.samples["az"]) == pytest.approx(G, abs=0.05)


def test_sensor_logger_linear_only_is_named_not_multiplied(tmp_path, capsys):
    export = sensor_logger(tmp_path / "export", "android")
    (export / "Gravity.csv").unlink()
    line = refused(export, tmp_path, capsys)
    assert "gravity removed" in line and "9.80665" not in line


def test_a_lone_sensor_logger_table_or_a_folder_without_metadata(tmp_path, capsys):
    export = sensor_logger(tmp_path / "export", "android")
    line = refused(export / "Accelerometer.csv", tmp_path, capsys)
    assert "one table of a Sensor Logger export" in line and "Metadata.csv" in line and "phyphox" not in line
    (export / "Metadata.csv").unlink()
    line = refused(export, tmp_path, capsys)
    assert "Sensor Logger export without its Metadata.csv" in line
    assert detect_format(sensor_logger(tmp_path / "other", "ios")) == "sensor-logger"


def test_sensor_logger_zip_reads_as_its_folder(tmp_path, capsys):
    export = sensor_logger(tmp_path / "export", "ios", standardised=False)
    archive = tmp_path / "export.zip"
    with zipfile.ZipFile(archive, "w") as z:
        for f in sorted(export.iterdir()):
            z.write(f, f.name)
    assert np.array_equal(import_path(archive).samples.to_numpy(), import_path(export).samples.to_numpy())


def test_import_never_writes_inside_the_export(tmp_path, capsys):
    export = sensor_logger(tmp_path / "export", "android")
    before = (export / "Metadata.csv").read_bytes()
    assert main(["import", str(export), "--out", str(export / "Metadata.csv")]) == 2
    assert "inside" in capsys.readouterr().err and (export / "Metadata.csv").read_bytes() == before


# ---------------------------------------------------------------- phyphox


def _phyphox_rows(t, values, header, path, delimiter=","):
    lines = [delimiter.join(f'"{h}"' for h in header)]
    lines += [delimiter.join(f"{v:.9E}" for v in row) for row in np.column_stack([t, values])]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


@pytest.mark.parametrize(("layout", "name", "header"), [
    ("standard", "Accelerometer.csv", ["Time (s)", "X (m/s^2)", "Y (m/s^2)", "Z (m/s^2)"]),
    ("in ms", "Accelerometer.csv", ["Time (s)", "X (m/s^2)", "Y (m/s^2)", "Z (m/s^2)"]),
    ("raw", "Raw Data.csv", ["Time (s)", "Acceleration x (m/s^2)", "Acceleration y (m/s^2)",
                             "Acceleration z (m/s^2)"]),
    ("custom", "Acceleration.csv", ["time", "Acceleration x", "Acceleration y", "Acceleration z"]),
    ("renamed", "my walk.csv", ["Time (s)", "Acceleration x (m/s^2)", "Acceleration y (m/s^2)",
                                "Acceleration z (m/s^2)"]),
])
def test_phyphox_layouts_by_content(tmp_path, capsys, layout, name, header):
    t, _, gravity, user, gyro, field = walk()
    export = tmp_path / "phyphox"
    (export / "meta").mkdir(parents=True)
    stamps = t * 1000.0 if layout == "in ms" else t
    _phyphox_rows(stamps, user + gravity, header, export / name)
    _phyphox_rows(stamps, gyro, ["Time (s)", "Gyroscope x (rad/s)", "Gyroscope y (rad/s)",
                                 "Gyroscope z (rad/s)"], export / "Gyroscope.csv")
    (export / "meta" / "device.csv").write_text('"property","value"\n"deviceModel","Pixel"\n',
                                                encoding="utf-8")
    archive = tmp_path / "phyphox.zip"
    with zipfile.ZipFile(archive, "w") as z:
        for f in sorted(export.rglob("*")):
            if f.is_file():
                z.write(f, str(f.relative_to(export)))
    summary, err, out = imported(archive, tmp_path, capsys)
    assert summary["format"] == "phyphox" and {"gx", "gz"} <= set(summary["columns"])
    rec = read_recording(out)
    assert np.median(rec.samples["az"]) == pytest.approx(G, abs=0.05)
    assert rec.duration == pytest.approx(DURATION - 0.01, abs=0.02)
    assert ("read as ms" in err) == (layout == "in ms")


def test_phyphox_linear_acceleration_is_named_and_never_multiplied(tmp_path, capsys):
    t, _, _, user, *_ = walk()
    path = tmp_path / "Raw Data.csv"
    _phyphox_rows(t, user, ["Time (s)", "Linear Acceleration x (m/s^2)", "Linear Acceleration y (m/s^2)",
                            "Linear Acceleration z (m/s^2)"], path)
    line = refused(path, tmp_path, capsys)
    assert "gravity removed" in line and "Acceleration (with g)" in line and "9.80665" not in line
    unnamed = tmp_path / "Accelerometer.csv"  # gravity-free, though the name says otherwise
    _phyphox_rows(t, user, ["Time (s)", "X (m/s^2)", "Y (m/s^2)", "Z (m/s^2)"], unnamed)
    line = refused(unnamed, tmp_path, capsys)
    assert "gravity-free (linear) acceleration" in line and "9.80665" not in line


def test_excel_exports_are_refused_in_one_line(tmp_path, capsys):
    xlsx = tmp_path / "phyphox.xlsx"
    with zipfile.ZipFile(xlsx, "w") as z:
        z.writestr("[Content_Types].xml", "<Types/>")
        z.writestr("xl/workbook.xml", "<workbook/>")
    assert "Excel workbook" in refused(xlsx, tmp_path, capsys)
    xls = tmp_path / "phyphox.xls"
    xls.write_bytes(bytes.fromhex("d0cf11e0a1b11ae1") + bytes(504))
    assert "Excel workbook" in refused(xls, tmp_path, capsys)


# ---------------------------------------------------------------- generic CSVs


@pytest.mark.parametrize(("header", "time_factor", "acc_factor", "delimiter", "said"), [
    (["t", "ax", "ay", "az"], 1.0, 1.0, ",", None),  # refused: that is a recording already
    (["time", "acc_x", "acc_y", "acc_z"], 1.0, 1.0, ",", None),
    (["Timestamp", "AccX", "AccY", "AccZ"], 1000.0, 1.0, ";", "read as ms"),
    (["time", "x", "y", "z"], 1e9, 1 / G, ",", "read as g"),
    (["Time (s)", "accelX (g)", "accelY (g)", "accelZ (g)"], 1.0, 1 / G, ";", "from g to m/s² as stated"),
])
def test_generic_csv_by_its_headers(tmp_path, capsys, header, time_factor, acc_factor, delimiter, said):
    t, _, gravity, user, *_ = walk()
    acc = (user + gravity) * acc_factor
    path = tmp_path / "student.csv"
    rows = [delimiter.join(header)] + [delimiter.join(f"{v:.9g}" for v in row)
                                       for row in np.column_stack([t * time_factor + 5 * time_factor, acc])]
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    if header[0] == "t":
        assert "already a pdr recording" in refused(path, tmp_path, capsys)
        return
    summary, err, out = imported(path, tmp_path, capsys)
    assert summary["format"] == "generic-csv"
    rec = read_recording(out)
    assert np.median(rec.samples["az"]) == pytest.approx(G, abs=0.05)
    assert rec.duration == pytest.approx(DURATION - 0.01, abs=0.02)
    assert (said is None and err.count("read as") == 0) or (said in err)


def test_generic_csv_with_named_columns_and_units(tmp_path, capsys):
    t, _, gravity, user, gyro, field = walk()
    path = tmp_path / "logger.csv"
    rows = ["ms;A1;A2;A3;R1;R2;R3"] + [";".join(f"{v:.9g}".replace(".", ",") for v in row) for row in
                                       np.column_stack([t * 1000, (user + gravity) / G, np.degrees(gyro)])]
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    line = refused(path, tmp_path, capsys)
    assert "not an export pdr import knows" in line and "'ms;A1;A2;A3;R1;R2;R3'" in line
    assert "--columns" in line and "t,ax,ay,az" in line
    columns = "t=ms,ax=A1,ay=A2,az=A3,gx=R1,gy=R2,gz=R3"
    summary, err, out = imported(path, tmp_path, capsys, "--columns", columns,
                                 "--units", "t=ms,acc=g,gyr=deg/s")
    rec = read_recording(out)
    assert rec.samples["gz"].to_numpy() == pytest.approx(gyro[:, 2], abs=1e-6)
    assert np.median(rec.samples["az"]) == pytest.approx(G, abs=0.05) and "as stated" in err
    assert "no such column" in refused(path, tmp_path, capsys, "--columns", "t=ms,ax=A1,ay=A2,az=nope")
    assert "--units" in refused(path, tmp_path, capsys, "--columns", "t=ms,ax=A1,ay=A2,az=A3",
                                "--units", "acc=kg")


@pytest.mark.parametrize("content", [b"", b"\n\n", b"a,b,c\n1,2,3\n", b"\x00\x01binary", b"just words\n"])
def test_unknown_files_say_what_they_look_like(tmp_path, capsys, content):
    path = tmp_path / "mystery.dat"
    path.write_bytes(content)
    line = refused(path, tmp_path, capsys)
    assert "mystery.dat" in line and "not an export pdr import knows" in line and "t,ax,ay,az" in line


# ---------------------------------------------------------------- the real exports, in place


@pytest.mark.parametrize("which", sorted(REAL))
def test_real_sensor_logger_exports(which, tmp_path, capsys):
    path = APP_EXPORTS / REAL[which]
    if not path.exists():
        pytest.skip(f"{path} is not on this machine")
    summary, _, out = imported(path, tmp_path, capsys)
    rec = read_recording(out)
    assert rec.meta["placement"] and summary["format"] == "sensor-logger"
    assert np.median(rec.samples["az"]) > 0.6 * G  # held screen up: gravity up after the iOS negation
    if "mx" in rec.samples:
        first_steps = rec.t < 3.0
        app, mag = rec.samples["heading"].to_numpy(), magnetometer_heading(rec)
        difference = circular_diff(np.median(app[first_steps]), np.median(mag[first_steps]))
        assert abs(difference) < 20.0, difference  # the iPhone's was 87° before the iOS frame was read
        assert abs(rec.meta["app_heading_minus_magnetometer_deg"]) < 5.0
    assert main(["steps", str(out), "--method", "peak", "--json"]) == 0
    steps = json.loads(capsys.readouterr().out)["n_steps"]
    assert abs(steps - TRUE_STEPS[which]) <= 0.15 * TRUE_STEPS[which]


def test_real_iphone_and_android_turn_alike(tmp_path, capsys):
    """The same walk on two phones: the iPhone's app heading and the Android's turn by the same angle."""
    paths = {k: APP_EXPORTS / REAL[k] for k in ("android", "ios")}
    if not all(p.exists() for p in paths.values()):
        pytest.skip("the real exports are not on this machine")
    turns = {}
    for which, path in paths.items():
        rec = import_path(path)
        heading = rec.samples["heading"].to_numpy()
        before, after = (np.median(heading[(rec.t > a) & (rec.t < b)]) for a, b in ((2, 8), (13, 19)))
        turns[which] = circular_diff(after, before)
    assert turns["ios"] == pytest.approx(turns["android"], abs=15.0)
    assert -110 < turns["ios"] < -70  # a left turn of about 90°


def test_a_recording_of_linear_acceleration_is_named_not_multiplied(tmp_path, capsys):
    """Its median |a| of about 1.7 m/s² once read as "in g … multiply by 9.80665" (922 m for 741 m)."""
    t, _, _, user, *_ = walk()
    path = tmp_path / "linear.csv"
    rows = ["t,ax,ay,az"] + [",".join(f"{v:.6g}" for v in row) for row in np.column_stack([t, user])]
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    assert main(["info", str(path)]) == 2
    err = capsys.readouterr().err
    assert "gravity-free (linear) acceleration" in err and "9.80665" not in err and len(err.splitlines()) == 1


def test_a_phone_walk_says_its_step_lengths_are_uncalibrated(tmp_path, capsys):
    export = sensor_logger(tmp_path / "export", "android")
    _, _, out = imported(export, tmp_path, capsys)
    assert main(["track", str(out)]) == 0
    warnings = [line for line in capsys.readouterr().err.splitlines() if "pdr: warning" in line]
    # a phone's default since D-0.8 is one constant length: the caveat says so, and how to calibrate
    assert len(warnings) == 1 and "one 0.6 m a step, uncalibrated" in warnings[0], warnings
    assert "pdr calibrate steps" in warnings[0]
    assert main(["track", str(out), "--model", "zijlstra-hof"]) == 0  # the waist's model: said to be one
    assert "model of the trunk's bounce at the waist" in capsys.readouterr().err
    assert main(["track", str(out), "--K", "0.5"]) == 0  # calibrated: no caveat
    assert "uncalibrated" not in capsys.readouterr().err


@pytest.mark.parametrize(("make", "extra", "words"), [
    (lambda p: p.mkdir(), (), "a folder of 0 files"),
    (lambda p: zipfile.ZipFile(p, "w").close(), (), "a zip archive of 0 files"),
    (lambda p: p.write_text("time,ax,ay,az\n0,0,0,9.8\n0,0,0,9.8\n0,0,0,9.8\n"), (), "distinct times"),
    (lambda p: p.write_text("time,ax,ay,az\n0,0,0,9.8\n0.01,0,0,9.8\n"), ("--format", "sensor-logger"),
     "no Metadata.csv"),
    (lambda p: p.write_text("time,ax,ay,az\n0,0,0,9.8\n0.01,0,0,9.8\n"), ("--format", "phyphox"),
     "no accelerometer table"),
])
def test_odd_exports_are_one_line(tmp_path, capsys, make, extra, words):
    path = tmp_path / "odd"
    make(path)
    assert words in refused(path, tmp_path, capsys, *extra)
