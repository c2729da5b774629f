"""Reader ``mobgap-csv``: the lower-back IMU of the Mobilise-D (mobgap) lab examples.

``*_lowerback_imu.csv``, comma separated, one header line naming the columns::

    t_s,acc_x_g,acc_y_g,acc_z_g,gyr_x_dps,gyr_y_dps,gyr_z_dps,mag_x_uT,mag_y_uT,mag_z_uT,bar_hPa
    0.000000,0.988154,-0.050836,-0.013813,-2.326209,2.967921,-0.916732,-1.756,-15.076,...

Columns are found by name, so any order works; ``t_s`` and ``acc_{x,y,z}_g`` are required,
the gyroscope (``gyr_{x,y,z}_dps``) and magnetometer (``mag_{x,y,z}_uT``) groups are optional
but must be complete. The accelerometer is converted from g to m/s² (times STANDARD_GRAVITY),
the gyroscope from °/s to rad/s; the magnetometer is in µT and *uncalibrated*. The barometer
(``bar_hPa``) and any other column are ignored. Time is ``t_s`` (seconds from the start of
the recording). The sensor sits at the lower back with its x axis pointing up (mounting
``mobgap-lowerback``).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FormatError
from ..samples import STANDARD_GRAVITY, FloatArray, Recording
from .spec import FormatSpec, Probe
from .textio import Table, name_list, numbered_lines, parse_table, read_text, repeated_names
from .validate import make_recording

NAME = "mobgap-csv"
SUFFIX = "_lowerback_imu"
TIME = "t_s"
ACC = ("acc_x_g", "acc_y_g", "acc_z_g")
GYRO = ("gyr_x_dps", "gyr_y_dps", "gyr_z_dps")
MAG = ("mag_x_uT", "mag_y_uT", "mag_z_uT")
BAROMETER = "bar_hPa"
_KNOWN = frozenset((TIME, *ACC, *GYRO, *MAG))


def read(path: Path) -> Recording:
    """Read one ``*_lowerback_imu.csv`` (see the module docstring)."""
    source = str(path)
    lines = numbered_lines(read_text(path))
    header_no, header = lines[0]
    columns = _columns(header, source, header_no)
    table = parse_table(lines[1:], sep=",", ncols=len(columns), path=source)
    notes = ["Time base: the t_s column (seconds from the start of the recording).",
             "Accelerometer: acc_*_g converted from g to m/s² (times 9.80665)."]
    with np.errstate(all="ignore"):
        acc = _group(table, columns, ACC) * STANDARD_GRAVITY
        gyro = _optional(table, columns, GYRO, scale=math.pi / 180.0, sensor="gyroscope",
                         note="Gyroscope: gyr_*_dps converted from °/s to rad/s.",
                         notes=notes)
        mag = _optional(table, columns, MAG, scale=1.0, sensor="magnetometer",
                        note="Magnetometer: mag_*_uT in µT, uncalibrated (hard- and "
                        "soft-iron effects not removed).", notes=notes)
    if BAROMETER in columns:
        notes.append(f"Ignored the barometer column {BAROMETER}: pressure is not used.")
    ignored = [name for name in columns if name not in _KNOWN and name != BAROMETER]
    if ignored:
        notes.append(f"Ignored the unknown columns {name_list(ignored, most=len(ignored))}.")
    meta: dict[str, Any] = {"name": path.stem.removesuffix(SUFFIX), "placement": "lower-back",
                            "mounting": "mobgap-lowerback"}
    if mag is not None:
        meta["mag_calibrated"] = False
    notes.append("Placement: lower back, sensor x axis pointing up (mounting mobgap-lowerback).")
    return make_recording(fmt=NAME, source=source, t=table.values[:, columns.index(TIME)],
                          acc=acc, gyro=gyro, mag=mag, meta=meta, notes=notes,
                          lines=table.lines)


def sniff(probe: Probe) -> bool:
    """A CSV whose header names ``t_s`` and ``acc_x_g``."""
    line = None if probe.is_dir else probe.first_content_line(comment=None)
    if line is None:
        return False
    names = {name.strip() for name in line.split(",")}
    return TIME in names and ACC[0] in names


def _columns(header: str, source: str, line_no: int) -> list[str]:
    """The header's column names; FormatError on duplicates or missing required ones."""
    names = [name.strip() for name in header.split(",")]
    duplicates = repeated_names(names)
    if duplicates:
        raise FormatError(f"repeated column names: {name_list(duplicates)}", path=source,
                          line=line_no)
    missing = [name for name in (TIME, *ACC) if name not in names]
    if missing:
        raise FormatError(f"the header lacks the columns {', '.join(missing)} (found: "
                          f"{name_list(names)})", path=source, line=line_no)
    for group in (GYRO, MAG):
        present = [name for name in group if name in names]
        if present and len(present) < 3:
            absent = [name for name in group if name not in names]
            raise FormatError(f"incomplete sensor columns: {', '.join(absent)} missing",
                              path=source, line=line_no)
    return names


def _group(table: Table, columns: list[str], group: tuple[str, ...]) -> FloatArray:
    return table.values[:, [columns.index(name) for name in group]]


def _optional(table: Table, columns: list[str], group: tuple[str, ...], *, scale: float,
              sensor: str, note: str, notes: list[str]) -> FloatArray | None:
    """A sensor group scaled to SI units, or None (with a note) when its columns are absent."""
    if group[0] not in columns:
        notes.append(f"No {', '.join(group)} columns: no {sensor}.")
        return None
    notes.append(note)
    return _group(table, columns, group) * scale


FORMAT = FormatSpec(
    name=NAME,
    summary="Mobilise-D lower-back IMU CSV with header 't_s,acc_x_g,...,gyr_x_dps,...'",
    read=read, sniff=sniff)
