"""Reader ``sensor-logger``: a CSV export of the Sensor Logger app (Android and iOS).

An export is a folder (zipped) of one file per sensor, comma separated, each with a header
line naming its columns; the vector sensors write theirs in the order ``z, y, x``::

    time,seconds_elapsed,z,y,x
    1700000000000000000,0,9.79,0.11,0.21

``time`` is the Unix time in nanoseconds and ``seconds_elapsed`` the seconds since the
recording started, the time base here (``time`` when it is missing). Columns are found by
name. The files read:

``TotalAcceleration.csv``  acceleration with gravity: the time base
``Accelerometer.csv``      acceleration *without* gravity (an iPhone writes only this and
                           ``Gravity.csv``); used with ``Gravity.csv`` added (interpolated
                           onto it) when there is no ``TotalAcceleration.csv``, or alone if
                           it turns out to hold gravity (some Android phones)
``Gyroscope.csv``          rad/s
``Magnetometer.csv``       µT, calibrated by the phone (else ``MagnetometerUncalibrated.csv``)
``Metadata.csv``           one row under a header (``platform``, ``device name`` …) ->
                           ``meta["device"]``, and ``meta["platform"]``

Units are m/s², rad/s and µT on both platforms. Axes: x right, y up the screen, z out of
it on both, but an iPhone's accelerations and gravity carry Core Motion's sign (flat,
screen up, gravity reads −z where Android reads +z), unless the app's "standardise units
and frames" option was on. So on iOS (``platform`` in ``Metadata.csv``) the acceleration
is negated, as the app's default export needs, except when ``Metadata.csv`` has a column
naming that option with a true value. Files are found by name in any case
(``metadata.csv`` too). The phone's orientation on the body is not recorded (mounting
``unknown``).
"""

from __future__ import annotations

import csv
import io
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
    write_export,
)
from .naming import placement_from_name, placement_note
from .spec import FormatSpec, Probe
from .validate import make_recording, no_usable, optional_stream_onto, stream_onto

NAME = "sensor-logger"
TOTAL_FILE, USER_FILE, GRAVITY_FILE = "TotalAcceleration.csv", "Accelerometer.csv", "Gravity.csv"
GYRO_FILE = "Gyroscope.csv"
MAG_FILES = ("Magnetometer.csv", "MagnetometerUncalibrated.csv")
METADATA_FILE = "Metadata.csv"
ELAPSED, UNIX_NS = "seconds_elapsed", "time"
#: A median magnitude in this range (m/s²): an accelerometer file that holds gravity.
WITH_GRAVITY_MS2 = (6.0, 14.0)
#: Most metadata entries kept, and the longest name or value.
META_ENTRIES, META_VALUE_CHARS = 30, 100


def read(path: Path) -> Recording:
    """Read an export folder (or a file of one); see the module docstring."""
    files = ExportFolder(path if path.is_dir() else path.parent)
    folder = files.path
    device = _metadata(files.get(METADATA_FILE))
    platform = device.get("platform") or None
    notes: list[str] = []
    acc_table, t, acc = _acceleration(files, notes)
    since = " since the recording started" if acc_table.find(ELAPSED) is not None else ""
    column = ELAPSED if since else f"{UNIX_NS} (ns)"
    notes.insert(0, f"Time base: the {column} column of {acc_table.path.name} "
                 f"(seconds{since}).")
    acc = _android_sign(acc, device, notes)
    gyro = _stream(files, (GYRO_FILE,), t, "gyroscope", "rad/s", notes)
    mag = _stream(files, MAG_FILES, t, "magnetometer", "µT", notes)
    meta: dict[str, Any] = {"name": folder.name, "placement": placement_from_name(folder.name),
                            "mounting": "unknown"}
    if platform:
        meta["platform"] = platform
    if device:
        meta["device"] = device
        notes.append(f"Device: {METADATA_FILE} ({len(device)} entries, in meta['device']).")
    if mag is not None:
        meta["mag_calibrated"] = files.get(MAG_FILES[0]) is not None
    notes.append(f"{placement_note(meta['placement'], folder.name)}; the phone's orientation "
                 "on the body is not recorded (mounting 'unknown').")
    return make_recording(fmt=NAME, source=str(path), t=t, acc=acc, gyro=gyro, mag=mag,
                          meta=meta, notes=notes, lines=acc_table.table.lines)


def sniff(probe: Probe) -> bool:
    """A folder whose acceleration file has Sensor Logger's header, or such a file in a
    folder holding one."""
    files = ExportFolder(probe.path if probe.is_dir else probe.path.parent)
    acc_files = [f for f in map(files.get, (TOTAL_FILE, USER_FILE)) if f is not None]
    if probe.is_dir:
        return any(_is_logger_header(files.header(file)) for file in acc_files)
    return _is_logger_header(header_names(probe.first_content_line(comment=None) or "")) \
        and bool(acc_files)


def _is_logger_header(names: tuple[str, ...]) -> bool:
    lowered = {name.lower() for name in names}
    return {UNIX_NS, ELAPSED} <= lowered and {"x", "y", "z"} <= lowered


def _acceleration(files: ExportFolder, notes: list[str]
                  ) -> tuple[HeaderTable, FloatArray, FloatArray]:
    """The table whose rows are the time base, its time and the acceleration with gravity."""
    total, user, gravity_file = (files.get(n) for n in (TOTAL_FILE, USER_FILE, GRAVITY_FILE))
    if total is not None:
        table = read_header_csv(total)
        notes.append(f"Accelerometer: {total.name} (with gravity); its rows are the time base.")
        return table, _time(table), _xyz(table)
    if user is None:
        raise FormatError(f"the folder holds neither {TOTAL_FILE} nor {USER_FILE}",
                          path=str(files.path))
    table = read_header_csv(user)
    t, acc = _time(table), _xyz(table)
    if gravity_file is not None:
        gravity = _on(t, gravity_file, "gravity", gravity_file.name, notes)
        notes.append(f"Accelerometer: {USER_FILE} (without gravity) plus {GRAVITY_FILE}; "
                     f"the rows of {USER_FILE} are the time base.")
        with np.errstate(all="ignore"):
            return table, t, acc + gravity
    magnitude = _median_magnitude(acc)
    if not WITH_GRAVITY_MS2[0] <= magnitude <= WITH_GRAVITY_MS2[1]:
        raise FormatError(f"{USER_FILE} holds the acceleration without gravity (median "
                          f"magnitude {magnitude:.2g} m/s²) and the folder has no {TOTAL_FILE} or "
                          f"{GRAVITY_FILE}: the pipeline needs gravity to find the vertical; "
                          "record Total Acceleration or Gravity too", path=str(user))
    notes.append(f"Accelerometer: {USER_FILE}, which holds gravity (median magnitude "
                 f"{magnitude:.3g} m/s²); its rows are the time base.")
    return table, t, acc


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


def _stream(files: ExportFolder, names: tuple[str, ...], t: FloatArray, label: str, unit: str,
            notes: list[str]) -> FloatArray | None:
    """The first of ``names`` present and usable, on the time base ``t``; one that is empty or
    left out (see ``optional_stream_onto``) gives way to the next; None (and a note) if
    none is present."""
    present = [f for f in map(files.get, names) if f is not None]
    if not present:
        notes.append(f"No {' or '.join(names)}: no {label}.")
        return None
    for file in present:
        what = f"{file.name} ({unit})"
        if file.stat().st_size == 0:
            notes.append(f"{label.capitalize()}: {what} is empty; left out.")
            continue
        table = read_header_csv(file, rows_needed=False)
        stream = optional_stream_onto(t, label, _time(table), _xyz(table), what=what,
                                      path=str(file), lines=table.table.lines, notes=notes)
        if stream is not None:
            return stream
    no_usable(label, notes)
    return None


def _median_magnitude(acc: FloatArray) -> float:
    with np.errstate(all="ignore"):
        norms = np.linalg.norm(acc, axis=1)
    finite = norms[np.isfinite(norms)]
    return float(np.median(finite)) if len(finite) else float("nan")


def _android_sign(acc: FloatArray, device: dict[str, str], notes: list[str]) -> FloatArray:
    """The acceleration in Android's sign: an iPhone's negated unless the export says it
    was standardised (see the module docstring)."""
    if device.get("platform", "").lower() != "ios":
        return acc
    standardised = next((key for key, value in device.items() if "standard" in key
                         and value.strip().lower() in ("true", "1", "yes", "on")), None)
    if standardised is not None:
        notes.append(f"iPhone export with {standardised!r} on: already in Android's axes.")
        return acc
    notes.append(f"iPhone export ({METADATA_FILE} says platform iOS): the acceleration is "
                 "negated into Android's sign (Core Motion's is the opposite), as the app's "
                 "default export needs; an export made with 'Standardise Units & Frames' "
                 "would be mirrored by this.")
    with np.errstate(all="ignore"):
        flipped: FloatArray = -acc
    return flipped


def _metadata(file: Path | None) -> dict[str, str]:
    """The row of ``Metadata.csv`` by its header's names, in lower case (absent or
    unreadable: none)."""
    if file is None:
        return {}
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


#: The Unix time (s) a written export's ``time`` column counts from.
WRITTEN_EPOCH_S = 1_700_000_000


def write_sensor_logger(recording: Recording, folder: Path) -> None:
    """Write ``recording`` as an Android Sensor Logger export folder: ``TotalAcceleration``,
    ``Gyroscope`` and ``Magnetometer.csv`` (those it has) in the app's ``z, y, x`` order,
    ``time`` counted from :data:`WRITTEN_EPOCH_S`, and ``Metadata.csv``. Numbers are written
    with ``repr``, so reading back is exact (``seconds_elapsed`` is the time base)."""
    unix_ns = np.round((WRITTEN_EPOCH_S + recording.t) * 1e9).astype(np.int64).tolist()
    files = {METADATA_FILE: ["version,device name,platform", "3,pdr,android"]}
    for name, values in ((TOTAL_FILE, recording.acc), (GYRO_FILE, recording.gyro),
                         (MAG_FILES[0], recording.mag)):
        if values is not None:
            files[name] = [f"{UNIX_NS},{ELAPSED},z,y,x", *(
                f"{ns},{t!r},{z!r},{y!r},{x!r}" for ns, t, (x, y, z)
                in zip(unix_ns, recording.t.tolist(), values.tolist(), strict=True))]
    write_export(folder, files)


FORMAT = FormatSpec(
    name=NAME,
    summary="Sensor Logger CSV export: TotalAcceleration.csv (or Accelerometer.csv and "
    "Gravity.csv) with time,seconds_elapsed,z,y,x; optional Gyroscope.csv, Magnetometer.csv",
    read=read, sniff=sniff)
