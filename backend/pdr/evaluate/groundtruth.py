"""Readers of each shared data set's *independent* ground truth, as numpy arrays.

Every time is in seconds of the **recording's own clock**, the same clock the matching
sensor reader in :mod:`pdr.formats` puts on the samples (not shifted to zero), so a
detected step time and a true step time can be compared directly:

================  =====================================  ===================================
data set          truth                                  clock
================  =====================================  ===================================
Oxford            foot-pad switch edges (steps)          ``timestamp_ns / 1e9`` (Android)
Mobilise-D        walking bouts, initial contacts        the IMU csv's ``t_s`` column
MSFT 2020         ``TYPE_WAYPOINT`` positions on the map ``unix_ms / 1000``
Tyrex             optical (Qualisys) pose of the phone   the phone's ``t`` (mocap − shift)
================  =====================================  ===================================

Findings on the data (checked on the files under ``../shared/datasets``):

* Oxford: the 0→1 edges of both pad columns add up to exactly the ``steps`` of
  ``stats.csv`` for all 13 walks. A pad that is already 1 in the first row is *not* a step
  (counting it would give 1-2 too many). The pads are sampled at only about 10 Hz, so a
  true step time is known to about ±0.05 s; a few consecutive steps are < 0.2 s apart
  (pad bounce) and are counted by ``stats.csv`` all the same.
* Mobilise-D: bout and contact times are seconds from the first IMU sample (``t_s`` = 0);
  every bout lies inside the IMU's time span and the bouts catch the most IMU activity
  when shifted by no more than 0.5 s. A bout starts at its first contact and ends at its
  last. ``length_m`` is sometimes ``[]`` (read as NaN); ``INDIP`` gives no step lengths;
  the Test11 files hold ``NaN`` contacts and step lengths (non-standard JSON, kept as
  NaN); some recordings have no bouts at all (HA_002 Test5 Trial1).
* Tyrex: see :func:`tyrex_optical` for the rotation layout and the vertical axis.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import FormatError, PdrError

FloatArray = NDArray[np.float64]

#: Reference systems of the Mobilise-D ``*_reference.json`` files.
MOBGAP_SYSTEMS = ("INDIP", "Stereophoto")
#: Mocap axis (0 = x, 1 = y, 2 = z) that points up, opposite to gravity (see tyrex_optical).
MOCAP_VERTICAL_AXIS = 2
#: Largest |R Rᵀ − I| element accepted in a mocap rotation matrix (the files hold 6 decimals).
ROTATION_TOLERANCE = 1e-3

_MOCAP_COLUMNS = ("t_s", "x_m", "y_m", "z_m", *(f"rot{i}" for i in range(9)))


@dataclass(frozen=True, eq=False)
class StepTruth:
    """True step times (s, sorted) and their number."""

    times_s: FloatArray
    count: int


@dataclass(frozen=True, eq=False)
class Bout:
    """One walking bout of a reference system; times in the IMU file's ``t_s`` clock.

    ``length_m`` is NaN when the reference gives no length; the arrays may be empty
    (``INDIP`` has no step lengths, straight walks have no turns). The arrays keep the
    file's order and its NaN entries (``NaN`` in the JSON: a contact the reference saw but
    could not time, a step it could not measure), so ``step_lengths_m[i]`` stays the step
    from contact ``i`` to ``i + 1``; :attr:`known_contacts_s` leaves the NaN out.
    """

    start_s: float
    end_s: float
    length_m: float
    initial_contacts_s: FloatArray
    step_lengths_m: FloatArray
    turn_angles_deg: FloatArray

    @property
    def known_contacts_s(self) -> FloatArray:
        """The initial contacts that have a time (NaN left out), sorted."""
        times = self.initial_contacts_s
        return np.sort(times[~np.isnan(times)])


@dataclass(frozen=True, eq=False)
class OpticalTrack:
    """Optical pose of the phone on the phone's clock.

    ``position_m`` (N, 3) is in the mocap frame (z up); ``rotation`` (N, 3, 3) maps phone
    axes to mocap axes (``v_mocap = R @ v_phone``). ``dropped_rows`` counts the mocap rows
    left out because a value was missing (optical dropouts).
    """

    t_phone_s: FloatArray
    position_m: FloatArray
    rotation: FloatArray
    dropped_rows: int = 0


# --- Oxford step counter ----------------------------------------------------------------


def oxford_steps(walk_dir: Path) -> StepTruth:
    """Steps of an Oxford walk folder (or its ``stepcounter.csv``) from the foot pads.

    Each line is ``timestamp_ns, left_pad, right_pad`` with pads 0 or 1; every 0→1 change
    of either pad between consecutive rows is one step at the later row's time
    (``timestamp_ns / 1e9`` s). Raises FormatError for a missing or malformed file.
    """
    file = walk_dir / "stepcounter.csv" if walk_dir.is_dir() else walk_dir
    rows = _split_lines(file, ",", 3)
    table = np.array([_pad_row(file, no, fields) for no, fields in rows], dtype=np.int64)
    ns, pads = table[:, 0], table[:, 1:]
    if np.any(np.diff(ns) < 0):
        at = int(np.flatnonzero(np.diff(ns) < 0)[0]) + 1
        raise FormatError("time stamps go backwards", path=str(file), line=rows[at][0])
    rising = (pads[1:] == 1) & (pads[:-1] == 0)
    row_index = np.concatenate([np.flatnonzero(rising[:, 0]), np.flatnonzero(rising[:, 1])]) + 1
    times = np.sort(ns[row_index] / 1e9)
    return StepTruth(_frozen(times), int(times.size))


def oxford_stats(stats_csv: Path) -> dict[str, int]:
    """Total steps per walk name from the set's ``stats.csv`` (last column; ``#`` lines skipped)."""
    counts: dict[str, int] = {}
    for no, line in _numbered_lines(stats_csv):
        if line.startswith("#"):
            continue
        fields = [f.strip() for f in line.split(",")]
        try:
            steps = int(fields[-1])
        except ValueError:
            raise FormatError(f"the last field is not a step count: {fields[-1]!r}",
                              path=str(stats_csv), line=no, column=len(fields)) from None
        if len(fields) < 2 or not fields[0]:
            raise FormatError("expected 'name, ..., steps'", path=str(stats_csv), line=no)
        counts[fields[0]] = steps
    return counts


def _pad_row(file: Path, no: int, fields: list[str]) -> tuple[int, int, int]:
    """``timestamp_ns, left_pad, right_pad`` of one line: an integer and two 0/1 values."""
    try:
        ns = int(fields[0])
    except ValueError:
        raise FormatError(f"the time stamp is not an integer: {fields[0].strip()!r}",
                          path=str(file), line=no, column=1) from None
    pads = [f.strip() for f in fields[1:]]
    for column, value in enumerate(pads, start=2):
        if value not in ("0", "1"):
            raise FormatError(f"a foot pad must be 0 or 1, not {value!r}", path=str(file),
                              line=no, column=column)
    return ns, int(pads[0]), int(pads[1])


# --- Mobilise-D lower back ----------------------------------------------------------------


def mobgap_bouts(reference_json: Path, system: str = "INDIP") -> list[Bout]:
    """Walking bouts of one reference system (``INDIP`` or ``Stereophoto``), in file order.

    Times are seconds from the first IMU sample, the ``t_s`` clock of the matching
    ``*_lowerback_imu.csv`` (see :func:`mobgap_imu_for`). ``length_m`` is a 1-element
    list in the file; an empty list becomes NaN. ``NaN`` entries of the lists (the files
    hold some) are kept, see :class:`Bout`. Raises PdrError for an unknown system and
    FormatError for a file that is not valid JSON or lacks the expected fields.
    """
    if system not in MOBGAP_SYSTEMS:
        raise PdrError(f"unknown reference system {system!r}; choose one of "
                       f"{', '.join(MOBGAP_SYSTEMS)}")
    path = str(reference_json)
    try:
        document = json.loads(_read_text(reference_json))
    except json.JSONDecodeError as exc:
        raise FormatError(f"not valid JSON ({exc.msg})", path=path, line=exc.lineno,
                          column=exc.colno) from None
    if not isinstance(document, dict) or system not in document:
        raise FormatError(f"no {system!r} entry at the top level", path=path)
    bouts = document[system]
    if not isinstance(bouts, list):
        raise FormatError(f"{system!r} must be a list of bouts", path=path)
    return [_bout(entry, f"{system}[{i}]", path) for i, entry in enumerate(bouts)]


def mobgap_imu_for(reference_json: Path) -> Path:
    """The IMU file of a reference file: ``X_reference.json`` -> ``X_lowerback_imu.csv``."""
    suffix = "_reference.json"
    if not reference_json.name.endswith(suffix):
        raise PdrError(f"{reference_json.name!r} is not named '<recording>{suffix}'")
    return reference_json.with_name(reference_json.name[: -len(suffix)] + "_lowerback_imu.csv")


def _bout(entry: Any, where: str, path: str) -> Bout:
    """One bout object of the reference JSON."""
    if not isinstance(entry, dict):
        raise FormatError(f"{where} is not an object", path=path)
    start = _json_number(entry.get("start_s"), f"{where}.start_s", path)
    end = _json_number(entry.get("end_s"), f"{where}.end_s", path)
    if end < start:
        raise FormatError(f"{where} ends ({end} s) before it starts ({start} s)", path=path)
    length = _json_numbers(entry.get("length_m", []), f"{where}.length_m", path)
    if length.size > 1:
        raise FormatError(f"{where}.length_m holds {length.size} values, expected 1", path=path)
    return Bout(start_s=start, end_s=end,
                length_m=float(length[0]) if length.size else math.nan,
                initial_contacts_s=_json_numbers(entry.get("initial_contacts_s", []),
                                                 f"{where}.initial_contacts_s", path),
                step_lengths_m=_json_numbers(entry.get("step_length_m", []),
                                             f"{where}.step_length_m", path),
                turn_angles_deg=_json_numbers(entry.get("turn_angle_deg", []),
                                              f"{where}.turn_angle_deg", path))


def _json_number(value: Any, where: str, path: str, allow_nan: bool = False) -> float:
    """A finite JSON number, or NaN when allowed (booleans, strings, infinities refused)."""
    if (isinstance(value, bool) or not isinstance(value, int | float)
            or not (math.isfinite(value) or (allow_nan and math.isnan(value)))):
        raise FormatError(f"{where} must be a number, found {value!r}", path=path)
    return float(value)


def _json_numbers(value: Any, where: str, path: str) -> FloatArray:
    """A JSON list of numbers or NaN (a bare number is taken as a 1-element list)."""
    items = value if isinstance(value, list) else [value]
    return _frozen(np.array([_json_number(v, f"{where}[{i}]", path, allow_nan=True)
                             for i, v in enumerate(items)], dtype=np.float64))


# --- Microsoft indoor location 2020 ------------------------------------------------------


def msft_waypoints(path: Path) -> FloatArray:
    """Ground-truth waypoints of a competition path file as rows ``[t_s, x_m, y_m]``.

    Reads the ``unix_ms<TAB>TYPE_WAYPOINT<TAB>x<TAB>y`` lines (t = unix_ms / 1000; x, y in
    metres on the floor map, +y north) and ignores every other line. Rows are sorted by
    time (stable). A file without waypoints gives a (0, 3) array. Raises FormatError for
    an unreadable file or a malformed waypoint line.
    """
    rows: list[tuple[float, float, float]] = []
    for no, line in _numbered_lines(path):
        fields = line.split("\t")
        if line.startswith("#") or len(fields) < 2 or fields[1].strip() != "TYPE_WAYPOINT":
            continue
        values = [f for f in fields if f.strip()]
        if len(values) != 4:
            raise FormatError(f"a waypoint needs 'unix_ms TYPE_WAYPOINT x y', found "
                              f"{len(values)} fields", path=str(path), line=no)
        numbers = [_finite(values[i], path, no, i + 1) for i in (0, 2, 3)]
        rows.append((numbers[0] / 1000.0, numbers[1], numbers[2]))
    table = np.array(rows, dtype=np.float64).reshape(len(rows), 3)
    return _frozen(table[np.argsort(table[:, 0], kind="stable")])


# --- Tyrex pocket benchmark ----------------------------------------------------------------


def tyrex_optical(folder: Path) -> OpticalTrack:
    """The optical track of a Tyrex recording folder on the phone's clock.

    ``mocap.csv`` (60 Hz, header ``t_s,x_m,y_m,z_m,rot0..rot8,...``; columns found by
    name) gives the motion-capture time, position and rotation; ``timeAlignment.txt`` the
    seconds to *add* to phone time to reach mocap time, so ``t_phone = t_mocap − shift``.
    Rows with a missing or non-finite value (optical dropouts, written ``nan``) are dropped
    and counted in ``dropped_rows``.

    Rotation layout, checked on all four walking recordings: ``rot0..rot8`` are the matrix
    **column by column** (Qualisys order), ``R = [[r0, r3, r6], [r1, r4, r7], [r2, r5, r8]]``,
    and R maps phone axes to mocap axes. With that reading (i) R is orthonormal with
    det +1 to 2e-6, (ii) the matrix built from the file's roll/pitch/yaw as intrinsic x-y-z
    Euler angles, ``Rx(roll) Ry(pitch) Rz(yaw)``, equals R to 1e-6 (its transpose differs
    by up to 2), (iii) the phone-frame up vector ``Rᵀ e_z = (r2, r5, r8)`` lies within a
    median 6-8° of the 1-s mean accelerometer (the row-by-row reading's third row is not
    within 30°), and (iv) the body rate from consecutive R matches the gyroscope (median
    error 0.26-0.46 rad/s with the stated shift, 0.11-0.14 rad/s when the phone time is
    taken 0.02 s later, about one mocap frame; |ω| ≈ 1 rad/s; the row-by-row reading is
    off by 1.4-1.9 rad/s). So the phone's axes *are* the rigid body's axes. The vertical
    mocap axis is **+z** (up, against gravity): z has a standard deviation of 1.5-4 cm
    around 0.9-1.2 m (pocket height) while x and y span the ≈5 m room (sd 1-1.4 m).

    Raises FormatError for missing/malformed files, rows that are not rotations, or time
    stamps that do not increase.
    """
    alignment = _alignment(folder / "timeAlignment.txt")
    file = folder / "mocap.csv"
    table, lines = _mocap_table(file)
    finite = np.isfinite(table).all(axis=1)
    table, lines = table[finite], lines[finite]
    if table.shape[0] == 0:
        raise FormatError("no complete mocap rows", path=str(file))
    t = table[:, 0]
    if np.any(np.diff(t) <= 0):
        at = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1
        raise FormatError("time stamps do not increase", path=str(file), line=int(lines[at]))
    rotation = table[:, 4:13].reshape(-1, 3, 3).transpose(0, 2, 1)  # rot0..2 = first column
    deviation = np.abs(rotation @ rotation.transpose(0, 2, 1) - np.eye(3)).max(axis=(1, 2))
    bad = np.flatnonzero(deviation > ROTATION_TOLERANCE)
    if bad.size:
        raise FormatError(f"rot0..rot8 are not a rotation matrix (|R Rᵀ − I| = "
                          f"{deviation[bad[0]]:.3g})", path=str(file), line=int(lines[bad[0]]))
    return OpticalTrack(t_phone_s=_frozen(t - alignment),
                        position_m=_frozen(np.ascontiguousarray(table[:, 1:4])),
                        rotation=_frozen(np.ascontiguousarray(rotation)),
                        dropped_rows=int(np.count_nonzero(~finite)))


def _alignment(file: Path) -> float:
    """The single number of ``timeAlignment.txt`` (seconds)."""
    lines = _numbered_lines(file)
    if len(lines) != 1 or len(lines[0][1].split()) != 1:
        raise FormatError("expected one number (seconds)", path=str(file))
    return _finite(lines[0][1], file, lines[0][0], 1)


def _mocap_table(file: Path) -> tuple[FloatArray, NDArray[np.int64]]:
    """The ``_MOCAP_COLUMNS`` of ``mocap.csv`` (empty fields read as NaN) and line numbers."""
    lines = _numbered_lines(file)
    header = [name.strip() for name in lines[0][1].split(",")]
    missing = [name for name in _MOCAP_COLUMNS if name not in header]
    if missing:
        raise FormatError(f"the header lacks {', '.join(missing)}", path=str(file),
                          line=lines[0][0])
    wanted = [header.index(name) for name in _MOCAP_COLUMNS]
    rows: list[list[float]] = []
    for no, line in lines[1:]:
        fields = line.split(",")
        if len(fields) != len(header):
            raise FormatError(f"expected {len(header)} fields, found {len(fields)}",
                              path=str(file), line=no)
        rows.append([_number_or_nan(fields[i], file, no, i + 1) for i in wanted])
    table = np.array(rows, dtype=np.float64).reshape(len(rows), len(wanted))
    return table, np.array([no for no, _ in lines[1:]], dtype=np.int64)


# --- shared text helpers -------------------------------------------------------------------


def _read_text(path: Path) -> str:
    """The whole file as UTF-8 text; FormatError when missing, unreadable or empty."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise FormatError("no such file", path=str(path)) from None
    except OSError as exc:
        raise FormatError(f"cannot read the file ({exc.strerror or exc})",
                          path=str(path)) from None
    if not data.strip():
        raise FormatError("the file is empty", path=str(path))
    return data.decode("utf-8-sig", errors="replace")


def _numbered_lines(path: Path) -> list[tuple[int, str]]:
    """Non-blank lines of the file with 1-based line numbers, line ends removed."""
    text = _read_text(path)
    return [(no, line.rstrip("\r"))
            for no, line in enumerate(text.split("\n"), start=1) if line.strip()]


def _split_lines(path: Path, sep: str, ncols: int) -> list[tuple[int, list[str]]]:
    """Non-comment lines split into exactly ``ncols`` fields."""
    rows: list[tuple[int, list[str]]] = []
    for no, line in _numbered_lines(path):
        if line.startswith("#"):
            continue
        fields = line.split(sep)
        if len(fields) != ncols:
            raise FormatError(f"expected {ncols} fields, found {len(fields)}", path=str(path),
                              line=no)
        rows.append((no, fields))
    if not rows:
        raise FormatError("no data lines", path=str(path))
    return rows


def _finite(field: str, path: Path, no: int, column: int) -> float:
    """A finite number, or FormatError naming line and column."""
    value = _number_or_nan(field, path, no, column)
    if not math.isfinite(value):
        raise FormatError(f"not a finite number: {field.strip()!r}", path=str(path), line=no,
                          column=column)
    return value


def _number_or_nan(field: str, path: Path, no: int, column: int) -> float:
    """A number; an empty field is a missing value (NaN)."""
    if not field.strip():
        return math.nan
    try:
        return float(field)
    except ValueError:
        raise FormatError(f"not a number: {field.strip()!r}", path=str(path), line=no,
                          column=column) from None


def _frozen(array: FloatArray) -> FloatArray:
    """``array`` made read-only, so the frozen dataclasses are frozen all the way down."""
    array.setflags(write=False)
    return array
