"""Reader ``tyrex-dir``: a recording folder of the Tyrex attitude benchmark (Nexus 5 in a pocket).

A folder such as ``Guillaume_Nexus5_Dist_FrontPocket/`` holding space-separated text files,
one sample a line, time in seconds of the phone's clock first:

``accelerometer.txt``           ``t ax ay az`` (m/s², with gravity, about 200 Hz): the time base
``gyroscope-calibrated.txt``    ``t gx gy gz`` (rad/s), preferred when present
``gyroscope.txt``               ``t gx gy gz bx by bz``: Android's *uncalibrated* gyroscope,
                                raw rate then drift bias; read as raw - bias
``magnetometer-calibrated.txt`` ``t mx my mz`` (µT), preferred
``magnetometer.txt``            ``t mx my mz bx by bz``: raw field then hard-iron bias (µT);
                                read as raw - bias when the calibrated file is missing
``record.properties``           ``key = value`` lines (``[Section]`` lines skipped) -> meta
``timeAlignment.txt``           one number, seconds to add to the phone's time stamps to
                                reach motion-capture time -> ``meta["time_alignment_s"]``

Why raw - bias: in ``calib_mag_Nexus5_d1`` (which has both files) the first three values of
``gyroscope.txt`` minus its last three equal ``gyroscope-calibrated.txt`` to 1e-6 rad/s,
while the first three alone are off by the bias (0.07 rad/s on z); likewise for the
magnetometer. So raw - bias *is* Android's calibrated stream.

The gyroscope and magnetometer are interpolated onto the accelerometer's time stamps
(``samples.resample_onto``; outside their span the nearest value is held). Either the folder
or a file in it may be given. ``rotation-vector.txt`` (Android's fused attitude) and
``mocap.csv`` (ground truth) are not read. Placement comes from the folder name
(FrontPocket, BackPocket); the phone's orientation in the pocket is unknown.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FormatError
from ..samples import FloatArray, Recording
from .naming import name_tokens, placement_from_name, placement_note
from .spec import FormatSpec, Probe, is_number
from .textio import Table, numbered_lines, parse_table, read_text
from .validate import make_recording, no_usable, optional_stream_onto

NAME = "tyrex-dir"
ACC_FILE = "accelerometer.txt"
PROPERTIES_FILE = "record.properties"
ALIGNMENT_FILE = "timeAlignment.txt"


@dataclass(frozen=True)
class _Source:
    """One file a sensor stream may come from, in order of preference."""

    file: str
    with_bias: bool  # 7 columns: t, x, y, z, then the bias to subtract
    description: str


_GYRO_SOURCES = (
    _Source("gyroscope-calibrated.txt", False, "Android's bias-corrected stream, rad/s"),
    _Source("gyroscope.txt", True, "Android's uncalibrated stream; used raw - bias, which "
            "equals the calibrated stream, rad/s"),
)
_MAG_SOURCES = (
    _Source("magnetometer-calibrated.txt", False, "Android's calibrated stream, µT"),
    _Source("magnetometer.txt", True, "raw field; used raw - hard-iron bias, which equals "
            "the calibrated stream, µT"),
)


def read(path: Path) -> Recording:
    """Read a recording folder (or the folder of the file given); see the module docstring."""
    folder = path if path.is_dir() else path.parent
    acc_file = folder / ACC_FILE
    if not acc_file.is_file():
        raise FormatError(f"the folder holds no {ACC_FILE}", path=str(folder))
    acc = _load(acc_file, with_bias=False)
    t = acc.values[:, 0]
    notes = [f"Time base: the {ACC_FILE} time stamps (seconds, phone clock; not shifted to "
             "zero).", f"Accelerometer: {ACC_FILE} (m/s², with gravity)."]
    gyro = _stream(folder, t, _GYRO_SOURCES, "gyroscope", notes)
    mag = _stream(folder, t, _MAG_SOURCES, "magnetometer", notes)
    meta = _meta(folder, notes)
    if mag is not None:
        meta["mag_calibrated"] = True
    notes.append("Not read: rotation-vector.txt (Android's fused attitude) and mocap.csv "
                 "(ground truth).")
    return make_recording(fmt=NAME, source=str(path), t=t, acc=acc.values[:, 1:4], gyro=gyro,
                          mag=mag, meta=meta, notes=notes, lines=acc.lines)


def sniff(probe: Probe) -> bool:
    """A folder holding ``accelerometer.txt``, or a ``.txt`` of space-separated numbers in one."""
    if ACC_FILE not in probe.folder_names:
        return False
    if probe.is_dir:
        return True
    line = probe.first_content_line(comment=None)
    return (probe.path.suffix == ".txt" and line is not None
            and all(is_number(field) for field in line.split()))


def _load(file: Path, *, with_bias: bool) -> Table:
    """A whitespace-separated table of 4 (or, with the bias, 7) numbers a line."""
    return parse_table(numbered_lines(read_text(file)), sep=None, ncols=7 if with_bias else 4,
                       path=str(file))


def _stream(folder: Path, t: FloatArray, sources: tuple[_Source, ...], sensor: str,
            notes: list[str]) -> FloatArray | None:
    """The first present and usable source of a sensor, in its calibrated form, on the time
    base ``t``; one that is empty or left out (see ``optional_stream_onto``) gives way to
    the next."""
    present = [s for s in sources if (folder / s.file).is_file()]
    if not present:
        names = " or ".join(s.file for s in sources)
        notes.append(f"No {names}: no {sensor}.")
        return None
    for source in present:
        what = f"{source.file} ({source.description})"
        if (folder / source.file).stat().st_size == 0:
            notes.append(f"{sensor.capitalize()}: {what} is empty; left out.")
            continue
        table = _load(folder / source.file, with_bias=source.with_bias)
        values = table.values[:, 1:4]
        if source.with_bias:
            with np.errstate(all="ignore"):
                values = values - table.values[:, 4:7]
        stream = optional_stream_onto(t, sensor, table.values[:, 0], values, what=what,
                                      path=str(folder / source.file), lines=table.lines,
                                      notes=notes)
        if stream is not None:
            return stream
    no_usable(sensor, notes)
    return None


def _meta(folder: Path, notes: list[str]) -> dict[str, Any]:
    """record.properties, the time alignment, and what the folder name says."""
    meta: dict[str, Any] = _properties(folder / PROPERTIES_FILE)
    alignment = _time_alignment(folder / ALIGNMENT_FILE)
    if alignment is None:
        notes.append(f"No {ALIGNMENT_FILE}: meta has no time_alignment_s.")
    else:
        meta["time_alignment_s"] = alignment
        notes.append(f"time_alignment_s = {alignment:g} s from {ALIGNMENT_FILE}: add it to "
                     "the time stamps to reach motion-capture time.")
    tokens = name_tokens(folder.name)
    if "Dist" in tokens or "NoDist" in tokens:
        meta["magnetic_disturbance"] = "Dist" in tokens
    meta.update(name=folder.name, placement=placement_from_name(folder.name),
                mounting="unknown")
    notes.append(f"{placement_note(meta['placement'], folder.name)}; the phone's "
                 "orientation on the body is unknown (mounting 'unknown').")
    return meta


def _properties(file: Path) -> dict[str, Any]:
    """``key = value`` pairs of a properties file (missing or unreadable: none)."""
    try:
        text = file.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return {}
    pairs: dict[str, Any] = {}
    for line in text.splitlines():
        key, sep, value = line.partition("=")
        if sep and key.strip() and not line.lstrip().startswith(("#", "[")):
            pairs[key.strip()] = value.strip()
    return pairs


def _time_alignment(file: Path) -> float | None:
    """The one number in ``timeAlignment.txt``, or None when the file is absent."""
    if not file.is_file():
        return None
    lines = numbered_lines(read_text(file))
    no, line = lines[0]
    try:
        value = float(line)
    except ValueError:
        raise FormatError(f"expected one number of seconds, found {line.strip()[:30]!r}",
                          path=str(file), line=no) from None
    if not np.isfinite(value):
        raise FormatError("the time alignment is not a finite number", path=str(file), line=no)
    return value


FORMAT = FormatSpec(
    name=NAME,
    summary="Tyrex benchmark folder with accelerometer.txt, gyroscope.txt, magnetometer*.txt",
    read=read, sniff=sniff)
