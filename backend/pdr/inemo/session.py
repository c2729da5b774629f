"""A device session with an iNEMO V2 board over pyserial (formats §1).

``open()`` opens the port, sends Connect and Stop acquisition (a host that died may have
left the board acquiring; its frames are dropped), reads the versions, MCU id and libraries,
and sets the output mode (read back with Get output mode: AHRS forces 50 Hz). ``start()`` and
``stop()`` send Start and Stop acquisition. ``poll()`` reads what has arrived and returns
source events (:mod:`pdr.sources.base`): :class:`SampleBatch` in SI units with session time
stamps (:mod:`.timestamps`) and arrival times, and :class:`Problem` for lost frames
(counter gaps), discarded bytes, a disconnection and a reconnection.

Errors: a NACK is a :class:`~.errors.NackError` naming the command and the code's meaning,
no answer in time a :class:`~.errors.DeviceTimeout`, a port that cannot be opened a
:class:`~.errors.DeviceError`.

Reconnection: when the port vanishes (read or write fails, as when a USB board is unplugged
or the emulator's pty closes) the session keeps every frame already parsed, drops the
truncated tail, reports ``disconnected``, and then tries to reopen the same path every
``reconnect_interval_s``; when it succeeds it connects, sets the same output mode, restarts
the acquisition if it was running, and reports ``reconnected`` with the gap. The recorder
(an :class:`~.recorder.InemoLogWriter`) stays open throughout, so the recording continues
in the same file.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal, Protocol, TypeVar

import numpy as np
import serial

from ..samples import FloatArray
from ..sources.base import Problem, SampleBatch, SourceEvent
from . import protocol as p
from .data import DataLayout, layout_of
from .errors import DeviceError, DeviceTimeout, NackError, PortLost, ProtocolError
from .output_mode import OutputMode, Sensor
from .parser import IDLE_S, FrameParser, ParserStats
from .recorder import InemoLogWriter
from .timestamps import FrameClock
from .units import scales

State = Literal["closed", "idle", "acquiring", "reconnecting"]
READ_SIZE = 4096
T = TypeVar("T")


class SerialPort(Protocol):
    """The part of ``serial.Serial`` the session uses."""

    timeout: float | None

    @property
    def in_waiting(self) -> int: ...

    def read(self, size: int = 1) -> bytes: ...

    def write(self, data: bytes, /) -> int | None: ...

    def reset_input_buffer(self) -> None: ...

    def close(self) -> None: ...


def open_serial(path: str) -> SerialPort:
    """Open ``path`` (or a pyserial URL such as ``loop://``) for a board: raw, 115200 baud
    (USB virtual COM port: the rate is ignored), exclusive."""
    port = serial.serial_for_url(path, baudrate=115200, timeout=0, write_timeout=1.0,
                                 do_not_open=True)
    if isinstance(port, serial.Serial) and not path.startswith(("loop://", "socket://")):
        port.exclusive = True
    port.open()
    return port


@dataclass(frozen=True)
class DeviceInfo:
    """What the board says about itself (formats §1: Get firmware/hardware version, Get MCU
    id, Get libraries); None where it refused to say."""

    firmware: str | None
    hardware: str | None
    mcu_id: str | None
    libraries: p.Library | None


class DeviceSession:
    """One board on one serial path; see the module docstring."""

    def __init__(self, port: str, mode: OutputMode | None = None, *,
                 recorder: InemoLogWriter | None = None, answer_timeout_s: float = 1.0,
                 reconnect: bool = True, reconnect_interval_s: float = 0.2,
                 reconnect_timeout_s: float | None = None,
                 opener: Callable[[str], SerialPort] = open_serial,
                 clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        self.path = port
        self.mode = mode or OutputMode()
        _require_acc(self.mode)
        self.recorder = recorder
        self.answer_timeout_s = answer_timeout_s
        self.reconnect, self.reconnect_interval_s = reconnect, reconnect_interval_s
        self.reconnect_timeout_s = reconnect_timeout_s
        self._opener, self._clock, self._sleep = opener, clock, sleep
        self._port: SerialPort | None = None
        self._parser = FrameParser("host", layout_of(self.mode))
        self._timestamps = FrameClock()
        self._pending: list[tuple[p.Frame, float]] = []
        self._events: list[SourceEvent] = []
        self._recording_error: str | None = None  # the recorder's, as last reported
        self._lock = threading.RLock()
        self._lost_since: float | None = None
        self._next_try = 0.0
        self._acquire_after_reconnect = False
        self._discarded_reported = 0
        self._last_data = 0.0
        self.state: State = "closed"
        self.info: DeviceInfo | None = None
        self.traces: deque[str] = deque(maxlen=100)
        self.samples_received = 0
        self.reconnections = 0
        self.stale_answers = 0
        self.stale_frames = 0  # data frames of an acquisition not this session's (dropped)
        self._other_board: str | None = None  # the MCU id of another board found at the path
        self._decoding_of: OutputMode | None = None  # the mode _decoding_cache is for
        self._decoding_cache: tuple[DataLayout, list[tuple[str, str | None, Any]]]

    # --- life cycle ---------------------------------------------------------------------

    def open(self) -> DeviceInfo:
        """Open the port, connect, read the board's identity and set the output mode."""
        with self._lock:
            if self.state != "closed":
                raise DeviceError(f"the session on {self.path} is already open")
            self._port = self._open_port()
            try:
                self._handshake()
            except BaseException:
                self._drop_port()
                raise
            self.state = "idle"
            assert self.info is not None
            return self.info

    def set_output_mode(self, mode: OutputMode) -> OutputMode:
        """Set (and read back) the output mode; only while not acquiring."""
        with self._lock:
            self._require("idle")
            _require_acc(mode)
            self._apply_mode(mode)
            return self.mode

    def start(self) -> None:
        """Start acquisition (formats §1: Start acquisition, id 0x52)."""
        with self._lock:
            self._require("idle")
            self._begin_acquisition()
            self.state = "acquiring"

    def stop(self) -> None:
        """Stop acquisition; frames already on the line are still parsed and returned."""
        with self._lock:
            if self.state == "reconnecting":
                self._acquire_after_reconnect = False
                return
            self._require("acquiring")
            self._request(p.stop_acquisition())
            self.state = "idle"

    def close(self) -> None:
        """Stop, disconnect and close the port (best effort), then close the recorder."""
        with self._lock:
            if self._port is not None:
                for frame in ((p.stop_acquisition(),) if self.state == "acquiring" else ()) + \
                        (p.disconnect(),):
                    try:
                        self._request(frame, timeout_s=min(self.answer_timeout_s, 0.5))
                    except (DeviceError, ProtocolError):
                        break
                self._drop_port()
            try:
                self._flush_pending()
            finally:  # the log is closed (what it holds written) even if the last batch fails
                self.state = "closed"
                if self.recorder is not None:
                    self.recorder.close()

    def __enter__(self) -> DeviceSession:
        if self.state == "closed":
            self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- reading ------------------------------------------------------------------------

    def poll(self, timeout_s: float = 0.1) -> list[SourceEvent]:
        """Read for up to ``timeout_s`` (returning early once something arrived) and return
        the events: samples, lost frames, discarded bytes, disconnection, reconnection."""
        with self._lock:
            if self.state == "reconnecting":
                self._try_reconnect(timeout_s)
            elif self.state != "closed":
                self._read_once(timeout_s)
            self._flush_pending()
            if self.recorder is not None:
                self.recorder.tick()
                self._recording_state()
            events, self._events = self._events, []
            return events

    def request(self, frame: p.Frame, timeout_s: float | None = None) -> p.Frame:
        """Send a host command and return its ACK (NackError, DeviceTimeout otherwise)."""
        with self._lock:
            if self._port is None:
                raise DeviceError(f"the session on {self.path} is not connected "
                                  f"(state {self.state})")
            return self._request(frame, timeout_s)

    @property
    def parser_stats(self) -> ParserStats:
        """Bytes, frames, discarded bytes and lost frames seen on this session's line(s)."""
        return self._parser.stats

    def _recording_state(self) -> None:
        """A problem when the log stops being written (a full disk) and when it resumes;
        acquisition goes on either way, and the rows wait in memory."""
        recorder = self.recorder
        assert recorder is not None
        if recorder.error == self._recording_error:
            return
        if recorder.error is not None:
            self._events.append(Problem("recording_failed", f"{recorder.error}: the samples "
                                        "wait in memory and are written when it can be",
                                        t=self._timestamps.last_t))
        else:
            self._events.append(Problem("recording_resumed", f"the log {recorder.path.name} "
                                        "is written again, nothing lost",
                                        t=self._timestamps.last_t))
        self._recording_error = recorder.error

    # --- internals: requests ------------------------------------------------------------

    def _handshake(self) -> None:
        self._request(p.connect())
        self._stop_leftover_acquisition()
        self.info = DeviceInfo(
            firmware=self._optional(p.get_firmware_version(), p.decode_string),
            hardware=self._optional(p.get_hardware_version(), p.decode_string),
            mcu_id=self._optional(p.get_mcu_id(), p.decode_mcu_id),
            libraries=self._optional(p.get_libraries(), p.decode_libraries))
        self._apply_mode(self.mode)

    def _apply_mode(self, mode: OutputMode) -> None:
        """Set ``mode``, read back what the board uses, and expect its data layout."""
        self._request(p.set_output_mode(mode))
        self.mode = _checked_mode(self._request(p.get_output_mode()).payload, mode)
        self._parser.set_layout(layout_of(self.mode))

    def _optional(self, frame: p.Frame, decode: Callable[[bytes], T]) -> T | None:
        try:
            return decode(self._request(frame).payload)
        except (NackError, ProtocolError):
            return None

    def _begin_acquisition(self) -> None:
        self._flush_pending()
        self._request(p.start_acquisition())
        self._parser.new_acquisition()
        self._timestamps.new_acquisition(self.mode.effective_rate_hz)

    def _request(self, frame: p.Frame, timeout_s: float | None = None) -> p.Frame:
        """Write ``frame`` and read until its ACK or NACK; data frames read meanwhile are
        kept. Stale answers to other commands are ignored."""
        port = self._port
        if port is None:
            raise DeviceError(f"the port {self.path} is not open")
        label = p.command_label(frame.msg_id)
        try:
            port.write(frame.encode())
        except serial.SerialTimeoutException:
            raise DeviceTimeout(f"{self.path}: could not send {label}: the port does not "
                                "accept data") from None
        except (serial.SerialException, OSError) as exc:
            self._port_failed(exc)
            raise DeviceError(f"{self.path}: the port vanished while sending {label}") from None
        deadline = self._clock() + (self.answer_timeout_s if timeout_s is None else timeout_s)
        while True:
            answer = self._answer_to(frame.msg_id)
            if answer is not None:
                return answer
            remaining = deadline - self._clock()
            if remaining <= 0:
                raise DeviceTimeout(f"{self.path}: no answer to {label} within "
                                    f"{self.answer_timeout_s:g} s")
            if not self._read_once(min(remaining, 0.05)) and self._port is None:
                raise DeviceError(f"{self.path}: the port vanished while waiting for the "
                                  f"answer to {label}")

    def _answer_to(self, msg_id: int) -> p.Frame | None:
        """Take the ACK/NACK for ``msg_id`` from the frames read so far, if there is one."""
        for index, (frame, _) in enumerate(self._pending):
            if frame.control in (p.Control.ACK, p.Control.NACK) and frame.msg_id == msg_id:
                del self._pending[index]
                if frame.control == p.Control.NACK:
                    code = p.nack_code(frame)
                    raise NackError(p.command_label(msg_id), code, p.nack_meaning(code))
                return frame
        return None

    # --- internals: bytes in ------------------------------------------------------------

    def _read_once(self, timeout_s: float) -> bool:
        """One read of what has arrived (waiting up to ``timeout_s`` for the first byte);
        returns whether anything arrived."""
        port = self._port
        if port is None:
            return False
        data = b""
        try:
            _set_timeout(port, max(timeout_s, 0.0))
            data = port.read(max(1, min(port.in_waiting, READ_SIZE)))
            if data and port.in_waiting:
                _set_timeout(port, 0)
                data += port.read(port.in_waiting)
        except (serial.SerialException, OSError, TypeError, AttributeError) as exc:
            if data:  # read before the port failed: parsed, not lost
                self._ingest(data)
            self._port_failed(exc)
            return False
        if not data:
            arrived = self._clock()
            if self._parser.pending and arrived - self._last_data >= IDLE_S:
                self._take(self._parser.drain(), arrived)
            return False
        self._ingest(data)
        return True

    def _ingest(self, data: bytes) -> None:
        self._last_data = arrived = self._clock()
        self._take(self._parser.feed(data), arrived)

    def _take(self, frames: list[p.Frame], arrived: float) -> None:
        for frame in frames:
            if frame.control == p.Control.TRACE:
                self.traces.append(p.decode_string(frame.payload))
            else:
                self._pending.append((frame, arrived))

    def _flush_pending(self) -> None:
        """Turn the data frames read so far into one batch. Called between requests, so
        answers still held are stale (to a command that timed out) and are dropped."""
        data = [(f, t) for f, t in self._pending if f.control == p.Control.DATA]
        self.stale_answers += len(self._pending) - len(data)
        self._pending = []
        self._report_discarded()
        if data and not self._timestamps.started:  # an acquisition a dead host left running
            self.stale_frames += len(data)
            data = []
        if not data:
            return
        batch, jumps = self._batch(data)
        if jumps:
            self._events.append(Problem(
                "counter_jump", f"{self.path}: {jumps} data frames carried a sample counter "
                "the host clock does not bear out (corrupted on the line); taken as "
                "consecutive", t=float(batch.t[0]), count=jumps))
        lost = int(batch.channels["lost_before"].sum())
        if lost:
            first = int(np.flatnonzero(batch.channels["lost_before"])[0])
            self._events.append(Problem(
                "lost_frames", f"{self.path}: {lost} data frames lost (sample counter gaps)",
                t=float(batch.t[first]), count=lost, gap_s=lost / self.mode.effective_rate_hz))
        self._events.append(batch)
        self.samples_received += len(batch)
        if self.recorder is not None:
            self.recorder.append(batch)

    def _batch(self, data: list[tuple[p.Frame, float]]) -> tuple[SampleBatch, int]:
        """The data frames as samples, and how many counter jumps were not believed."""
        codec, conversions = self._decoding()
        size = codec.size
        payloads: list[bytes] = []
        claimed_list: list[int] = []
        host_list: list[float] = []
        for frame, arrived in data:
            if len(frame.payload) == size:
                payloads.append(frame.payload)
                claimed_list.append(frame.lost_before)
                host_list.append(arrived)
        values = codec.decode_many(b"".join(payloads))
        counters = values["counter"].astype(np.float64)
        claimed = np.array(claimed_list, dtype=np.float64)
        host = np.array(host_list, dtype=np.float64)
        t, lost = self._timestamps.stamp(counters, claimed, host)
        channels = {"counter": counters, "lost_before": lost,
                    "host_t": self._timestamps.session_time(host)}
        sensors: dict[str, FloatArray] = {}
        for field, channel, factors in conversions:  # si = value × factor (units.Scale)
            converted = values[field].astype(np.float64) * factors
            if channel is None:
                sensors[field] = converted
            else:
                channels[channel] = converted
        jumps = int(np.count_nonzero(lost != claimed))
        return SampleBatch(t=t, acc=sensors["acc"], gyro=sensors.get("gyro"),
                           mag=sensors.get("mag"), channels=channels,
                           index=self.samples_received), jumps

    def _decoding(self) -> tuple[DataLayout, list[tuple[str, str | None, Any]]]:
        """The payload layout of the current mode and its conversions to SI (field, batch
        channel or None for a sensor, factors), made again when the mode changes."""
        mode = self.mode
        if self._decoding_of is not mode:
            codec = layout_of(mode)
            sc = scales(mode.raw)
            conversions: list[tuple[str, str | None, Any]] = []
            for field, channel in (("acc", None), ("gyro", None), ("mag", None),
                                   ("pressure", "pressure_pa"),
                                   ("temperature", "temperature_c")):
                if field in codec.fields and field in sc:
                    conversions.append((field, channel, sc[field].si_factors))
            self._decoding_cache = (codec, conversions)
            self._decoding_of = mode
        return self._decoding_cache

    def _report_discarded(self) -> None:
        discarded = self._parser.stats.discarded_bytes
        if discarded > self._discarded_reported:
            count = discarded - self._discarded_reported
            self._discarded_reported = discarded
            self._events.append(Problem("discarded_bytes", f"{self.path}: discarded {count} "
                                        "bytes that were not frames", count=count,
                                        t=self._timestamps.last_t))

    # --- internals: port loss and reconnection --------------------------------------------

    def _open_port(self) -> SerialPort:
        try:
            port = self._opener(self.path)
            port.reset_input_buffer()
        except (serial.SerialException, OSError, ValueError) as exc:
            raise DeviceError(f"cannot open the serial port {self.path} ({_reason(exc)})") \
                from None
        return port

    def _port_failed(self, exc: BaseException) -> None:
        """The port vanished: keep what was parsed, report, and start reconnecting (unless
        this was while opening, or during a reconnection attempt: then just drop it)."""
        if self.state in ("closed", "reconnecting"):
            self._drop_port()
            return
        was_acquiring = self.state == "acquiring"
        self._drop_port()
        self._flush_pending()
        if self.recorder is not None:
            self.recorder.flush()
        self._events.append(Problem("disconnected", f"{self.path}: the port vanished "
                                    f"({_reason(exc)})", t=self._timestamps.last_t))
        self._lost_since = self._clock()
        self._next_try = self._lost_since + self.reconnect_interval_s
        self._acquire_after_reconnect = was_acquiring
        self.state = "reconnecting" if self.reconnect else "closed"

    def _drop_port(self) -> None:
        port, self._port = self._port, None
        if port is not None:
            with contextlib.suppress(serial.SerialException, OSError):
                port.close()
        self._report_discarded()  # junk read before the truncated frame, if any
        truncated = self._parser.close()
        if truncated:
            self._events.append(Problem("discarded_bytes", f"{self.path}: dropped a truncated "
                                        f"frame ({truncated} bytes)", count=truncated,
                                        t=self._timestamps.last_t))
            self._discarded_reported = self._parser.stats.discarded_bytes

    def _try_reconnect(self, timeout_s: float) -> None:
        deadline = self._clock() + timeout_s
        while self.state == "reconnecting":
            now = self._clock()
            if self._gave_up(now):
                return
            if now >= self._next_try:
                self._next_try = now + self.reconnect_interval_s
                if self._reopen():
                    return
            if self._clock() >= deadline:
                return
            self._sleep(max(min(self._next_try, deadline) - self._clock(), 0.0))

    def _gave_up(self, now: float) -> bool:
        if self.reconnect_timeout_s is None or self._lost_since is None:
            return False
        if now - self._lost_since < self.reconnect_timeout_s:
            return False
        self.state = "closed"
        if self.recorder is not None:
            self.recorder.close()
        raise PortLost(f"{self.path}: the port did not come back within "
                       f"{self.reconnect_timeout_s:g} s")

    def _reopen(self) -> bool:
        """One attempt: open, connect, set the mode, restart acquisition if it ran."""
        try:
            self._port = self._open_port()
            self._parser.reset()
            self._request(p.connect())
            if not self._same_board():
                self._drop_port()
                return False
            self._stop_leftover_acquisition()
            self._request(p.set_output_mode(self.mode))
            if self._acquire_after_reconnect:
                self._begin_acquisition()
        except (DeviceError, ProtocolError):
            self._drop_port()
            return False
        self.state = "acquiring" if self._acquire_after_reconnect else "idle"
        self._acquire_after_reconnect = False
        self._other_board = None  # a board found there in a later loss is said again
        self.reconnections += 1
        gap = self._timestamps.gap_before_next(self._clock())
        since = self._clock() - (self._lost_since or self._clock())
        self._events.append(Problem("reconnected", f"{self.path}: the port is back after "
                                    f"{since:.2f} s; acquisition resumed" if
                                    self.state == "acquiring" else
                                    f"{self.path}: the port is back after {since:.2f} s",
                                    t=self._timestamps.last_t, gap_s=gap))
        return True

    def _stop_leftover_acquisition(self) -> None:
        """Stop an acquisition the board kept running: one a host that died left (a crashed
        server), or one a USB glitch that did not cut the board's power interrupted. A
        board acquiring refuses Set output mode (NACK 3); a NACK or no answer here means
        it was not acquiring."""
        with contextlib.suppress(NackError, DeviceTimeout):
            self._request(p.stop_acquisition())

    def _same_board(self) -> bool:
        """Whether the board that answered at the path is the one that was lost (by its
        MCU id): a serial path is reused, and another board there must not be taken over,
        mixing its samples into this session's log. Said once per other board."""
        known = self.info.mcu_id if self.info is not None else None
        if known is None:
            return True
        found = self._optional(p.get_mcu_id(), p.decode_mcu_id)
        if found is None or found == known:
            return True
        if found != self._other_board:
            self._other_board = found
            self._events.append(Problem("device_error", f"{self.path}: another board (MCU id "
                                        f"{found}) answered at this port; waiting for board "
                                        f"{known}", t=self._timestamps.last_t))
        with contextlib.suppress(DeviceError, ProtocolError):
            self._request(p.disconnect(), timeout_s=min(self.answer_timeout_s, 0.5))
        return False

    def _require(self, state: State) -> None:
        if self.state != state:
            raise DeviceError(f"the session on {self.path} is {self.state}, not {state}")


def _require_acc(mode: OutputMode) -> None:
    if Sensor.ACC not in mode.sensors:
        raise DeviceError("the output mode must include the accelerometer: the pipeline "
                          "needs it")


def _checked_mode(payload: bytes, asked: OutputMode) -> OutputMode:
    """The mode the board reports, which must select what was asked (AHRS may force 50 Hz)."""
    actual = OutputMode.decode(payload)
    if (actual.sensors, actual.raw, actual.ahrs) != (asked.sensors, asked.raw, asked.ahrs):
        raise DeviceError(f"the board reports output mode {actual.describe()} after being "
                          f"asked for {asked.describe()}")
    return actual


def _reason(exc: BaseException) -> str:
    return getattr(exc, "strerror", None) or str(exc) or type(exc).__name__


def _set_timeout(port: SerialPort, timeout_s: float) -> None:
    """Set the read timeout only when it changes: pyserial reconfigures the tty (two
    termios calls) at every assignment, a tenth of a live poll's time."""
    if port.timeout != timeout_s:
        port.timeout = timeout_s
