"""What a format is to the registry: a name, a reader and a content sniffer.

Every format module defines one module-level ``FORMAT = FormatSpec(...)``; the package's
``__init__`` collects them. :class:`Probe` is the cheap look at a path that the sniffers
share, so that detection reads each file's first bytes only once.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..samples import Recording
from .textio import decode

#: How much of a file's start the sniffers see.
PROBE_BYTES = 64 * 1024


@dataclass(frozen=True)
class Probe:
    """The first lines of a file (or the listing of a folder), for content sniffing."""

    path: Path
    is_dir: bool
    #: Names of the entries of the folder (for a file: of the folder holding it).
    folder_names: frozenset[str]
    #: The file's first lines, without line ends (empty for a folder).
    head: tuple[str, ...]

    @classmethod
    def of(cls, path: Path) -> Probe:
        """Look at ``path``; the caller has checked that it exists and can be read.

        Raises FormatError for a UTF-16 or UTF-32 file (:func:`~.textio.decode`)."""
        if path.is_dir():
            return cls(path, True, _listing(path), ())
        with path.open("rb") as handle:
            data = handle.read(PROBE_BYTES + 1)
        lines = decode(data[:PROBE_BYTES], str(path)).split("\n")
        if len(data) > PROBE_BYTES:
            lines = lines[:-1]  # the last line may be cut short
        return cls(path, False, _listing(path.parent), tuple(ln.rstrip("\r") for ln in lines))

    def first_content_line(self, comment: str | None = "#") -> str | None:
        """The first line that is neither blank nor (when ``comment`` is given) a comment."""
        for line in self.head:
            stripped = line.strip()
            if stripped and not (comment and stripped.startswith(comment)):
                return stripped
        return None


@dataclass(frozen=True)
class FormatSpec:
    """One readable format: its registry entry."""

    name: str
    #: One line saying what the reader expects; shown when detection fails.
    summary: str
    read: Callable[[Path], Recording]
    sniff: Callable[[Probe], bool]


def _listing(folder: Path) -> frozenset[str]:
    """Entry names of ``folder``, or none when it cannot be listed."""
    try:
        return frozenset(entry.name for entry in folder.iterdir())
    except OSError:
        return frozenset()


def is_number(text: str) -> bool:
    """Whether ``text`` parses as a float (the sniffers' test for a numeric field)."""
    try:
        float(text)
    except ValueError:
        return False
    return True
