"""Delimited text files with one header line of column names: the per-sensor files that phone
logger apps export (phyphox, Sensor Logger), read by column name.

The separator is found from the header line: a tab, else a semicolon, else a comma. A
semicolon-separated file may write its numbers with a decimal comma (phyphox's "semicolon,
decimal comma" export); its commas are read as decimal points. Double quotes around names
and values are dropped, and so is a separator ending a line (``x,y,z,``: no empty column).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from ..errors import FormatError
from ..samples import FloatArray
from .textio import Table, numbered_lines, parse_table, read_text

#: How much of a file :func:`first_line` reads.
FIRST_LINE_BYTES = 4096


@dataclass(frozen=True)
class HeaderTable:
    """A file's column names and its rows of numbers."""

    path: Path
    names: tuple[str, ...]
    table: Table

    def find(self, name: str) -> int | None:
        """The index of the column called ``name`` (any case), or None."""
        lowered = name.lower()
        return next((i for i, n in enumerate(self.names) if n.lower() == lowered), None)

    def columns(self, indices: Sequence[int]) -> FloatArray:
        """The values of the columns at ``indices``, as an ``(N, len(indices))`` array."""
        values: FloatArray = self.table.values[:, list(indices)]
        return values


def separator(header: str) -> str:
    """The field separator a header line uses."""
    if "\t" in header:
        return "\t"
    return ";" if ";" in header else ","


def header_names(header: str) -> tuple[str, ...]:
    """A header line's column names, unquoted and stripped."""
    return tuple(field.strip().strip('"').strip() for field in header.split(separator(header)))


def read_header_csv(path: Path, *, rows_needed: bool = True) -> HeaderTable:
    """Every row of ``path`` as numbers, under the names of its header line.

    Raises FormatError (naming the line and column) for a row that is short, long or not
    numeric, and, when ``rows_needed``, for a file with a header but no rows (an optional
    sensor's file may have none: the sensor is then left out).
    """
    lines = numbered_lines(read_text(path))
    header_no, header = lines[0]
    sep = separator(header)
    names = header_names(_without_trailing(header, sep))
    rows = [(no, _without_trailing(line, sep).replace('"', "")) for no, line in lines[1:]]
    if sep == ";":  # a decimal comma, if any, is a decimal point
        rows = [(no, line.replace(",", ".")) for no, line in rows]
    if not rows and rows_needed:
        raise FormatError("the file holds a header line but no samples", path=str(path),
                          line=header_no)
    return HeaderTable(path, names, parse_table(rows, sep=sep, ncols=len(names),
                                                path=str(path)))


def _without_trailing(line: str, sep: str) -> str:
    """``line`` without a separator ending it (some exports end every line with one)."""
    stripped = line.rstrip(" ")
    return stripped[:-1] if stripped.endswith(sep) else line


def first_line(path: Path) -> str | None:
    """The first line of a file (for sniffing a file the probe did not read), or None when it
    cannot be read."""
    try:
        with path.open("rb") as handle:
            data = handle.read(FIRST_LINE_BYTES)
    except OSError:
        return None
    text = data.decode("utf-8-sig", errors="replace")
    return text.split("\n", 1)[0].rstrip("\r")


class ExportFolder:
    """An export folder's files, found by name in any case (exports have held
    ``metadata.csv`` and ``Metadata.csv``), and their CSV files' header names, each read
    once."""

    def __init__(self, folder: Path) -> None:
        self.path = folder
        try:
            files = sorted(p for p in folder.iterdir() if p.is_file())
        except OSError:
            files = []
        self._by_name = {p.name.lower(): p for p in files}
        self._csv = [p for p in files if p.name.lower().endswith(".csv")]
        self._headers: dict[Path, tuple[str, ...]] = {}

    def get(self, name: str) -> Path | None:
        """The file called ``name``, in any case."""
        return self._by_name.get(name.lower())

    def header(self, file: Path) -> tuple[str, ...]:
        """The column names of ``file``'s first line (none when it cannot be read)."""
        if file not in self._headers:
            self._headers[file] = header_names(first_line(file) or "")
        return self._headers[file]

    def csv_files(self, first: Sequence[str] = ()) -> list[Path]:
        """The folder's CSV files, those named in ``first`` (any case) first, in that order."""
        lowered = [name.lower() for name in first]
        return sorted(self._csv, key=lambda p: lowered.index(p.name.lower())
                      if p.name.lower() in lowered else len(lowered))


def write_export(folder: Path, files: dict[str, list[str]]) -> None:
    """Write an export folder: each named file its lines (and a final line end);
    FormatError when the folder or a file cannot be written."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for name, lines in files.items():
            (folder / name).write_text("\n".join(lines) + "\n", encoding="utf-8",
                                       newline="\n")
    except OSError as exc:
        raise FormatError(f"cannot write the export ({exc.strerror or exc})",
                          path=str(folder)) from None
