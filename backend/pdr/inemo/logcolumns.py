"""Columns of the iNEMO Suite GUI log: the names this project writes, and how headers map.

formats §2: no specification is public. The evidence: one header line, then comma-separated
rows of time (ms), acceleration x/y/z (mg), angular rate x/y/z (dps), then (expected but
unconfirmed) magnetometer, pressure and temperature. So:

* :data:`WRITE_COLUMNS` is the header this project writes, e.g. ``Time[ms],AccX[mg],...``;
* :func:`map_header_field` maps any header field to a :class:`Column` by its name (``AccX``,
  ``acc_x_mg``, ``Accelerometer X (mg)``, ``gx``, ``Gyro Yaw``, ``Time``, ``Pressure``...)
  and its unit when one is written (``[mg]``, ``(dps)``, a trailing ``_uT``);
* :data:`POSITIONAL_ROLES` is the order assumed when there is no header.

Default units (formats §2 and §1): time ms, acceleration mg, angular rate dps, magnetic
field mGauss, pressure 0.1 mbar, temperature 0.1 °C.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from . import units

#: Roles of columns: vector sensors take an axis, the others none.
VECTOR_ROLES = ("acc", "gyro", "mag")
SCALAR_ROLES = ("time", "pressure", "temperature", "counter")
AXES = ("x", "y", "z")

#: Unit tables per role (SI factor per unit key, see :func:`pdr.inemo.units.unit_key`).
UNIT_TABLES: dict[str, dict[str, float]] = {
    "time": units.TIME_UNITS, "acc": units.ACC_UNITS, "gyro": units.GYRO_UNITS,
    "mag": units.MAG_UNITS, "pressure": units.PRESSURE_UNITS,
    "temperature": units.TEMPERATURE_UNITS, "counter": {"": 1.0},
}
#: Default unit of each role when the header gives none (formats §2, brief of issue 3).
DEFAULT_UNITS: dict[str, str] = {"time": "ms", "acc": "mg", "gyro": "dps", "mag": "mgauss",
                                 "pressure": "0.1mbar", "temperature": "0.1c", "counter": ""}
#: How units are written in the project's headers.
UNIT_LABELS: dict[str, str] = {"time": "ms", "acc": "mg", "gyro": "dps", "mag": "mGauss",
                               "pressure": "0.1mbar", "temperature": "0.1C"}
_WRITE_NAMES = {"time": "Time", "acc": "Acc", "gyro": "Gyro", "mag": "Mag",
                "pressure": "Pressure", "temperature": "Temperature"}

_STEMS: dict[str, frozenset[str]] = {
    "acc": frozenset({"a", "acc", "accel", "accelerometer", "acceleration", "accelerations"}),
    "gyro": frozenset({"g", "gyr", "gyro", "gyroscope", "w", "omega", "angularrate",
                       "angrate", "rate", "angularvelocity"}),
    "mag": frozenset({"m", "mag", "magn", "magnetometer", "magnetic", "magneticfield",
                      "compass", "h"}),
}
_SCALARS: dict[str, frozenset[str]] = {
    "time": frozenset({"t", "time", "timestamp", "sampletimestamp", "ms", "millis",
                       "timems", "tms", "elapsed"}),
    "pressure": frozenset({"p", "press", "pressure", "baro", "barometer", "bar"}),
    "temperature": frozenset({"temp", "temperature", "tmp", "degc"}),
    "counter": frozenset({"n", "counter", "count", "sample", "samples", "samplecounter",
                          "framecounter", "index", "idx", "nsample", "sampleno"}),
}
_ANGLE_AXES = (("roll", "x"), ("pitch", "y"), ("yaw", "z"))
_BRACKET_UNIT = re.compile(r"^(.*?)\s*[\[(<{]\s*([^\])>}]*)\s*[\])>}]\s*$")
_TOKEN_SPLIT = re.compile(r"[\s_\-.:]+")


@dataclass(frozen=True)
class Column:
    """What a column holds: a role (``acc``...), an axis for vectors, and its unit key
    (``None`` when the header did not say)."""

    role: str
    axis: str | None = None
    unit: str | None = None

    @property
    def key(self) -> str:
        """``acc_x``, ``time``..."""
        return f"{self.role}_{self.axis}" if self.axis else self.role


#: Column order assumed without a header (formats §2): time, acc, gyro, mag, p, T.
POSITIONAL_ROLES: tuple[Column, ...] = (
    Column("time"), *(Column("acc", a) for a in AXES), *(Column("gyro", a) for a in AXES),
    *(Column("mag", a) for a in AXES), Column("pressure"), Column("temperature"))


def write_columns(roles: tuple[str, ...]) -> list[str]:
    """Header names this project writes for the given roles, e.g. ``AccX[mg]``."""
    names: list[str] = []
    for role in roles:
        label, unit = _WRITE_NAMES[role], UNIT_LABELS[role]
        if role in VECTOR_ROLES:
            names.extend(f"{label}{axis.upper()}[{unit}]" for axis in AXES)
        else:
            names.append(f"{label}[{unit}]")
    return names


#: The full header of a calibrated-mode log written by this project.
WRITE_COLUMNS = tuple(write_columns(("time", "acc", "gyro", "mag", "pressure", "temperature")))


def map_header_field(field: str) -> Column | None:
    """The column a header field names, or None when it cannot be mapped."""
    text, unit = _split_unit(field)
    tokens = [tok for tok in _TOKEN_SPLIT.split(text.strip().lower()) if tok]
    if len(tokens) >= 2 and _is_unit(tokens[-1]) and unit is None:
        unit = units.unit_key(tokens.pop())
    name = re.sub(r"[^a-z0-9]", "", "".join(tokens))
    if not name:
        return None
    column = _scalar(name) or _vector(name)
    if column is None:
        return None
    if unit is not None and unit not in UNIT_TABLES[column.role]:
        return Column(column.role, column.axis, "?" + unit)
    return Column(column.role, column.axis, unit)


def _split_unit(field: str) -> tuple[str, str | None]:
    match = _BRACKET_UNIT.match(field.strip())
    if match:
        return match.group(1), units.unit_key(match.group(2))
    return field, None


def _is_unit(token: str) -> bool:
    key = units.unit_key(token)
    return any(key in table for role, table in UNIT_TABLES.items() if role != "counter")


def _scalar(name: str) -> Column | None:
    for role, names in _SCALARS.items():
        if name in names:
            return Column(role)
    return None


def _vector(name: str) -> Column | None:
    """``accx``, ``xacc``, ``gyroyaw``... as a vector column."""
    candidates: list[tuple[str, str]] = []
    if len(name) > 1 and name[-1] in AXES:
        candidates.append((name[:-1], name[-1]))
    if len(name) > 1 and name[0] in AXES:
        candidates.append((name[1:], name[0]))
    for word, axis in _ANGLE_AXES:
        if name.endswith(word) and len(name) > len(word):
            candidates.append((name[:-len(word)], axis))
    for stem, axis in candidates:
        for role, stems in _STEMS.items():
            if stem in stems:
                return Column(role, axis)
    return None
