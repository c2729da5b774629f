"""Reader ``phyphox``: a CSV export of the phyphox app (RWTH Aachen), Android or iOS.

Exporting an experiment's data as CSV gives a folder (zipped) of one file per sensor, each
with a header line of quoted names and the time in seconds from the experiment's start::

    "Time (s)","Acceleration x (m/s^2)","Acceleration y (m/s^2)","Acceleration z (m/s^2)"
    1.5284E-2,1.2055E-1,2.3340E-1,9.7718E0

``Accelerometer.csv`` (acceleration *with* gravity, m/s²) is the time base;
``Gyroscope.csv`` (``Gyroscope x (rad/s)`` …) and ``Magnetometer.csv`` (``Magnetic field x
(µT)`` …) are optional and interpolated onto it. Files are found by their columns: the
usual name first (in any case), else the first CSV file of the folder with that sensor's
columns (a custom experiment names its files after its views). A single-sensor
experiment ("Acceleration with g") exports ``Raw Data.csv`` with the same acceleration
columns, read the same way.
Columns are found by name (any case, any order; other columns such as ``Absolute
acceleration`` are ignored), and their units must be the ones above. "Acceleration without
g" (``Linear Acceleration …``) lacks the gravity that tilt compensation needs and is
refused. Comma, tab and semicolon-with-decimal-comma exports are all read.
``meta/device.csv`` (``property, value`` rows), when present, goes to ``meta["device"]``.
phyphox writes both platforms in the same axes (x right, y up the screen, z out of it; at
rest screen up, z reads +9.8 m/s²). The phone's orientation on the body is not recorded
(mounting ``unknown``); the placement comes from the folder's name when it says one.
"""

from __future__ import annotations

import csv
import io
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FormatError
from ..samples import FloatArray, Recording
from .header_csv import (
    ExportFolder,
    HeaderTable,
    header_names,
    read_header_csv,
    separator,
    write_export,
)
from .naming import placement_from_name, placement_note
from .spec import FormatSpec, Probe
from .validate import make_recording, no_usable, optional_stream_onto

NAME = "phyphox"
TIME = "Time (s)"
ACC_FILES = ("Accelerometer.csv", "Raw Data.csv")
DEVICE_FILE = Path("meta") / "device.csv"
#: Most CSV files of a folder whose first line the sniffer reads.
SNIFFED_FILES = 50
#: Most entries of ``meta/device.csv`` kept, and the longest value.
DEVICE_ENTRIES, DEVICE_VALUE_CHARS = 30, 100
#: ``<quantity> <axis> (<unit>)``, e.g. ``Magnetic field x (µT)``.
_AXIS_COLUMN = re.compile(r"^(?P<quantity>[a-z ]+?)\s+(?P<axis>[xyz])\s*\((?P<unit>[^)]*)\)$",
                          re.IGNORECASE)


@dataclass(frozen=True)
class _Sensor:
    """One sensor's columns: the quantity's name in the header, its units, its file."""

    key: str
    quantity: str
    units: frozenset[str]
    file: str
    description: str


_ACC = _Sensor("acc", "acceleration", frozenset({"m/s^2", "m/s²"}), ACC_FILES[0],
               "acceleration with gravity, m/s²")
_GYRO = _Sensor("gyro", "gyroscope", frozenset({"rad/s"}), "Gyroscope.csv", "rad/s")
_MAG = _Sensor("mag", "magnetic field", frozenset({"µt", "μt", "ut"}), "Magnetometer.csv",
               "µT, calibrated by the phone")


def read(path: Path) -> Recording:
    """Read an export folder (or a file of one); see the module docstring."""
    folder = ExportFolder(path if path.is_dir() else path.parent)
    acc_table = _acc_table(path, folder)
    t = acc_table.table.values[:, _time_column(acc_table)]
    acc = _values(acc_table, _ACC)
    notes = [f"Time base: the {TIME!r} column of {acc_table.path.name} (seconds from the "
             "experiment's start).", f"Accelerometer: {acc_table.path.name} "
             f"({_ACC.description})."]
    gyro = _stream(folder, acc_table, t, _GYRO, "gyroscope", notes)
    mag = _stream(folder, acc_table, t, _MAG, "magnetometer", notes)
    name = folder.path.name
    meta: dict[str, Any] = {"name": name, "placement": placement_from_name(name),
                            "mounting": "unknown"}
    device = _device(folder.path / DEVICE_FILE)
    if device:
        meta["device"] = device
        notes.append(f"Device: {DEVICE_FILE.as_posix()} ({len(device)} entries, in "
                     "meta['device']).")
    if mag is not None:
        meta["mag_calibrated"] = True
    notes.append(f"{placement_note(meta['placement'], name)}; the phone's orientation "
                 "on the body is not recorded (mounting 'unknown').")
    return make_recording(fmt=NAME, source=str(path), t=t, acc=acc, gyro=gyro, mag=mag,
                          meta=meta, notes=notes, lines=acc_table.table.lines)


def sniff(probe: Probe) -> bool:
    """A folder with a CSV file in phyphox's header, or a file with such a header
    (``Time (s)`` and ``<quantity> x (<unit>)`` columns)."""
    if probe.is_dir:
        folder = ExportFolder(probe.path)
        return any(_is_phyphox_header(folder.header(file))
                   for file in folder.csv_files(ACC_FILES)[:SNIFFED_FILES])
    return _is_phyphox_header(header_names(probe.first_content_line(comment=None) or ""))


def _is_phyphox_header(names: tuple[str, ...]) -> bool:
    return bool(names) and names[0].lower() == TIME.lower() and any(
        _AXIS_COLUMN.match(name) for name in names[1:])


def _time_column(table: HeaderTable) -> int:
    """The index of the time column; FormatError when there is none."""
    index = table.find(TIME)
    if index is None:
        raise FormatError(f"no {TIME!r} column in the header", path=str(table.path))
    return index


def _acc_table(path: Path, folder: ExportFolder) -> HeaderTable:
    """The file holding the acceleration: the one given, if it does, else the folder's
    (see :func:`_file_with`)."""
    if path.is_file() and _has(folder.header(path), _ACC):
        return read_header_csv(path)
    found = _file_with(folder, _ACC)
    if found is not None:
        return read_header_csv(found)
    linear = next((file for file in folder.csv_files(ACC_FILES) if any(
        name.lower().startswith("linear acceleration") for name in folder.header(file))),
        None)
    if linear is not None:
        raise FormatError("holds the acceleration without gravity (phyphox's 'Acceleration "
                          "without g'); the pipeline needs gravity to find the vertical: "
                          "export 'Acceleration with g' or the raw accelerometer",
                          path=str(linear))
    raise FormatError("no CSV file with 'Acceleration x/y/z (m/s^2)' columns (phyphox's "
                      f"{' or '.join(ACC_FILES)})", path=str(folder.path))


def _has(names: tuple[str, ...], sensor: _Sensor) -> bool:
    return any((m := _AXIS_COLUMN.match(name)) and m["quantity"].lower() == sensor.quantity
               for name in names)


def _values(table: HeaderTable, sensor: _Sensor) -> FloatArray:
    """The sensor's x, y, z columns; FormatError when one is missing or in another unit."""
    found: dict[str, tuple[int, str]] = {}
    for index, name in enumerate(table.names):
        match = _AXIS_COLUMN.match(name)
        if match and match["quantity"].lower() == sensor.quantity:
            found.setdefault(match["axis"].lower(), (index, match["unit"].strip()))
    missing = [axis for axis in "xyz" if axis not in found]
    if missing:
        raise FormatError(f"no {sensor.quantity} column for axis {', '.join(missing)}",
                          path=str(table.path))
    for axis in "xyz":
        unit = found[axis][1]
        if unit.lower() not in sensor.units:
            raise FormatError(f"{sensor.quantity} {axis} is in {unit!r}; expected "
                              f"{' or '.join(sorted(sensor.units))}", path=str(table.path))
    return table.columns([found[axis][0] for axis in "xyz"])


def _stream(folder: ExportFolder, acc_table: HeaderTable, t: FloatArray, sensor: _Sensor,
            label: str, notes: list[str]) -> FloatArray | None:
    """A sensor from the accelerometer's own file or its own file, on the time base ``t``."""
    if _has(acc_table.names, sensor):
        notes.append(f"{label.capitalize()}: {acc_table.path.name} ({sensor.description}), "
                     "on the accelerometer's rows.")
        return _values(acc_table, sensor)
    file = _file_with(folder, sensor)
    if file is None:
        notes.append(f"No file with phyphox's {sensor.quantity} columns ({sensor.file} or "
                     f"another name): no {label}.")
        return None
    table = read_header_csv(file, rows_needed=False)
    stream = optional_stream_onto(t, label, table.table.values[:, _time_column(table)],
                                  _values(table, sensor),
                                  what=f"{file.name} ({sensor.description})", path=str(file),
                                  lines=table.table.lines, notes=notes)
    if stream is None:
        no_usable(label, notes)
    return stream


def _file_with(folder: ExportFolder, sensor: _Sensor) -> Path | None:
    """The sensor's file: the first CSV file whose header has its columns, its usual names
    first in any case (an experiment names its files after its views; another app's
    ``Gyroscope.csv`` in the folder is not phyphox's)."""
    usual = ACC_FILES if sensor is _ACC else (sensor.file,)
    return next((file for file in folder.csv_files(usual) if _has(folder.header(file), sensor)),
                None)


def _device(file: Path) -> dict[str, str]:
    """``property, value`` rows of ``meta/device.csv`` (absent or unreadable: none)."""
    try:
        text = file.read_text(encoding="utf-8-sig", errors="replace")
    except OSError:
        return {}
    rows = list(csv.reader(io.StringIO(text), delimiter=separator(text.split("\n", 1)[0])))
    entries: dict[str, str] = {}
    for fields in rows[1:]:  # the first row names the columns
        if len(fields) >= 2 and fields[0].strip() and len(entries) < DEVICE_ENTRIES:
            entries[fields[0].strip()[:DEVICE_VALUE_CHARS]] = \
                fields[1].strip()[:DEVICE_VALUE_CHARS]
    return entries


def write_phyphox(recording: Recording, folder: Path) -> None:
    """Write ``recording`` as a phyphox export folder (``Accelerometer.csv``, and
    ``Gyroscope.csv`` and ``Magnetometer.csv`` when it has them), every sensor on the
    recording's time stamps, numbers with ``repr`` so that reading back is exact."""
    units = {"acc": "m/s^2", "gyro": "rad/s", "mag": "µT"}
    files = {}
    for sensor, values in ((_ACC, recording.acc), (_GYRO, recording.gyro),
                           (_MAG, recording.mag)):
        if values is None:
            continue
        quantity = sensor.quantity.capitalize()
        header = ",".join([f'"{TIME}"', *(f'"{quantity} {axis} ({units[sensor.key]})"'
                                          for axis in "xyz")])
        files[sensor.file] = [header, *(",".join(map(repr, row)) for row in
                                        np.column_stack((recording.t, values)).tolist())]
    write_export(folder, files)


FORMAT = FormatSpec(
    name=NAME,
    summary="phyphox CSV export: Accelerometer.csv or 'Raw Data.csv' with \"Time (s)\", "
    "\"Acceleration x (m/s^2)\" … columns, optional Gyroscope.csv, Magnetometer.csv",
    read=read, sniff=sniff)
