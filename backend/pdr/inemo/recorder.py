"""Writing iNEMO Suite GUI logs (formats §2): the row format and the append-only live writer.

The file is what :mod:`pdr.formats.inemo_log` reads by default: one header line naming the
columns (:func:`~pdr.inemo.logcolumns.write_columns`, e.g. ``Time[ms],AccX[mg],...``), then
comma-separated rows of time in ms, acceleration in mg, angular rate in dps, magnetic field
in mGauss, pressure in 0.1 mbar, temperature in 0.1 °C; ``\\n`` line ends.

Numbers: time with 15 significant digits, sensor values with 12. A value that was an
integer in board units (everything a calibrated board sends) is written as that integer,
so reading it back gives bit-identical SI values (:mod:`.units` multiplies by the same
factor both ways).

:class:`InemoLogWriter` records a live session as it arrives: the file is opened for
appending only, complete lines are handed to the operating system in one ``write`` at most
every ``flush_interval_s`` (0.5 s by default; so a crash of the process or an unplug loses
at most that, and lines are never cut by the program itself). The rows are formatted at
that flush, all at once (a live board brings one or two samples a batch: formatting each
batch on its own cost more than the rest of the recording); the bytes are the same.
With ``fsync=True`` each flush also reaches the disk (surviving a power cut), at a cost a
thousand boards may not afford.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from datetime import datetime
from pathlib import Path

import numpy as np

from ..samples import FloatArray
from ..sources.base import SampleBatch
from . import units
from .errors import DeviceError
from .logcolumns import write_columns
from .output_mode import OutputMode, Sensor

#: Roles in the order columns are written (formats §2).
ROLE_ORDER = ("time", "acc", "gyro", "mag", "pressure", "temperature")
#: SI -> written unit, per role: the calibrated board units.
WRITE_SCALES: dict[str, units.Scale] = units.CALIBRATED_SCALES
#: Batch channel names of pressure and temperature (SI), see :class:`SampleBatch`.
CHANNELS = {"pressure": "pressure_pa", "temperature": "temperature_c"}
TIME_FORMAT, VALUE_FORMAT = "%.15g", "%.12g"


def header_line(roles: Sequence[str]) -> str:
    """The header line (with its line end) for the given roles, time first."""
    return ",".join(write_columns(tuple(roles))) + "\n"


def format_rows(t: FloatArray, sensors: dict[str, FloatArray]) -> str:
    """Rows for ``t`` (s) and SI arrays per role (in :data:`ROLE_ORDER`), each line ended."""
    blocks = [np.asarray(t, dtype=np.float64).reshape(-1, 1) / units.MILLISECOND]
    for role in ROLE_ORDER[1:]:
        if role in sensors:
            values = WRITE_SCALES[role].from_si(sensors[role])
            blocks.append(values.reshape(len(t), -1))
    table = np.hstack(blocks)
    if not len(table):
        return ""
    row = ",".join([TIME_FORMAT] + [VALUE_FORMAT] * (table.shape[1] - 1)) + "\n"
    out: list[str] = []
    for start in range(0, len(table), _FORMAT_ROWS):  # one `%` for many rows
        part = table[start:start + _FORMAT_ROWS]
        out.append((row * len(part)) % tuple(part.ravel().tolist()))
    return "".join(out)


#: Rows formatted by one ``%`` (and its format string) in :func:`format_rows`.
_FORMAT_ROWS = 4096


def max_row_bytes(roles: Sequence[str]) -> int:
    """The longest a row of these sensor roles can be: any float64 in ``%.15g`` takes at most
    22 characters (``-1.23456789012345e-308``), in ``%.12g`` at most 19."""
    width = sum(len(WRITE_SCALES[role].factors) for role in roles)
    return 22 + width * (1 + 19) + 1


def roles_for(mode: OutputMode) -> tuple[str, ...]:
    """The sensor columns a log of this output mode holds (raw pressure and temperature
    have no documented scale, so they are left out in raw mode; see :mod:`.units`)."""
    bits = {"acc": Sensor.ACC, "gyro": Sensor.GYRO, "mag": Sensor.MAG,
            "pressure": Sensor.PRESSURE, "temperature": Sensor.TEMPERATURE}
    return tuple(role for role in ROLE_ORDER[1:] if bits[role] in mode.sensors
                 and not (mode.raw and role in CHANNELS))


def log_file_name(when: datetime, prefix: str = "iNemo") -> str:
    """The GUI's naming (formats §2): ``iNemo_DDMMYYYY_HHMMSS.tsv``."""
    return f"{prefix}_{when:%d%m%Y_%H%M%S}.tsv"


#: Most a log keeps in memory while it cannot be written (a full disk), in bytes: some
#: three hours at 50 Hz. Rows beyond it are dropped and counted.
MAX_QUEUED_BYTES = 64 * 2**20
#: While writes fail, how often they are tried again (s).
RETRY_S = 5.0


class InemoLogWriter:
    """Append samples to a GUI log as they arrive; flushed at least every ``flush_interval_s``.

    ``roles`` are the sensors written after the time column (acc first, always). A write
    that fails (a full disk) loses nothing: what was not written stays queued, up to
    :data:`MAX_QUEUED_BYTES`, and goes out at the next flush that can write it; ``error``
    says why meanwhile (None once it is written), ``rows_dropped`` counts rows beyond it.
    """

    def __init__(self, path: str | Path, roles: Sequence[str] = ROLE_ORDER[1:], *,
                 flush_interval_s: float = 0.5, fsync: bool = False,
                 clock: Callable[[], float] = time.monotonic) -> None:
        unknown = [r for r in roles if r not in WRITE_SCALES]
        if unknown or not roles or roles[0] != "acc":
            raise DeviceError(f"a log needs the accelerometer first and known sensors, not "
                              f"{list(roles)}")
        self.path = Path(path)
        self.roles = tuple(roles)
        self._interval, self._fsync, self._clock = flush_interval_s, fsync, clock
        self._pending: list[str] = []  # formatted rows
        # rows not yet formatted: their values (SI) as floats, time and per role
        self._times: list[float] = []
        self._values: dict[str, list[list[float]]] = {role: [] for role in self.roles}
        self._row_count = 0
        self._row_bytes = max_row_bytes(self.roles)
        self._unwritten = b""  # what a failed write left, from a line's start
        self._retry_at = 0.0
        self._queued_bytes = 0
        self._last_flush = clock()
        self.samples_written = 0
        self.rows_dropped = 0
        self.error: str | None = None
        self._fd = self._open()

    @classmethod
    def create(cls, folder: str | Path, roles: Sequence[str] = ROLE_ORDER[1:], *,
               when: datetime | None = None, **options: object) -> InemoLogWriter:
        """A new log in ``folder`` (created when missing) named as the GUI names them."""
        target = Path(folder)
        try:
            target.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise DeviceError(f"cannot create the recordings folder {target} "
                              f"({exc.strerror or exc})") from None
        name = log_file_name(when or datetime.now())
        path, n = target / name, 2
        while path.exists():
            path, n = target / f"{Path(name).stem}_{n}.tsv", n + 1
        return cls(path, roles, **options)  # type: ignore[arg-type]

    def _open(self) -> int:
        try:
            fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
            if os.fstat(fd).st_size == 0:
                os.write(fd, header_line(("time", *self.roles)).encode("ascii"))
        except OSError as exc:
            raise DeviceError(f"cannot open the log {self.path} for appending "
                              f"({exc.strerror or exc})") from None
        return fd

    @property
    def closed(self) -> bool:
        return self._fd < 0

    def append(self, batch: SampleBatch) -> None:
        """Queue a batch's rows; flushes when the last flush is ``flush_interval_s`` old."""
        if self.closed:
            raise DeviceError(f"the log {self.path.name} is closed")
        if len(batch):
            if self._queued_bytes + self._row_count * self._row_bytes >= MAX_QUEUED_BYTES:
                self._format_rows()  # the rows held may reach the limit: count them exactly
            if self._queued_bytes >= MAX_QUEUED_BYTES:
                self.rows_dropped += len(batch)
            else:
                n = len(batch)  # copied out as floats: the arrays are the pipeline's
                for role, values in self._sensors(batch).items():
                    self._values[role] += np.asarray(values, dtype=np.float64).reshape(
                        n, -1).tolist()
                self._times += np.asarray(batch.t, dtype=np.float64).reshape(n).tolist()
                self._row_count += n
                self.samples_written += len(batch)
        self.tick()

    def _format_rows(self) -> None:
        """Format the rows held so far (in one go) into the queued lines."""
        if not self._row_count:
            return
        t = np.array(self._times, dtype=np.float64)
        sensors = {role: np.array(rows, dtype=np.float64) for role, rows in self._values.items()}
        self._times, self._row_count = [], 0
        self._values = {role: [] for role in self.roles}
        text = format_rows(t, sensors)
        self._pending.append(text)
        self._queued_bytes += len(text)

    def tick(self) -> None:
        """Flush if the last flush is older than the interval (call it when idle, too)."""
        if self._clock() - self._last_flush >= self._interval:
            self.flush()

    def flush(self, *, force: bool = False) -> None:
        """Hand every queued line to the operating system in one write. What it does not
        take (a full disk) stays queued, and a line it took only part of is cut back off
        the file, so the log never holds a cut line; while writes fail, they are tried
        again every :data:`RETRY_S` (or when ``force``), not at every flush."""
        now = self._clock()
        self._last_flush = now
        if self.closed or not (self._unwritten or self._pending or self._row_count):
            return
        if self.error is not None and now < self._retry_at and not force:
            return
        self._format_rows()
        data = self._unwritten + "".join(self._pending).encode("ascii")
        self._pending = []
        written = 0
        try:
            while written < len(data):
                written += os.write(self._fd, data[written:])
            if self._fsync:
                os.fsync(self._fd)
        except OSError as exc:
            whole = data.rfind(b"\n", 0, written) + 1  # the complete lines that went out
            keep = whole
            if whole < written:
                try:  # the file ends with what this write took (appends only)
                    os.ftruncate(self._fd, os.fstat(self._fd).st_size - (written - whole))
                except OSError:  # the cut line stays: the rest of it goes next, to end it
                    keep = written
            self._unwritten = data[keep:]
            self._queued_bytes = len(self._unwritten)
            self.error = f"cannot write the log {self.path.name} ({exc.strerror or exc})"
            self._retry_at = now + RETRY_S
            return
        self._unwritten, self._queued_bytes = b"", 0
        self.error = None

    def close(self) -> None:
        """Flush and close (idempotent); DeviceError when rows could not be written."""
        if self.closed:
            return
        try:
            self.flush(force=True)
        finally:
            os.close(self._fd)
            self._fd = -1
        if self.error is not None or self.rows_dropped:
            lost = self.rows_dropped + self._unwritten.count(b"\n") + self._row_count + \
                sum(chunk.count("\n") for chunk in self._pending)
            raise DeviceError(f"{self.error or 'the log was full'}: {lost} rows of "
                              f"{self.path.name} were not written")

    def __enter__(self) -> InemoLogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _sensors(self, batch: SampleBatch) -> dict[str, FloatArray]:
        out: dict[str, FloatArray] = {}
        for role in self.roles:
            values = batch.channels.get(CHANNELS[role]) if role in CHANNELS else \
                getattr(batch, role)
            if values is None:
                raise DeviceError(f"the log {self.path.name} has {role} columns but a batch "
                                  "carries no such samples")
            out[role] = values
        return out
