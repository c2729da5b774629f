"""Each reader on a tiny hand-made fixture (tests/data/formats), with exact expected values."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from pdr.errors import FormatError
from pdr.formats import read_recording, write_pdr_csv
from pdr.samples import STANDARD_GRAVITY, Recording

DATA = Path(__file__).resolve().parents[1] / "data" / "formats"
MSFT = DATA / "msft" / "tiny_path.txt"
OXFORD = DATA / "oxford" / "Pixel_Test_Hard_FrontPocket_1"
MOBGAP = DATA / "mobgap" / "HA_999_TimeMeasure1_Test5_Trial1_lowerback_imu.csv"
TYREX = DATA / "tyrex" / "Test_Nexus5_Dist_BackPocket"
PDR = DATA / "pdr" / "walk.csv"


def _close(actual: object, expected: object) -> None:
    assert_allclose(np.asarray(actual), np.asarray(expected), rtol=0, atol=1e-9)


# --- msft-txt ---------------------------------------------------------------------------

def test_msft_values_and_time_base() -> None:
    rec = read_recording(MSFT, "msft-txt")
    assert rec.format == "msft-txt" and rec.source == str(MSFT)
    _close(rec.t, [1e9 + 0.01, 1e9 + 0.03, 1e9 + 0.05, 1e9 + 0.07, 1e9 + 0.09])
    _close(rec.acc[0], [0.1, 0.2, 9.8])
    _close(rec.acc[-1], [0.5, 0.6, 9.4])
    assert rec.gyro is not None and rec.mag is not None
    _close(rec.gyro[:, 2], [0.03, 0.04, 0.05, 0.06, 0.07])  # TYPE_GYROSCOPE, not the twin
    _close(rec.mag[1], [21.0, -5.5, -40.5])
    assert rec.sample_rate_hz == pytest.approx(50.0)


def test_msft_meta() -> None:
    meta = read_recording(MSFT).meta
    assert meta["startTime"] == "1000000000000" and meta["endTime"] == "1000000000100"
    assert meta["SiteName"] == "Test Mall" and meta["FloorName"] == "F1"
    assert meta["Brand"] == "TestBrand" and meta["Model"] == "T1"
    assert [info["name"] for info in meta["sensor_info"]] == ["Test Accelerometer",
                                                              "Test Gyroscope"]
    _close(meta["waypoints"], [[1e9, 10.0, 20.0], [1e9 + 0.06, 11.0, 20.5],
                               [1e9 + 0.1, 12.0, 21.5]])
    assert meta["placement"] == "hand" and meta["mounting"] == "android-flat"
    assert meta["name"] == "tiny_path"


@pytest.mark.parametrize("x", ["nan", "1.7e308", "-2e6"])
def test_msft_waypoints_out_of_any_map_are_dropped(tmp_path: Path, x: str) -> None:
    """A waypoint far beyond any floor (the server's bound on positions is 1e6 m) made the
    distances to it overflow: an infinite score, and a traceback from ``--json``."""
    path = tmp_path / "walk.txt"
    path.write_text(MSFT.read_text(encoding="utf-8").replace(
        "1000000000060\tTYPE_WAYPOINT\t11.0", f"1000000000060\tTYPE_WAYPOINT\t{x}"),
        encoding="utf-8")
    rec = read_recording(path)
    _close(rec.meta["waypoints"], [[1e9, 10.0, 20.0], [1e9 + 0.1, 12.0, 21.5]])
    assert any("Dropped 1 waypoint holding NaN, infinite or out-of-range" in note
               for note in rec.notes)


def test_msft_notes_say_what_was_used() -> None:
    notes = " ".join(read_recording(MSFT).notes)
    assert "unix_ms / 1000" in notes and "TYPE_GYROSCOPE" in notes
    assert "Skipped 4 lines" in notes  # WiFi, rotation vector, uncalibrated gyro, beacon


def test_msft_short_sensor_line_names_line(tmp_path: Path) -> None:
    text = MSFT.read_text(encoding="utf-8").replace(
        "1000000000030\tTYPE_ACCELEROMETER\t0.2\t0.3\t9.7\t3",
        "1000000000030\tTYPE_ACCELEROMETER\t0.2\t0.3")
    path = tmp_path / "bad.txt"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(FormatError, match=r"line 13: TYPE_ACCELEROMETER needs 3 or 4 values"):
        read_recording(path)


def test_msft_non_numeric_value_names_line_and_column(tmp_path: Path) -> None:
    text = MSFT.read_text(encoding="utf-8").replace("0.03\t0.04\t0.05", "0.03\tabc\t0.05")
    path = tmp_path / "bad.txt"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(FormatError, match=r"line 19, column 4: not a number: 'abc'"):
        read_recording(path, "msft-txt")


def test_msft_without_accelerometer(tmp_path: Path) -> None:
    path = tmp_path / "no_acc.txt"
    path.write_text("#\tstartTime:1\n1\tTYPE_WIFI\tx\ty\n", encoding="utf-8")
    with pytest.raises(FormatError, match="no TYPE_ACCELEROMETER lines"):
        read_recording(path)


def test_msft_accelerometer_only(tmp_path: Path) -> None:
    lines = [f"{1000 + 20 * i}\tTYPE_ACCELEROMETER\t0\t0\t9.8" for i in range(5)]
    path = tmp_path / "acc_only.txt"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    rec = read_recording(path)
    assert rec.sensors == ["accelerometer"] and rec.meta["waypoints"] == []
    _close(rec.t, [1.0, 1.02, 1.04, 1.06, 1.08])


# --- oxford-csv -------------------------------------------------------------------------

@pytest.mark.parametrize("path", [OXFORD, OXFORD / "accelerometer.csv"])
def test_oxford_folder_or_file(path: Path) -> None:
    rec = read_recording(path)
    assert rec.format == "oxford-csv" and rec.sensors == ["accelerometer"]
    _close(rec.t, [500.0, 500.005, 500.01, 500.015, 500.02, 500.025])
    _close(rec.acc[1], [1.5, 2.5, 9.0])
    assert rec.meta == {"name": "Pixel_Test_Hard_FrontPocket_1", "placement": "front-pocket",
                        "mounting": "unknown"}


@pytest.mark.parametrize(("name", "placement"), [("Nexus_A_Hard_InHand_1", "hand"),
                                                 ("Samsung_B_Hard_BackPocket_2", "back-pocket"),
                                                 ("Phone_C_Carpet_Belt_1", "unknown")])
def test_oxford_placement_from_folder(tmp_path: Path, name: str, placement: str) -> None:
    folder = tmp_path / name
    folder.mkdir()
    shutil.copy(OXFORD / "accelerometer.csv", folder)
    assert read_recording(folder, "oxford-csv").meta["placement"] == placement


def test_oxford_wrong_column_count(tmp_path: Path) -> None:
    folder = tmp_path / "Walk_FrontPocket"
    folder.mkdir()
    (folder / "accelerometer.csv").write_text("1,3,1,2,3\n2,3,1,2\n", encoding="utf-8")
    with pytest.raises(FormatError, match=r"line 2: expected 5 fields separated by commas, "
                                          r"found 4"):
        read_recording(folder, "oxford-csv")


def test_oxford_folder_without_file(tmp_path: Path) -> None:
    (tmp_path / "other.txt").write_text("x", encoding="utf-8")
    with pytest.raises(FormatError, match=r"holds no accelerometer\.csv"):
        read_recording(tmp_path, "oxford-csv")


# --- mobgap-csv -------------------------------------------------------------------------

def test_mobgap_units_converted() -> None:
    rec = read_recording(MOBGAP)
    assert rec.format == "mobgap-csv"
    _close(rec.t, [0.0, 0.01, 0.02, 0.03, 0.04])
    _close(rec.acc[1], np.array([0.5, 0.25, -0.125]) * STANDARD_GRAVITY)
    assert rec.gyro is not None and rec.mag is not None
    _close(rec.gyro[1], [math.pi / 2, 0.0, -math.pi / 4])
    _close(rec.gyro[3], [-math.pi / 2, math.pi / 4, 2 * math.pi])
    _close(rec.mag[2], [-11.0, -16.0, -18.5])
    assert rec.meta == {"name": "HA_999_TimeMeasure1_Test5_Trial1", "placement": "lower-back",
                        "mounting": "mobgap-lowerback", "mag_calibrated": False}
    assert any("bar_hPa" in note for note in rec.notes)


def test_mobgap_columns_by_name_and_optional_sensors(tmp_path: Path) -> None:
    path = tmp_path / "x_lowerback_imu.csv"
    rows = [f"{-0.5 * i:.1f},{i / 100:.2f},1.0,0,0" for i in range(4)]
    path.write_text("acc_y_g,t_s,acc_x_g,acc_z_g,extra\n" + "\n".join(rows) + "\n",
                    encoding="utf-8")
    rec = read_recording(path)
    assert rec.format == "mobgap-csv" and rec.gyro is None and rec.mag is None
    _close(rec.t, [0.0, 0.01, 0.02, 0.03])
    _close(rec.acc[1], [1.0 * STANDARD_GRAVITY, -0.5 * STANDARD_GRAVITY, 0.0])
    assert "mag_calibrated" not in rec.meta
    assert "Ignored the unknown columns extra." in rec.notes


@pytest.mark.parametrize(("header", "message"), [
    ("t_s,acc_x_g,acc_y_g", "lacks the columns acc_z_g"),
    ("t_s,acc_x_g,acc_y_g,acc_z_g,gyr_x_dps", "gyr_y_dps, gyr_z_dps missing"),
    ("t_s,acc_x_g,acc_x_g,acc_y_g,acc_z_g", "repeated column names: acc_x_g"),
])
def test_mobgap_bad_header(tmp_path: Path, header: str, message: str) -> None:
    path = tmp_path / "bad_lowerback_imu.csv"
    path.write_text(header + "\n0,1,0,0,0\n", encoding="utf-8")
    with pytest.raises(FormatError, match=f"line 1: .*{message}"):
        read_recording(path, "mobgap-csv")


# --- tyrex-dir --------------------------------------------------------------------------

def test_tyrex_folder() -> None:
    rec = read_recording(TYREX)
    assert rec.format == "tyrex-dir" and rec.source == str(TYREX)
    _close(rec.t, [1.0, 1.005, 1.01, 1.015, 1.02, 1.025])
    _close(rec.acc[2], [0.7, 6.2, 7.2])
    assert rec.gyro is not None and rec.mag is not None
    # gyroscope.txt: raw - bias, interpolated; the last sample is past its end (held).
    _close(rec.gyro, [[0.2, 0.3, 0.4], [0.25, 0.35, 0.45], [0.3, 0.4, 0.5],
                      [0.35, 0.45, 0.55], [0.4, 0.5, 0.6], [0.4, 0.5, 0.6]])
    # magnetometer-calibrated.txt is preferred over magnetometer.txt.
    _close(rec.mag[:, 0], [32.0, 32.5, 33.0, 33.5, 34.0, 34.0])
    assert rec.meta["time_alignment_s"] == -2.72
    assert rec.meta["Model"] == "Nexus 5" and rec.meta["StartTime"] == "1464878042"
    assert rec.meta["placement"] == "back-pocket" and rec.meta["mounting"] == "unknown"
    assert rec.meta["magnetic_disturbance"] is True
    assert any("1 sample outside its time span holds" in note for note in rec.notes)


def test_tyrex_file_in_folder_reads_the_folder() -> None:
    rec = read_recording(TYREX / "accelerometer.txt")
    assert rec.format == "tyrex-dir" and len(rec) == 6


def test_tyrex_raw_minus_bias_without_calibrated_files(tmp_path: Path) -> None:
    folder = tmp_path / "calib_mag_Nexus5_d1"
    shutil.copytree(TYREX, folder)
    (folder / "magnetometer-calibrated.txt").unlink()
    (folder / "timeAlignment.txt").unlink()
    rec = read_recording(folder)
    assert rec.mag is not None
    _close(rec.mag[0], [22.0, 28.0, -38.0])  # 72 - 50, -52 + 80, 402 - 440
    assert "time_alignment_s" not in rec.meta and rec.meta["placement"] == "unknown"
    assert "magnetic_disturbance" not in rec.meta


def test_tyrex_prefers_calibrated_gyroscope(tmp_path: Path) -> None:
    folder = tmp_path / "rec"
    shutil.copytree(TYREX, folder)
    (folder / "gyroscope-calibrated.txt").write_text("1.0 1 2 3\n1.03 1 2 3\n",
                                                     encoding="utf-8")
    rec = read_recording(folder)
    assert rec.gyro is not None
    _close(rec.gyro[0], [1.0, 2.0, 3.0])


def test_tyrex_without_gyro_and_mag(tmp_path: Path) -> None:
    folder = tmp_path / "rec"
    folder.mkdir()
    shutil.copy(TYREX / "accelerometer.txt", folder)
    rec = read_recording(folder)
    assert rec.sensors == ["accelerometer"]


def test_tyrex_bad_alignment(tmp_path: Path) -> None:
    folder = tmp_path / "rec"
    shutil.copytree(TYREX, folder)
    (folder / "timeAlignment.txt").write_text("soon\n", encoding="utf-8")
    with pytest.raises(FormatError, match=r"timeAlignment\.txt, line 1: expected one number"):
        read_recording(folder)


def test_tyrex_bad_gyro_line(tmp_path: Path) -> None:
    folder = tmp_path / "rec"
    shutil.copytree(TYREX, folder)
    (folder / "gyroscope.txt").write_text("1.0 0 0 0 0 0 0\n1.01 0 0 0\n", encoding="utf-8")
    with pytest.raises(FormatError, match=r"gyroscope.txt, line 2: expected 7 fields"):
        read_recording(folder)


# --- pdr-csv ----------------------------------------------------------------------------

def test_pdr_csv_values_and_meta() -> None:
    rec = read_recording(PDR)
    assert rec.format == "pdr-csv" and rec.sensors == ["accelerometer", "gyroscope",
                                                       "magnetometer"]
    _close(rec.t, [10.0, 10.02, 10.04, 10.06])
    _close(rec.acc[2], [0.3, 0.0, 9.79])
    assert rec.gyro is not None and rec.mag is not None
    _close(rec.gyro[3], [0.04, -0.01, 0.0])
    _close(rec.mag[0], [21.5, -3.2, -40.1])
    assert rec.meta == {"placement": "waist", "mounting": "flu", "subject": "007",
                        "height_m": 1.8, "name": "walk"}


def test_pdr_csv_minimal_defaults(tmp_path: Path) -> None:
    path = tmp_path / "min.csv"
    path.write_text("acc_z,acc_y,acc_x,t_s\n9.8,0,1,0\n9.8,0,2,0.01\n", encoding="utf-8")
    rec = read_recording(path)
    assert rec.gyro is None and rec.mag is None
    _close(rec.acc[:, 0], [1.0, 2.0])
    assert rec.meta == {"name": "min", "placement": "unknown", "mounting": "unknown"}


@pytest.mark.parametrize(("sep", "name"), [(";", "semicolons"), ("\t", "tabs")])
def test_pdr_csv_separated_by_semicolons_or_tabs_is_still_pdr_csv(
        tmp_path: Path, sep: str, name: str) -> None:
    """A spreadsheet's export: the header's separator is the file's. It was read as an
    iNEMO log, its gyro in rad/s taken as dps and its mounting dropped."""
    path = tmp_path / "semi.csv"
    path.write_text(PDR.read_text(encoding="utf-8").replace(",", sep), encoding="utf-8")
    rec, comma = read_recording(path), read_recording(PDR)
    assert rec.format == "pdr-csv" and rec.meta == {**comma.meta, "name": "semi"}
    assert rec.gyro is not None and comma.gyro is not None
    _close(rec.gyro, comma.gyro)
    _close(rec.acc, comma.acc)
    assert f"Separator: {name} (the header's), not commas." in rec.notes
    assert not any("Separator" in note for note in comma.notes)


@pytest.mark.parametrize(("header", "message"), [
    ("t_s,acc_x,acc_y,acc_z,speed", "unknown column names 'speed'"),
    ("t_s,acc_x,acc_y", "missing columns: acc_z"),
    ("t_s,acc_x,acc_y,acc_z,mag_x,mag_y", "missing columns: mag_z"),
    ("t_s,acc_x,acc_y,acc_z,t_s", "repeated column names: t_s"),
])
def test_pdr_csv_bad_header(tmp_path: Path, header: str, message: str) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(f"# placement: hand\n{header}\n0,0,0,9.8\n", encoding="utf-8")
    with pytest.raises(FormatError, match=f"line 2: {message}"):
        read_recording(path, "pdr-csv")


def test_pdr_csv_header_missing(tmp_path: Path) -> None:
    path = tmp_path / "comments.csv"
    path.write_text("# placement: hand\n", encoding="utf-8")
    with pytest.raises(FormatError, match="no header line"):
        read_recording(path, "pdr-csv")


def test_pdr_csv_round_trip(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    n = 50
    original = Recording(
        t=1e9 + np.arange(n) / 100 + rng.uniform(0, 1e-4, n), acc=rng.normal(0, 5, (n, 3)),
        gyro=rng.normal(0, 1, (n, 3)), mag=None, format="msft-txt",
        meta={"placement": "hand", "mounting": "android-flat", "name": "walk 1",
              "count": 3, "code": "007", "spaced ": 1, "waypoints": [[1e9, 1.5, -2.0]],
              "text": " padded ", "flag": True, "empty": "", "bad key": "skipped"})
    path = tmp_path / "out.csv"
    skipped = write_pdr_csv(original, path)
    assert skipped == ("spaced ", "bad key")
    back = read_recording(path)
    np.testing.assert_array_equal(back.t, original.t)
    np.testing.assert_array_equal(back.acc, original.acc)
    assert back.gyro is not None and original.gyro is not None
    np.testing.assert_array_equal(back.gyro, original.gyro)
    assert back.mag is None
    expected = {k: v for k, v in original.meta.items() if k not in skipped}
    assert back.meta == expected


@pytest.mark.parametrize("value", ['[[0, 1], [2]]', '[["a", 1, 2], [3, 4, 5]]', "5",
                                   '[[true, 1, 2]]', '{"t": 0}'])
def test_pdr_csv_waypoints_that_are_not_rows_of_three_numbers(tmp_path: Path,
                                                              value: str) -> None:
    """The analysis scores a track against the waypoints a recording declares; a
    ``# waypoints:`` line that is not ``[[t_s, x_m, y_m], ...]`` names its line."""
    path = tmp_path / "walk.csv"
    path.write_text(f"# placement: waist\n# waypoints: {value}\nt_s,acc_x,acc_y,acc_z\n"
                    "0,0,0,9.8\n0.02,0,0,9.8\n", encoding="utf-8")
    with pytest.raises(FormatError, match=r"line 2: waypoints must be"):
        read_recording(path)


def test_pdr_csv_waypoints_out_of_any_map_are_dropped(tmp_path: Path) -> None:
    path = tmp_path / "walk.csv"
    path.write_text("# waypoints: [[0.02, 1e400, 0], [0.04, 3, 4], [0.0, 1, 2], "
                    "[NaN, 0, 0], [0.01, 0, 1.7e308]]\nt_s,acc_x,acc_y,acc_z\n"
                    "0,0,0,9.8\n0.02,0,0,9.8\n", encoding="utf-8")
    rec = read_recording(path)
    assert rec.meta["waypoints"] == [[0.0, 1.0, 2.0], [0.04, 3.0, 4.0]]  # sorted by time
    assert any("Dropped 3 waypoints" in note for note in rec.notes)


def test_pdr_csv_write_error(tmp_path: Path) -> None:
    rec = read_recording(PDR)
    with pytest.raises(FormatError, match="cannot write"):
        write_pdr_csv(rec, tmp_path / "missing" / "out.csv")


def test_one_bad_counter_drops_its_row_not_the_rest_of_the_log(tmp_path):
    from pdr.formats import read_recording

    rows = ["Counter,AccX[mg],AccY[mg],AccZ[mg]"]
    rows += [f"{'nan' if i == 300 else i},{i % 7},0,1000" for i in range(1, 601)]
    log = tmp_path / "counted.txt"
    log.write_text("\n".join(rows) + "\n")
    recording = read_recording(log, "inemo-log")
    assert len(recording) == 599
    assert any("Dropped 1 of 600" in note for note in recording.notes)


def test_a_quoted_binary_cell_does_not_put_control_bytes_in_the_message(tmp_path):
    from pdr.errors import FormatError
    from pdr.formats import read_recording

    path = tmp_path / "walk.csv"  # a header the error quotes, with a NUL and an escape
    path.write_bytes(b"t_s,acc_x_g\x00\x1b[2J,acc_y_g,acc_z_g\n0.0,1,1,1\n")
    with pytest.raises(FormatError) as caught:
        read_recording(path, "mobgap-csv")
    assert "\\x00\\x1b[2J" in str(caught.value)
    assert not any(ord(c) < 32 and c not in "\t\n" for c in str(caught.value))


@pytest.mark.parametrize(("fmt", "header"), [
    ("pdr-csv", "t_s,acc_y,acc_z," + ",".join(["acc_x"] * 100_000)),
    ("mobgap-csv", "t_s,acc_x_g,acc_y_g," + ",".join(["acc_z_g"] * 100_000)),
    ("mobgap-csv", "t_s," + ",".join(f"c{i}" for i in range(100_000))),
])
def test_a_header_of_many_names_is_checked_at_once(tmp_path: Path, fmt: str,
                                                   header: str) -> None:
    """Repeated names were found with ``names.count`` for every name: a header of 100 000
    names took minutes (quadratic), as if the reader hung."""
    import time

    path = tmp_path / "walk.csv"
    path.write_text(header + "\n0,0,0,9.8\n", encoding="utf-8")
    started = time.perf_counter()
    with pytest.raises(FormatError, match="line 1: "):
        read_recording(path, fmt)
    assert time.perf_counter() - started < 5.0


@pytest.mark.parametrize(("fmt", "header"), [
    ("pdr-csv", "t_s,acc_x,acc_y,acc_z," + "x" * 1_000_000),
    ("pdr-csv", "t_s,acc_x,acc_y,acc_z," + ",".join(f"c{i}" for i in range(100_000))),
    ("pdr-csv", "t_s,acc_x,acc_y,acc_z," + ",".join(["x" * 100_000] * 2)),
    ("mobgap-csv", "t_s," + "x" * 1_000_000),
    ("mobgap-csv", "t_s," + ",".join(f"c{i}" for i in range(1000))),
    ("mobgap-csv", "t_s,acc_x_g,acc_y_g,acc_z_g," + ",".join(["x" * 100_000] * 2)),
    ("inemo-log", "Time[ms],AccX[mg],AccY[mg],AccZ[" + "q" * 1_000_000 + "]"),
])
def test_a_huge_header_gets_a_short_message(tmp_path: Path, fmt: str, header: str) -> None:
    """The header's names were quoted whole: a megabyte line gave a megabyte message."""
    path = tmp_path / "walk.csv"
    path.write_text(header + "\n0,0,0,9.8\n20,0,0,9.8\n", encoding="utf-8")
    with pytest.raises(FormatError, match=r"line 1[:,] ") as caught:
        read_recording(path, fmt)
    assert len(str(caught.value)) < 1000


def _counter_log(tmp_path, counters):
    from pdr.formats import read_recording

    rows = ["Counter,AccX[mg],AccY[mg],AccZ[mg]"]
    rows += [f"{c},{i % 7},0,1000" for i, c in enumerate(counters)]
    log = tmp_path / "counted.txt"
    log.write_text("\n".join(rows) + "\n")
    return read_recording(log, "inemo-log")


def test_a_counter_that_wraps_counts_the_frames_lost_across_the_wrap(tmp_path):
    counters = [*range(65530, 65536), *range(0, 200), *range(203, 400)]
    recording = _counter_log(tmp_path, counters)
    assert recording.meta["lost_frames"] == 3  # 200, 201, 202
    assert recording.t[-1] - recording.t[0] == pytest.approx((len(counters) + 2) / 50.0)


def test_a_counter_that_steps_back_is_a_reordered_frame_not_65534_lost_ones(tmp_path):
    counters = [*range(1, 300), 301, 300, *range(302, 600)]
    recording = _counter_log(tmp_path, counters)
    assert recording.meta["lost_frames"] == 0  # 301 came before 300: nothing was lost
    assert len(recording) == len(counters)
    assert recording.t[-1] == pytest.approx(599 / 50.0)  # not 1310 s later
    assert any("Sorted the samples by time" in note for note in recording.notes)


@pytest.mark.parametrize("timed", [True, False])
def test_a_counter_that_jumps_ahead_over_half_its_range_is_a_long_gap(tmp_path, timed):
    # 39,900 frames lost (13 min at 50 Hz, 100 s at 400 Hz): read as a step back by 25,636,
    # the log without a time column was refused ("time stamps go backwards") and the one
    # with it counted 25,436 lost frames
    from pdr.formats import read_recording

    counters = [*range(0, 100), *range(40000, 40100)]
    head = "Time[ms],Counter" if timed else "Counter"
    rows = [f"{head},AccX[mg],AccY[mg],AccZ[mg]"]
    rows += [f"{f'{c * 20},' if timed else ''}{c},{i % 7},0,1000" for i, c in enumerate(counters)]
    log = tmp_path / "gap.txt"
    log.write_text("\n".join(rows) + "\n")
    recording = read_recording(log, "inemo-log")
    assert recording.meta["lost_frames"] == 39900
    assert recording.t[-1] - recording.t[0] == pytest.approx(40099 / 50.0)


def test_tyrex_unusable_gyroscope_gives_way_then_is_left_out_not_the_walk(
        tmp_path: Path) -> None:
    folder = tmp_path / "rec"
    shutil.copytree(TYREX, folder)
    (folder / "gyroscope-calibrated.txt").write_text("1.0 1 2 3\n", encoding="utf-8")
    rec = read_recording(folder)
    # the calibrated file holds one row: the raw one (minus its bias) is read instead
    assert rec.gyro is not None
    _close(rec.gyro[0], [0.2, 0.3, 0.4])
    assert any(n.startswith("Gyroscope: gyroscope-calibrated.txt") and "left out (" in n
               and "only 1 sample" in n for n in rec.notes), rec.notes
    assert not any(n.startswith("No usable gyroscope") for n in rec.notes)
    (folder / "gyroscope.txt").write_text("", encoding="utf-8")  # and the raw one is empty
    rec = read_recording(folder)
    assert rec.gyro is None and rec.mag is not None and len(rec) == 6
    assert any(n.startswith("Gyroscope: gyroscope.txt") and "is empty; left out" in n
               for n in rec.notes), rec.notes
    assert "No usable gyroscope file: no gyroscope." in rec.notes
