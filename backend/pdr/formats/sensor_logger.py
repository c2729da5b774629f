"""Reader ``sensor-logger``: a CSV export of the Sensor Logger app (Android and iOS).

An export is a folder (zipped) of one file per sensor, comma separated, each with a header
line naming its columns; the vector sensors write theirs in the order ``z, y, x``::

    time,seconds_elapsed,z,y,x
    1700000000000000000,0,9.79,0.11,0.21

``time`` is the Unix time in nanoseconds and ``seconds_elapsed`` the seconds since the
recording started, the time base here (``time`` when it is missing). Columns are found by
name. The files read:

``TotalAcceleration.csv``  acceleration with gravity: the time base
``Accelerometer.csv``      acceleration *without* gravity on both platforms; used with
                           ``Gravity.csv`` added (interpolated onto it) when there is no
                           ``TotalAcceleration.csv``, or alone if it turns out to hold
                           gravity (a median magnitude near 1 g)
``Gyroscope.csv``          rad/s
``Magnetometer.csv``       µT, calibrated by the phone (else ``MagnetometerUncalibrated.csv``)
``Metadata.csv``           one row under a header (``platform``, ``device name`` …) ->
                           ``meta["device"]``, and ``meta["platform"]``

Units: the app's "standardise units and frames" option writes m/s² in Android's axes on
both platforms. Without it an iPhone writes accelerations in g, and Core Motion's sign
(flat, screen up, z reads −1 g where Android reads +9.8 m/s²): a median magnitude near 1
means g, converted to m/s², and negated when the platform is iOS. The phone's orientation
on the body is not recorded (mounting ``unknown``).
"""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FormatError
from ..samples import STANDARD_GRAVITY, FloatArray, Recording
from .header_csv import HeaderTable, first_line, header_names, read_header_csv
from .naming import placement_from_name, placement_note
from .spec import FormatSpec, Probe
from .validate import make_recording, stream_onto

NAME = "sensor-logger"
TOTAL_FILE, USER_FILE, GRAVITY_FILE = "TotalAcceleration.csv", "Accelerometer.csv", "Gravity.csv"
GYRO_FILE = "Gyroscope.csv"
MAG_FILES = ("Magnetometer.csv", "MagnetometerUncalibrated.csv")
METADATA_FILE = "Metadata.csv"
ELAPSED, UNIX_NS = "seconds_elapsed", "time"
#: A median acceleration magnitude in this range (in the file's unit) is gravity in g.
G_UNITS = (0.5, 2.0)
#: ... and in this range (m/s²) an accelerometer file that holds gravity.
WITH_GRAVITY_MS2 = (6.0, 14.0)
#: Most metadata entries kept, and the longest name or value.
META_ENTRIES, META_VALUE_CHARS = 30, 100


def read(path: Path) -> Recording:
    """Read an export folder (or a file of one); see the module docstring."""
    folder = path if path.is_dir() else path.parent
    device = _metadata(folder / METADATA_FILE)
    platform = device.get("platform") or None
    notes: list[str] = []
    acc_table, acc = _acceleration(folder, notes)
    t = _time(acc_table)
    column = ELAPSED if acc_table.find(ELAPSED) is not None else f"{UNIX_NS} (ns)"
    notes.insert(0, f"Time base: the {column} column of {acc_table.path.name} (seconds"
                 + (" since the recording started)." if column == ELAPSED else ")."))
    acc = _in_ms2(acc, platform, notes)
    gyro = _stream(folder, (GYRO_FILE,), t, "gyroscope", "rad/s", notes)
    mag = _stream(folder, MAG_FILES, t, "magnetometer", "µT", notes)
    meta: dict[str, Any] = {"name": folder.name, "placement": placement_from_name(folder.name),
                            "mounting": "unknown"}
    if platform:
        meta["platform"] = platform
    if device:
        meta["device"] = device
        notes.append(f"Device: {METADATA_FILE} ({len(device)} entries, in meta['device']).")
    if mag is not None:
        meta["mag_calibrated"] = (folder / MAG_FILES[0]).is_file()
    notes.append(f"{placement_note(meta['placement'], folder.name)}; the phone's orientation "
                 "on the body is not recorded (mounting 'unknown').")
    return make_recording(fmt=NAME, source=str(path), t=t, acc=acc, gyro=gyro, mag=mag,
                          meta=meta, notes=notes, lines=acc_table.table.lines)


def sniff(probe: Probe) -> bool:
    """A folder whose acceleration file has Sensor Logger's header, or such a file in a
    folder holding one."""
    if probe.is_dir:
        return any(name in probe.folder_names and _is_logger_header(
            first_line(probe.path / name)) for name in (TOTAL_FILE, USER_FILE))
    return _is_logger_header(probe.first_content_line(comment=None)) and bool(
        {TOTAL_FILE, USER_FILE} & probe.folder_names)


def _is_logger_header(line: str | None) -> bool:
    if line is None:
        return False
    names = {name.lower() for name in header_names(line)}
    return {UNIX_NS, ELAPSED} <= names and {"x", "y", "z"} <= names


def _acceleration(folder: Path, notes: list[str]) -> tuple[HeaderTable, FloatArray]:
    """The acceleration with gravity and the table whose rows are the time base."""
    if (folder / TOTAL_FILE).is_file():
        table = read_header_csv(folder / TOTAL_FILE)
        notes.append(f"Accelerometer: {TOTAL_FILE} (with gravity); its rows are the time base.")
        return table, _xyz(table)
    if not (folder / USER_FILE).is_file():
        raise FormatError(f"the folder holds neither {TOTAL_FILE} nor {USER_FILE}",
                          path=str(folder))
    table = read_header_csv(folder / USER_FILE)
    acc = _xyz(table)
    if (folder / GRAVITY_FILE).is_file():
        gravity = _on(_time(table), folder / GRAVITY_FILE, "gravity", GRAVITY_FILE, notes)
        notes.append(f"Accelerometer: {USER_FILE} (without gravity) plus {GRAVITY_FILE}; "
                     f"the rows of {USER_FILE} are the time base.")
        with np.errstate(all="ignore"):
            return table, acc + gravity
    magnitude = _median_magnitude(acc)
    if not (G_UNITS[0] <= magnitude <= G_UNITS[1]
            or WITH_GRAVITY_MS2[0] <= magnitude <= WITH_GRAVITY_MS2[1]):
        raise FormatError(f"{USER_FILE} holds the acceleration without gravity (median "
                          f"magnitude {magnitude:.2g}) and the folder has no {TOTAL_FILE} or "
                          f"{GRAVITY_FILE}: the pipeline needs gravity to find the vertical; "
                          "record Total Acceleration or Gravity too",
                          path=str(folder / USER_FILE))
    notes.append(f"Accelerometer: {USER_FILE}, which holds gravity (median magnitude "
                 f"{magnitude:.3g}); its rows are the time base.")
    return table, acc


def _time(table: HeaderTable) -> FloatArray:
    """Seconds: ``seconds_elapsed``, else ``time`` (ns) in seconds."""
    elapsed = table.find(ELAPSED)
    if elapsed is not None:
        return table.columns([elapsed])[:, 0]
    unix = table.find(UNIX_NS)
    if unix is None:
        raise FormatError(f"no {ELAPSED!r} or {UNIX_NS!r} column in the header",
                          path=str(table.path))
    seconds: FloatArray = table.columns([unix])[:, 0] * 1e-9
    return seconds


def _xyz(table: HeaderTable) -> FloatArray:
    """The ``x``, ``y``, ``z`` columns, in that order; FormatError when one is missing."""
    indices = [table.find(axis) for axis in "xyz"]
    missing = [axis for axis, index in zip("xyz", indices, strict=True) if index is None]
    if missing:
        raise FormatError(f"no {', '.join(missing)} column in the header", path=str(table.path))
    return table.columns([i for i in indices if i is not None])


def _on(t: FloatArray, file: Path, label: str, what: str, notes: list[str]) -> FloatArray:
    """The x, y, z of ``file`` on the time base ``t``."""
    table = read_header_csv(file)
    return stream_onto(t, label, _time(table), _xyz(table), what=what, path=str(file),
                       lines=table.table.lines, notes=notes)


def _stream(folder: Path, files: tuple[str, ...], t: FloatArray, label: str, unit: str,
            notes: list[str]) -> FloatArray | None:
    """The first of ``files`` present, on the time base ``t``; None (and a note) if none is."""
    file = next((folder / name for name in files if (folder / name).is_file()), None)
    if file is None:
        notes.append(f"No {' or '.join(files)}: no {label}.")
        return None
    return _on(t, file, label, f"{file.name} ({unit})", notes)


def _median_magnitude(acc: FloatArray) -> float:
    with np.errstate(all="ignore"):
        norms = np.linalg.norm(acc, axis=1)
    finite = norms[np.isfinite(norms)]
    return float(np.median(finite)) if len(finite) else float("nan")


def _in_ms2(acc: FloatArray, platform: str | None, notes: list[str]) -> FloatArray:
    """The acceleration in m/s² and Android's sign (see the module docstring)."""
    magnitude = _median_magnitude(acc)
    if not G_UNITS[0] <= magnitude <= G_UNITS[1]:
        return acc
    ios = (platform or "").lower() == "ios"
    notes.append(f"The acceleration is in g (median magnitude {magnitude:.3g}): converted to "
                 "m/s²" + (", and negated (an iPhone's Core Motion sign; platform ios in "
                           f"{METADATA_FILE})." if ios else "."))
    with np.errstate(all="ignore"):
        scaled: FloatArray = acc * (-STANDARD_GRAVITY if ios else STANDARD_GRAVITY)
    return scaled


def _metadata(file: Path) -> dict[str, str]:
    """The row of ``Metadata.csv`` by its header's names, in lower case (absent or
    unreadable: none)."""
    try:
        text = file.read_text(encoding="utf-8-sig", errors="replace")
    except OSError:
        return {}
    rows = list(csv.reader(io.StringIO(text)))
    if len(rows) < 2:
        return {}
    pairs = zip(rows[0][:META_ENTRIES], rows[1], strict=False)
    return {name.strip().lower()[:META_VALUE_CHARS]: value.strip()[:META_VALUE_CHARS]
            for name, value in pairs if name.strip()}


FORMAT = FormatSpec(
    name=NAME,
    summary="Sensor Logger CSV export: TotalAcceleration.csv (or Accelerometer.csv and "
    "Gravity.csv) with time,seconds_elapsed,z,y,x; optional Gyroscope.csv, Magnetometer.csv",
    read=read, sniff=sniff)
