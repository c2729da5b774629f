"""The formats package's interface: names, detection by content, and path errors."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from pdr.errors import FormatError, PdrError
from pdr.formats import FORMAT_NAMES, FormatSpec, detect_format, read_recording

DATA = Path(__file__).resolve().parents[1] / "data" / "formats"
FIXTURES = {
    "msft-txt": DATA / "msft" / "tiny_path.txt",
    "oxford-csv": DATA / "oxford" / "Pixel_Test_Hard_FrontPocket_1",
    "mobgap-csv": DATA / "mobgap" / "HA_999_TimeMeasure1_Test5_Trial1_lowerback_imu.csv",
    "tyrex-dir": DATA / "tyrex" / "Test_Nexus5_Dist_BackPocket",
    "pdr-csv": DATA / "pdr" / "walk.csv",
    "inemo-log": DATA.parent / "inemo" / "iNemo_02092014_061806.tsv",
    "phyphox": DATA / "phyphox" / "Walk_FrontPocket_2024-05-01",
    "sensor-logger": DATA / "sensorlogger" / "Corridor_BackPocket-2024-05-01_10-00-00",
}


def test_format_names() -> None:
    assert set(FORMAT_NAMES) == set(FIXTURES)
    assert len(FORMAT_NAMES) == len(set(FORMAT_NAMES))


def test_format_error_is_a_pdr_error() -> None:
    assert issubclass(FormatError, PdrError)


@pytest.mark.parametrize("name", sorted(FIXTURES))
def test_detect_each_format(name: str) -> None:
    assert detect_format(FIXTURES[name]) == name
    assert detect_format(str(FIXTURES[name])) == name


@pytest.mark.parametrize("name", sorted(FIXTURES))
def test_detection_ignores_the_file_name(tmp_path: Path, name: str) -> None:
    """Content decides: a renamed file (or folder) is still recognised."""
    source = FIXTURES[name]
    target = tmp_path / "renamed"
    if source.is_dir():
        shutil.copytree(source, target)
    else:
        shutil.copy(source, target)
    assert detect_format(target) == name
    assert read_recording(target).format == name


def test_oxford_file_detected() -> None:
    assert detect_format(FIXTURES["oxford-csv"] / "accelerometer.csv") == "oxford-csv"


def test_tyrex_member_file_detected() -> None:
    assert detect_format(FIXTURES["tyrex-dir"] / "gyroscope.txt") == "tyrex-dir"


@pytest.mark.parametrize(("name", "member"), [("phyphox", "Gyroscope.csv"),
                                              ("sensor-logger", "Gyroscope.csv"),
                                              ("sensor-logger", "TotalAcceleration.csv")])
def test_phone_logger_member_file_detected(name: str, member: str) -> None:
    """A file of an export folder (phyphox and Sensor Logger both write Gyroscope.csv)
    is told apart by its header, and reads as its folder."""
    assert detect_format(FIXTURES[name] / member) == name
    assert len(read_recording(FIXTURES[name] / member)) == 6


@pytest.mark.parametrize("name", sorted(FIXTURES))
def test_explicit_format_matches_auto(name: str) -> None:
    auto = read_recording(FIXTURES[name])
    explicit = read_recording(FIXTURES[name], format=name)
    assert auto.format == explicit.format == name
    assert len(auto) == len(explicit) >= 4


def test_unknown_format_lists_names() -> None:
    with pytest.raises(FormatError, match="unknown format 'csv'; valid names: auto, ") as info:
        read_recording(FIXTURES["pdr-csv"], format="csv")
    for name in FORMAT_NAMES:
        assert name in str(info.value)


def test_missing_path(tmp_path: Path) -> None:
    with pytest.raises(FormatError, match=r"nope\.csv: no such file or folder"):
        read_recording(tmp_path / "nope.csv")
    with pytest.raises(FormatError, match="no such file or folder"):
        detect_format(tmp_path / "nope.csv")


def test_empty_file(tmp_path: Path) -> None:
    path = tmp_path / "empty.csv"
    path.write_text("", encoding="utf-8")
    with pytest.raises(FormatError, match=r"empty\.csv: the file is empty"):
        read_recording(path)
    with pytest.raises(FormatError, match="the file is empty"):
        read_recording(path, "msft-txt")


def test_blank_file(tmp_path: Path) -> None:
    path = tmp_path / "blank.csv"
    path.write_text("\n  \n", encoding="utf-8")
    with pytest.raises(FormatError, match="cannot tell the format"):
        read_recording(path)
    with pytest.raises(FormatError, match="the file is empty"):
        read_recording(path, "pdr-csv")


def test_empty_folder(tmp_path: Path) -> None:
    with pytest.raises(FormatError, match="the folder is empty"):
        read_recording(tmp_path)


def test_folder_given_to_a_file_format() -> None:
    with pytest.raises(FormatError, match="is a folder, but this format reads a file"):
        read_recording(FIXTURES["tyrex-dir"], "pdr-csv")


def test_unreadable_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "locked.csv"
    path.write_text("t_s,acc_x,acc_y,acc_z\n", encoding="utf-8")

    def refuse(self: Path, *args: object, **kwargs: object) -> object:
        raise PermissionError(13, "Permission denied")

    with monkeypatch.context() as patch:
        patch.setattr(Path, "open", refuse)
        with pytest.raises(FormatError, match=r"locked.csv: cannot read \(Permission denied"):
            read_recording(path)
    with monkeypatch.context() as patch:
        patch.setattr(Path, "read_bytes", refuse)
        with pytest.raises(FormatError, match=r"cannot read the file \(Permission denied"):
            read_recording(path, "pdr-csv")


def test_unrecognised_content(tmp_path: Path) -> None:
    path = tmp_path / "notes.txt"
    path.write_text("shopping list\nmilk\n", encoding="utf-8")
    with pytest.raises(FormatError, match="cannot tell the format of this file") as info:
        detect_format(path)
    assert "name its format (--format on the command line, format in the API" in \
        str(info.value) and "\n" not in str(info.value)
    assert "(its first line: 'shopping list')" in str(info.value)


@pytest.mark.parametrize("encoding", ["utf-16-le", "utf-16-be", "utf-32-le", "utf-32-be"])
@pytest.mark.parametrize("fmt", ["auto", "pdr-csv", "inemo-log", "msft-txt", "mobgap-csv",
                                 "oxford-csv"])
def test_a_utf16_file_is_named_as_such(tmp_path: Path, fmt: str, encoding: str) -> None:
    """A log saved as 'Unicode' (UTF-16 with its byte-order mark) was 'cannot tell the
    format', 'no numeric rows' or 'unknown column names': never what was wrong."""
    path = tmp_path / "walk.csv"
    text = FIXTURES["pdr-csv"].read_text(encoding="utf-8")
    path.write_bytes(("\ufeff" + text).encode(encoding))
    with pytest.raises(FormatError, match=r"walk.csv: the file is UTF-(16|32) text"):
        read_recording(path, fmt)


def test_unrecognised_folder(tmp_path: Path) -> None:
    (tmp_path / "readme.md").write_text("hi", encoding="utf-8")
    with pytest.raises(FormatError, match="cannot tell the format of this folder"):
        read_recording(tmp_path)


def test_registry_entries_are_specs() -> None:
    import pdr.formats as formats

    specs = [formats._REGISTRY[name] for name in FORMAT_NAMES]
    assert all(isinstance(spec, FormatSpec) and spec.summary for spec in specs)


def test_a_folder_format_forced_on_a_file_says_it_read_the_folder_holding_it() -> None:
    walk = Path(__file__).resolve().parents[2] / "recordings" / "exp1-building-b.txt"
    with pytest.raises(FormatError, match=r"the folder holds no accelerometer\.txt "
                       r"\(exp1-building-b\.txt is a file; tyrex-dir reads the folder "
                       r"holding it\)"):
        read_recording(walk, "tyrex-dir")
