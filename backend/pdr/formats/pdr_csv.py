"""Reader and writer ``pdr-csv``: the project's own plain CSV recording format.

Example::

    # placement: waist
    # mounting: flu
    # subject: "007"
    t_s,acc_x,acc_y,acc_z,gyro_x,gyro_y,gyro_z,mag_x,mag_y,mag_z
    0.00,0.12,-0.03,9.81,0.001,0.002,-0.010,21.5,-3.2,-40.1
    0.01,0.15,-0.01,9.79,0.002,0.001,-0.012,21.4,-3.2,-40.0

Rules:

* UTF-8 text, one sample a line, fields separated by commas, ``.`` as the decimal point,
  no quotes; blank lines are ignored. A header without commas whose fields are separated
  by semicolons or tabs (a spreadsheet's export) sets that separator for the file, with a
  note; the decimal point stays ``.``.
* Optional comment lines *before* the header, ``# key: value``. The key (letters, digits,
  ``_ - .``, starting with a letter or ``_``) and value go into ``Recording.meta``; a value
  that is valid JSON is decoded (``3`` -> 3, ``[1, 2]`` -> a list, ``"007"`` -> the string
  007), anything else is kept as the string. Comment lines without ``key:`` are ignored.
  Usual keys: ``placement`` (``hand``, ``front-pocket``, ``back-pocket``, ``waist``,
  ``lower-back``...) and ``mounting`` (how the device axes sit on the body, a name the
  pipeline knows, e.g. ``flu`` = x forward, y left, z up); both default to ``unknown``.
  ``waypoints`` (ground truth, as written of a competition walk) must be a list of
  ``[t_s, x_m, y_m]`` rows of numbers; they are sorted by time, and rows that are not
  finite or lie beyond any map are dropped with a note (``formats.validate``).
* The header line names the columns, in any order. Required: ``t_s`` (seconds, any origin)
  and ``acc_x, acc_y, acc_z`` (m/s², with gravity). Optional, each group all or none:
  ``gyro_x, gyro_y, gyro_z`` (rad/s) and ``mag_x, mag_y, mag_z`` (µT). Other names are an
  error, as are repeated names.
* All sensors share the ``t_s`` time stamps, which should increase (the shared checks of
  ``formats.validate`` repair small disorder, drop NaN rows and repeated times, with notes).

:func:`write_pdr_csv` writes a Recording in this format such that reading it back gives the
same arrays and the meta entries whose keys are valid.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FormatError
from ..samples import FloatArray, Recording
from .spec import FormatSpec, Probe
from .textio import name_list, numbered_lines, parse_table, read_text, repeated_names
from .validate import clean_waypoints, make_recording

NAME = "pdr-csv"
TIME = "t_s"
ACC = ("acc_x", "acc_y", "acc_z")
GYRO = ("gyro_x", "gyro_y", "gyro_z")
MAG = ("mag_x", "mag_y", "mag_z")
COLUMNS = (TIME, *ACC, *GYRO, *MAG)
_META_LINE = re.compile(r"#\s*([A-Za-z_][A-Za-z0-9_.\-]*)\s*:(.*)")
_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_.\-]*")


def read(path: Path) -> Recording:
    """Read a ``pdr-csv`` file (see the module docstring)."""
    source = str(path)
    lines = numbered_lines(read_text(path))
    meta, key_lines, start = _comment_meta(lines)
    notes = ["Time base: the t_s column (seconds). Units as the pdr-csv format defines: "
             "m/s², rad/s, µT."]
    if "waypoints" in meta:
        _clean_waypoints(meta, key_lines["waypoints"], source, notes)
    if start == len(lines):
        raise FormatError("no header line (expected 't_s,acc_x,acc_y,acc_z,...')", path=source)
    header_no, header = lines[start]
    sep = _separator(header)
    if sep != ",":
        notes.append(f"Separator: {SEPARATOR_NAMES[sep]} (the header's), not commas.")
    columns = _columns(header, source, header_no, sep)
    table = parse_table(lines[start + 1:], sep=sep, ncols=len(columns), path=source)
    meta.setdefault("name", path.stem)
    meta.setdefault("placement", "unknown")
    meta.setdefault("mounting", "unknown")

    def group(names: tuple[str, ...]) -> FloatArray | None:
        if names[0] not in columns:
            return None
        return table.values[:, [columns.index(name) for name in names]]

    acc = group(ACC)
    assert acc is not None
    return make_recording(fmt=NAME, source=source, t=table.values[:, columns.index(TIME)],
                          acc=acc, gyro=group(GYRO), mag=group(MAG), meta=meta, notes=notes,
                          lines=table.lines)


def sniff(probe: Probe) -> bool:
    """A CSV whose header (after ``#`` lines) uses only pdr-csv column names, with t_s, acc_x."""
    line = None if probe.is_dir else probe.first_content_line()
    if line is None:
        return False
    names = {name.strip() for name in line.split(_separator(line))}
    return {TIME, ACC[0]} <= names <= set(COLUMNS)


#: The separators a header may set, and how a note names them.
SEPARATOR_NAMES = {",": "commas", ";": "semicolons", "\t": "tabs"}


def _separator(header: str) -> str:
    """The header's field separator: commas, else semicolons or tabs if it has them."""
    return next((sep for sep in SEPARATOR_NAMES if sep in header), ",")


def write_pdr_csv(recording: Recording, path: str | Path) -> tuple[str, ...]:
    """Write ``recording`` as a ``pdr-csv`` file; return the meta keys that could not be written.

    Meta values are written as JSON unless they are plain strings; numbers are written with
    ``repr``, so reading the file back gives exactly the same arrays.
    """
    written = {k: v for k, v in recording.meta.items() if _KEY.fullmatch(k)}
    skipped = tuple(k for k in recording.meta if k not in written)
    columns: list[str] = [TIME, *ACC]
    blocks = [recording.t[:, None], recording.acc]
    for names, arr in ((GYRO, recording.gyro), (MAG, recording.mag)):
        if arr is not None:
            columns.extend(names)
            blocks.append(arr)
    out = [f"# {key}: {_encode(value)}" for key, value in written.items()]
    out.append(",".join(columns))
    out.extend(",".join(map(repr, row)) for row in np.hstack(blocks).tolist())
    try:
        Path(path).write_text("\n".join(out) + "\n", encoding="utf-8", newline="\n")
    except OSError as exc:
        raise FormatError(f"cannot write the file ({exc.strerror or exc})",
                          path=str(path)) from None
    return skipped


def _comment_meta(lines: list[tuple[int, str]]) -> tuple[dict[str, Any], dict[str, int], int]:
    """Meta from the leading ``# key: value`` lines, the line of each key, and the index of
    the first other line."""
    meta: dict[str, Any] = {}
    key_lines: dict[str, int] = {}
    index = 0
    while index < len(lines) and lines[index][1].lstrip().startswith("#"):
        match = _META_LINE.fullmatch(lines[index][1].strip())
        if match:
            meta[match.group(1)] = _decode(match.group(2).strip())
            key_lines[match.group(1)] = lines[index][0]
        index += 1
    return meta, key_lines, index


def _clean_waypoints(meta: dict[str, Any], line_no: int, source: str, notes: list[str]) -> None:
    """``meta["waypoints"]`` checked, sorted and cleaned (:func:`~.validate.clean_waypoints`)."""
    meta["waypoints"], dropped = clean_waypoints(_waypoints(meta["waypoints"], source, line_no))
    notes.extend(dropped)


def _waypoints(value: Any, source: str, line_no: int) -> FloatArray:
    """Declared waypoints as float rows ``[t_s, x_m, y_m]``; FormatError unless ``value`` is
    a list of such rows of numbers."""
    if not (isinstance(value, list) and all(map(_is_waypoint, value))):
        raise FormatError("waypoints must be a JSON list of [t_s, x_m, y_m] rows of numbers",
                          path=source, line=line_no)
    return np.array([[_float(v) for v in row] for row in value], dtype=float).reshape(-1, 3)


def _is_waypoint(row: Any) -> bool:
    return isinstance(row, list) and len(row) == 3 and all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in row)


def _float(number: float) -> float:
    """``number`` as a float, infinite when it is an integer too large for one."""
    try:
        return float(number)
    except OverflowError:
        return math.copysign(math.inf, number)


def _columns(header: str, source: str, line_no: int, sep: str) -> list[str]:
    """Header names, checked: known, not repeated, required present, groups complete."""
    names = [name.strip() for name in header.split(sep)]
    unknown = [name for name in names if name not in COLUMNS]
    if unknown:
        raise FormatError(f"unknown column names {name_list(unknown, quoted=True)}; pdr-csv "
                          f"columns are {', '.join(COLUMNS)}", path=source, line=line_no)
    repeated = repeated_names(names)
    if repeated:
        raise FormatError(f"repeated column names: {name_list(repeated)}", path=source,
                          line=line_no)
    for group in ((TIME, *ACC), GYRO, MAG):
        missing = [name for name in group if name not in names]
        if missing and (group[0] == TIME or len(missing) < 3):
            raise FormatError(f"missing columns: {', '.join(missing)}", path=source,
                              line=line_no)
    return names


def _decode(text: str) -> Any:
    """A meta value: decoded JSON when ``text`` is JSON, else the text itself."""
    try:
        return json.loads(text)
    except (ValueError, RecursionError):
        return text


def _encode(value: Any) -> str:
    """A meta value as comment text that :func:`_decode` turns back into ``value``."""
    if isinstance(value, str) and value and value == value.strip() and "\n" not in value \
            and "\r" not in value and _decode(value) is value:
        return value
    try:
        return json.dumps(value, ensure_ascii=False)
    except (TypeError, ValueError):
        tolist = getattr(value, "tolist", None)
        return json.dumps(tolist() if callable(tolist) else str(value), ensure_ascii=False)


FORMAT = FormatSpec(
    name=NAME,
    summary="the project's CSV: '# key: value' lines, then header 't_s,acc_x,acc_y,acc_z,...'",
    read=read, sniff=sniff)
