"""The phone-logger app exports: phyphox and Sensor Logger folders (tests/data/formats), their
variants and their mistakes, and a walk read back through them."""

from __future__ import annotations

import shutil
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from pdr import synthetic
from pdr.errors import FormatError
from pdr.formats import detect_format, read_recording
from pdr.formats.phyphox import write_phyphox
from pdr.formats.sensor_logger import write_sensor_logger
from pdr.pipeline.analyze import analyze
from pdr.samples import Recording
from pdr.settings import preset

DATA = Path(__file__).resolve().parents[1] / "data" / "formats"
PHYPHOX = DATA / "phyphox" / "Walk_FrontPocket_2024-05-01"
LOGGER = DATA / "sensorlogger" / "Corridor_BackPocket-2024-05-01_10-00-00"
#: What both fixtures hold (the same numbers, written each app's way).
ACC = [[0.1 + 0.01 * i, 0.2 + 0.01 * i, 9.8 + 0.01 * i] for i in range(6)]
GYRO_FIRST = [[0.01, 0.0, -0.1], [0.015, 0.0, -0.15]]  # held, then interpolated
MAG = [[10.0 + min(i, 4), 5.0, -40.0] for i in range(6)]  # the last held


def _close(actual: object, expected: object) -> None:
    assert_allclose(np.asarray(actual), np.asarray(expected), rtol=0, atol=1e-9)


def _assert_fixture(rec: Recording, fmt: str) -> None:
    """``rec`` holds what both fixtures hold, read as ``fmt``."""
    assert rec.format == fmt and len(rec) == 6
    _close(rec.t, [0.01 * i for i in range(6)])
    _close(rec.acc, ACC)
    assert rec.gyro is not None and rec.mag is not None
    _close(rec.gyro[:2], GYRO_FIRST)
    _close(rec.mag, MAG)


def _copy(source: Path, tmp_path: Path) -> Path:
    target = tmp_path / source.name
    shutil.copytree(source, target)
    return target


# --- phyphox ----------------------------------------------------------------------------

def test_phyphox_export_folder() -> None:
    rec = read_recording(PHYPHOX)
    _assert_fixture(rec, "phyphox")
    assert rec.meta["placement"] == "front-pocket" and rec.meta["mounting"] == "unknown"
    assert rec.meta["device"] == {"deviceModel": "Pixel 7", "deviceBrand": "google",
                                  "deviceRelease": "14"}
    assert any("Gyroscope.csv (rad/s), interpolated" in note for note in rec.notes)


def _rewrite(file: Path, sep: str, decimal_comma: bool) -> None:
    lines = file.read_text(encoding="utf-8").splitlines()
    out = []
    for line in lines:
        fields = line.split(",")
        if decimal_comma:
            fields = [field.replace(".", ",") for field in fields]
        out.append(sep.join(fields))
    file.write_text("\n".join(out) + "\n", encoding="utf-8")


@pytest.mark.parametrize(("sep", "decimal_comma"), [("\t", False), (";", True), (";", False)])
def test_phyphox_other_csv_dialects(tmp_path: Path, sep: str, decimal_comma: bool) -> None:
    """phyphox exports with tabs, or semicolons and decimal commas, read the same."""
    folder = _copy(PHYPHOX, tmp_path)
    for name in ("Accelerometer.csv", "Gyroscope.csv", "Magnetometer.csv"):
        _rewrite(folder / name, sep, decimal_comma)
    rec, reference = read_recording(folder), read_recording(PHYPHOX)
    _close(rec.acc, reference.acc)
    _close(rec.gyro, reference.gyro)
    _close(rec.mag, reference.mag)


def test_phyphox_single_sensor_raw_data(tmp_path: Path) -> None:
    """'Acceleration with g' exports one Raw Data.csv: read without gyro and compass."""
    folder = tmp_path / "Acceleration with g 2024-05-01"
    folder.mkdir()
    shutil.copy(PHYPHOX / "Accelerometer.csv", folder / "Raw Data.csv")
    rec = read_recording(folder)
    assert rec.format == "phyphox" and rec.gyro is None and rec.mag is None
    _close(rec.acc, ACC)
    assert read_recording(folder / "Raw Data.csv").format == "phyphox"


def test_phyphox_sensor_file_under_another_name(tmp_path: Path) -> None:
    folder = _copy(PHYPHOX, tmp_path)
    (folder / "Gyroscope.csv").rename(folder / "Rotation rate.csv")
    rec = read_recording(folder)
    _close(rec.gyro[:2], GYRO_FIRST)
    assert any("Rotation rate.csv" in note for note in rec.notes)


def test_phyphox_skips_another_apps_sensor_file(tmp_path: Path) -> None:
    """A Sensor Logger Gyroscope.csv beside a phyphox export is not phyphox's gyroscope
    (it was read as one and refused for having no 'Time (s)' column)."""
    folder = _copy(PHYPHOX, tmp_path)
    (folder / "Gyroscope.csv").rename(folder / "Rotation rate.csv")
    shutil.copy(LOGGER / "Gyroscope.csv", folder / "Gyroscope.csv")
    rec = read_recording(folder)
    assert rec.format == "phyphox"
    _close(rec.gyro[:2], GYRO_FIRST)
    assert any("Rotation rate.csv" in note for note in rec.notes)
    (folder / "Rotation rate.csv").unlink()
    rec = read_recording(folder)
    assert rec.gyro is None
    assert any("No file with phyphox's gyroscope columns" in note for note in rec.notes)


def test_phyphox_accelerometer_under_another_name_or_case(tmp_path: Path) -> None:
    """A custom experiment names its files after its views."""
    folder = _copy(PHYPHOX, tmp_path)
    (folder / "Accelerometer.csv").rename(folder / "Acceleration (with g).csv")
    rec = read_recording(folder)
    assert rec.format == "phyphox"
    _close(rec.acc, ACC)
    (folder / "Acceleration (with g).csv").rename(folder / "accelerometer.csv")
    assert read_recording(folder).format == "phyphox"


def test_phyphox_device_values_may_hold_the_separator(tmp_path: Path) -> None:
    folder = _copy(PHYPHOX, tmp_path)
    (folder / "meta" / "device.csv").write_text(
        '"property","value"\n"deviceModel","Pixel 7, Pro"\n', encoding="utf-8")
    assert read_recording(folder).meta["device"] == {"deviceModel": "Pixel 7, Pro"}


def test_phyphox_acceleration_without_gravity_is_refused(tmp_path: Path) -> None:
    folder = tmp_path / "Acceleration without g"
    folder.mkdir()
    (folder / "Raw Data.csv").write_text(
        '"Time (s)","Linear Acceleration x (m/s^2)","Linear Acceleration y (m/s^2)",'
        '"Linear Acceleration z (m/s^2)"\n0,0.1,0.2,0.3\n0.01,0.1,0.2,0.3\n', encoding="utf-8")
    with pytest.raises(FormatError, match=r"without gravity .*'Acceleration with g'"):
        read_recording(folder)


@pytest.mark.parametrize(("old", "new", "message"), [
    ("Gyroscope z (rad/s)", "Gyroscope z (deg/s)", r"gyroscope z is in 'deg/s'; expected rad/s"),
    ('"Gyroscope y (rad/s)",', "", "no gyroscope column for axis y"),
])
def test_phyphox_bad_columns(tmp_path: Path, old: str, new: str, message: str) -> None:
    folder = _copy(PHYPHOX, tmp_path)
    file = folder / "Gyroscope.csv"
    lines = file.read_text(encoding="utf-8").splitlines()
    header = lines[0].replace(old, new)
    if not new:  # a column less: drop its values too
        lines = [header] + [",".join(line.split(",")[:2] + line.split(",")[3:])
                            for line in lines[1:]]
    else:
        lines[0] = header
    file.write_text("\n".join(lines) + "\n", encoding="utf-8")
    with pytest.raises(FormatError, match=message):
        read_recording(folder)


def test_phyphox_accelerometer_header_without_rows(tmp_path: Path) -> None:
    """The accelerometer is the walk: without rows it is an error (an optional sensor's
    file without rows is left out, below)."""
    folder = _copy(PHYPHOX, tmp_path)
    header = (folder / "Accelerometer.csv").read_text(encoding="utf-8").splitlines()[0]
    (folder / "Accelerometer.csv").write_text(header + "\n", encoding="utf-8")
    with pytest.raises(FormatError, match=r"Accelerometer.csv.*a header line but no samples"):
        read_recording(folder)


def test_zipped_exports_read_as_their_folders(tmp_path: Path) -> None:
    """A browser uploads the app's zip; it reads as the folder it holds."""
    for source in (PHYPHOX, LOGGER):
        archive = tmp_path / f"{source.name}.zip"
        with zipfile.ZipFile(archive, "w") as zipped:
            for file in sorted(source.rglob("*")):
                if file.is_file():
                    zipped.write(file, file.relative_to(source).as_posix())
        rec = read_recording(archive)
        _close(rec.acc, ACC)


# --- Sensor Logger ----------------------------------------------------------------------

def test_sensor_logger_export_folder() -> None:
    """Columns by name: the files' z, y, x order comes out as x, y, z."""
    rec = read_recording(LOGGER)
    _assert_fixture(rec, "sensor-logger")
    assert rec.meta["platform"] == "android" and rec.meta["device"]["device name"] == "Pixel 7"
    assert rec.meta["placement"] == "back-pocket" and rec.meta["mag_calibrated"] is True


def _split_gravity(folder: Path, sign: float) -> None:
    """TotalAcceleration.csv replaced by Accelerometer.csv (gravity removed) and
    Gravity.csv, both times ``sign`` (-1: Core Motion's)."""
    total = (folder / "TotalAcceleration.csv").read_text(encoding="utf-8").splitlines()
    (folder / "TotalAcceleration.csv").unlink()
    user, gravity = [total[0]], [total[0]]
    for line in total[1:]:
        time, elapsed, z, y, x = line.split(",")
        user.append(f"{time},{elapsed},{sign * (float(z) - 9.8)!r},{sign * float(y)!r},"
                    f"{sign * float(x)!r}")
        gravity.append(f"{time},{elapsed},{sign * 9.8!r},0,0")
    (folder / "Accelerometer.csv").write_text("\n".join(user) + "\n", encoding="utf-8")
    (folder / "Gravity.csv").write_text("\n".join(gravity) + "\n", encoding="utf-8")


def test_sensor_logger_accelerometer_plus_gravity(tmp_path: Path) -> None:
    """Without TotalAcceleration.csv: Accelerometer.csv (gravity removed) plus Gravity.csv."""
    folder = _copy(LOGGER, tmp_path)
    _split_gravity(folder, sign=1.0)
    rec = read_recording(folder)
    _close(rec.acc, ACC)
    assert any("Accelerometer.csv (without gravity) plus Gravity.csv" in n for n in rec.notes)
    (folder / "Gravity.csv").unlink()
    with pytest.raises(FormatError, match=r"without gravity .*record Total Acceleration"):
        read_recording(folder)


def _as_iphone(folder: Path, metadata_extra: str = "") -> None:
    """The fixture as an iPhone writes it: Accelerometer.csv (without gravity) and
    Gravity.csv, both in Core Motion's sign, and metadata.csv saying iOS."""
    _split_gravity(folder, sign=-1.0)
    metadata = (folder / "Metadata.csv").read_text(encoding="utf-8").splitlines()
    (folder / "Metadata.csv").unlink()
    header, row = metadata
    (folder / "metadata.csv").write_text(
        header + metadata_extra.split("|")[0] + "\n" + row.replace(",android,", ",iOS,")
        + (metadata_extra.split("|")[1] if metadata_extra else "") + "\n", encoding="utf-8")


def test_sensor_logger_iphone_export_in_core_motion_sign(tmp_path: Path) -> None:
    folder = _copy(LOGGER, tmp_path)
    _as_iphone(folder)
    rec = read_recording(folder)
    _close(rec.acc, ACC)
    assert rec.meta["platform"] == "iOS"
    assert any("negated into Android's sign" in note for note in rec.notes)


def test_sensor_logger_iphone_export_in_lower_case_is_not_oxford(tmp_path: Path) -> None:
    """An iPhone export named in lower case holds ``accelerometer.csv``, the Oxford walk's
    file name; its header line says it is Sensor Logger's."""
    folder = _copy(LOGGER, tmp_path)
    _as_iphone(folder)
    for file in list(folder.iterdir()):
        file.rename(file.with_name(file.name.lower()))
    assert detect_format(folder) == "sensor-logger"
    rec = read_recording(folder)
    assert rec.format == "sensor-logger"
    _close(rec.acc, ACC)
    assert detect_format(DATA / "oxford" / "Pixel_Test_Hard_FrontPocket_1") == "oxford-csv"


def test_sensor_logger_standardised_iphone_export_is_kept(tmp_path: Path) -> None:
    """An export that says it was standardised is in Android's sign already."""
    folder = _copy(LOGGER, tmp_path)
    _as_iphone(folder, ",standardisation|,true")
    rec = read_recording(folder)
    _close(rec.acc, -np.asarray(ACC))
    assert any("'standardisation' on" in note for note in rec.notes)


def test_sensor_logger_time_from_unix_nanoseconds(tmp_path: Path) -> None:
    folder = _copy(LOGGER, tmp_path)
    for file in folder.glob("*.csv"):
        if file.name == "Metadata.csv":
            continue
        rows = [line.split(",") for line in file.read_text(encoding="utf-8").splitlines()]
        file.write_text("\n".join(",".join(r[:1] + r[2:]) for r in rows) + "\n",
                        encoding="utf-8")
    rec = read_recording(folder, "sensor-logger")
    # Unix seconds in a float64 resolve a quarter of a microsecond
    assert_allclose(rec.t - rec.t[0], [0.01 * i for i in range(6)], rtol=0, atol=1e-6)
    assert abs(rec.t[0] - 1714557600.0) < 1e-6
    assert_allclose(rec.gyro[:2], GYRO_FIRST, rtol=0, atol=1e-5)


def test_sensor_logger_missing_axis(tmp_path: Path) -> None:
    folder = _copy(LOGGER, tmp_path)
    file = folder / "Gyroscope.csv"
    file.write_text(file.read_text(encoding="utf-8").replace("z,y,x", "z,y,w"),
                    encoding="utf-8")
    with pytest.raises(FormatError, match=r"Gyroscope.csv: no x column"):
        read_recording(folder)


# --- both apps ----------------------------------------------------------------------------

@pytest.mark.parametrize("source", [PHYPHOX, LOGGER])
def test_a_separator_ending_every_line_is_no_column(tmp_path: Path, source: Path) -> None:
    """``x,y,z,``: a trailing comma on the header and the rows is not an empty column."""
    folder = _copy(source, tmp_path)
    for file in folder.glob("*.csv"):
        if file.name == "Metadata.csv":
            continue
        lines = file.read_text(encoding="utf-8").splitlines()
        file.write_text("".join(line + ",\r\n" for line in lines), encoding="utf-8")
    rec, reference = read_recording(folder), read_recording(source)
    _close(rec.t, reference.t)
    _close(rec.acc, reference.acc)
    _close(rec.gyro, reference.gyro)
    _close(rec.mag, reference.mag)


def test_a_folder_with_both_apps_exports_is_refused_unless_a_format_is_named(
        tmp_path: Path) -> None:
    folder = _copy(PHYPHOX, tmp_path)
    for file in LOGGER.iterdir():  # Sensor Logger's files beside phyphox's
        if not (folder / file.name).exists():
            shutil.copy(file, folder / file.name)
    with pytest.raises(FormatError, match=r"more than one format \(phyphox, sensor-logger\)"):
        read_recording(folder)
    assert read_recording(folder, "phyphox").format == "phyphox"


@pytest.mark.parametrize(("source", "file", "kept"), [
    (PHYPHOX, "Gyroscope.csv", 1), (PHYPHOX, "Magnetometer.csv", 0),
    (LOGGER, "Gyroscope.csv", 1), (LOGGER, "Magnetometer.csv", 0)])
def test_an_optional_sensor_file_without_two_usable_rows_is_left_out(
        tmp_path: Path, source: Path, file: str, kept: int) -> None:
    """A gyroscope or magnetometer file holding a header and ``kept`` rows loses that
    sensor, with a note; the accelerometer's walk is still read."""
    folder = _copy(source, tmp_path)
    lines = (folder / file).read_text(encoding="utf-8").splitlines()
    (folder / file).write_text("\n".join(lines[:1 + kept]) + "\n", encoding="utf-8")
    rec, reference = read_recording(folder), read_recording(source)
    sensor = "gyroscope" if file.startswith("Gyro") else "magnetometer"
    assert sensor not in rec.sensors and "accelerometer" in rec.sensors
    _close(rec.acc, reference.acc)
    assert any(n.startswith(f"{sensor.capitalize()}: {file}") and "left out (" in n
               for n in rec.notes), rec.notes
    assert f"No usable {sensor} file: no {sensor}." in rec.notes


def test_sensor_logger_optional_file_empty_or_mostly_bad_is_left_out(tmp_path: Path) -> None:
    folder = _copy(LOGGER, tmp_path)
    (folder / "Gyroscope.csv").write_text("", encoding="utf-8")  # 0 bytes
    lines = (folder / "Magnetometer.csv").read_text(encoding="utf-8").splitlines()
    header, rows = lines[0], lines[1:]
    bad = [",".join(["nan"] * len(rows[0].split(",")))] * 3  # 3 of 5 rows bad
    (folder / "Magnetometer.csv").write_text("\n".join([header, *rows[:2], *bad]) + "\n",
                                             encoding="utf-8")
    rec = read_recording(folder)
    assert rec.sensors == ["accelerometer"]
    assert any(n.startswith("Gyroscope: Gyroscope.csv") and "is empty; left out" in n
               for n in rec.notes), rec.notes
    assert any(n.startswith("Magnetometer: Magnetometer.csv") and "more than half" in n
               for n in rec.notes), rec.notes


# --- a walk through both apps' files ----------------------------------------------------

@pytest.mark.parametrize("write", [write_phyphox, write_sensor_logger])
def test_a_walk_read_back_gives_the_same_steps(
        tmp_path: Path, write: Callable[[Recording, Path], None]) -> None:
    walk = synthetic.walk(duration_s=30.0, rate_hz=100.0, turn_rate_dps=3.0, noise=0.05)
    write(walk.recording, tmp_path / "walk")
    settings = preset("default")
    expected = analyze(walk.recording, settings)
    read_back = read_recording(tmp_path / "walk")
    assert read_back.gyro is not None and read_back.mag is not None
    result = analyze(read_back, settings)
    assert len(result.steps) == len(expected.steps) > 40
    _close([s.t for s in result.steps], [s.t for s in expected.steps])
    _close([s.heading_deg for s in result.steps], [s.heading_deg for s in expected.steps])
