"""Reader ``oxford-csv``: accelerometer logs of the Oxford step-counter data set.

A walk is a folder ``data/<name>/`` (``<Phone>_<User>_<Surface>_<Position>_<n>``) holding
``accelerometer.csv``: comma separated, no header, one sample a line::

    263239144953734,2,1.9400482,5.161789,10.162003

that is ``timestamp_ns, accuracy, x, y, z`` with x, y, z in m/s² (with gravity). Either the
folder or the file may be given. Time is ``timestamp_ns / 1e9`` seconds of Android's sensor
clock (time since boot), not shifted to zero. The accuracy column is ignored. There is no
gyroscope or magnetometer. The placement comes from the folder name (FrontPocket,
BackPocket, InHand); the phone's orientation in the pocket or hand is not known.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..errors import FormatError
from ..samples import Recording
from .header_csv import first_line
from .naming import placement_from_name, placement_note
from .spec import FormatSpec, Probe, is_number
from .textio import numbered_lines, parse_table, read_text
from .validate import make_recording

NAME = "oxford-csv"
FILE_NAME = "accelerometer.csv"


def read(path: Path) -> Recording:
    """Read a walk folder or its ``accelerometer.csv`` (see the module docstring)."""
    file = _data_file(path)
    source = str(path)
    table = parse_table(numbered_lines(read_text(file)), sep=",", ncols=5, path=str(file))
    if len(table) == 0:
        raise FormatError("no samples", path=str(file))
    folder = file.parent.name
    meta: dict[str, Any] = {"name": folder, "placement": placement_from_name(folder),
                            "mounting": "unknown"}
    notes = [
        "Time base: timestamp_ns / 1e9 (Android sensor clock, seconds since boot; not "
        "shifted to zero).",
        "Accelerometer: columns x, y, z in m/s² (with gravity); the accuracy column is "
        "ignored. No gyroscope or magnetometer in this format.",
        f"{placement_note(meta['placement'], folder)}; the phone's orientation is unknown "
        "(mounting 'unknown').",
    ]
    values = table.values
    return make_recording(fmt=NAME, source=source, t=values[:, 0] / 1e9, acc=values[:, 2:5],
                          meta=meta, notes=notes, lines=table.lines)


def sniff(probe: Probe) -> bool:
    """A folder holding ``accelerometer.csv``, or a file, of 5 numbers a line, first integer
    (a Sensor Logger export's ``accelerometer.csv`` has a header line: not this format)."""
    if probe.is_dir:
        return FILE_NAME in probe.folder_names and _is_sample_line(
            first_line(probe.path / FILE_NAME))
    return _is_sample_line(probe.first_content_line(comment=None))


def _is_sample_line(line: str | None) -> bool:
    if line is None:
        return False
    fields = [f.strip() for f in line.split(",")]
    return len(fields) == 5 and fields[0].isdigit() and all(is_number(f) for f in fields)


def _data_file(path: Path) -> Path:
    """The ``accelerometer.csv`` to read for ``path`` (a folder or the file itself)."""
    if not path.is_dir():
        return path
    file = path / FILE_NAME
    if not file.is_file():
        raise FormatError(f"the folder holds no {FILE_NAME}", path=str(path))
    return file


FORMAT = FormatSpec(
    name=NAME,
    summary="Oxford step-counter walk folder, or its accelerometer.csv "
            "'timestamp_ns,accuracy,x,y,z'",
    read=read, sniff=sniff)
