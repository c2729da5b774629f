"""Text files to numeric tables, with errors that name the line and column.

Numbers are parsed with Python's ``float`` semantics (so ``nan`` and ``inf`` are read as
such and left to :mod:`.validate`); line and column numbers in messages count from 1.
"""

from __future__ import annotations

import codecs
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import FormatError
from ..samples import FloatArray

IntArray = NDArray[np.int64]
#: Byte-order marks of the wide encodings, UTF-32 first (its LE mark starts like UTF-16's).
_WIDE_BOMS = ((codecs.BOM_UTF32_LE, "UTF-32"), (codecs.BOM_UTF32_BE, "UTF-32"),
              (codecs.BOM_UTF16_LE, "UTF-16"), (codecs.BOM_UTF16_BE, "UTF-16"))


@dataclass(frozen=True)
class Table:
    """Rows of numbers and the file line each row came from."""

    values: FloatArray
    lines: IntArray

    def __len__(self) -> int:
        return len(self.lines)


def read_text(path: Path) -> str:
    """The whole file as text (UTF-8; undecodable bytes become U+FFFD, caught as non-numeric).

    Raises FormatError when the file is missing, is a folder, cannot be read, is empty or is
    UTF-16 or UTF-32 (:func:`decode`).
    """
    try:
        data = path.read_bytes()
    except IsADirectoryError:
        raise FormatError("is a folder, but this format reads a file", path=str(path)) from None
    except FileNotFoundError:
        raise FormatError("no such file", path=str(path)) from None
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise FormatError(f"cannot read the file ({reason})", path=str(path)) from None
    text = decode(data, str(path))
    if not text.strip():
        raise FormatError("the file is empty", path=str(path))
    return text


def decode(data: bytes, path: str) -> str:
    """``data`` as UTF-8 text, undecodable bytes as U+FFFD; FormatError when a byte-order
    mark says it is UTF-16 or UTF-32 (every character would be garbled, not one)."""
    for bom, name in _WIDE_BOMS:
        if data.startswith(bom):
            raise FormatError(f"the file is {name} text; pdr reads UTF-8: save it as UTF-8 "
                              f"(e.g. iconv -f {name} -t UTF-8)", path=path)
    return data.decode("utf-8-sig", errors="replace")


def numbered_lines(text: str) -> list[tuple[int, str]]:
    """The non-blank lines of ``text`` with their 1-based line numbers, line ends removed."""
    return [(no, line.rstrip("\r"))
            for no, line in enumerate(text.split("\n"), start=1) if line.strip()]


def parse_table(lines: Sequence[tuple[int, str]], *, sep: str | None, ncols: int,
                path: str) -> Table:
    """Split each numbered line at ``sep`` (None: any whitespace) into exactly ``ncols`` numbers."""
    rows: list[list[str]] = []
    for no, line in lines:
        fields = line.split(sep)
        if len(fields) != ncols:
            raise FormatError(f"expected {ncols} fields separated by {_sep_name(sep)}, "
                              f"found {len(fields)}", path=path, line=no)
        rows.append(fields)
    line_numbers = np.array([no for no, _ in lines], dtype=np.int64)
    return Table(parse_rows(rows, line_numbers, ncols=ncols, path=path), line_numbers)


def parse_rows(rows: list[list[str]], line_numbers: IntArray, *, ncols: int, path: str,
               columns: Sequence[int] | None = None) -> FloatArray:
    """Convert equal-length rows of number strings to an ``(N, ncols)`` float array.

    ``columns`` gives the file column (1-based) of each field, for messages; by default
    field ``i`` is column ``i + 1``. The first field that is not a number is reported.
    """
    if not rows:
        return np.empty((0, ncols))
    try:
        return np.array(rows, dtype=np.float64).reshape(len(rows), ncols)
    except ValueError:
        pass
    cols = list(columns) if columns is not None else list(range(1, ncols + 1))
    for row, no in zip(rows, line_numbers.tolist(), strict=True):
        for field, col in zip(row, cols, strict=False):
            try:
                float(field)
            except ValueError:
                raise FormatError(f"not a number: {quote(field)}", path=path, line=no,
                                  column=col) from None
    raise FormatError("the numbers could not be read", path=path)  # pragma: no cover


def _sep_name(sep: str | None) -> str:
    return {None: "white space", ",": "commas", "\t": "tabs"}.get(sep, repr(sep))


def counted(n: int, noun: str) -> str:
    """``n`` and ``noun``, plural unless ``n`` is 1: ``counted(1, "sample")`` is
    ``"1 sample"``."""
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def quote(field: str, limit: int = 30) -> str:
    """``field`` quoted for a message, shortened when long."""
    return repr(_cut(field.strip(), limit))


def repeated_names(names: Sequence[str]) -> list[str]:
    """The names that occur more than once, sorted (in linear time: a header may hold
    100 000 of them)."""
    return sorted(name for name, count in Counter(names).items() if count > 1)


def name_list(names: Sequence[str], *, quoted: bool = False, most: int = 10) -> str:
    """``names`` joined by commas for a message: each shortened, at most ``most`` of them (a
    huge header line must not make a huge message)."""
    shown = [quote(name) if quoted else _cut(name) for name in names[:most]]
    more = f" and {len(names) - most} more" if len(names) > most else ""
    return ", ".join(shown) + more


def _cut(text: str, limit: int = 30) -> str:
    return text if len(text) <= limit else text[:limit] + "..."
