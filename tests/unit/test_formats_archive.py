"""A recording folder (or log) sent zipped reads as the folder (or log) it was."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

from pdr.errors import FormatError
from pdr.formats import archive, detect_format, read_recording

DATA = Path(__file__).resolve().parents[1] / "data" / "formats"
TYREX = DATA / "tyrex" / "Test_Nexus5_Dist_BackPocket"
MSFT = DATA / "msft" / "tiny_path.txt"


def zipped(target: Path, members: dict[str, Path | bytes]) -> Path:
    """A zip archive at ``target`` holding ``members`` (name in the archive: file or bytes)."""
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as out:
        for name, content in members.items():
            if isinstance(content, Path):
                out.write(content, name)
            else:
                out.writestr(name, content)
    return target


def folder_members(folder: Path, prefix: str = "") -> dict[str, Path | bytes]:
    return {f"{prefix}{p.name}": p for p in sorted(folder.iterdir())}


def assert_same_samples(a: object, b: object) -> None:
    for channel in ("t", "acc", "gyro", "mag"):
        np.testing.assert_array_equal(getattr(a, channel), getattr(b, channel))


def test_a_zipped_folder_reads_as_the_folder(tmp_path: Path) -> None:
    path = zipped(tmp_path / "upload.zip", folder_members(TYREX, f"{TYREX.name}/"))
    rec, plain = read_recording(path), read_recording(TYREX)
    assert rec.format == "tyrex-dir" and rec.source == str(path)
    assert_same_samples(rec, plain)
    assert rec.meta == plain.meta  # the placement comes from the zipped folder's name
    assert rec.notes[0] == "Unpacked from the zip archive upload.zip."
    assert rec.notes[1:] == plain.notes
    assert detect_format(path) == "tyrex-dir"


def test_a_zip_of_the_files_alone_is_the_folder_named_after_it(tmp_path: Path) -> None:
    litter: dict[str, Path | bytes] = {"__MACOSX/._accelerometer.txt": b"\x00\x05junk",
                                       ".DS_Store": b"\x00\x00\x00\x01Bud1"}
    path = zipped(tmp_path / f"{TYREX.name}.zip", {**folder_members(TYREX), **litter})
    rec = read_recording(path)
    assert rec.format == "tyrex-dir" and rec.meta["placement"] == "back-pocket"
    assert_same_samples(rec, read_recording(TYREX))


def test_a_zipped_log_file_reads_as_the_file(tmp_path: Path) -> None:
    path = zipped(tmp_path / "walk.zip", {MSFT.name: MSFT})
    rec, plain = read_recording(path), read_recording(MSFT)
    assert rec.format == "msft-txt"
    assert_same_samples(rec, plain)
    assert rec.meta["waypoints"] == plain.meta["waypoints"]


@pytest.mark.parametrize("member", ["../outside.txt", "/etc/outside.txt", "C:/outside.txt",
                                    "walk/../../outside.txt"])
def test_a_member_outside_the_folder_is_refused(tmp_path: Path, member: str) -> None:
    path = zipped(tmp_path / "bad.zip", {**folder_members(TYREX), member: b"1,2,3\n"})
    with pytest.raises(FormatError, match="outside its folder"):
        read_recording(path)
    assert not (tmp_path / "outside.txt").exists()


def test_an_archive_that_unpacks_too_big_is_refused(tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    # the sizes the archive declares are not trusted: the bytes are counted as written
    monkeypatch.setattr(archive, "MAX_UNPACKED_BYTES", 4096)
    path = zipped(tmp_path / "bomb.zip", {"accelerometer.txt": b"0" * 100_000})
    with pytest.raises(FormatError, match="unpacks to more than"):
        read_recording(path)


def test_too_many_files_or_none_are_refused(tmp_path: Path,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(archive, "MAX_MEMBERS", 3)
    with pytest.raises(FormatError, match="holds 6 files, more than 3"):
        read_recording(zipped(tmp_path / "many.zip", folder_members(TYREX)))
    with pytest.raises(FormatError, match="holds no files"):
        read_recording(zipped(tmp_path / "empty.zip", {"__MACOSX/._x": b"x"}))


def test_a_damaged_archive_is_a_format_error(tmp_path: Path) -> None:
    whole = zipped(tmp_path / "whole.zip", folder_members(TYREX)).read_bytes()
    damaged = tmp_path / "damaged.zip"
    # the members' data overwritten, the central directory (at the end) intact
    damaged.write_bytes(whole[:40] + b"\xff" * 200 + whole[240:])
    with pytest.raises(FormatError):
        read_recording(damaged)
    truncated = tmp_path / "truncated.zip"
    truncated.write_bytes(whole[: len(whole) // 2])
    # said for what it is, not as a file of no known format whose first line is 'PK…'
    with pytest.raises(FormatError, match="a damaged or cut-off zip archive"):
        read_recording(truncated)
    with pytest.raises(FormatError, match="a damaged or cut-off zip archive"):
        detect_format(truncated)


def test_an_archive_in_an_archive_is_refused(tmp_path: Path) -> None:
    # one level only: an archive may hold itself (a zip quine), unpacked for ever
    inner = zipped(tmp_path / "inner.zip", {MSFT.name: MSFT})
    with pytest.raises(FormatError, match=r"only another archive \(inner.zip\)"):
        read_recording(zipped(tmp_path / "outer.zip", {"inner.zip": inner}))


@pytest.mark.parametrize("members", [
    ["walk/x", "walk/x/y"],  # a file, then a file in a folder of that name
    ["walk/" + "deep/" * 1000 + "x"],  # a path longer than the system takes
    ["walk/" + "a" * 300 + "/x"],  # a folder name longer than the system takes
], ids=["file-then-folder", "deep", "long-folder-name"])
def test_a_member_that_cannot_be_placed_is_a_format_error(tmp_path: Path,
                                                          members: list[str]) -> None:
    path = zipped(tmp_path / "bad.zip", {name: b"1,2,3\n" for name in members})
    with pytest.raises(FormatError, match="cannot unpack the zip archive"):
        read_recording(path)


@pytest.mark.parametrize("name", ["..zip", "...zip"])
def test_an_archive_named_only_dots_is_read(tmp_path: Path, name: str) -> None:
    rec = read_recording(zipped(tmp_path / name, folder_members(TYREX)))
    assert rec.format == "tyrex-dir"


def test_an_archive_unpacks_to_no_more_than_one_upload(tmp_path: Path) -> None:
    # a few hundred kB of archive must not make the server read more than it takes in one
    # upload (64 MB): the readers hold many times a file's size in memory
    bomb = b"1.000 0.5 6.0 7.0\n" * ((65 << 20) // 18)
    path = zipped(tmp_path / "bomb.zip", {**folder_members(TYREX), "accelerometer.txt": bomb})
    assert path.stat().st_size < 1 << 20
    with pytest.raises(FormatError, match="unpacks to more than 64 MB"):
        read_recording(path)


def test_an_error_inside_an_archive_names_the_archive_and_the_member(tmp_path: Path) -> None:
    # it named the temporary folder the archive was unpacked in, gone by then
    bad = tmp_path / "walk.csv"
    bad.write_text("t_s,acc_x,acc_y,acc_z\n0.00,0.1,0.2,9.8\n0.02,oops,0.2,9.8\n")
    path = zipped(tmp_path / "upload.zip", {"walk.csv": bad})
    with pytest.raises(FormatError) as raised:
        read_recording(path)
    assert raised.value.path == f"{path} (walk.csv)" and raised.value.line == 3
    assert "pdr-unzip" not in str(raised.value)
    with pytest.raises(FormatError) as detected:
        detect_format(zipped(tmp_path / "noise.zip", {"noise.bin": bytes(range(256)) * 8}))
    assert "pdr-unzip" not in str(detected.value)
    assert str(detected.value).startswith(str(tmp_path / "noise.zip"))
