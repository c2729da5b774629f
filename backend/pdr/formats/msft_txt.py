"""Reader ``msft-txt``: phone-logger files of the Microsoft indoor-location competition 2020.

One file per walk, tab separated, one sensor event per line::

    #	startTime:1574560118902
    #	SiteID:5dd3...	SiteName:...	FloorId:...	FloorName:F1
    #	Brand:OPPO	Model:PBCM10	AndroidName:8.1.0	APILevel:27
    #	type:1	name:BMI160 Accelerometer	vendor:BOSCH	...
    1574560119023	TYPE_ACCELEROMETER	-0.30795288	0.37347412	6.6883087	2
    1574560119023	TYPE_GYROSCOPE	-0.38130188	-0.28526306	0.086257935	3
    1574560118911	TYPE_WAYPOINT	174.9853	55.232815
    ...
    #	endTime:1574560198461

Read are ``TYPE_ACCELEROMETER`` (m/s², with gravity), ``TYPE_GYROSCOPE`` (rad/s, Android's
bias-corrected stream) and ``TYPE_MAGNETIC_FIELD`` (µT, Android's hard-iron-calibrated
stream): ``unix_ms TYPE x y z [accuracy]``. ``TYPE_WAYPOINT unix_ms x y`` lines (ground
truth, metres on the floor map) go to ``meta["waypoints"]`` as ``[t_s, x_m, y_m]`` sorted
by time. Lines of every other TYPE (WiFi, beacons, rotation vector, the ``_UNCALIBRATED``
twins...) are skipped. A line of a read TYPE with the wrong number of values, or with text
that is not a number, is a FormatError naming the line.

Time is ``unix_ms / 1000`` seconds, not shifted to zero; the accelerometer's time stamps are
the time base, the gyroscope and magnetometer are interpolated onto them (in the competition
files the three share their time stamps, so nothing changes).

``#`` lines are ``key:value`` pairs separated by tabs: they go into ``meta`` as strings
(``startTime``, ``endTime``, ``SiteID``, ``SiteName``, ``FloorId``, ``FloorName``, ``Brand``,
``Model``, ``AndroidName``, ``APILevel``, ``VersionName``, ``VersionCode``...), except the
sensor descriptions (lines starting ``type:``), which go to ``meta["sensor_info"]`` as a
list of dicts.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FormatError
from ..samples import FloatArray, Recording
from .spec import FormatSpec, Probe
from .textio import IntArray, parse_rows, read_text
from .validate import clean_waypoints, make_recording, stream_onto

NAME = "msft-txt"

#: Stream key -> (Android sensor TYPE, sensor name for notes, what the values are).
_STREAMS = {
    "acc": ("TYPE_ACCELEROMETER", "accelerometer", "m/s², with gravity"),
    "gyro": ("TYPE_GYROSCOPE", "gyroscope", "rad/s, Android's bias-corrected stream"),
    "mag": ("TYPE_MAGNETIC_FIELD", "magnetometer", "µT, Android's calibrated stream"),
}
#: Android sensor TYPE -> stream key.
_SENSORS = {kind: key for key, (kind, _, _) in _STREAMS.items()}
_WAYPOINT = "TYPE_WAYPOINT"
#: File columns of the fields kept: time, then the values after the TYPE.
_SENSOR_COLUMNS = (1, 3, 4, 5)
_WAYPOINT_COLUMNS = (1, 3, 4)


@dataclass
class _Parsed:
    """The lines of one file sorted by kind, still as strings."""

    header: dict[str, Any] = field(default_factory=dict)
    sensor_info: list[dict[str, str]] = field(default_factory=list)
    rows: dict[str, list[list[str]]] = field(default_factory=dict)
    line_numbers: dict[str, list[int]] = field(default_factory=dict)
    skipped: int = 0

    def add(self, key: str, fields: list[str], line_no: int) -> None:
        self.rows.setdefault(key, []).append(fields)
        self.line_numbers.setdefault(key, []).append(line_no)


def read(path: Path) -> Recording:
    """Read one competition path file (see the module docstring)."""
    source = str(path)
    parsed = _parse(read_text(path), source)
    if "acc" not in parsed.rows:
        raise FormatError("no TYPE_ACCELEROMETER lines", path=source)
    acc_table, acc_lines = _table(parsed, "acc", source)
    t = acc_table[:, 0] / 1000.0
    notes = ["Time base: the TYPE_ACCELEROMETER time stamps, seconds = unix_ms / 1000 "
             "(not shifted to zero).",
             "Accelerometer: TYPE_ACCELEROMETER (m/s², with gravity)."]
    streams = {key: _stream_on(t, parsed, key, source, notes) for key in ("gyro", "mag")}
    meta = _meta(path, parsed, notes)
    notes.append(f"Skipped {parsed.skipped} lines of other types (WiFi, beacons, rotation "
                 "vector, uncalibrated twins, ...).")
    return make_recording(fmt=NAME, source=source, t=t, acc=acc_table[:, 1:4],
                          gyro=streams["gyro"], mag=streams["mag"], meta=meta, notes=notes,
                          lines=acc_lines)


def sniff(probe: Probe) -> bool:
    """A text file whose first event lines look like ``<digits><TAB>TYPE_...``."""
    if probe.is_dir:
        return False
    for line in probe.head[:200]:
        parts = line.split("\t", 2)
        if line.startswith("#") and len(parts) > 1 and parts[1].startswith("startTime:"):
            return True
        if len(parts) > 1 and parts[0].isdigit() and parts[1].startswith("TYPE_"):
            return True
    return False


def _parse(text: str, source: str) -> _Parsed:
    """Sort the lines of the file by kind, checking the field counts of the kept ones."""
    parsed = _Parsed()
    for no, raw in enumerate(text.split("\n"), start=1):
        line = raw.rstrip("\r")
        if not line.strip():
            continue
        if line.startswith("#"):
            _header_line(line, parsed)
            continue
        parts = line.split("\t", 2)
        if len(parts) < 2:
            raise FormatError("expected 'unix_ms<TAB>TYPE<TAB>values...'", path=source, line=no)
        kind = parts[1].strip()
        values = parts[2].rstrip().split("\t") if len(parts) > 2 else []
        if kind in _SENSORS:
            _check_count(values, (3, 4), kind, source, no)
            parsed.add(_SENSORS[kind], [parts[0], *values[:3]], no)
        elif kind == _WAYPOINT:
            _check_count(values, (2,), kind, source, no)
            parsed.add("waypoint", [parts[0], *values], no)
        else:
            parsed.skipped += 1
    return parsed


def _check_count(values: list[str], allowed: tuple[int, ...], kind: str, source: str,
                 line_no: int) -> None:
    if len(values) not in allowed:
        wanted = " or ".join(str(n) for n in allowed)
        raise FormatError(f"{kind} needs {wanted} values after the type, found {len(values)}",
                          path=source, line=line_no)


def _header_line(line: str, parsed: _Parsed) -> None:
    """``#<TAB>key:value<TAB>key:value...``: sensor descriptions apart, the rest into header."""
    pairs = {}
    for part in line[1:].split("\t"):
        key, sep, value = part.partition(":")
        if sep and key.strip():
            pairs[key.strip()] = value.strip()
    if "type" in pairs:
        parsed.sensor_info.append(pairs)
    else:
        parsed.header.update(pairs)


def _table(parsed: _Parsed, key: str, source: str) -> tuple[FloatArray, IntArray]:
    """The rows of one kind as numbers, and their line numbers."""
    lines = np.array(parsed.line_numbers[key], dtype=np.int64)
    columns = _WAYPOINT_COLUMNS if key == "waypoint" else _SENSOR_COLUMNS
    values = parse_rows(parsed.rows[key], lines, ncols=len(columns), path=source,
                        columns=columns)
    return values, lines


def _stream_on(t: FloatArray, parsed: _Parsed, key: str, source: str,
               notes: list[str]) -> FloatArray | None:
    """Gyroscope or magnetometer interpolated onto the accelerometer's time ``t``."""
    kind, sensor, what = _STREAMS[key]
    if key not in parsed.rows:
        notes.append(f"No {kind} lines: no {sensor}.")
        return None
    table, lines = _table(parsed, key, source)
    return stream_onto(t, sensor, table[:, 0] / 1000.0, table[:, 1:4], what=f"{kind} ({what})",
                       path=source, lines=lines, notes=notes)


def _meta(path: Path, parsed: _Parsed, notes: list[str]) -> dict[str, Any]:
    """Header pairs, waypoints and the reader's declarations."""
    meta: dict[str, Any] = dict(parsed.header)
    meta["sensor_info"] = parsed.sensor_info
    meta["waypoints"] = _waypoints(parsed, str(path), notes)
    meta.update(name=path.stem, placement="hand", mounting="android-flat",
                mag_calibrated=True)
    notes.append("Placement: phone held in the hand, flat, screen up, top pointing forward "
                 "(mounting android-flat), as the competition describes.")
    return meta


def _waypoints(parsed: _Parsed, source: str, notes: list[str]) -> list[list[float]]:
    """``[[t_s, x_m, y_m], ...]`` sorted by time; bad ones dropped with a note
    (:func:`~.validate.clean_waypoints`)."""
    if "waypoint" not in parsed.rows:
        notes.append("No TYPE_WAYPOINT lines: no ground-truth positions.")
        return []
    table, _ = _table(parsed, "waypoint", source)
    table[:, 0] /= 1000.0
    waypoints, dropped = clean_waypoints(table)
    notes.extend(dropped)
    notes.append(f"Waypoints: {len(waypoints)} TYPE_WAYPOINT lines in meta['waypoints'] as "
                 "[t_s, x_m, y_m] (metres on the floor map), sorted by time.")
    return waypoints


FORMAT = FormatSpec(
    name=NAME,
    summary="Microsoft indoor-location 2020 path file: 'unix_ms<TAB>TYPE_...<TAB>values'",
    read=read, sniff=sniff)
