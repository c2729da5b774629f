"""Ground-truth readers on tiny files written in tmp_path, well-formed and malformed."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pdr.errors import FormatError, PdrError
from pdr.evaluate.groundtruth import (
    mobgap_bouts,
    mobgap_imu_for,
    msft_waypoints,
    oxford_stats,
    oxford_steps,
    tyrex_optical,
)

# --- Oxford ----------------------------------------------------------------------------------

PADS = """\
0,1,1
100000000,0,1
200000000,1,1
300000000,1,0
400000000,1,1
500000000,0,0
600000000,1,1
"""


def _walk(tmp_path: Path, text: str) -> Path:
    folder = tmp_path / "Pixel_Jamie_Hard_InHand_1"
    folder.mkdir()
    (folder / "stepcounter.csv").write_text(text)
    return folder


def test_oxford_edges_of_both_pads(tmp_path: Path) -> None:
    steps = oxford_steps(_walk(tmp_path, PADS))
    # pads already down in the first row are no step; the last row has two edges at once
    assert steps.count == 4
    assert np.array_equal(steps.times_s, [0.2, 0.4, 0.6, 0.6])


def test_oxford_accepts_the_file_itself(tmp_path: Path) -> None:
    assert oxford_steps(_walk(tmp_path, PADS) / "stepcounter.csv").count == 4


def test_oxford_no_step(tmp_path: Path) -> None:
    steps = oxford_steps(_walk(tmp_path, "5,1,1\n6,1,1\n"))
    assert steps.count == 0 and steps.times_s.shape == (0,)


def test_oxford_arrays_are_read_only(tmp_path: Path) -> None:
    with pytest.raises(ValueError):
        oxford_steps(_walk(tmp_path, PADS)).times_s[0] = 1.0


@pytest.mark.parametrize(("text", "line", "column"), [
    ("0,1,1\n1,0\n", 2, None),  # two fields
    ("0,1,1\nx,0,1\n", 2, 1),  # time stamp not an integer
    ("0,1,1\n1,2,1\n", 2, 2),  # pad not 0/1
    ("0,1,1\n1,1,0.5\n", 2, 3),
    ("5,1,1\n4,0,1\n", 2, None),  # backwards
])
def test_oxford_malformed(tmp_path: Path, text: str, line: int, column: int | None) -> None:
    with pytest.raises(FormatError) as info:
        oxford_steps(_walk(tmp_path, text))
    assert (info.value.line, info.value.column) == (line, column)


def test_oxford_missing_and_empty(tmp_path: Path) -> None:
    with pytest.raises(FormatError, match="no such file"):
        oxford_steps(tmp_path / "absent")
    with pytest.raises(FormatError, match="empty"):
        oxford_steps(_walk(tmp_path, "\n"))


def test_oxford_stats(tmp_path: Path) -> None:
    stats = tmp_path / "stats.csv"
    stats.write_text("#dir, user, steps \nA_1, Jamie, 305\nB_2, Carmelo, 12\n")
    assert oxford_stats(stats) == {"A_1": 305, "B_2": 12}
    stats.write_text("A_1, Jamie, many\n")
    with pytest.raises(FormatError) as info:
        oxford_stats(stats)
    assert (info.value.line, info.value.column) == (1, 3)


# --- Mobilise-D ----------------------------------------------------------------------------

REFERENCE = """{
 "fs_hz": 100,
 "INDIP": [
  {"start_s": 1.0, "end_s": 3.0, "length_m": [2.5], "n_strides": 2,
   "initial_contacts_s": [1.0, 1.5, NaN, 3.0], "ic_side": ["Left", "Right", "Left", "Right"],
   "step_length_m": [], "turn_angle_deg": []}
 ],
 "Stereophoto": [
  {"start_s": 1.1, "end_s": 2.0, "length_m": [], "initial_contacts_s": [1.1, 2.0],
   "step_length_m": [0.6], "turn_angle_deg": [90.5]},
  {"start_s": 5.0, "end_s": 6.0, "length_m": [1.0], "initial_contacts_s": [5.0, 6.0],
   "step_length_m": [NaN], "turn_angle_deg": []}
 ]
}"""


def _reference(tmp_path: Path, text: str = REFERENCE) -> Path:
    path = tmp_path / "HA_001_Test5_Trial1_reference.json"
    path.write_text(text)
    return path


def test_mobgap_indip(tmp_path: Path) -> None:
    (bout,) = mobgap_bouts(_reference(tmp_path))
    assert (bout.start_s, bout.end_s, bout.length_m) == (1.0, 3.0, 2.5)
    assert np.array_equal(bout.initial_contacts_s, [1.0, 1.5, math.nan, 3.0], equal_nan=True)
    assert np.array_equal(bout.known_contacts_s, [1.0, 1.5, 3.0])
    assert bout.step_lengths_m.shape == (0,) and bout.turn_angles_deg.shape == (0,)


def test_mobgap_stereophoto(tmp_path: Path) -> None:
    first, second = mobgap_bouts(_reference(tmp_path), "Stereophoto")
    assert math.isnan(first.length_m)  # "length_m": []
    assert np.array_equal(first.step_lengths_m, [0.6])
    assert np.array_equal(first.turn_angles_deg, [90.5])
    assert (second.start_s, second.length_m) == (5.0, 1.0)
    assert np.isnan(second.step_lengths_m).all()


def test_mobgap_no_bouts(tmp_path: Path) -> None:
    assert mobgap_bouts(_reference(tmp_path, '{"INDIP": [], "Stereophoto": []}')) == []


def test_mobgap_unknown_system(tmp_path: Path) -> None:
    with pytest.raises(PdrError, match="INDIP") as info:
        mobgap_bouts(_reference(tmp_path), "Vicon")
    assert not isinstance(info.value, FormatError)


@pytest.mark.parametrize(("text", "message"), [
    ('{"INDIP": [', "not valid JSON"),
    ('{"Stereophoto": []}', "no 'INDIP'"),
    ('{"INDIP": {}}', "list of bouts"),
    ('{"INDIP": [3]}', "not an object"),
    ('{"INDIP": [{"start_s": "1", "end_s": 2}]}', "start_s must be a number"),
    ('{"INDIP": [{"start_s": NaN, "end_s": 2}]}', "start_s must be a number"),
    ('{"INDIP": [{"start_s": 3, "end_s": 2}]}', "before it starts"),
    ('{"INDIP": [{"start_s": 1, "end_s": 2, "length_m": [1, 2]}]}', "expected 1"),
    ('{"INDIP": [{"start_s": 1, "end_s": 2, "initial_contacts_s": [true]}]}', "must be a"),
])
def test_mobgap_malformed(tmp_path: Path, text: str, message: str) -> None:
    with pytest.raises(FormatError, match=message):
        mobgap_bouts(_reference(tmp_path, text))


def test_mobgap_bad_json_names_the_line(tmp_path: Path) -> None:
    with pytest.raises(FormatError) as info:
        mobgap_bouts(_reference(tmp_path, '{\n "INDIP": [,]\n}'))
    assert info.value.line == 2


def test_mobgap_imu_for() -> None:
    assert mobgap_imu_for(Path("/d/HA_001_Test5_Trial1_reference.json")) == Path(
        "/d/HA_001_Test5_Trial1_lowerback_imu.csv")
    with pytest.raises(PdrError, match=r"reference\.json"):
        mobgap_imu_for(Path("/d/HA_001_imu.csv"))


# --- MSFT ------------------------------------------------------------------------------------

PATH_FILE = (
    "#\tstartTime:1574560118902\n"
    "1574560118911\tTYPE_ACCELEROMETER\t0.1\t9.8\t0.2\t3\n"
    "1574560125300\tTYPE_WAYPOINT\t179.9052\t54.11242\n"
    "1574560118911\tTYPE_WAYPOINT\t174.9853\t55.232815\n"
    "1574560118920\tTYPE_WIFI\tssid\tbssid\t-50\n"
    "#\tendTime:1574560198461\n"
)


def test_msft_waypoints_sorted_in_seconds(tmp_path: Path) -> None:
    path = tmp_path / "walk.txt"
    path.write_text(PATH_FILE)
    assert np.array_equal(msft_waypoints(path), [[1574560118.911, 174.9853, 55.232815],
                                                 [1574560125.3, 179.9052, 54.11242]])


def test_msft_without_waypoints(tmp_path: Path) -> None:
    path = tmp_path / "walk.txt"
    path.write_text("1574560118911\tTYPE_ACCELEROMETER\t0.1\t9.8\t0.2\n")
    assert msft_waypoints(path).shape == (0, 3)


@pytest.mark.parametrize(("line", "column"), [
    ("1574560125300\tTYPE_WAYPOINT\t179.9\n", None),
    ("1574560125300\tTYPE_WAYPOINT\t179.9\teast\n", 4),
    ("1574560125300\tTYPE_WAYPOINT\tnan\t1.0\n", 3),
])
def test_msft_malformed_waypoint(tmp_path: Path, line: str, column: int | None) -> None:
    path = tmp_path / "walk.txt"
    path.write_text("#\tstartTime:1\n" + line)
    with pytest.raises(FormatError) as info:
        msft_waypoints(path)
    assert (info.value.line, info.value.column) == (2, column)


# --- Tyrex -----------------------------------------------------------------------------------

HEADER = ("t_s,x_m,y_m,z_m,rot0,rot1,rot2,rot3,rot4,rot5,rot6,rot7,rot8,"
          "roll_deg,pitch_deg,yaw_deg")
ROTATIONS = Rotation.from_euler("XYZ", [[10, 20, 30], [-40, 5, 170], [0, 0, -90], [1, 2, 3]],
                                degrees=True).as_matrix()


def _row(t: float, position: tuple[float, float, float], matrix: np.ndarray) -> str:
    elements = matrix.T.ravel()  # Qualisys order: column by column
    return ",".join(f"{v:.9f}" for v in (t, *position, *elements, 0.0, 0.0, 0.0))


def _tyrex(tmp_path: Path, rows: list[str], alignment: str = "  -3.0000000e+00\n") -> Path:
    folder = tmp_path / "Jakob_Nexus5_Dist_BackPocket"
    folder.mkdir()
    (folder / "mocap.csv").write_text("\n".join([HEADER, *rows]) + "\n")
    (folder / "timeAlignment.txt").write_text(alignment)
    return folder


def _good_rows() -> list[str]:
    return [_row(i / 60, (i * 0.1, 1.0, 0.9), ROTATIONS[i]) for i in range(4)]


def test_tyrex_rotation_is_read_column_by_column(tmp_path: Path) -> None:
    track = tyrex_optical(_tyrex(tmp_path, _good_rows()))
    assert np.allclose(track.rotation, ROTATIONS, atol=1e-8)
    assert np.allclose(track.position_m[:, 0], [0.0, 0.1, 0.2, 0.3])
    assert track.dropped_rows == 0


def test_tyrex_time_alignment_moves_mocap_to_the_phone_clock(tmp_path: Path) -> None:
    track = tyrex_optical(_tyrex(tmp_path, _good_rows()))
    # phone + (−3) = mocap, so phone = mocap + 3
    assert np.allclose(track.t_phone_s, 3.0 + np.arange(4) / 60, atol=1e-9)


def test_tyrex_dropouts_are_dropped(tmp_path: Path) -> None:
    rows = _good_rows()
    rows.insert(1, "0.008," + ",".join(["nan"] * 15))
    rows.insert(3, "0.025,,,," + ",".join(["0"] * 12))  # empty position fields
    track = tyrex_optical(_tyrex(tmp_path, rows))
    assert track.dropped_rows == 2
    assert track.t_phone_s.size == 4 and np.isfinite(track.position_m).all()


@pytest.mark.parametrize(("bad", "message", "line"), [
    ("0.5," + ",".join(["1"] * 15), "not a rotation matrix", 6),
    ("0.05,0,0,0,1,0,0,0,1,0,0,0,1,0,0,0", "do not increase", 6),
    ("0.5,0,0,0,1,0,0,0,1,0,0,0,1,0,0", "expected 16 fields", 6),
    ("0.5,zero,0,0,1,0,0,0,1,0,0,0,1,0,0,0", "not a number", 6),
])
def test_tyrex_malformed_rows(tmp_path: Path, bad: str, message: str, line: int) -> None:
    with pytest.raises(FormatError, match=message) as info:
        tyrex_optical(_tyrex(tmp_path, [*_good_rows(), bad]))
    assert info.value.line == line


def test_tyrex_header_and_alignment(tmp_path: Path) -> None:
    folder = _tyrex(tmp_path, _good_rows(), alignment="-3 4\n")
    with pytest.raises(FormatError, match="one number"):
        tyrex_optical(folder)
    (folder / "timeAlignment.txt").unlink()
    with pytest.raises(FormatError, match="no such file"):
        tyrex_optical(folder)
    (folder / "timeAlignment.txt").write_text("0\n")
    (folder / "mocap.csv").write_text(HEADER.replace("rot4", "r4") + "\n")
    with pytest.raises(FormatError, match="lacks rot4"):
        tyrex_optical(folder)


def test_tyrex_only_dropouts(tmp_path: Path) -> None:
    with pytest.raises(FormatError, match="no complete"):
        tyrex_optical(_tyrex(tmp_path, ["0.0," + ",".join(["nan"] * 15)]))
