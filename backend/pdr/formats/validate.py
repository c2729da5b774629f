"""The one place where readers' arrays are checked and repaired before becoming a Recording.

:func:`clean_samples` applies these rules, in this order, and says what it did in notes
(plain sentences that end up in ``Recording.notes``):

1. fewer than 2 samples: FormatError;
2. rows with NaN or infinite values (in the time or any sensor), or with a value no sensor
   measures (an axis over 1000 g, 1000 rad/s or 0.1 T: a corrupt field), are dropped and
   counted; more than half of the rows bad: FormatError;
3. time stamps that go backwards: when under 1 % of the steps go back and none by more
   than 1 s, the samples are sorted (stably); otherwise FormatError naming the first line;
4. repeated time stamps: the first sample of each is kept, the rest dropped and counted;
5. median sample rate below 5 Hz or above 2000 Hz: FormatError (wrong time unit, usually);
6. gaps (a step longer than 1 s or than 10 median steps) are kept but listed (at most 5);
7. implausible magnitudes: median |acc| over 50 g, |gyro| over 35 rad/s or |mag| over
   5000 µT are FormatErrors suggesting wrong units; a median |acc| under 2 m/s² or |mag|
   under 1 µT gets a note;
8. a sensor that reads one and the same value in every sample of a recording of 10 s or
   more gets a note: it is stuck, or the logger wrote a placeholder for a sensor it lacked
   (a real sensor's noise moves its last digit).

:func:`clean_stream` applies rules 1-4 to a sensor stream with its own time stamps,
before the reader interpolates it onto the accelerometer's (``samples.resample_onto``).

:func:`clean_waypoints` sorts the ground-truth waypoints a reader declares and drops those
holding NaN or infinity or lying beyond any map (±1e6 m, the server's bound on positions) or
any clock (±1e10 s): the distances to them would overflow.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, NamedTuple

import numpy as np

from ..errors import FormatError
from ..samples import STANDARD_GRAVITY, FloatArray, Recording, resample_onto
from .textio import IntArray, counted

MAX_BAD_SHARE = 0.5
MAX_BACKWARD_SHARE = 0.01
MAX_BACKWARD_JUMP_S = 1.0
MIN_RATE_HZ = 5.0
MAX_RATE_HZ = 2000.0
#: Relative slack of the rate bounds: a 2000 Hz grid's median step is a hair under 0.5 ms
#: in floating point (more so on a Unix clock), and must not read as "above 2000 Hz".
RATE_TOLERANCE = 1e-3
GAP_S = 1.0
GAP_STEPS = 10
LISTED_GAPS = 5
MAX_ACC_MEDIAN = 50 * STANDARD_GRAVITY  # m/s²
MAX_GYRO_MEDIAN = 35.0  # rad/s, about 2000 °/s
MAX_MAG_MEDIAN = 5000.0  # µT, 100 times the Earth's field
#: Per axis, what no accelerometer (m/s²), gyroscope (rad/s) or magnetometer (µT) measures.
SAMPLE_LIMITS = (1000 * STANDARD_GRAVITY, 1000.0, 1e5)
#: A sensor reading one value for this long (s) is stuck, or was never recorded.
STUCK_S = 10.0
MAX_WAYPOINT_M = 1e6
MAX_WAYPOINT_S = 1e10  # some formats keep the Unix time


class Cleaned(NamedTuple):
    """What :func:`clean_samples` returns; unpacks as ``t, acc, gyro, mag, notes``."""

    t: FloatArray
    acc: FloatArray
    gyro: FloatArray | None
    mag: FloatArray | None
    notes: tuple[str, ...]


@dataclass(frozen=True)
class _Rows:
    """Time stamps, aligned sensor arrays and (when known) the file line of each row."""

    t: FloatArray
    arrays: tuple[FloatArray | None, ...]
    lines: IntArray | None
    path: str
    label: str  # "" for a whole recording, else a stream name like "gyroscope"

    def take(self, index: Any) -> _Rows:
        """The rows selected by a boolean mask or an index array."""
        return replace(self, t=self.t[index],
                       arrays=tuple(None if a is None else a[index] for a in self.arrays),
                       lines=None if self.lines is None else self.lines[index])

    def where(self, i: int) -> str:
        """Where row ``i`` is, for a message: its file line, else its index."""
        return f"line {int(self.lines[i])}" if self.lines is not None else f"sample {i}"

    def error(self, message: str, i: int | None = None) -> FormatError:
        """A FormatError for this stream, at row ``i``'s line when known."""
        line = int(self.lines[i]) if i is not None and self.lines is not None else None
        if i is not None and self.lines is None:
            message += f" (at sample {i})"
        return FormatError(self.prefix() + message, path=self.path, line=line)

    def prefix(self) -> str:
        return f"{self.label}: " if self.label else ""


def clean_samples(t: FloatArray, acc: FloatArray, gyro: FloatArray | None,
                  mag: FloatArray | None, *, path: str,
                  lines: IntArray | None = None) -> Cleaned:
    """Check and repair one recording's aligned arrays (rules 1-7 of the module docstring).

    ``lines`` (optional) gives each row's 1-based line in the file, so that errors and
    notes can point at it.
    """
    with np.errstate(all="ignore"):
        rows = _Rows(np.asarray(t, dtype=np.float64), (acc, gyro, mag), lines, path, "")
        rows, impossible = _drop_impossible(rows)
        rows, notes = _repair_time(rows)
        notes = impossible + notes
        _check_rate(rows)
        notes += _gap_notes(rows)
        notes += _magnitude_checks(rows)
        notes += _stuck_notes(rows)
    acc_out, gyro_out, mag_out = rows.arrays
    assert acc_out is not None
    return Cleaned(rows.t, acc_out, gyro_out, mag_out, tuple(notes))


def clean_stream(label: str, t: FloatArray, values: FloatArray, *, path: str,
                 lines: IntArray | None = None) -> tuple[FloatArray, FloatArray, tuple[str, ...]]:
    """Rules 1-4 for one sensor stream (named ``label`` in messages) before resampling."""
    with np.errstate(all="ignore"):
        rows = _Rows(np.asarray(t, dtype=np.float64), (values,), lines, path, label)
        rows, notes = _repair_time(rows)
    assert rows.arrays[0] is not None
    return rows.t, rows.arrays[0], tuple(notes)


def align_stream(t: FloatArray, ts: FloatArray, values: FloatArray) -> tuple[FloatArray, str]:
    """A cleaned stream (``ts``, ``values``) on the time base ``t``, and how, for a note.

    Uses :func:`~pdr.samples.resample_onto`: linear interpolation, the nearest value held
    outside the stream's time span.
    """
    with np.errstate(all="ignore"):
        on_t = resample_onto(t, ts, values)
        outside = int(np.count_nonzero((t < ts[0]) | (t > ts[-1])))
    if len(ts) == len(t) and bool(np.array_equal(ts, t)):
        return on_t, "shares the accelerometer's time stamps"
    how = "interpolated linearly onto the accelerometer's time stamps"
    if outside:
        how += (f" ({counted(outside, 'sample')} outside its time span "
                f"{'holds' if outside == 1 else 'hold'} its nearest value)")
    return on_t, how


def stream_onto(t: FloatArray, label: str, ts: FloatArray, values: FloatArray, *,
                what: str, path: str, lines: IntArray | None, notes: list[str]) -> FloatArray:
    """A sensor stream (``label`` in messages) cleaned by rules 1-4 and put on the time base
    ``t`` (:func:`align_stream`); ``notes`` get ``"<Label>: <what>, <how>."`` and the
    repairs."""
    ts, values, repairs = clean_stream(label, ts, values, path=path, lines=lines)
    on_t, how = align_stream(t, ts, values)
    notes.append(f"{label.capitalize()}: {what}, {how}.")
    notes.extend(repairs)
    return on_t


def optional_stream_onto(t: FloatArray, label: str, ts: FloatArray, values: FloatArray, *,
                         what: str, path: str, lines: IntArray | None,
                         notes: list[str]) -> FloatArray | None:
    """:func:`stream_onto` for a sensor the recording can do without (a gyroscope, a
    magnetometer): samples that do not survive cleaning (fewer than two valid rows, more
    than half of them bad, time running backwards) leave the sensor out, with a note that
    says why, rather than refusing the accelerometer's walk. A file that does not parse is
    still an error, with its line: that is a broken file, not a missing sensor. The caller
    says when no file of the sensor was usable (:func:`no_usable`)."""
    try:
        return stream_onto(t, label, ts, values, what=what, path=path, lines=lines, notes=notes)
    except FormatError as error:
        notes.append(f"{label.capitalize()}: {what} left out ({error.reason}).")
        return None


def no_usable(label: str, notes: list[str]) -> None:
    """The note for a sensor whose every file was left out."""
    notes.append(f"No usable {label} file: no {label}.")


def clean_waypoints(table: FloatArray) -> tuple[list[list[float]], list[str]]:
    """Waypoint rows ``[t_s, x_m, y_m]`` sorted by time (stably), without the rows holding NaN
    or infinity or lying beyond ±1e6 m or ±1e10 s; and a note on those dropped."""
    bounds = np.array([MAX_WAYPOINT_S, MAX_WAYPOINT_M, MAX_WAYPOINT_M])
    with np.errstate(invalid="ignore"):
        good = (np.abs(table) <= bounds).all(axis=1)  # false for NaN
    kept = table[good]
    kept = kept[np.argsort(kept[:, 0], kind="stable")]
    dropped = int(np.count_nonzero(~good))
    notes = [f"Dropped {counted(dropped, 'waypoint')} holding NaN, infinite or out-of-range values "
             f"(beyond ±{MAX_WAYPOINT_M:g} m or ±{MAX_WAYPOINT_S:g} s)."] if dropped else []
    return [[float(v) for v in row] for row in kept.tolist()], notes


def make_recording(*, fmt: str, source: str, t: FloatArray, acc: FloatArray,
                   gyro: FloatArray | None = None, mag: FloatArray | None = None,
                   meta: dict[str, Any], notes: Sequence[str],
                   lines: IntArray | None = None) -> Recording:
    """Clean the arrays with :func:`clean_samples` and build the Recording.

    The reader's own ``notes`` (its assumptions) come first, then the repairs.
    """
    cleaned = clean_samples(t, acc, gyro, mag, path=source, lines=lines)
    return Recording(t=cleaned.t, acc=cleaned.acc, gyro=cleaned.gyro, mag=cleaned.mag,
                     format=fmt, source=source, meta=meta,
                     notes=tuple(notes) + cleaned.notes)


def _repair_time(rows: _Rows) -> tuple[_Rows, list[str]]:
    """Rules 1-4: enough rows, finite values, increasing and distinct time stamps."""
    _require_two(rows)
    rows, notes = _drop_non_finite(rows)
    _require_two(rows)
    rows, sort_notes = _sort_if_slightly_unordered(rows)
    rows, dup_notes = _drop_repeated(rows)
    _require_two(rows)
    return rows, notes + sort_notes + dup_notes


def _require_two(rows: _Rows) -> None:
    if len(rows.t) < 2:
        found = "no samples" if len(rows.t) == 0 else "only 1 sample"
        raise rows.error(f"{found} with valid values; need at least 2")


def _drop_non_finite(rows: _Rows) -> tuple[_Rows, list[str]]:
    """Rule 2: drop rows holding NaN or infinity anywhere."""
    good = np.isfinite(rows.t)
    for arr in rows.arrays:
        if arr is not None:
            good &= np.isfinite(arr).all(axis=1)
    return _drop(rows, ~good, "NaN or infinite values")


def _drop_impossible(rows: _Rows) -> tuple[_Rows, list[str]]:
    """Rule 2: drop rows whose acc, gyro or mag (in that order in ``rows.arrays``) holds a
    finite value beyond :data:`SAMPLE_LIMITS`."""
    bad = np.zeros(len(rows.t), dtype=bool)
    for arr, limit in zip(rows.arrays, SAMPLE_LIMITS, strict=True):
        if arr is not None:
            bad |= (np.isfinite(arr) & (np.abs(arr) > limit)).any(axis=1)
    return _drop(rows, bad, "values no sensor measures (over 1000 g, 1000 rad/s or 0.1 T)")


def _drop(rows: _Rows, bad: Any, what: str) -> tuple[_Rows, list[str]]:
    """The rows not marked ``bad``, and a note on those dropped; FormatError when they are
    more than half."""
    n, count = len(bad), int(np.count_nonzero(bad))
    if count == 0:
        return rows, []
    first = int(np.flatnonzero(bad)[0])
    if count > MAX_BAD_SHARE * n:
        raise rows.error(f"{count} of {n} rows hold {what}, more than half (the first is "
                         "here)", first)
    note = (f"{rows.prefix()}Dropped {count} of {n} samples holding {what} "
            f"(first at {rows.where(first)}).")
    return rows.take(~bad), [note]


def _sort_if_slightly_unordered(rows: _Rows) -> tuple[_Rows, list[str]]:
    """Rule 3: sort a few small backward steps; refuse many or large ones."""
    steps = np.diff(rows.t)
    back = np.flatnonzero(steps < 0) + 1
    if len(back) == 0:
        return rows, []
    first = int(back[0])
    jump = float(np.max(-steps[back - 1]))
    if len(back) >= MAX_BACKWARD_SHARE * len(steps) or jump > MAX_BACKWARD_JUMP_S:
        raise rows.error(
            f"time stamps go backwards ({rows.t[first]:.6f} s after {rows.t[first - 1]:.6f} s; "
            f"{len(back)} of {len(steps)} steps go back, by up to {jump:.3g} s)", first)
    order = np.argsort(rows.t, kind="stable")
    note = (f"{rows.prefix()}Sorted the samples by time: {len(back)} time stamps went "
            f"backwards, by up to {jump:.3g} s (first at {rows.where(first)}).")
    return rows.take(order), [note]


def _drop_repeated(rows: _Rows) -> tuple[_Rows, list[str]]:
    """Rule 4: keep the first sample of each repeated time stamp."""
    keep = np.concatenate(([True], np.diff(rows.t) != 0))
    dropped = int(np.count_nonzero(~keep))
    if dropped == 0:
        return rows, []
    first = int(np.flatnonzero(~keep)[0])
    note = (f"{rows.prefix()}Dropped {counted(dropped, 'sample')} whose time stamp repeated "
            f"the one before (kept the first; first at {rows.where(first)}).")
    return rows.take(keep), [note]


def _check_rate(rows: _Rows) -> None:
    """Rule 5: a median rate outside 5-2000 Hz means the time unit is wrong."""
    step = float(np.median(np.diff(rows.t)))
    rate = 1.0 / step
    if MIN_RATE_HZ * (1 - RATE_TOLERANCE) <= rate <= MAX_RATE_HZ * (1 + RATE_TOLERANCE):
        return
    hint = ("; are the time stamps in milliseconds instead of seconds?"
            if 1.0 <= step <= 1000.0 else "; are the time stamps in seconds?")
    side = f"below {MIN_RATE_HZ:g}" if rate < MIN_RATE_HZ else f"above {MAX_RATE_HZ:g}"
    raise rows.error(f"median sample rate {rate:.3g} Hz (step {step:.3g} s) is {side} Hz{hint}")


def _gap_notes(rows: _Rows) -> list[str]:
    """Rule 6: list the first gaps (steps over 1 s or over 10 median steps)."""
    steps = np.diff(rows.t)
    limit = min(GAP_S, GAP_STEPS * float(np.median(steps)))
    gaps = np.flatnonzero(steps > limit)
    if len(gaps) == 0:
        return []
    listed = ", ".join(
        f"{steps[i]:.3g} s after {rows.t[i] - rows.t[0]:.3f} s ({rows.where(int(i) + 1)})"
        for i in gaps[:LISTED_GAPS])
    more = f", and {len(gaps) - LISTED_GAPS} more" if len(gaps) > LISTED_GAPS else ""
    return [f"Kept {counted(len(gaps), 'gap')} longer than {limit:.3g} s in the time stamps: "
            f"{listed}{more}."]


def _stuck_notes(rows: _Rows) -> list[str]:
    """Rule 8: sensors whose every sample is the same."""
    if len(rows.t) < 2 or rows.t[-1] - rows.t[0] < STUCK_S:
        return []
    notes = []
    for name, values in zip(("accelerometer", "gyroscope", "magnetometer"), rows.arrays,
                            strict=True):
        if values is not None and bool(np.all(values == values[0])):
            reading = ", ".join(f"{v:g}" for v in values[0])
            notes.append(f"The {name} reads ({reading}) in every sample: it is stuck, or the "
                         "logger filled in a sensor it did not have.")
    return notes


def _magnitude_checks(rows: _Rows) -> list[str]:
    """Rule 7: medians of the sensor magnitudes that suggest the wrong units."""
    acc, gyro, mag = (None if a is None else float(np.median(np.linalg.norm(a, axis=1)))
                      for a in rows.arrays)
    if acc is not None and acc > MAX_ACC_MEDIAN:
        raise rows.error(f"median |acc| is {acc:.3g} m/s², over 50 g: the accelerometer is "
                         "probably not in m/s² (mg? raw counts?)")
    if gyro is not None and gyro > MAX_GYRO_MEDIAN:
        raise rows.error(f"median |gyro| is {gyro:.3g} rad/s: the gyroscope is probably in "
                         "degrees per second, not rad/s")
    if mag is not None and mag > MAX_MAG_MEDIAN:
        raise rows.error(f"median |mag| is {mag:.3g} µT: the magnetometer is probably not "
                         "in µT (nT? raw counts?)")
    notes = []
    if acc is not None and acc < 2.0:
        notes.append(f"Median |acc| is only {acc:.3g} m/s² (gravity is 9.81): the values may "
                     "be in g, or have gravity removed.")
    if mag is not None and mag < 1.0:
        notes.append(f"Median |mag| is only {mag:.3g} µT (the Earth's field is 25-65 µT): "
                     "the values may be in gauss, or the magnetometer may be off.")
    return notes
