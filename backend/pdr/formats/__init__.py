"""Readers for recordings, behind one function: :func:`read_recording`.

Every format is a module of this package defining ``FORMAT = FormatSpec(name, summary,
read, sniff)``; :data:`_FORMAT_MODULES` lists them, in the order detection tries them.
Adding a format (say ``inemo_log.py``) is one line: its module name in that tuple.

Every reader returns a :class:`~pdr.samples.Recording` in SI units, cleaned by the shared
rules of :mod:`.validate`, with ``format`` set to the format's name, ``source`` to the path
given, and ``notes`` saying what the reader assumed and repaired. Anything wrong with the
input is a :class:`~pdr.errors.FormatError` with a one-line message.
"""

from __future__ import annotations

import dataclasses
import importlib
from pathlib import Path

import numpy as np

from ..errors import FormatError
from ..samples import Recording
from . import archive
from .pdr_csv import write_pdr_csv
from .spec import FormatSpec, Probe
from .validate import clean_samples

__all__ = ["FORMAT_NAMES", "FormatSpec", "Probe", "clean_samples", "detect_format",
           "format_summaries", "read_recording", "write_pdr_csv"]

#: Format modules, most specific sniffer first.
_FORMAT_MODULES: tuple[str, ...] = (
    "pdr_csv",
    "mobgap_csv",
    "msft_txt",
    "oxford_csv",
    "tyrex_dir",
    "phyphox",
    "sensor_logger",
    "inemo_log",
)


def _load_registry() -> dict[str, FormatSpec]:
    """Import each format module and collect its ``FORMAT``, keyed by name."""
    registry: dict[str, FormatSpec] = {}
    for module_name in _FORMAT_MODULES:
        spec = importlib.import_module(f"{__name__}.{module_name}").FORMAT
        if not isinstance(spec, FormatSpec) or spec.name in registry:
            raise TypeError(f"{module_name}.FORMAT must be a FormatSpec with a new name")
        registry[spec.name] = spec
    return registry


_REGISTRY = _load_registry()

#: Names accepted by ``read_recording(format=...)``, besides ``"auto"``.
FORMAT_NAMES: tuple[str, ...] = tuple(_REGISTRY)


def format_summaries() -> dict[str, str]:
    """Each format's name and the line saying what its reader expects, in detection order."""
    return {spec.name: spec.summary for spec in _REGISTRY.values()}


def read_recording(path: str | Path, format: str = "auto") -> Recording:
    """Read the recording at ``path`` (a file, a folder, or either zipped) in ``format``,
    or detect it."""
    target = Path(path)
    spec = _spec_for(format)
    if archive.is_archive(target):
        with archive.reading(target) as inside:
            recording = read_recording(inside, format)
        note = f"Unpacked from the zip archive {target.name}."
        return dataclasses.replace(recording, source=str(path),
                                   notes=(note, *recording.notes))
    probe = _probe(target)
    forced = spec is not None
    if spec is None:
        spec = _REGISTRY[_detect(probe)]
    try:
        with np.errstate(all="ignore"):  # bad values are caught by validate, not by warnings
            return spec.read(target)
    except FormatError as error:
        if not forced or probe.is_dir or error.path in (None, str(target)):
            raise
        # a folder format given a file reads the folder holding it: say so, not only the folder
        raise FormatError(f"{error.reason} ({target.name} is a file; {spec.name} reads the "
                          "folder holding it)", path=error.path, line=error.line,
                          column=error.column) from None


def detect_format(path: str | Path) -> str:
    """The name of the format of ``path``, found from its content (folder listing, first lines).

    Raises FormatError when the path cannot be read or matches no format. A zip archive
    has the format of what it holds.
    """
    target = Path(path)
    if archive.is_archive(target):
        with archive.reading(target) as inside:
            return detect_format(inside)
    return _detect(_probe(target))


def _spec_for(name: str) -> FormatSpec | None:
    """The registered format ``name``, or None for ``"auto"``."""
    if name == "auto":
        return None
    try:
        return _REGISTRY[name]
    except KeyError:
        valid = ", ".join(("auto", *FORMAT_NAMES))
        raise FormatError(f"unknown format {name!r}; valid names: {valid}") from None


#: How a caller names the format, on the command line and in the API.
_NAMING = "--format on the command line, format in the API and the upload form"

#: The first bytes of a zip archive's first entry.
_ZIP_MAGIC = b"PK\x03\x04"


def _probe(path: Path) -> Probe:
    """A first look at ``path``: FormatError if it is missing, empty or unreadable, or a
    zip archive cut short."""
    source = str(path)
    try:
        if not path.exists():
            raise FormatError("no such file or folder", path=source)
        if not (path.is_file() or path.is_dir()):
            # a pipe or device: read once it would be lost to the reader, or never end
            raise FormatError("not a regular file or folder (a pipe or a device); save the "
                              "stream to a file first", path=source)
        if path.is_file() and path.stat().st_size == 0:
            raise FormatError("the file is empty", path=source)
        if path.is_file():
            with path.open("rb") as head:
                if head.read(len(_ZIP_MAGIC)) == _ZIP_MAGIC:  # not archive.is_archive
                    raise FormatError("a damaged or cut-off zip archive: its list of "
                                      "contents, at its end, is missing; copy or download "
                                      "it again", path=source)
        probe = Probe.of(path)
    except OSError as exc:
        raise FormatError(f"cannot read ({exc.strerror or exc})", path=source) from None
    if probe.is_dir and not probe.folder_names:
        raise FormatError("the folder is empty", path=source)
    return probe


def _detect(probe: Probe) -> str:
    """The first registered format whose sniffer accepts ``probe``; a folder that two
    formats accept (two apps' exports in one) is refused rather than read as either."""
    accepted = [spec.name for spec in _REGISTRY.values() if spec.sniff(probe)]
    if probe.is_dir and len(accepted) > 1:
        raise FormatError(f"this folder holds the files of more than one format "
                          f"({', '.join(accepted)}); keep one export per folder, or name the one "
                          f"to read ({_NAMING})", path=str(probe.path))
    if accepted:
        return accepted[0]
    kind = "folder" if probe.is_dir else "file"
    known = "; ".join(f"{name}: {summary}" for name, summary in format_summaries().items())
    raise FormatError(f"cannot tell the format of this {kind} from its content"
                      f"{_what_it_holds(probe)}; name its format ({_NAMING}): one of "
                      f"{', '.join(FORMAT_NAMES)}, and that format's reader says what it "
                      f"misses. The formats: {known}", path=str(probe.path))


def _what_it_holds(probe: Probe) -> str:
    """What the sniffers saw, for the refusal: a file's first line (cut to 60 characters),
    a folder's first few names."""
    if probe.is_dir:
        names = sorted(probe.folder_names)
        shown = ", ".join(names[:5]) + (", …" if len(names) > 5 else "")
        return f" (it holds {shown})"
    line = probe.first_content_line(comment=None)
    if line is None:
        return " (it holds only blank lines)"
    return f" (its first line: {line[:60] + ('…' if len(line) > 60 else '')!r})"
