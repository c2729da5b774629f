"""Reader and writer ``inemo-log``: iNEMO Suite GUI log files (formats §2).

No specification or original file is public (formats §2). Second-hand evidence: one header
line, then comma-separated numeric rows: time in ms, acceleration x/y/z in mg, angular rate
x/y/z in dps, then (expected, unconfirmed) magnetometer, pressure and temperature; 50 Hz.
So the reader is tolerant and says what it assumed:

* separator: comma, tab, semicolon or white space, found on the first numeric line
  (``;`` or tab with ``1,5`` numbers: decimal commas);
* lines before the first numeric row are header or comment lines; the last of them with as
  many fields as the rows names the columns (mapped by :mod:`pdr.inemo.logcolumns`: any
  order, names like ``AccX[mg]``, ``acc_x``, ``Gyro Yaw (dps)``, ``Time``); the others are
  skipped. Without one, columns are taken in the order above;
* units from the header (``[mg]``, ``(m/s^2)``, ``_uT``...), else the defaults: time ms,
  mg, dps, mGauss, 0.1 mbar, 0.1 °C. Without a unit, an accelerometer or magnetometer whose
  magnitude fits another unit far better (m/s² or g; µT or Gauss) is read in that unit, and
  a time column whose steps are under 1 ms is read in seconds, with a note;
* a column that maps to nothing, or repeats one already mapped, is listed in the notes and
  in ``meta["unmapped_columns"]``; the accelerometer (x, y, z) is required; gyroscope and
  magnetometer are used when all three axes are there;
* without a time column, time is the sample counter (or the row number) at 50 Hz;
* a last line without line end that is incomplete (cut while being written) is dropped;
  a repeated header line is skipped; pressure and temperature are not kept (a Recording holds
  acceleration, angular rate and field), their medians go to ``meta``;
* the board is worn on the waist as in the thesis: device x forward, y left, z up
  (``meta["mounting"] = "inemo-waist"``); values are kept as logged: the magnetometer is
  held between its 30 Hz updates (formats §1), and the gyro y sign, reported flipped in
  some files (formats §2), is not changed.

Every assumption is a sentence in ``Recording.notes`` and in ``meta["assumptions"]``.

:func:`write_inemo_log` writes a Recording in the format the reader reads by default (see
:mod:`pdr.inemo.recorder`; the live writer is :class:`pdr.inemo.recorder.InemoLogWriter`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import pairwise
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FormatError
from ..inemo.logcolumns import (
    AXES,
    DEFAULT_UNITS,
    POSITIONAL_ROLES,
    UNIT_TABLES,
    VECTOR_ROLES,
    Column,
    map_header_field,
)
from ..inemo.recorder import format_rows, header_line
from ..samples import FloatArray, Recording
from .spec import FormatSpec, Probe, is_number
from .textio import numbered_lines, parse_rows, quote, read_text
from .validate import make_recording

NAME = "inemo-log"
SEPARATORS: tuple[str | None, ...] = ("\t", ";", ",", None)
COMMENT_PREFIXES = ("#", "%", "//")
#: Rate assumed without a time column (formats §2: 50 Hz).
DEFAULT_RATE_HZ = 50.0
#: Field counts accepted without a header: time + acc, + gyro, + mag, + pressure, + temp.
POSITIONAL_COUNTS = (4, 7, 10, 11, 12)
#: Magnitude ranges (in each unit) that make an unlabelled sensor's unit plausible.
_PLAUSIBLE = {
    "acc": (("mg", 300.0, 3000.0), ("ms2", 3.0, 30.0), ("g", 0.3, 3.0)),
    "mag": (("mgauss", 100.0, 3000.0), ("ut", 10.0, 300.0), ("gauss", 0.1, 3.0)),
}
_UNIT_NAMES = {"ms2": "m/s²", "mgauss": "mGauss", "ut": "µT", "0.1mbar": "0.1 mbar",
               "0.1c": "0.1 °C", "c": "°C", "dps": "dps", "rads": "rad/s"}


@dataclass(frozen=True)
class _Layout:
    """How the file is laid out: separator, decimal comma, header, first data line."""

    sep: str | None
    decimal_comma: bool
    header: tuple[int, str] | None
    data_start: int  # index into the numbered lines
    skipped: tuple[int, ...] = ()  # line numbers of skipped header/comment lines


@dataclass
class _Mapping:
    """Column index -> Column, plus what could not be mapped and what was assumed."""

    columns: dict[int, Column] = field(default_factory=dict)
    unmapped: list[str] = field(default_factory=list)
    assumptions: list[str] = field(default_factory=list)
    labels: dict[str, str] = field(default_factory=dict)  # column label -> key


def read(path: Path) -> Recording:
    """Read an iNEMO Suite log (see the module docstring)."""
    source = str(path)
    text = read_text(path)
    lines = numbered_lines(text)
    layout = _layout(lines, source)
    rows, row_lines, notes = _rows(lines, layout, cut=not text.endswith("\n"), source=source)
    mapping = _map(layout, len(rows[0]), source)
    line_numbers = np.array(row_lines, dtype=np.int64)
    values = parse_rows(rows, line_numbers, ncols=len(rows[0]), path=source)
    return _recording(values, line_numbers, mapping, layout, notes, path)


def sniff(probe: Probe) -> bool:
    """A text file whose header maps time and acc x, y, z, or headerless numeric rows of
    4, 7, 10, 11 or 12 fields whose first field increases."""
    if probe.is_dir:
        return False
    lines = [(i + 1, line) for i, line in enumerate(probe.head) if line.strip()]
    try:
        layout = _layout(lines[:200], str(probe.path))
    except FormatError:
        # a GUI log cut before its first sample: read as one, its reader says there are
        # no rows (not "cannot tell the format")
        return _a_header_alone(lines)
    data = [ln for _, ln in lines[layout.data_start:layout.data_start + 4]]
    fields = [_split(ln, layout) for ln in data if not _is_comment(ln)]
    if layout.header is not None:
        names = _split(layout.header[1], layout)
        keys = {c.key for c in map(map_header_field, names) if c is not None}
        return {"acc_x", "acc_y", "acc_z"} <= keys and len(set(map(len, fields))) == 1
    if len(fields) < 2 or len(fields[0]) not in POSITIONAL_COUNTS:
        return False
    if any(len(f) != len(fields[0]) or not all(map(is_number, f)) for f in fields):
        return False
    first = [float(f[0]) for f in fields]
    return all(b > a for a, b in pairwise(first))


def _a_header_alone(lines: list[tuple[int, str]]) -> bool:
    """Whether the file's only content is a header mapping time and acc x, y, z."""
    content = [line for _, line in lines if not _is_comment(line)]
    if len(content) != 1:
        return False
    for sep in (",", "\t", ";"):
        names = [name.strip() for name in content[0].split(sep)]
        keys = {c.key for c in map(map_header_field, names) if c is not None}
        if {"time", "acc_x", "acc_y", "acc_z"} <= keys:
            return True
    return False


def write_inemo_log(recording: Recording, path: str | Path) -> None:
    """Write ``recording`` as a GUI log in the reader's default layout (formats §2).

    Columns: time (ms, the recording's own clock, not shifted), acceleration (mg), then
    angular rate (dps) and field (mGauss) when present. Metadata is not written (the format
    has one header line). Reading the file back gives the same arrays: integer board units
    exactly, other values to 12 significant digits, time to 15.
    """
    sensors = {role: arr for role, arr in (("acc", recording.acc), ("gyro", recording.gyro),
                                           ("mag", recording.mag)) if arr is not None}
    text = header_line(("time", *sensors)) + format_rows(recording.t, sensors)
    try:
        Path(path).write_text(text, encoding="ascii", newline="\n")
    except OSError as exc:
        raise FormatError(f"cannot write the file ({exc.strerror or exc})",
                          path=str(path)) from None


# --- layout ------------------------------------------------------------------------------

def _is_comment(line: str) -> bool:
    return line.lstrip().startswith(COMMENT_PREFIXES)


def _fields(line: str, sep: str | None) -> list[str]:
    """``line`` split at ``sep``, fields stripped, one trailing empty field (``1,2,3,``)
    dropped."""
    fields = [f.strip() for f in line.strip().split(sep)]
    if sep is not None and len(fields) > 1 and not fields[-1]:
        fields.pop()
    return fields


def _split(line: str, layout: _Layout) -> list[str]:
    fields = _fields(line, layout.sep)
    if layout.decimal_comma:
        fields = [f.replace(",", ".") for f in fields]
    return fields


def _numeric_split(line: str) -> tuple[str | None, bool] | None:
    """The separator that splits ``line`` into two or more numbers, and whether decimal
    commas are used; None when the line is not a numeric row."""
    for sep in SEPARATORS:
        fields = _fields(line, sep)
        if len(fields) < 2:
            continue
        if all(map(is_number, fields)):
            return sep, False
        if sep in ("\t", ";", None) and all(is_number(f.replace(",", ".")) for f in fields):
            return sep, True
    return None


def _layout(lines: list[tuple[int, str]], source: str) -> _Layout:
    """Find the first numeric row, its separator, and the header line before it."""
    for index, (_, line) in enumerate(lines):
        if _is_comment(line):
            continue
        found = _numeric_split(line)
        if found is None:
            continue
        sep, comma = found
        return _header(lines[:index], sep, comma, len(_fields(line, sep)), index)
    raise FormatError("no numeric rows found (expected rows like '0,12,-3,1002,...': "
                      "time in ms, acceleration in mg, ...)", path=source)


def _header(before: list[tuple[int, str]], sep: str | None, comma: bool, ncols: int,
            start: int) -> _Layout:
    """The last line before the data with ``ncols`` fields is the header."""
    header = None
    for no, line in reversed(before):
        if not _is_comment(line) and len(_fields(line, sep)) == ncols:
            header = (no, line)
            break
    skipped = tuple(no for no, _ in before if header is None or no != header[0])
    return _Layout(sep, comma, header, start, skipped)


def _rows(lines: list[tuple[int, str]], layout: _Layout, *, cut: bool,
          source: str) -> tuple[list[list[str]], list[int], list[str]]:
    """The data rows as fields, their line numbers, and notes on what was skipped."""
    rows: list[list[str]] = []
    numbers: list[int] = []
    notes: list[str] = []
    repeated = 0
    ncols = 0
    header = layout.header[1].strip() if layout.header else None
    data = lines[layout.data_start:]
    for position, (no, line) in enumerate(data):
        if _is_comment(line):
            continue
        if header is not None and line.strip() == header:
            repeated += 1
            continue
        fields = _split(line, layout)
        ncols = ncols or len(fields)
        last = position == len(data) - 1
        if last and cut and (len(fields) != ncols or not all(map(is_number, fields))):
            notes.append(f"Dropped the last line ({no}): it has no line end and is "
                         "incomplete (the file was cut while being written).")
            continue
        if len(fields) != ncols:
            raise FormatError(f"expected {ncols} fields separated by {_sep_name(layout)}, "
                              f"found {len(fields)}", path=source, line=no)
        rows.append(fields)
        numbers.append(no)
    if repeated:
        notes.append(f"Skipped {repeated} repeated header lines among the rows.")
    if len(rows) < 2:
        raise FormatError(f"only {len(rows)} data rows; need at least 2", path=source)
    return rows, numbers, notes


def _sep_name(layout: _Layout) -> str:
    return {None: "white space", ",": "commas", "\t": "tabs", ";": "semicolons"}[layout.sep]


# --- columns -----------------------------------------------------------------------------

def _map(layout: _Layout, ncols: int, source: str) -> _Mapping:
    """Columns by header names, else by position; notes on each assumption."""
    mapping = _Mapping()
    mapping.assumptions.append(
        f"Separator: {_sep_name(layout)}" + (", with decimal commas." if layout.decimal_comma
                                              else "."))
    if layout.skipped:
        listed = ", ".join(map(str, layout.skipped[:5])) + ("..." if len(layout.skipped) > 5
                                                             else "")
        mapping.assumptions.append(f"Skipped {len(layout.skipped)} header or comment lines "
                                   f"before the data (lines {listed}).")
    if layout.header is not None:
        _map_by_name(_split(layout.header[1], layout), layout.header[0], mapping, source)
    else:
        _map_by_position(ncols, mapping)
    return mapping


def _map_by_name(names: list[str], line_no: int, mapping: _Mapping, source: str) -> None:
    seen: set[str] = set()
    for index, name in enumerate(names):
        column = map_header_field(name)
        label = name.strip() or f"column {index + 1}"
        if column is not None and column.unit is not None and column.unit.startswith("?"):
            known = ", ".join(_UNIT_NAMES.get(u, u) for u in UNIT_TABLES[column.role])
            raise FormatError(f"column {quote(label)}: unknown unit {quote(column.unit[1:])} for "
                              f"{column.role} (known: {known})", path=source, line=line_no,
                              column=index + 1)
        if column is None or column.key in seen:
            why = "repeats a column already mapped" if column else "name not recognised"
            mapping.unmapped.append(f"{label} ({why})")
            continue
        seen.add(column.key)
        mapping.columns[index] = column
        mapping.labels[label] = column.key
    mapping.assumptions.append("Columns mapped by the header names (line "
                               f"{line_no}): "
                               f"{'; '.join(f'{k} -> {v}' for k, v in mapping.labels.items())}.")


def _map_by_position(ncols: int, mapping: _Mapping) -> None:
    for index in range(min(ncols, len(POSITIONAL_ROLES))):
        mapping.columns[index] = POSITIONAL_ROLES[index]
    mapping.unmapped.extend(f"column {i + 1} (beyond the 12 known)"
                            for i in range(len(POSITIONAL_ROLES), ncols))
    keys = [POSITIONAL_ROLES[i].key for i in range(min(ncols, len(POSITIONAL_ROLES)))]
    mapping.assumptions.append(
        "No header line: columns taken in the order of formats §2 (time, acc x/y/z, gyro "
        f"x/y/z, mag x/y/z, pressure, temperature): {', '.join(keys)}.")


def _recording(values: FloatArray, lines: Any, mapping: _Mapping, layout: _Layout,
               notes: list[str], path: Path) -> Recording:
    source = str(path)
    by_key = {c.key: (i, c) for i, c in mapping.columns.items()}
    meta: dict[str, Any] = {"name": path.stem, "placement": "waist", "mounting": "inemo-waist",
                            "units": {}, "separator": _sep_name(layout),
                            "header": layout.header is not None}
    sensors: dict[str, FloatArray | None] = {}
    for role in VECTOR_ROLES:
        sensors[role] = _vector(role, values, by_key, mapping, meta, source)
    if sensors["acc"] is None:
        raise FormatError("no accelerometer columns (x, y and z are needed); columns found: "
                          f"{', '.join(sorted(by_key)) or 'none'}", path=source)
    t = _time(values, by_key, mapping, meta)
    _extras(values, by_key, mapping, meta)
    _gaps_from_counter(values, by_key, mapping, meta)
    assumptions = mapping.assumptions + _fixed_assumptions(sensors)
    if mapping.unmapped:
        assumptions.append(f"Not used: {'; '.join(mapping.unmapped)}.")
    meta["columns"] = dict(mapping.labels) if mapping.labels else \
        {f"column {i + 1}": c.key for i, c in mapping.columns.items()}
    meta["unmapped_columns"] = list(mapping.unmapped)
    meta["assumptions"] = assumptions
    acc = sensors["acc"]
    assert acc is not None
    return make_recording(fmt=NAME, source=source, t=t, acc=acc, gyro=sensors["gyro"],
                          mag=sensors["mag"], meta=meta, notes=assumptions + notes,
                          lines=lines)


def _vector(role: str, values: FloatArray, by_key: dict[str, tuple[int, Column]],
            mapping: _Mapping, meta: dict[str, Any], source: str) -> FloatArray | None:
    present = [axis for axis in AXES if f"{role}_{axis}" in by_key]
    if len(present) < 3:
        if present:
            mapping.unmapped.append(f"{role} {', '.join(present)} (not all of x, y, z)")
        return None
    columns = [by_key[f"{role}_{axis}"] for axis in AXES]
    raw = values[:, [i for i, _ in columns]]
    stated = {c.unit for _, c in columns if c.unit is not None}
    if len(stated) > 1:
        raise FormatError(f"the {role} axes are in different units: {', '.join(sorted(stated))}",
                          path=source)
    unit = stated.pop() if stated else _guess_unit(role, raw, mapping)
    meta["units"][role] = _UNIT_NAMES.get(unit, unit)
    with np.errstate(all="ignore"):
        return raw * UNIT_TABLES[role][unit]


def _guess_unit(role: str, raw: FloatArray, mapping: _Mapping) -> str:
    """The default unit, unless the magnitude fits another unit's range and not its own."""
    default = DEFAULT_UNITS[role]
    name = _UNIT_NAMES.get(default, default)
    ranges = _PLAUSIBLE.get(role)
    if ranges is None:
        mapping.assumptions.append(f"{role}: no unit in the file; taken as {name} (default).")
        return default
    with np.errstate(all="ignore"):
        magnitude = float(np.nanmedian(np.linalg.norm(raw, axis=1))) if len(raw) else 0.0
    fits = [unit for unit, low, high in ranges if low <= magnitude <= high]
    if default in fits or not fits:
        mapping.assumptions.append(f"{role}: no unit in the file; taken as {name} (default; "
                                   f"median magnitude {magnitude:.4g}).")
        return default
    chosen = fits[0]
    mapping.assumptions.append(
        f"{role}: no unit in the file and a median magnitude of {magnitude:.4g}, which fits "
        f"{_UNIT_NAMES.get(chosen, chosen)}, not the default {name}: read as "
        f"{_UNIT_NAMES.get(chosen, chosen)}.")
    return chosen


def _time(values: FloatArray, by_key: dict[str, tuple[int, Column]], mapping: _Mapping,
          meta: dict[str, Any]) -> FloatArray:
    if "time" in by_key:
        index, column = by_key["time"]
        raw = values[:, index]
        unit = column.unit or _guess_time_unit(raw, mapping)
        meta["units"]["time"] = unit
        return raw * UNIT_TABLES["time"][unit]
    if "counter" in by_key:
        mapping.assumptions.append(f"No time column: time is the sample counter at "
                                   f"{DEFAULT_RATE_HZ:g} Hz (formats §2).")
        counter = values[:, by_key["counter"][0]]
        return _unwrap(counter) / DEFAULT_RATE_HZ
    mapping.assumptions.append(f"No time column and no counter: time is the row number at "
                               f"{DEFAULT_RATE_HZ:g} Hz (formats §2).")
    return np.arange(len(values), dtype=np.float64) / DEFAULT_RATE_HZ


def _guess_time_unit(raw: FloatArray, mapping: _Mapping) -> str:
    with np.errstate(all="ignore"):
        step = float(np.nanmedian(np.diff(raw))) if len(raw) > 1 else 0.0
    if 0.0 < step < 1.0:
        mapping.assumptions.append(f"time: no unit in the file and a median step of {step:.4g}, "
                                   "under 1 ms: read as seconds.")
        return "s"
    mapping.assumptions.append("time: no unit in the file; taken as ms (formats §2).")
    return "ms"


def _extras(values: FloatArray, by_key: dict[str, tuple[int, Column]], mapping: _Mapping,
            meta: dict[str, Any]) -> None:
    """Pressure and temperature: medians (SI) to meta; not kept per sample."""
    for role, key, si in (("pressure", "pressure_pa_median", "Pa"),
                          ("temperature", "temperature_c_median", "°C")):
        if role not in by_key:
            continue
        index, column = by_key[role]
        unit = column.unit or DEFAULT_UNITS[role]
        with np.errstate(all="ignore"):
            median = float(np.nanmedian(values[:, index] * UNIT_TABLES[role][unit]))
        meta[key] = median if np.isfinite(median) else None
        meta["units"][role] = _UNIT_NAMES.get(unit, unit)
        default = "" if column.unit else " (default)"
        mapping.assumptions.append(
            f"{role}: read in {_UNIT_NAMES.get(unit, unit)}{default}"
            f" but not kept per sample (a Recording holds acc, gyro, mag); median "
            f"{median:.6g} {si} in meta[{key!r}].")


def _gaps_from_counter(values: FloatArray, by_key: dict[str, tuple[int, Column]],
                       mapping: _Mapping, meta: dict[str, Any]) -> None:
    if "counter" not in by_key:
        return
    frames = _unwrap(values[:, by_key["counter"][0]])
    frames = np.unique(frames[np.isfinite(frames)])
    lost = int(frames[-1] - frames[0] + 1 - len(frames)) if len(frames) else 0
    meta["lost_frames"] = lost
    if lost:
        mapping.assumptions.append(f"The sample counter column shows {lost} lost frames.")


def _unwrap(counter: FloatArray) -> FloatArray:
    """A 16-bit sample counter made monotonic across its wrap-around (formats §1). A row
    whose counter is not a number stays NaN (and is dropped as a bad row): the rows after
    it keep their times."""
    out = np.full(len(counter), np.nan)
    good = np.flatnonzero(np.isfinite(counter))
    if len(good) == 0:
        return out
    values = counter[good]
    out[good] = np.concatenate(([values[0]], values[0] + np.cumsum(_counter_steps(values))))
    return out


#: The longest step back of the sample counter read as one (frames): a frame repeated or
#: reordered steps back by a few. Longer ones are a wrap-around after a long gap (up to
#: 65,536 less this many frames lost, some 21 min at 50 Hz; half the range, 82 s at 400 Hz,
#: is a dropout a log may well hold).
MAX_COUNTER_STEP_BACK = 1024.0


def _counter_steps(counter: FloatArray) -> FloatArray:
    """The steps of a 16-bit counter across its wrap-around: a small step back (at most
    :data:`MAX_COUNTER_STEP_BACK`) is a step back (a repeated or reordered frame, which the
    cleaning sorts or refuses), not a wrap over some 65,000 lost frames; any other step is
    forward."""
    steps: FloatArray = np.mod(np.diff(counter) + MAX_COUNTER_STEP_BACK, 65536.0) \
        - MAX_COUNTER_STEP_BACK
    return steps


def _fixed_assumptions(sensors: dict[str, FloatArray | None]) -> list[str]:
    notes = ["Mounting: the board on the waist as in the thesis, x forward, y left, z up "
             "(inemo-waist)."]
    if sensors["gyro"] is not None:
        notes.append("Gyroscope y kept as logged (the driver negates it, formats §1; some "
                     "readers flip it, formats §2).")
    if sensors["mag"] is not None:
        notes.append("Magnetometer kept as logged: it updates at 30 Hz and is held between "
                     "updates (formats §1); uncalibrated.")
    return notes


FORMAT = FormatSpec(
    name=NAME,
    summary="iNEMO Suite GUI log: one header line (e.g. 'Time[ms],AccX[mg],...,GyroX[dps]') "
            "or none, then rows of time ms, acc mg, gyro dps, mag mGauss...",
    read=read, sniff=sniff)

