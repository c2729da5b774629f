"""A recording folder sent as one file: a zip archive of it.

Phone loggers write a walk as a folder of files (Android sensor text files, an Oxford walk
folder); a browser uploads one file, and a folder travels best zipped. :func:`unpacked`
unpacks an archive into a temporary folder, which the readers then read as the folder it
was: the archive's one top-level entry when it has just one (a zipped folder, named as it
was, or a zipped log file), else a folder named after the archive holding its files.

Unpacking is bounded, as the archive may come from anyone: at most :data:`MAX_MEMBERS`
files and :data:`MAX_UNPACKED_BYTES` bytes (counted as they are written, not as the
archive declares them), no member outside the folder (absolute paths, ``..``), no
encrypted member. What an archiver adds (``__MACOSX/``, ``.DS_Store``) is left out.
"""

from __future__ import annotations

import tempfile
import zipfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path, PurePosixPath

from ..errors import FormatError

MAX_MEMBERS = 1000
#: As much as the server takes in one upload (its default ``max_upload_bytes``): a reader
#: holds many times a file's size in memory (a 2 MB archive unpacking to 1 GB ran a 23 GB
#: machine out of memory).
MAX_UNPACKED_BYTES = 64 << 20  # 64 MiB
_CHUNK = 1 << 20
_ARCHIVER_LITTER = ("__MACOSX", ".DS_Store", "Thumbs.db")


def is_archive(path: Path) -> bool:
    """Whether ``path`` is a file holding a zip archive (by its content, not its name)."""
    try:
        return path.is_file() and zipfile.is_zipfile(path)
    except OSError:
        return False


@contextmanager
def unpacked(path: Path) -> Iterator[Path]:
    """The recording (folder or file) of the archive at ``path``, unpacked for as long as
    the ``with`` lasts. FormatError for an archive that cannot be read or breaks the bounds."""
    source = str(path)
    try:
        archive = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, OSError, EOFError) as exc:
        raise FormatError(f"not a readable zip archive ({exc})", path=source) from None
    with archive, tempfile.TemporaryDirectory(prefix="pdr-unzip-") as scratch:
        # a name of dots alone would be the scratch folder itself, or its parent
        folder = Path(scratch) / (path.stem if path.stem.strip(".") else "recording")
        folder.mkdir()
        members = [m for m in archive.infolist() if _wanted(m)]
        if not members:
            raise FormatError("the zip archive holds no files", path=source)
        if len(members) > MAX_MEMBERS:
            raise FormatError(f"the zip archive holds {len(members)} files, more than "
                              f"{MAX_MEMBERS}: not one recording's folder", path=source)
        budget = MAX_UNPACKED_BYTES
        for member in members:
            budget -= _extract(archive, member, folder / _relative(member, source), budget,
                               source)
        inside = _recording_path(folder)
        if is_archive(inside):  # one level only: a zip in a zip could hold itself
            raise FormatError(f"the zip archive holds only another archive "
                              f"({inside.name}); unpack that one first", path=source)
        yield inside


def _wanted(member: zipfile.ZipInfo) -> bool:
    """A file of the recording, not a folder entry or an archiver's addition."""
    name = PurePosixPath(member.filename)
    return not member.is_dir() and not any(part in _ARCHIVER_LITTER for part in name.parts) \
        and not name.name.startswith("._")


def _relative(member: zipfile.ZipInfo, source: str) -> PurePosixPath:
    """The member's path inside the folder; FormatError for one that would leave it."""
    name = PurePosixPath(member.filename.replace("\\", "/"))
    if name.is_absolute() or ".." in name.parts or not name.parts or \
            ":" in name.parts[0]:
        raise FormatError(f"the zip archive holds {member.filename!r}, a path outside its "
                          "folder", path=source)
    return name


def _extract(archive: zipfile.ZipFile, member: zipfile.ZipInfo, target: Path, budget: int,
             source: str) -> int:
    """Write one member to ``target``, refusing more than ``budget`` bytes; its size."""
    if member.flag_bits & 0x1:
        raise FormatError(f"{member.filename!r} in the zip archive is encrypted",
                          path=source)
    written = 0
    try:
        # in the try: a folder named like a file before it, or a path too long, fails here
        target.parent.mkdir(parents=True, exist_ok=True)
        with archive.open(member) as reader, target.open("wb") as writer:
            while chunk := reader.read(_CHUNK):
                written += len(chunk)
                if written > budget:
                    raise FormatError(f"the zip archive unpacks to more than "
                                      f"{MAX_UNPACKED_BYTES >> 20} MB", path=source)
                writer.write(chunk)
    except (zipfile.BadZipFile, EOFError, NotImplementedError, RuntimeError) as exc:
        raise FormatError(f"{member.filename!r} in the zip archive cannot be unpacked "
                          f"({exc})", path=source) from None
    except OSError as exc:
        raise FormatError(f"cannot unpack the zip archive ({exc.strerror or exc})",
                          path=source) from None
    return written


def _recording_path(folder: Path) -> Path:
    """What the archive holds: its one top-level entry if it holds nothing else (a zipped
    folder, or a zipped log file), else the folder named after the archive."""
    entries = list(folder.iterdir())
    return entries[0] if len(entries) == 1 else folder


@contextmanager
def reading(path: Path) -> Iterator[Path]:
    """:func:`unpacked`, for reading what it gives: a FormatError raised in the ``with``
    names the archive and the member, not the temporary folder (gone by then)."""
    with unpacked(path) as inside:
        try:
            yield inside
        except FormatError as error:
            raise _located(error, inside, path) from None


def _located(error: FormatError, inside: Path, archive_path: Path) -> FormatError:
    """``error``, raised reading ``inside``, placed in the archive at ``archive_path``."""
    where = str(archive_path)
    if error.path and Path(error.path).is_relative_to(inside.parent):
        where += f" ({Path(error.path).relative_to(inside.parent).as_posix()})"
    return FormatError(error.reason, path=where, line=error.line, column=error.column)
